//! Metric scale of a depth map whose units are unknown (learned depth has no scale).
//!
//! Stereo needs metres: the eyes sit `ipd / 2` metres from the centre, so the scene must be in
//! metres too. The scale `s` (metres per depth unit) comes, in order of preference, from
//! 1. the user (`--scale`);
//! 2. the **ground plane**: points of the lower part of the view, `d·(sin θ, h, cos θ)`, are fitted
//!    with a plane by RANSAC; if it is close to horizontal (normal within
//!    [`crate::depth::MAX_GROUND_TILT_DEG`] of the Y axis) and below the camera, its distance `g` from the
//!    centre is the camera height in depth units and `s = camera_height / g`;
//! 3. the **median depth** fallback: `s = median_distance / median(d)`.
//!
//! The plane fit itself is [`crate::depth::fit_plane`]: the depth fill beyond the network's
//! band uses the same ground.

use crate::camera::PanoCamera;
use crate::depth::{PlaneFit, PlaneSearch, fit_plane};
use crate::pano::DepthMap;

/// What the scale is derived from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleOptions {
    /// Metres per depth unit given by the user; overrides everything else.
    pub scale: Option<f64>,
    /// Height of the camera above the ground, metres (1.6 m: a standing person's eyes, or a
    /// camera on a car roof).
    pub camera_height: f64,
    /// Distance in metres the median depth is put at when no ground is found (4 m: the
    /// median distance of indoor rooms and streets alike, within a factor of two).
    pub median_distance: f64,
}

impl Default for ScaleOptions {
    fn default() -> Self {
        Self { scale: None, camera_height: 1.6, median_distance: 4.0 }
    }
}

/// How the scale was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScaleSource {
    /// Given by the user.
    Given,
    /// From the ground plane, `ground_distance` depth units below the camera, fitted to
    /// `inlier_fraction` of the candidate points.
    Ground {
        /// Distance from the centre to the fitted plane, depth units.
        ground_distance: f64,
        /// Fraction of candidate points within the inlier band.
        inlier_fraction: f64,
    },
    /// From the median depth, in depth units.
    Median {
        /// Median valid depth.
        median: f64,
    },
}

/// The chosen scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Metres per depth unit.
    pub metres_per_unit: f64,
    /// Where it came from.
    pub source: ScaleSource,
}

impl std::fmt::Display for Scale {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = self.metres_per_unit;
        match self.source {
            ScaleSource::Given => write!(f, "{s:.4} m per depth unit (given)"),
            ScaleSource::Ground { ground_distance, inlier_fraction } => write!(
                f,
                "{s:.4} m per depth unit (ground plane {ground_distance:.3} units below the \
                 camera, {:.0}% of ground points fit)",
                inlier_fraction * 100.0
            ),
            ScaleSource::Median { median } => {
                write!(f, "{s:.4} m per depth unit (no ground found; median depth {median:.3} units)")
            }
        }
    }
}

/// Chooses the metric scale of `depth` seen through `camera` (same size).
///
/// ```
/// use cylstereo::camera::{Cylinder, PanoCamera};
/// use cylstereo::mesh::{ScaleOptions, ScaleSource, estimate_scale};
/// use cylstereo::pano::DepthMap;
/// // A floor 0.8 units below a cylindrical camera: d = 0.8 / h below the horizon.
/// let cam = Cylinder::new(64, 32, 1.0).unwrap();
/// let depth = DepthMap::from_fn(64, 32, |x, y| {
///     let h = cam.y_to_h(f64::from(y));
///     if h > 0.1 { (0.8 / h) as f32 } else { 5.0 }
/// });
/// let s = estimate_scale(&PanoCamera::Cylinder(cam), &depth, &ScaleOptions::default()).unwrap();
/// assert!(matches!(s.source, ScaleSource::Ground { .. }));
/// assert!((s.metres_per_unit - 2.0).abs() < 1e-3); // 1.6 m / 0.8 units
/// ```
pub fn estimate_scale(camera: &PanoCamera, depth: &DepthMap, opts: &ScaleOptions) -> Option<Scale> {
    if opts.scale.is_some() {
        return scale_from_ground(None, depth, opts);
    }
    scale_from_ground(fit_plane(camera, depth, &PlaneSearch::GROUND).as_ref(), depth, opts)
}

/// [`estimate_scale`] with the ground plane already fitted (`fit_plane(camera, depth,
/// &PlaneSearch::GROUND)`, e.g. by the depth fill beyond the network's band): the user's scale,
/// else the ground's, else the median of `depth`.
pub fn scale_from_ground(ground: Option<&PlaneFit>, depth: &DepthMap, opts: &ScaleOptions) -> Option<Scale> {
    if let Some(s) = opts.scale {
        return Some(Scale { metres_per_unit: s, source: ScaleSource::Given });
    }
    if let Some(g) = ground {
        return Some(Scale {
            metres_per_unit: opts.camera_height / g.offset,
            source: ScaleSource::Ground { ground_distance: g.offset, inlier_fraction: g.inlier_fraction },
        });
    }
    let median = f64::from(depth.median()?);
    Some(Scale { metres_per_unit: opts.median_distance / median, source: ScaleSource::Median { median } })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Cylinder, Equirect};
    use glam::DVec3;

    fn floor_depth(cam: &Cylinder, below: f64, far: f32) -> DepthMap {
        DepthMap::from_fn(cam.width, cam.height, |_, y| {
            let h = cam.y_to_h(f64::from(y));
            if h > 0.05 { (below / h) as f32 } else { far }
        })
    }

    #[test]
    fn given_scale_wins() {
        let cam = Cylinder::new(32, 16, 1.0).unwrap();
        let opts = ScaleOptions { scale: Some(0.5), ..Default::default() };
        let s = estimate_scale(&PanoCamera::Cylinder(cam), &floor_depth(&cam, 1.0, 3.0), &opts).unwrap();
        assert_eq!(s, Scale { metres_per_unit: 0.5, source: ScaleSource::Given });
    }

    #[test]
    fn equirect_floor_gives_camera_height() {
        let eq = Equirect::new(128, 64).unwrap();
        let depth = DepthMap::from_fn(128, 64, |x, y| {
            let (_, phi) = eq.pixel_to_angles(f64::from(x), f64::from(y));
            // Floor 2 units below, walls at axis distance 6.
            let h = phi.tan();
            if h > 2.0 / 6.0 { (2.0 / h) as f32 } else { 6.0 }
        });
        let s = estimate_scale(&PanoCamera::Equirect(eq), &depth, &ScaleOptions::default()).unwrap();
        assert!((s.metres_per_unit - 0.8).abs() < 1e-3, "{s}");
    }

    #[test]
    fn tilted_ground_is_rejected_for_the_median() {
        // A plane tilted 30° (a ramp) is not ground: the median fallback is used.
        let cam = Cylinder::new(64, 32, 1.0).unwrap();
        let n = DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0);
        let depth = DepthMap::from_fn(64, 32, |x, y| {
            let (theta, h) = cam.pixel_to_angles(f64::from(x), f64::from(y));
            let ray = DVec3::new(theta.sin(), h, theta.cos());
            let t = 1.0 / n.dot(ray);
            if t > 0.0 && t < 20.0 { t as f32 } else { 20.0 }
        });
        let s = estimate_scale(&PanoCamera::Cylinder(cam), &depth, &ScaleOptions::default()).unwrap();
        assert!(matches!(s.source, ScaleSource::Median { .. }), "{s}");
        let median = f64::from(depth.median().unwrap());
        assert!((s.metres_per_unit - 4.0 / median).abs() < 1e-9);
    }

    #[test]
    fn no_valid_depth_gives_none() {
        let cam = Cylinder::new(8, 4, 1.0).unwrap();
        let depth = DepthMap::filled(8, 4, f32::NAN);
        assert!(estimate_scale(&PanoCamera::Cylinder(cam), &depth, &ScaleOptions::default()).is_none());
    }

    #[test]
    fn too_few_ground_points_fall_back() {
        // 8×4 pixels leave fewer than MIN_POINTS below 20°.
        let cam = Cylinder::new(8, 4, 1.0).unwrap();
        let s = estimate_scale(&PanoCamera::Cylinder(cam), &floor_depth(&cam, 1.0, 3.0), &ScaleOptions::default());
        assert!(matches!(s.unwrap().source, ScaleSource::Median { .. }));
    }
}
