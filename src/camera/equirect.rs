//! Equirectangular (longitude/latitude) camera.
//!
//! Column `x ↔ θ = 2π(x+0.5)/W − π` (as the cylinder), row `y ↔ φ = π(y+0.5)/H − π/2`
//! (elevation with Y down: row 0 looks up). Direction `(cos φ sin θ, sin φ, cos φ cos θ)`,
//! so on the unit-axis-distance cylinder `h = tan φ`.

use super::{CameraError, check_size, theta_to_x, wrap_angle, x_to_theta};
use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, PI};

/// A `W×H` equirectangular image covering the whole sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equirect {
    /// Width in pixels (covers 2π).
    pub width: u32,
    /// Height in pixels (covers π).
    pub height: u32,
}

impl Equirect {
    /// An equirectangular model; rejects empty sizes.
    pub fn new(width: u32, height: u32) -> Result<Self, CameraError> {
        check_size(width, height)?;
        Ok(Self { width, height })
    }

    /// Elevation `φ` (Y down) of continuous row `y`: `φ = π(y+0.5)/H − π/2`.
    pub fn y_to_phi(&self, y: f64) -> f64 {
        PI * (y + 0.5) / f64::from(self.height) - FRAC_PI_2
    }

    /// Row coordinate of elevation `φ`: `y = (φ + π/2)·H/π − 0.5`.
    pub fn phi_to_y(&self, phi: f64) -> f64 {
        (phi + FRAC_PI_2) * f64::from(self.height) / PI - 0.5
    }

    /// `(θ, φ)` of pixel coordinate `(x, y)`.
    pub fn pixel_to_angles(&self, x: f64, y: f64) -> (f64, f64) {
        (x_to_theta(x, self.width), self.y_to_phi(y))
    }

    /// Pixel coordinate of `(θ, φ)`, `θ` wrapped.
    pub fn angles_to_pixel(&self, theta: f64, phi: f64) -> (f64, f64) {
        (theta_to_x(theta, self.width), self.phi_to_y(phi))
    }

    /// Unit direction through pixel `(x, y)`.
    ///
    /// ```
    /// use cylstereo::camera::Equirect;
    /// let e = Equirect::new(8, 4).unwrap();
    /// let top = e.direction(3.5, -0.5);
    /// assert!((top.y + 1.0).abs() < 1e-12); // the top edge looks straight up (−Y)
    /// ```
    pub fn direction(&self, x: f64, y: f64) -> DVec3 {
        let (theta, phi) = self.pixel_to_angles(x, y);
        angles_to_direction(theta, phi)
    }

    /// Pixel coordinate of a direction (any length > 0); `None` for the zero vector.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        let (theta, phi) = direction_to_angles(p)?;
        Some(self.angles_to_pixel(theta, phi))
    }
}

/// Unit direction of longitude `θ` and Y-down elevation `φ`.
pub(crate) fn angles_to_direction(theta: f64, phi: f64) -> DVec3 {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(cp * st, sp, cp * ct)
}

/// `(θ, φ)` of a direction, `θ` wrapped; `None` for the zero vector. At the poles `θ = 0`.
pub(crate) fn direction_to_angles(p: DVec3) -> Option<(f64, f64)> {
    let r = p.length();
    if r == 0.0 || !r.is_finite() {
        return None;
    }
    let theta = if p.x == 0.0 && p.z == 0.0 { 0.0 } else { wrap_angle(p.x.atan2(p.z)) };
    Some((theta, (p.y / r).clamp(-1.0, 1.0).asin()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let e = Equirect::new(64, 32).unwrap();
        for &(x, y) in &[(0.0, 0.0), (63.0, 31.0), (10.3, 7.7), (31.5, 15.5)] {
            let (px, py) = e.project(e.direction(x, y)).unwrap();
            assert!((px - x).abs() < 1e-9 && (py - y).abs() < 1e-9);
        }
    }

    #[test]
    fn zero_vector_has_no_pixel() {
        assert!(Equirect::new(4, 2).unwrap().project(DVec3::ZERO).is_none());
    }
}
