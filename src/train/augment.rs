//! Per-sample augmentation of training data (`train --augment`), drawn deterministically from
//! the run's seed, the step and the sample's place in the batch, so a resumed run replays it.
//!
//! The three frames of a sample and the target's ground truth ([`Sample::gt`], on the network
//! grid) get the same transforms, in this order:
//!
//! 1. **Tilt** (only with `--supervision gt`): a rotation `R` by at most [`MAX_TILT_DEG`] about a
//!    random horizontal axis (a mix of pitch and roll). Output pixel `p` with ray `r`
//!    ([`crate::camera::Cylinder::ray`]) shows the input in direction `R·r`, projected through the
//!    crop's cylinder: colours are sampled bilinearly (rows edge-clamped, columns wrapped for a
//!    360° crop and clamped otherwise), ground truth at the nearest pixel. The depth changes with
//!    the tilt, since it is the distance from the *new* vertical axis: a point at axis distance
//!    `D` along `R·r`, whose axis distance per unit of ray is `d_r = |(R·r)_xz|`, lies at axis
//!    distance `D/d_r` from the tilted camera's axis. Output pixels whose direction leaves the
//!    band or the crop have no source: NaN ground truth, edge colour. Only for ground-truth
//!    supervision, because those edge colours and the lost rows would be photometric errors the
//!    warp cannot explain.
//! 2. **Mirror** (probability ½): columns flipped, `θ ↦ −θ` (about the crop's centre for a
//!    crop). The mirrored frames are a consistent mirrored scene and motion.
//! 3. **Yaw roll** (only for a 360° crop): every row rotated by a random whole number of
//!    columns, free with wrap padding. Rolling all frames by one angle rotates each camera about
//!    its own vertical axis, which changes the relative pose between frames by a conjugation
//!    (`T ↦ R_y T R_y⁻¹`): still a rigid motion, which the pose network, seeing the rolled
//!    frames, predicts; nothing else is transformed. On a narrower crop a roll would move
//!    content across the crop's real edges, so it is not applied there.
//! 4. **Colour jitter**: `c' = clamp(b·g_c·c^γ, 0, 1)` with brightness `b` ∈ [`BRIGHTNESS`],
//!    per-channel gains `g_c` ∈ [`CHANNEL_GAIN`] and gamma `γ` ∈ [`GAMMA`], one draw for the
//!    three frames so that the photometric error still compares like with like.
//!
//! Every draw is made whatever the options, in a fixed order, so the options change which
//! transforms apply but not the values of the others.

use super::data::Sample;
use super::loss::Supervision;
use super::view::CylView;
use crate::rng::{Rng, hash};
use glam::{DQuat, DVec3};
use std::f64::consts::TAU;

/// Separates the augmentation's random stream from other uses of the run's seed.
const AUGMENT_STREAM: u64 = 0x6175_676d_656e_7421;
/// Range of the brightness factor.
pub const BRIGHTNESS: [f64; 2] = [0.8, 1.2];
/// Range of each channel's gain.
pub const CHANNEL_GAIN: [f64; 2] = [0.9, 1.1];
/// Range of the gamma exponent.
pub const GAMMA: [f64; 2] = [0.9, 1.1];
/// Largest tilt (degrees): about the pitch and roll a hand-held or head-mounted camera wobbles
/// by, and few rows of a 90° band (a 3° tilt of a 128-row band loses about 4 rows at its ends).
pub const MAX_TILT_DEG: f64 = 3.0;
/// Probability of a mirrored sample.
const MIRROR_CHANCE: f64 = 0.5;

/// Which geometric augmentations a run may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AugmentOptions {
    /// Yaw roll (360° crops).
    pub roll: bool,
    /// Pitch/roll tilt (ground-truth-only supervision).
    pub tilt: bool,
}

impl AugmentOptions {
    /// The options of a run on a `fov`° crop with `supervision`.
    pub fn for_run(fov: u32, supervision: Supervision) -> Self {
        Self { roll: fov == 360, tilt: supervision == Supervision::Gt }
    }
}

/// The transforms of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Augmentation {
    /// Tilt `R`: output ray `r` shows the input in direction `R·r`.
    pub tilt: Option<DQuat>,
    /// Flip columns.
    pub mirror: bool,
    /// Columns each row is rotated to the right by (`0 ≤ roll < W`).
    pub roll: usize,
    /// Brightness factor `b`.
    pub brightness: f32,
    /// Per-channel gains `g_c`.
    pub gains: [f32; 3],
    /// Gamma exponent `γ`.
    pub gamma: f32,
}

impl Augmentation {
    /// No change.
    pub const IDENTITY: Self =
        Self { tilt: None, mirror: false, roll: 0, brightness: 1.0, gains: [1.0; 3], gamma: 1.0 };

    /// The draws for sample `index` of batch `step` of a run seeded `seed` at network width
    /// `width`.
    pub fn draw(seed: u64, step: u64, index: usize, width: u32, opts: AugmentOptions) -> Self {
        let mut rng = Rng::new(hash(&[seed, AUGMENT_STREAM, step, index as u64]));
        let axis_angle = rng.range(0.0, TAU);
        let tilt_angle = rng.range(0.0, MAX_TILT_DEG).to_radians();
        let mirror = rng.chance(MIRROR_CHANCE);
        let roll = rng.below(width.max(1) as usize);
        let brightness = rng.range(BRIGHTNESS[0], BRIGHTNESS[1]) as f32;
        let gains = [(); 3].map(|()| rng.range(CHANNEL_GAIN[0], CHANNEL_GAIN[1]) as f32);
        let gamma = rng.range(GAMMA[0], GAMMA[1]) as f32;
        let axis = DVec3::new(axis_angle.cos(), 0.0, axis_angle.sin());
        Self {
            tilt: opts.tilt.then(|| DQuat::from_axis_angle(axis, tilt_angle)),
            mirror,
            roll: if opts.roll { roll } else { 0 },
            brightness,
            gains,
            gamma,
        }
    }

    /// Applies the transforms to `sample` (frames and ground truth at `view`'s network size).
    /// The ground truth at its own size ([`Sample::depth`]) no longer matches the frames and is
    /// dropped.
    pub fn apply(&self, sample: &mut Sample, view: &CylView) {
        let w = view.size.0 as usize;
        if let Some(q) = self.tilt {
            tilt(sample, view, q);
        }
        for frame in &mut sample.frames {
            if self.mirror {
                mirror_columns(frame, w);
            }
            roll_columns(frame, w, self.roll);
            jitter(frame, self.brightness, self.gains, self.gamma);
        }
        if let Some(gt) = &mut sample.gt {
            if self.mirror {
                mirror_columns(gt, w);
            }
            roll_columns(gt, w, self.roll);
        }
        sample.depth = None;
    }
}

/// Augments the training samples of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Augmenter {
    /// The run's seed.
    pub seed: u64,
    /// What may apply.
    pub options: AugmentOptions,
    /// The crop at network size.
    pub view: CylView,
}

impl Augmenter {
    /// Augments sample `index` of batch `step`.
    pub fn apply(&self, step: u64, index: usize, sample: &mut Sample) {
        Augmentation::draw(self.seed, step, index, self.view.size.0, self.options).apply(sample, &self.view);
    }
}

/// Reverses every row (of `w` values) of a row-major map or planar image.
pub fn mirror_columns(data: &mut [f32], w: usize) {
    for row in data.chunks_exact_mut(w) {
        row.reverse();
    }
}

/// Rotates every row (of `w` values) right by `k` columns: column `x` takes column `x − k`.
pub fn roll_columns(data: &mut [f32], w: usize, k: usize) {
    if k.is_multiple_of(w) {
        return;
    }
    for row in data.chunks_exact_mut(w) {
        row.rotate_right(k % w);
    }
}

/// `c' = clamp(b·g_c·c^γ, 0, 1)` on a planar RGB image.
pub fn jitter(frame: &mut [f32], brightness: f32, gains: [f32; 3], gamma: f32) {
    let n = frame.len() / 3;
    for (c, plane) in frame.chunks_exact_mut(n).enumerate() {
        let g = brightness * gains[c];
        for v in plane {
            *v = (g * v.max(0.0).powf(gamma)).clamp(0.0, 1.0);
        }
    }
}

/// Where output pixels of a tilted view read the input: network coordinates `(u, v)`, whether
/// that point lies in the band and the crop, and the depth factor `1/d_r`.
struct TiltSource {
    u: f64,
    v: f64,
    inside: bool,
    depth_factor: f32,
}

fn tilt_sources(view: &CylView, q: DQuat) -> Vec<TiltSource> {
    let (w, h) = (view.size.0 as usize, view.size.1 as usize);
    let frame = view.frame;
    let col_scale = f64::from(view.crop_width) / f64::from(view.size.0);
    let row_scale = f64::from(frame.height) / f64::from(view.size.1);
    let full = f64::from(frame.width);
    let mut out = Vec::with_capacity(w * h);
    for v in 0..h {
        for u in 0..w {
            let (x, y) = view.net_to_frame(u as f64, v as f64);
            let dir = q * frame.ray(x, y);
            let Some((xs, ys, dr)) = frame.project(dir) else {
                out.push(TiltSource { u: 0.0, v: 0.0, inside: false, depth_factor: f32::NAN });
                continue;
            };
            // As `CylView::project`: the column relative to the crop's left edge, in [0, W).
            let rel = (xs - (f64::from(view.x0) - 0.5)).rem_euclid(full);
            out.push(TiltSource {
                u: rel / col_scale - 0.5,
                v: (ys + 0.5) / row_scale - 0.5,
                inside: frame.row_inside(ys) && (view.wraps() || rel < f64::from(view.crop_width)),
                depth_factor: (1.0 / dr) as f32,
            });
        }
    }
    out
}

/// Column index `i` of a `w`-column map: wrapped or clamped.
fn column(i: i64, w: usize, wrap: bool) -> usize {
    if wrap { i.rem_euclid(w as i64) as usize } else { i.clamp(0, w as i64 - 1) as usize }
}

fn tilt(sample: &mut Sample, view: &CylView, q: DQuat) {
    let (w, h) = (view.size.0 as usize, view.size.1 as usize);
    let wrap = view.wraps();
    let sources = tilt_sources(view, q);
    for frame in &mut sample.frames {
        let src = frame.clone();
        for (c, plane) in frame.chunks_exact_mut(w * h).enumerate() {
            let img = &src[c * w * h..(c + 1) * w * h];
            for (out, s) in plane.iter_mut().zip(&sources) {
                let u = if wrap { s.u } else { s.u.clamp(0.0, w as f64 - 1.0) };
                let v = s.v.clamp(0.0, h as f64 - 1.0);
                let (u0, v0) = (u.floor(), v.floor());
                let (fu, fv) = ((u - u0) as f32, (v - v0) as f32);
                let (c0, c1) = (column(u0 as i64, w, wrap), column(u0 as i64 + 1, w, wrap));
                let r0 = v0 as usize;
                let r1 = (r0 + 1).min(h - 1);
                let at = |r: usize, col: usize| img[r * w + col];
                let top = at(r0, c0) * (1.0 - fu) + at(r0, c1) * fu;
                let bottom = at(r1, c0) * (1.0 - fu) + at(r1, c1) * fu;
                *out = top * (1.0 - fv) + bottom * fv;
            }
        }
    }
    if let Some(gt) = &mut sample.gt {
        let src = gt.clone();
        for (out, s) in gt.iter_mut().zip(&sources) {
            *out = if s.inside {
                let col = column(s.u.round() as i64, w, wrap);
                let row = (s.v.round().max(0.0) as usize).min(h - 1);
                src[row * w + col] * s.depth_factor
            } else {
                f32::NAN
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Cylinder;

    /// The depth follows the new axis: a cylinder of radius 4 about the original axis, seen
    /// after a tilt, has depth `4/d_r`, and NaN where the tilted rays leave the band.
    #[test]
    fn tilt_moves_depth_to_the_new_axis() {
        let cyl = Cylinder::new(128, 32, 1.0).unwrap();
        let view = CylView::full(cyl);
        let n = 128 * 32;
        let q = DQuat::from_axis_angle(DVec3::X, 2f64.to_radians());
        let mut s = Sample {
            frames: [(); 3].map(|()| (0..3 * n).map(|i| (i % 128) as f32 / 128.0).collect()),
            depth: None,
            gt: Some(vec![4.0; n]),
        };
        tilt(&mut s, &view, q);
        let gt = s.gt.as_ref().unwrap();
        for v in 0..32 {
            for u in 0..128 {
                let (x, y) = view.net_to_frame(u as f64, v as f64);
                let d = q * cyl.ray(x, y);
                let want = 4.0 / d.x.hypot(d.z);
                let got = f64::from(gt[v * 128 + u]);
                let (_, ys, _) = cyl.project(d).unwrap();
                if cyl.row_inside(ys) {
                    assert!((got - want).abs() < 1e-4, "({u}, {v}): {got} vs {want}");
                } else {
                    assert!(got.is_nan());
                }
            }
        }
        // The top rows look beyond the band at some columns and the bottom rows at others.
        assert!(gt[..128].iter().any(|d| d.is_nan()) && gt[31 * 128..].iter().any(|d| d.is_nan()));
        assert!(gt[16 * 128..17 * 128].iter().all(|d| d.is_finite()));
        assert!(s.frames[0].iter().all(|c| (0.0..=1.0).contains(c)));
    }
}
