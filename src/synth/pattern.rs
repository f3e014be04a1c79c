//! Band-limited procedural patterns: the building blocks of every texture.
//!
//! A pixel sees a patch of surface `fw` metres wide (its *footprint*, see
//! [`mod@crate::synth::render`]). Each pattern here is box-filtered over that footprint, either
//! exactly (pulse trains) or by fading octaves finer than the footprint towards their mean
//! (noise). One sample per pixel then gives images without texture aliasing, which keeps
//! neighbouring frames photometrically consistent after warping.

use crate::rng::hash;

/// Coverage of a pulse train over `[x − fw/2, x + fw/2]`: the pulse is 1 on `[0, duty·period)`
/// of every period and 0 elsewhere. The result is the exact box-filtered value in `[0, 1]`.
///
/// ```
/// use cylstereo::synth::pattern::pulse;
/// assert_eq!(pulse(0.25, 1.0, 0.5, 0.0), 1.0);
/// assert_eq!(pulse(0.75, 1.0, 0.5, 0.0), 0.0);
/// // A footprint of several periods averages to the duty cycle.
/// assert!((pulse(0.3, 1.0, 0.5, 10.0) - 0.5).abs() < 1e-9);
/// ```
pub fn pulse(x: f64, period: f64, duty: f64, fw: f64) -> f64 {
    // Integral of the pulse from 0 to x, in units of x.
    let integral = |x: f64| {
        let n = (x / period).floor();
        n * duty * period + (x - n * period).min(duty * period)
    };
    // Below this footprint the filter is a point sample (avoids 0/0).
    if fw < 1e-9 * period {
        let f = x / period - (x / period).floor();
        return if f < duty { 1.0 } else { 0.0 };
    }
    ((integral(x + 0.5 * fw) - integral(x - 0.5 * fw)) / fw).clamp(0.0, 1.0)
}

/// Weight of detail of size `scale` seen with footprint `fw`: 1 while the footprint is under a
/// quarter of the feature, falling smoothly to 0 once it reaches a whole feature (Nyquist: a
/// feature needs about two samples, and the taper hides the switch).
pub fn detail(scale: f64, fw: f64) -> f64 {
    let r = fw / scale;
    1.0 - smoothstep(0.25, 1.0, r)
}

/// Hermite step from 0 at `a` to 1 at `b`.
pub fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Linear interpolation of colours.
pub fn mix(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

/// Colour scaled by `s`.
pub fn scale(c: [f64; 3], s: f64) -> [f64; 3] {
    [c[0] * s, c[1] * s, c[2] * s]
}

/// A random value in `[−1, 1]` attached to an integer cell (e.g. one brick), per `salt`.
pub fn cell_random(salt: u64, i: i64, j: i64) -> f64 {
    let h = hash(&[salt, i as u64, j as u64]);
    (h >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
}

/// 2D value noise in `[−1, 1]`: random values on the integer lattice, smoothly interpolated.
fn value_noise(salt: u64, x: f64, y: f64) -> f64 {
    let (xf, yf) = (x.floor(), y.floor());
    let (i, j) = (xf as i64, yf as i64);
    let (u, v) = (fade(x - xf), fade(y - yf));
    let a = cell_random(salt, i, j);
    let b = cell_random(salt, i + 1, j);
    let c = cell_random(salt, i, j + 1);
    let d = cell_random(salt, i + 1, j + 1);
    let top = a + (b - a) * u;
    let bot = c + (d - c) * u;
    top + (bot - top) * v
}

fn fade(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// Fractal value noise in about `[−1, 1]` with `octaves` octaves starting at wavelength
/// `wavelength` metres, each octave half the size and amplitude of the previous; octaves finer
/// than the footprint `fw` fade out (their mean is 0), and the loop stops at the first
/// invisible one.
pub fn fbm(salt: u64, x: f64, y: f64, wavelength: f64, octaves: u32, fw: f64) -> f64 {
    let (mut sum, mut amp, mut norm, mut lambda) = (0.0, 1.0, 0.0, wavelength);
    for o in 0..octaves {
        norm += amp;
        let w = detail(lambda, fw);
        if w <= 0.0 {
            break;
        }
        sum += amp * w * value_noise(salt.wrapping_add(u64::from(o)), x / lambda, y / lambda);
        amp *= 0.5;
        lambda *= 0.5;
    }
    if norm > 0.0 { sum / norm } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_is_an_exact_box_filter() {
        // A footprint of one period centred anywhere covers exactly the duty fraction.
        for k in 0..20 {
            let x = k as f64 * 0.137;
            assert!((pulse(x, 2.0, 0.3, 2.0) - 0.3).abs() < 1e-9);
        }
        // Half-way over an edge the coverage is one half, at either kind of edge.
        assert!((pulse(0.0, 1.0, 0.5, 0.2) - 0.5).abs() < 1e-9);
        assert!((pulse(-0.5, 1.0, 0.5, 0.2) - 0.5).abs() < 1e-9);
        // Inside a gap (off on [0.5, 1) of each period) it is zero, also left of the origin.
        assert!(pulse(-0.25, 1.0, 0.5, 0.2).abs() < 1e-9);
        assert!(pulse(0.75, 1.0, 0.5, 0.2).abs() < 1e-9);
    }

    #[test]
    fn noise_fades_to_its_mean_when_too_fine() {
        assert_eq!(fbm(1, 3.3, 4.4, 0.5, 3, 10.0), 0.0);
        let v = fbm(1, 3.3, 4.4, 0.5, 3, 0.0);
        assert!(v.abs() <= 1.0 && v != 0.0);
    }
}
