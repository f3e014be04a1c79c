//! Projections and rigid poses: the one place that owns every camera formula.
//!
//! # Conventions (fixed for the whole crate)
//! * Camera frame: **X right, Y down, Z forward** (right-handed, as in the paper and OpenCV).
//! * Cylindrical coordinates of a point `p = (X, Y, Z)`:
//!   `θ = atan2(X, Z) ∈ [−π, π)`, `h = Y / √(X² + Z²)`, `d = √(X² + Z²)` (distance from the
//!   vertical axis, in scene units — metres for synthetic ground truth). The inverse is
//!   `p = d·(sin θ, h, cos θ)`.
//! * A cylindrical image is `W×H`; column `x ↔ θ = 2π(x+0.5)/W − π` (the centre column looks
//!   forward, +Z), row `y ↔ h = h_max(2(y+0.5)/H − 1)` (row 0 is the top, `h = −h_max`, i.e. up).
//! * An equirectangular image uses the same columns and rows `y ↔ φ = π(y+0.5)/H − π/2`
//!   (elevation with Y down, so row 0 looks up); `h = tan φ`.
//! * glTF's Y-up frame is reached only in [`crate::export`], by [`to_gltf_frame`].
//!
//! Pixel coordinates are continuous: integer `x` is the centre of column `x`.

mod cylinder;
mod equirect;
mod ods;
mod pinhole;
mod pose;
mod projection;
mod trajectory;

pub use cylinder::{Cylinder, cyl_to_point, point_to_cyl};
pub use equirect::Equirect;
pub use ods::{DEFAULT_IPD_M, DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG, Eye, OdsCamera, OdsError};
pub use pinhole::Pinhole;
pub use pose::Pose;
pub use projection::{PanoCamera, ProjectionKind};
pub use trajectory::{StampedPose, TrajectoryError, format_tum, parse_tum, read_tum, write_tum};

use std::f64::consts::PI;

/// Errors from building a camera model with impossible parameters.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CameraError {
    /// Width or height is zero.
    #[error("image size {width}x{height} is empty")]
    EmptySize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// `h_max` must be finite and positive.
    #[error("h_max = {0} must be finite and > 0 (h_max = tan(half vertical FOV))")]
    BadHMax(f64),
    /// Field of view outside (0°, 180°).
    #[error("field of view {0}° must lie strictly between 0° and 180°")]
    BadFov(f64),
}

/// Wraps an angle into `[−π, π)`.
///
/// ```
/// use cylstereo::camera::wrap_angle;
/// use std::f64::consts::PI;
/// assert!((wrap_angle(PI) + PI).abs() < 1e-12);
/// assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
/// ```
pub fn wrap_angle(theta: f64) -> f64 {
    let t = (theta + PI).rem_euclid(2.0 * PI) - PI;
    // rem_euclid can round up to exactly 2π for tiny negative inputs; keep the half-open range.
    if t >= PI { t - 2.0 * PI } else { t }
}

/// Column coordinate of longitude `θ` in an image `width` pixels wide:
/// `x = (θ + π)·W/(2π) − 0.5`, with `θ` wrapped first so `x ∈ [−0.5, W − 0.5)`.
pub fn theta_to_x(theta: f64, width: u32) -> f64 {
    (wrap_angle(theta) + PI) * f64::from(width) / (2.0 * PI) - 0.5
}

/// Longitude of column coordinate `x`: `θ = 2π(x + 0.5)/W − π` (not wrapped).
pub fn x_to_theta(x: f64, width: u32) -> f64 {
    2.0 * PI * (x + 0.5) / f64::from(width) - PI
}

/// Converts a point from the camera frame (X right, Y down, Z forward) to glTF's frame
/// (+Y up, right-handed): `(X, −Y, −Z)`, a 180° rotation about X (no mirroring), so that a
/// default glTF camera at the origin, which looks down −Z, sees the panorama's centre column
/// with the panorama's right on its right.
///
/// ```
/// use cylstereo::camera::to_gltf_frame;
/// assert_eq!(to_gltf_frame([1.0, 2.0, 3.0]), [1.0, -2.0, -3.0]);
/// ```
pub fn to_gltf_frame(p: [f32; 3]) -> [f32; 3] {
    [p[0], -p[1], -p[2]]
}

/// Inverse of [`to_gltf_frame`] (the rotation is its own inverse).
pub fn from_gltf_frame(p: [f32; 3]) -> [f32; 3] {
    to_gltf_frame(p)
}

fn check_size(width: u32, height: u32) -> Result<(), CameraError> {
    if width == 0 || height == 0 { Err(CameraError::EmptySize { width, height }) } else { Ok(()) }
}
