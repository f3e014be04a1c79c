//! Metric scale of a depth map whose units are unknown (learned depth has no scale).
//!
//! Stereo needs metres: the eyes sit `ipd / 2` metres from the centre, so the scene must be in
//! metres too. The scale `s` (metres per depth unit) comes, in order of preference, from
//! 1. the user (`--scale`);
//! 2. the **ground plane**: points of the lower part of the view, `d·(sin θ, h, cos θ)`, are fitted
//!    with a plane by RANSAC; if it is close to horizontal (normal within
//!    [`MAX_GROUND_TILT_DEG`] of the Y axis) and below the camera, its distance `g` from the
//!    centre is the camera height in depth units and `s = camera_height / g`;
//! 3. the **median depth** fallback: `s = median_distance / median(d)`.
//!
//! The plane fit itself ([`fit_plane`]) takes any elevation range and side ([`PlaneSearch`]):
//! the depth fill beyond the network's band uses it for the ground and the ceiling too.

use crate::camera::PanoCamera;
use crate::pano::DepthMap;
use crate::rng::{GOLDEN, Rng};
use glam::DVec3;
use rayon::prelude::*;

/// Largest tilt of an accepted ground plane from horizontal. Handheld and helmet cameras are
/// levelled to a few degrees; 15° still rejects walls and ramps (those tilt ≥ 30°).
pub const MAX_GROUND_TILT_DEG: f64 = 15.0;

/// Candidate ground points must lie this far below the horizon (h = tan of the depression
/// angle): 20° down keeps most of the floor of a room or a street while leaving out walls seen
/// near eye level.
const MIN_GROUND_H: f64 = 0.364;

/// Inlier band of the plane fit, relative to the plane's distance: 5% of the camera height
/// (8 cm at 1.6 m) absorbs depth noise but not kerbs, cars or furniture.
const INLIER_REL: f64 = 0.05;

/// The fitted plane must explain at least this fraction of the candidate points, so a scene
/// with no visible ground (a ceiling-high foreground, a drone shot) falls back to the median.
const MIN_INLIER_FRACTION: f64 = 0.3;

/// Fewest candidate points for a fit: below this a "plane" is noise.
const MIN_POINTS: usize = 64;

/// Candidates are subsampled to at most this many points: RANSAC's cost is linear in it, and
/// a few thousand points pin a plane far below the depth noise.
const MAX_POINTS: usize = 4096;

/// RANSAC hypotheses: with ≥ 30% inliers, 200 triples miss an all-inlier triple with
/// probability (1 − 0.3³)²⁰⁰ ≈ 0.4%.
const RANSAC_ITERS: usize = 200;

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

/// Which side of the camera a fitted plane lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaneSide {
    /// Below the camera (a floor or the ground): normal towards +Y (Y points down).
    Below,
    /// Above the camera (a ceiling): normal towards −Y.
    Above,
}

impl PlaneSide {
    /// Sign of the Y axis pointing from the camera towards this side.
    fn sign(self) -> f64 {
        match self {
            Self::Below => 1.0,
            Self::Above => -1.0,
        }
    }
}

/// Where to look for a near-horizontal plane: the candidate points are the pixels of valid
/// depth whose `h = tan(elevation)` (positive below the horizon) lies in `[h_min, h_max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneSearch {
    /// Lowest `h` of a candidate point.
    pub h_min: f64,
    /// Highest `h` of a candidate point.
    pub h_max: f64,
    /// The side of the camera the plane must lie on.
    pub side: PlaneSide,
}

impl PlaneSearch {
    /// The ground: points at least 20° below the horizon, a plane below.
    pub const GROUND: Self = Self { h_min: MIN_GROUND_H, h_max: f64::INFINITY, side: PlaneSide::Below };
    /// A ceiling: points at least 20° above the horizon (the same threshold mirrored: it leaves
    /// out walls near eye level), a plane above.
    pub const CEILING: Self = Self { h_min: f64::NEG_INFINITY, h_max: -MIN_GROUND_H, side: PlaneSide::Above };
}

/// A fitted plane `normal · p = offset` in the camera frame, `normal` a unit vector pointing from
/// the camera towards the plane (so `offset > 0` is the camera's distance from it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// Unit normal, pointing away from the camera.
    pub normal: DVec3,
    /// Distance from the camera to the plane, depth units.
    pub offset: f64,
    /// Fraction of the candidate points within the inlier band.
    pub inlier_fraction: f64,
}

/// Fits a near-horizontal plane to the points of `depth` (seen through `camera`, same size) that
/// `search` selects, by RANSAC: at least 64 candidates, evenly subsampled to at most 4096; 200
/// deterministic hypotheses; inliers within 5% of the plane's distance; the best plane refined by
/// least squares on its inliers. Accepted when it lies on `search.side`, its normal is within
/// [`MAX_GROUND_TILT_DEG`] of vertical and it holds at least 30% of the candidates; otherwise
/// `None`. The ground of the scale estimate and the planes of the depth fill beyond the
/// network's band ([`crate::depth::sphere`]) both come from here.
pub fn fit_plane(camera: &PanoCamera, depth: &DepthMap, search: &PlaneSearch) -> Option<PlaneFit> {
    fit_points(&candidates(camera, depth, search), search.side.sign())
}

/// Points of valid depth with `h ∈ [search.h_min, search.h_max]`, row-major, evenly subsampled
/// to at most [`MAX_POINTS`] (every `stride`-th). θ depends only on the column and h only on the
/// row in both projections, so each is computed once; the rows are counted first, so only the
/// points kept are ever built.
fn candidates(camera: &PanoCamera, depth: &DepthMap, search: &PlaneSearch) -> Vec<DVec3> {
    let (w, _) = camera.size();
    let valid = |d: f32| d.is_finite() && d > 0.0;
    let rows: Vec<(f64, &[f32])> = depth
        .data
        .chunks_exact(w as usize)
        .enumerate()
        .map(|(y, row)| (camera.pixel_to_theta_h(0.0, y as f64).1, row))
        .filter(|&(hh, _)| hh.is_finite() && hh >= search.h_min && hh <= search.h_max)
        .collect();
    let counts: Vec<usize> = rows.par_iter().map(|(_, row)| row.iter().filter(|&&d| valid(d)).count()).collect();
    let stride = counts.iter().sum::<usize>().div_ceil(MAX_POINTS).max(1);
    let starts: Vec<usize> = counts.iter().scan(0, |acc, &n| Some(std::mem::replace(acc, *acc + n))).collect();
    let columns: Vec<(f64, f64)> = (0..w)
        .map(|x| {
            let theta = camera.pixel_to_theta_h(f64::from(x), 0.0).0;
            (theta.sin(), theta.cos())
        })
        .collect();
    let picked: Vec<Vec<DVec3>> = rows
        .par_iter()
        .zip(&starts)
        .map(|(&(hh, row), &start)| {
            // The row's k-th valid point is point `start + k` of the whole list.
            let first = (stride - start % stride) % stride;
            row.iter()
                .zip(&columns)
                .filter(|&(&d, _)| valid(d))
                .skip(first)
                .step_by(stride)
                .map(|(&d, &(s, c))| f64::from(d) * DVec3::new(s, hh, c))
                .collect()
        })
        .collect();
    picked.concat()
}

/// RANSAC plane fit: the plane through three sample points with the most inliers, refined by
/// least squares on them. `sign` is +1 for a plane below the camera (normal towards +Y), −1
/// above. Returns the accepted plane or `None`.
fn fit_points(points: &[DVec3], sign: f64) -> Option<PlaneFit> {
    if points.len() < MIN_POINTS {
        return None;
    }
    let n = points.len() as u64;
    // Deterministic sampling so a photo always gets the same scale.
    let mut rng = Rng::new(GOLDEN);
    let mut next = || (rng.next_u64() % n) as usize;
    let max_tilt_cos = MAX_GROUND_TILT_DEG.to_radians().cos();
    let mut best: Option<(usize, DVec3, f64)> = None;
    for _ in 0..RANSAC_ITERS {
        let (a, b, c) = (points[next()], points[next()], points[next()]);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        // On the chosen side: plane n·p = g with n pointing towards it (sign·Y) and g > 0.
        let normal = if normal.y * sign < 0.0 { -normal } else { normal };
        let g = normal.dot(a);
        if normal.y * sign < max_tilt_cos || g <= 0.0 {
            continue;
        }
        let count = points.iter().filter(|p| (normal.dot(**p) - g).abs() < INLIER_REL * g).count();
        if best.is_none_or(|(k, _, _)| count > k) {
            best = Some((count, normal, g));
        }
    }
    let (count, normal, g) = best?;
    let fraction = count as f64 / points.len() as f64;
    if fraction < MIN_INLIER_FRACTION {
        return None;
    }
    let inliers: Vec<DVec3> = points.iter().copied().filter(|p| (normal.dot(*p) - g).abs() < INLIER_REL * g).collect();
    let (normal, g) = refine_plane(&inliers, sign).unwrap_or((normal, g));
    (normal.y * sign >= max_tilt_cos && g > 0.0).then_some(PlaneFit { normal, offset: g, inlier_fraction: fraction })
}

/// Least-squares plane through `points`: the normal is the eigenvector of the smallest
/// eigenvalue of their covariance (found by inverse power iteration), oriented towards `sign`·Y;
/// returns `(normal, distance)`.
fn refine_plane(points: &[DVec3], sign: f64) -> Option<(DVec3, f64)> {
    if points.len() < 3 {
        return None;
    }
    let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let mut cov = glam::DMat3::ZERO;
    for p in points {
        let q = *p - mean;
        cov += glam::DMat3::from_cols(q * q.x, q * q.y, q * q.z);
    }
    // Shift slightly so a perfectly planar set (smallest eigenvalue 0) stays invertible.
    let shift = 1e-9 * cov.x_axis.x.max(cov.y_axis.y).max(cov.z_axis.z).max(1e-12);
    let inv = (cov + glam::DMat3::from_diagonal(DVec3::splat(shift))).inverse();
    if !inv.is_finite() {
        return None;
    }
    let mut v = DVec3::Y;
    for _ in 0..32 {
        v = (inv * v).normalize_or_zero();
    }
    let v = if v.y * sign < 0.0 { -v } else { v };
    (v != DVec3::ZERO).then(|| (v, v.dot(mean)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Cylinder, Equirect};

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
    fn a_ceiling_is_fitted_above_and_a_floor_below() {
        // Floor 1.5 below, ceiling 1.0 above, walls at 4.
        let cam = Cylinder::new(128, 64, 1.0).unwrap();
        let depth = DepthMap::from_fn(128, 64, |_, y| {
            let h = cam.y_to_h(f64::from(y));
            (if h > 0.0 { 1.5 / h } else { 1.0 / -h }).min(4.0) as f32
        });
        let cam = PanoCamera::Cylinder(cam);
        let ceiling = fit_plane(&cam, &depth, &PlaneSearch::CEILING).unwrap();
        assert!((ceiling.offset - 1.0).abs() < 1e-6 && ceiling.normal.y < -0.9999, "{ceiling:?}");
        let floor = fit_plane(&cam, &depth, &PlaneSearch::GROUND).unwrap();
        assert!((floor.offset - 1.5).abs() < 1e-6 && floor.normal.y > 0.9999, "{floor:?}");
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
