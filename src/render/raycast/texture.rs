//! Procedural textures on surface coordinates `(u, v)` (scene units), in linear RGB.

use glam::DVec2;

/// A procedural texture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Texture {
    /// One colour.
    Solid([f32; 3]),
    /// Squares of side `cell` alternating between `a` and `b`: sharp edges that make parallax
    /// and misregistration visible.
    Checker {
        /// Side of a square (scene units).
        cell: f64,
        /// Colour of the square at the origin.
        a: [f32; 3],
        /// The other colour.
        b: [f32; 3],
    },
    /// Smooth stripes across `u`: `mix(a, b, ½ − ½·cos(2π u / period))`, a single sinusoid, so
    /// any resampling that is faithful to its period reproduces it.
    Stripes {
        /// Period along `u` (scene units).
        period: f64,
        /// Colour at `u = 0`.
        a: [f32; 3],
        /// Colour half a period away.
        b: [f32; 3],
    },
}

fn mix(a: [f32; 3], b: [f32; 3], s: f32) -> [f32; 3] {
    [0, 1, 2].map(|c| a[c] + (b[c] - a[c]) * s)
}

impl Texture {
    /// Linear RGB at surface coordinates `uv`.
    pub fn color(&self, uv: DVec2) -> [f32; 3] {
        match *self {
            Self::Solid(c) => c,
            Self::Checker { cell, a, b } => {
                let parity = ((uv.x / cell).floor() + (uv.y / cell).floor()).rem_euclid(2.0);
                if parity < 0.5 { a } else { b }
            }
            Self::Stripes { period, a, b } => {
                let s = 0.5 - 0.5 * (std::f64::consts::TAU * uv.x / period).cos();
                mix(a, b, s as f32)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_alternates_and_stripes_are_periodic() {
        let (a, b) = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
        let c = Texture::Checker { cell: 0.5, a, b };
        assert_eq!(c.color(DVec2::new(0.1, 0.1)), a);
        assert_eq!(c.color(DVec2::new(0.6, 0.1)), b);
        assert_eq!(c.color(DVec2::new(-0.1, 0.1)), b);
        assert_eq!(c.color(DVec2::new(-0.1, -0.1)), a);
        let s = Texture::Stripes { period: 2.0, a, b };
        assert_eq!(s.color(DVec2::new(0.0, 7.0)), a);
        let half = s.color(DVec2::new(1.0, 0.0));
        assert!((half[2] - 1.0).abs() < 1e-6 && half[0].abs() < 1e-6);
        assert!((s.color(DVec2::new(4.5, 0.0))[0] - 0.5).abs() < 1e-6);
    }
}
