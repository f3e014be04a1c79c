//! The cylindrical camera of the paper.
//!
//! Pixel `(x, y)` ↔ `(θ, h)`: `θ = 2π(x+0.5)/W − π`, `h = h_max(2(y+0.5)/H − 1)`;
//! `(θ, h, d)` ↔ point `p = d·(sin θ, h, cos θ)`.

use super::{CameraError, check_size, theta_to_x, wrap_angle, x_to_theta};
use glam::DVec3;

/// Below this distance from the axis (scene units) a point has no defined `θ`: it lies on the
/// cylinder's axis, where every column meets.
const AXIS_EPS: f64 = 1e-12;

/// A `W×H` cylindrical image covering all longitudes and `h ∈ [−h_max, h_max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Width in pixels (covers 2π).
    pub width: u32,
    /// Height in pixels (covers `2·h_max`).
    pub height: u32,
    /// `tan` of the half vertical field of view (the paper's Headcam data: 1, i.e. ±45°).
    pub h_max: f64,
}

impl Cylinder {
    /// A cylinder model; rejects empty sizes and non-positive or non-finite `h_max`.
    ///
    /// ```
    /// use cylstereo::camera::Cylinder;
    /// let c = Cylinder::new(512, 128, 1.0).unwrap();
    /// let (theta, h) = c.pixel_to_angles(255.5, 63.5);
    /// assert!(theta.abs() < 1e-12 && h.abs() < 1e-12);
    /// ```
    pub fn new(width: u32, height: u32, h_max: f64) -> Result<Self, CameraError> {
        check_size(width, height)?;
        if !(h_max.is_finite() && h_max > 0.0) {
            return Err(CameraError::BadHMax(h_max));
        }
        Ok(Self { width, height, h_max })
    }

    /// Vertical half field of view in radians, `atan(h_max)`.
    pub fn half_vfov(&self) -> f64 {
        self.h_max.atan()
    }

    /// `h` of continuous row coordinate `y`: `h = h_max(2(y+0.5)/H − 1)`.
    pub fn y_to_h(&self, y: f64) -> f64 {
        self.h_max * (2.0 * (y + 0.5) / f64::from(self.height) - 1.0)
    }

    /// Row coordinate of `h`: `y = (h/h_max + 1)·H/2 − 0.5` (may fall outside the image).
    pub fn h_to_y(&self, h: f64) -> f64 {
        (h / self.h_max + 1.0) * f64::from(self.height) * 0.5 - 0.5
    }

    /// `(θ, h)` of pixel coordinate `(x, y)`; `θ` is not wrapped.
    pub fn pixel_to_angles(&self, x: f64, y: f64) -> (f64, f64) {
        (x_to_theta(x, self.width), self.y_to_h(y))
    }

    /// Pixel coordinate of `(θ, h)`, with `θ` wrapped so `x ∈ [−0.5, W − 0.5)`.
    pub fn angles_to_pixel(&self, theta: f64, h: f64) -> (f64, f64) {
        (theta_to_x(theta, self.width), self.h_to_y(h))
    }

    /// Ray through pixel `(x, y)` scaled to unit distance from the axis: `(sin θ, h, cos θ)`.
    pub fn ray(&self, x: f64, y: f64) -> DVec3 {
        let (theta, h) = self.pixel_to_angles(x, y);
        cyl_to_point(theta, h, 1.0)
    }

    /// 3D point at axis distance `d` seen through pixel `(x, y)`: `d·(sin θ, h, cos θ)`.
    pub fn unproject(&self, x: f64, y: f64, d: f64) -> DVec3 {
        self.ray(x, y) * d
    }

    /// Pixel coordinate and axis distance of a camera-frame point, or `None` on the axis.
    /// The row may fall outside `[−0.5, H − 0.5)`: callers decide whether that is visible.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        let (theta, h, d) = point_to_cyl(p)?;
        let (x, y) = self.angles_to_pixel(theta, h);
        Some((x, y, d))
    }

    /// True when continuous row `y` lies inside the image band.
    pub fn row_inside(&self, y: f64) -> bool {
        y >= -0.5 && y < f64::from(self.height) - 0.5
    }
}

/// `(θ, h, d)` of a camera-frame point: `θ = atan2(X, Z)` wrapped to `[−π, π)`,
/// `d = √(X²+Z²)`, `h = Y/d`; `None` when the point is on the vertical axis.
///
/// ```
/// use cylstereo::camera::point_to_cyl;
/// use glam::DVec3;
/// let (theta, h, d) = point_to_cyl(DVec3::new(2.0, 1.0, 0.0)).unwrap();
/// assert!((theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
/// assert!((h - 0.5).abs() < 1e-12 && (d - 2.0).abs() < 1e-12);
/// ```
pub fn point_to_cyl(p: DVec3) -> Option<(f64, f64, f64)> {
    let d = p.x.hypot(p.z);
    if d < AXIS_EPS {
        return None;
    }
    Some((wrap_angle(p.x.atan2(p.z)), p.y / d, d))
}

/// The point `d·(sin θ, h, cos θ)`.
pub fn cyl_to_point(theta: f64, h: f64, d: f64) -> DVec3 {
    let (s, c) = theta.sin_cos();
    DVec3::new(s, h, c) * d
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn centre_column_looks_forward_and_row_zero_is_up() {
        let c = Cylinder::new(4, 2, 1.0).unwrap();
        // Columns 1 and 2 straddle θ = 0; row 0 has h < 0 (Y down means up).
        assert!(c.ray(1.5, 0.5).x.abs() < 1e-12);
        assert!(c.y_to_h(0.0) < 0.0);
    }

    #[test]
    fn seam_wraps() {
        let c = Cylinder::new(100, 10, 1.0).unwrap();
        let (x0, _) = c.angles_to_pixel(-PI, 0.0);
        let (x1, _) = c.angles_to_pixel(PI, 0.0);
        assert!((x0 + 0.5).abs() < 1e-9 && (x1 + 0.5).abs() < 1e-9);
        let (xa, _) = c.angles_to_pixel(PI - 1e-9, 0.0);
        assert!(xa > 99.0);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Cylinder::new(0, 10, 1.0).is_err());
        assert!(Cylinder::new(10, 10, 0.0).is_err());
        assert!(Cylinder::new(10, 10, f64::NAN).is_err());
    }

    #[test]
    fn axis_has_no_angle() {
        assert!(point_to_cyl(DVec3::new(0.0, 3.0, 0.0)).is_none());
    }
}
