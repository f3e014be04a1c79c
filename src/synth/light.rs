//! The light of a world: a sun, a sky, lamps, and an ambient term.
//!
//! Shading is Lambertian (no specular highlights), so a static surface point has the same
//! radiance from every camera position: brightness constancy, which the photometric loss
//! assumes, holds for everything that does not move. Shadows and ambient occlusion
//! ([`super::shade`]) are functions of the point alone, so they keep it; only the shadows of
//! moving actors move, as in real video. The sky's radiance depends only on the viewing
//! direction, as for light from infinitely far away.

use super::material::Rgb;
use super::pattern::{fbm, mix, scale, smoothstep};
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
    /// horizon-to-zenith gradient with clouds projected on a plane 1 unit up, plus the sun: a
    /// disc that clips, an inner glow and a wide aureole round it, dimmed by the clouds.
    pub fn sky(&self, dir: DVec3, pixel_angle: f64) -> Rgb {
        let up = (-dir.y).max(0.0);
        let base = mix(self.horizon, self.zenith, up.sqrt());
        if up < 0.02 {
            // Near the horizon the cloud plane is infinitely far: fade the clouds out.
            return self.sun_glow(dir, pixel_angle, base, 0.0);
        }
        let (u, v) = (dir.x / up, dir.z / up);
        // The footprint on the cloud plane grows as 1/up² towards the horizon.
        let fw = pixel_angle / (up * up);
        let c = fbm(self.salt, u, v, 1.5, 5, fw);
        // Noise above `0.5 − clouds` is cloud; clouds thin out towards the horizon.
        let cover = ((c - (0.5 - self.clouds)) * 2.0).clamp(0.0, 1.0) * (up * 10.0).min(1.0);
        self.sun_glow(dir, pixel_angle, mix(base, scale([1.0, 1.0, 1.0], 0.9), cover), cover)
    }

    /// `sky` plus the sun seen in direction `dir` through cloud `cover ∈ [0, 1]`: at the angle
    /// `γ` from the sun, `sun_color · ((1 − cover)·DISC·S(γ) + (1 − cover/2)·Σ aᵢ e^(−γ/σᵢ))`,
    /// where `S` is 1 on the disc, widened to the pixel footprint so that the sun never falls
    /// between pixels, and fades to 0 over one more footprint. The disc and the inner glow
    /// overexpose as the sun does in a photograph; the aureole brightens a wide patch of sky
    /// round it (forward scattering). A sun below the horizon adds nothing.
    fn sun_glow(&self, dir: DVec3, pixel_angle: f64, sky: Rgb, cover: f64) -> Rgb {
        if self.sun.y >= 0.0 {
            return sky;
        }
        let gamma = dir.dot(self.sun).clamp(-1.0, 1.0).acos();
        let radius = SUN_RADIUS.max(pixel_angle);
        let disc = 1.0 - smoothstep(radius, 2.0 * radius, gamma);
        let glow: f64 = SUN_GLOW.iter().map(|&(a, sigma)| a * (-gamma / sigma).exp()).sum();
        let k = (1.0 - cover) * SUN_DISC * disc + (1.0 - 0.5 * cover) * glow;
        [sky[0] + k * self.sun_color[0], sky[1] + k * self.sun_color[1], sky[2] + k * self.sun_color[2]]
    }
}

/// Angular radius of the sun's disc (rad): 0.27°.
const SUN_RADIUS: f64 = 0.0047;
/// Radiance of the disc in units of `sun_color`: far above white at any exposure the camera
/// looks choose (±1.5 stops), so it clips as in a photograph.
const SUN_DISC: f64 = 40.0;
/// The glow round the sun, `(a, σ)` of `a·e^(−γ/σ)` in units of `sun_color`: an inner glow
/// that overexposes within about 6° (`σ` 0.06 rad, 3.4°) and an aureole that lifts the sky by
/// a third of the sun's colour at the sun and by a tenth 25° away (`σ` 0.4 rad, 23°) — the
/// bright patch round the sun in real panoramas, which a network must learn is sky.
const SUN_GLOW: [(f64, f64); 2] = [(3.0, 0.06), (0.45, 0.4)];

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

    /// The sky at elevation `e` (rad) and azimuth `a` (rad), Y down.
    fn towards(e: f64, a: f64) -> DVec3 {
        DVec3::new(a.sin() * e.cos(), -e.sin(), a.cos() * e.cos())
    }

    #[test]
    fn the_sun_overexposes_its_disc_and_glows_smoothly_around_it() {
        let mut l = Lighting::random(&mut Rng::new(3));
        l.clouds = 0.0;
        let (e, a) = ((-l.sun.y).asin(), l.sun.x.atan2(l.sun.z));
        let px = 0.006;
        let at = l.sky(l.sun, px);
        assert!(at.iter().all(|&v| v > 10.0), "the disc clips: {at:?}");
        // The glow falls off with the angle from the sun, and is gone on the other side.
        let glow = |deg: f64| l.sky(towards(e, a + deg.to_radians() / e.cos()), px)[2];
        assert!(glow(3.0) > 1.0, "overexposed close to the sun: {}", glow(3.0));
        assert!(glow(3.0) > glow(10.0) && glow(10.0) > glow(30.0) && glow(30.0) > glow(90.0));
        let plain = Lighting { sun: DVec3::Y, ..l.clone() };
        let far = towards(e, a + std::f64::consts::PI);
        assert!((l.sky(far, px)[2] - plain.sky(far, px)[2]).abs() < 0.02 * plain.sky(far, px)[2]);
        // No step between neighbouring pixels outside the disc: the glow is continuous.
        for deg in [2.0f64, 5.0, 20.0] {
            let (a0, a1) = (a + deg.to_radians() / e.cos(), a + (deg.to_radians() + px) / e.cos());
            let (g0, g1) = (l.sky(towards(e, a0), px)[1], l.sky(towards(e, a1), px)[1]);
            assert!((g0 - g1).abs() < 0.12 * g0, "{deg}°: {g0} → {g1}");
        }
        // A sun below the horizon adds nothing; the sun is always at least a pixel wide.
        assert_eq!(plain.sun_glow(far, px, [0.5; 3], 0.0), [0.5; 3]);
        let coarse = 0.05;
        let beside = towards(e, a + 0.9 * coarse / e.cos());
        assert!(l.sky(beside, coarse)[0] > 10.0);
    }
}
