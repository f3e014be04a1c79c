//! Fixed lighting and the sky.
//!
//! Brightness constancy, which the photometric loss assumes, holds exactly: shading is
//! Lambertian under a fixed sun plus a hemispherical sky term, without shadows or specular
//! highlights, so a surface point has the same radiance from every camera position. The sky's
//! radiance depends only on the viewing direction, as for light from infinitely far away.

use super::material::Rgb;
use super::pattern::{fbm, mix, scale};
use crate::rng::Rng;
use glam::DVec3;

/// A town's light: one sun and a sky.
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Unit vector towards the sun (world frame, so `y < 0` above the horizon).
    pub sun: DVec3,
    /// Sun irradiance on a surface facing it (linear RGB).
    pub sun_color: Rgb,
    /// Sky irradiance on an upward-facing surface.
    pub ambient: Rgb,
    /// Sky colour at the horizon.
    pub horizon: Rgb,
    /// Sky colour at the zenith.
    pub zenith: Rgb,
    /// Cloud cover in `[0, 1]`.
    pub clouds: f64,
    /// Salt of the cloud pattern.
    pub salt: u64,
}

impl Lighting {
    /// A random daytime light: sun 25°–65° high in any direction.
    pub fn random(rng: &mut Rng) -> Self {
        let azimuth = rng.range(0.0, std::f64::consts::TAU);
        let elevation = rng.range(25f64.to_radians(), 65f64.to_radians());
        let sun = DVec3::new(azimuth.sin() * elevation.cos(), -elevation.sin(), azimuth.cos() * elevation.cos());
        let warm = rng.range(0.0, 0.15);
        let strength = rng.range(0.55, 0.8);
        Self {
            sun,
            sun_color: [strength, strength * (1.0 - 0.3 * warm), strength * (1.0 - warm)],
            ambient: [0.25, 0.28, 0.33],
            horizon: [0.65, 0.72, 0.8],
            zenith: mix([0.12, 0.3, 0.65], [0.35, 0.4, 0.5], rng.range(0.0, 0.6)),
            clouds: rng.range(0.2, 0.8),
            salt: rng.next_u64(),
        }
    }

    /// Irradiance reaching a surface with unit normal `n`: sky term (full from above, half
    /// from below) plus `max(0, n·sun)` of the sun.
    pub fn irradiance(&self, n: DVec3) -> Rgb {
        let sky = 0.75 - 0.25 * n.y;
        let sun = n.dot(self.sun).max(0.0);
        [
            self.ambient[0] * sky + self.sun_color[0] * sun,
            self.ambient[1] * sky + self.sun_color[1] * sun,
            self.ambient[2] * sky + self.sun_color[2] * sun,
        ]
    }

    /// Radiance of the sky in unit direction `dir`, `pixel_angle` radians per pixel: a
    /// horizon-to-zenith gradient with clouds projected on a plane 1 unit up.
    pub fn sky(&self, dir: DVec3, pixel_angle: f64) -> Rgb {
        let up = (-dir.y).max(0.0);
        let base = mix(self.horizon, self.zenith, up.sqrt());
        if up < 0.02 {
            // Near the horizon the cloud plane is infinitely far: fade the clouds out.
            return base;
        }
        let (u, v) = (dir.x / up, dir.z / up);
        // The footprint on the cloud plane grows as 1/up² towards the horizon.
        let fw = pixel_angle / (up * up);
        let c = fbm(self.salt, u, v, 1.5, 5, fw);
        // Noise above `0.5 − clouds` is cloud; clouds thin out towards the horizon.
        let cover = ((c - (0.5 - self.clouds)) * 2.0).clamp(0.0, 1.0) * (up * 10.0).min(1.0);
        mix(base, scale([1.0, 1.0, 1.0], 0.9), cover)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_facing_surfaces_get_sky_and_sun() {
        let l = Lighting::random(&mut Rng::new(1));
        let up = l.irradiance(DVec3::NEG_Y);
        let down = l.irradiance(DVec3::Y);
        assert!(up[0] > down[0]);
        assert!((down[0] - l.ambient[0] * 0.5).abs() < 1e-12);
        assert!(l.sun.y < 0.0);
    }
}
