//! The light of a world: a sun, a sky, lamps, and an ambient term.
//!
//! Shading is Lambertian (no specular highlights), so a static surface point has the same
//! radiance from every camera position: brightness constancy, which the photometric loss
//! assumes, holds for everything that does not move. Shadows and ambient occlusion
//! ([`super::shade`]) are functions of the point alone, so they keep it; only the shadows of
//! moving actors move, as in real video. The sky's radiance depends only on the viewing
//! direction, as for light from infinitely far away.

use super::material::Rgb;
use super::pattern::{fbm, mix, scale};
use crate::rng::Rng;
use glam::DVec3;

/// Default range of ambient occlusion (m): about a chair's height, so contact shadows under
/// furniture, cars and in room corners show, while a wall across a street does not darken the
/// road.
pub const DEFAULT_AO_RADIUS: f64 = 1.0;

/// A world's light: one sun, a sky, lamps.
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
    /// Lamps (ceiling fixtures, floor and table lamps, street lights at night).
    pub lamps: Vec<Lamp>,
    /// Range (m) of ambient occlusion: occluders farther than this do not darken a point.
    pub ao_radius: f64,
}

/// A point light with an inverse-square falloff.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lamp {
    /// Position (world frame).
    pub pos: DVec3,
    /// Irradiance on a surface facing it 1 m away (linear RGB).
    pub power: Rgb,
    /// Radius of the bulb (m): distances are clamped to it, so surfaces touching the lamp are
    /// not infinitely bright, and shadow rays start outside it.
    pub radius: f64,
}

impl Lamp {
    /// Irradiance it gives a surface at `p` with unit normal `n`, ignoring shadows:
    /// `power · max(0, n·l) / max(r, radius)²`, `l` the unit direction to the lamp.
    pub fn irradiance(&self, p: DVec3, n: DVec3) -> Rgb {
        let to = self.pos - p;
        let r = to.length().max(1e-9);
        let cos = (n.dot(to) / r).max(0.0);
        let f = cos / r.max(self.radius).powi(2);
        [self.power[0] * f, self.power[1] * f, self.power[2] * f]
    }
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
            lamps: Vec::new(),
            ao_radius: DEFAULT_AO_RADIUS,
        }
    }

    /// Draws a new sun (direction, strength, tint) and sky (zenith colour, clouds) from `rng`,
    /// keeping the ambient level, the lamps and the occlusion range the world chose: another
    /// time of day and weather in the same place.
    pub fn redraw_sun_and_sky(&mut self, rng: &mut Rng) {
        let fresh = Self::random(rng);
        self.sun = fresh.sun;
        self.sun_color = fresh.sun_color;
        self.zenith = fresh.zenith;
        self.clouds = fresh.clouds;
        self.salt = fresh.salt;
    }

    /// The sky part of [`Self::irradiance`] alone (no sun): the term ambient occlusion scales.
    pub fn sky_irradiance(&self, n: DVec3) -> Rgb {
        let sky = 0.75 - 0.25 * n.y;
        [self.ambient[0] * sky, self.ambient[1] * sky, self.ambient[2] * sky]
    }

    /// The sun part of [`Self::irradiance`] alone: `sun_color · max(0, n·sun)`.
    pub fn sun_irradiance(&self, n: DVec3) -> Rgb {
        let sun = n.dot(self.sun).max(0.0);
        [self.sun_color[0] * sun, self.sun_color[1] * sun, self.sun_color[2] * sun]
    }

    /// Irradiance reaching a surface with unit normal `n`, unshadowed: sky term (full from
    /// above, half from below) plus `max(0, n·sun)` of the sun.
    pub fn irradiance(&self, n: DVec3) -> Rgb {
        let (sky, sun) = (self.sky_irradiance(n), self.sun_irradiance(n));
        [sky[0] + sun[0], sky[1] + sun[1], sky[2] + sun[2]]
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
