//! A panorama's projection: cylindrical or equirectangular, behind one interface that maps
//! pixels to the cylindrical coordinates `(θ, h)` every later stage works in.

use super::{CameraError, Cylinder, Equirect};
use glam::DVec3;
use std::fmt;

/// Which projection an image uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProjectionKind {
    /// Equirectangular, 2:1, whole sphere.
    Equirect,
    /// Cylindrical with `h ∈ [−h_max, h_max]`.
    Cylinder {
        /// `tan` of the half vertical field of view.
        h_max: f64,
    },
}

impl fmt::Display for ProjectionKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Equirect => write!(f, "equirectangular"),
            Self::Cylinder { h_max } => {
                write!(f, "cylindrical (h_max = {h_max}, ±{:.1}° vertical)", h_max.atan().to_degrees())
            }
        }
    }
}

/// A panorama camera of either projection with its size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PanoCamera {
    /// Equirectangular.
    Equirect(Equirect),
    /// Cylindrical.
    Cylinder(Cylinder),
}

impl PanoCamera {
    /// Builds the camera for `kind` at `width×height`.
    pub fn new(kind: ProjectionKind, width: u32, height: u32) -> Result<Self, CameraError> {
        Ok(match kind {
            ProjectionKind::Equirect => Self::Equirect(Equirect::new(width, height)?),
            ProjectionKind::Cylinder { h_max } => Self::Cylinder(Cylinder::new(width, height, h_max)?),
        })
    }

    /// The projection kind.
    pub fn kind(&self) -> ProjectionKind {
        match self {
            Self::Equirect(_) => ProjectionKind::Equirect,
            Self::Cylinder(c) => ProjectionKind::Cylinder { h_max: c.h_max },
        }
    }

    /// `(width, height)` in pixels.
    pub fn size(&self) -> (u32, u32) {
        match self {
            Self::Equirect(e) => (e.width, e.height),
            Self::Cylinder(c) => (c.width, c.height),
        }
    }

    /// `(θ, h)` of pixel `(x, y)`. For equirectangular images `h = tan φ`, which is ±∞ at the
    /// poles; callers must treat non-finite `h` as "not on the cylinder".
    pub fn pixel_to_theta_h(&self, x: f64, y: f64) -> (f64, f64) {
        match self {
            Self::Equirect(e) => {
                let (theta, phi) = e.pixel_to_angles(x, y);
                (theta, phi.tan())
            }
            Self::Cylinder(c) => c.pixel_to_angles(x, y),
        }
    }

    /// Unit-length viewing direction through pixel `(x, y)`.
    pub fn direction(&self, x: f64, y: f64) -> DVec3 {
        match self {
            Self::Equirect(e) => e.direction(x, y),
            Self::Cylinder(c) => c.ray(x, y).normalize(),
        }
    }

    /// Pixel coordinate of a direction; `None` if it has no pixel (zero vector, the axis of a
    /// cylinder). Rows outside a cylinder's band are returned as they are.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        match self {
            Self::Equirect(e) => e.project(p),
            Self::Cylinder(c) => c.project(p).map(|(x, y, _)| (x, y)),
        }
    }
}
