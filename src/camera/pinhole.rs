//! Pinhole perspective camera in the camera frame (X right, Y down, Z forward).
//!
//! Projection `x = fx·X/Z + cx`, `y = fy·Y/Z + cy` with pixel centres at integers, so the
//! optical axis passes through `((W−1)/2, (H−1)/2)`.

use super::{CameraError, check_size};
use glam::DVec3;

/// Points closer than this to the image plane's depth (scene units) are behind or on the
/// camera and do not project.
const MIN_Z: f64 = 1e-9;

/// Intrinsics of a pinhole camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pinhole {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Focal length in pixels, horizontal.
    pub fx: f64,
    /// Focal length in pixels, vertical.
    pub fy: f64,
    /// Principal point column.
    pub cx: f64,
    /// Principal point row.
    pub cy: f64,
}

impl Pinhole {
    /// Square-pixel camera with horizontal field of view `hfov_deg` and a centred principal point.
    ///
    /// ```
    /// use cylstereo::camera::Pinhole;
    /// let p = Pinhole::from_hfov(640, 480, 90.0).unwrap();
    /// assert!((p.fx - 320.0).abs() < 1e-9);
    /// ```
    pub fn from_hfov(width: u32, height: u32, hfov_deg: f64) -> Result<Self, CameraError> {
        check_size(width, height)?;
        if !(hfov_deg > 0.0 && hfov_deg < 180.0) {
            return Err(CameraError::BadFov(hfov_deg));
        }
        let f = f64::from(width) * 0.5 / (hfov_deg.to_radians() * 0.5).tan();
        Ok(Self {
            width,
            height,
            fx: f,
            fy: f,
            cx: (f64::from(width) - 1.0) * 0.5,
            cy: (f64::from(height) - 1.0) * 0.5,
        })
    }

    /// Vertical field of view in degrees.
    pub fn vfov_deg(&self) -> f64 {
        2.0 * (f64::from(self.height) * 0.5 / self.fy).atan().to_degrees()
    }

    /// Ray through pixel `(x, y)` with `Z = 1`.
    pub fn ray(&self, x: f64, y: f64) -> DVec3 {
        DVec3::new((x - self.cx) / self.fx, (y - self.cy) / self.fy, 1.0)
    }

    /// Pixel coordinate and depth `Z` of a camera-frame point, `None` behind the camera.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        if p.z <= MIN_Z {
            return None;
        }
        Some((self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy, p.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_behind() {
        let p = Pinhole::from_hfov(100, 50, 60.0).unwrap();
        let (x, y, z) = p.project(p.ray(12.0, 40.0) * 3.0).unwrap();
        assert!((x - 12.0).abs() < 1e-9 && (y - 40.0).abs() < 1e-9 && (z - 3.0).abs() < 1e-12);
        assert!(p.project(DVec3::new(0.0, 0.0, -1.0)).is_none());
        assert!(Pinhole::from_hfov(10, 10, 180.0).is_err());
    }
}
