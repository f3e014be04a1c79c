//! Planes in a depth map: a RANSAC fit of the floor or the ceiling to the points
//! `d·(sin θ, h, cos θ)` of a band of elevations, refined by least squares on its inliers.
//!
//! [`crate::mesh::estimate_scale`] takes the metric scale from the ground plane's distance, and
//! [`super::fill_beyond_band`] continues the ground and ceiling beyond the network's band.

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
    use crate::camera::Cylinder;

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
}
