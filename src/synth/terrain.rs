//! Uneven ground for parks and forests: a smooth height field with an exact ray intersection.
//!
//! Height above `Y = 0` (m): `H(x, z) = g·(x, z) + Σ hᵢ·exp(−|q − cᵢ|²/2σᵢ²) + Σ aₖ·sin(wₖ·q + φₖ)`
//! with `q = (x, z)`: a tilt, Gaussian hills (negative heights are hollows, e.g. a pond's bed)
//! and gentle undulations. Its gradient is bounded by `L = |g| + Σ |hᵢ|/(σᵢ√e) + Σ |aₖ||wₖ|`,
//! so along a ray `o + t·d` the gap `δ(t) = −y(t) − H(x(t), z(t))` changes at most
//! `L·|d_xz| + |d_y|` per unit `t`: stepping `t` by `δ/(L·|d_xz| + |d_y|)` never steps over the
//! surface (Lipschitz ray marching), and the march ends within [`HIT_EPS`] of it.

use super::primitive::Ray;
use glam::{DVec2, DVec3};

/// The march stops this close above the surface (m): a thousandth of the nearest depth the
/// walking camera sees the ground at (1 m below it).
pub const HIT_EPS: f64 = 1e-6;
/// Most march steps per ray; a ray grazing a ridge for longer counts as missing it there (it
/// only happens along the horizon, far past every depth cap).
const MAX_STEPS: usize = 400;

/// A Gaussian hill (or hollow, with a negative height).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hill {
    /// Centre `(x, z)`.
    pub centre: DVec2,
    /// Peak height (m), negative for a hollow.
    pub height: f64,
    /// Standard deviation of the bump (m).
    pub sigma: f64,
}

/// A sinusoidal undulation `a·sin(w·q + φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wave {
    /// Amplitude (m).
    pub amplitude: f64,
    /// Wave vector (rad/m).
    pub k: DVec2,
    /// Phase (rad).
    pub phase: f64,
}

/// The height field with its ground material.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    /// Tilt (m of height per m along x and z).
    pub tilt: DVec2,
    /// Hills and hollows.
    pub hills: Vec<Hill>,
    /// Undulations.
    pub waves: Vec<Wave>,
    /// Material index in the world's table (top-face coordinates `u = x`, `v = z`).
    pub material: u16,
    /// Lipschitz bound of `H` (computed by [`Terrain::new`]).
    lipschitz: f64,
}

impl Terrain {
    /// A terrain with its gradient bound.
    ///
    /// ```
    /// use cylstereo::synth::terrain::{Hill, Terrain};
    /// use glam::DVec2;
    /// let t = Terrain::new(DVec2::ZERO, vec![Hill { centre: DVec2::ZERO, height: 2.0, sigma: 5.0 }], vec![], 0);
    /// assert!((t.height(0.0, 0.0) - 2.0).abs() < 1e-12);
    /// ```
    pub fn new(tilt: DVec2, hills: Vec<Hill>, waves: Vec<Wave>, material: u16) -> Self {
        let lipschitz = tilt.length()
            + hills.iter().map(|h| h.height.abs() / (h.sigma * std::f64::consts::E.sqrt())).sum::<f64>()
            + waves.iter().map(|w| w.amplitude.abs() * w.k.length()).sum::<f64>();
        Self { tilt, hills, waves, material, lipschitz }
    }

    /// Height above `Y = 0` at `(x, z)` (m).
    pub fn height(&self, x: f64, z: f64) -> f64 {
        let q = DVec2::new(x, z);
        let mut h = self.tilt.dot(q);
        for hill in &self.hills {
            h += hill.height * (-(q - hill.centre).length_squared() / (2.0 * hill.sigma * hill.sigma)).exp();
        }
        for w in &self.waves {
            h += w.amplitude * (w.k.dot(q) + w.phase).sin();
        }
        h
    }

    /// Gradient `(∂H/∂x, ∂H/∂z)`.
    pub fn gradient(&self, x: f64, z: f64) -> DVec2 {
        let q = DVec2::new(x, z);
        let mut g = self.tilt;
        for hill in &self.hills {
            let r = q - hill.centre;
            let s2 = hill.sigma * hill.sigma;
            g -= r * (hill.height / s2 * (-r.length_squared() / (2.0 * s2)).exp());
        }
        for w in &self.waves {
            g += w.k * (w.amplitude * (w.k.dot(q) + w.phase).cos());
        }
        g
    }

    /// Upward unit normal at `(x, z)` (world frame, so its `y` is negative).
    pub fn normal(&self, x: f64, z: f64) -> DVec3 {
        let g = self.gradient(x, z);
        DVec3::new(g.x, -1.0, g.y).normalize()
    }

    /// Largest slope `|∇H|` anywhere.
    pub fn lipschitz(&self) -> f64 {
        self.lipschitz
    }

    /// The first `t ∈ (t_min, t_max)` where the ray reaches the ground, for a ray starting
    /// above it.
    pub fn intersect(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<f64> {
        let rate = self.lipschitz * DVec2::new(ray.dir.x, ray.dir.z).length() + ray.dir.y.abs();
        if rate <= 0.0 {
            return None;
        }
        let gap = |t: f64| {
            let p = ray.at(t);
            -p.y - self.height(p.x, p.z)
        };
        let mut t = t_min;
        for _ in 0..MAX_STEPS {
            let g = gap(t);
            if g < HIT_EPS {
                return (g > -1e-3 && t < t_max).then_some(t);
            }
            t += g / rate;
            if t >= t_max {
                return None;
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn march_hits_the_exact_surface_and_not_through_a_ridge() {
        let t = Terrain::new(
            DVec2::new(0.02, -0.01),
            vec![Hill { centre: DVec2::new(10.0, 0.0), height: 3.0, sigma: 2.0 }],
            vec![Wave { amplitude: 0.2, k: DVec2::new(0.5, 0.3), phase: 1.0 }],
            0,
        );
        // A horizontal ray 1.6 m up, towards the hill: it must stop on its near slope.
        let ray = Ray::new(DVec3::new(0.0, -1.6 - t.height(0.0, 0.0), 0.0), DVec3::X);
        let hit = t.intersect(&ray, 0.0, 100.0).expect("hits the hill");
        let p = ray.at(hit);
        assert!((-p.y - t.height(p.x, p.z)).abs() < 1e-5, "on the surface");
        assert!(p.x < 10.0, "in front of the summit: {}", p.x);
        // Straight down from 1.6 m finds the ground 1.6 m below.
        let down = Ray::new(DVec3::new(3.0, -1.6 - t.height(3.0, 0.0), 0.0), DVec3::Y);
        assert!((t.intersect(&down, 0.0, 100.0).unwrap() - 1.6).abs() < 1e-5);
        // Straight up misses.
        assert!(t.intersect(&Ray::new(down.origin, DVec3::NEG_Y), 0.0, 100.0).is_none());
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let t = Terrain::new(
            DVec2::new(0.1, 0.0),
            vec![Hill { centre: DVec2::new(1.0, 2.0), height: -1.5, sigma: 3.0 }],
            vec![Wave { amplitude: 0.3, k: DVec2::new(0.2, 0.7), phase: 0.3 }],
            0,
        );
        let (x, z, e) = (0.7, -0.4, 1e-6);
        let g = t.gradient(x, z);
        let fx = (t.height(x + e, z) - t.height(x - e, z)) / (2.0 * e);
        let fz = (t.height(x, z + e) - t.height(x, z - e)) / (2.0 * e);
        assert!((g.x - fx).abs() < 1e-6 && (g.y - fz).abs() < 1e-6);
        assert!(t.lipschitz() >= g.length());
    }
}
