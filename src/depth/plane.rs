//! Planes in a depth map, fitted to the points `d·(sin θ, h, cos θ)` of a band of elevations:
//! - [`fit_plane`]: any near-horizontal plane (the floor or the ground), by RANSAC refined by
//!   least squares on its inliers;
//! - [`fit_plane_along`]: a plane of a given normal (the ceiling, parallel to the floor), by the
//!   densest window of the points' distances along that normal.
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

/// Inlier band of the ground fit, relative to the plane's distance: 5% of the camera height
/// (8 cm at 1.6 m) absorbs depth noise but not kerbs, cars or furniture.
const GROUND_INLIER_REL: f64 = 0.05;

/// Inlier band of the ceiling fit, relative to its distance. Twice the ground's: a ceiling is
/// seen at grazing angles towards the band's top, where the network's depth is noisier than on
/// the floor under it. On the real interiors of `scripts/real-previews.sh` (models v2.4 and v2.5)
/// a ceiling parallel to the floor holds 23–54% of the points at 5% but 38–85% at 10%, while
/// the outdoor photos' best "ceiling" (the sky) stays beyond [`super::sphere::MAX_CEILING_RATIO`].
const CEILING_INLIER_REL: f64 = 0.10;

/// The fitted plane must explain at least this fraction of the candidate points, so a scene
/// with no visible ground (a ceiling-high foreground, a drone shot) falls back to the median.
const MIN_INLIER_FRACTION: f64 = 0.3;

/// Largest distance of [`fit_plane_along`]'s inliers' depth slope (`ln d` against `ln(n·r)`)
/// from a plane's −1. A window of distances along the normal also holds a surface at one
/// distance all round (slope 0) over the few rows where `n·r` varies by ±10%; halfway between
/// tells the two apart: the ceilings of the five interiors of `scripts/real-previews.sh` lie
/// within ±0.12 of −1 (models v2.4 and v2.5).
const MAX_SLOPE_ERROR: f64 = 0.5;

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
    /// Half-width of the inlier band, relative to the plane's distance.
    pub inlier_rel: f64,
}

impl PlaneSearch {
    /// The ground: points at least 20° below the horizon, a plane below.
    pub const GROUND: Self =
        Self { h_min: MIN_GROUND_H, h_max: f64::INFINITY, side: PlaneSide::Below, inlier_rel: GROUND_INLIER_REL };
    /// A ceiling: points at least 20° above the horizon (the same threshold mirrored: it leaves
    /// out walls near eye level), a plane above, with an inlier band of 10% (the ground's is 5%).
    pub const CEILING: Self =
        Self { h_min: f64::NEG_INFINITY, h_max: -MIN_GROUND_H, side: PlaneSide::Above, inlier_rel: CEILING_INLIER_REL };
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

/// Fits a near-horizontal plane to the points of `depth` (seen through `camera`, same size: a
/// depth of another size gives `None`) that `search` selects, by RANSAC: at least 64
/// candidates, evenly subsampled to at most 4096; 200 deterministic hypotheses; inliers within
/// `search.inlier_rel` of the plane's distance; the best plane refined by least squares on its
/// inliers. Accepted when it lies on `search.side`, its normal is within
/// [`MAX_GROUND_TILT_DEG`] of vertical and it holds at least 30% of the candidates; otherwise
/// `None`. The ground of the scale estimate and of the depth fill beyond
/// the network's band ([`crate::depth::sphere`]) come from here.
pub fn fit_plane(camera: &PanoCamera, depth: &DepthMap, search: &PlaneSearch) -> Option<PlaneFit> {
    fit_points(&candidates(camera, depth, search), search.side.sign(), search.inlier_rel)
}

/// Fits the plane of unit normal `normal` to the points `p` of `depth` (same size as `camera`, or
/// `None`) that `search` selects. The normal is turned to point from the camera towards
/// `search.side` (`n ↦ −n` when its Y component points the other way). With `t = normal·p`
/// each point's distance along the normal, the plane's offset is the `t` whose window
/// `|t′ − t| < r·t` (`r = search.inlier_rel`) holds the most points, refined to the median of
/// that window's points. Accepted, as [`fit_plane`]'s, when it holds at least 30% of at least
/// 64 candidates, and when its points' depth falls with the ray's slant as a plane's does
/// (`d ∝ 1/(n·r)`, the least-squares slope of `ln d` against `ln(n·r)` within 0.5 of −1), which
/// a surface at one distance all round does not.
///
/// One unknown instead of three: the ceiling of [`crate::depth::sphere`] is the floor's
/// parallel, and a room's ceiling seen from 20° up to the band's edge, mixed with the tops of
/// walls, leaves RANSAC's tilt to the noise of a few rows.
///
/// ```
/// use cylstereo::camera::{Cylinder, PanoCamera};
/// use cylstereo::depth::{PlaneSearch, fit_plane_along};
/// use cylstereo::pano::DepthMap;
/// // A ceiling 1.2 above a camera in a cylinder of ±45°, walls 3 away.
/// let cyl = Cylinder::new(64, 32, 1.0).unwrap();
/// let depth = DepthMap::from_fn(64, 32, |_, y| {
///     let h = cyl.y_to_h(f64::from(y));
///     if h < 0.0 { (1.2 / -h).min(3.0) as f32 } else { 3.0 }
/// });
/// let cam = PanoCamera::Cylinder(cyl);
/// let ceiling = fit_plane_along(&cam, &depth, &PlaneSearch::CEILING, glam::DVec3::NEG_Y).unwrap();
/// assert!((ceiling.offset - 1.2).abs() < 1e-6);
/// ```
pub fn fit_plane_along(camera: &PanoCamera, depth: &DepthMap, search: &PlaneSearch, normal: DVec3) -> Option<PlaneFit> {
    let points = candidates(camera, depth, search);
    if points.len() < MIN_POINTS {
        return None;
    }
    let normal = if normal.y * search.side.sign() < 0.0 { -normal } else { normal };
    let r = search.inlier_rel;
    // (t, axis distance d) of the points in front of the plane, by t.
    let mut td: Vec<(f64, f64)> =
        points.iter().map(|p| (normal.dot(*p), p.x.hypot(p.z))).filter(|&(t, d)| t > 0.0 && d > 0.0).collect();
    td.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    // Both ends of the window only move up as its centre does: one pass of two cursors.
    let (mut lo, mut hi) = (0, 0);
    let mut best = (0, 0);
    for &(c, _) in &td {
        while td[lo].0 <= c * (1.0 - r) {
            lo += 1;
        }
        while hi < td.len() && td[hi].0 < c * (1.0 + r) {
            hi += 1;
        }
        if hi - lo > best.1 - best.0 {
            best = (lo, hi);
        }
    }
    let (lo, hi) = best;
    let fraction = (hi - lo) as f64 / points.len() as f64;
    let falls_as_a_plane = (depth_slope(&td[lo..hi]) + 1.0).abs() <= MAX_SLOPE_ERROR;
    (fraction >= MIN_INLIER_FRACTION && falls_as_a_plane).then(|| PlaneFit {
        normal,
        offset: td[(lo + hi) / 2].0,
        inlier_fraction: fraction,
    })
}

/// The least-squares slope of `ln d` against `ln(t/d)` over points `(t, d)` (`t/d = n·r`, the
/// ray's component along the normal): −1 on a plane (`d = t/(n·r)`), 0 on a surface at one
/// distance all round; NaN when every point has the same `t/d`.
fn depth_slope(td: &[(f64, f64)]) -> f64 {
    let n = td.len() as f64;
    let xy: Vec<(f64, f64)> = td.iter().map(|&(t, d)| ((t / d).ln(), d.ln())).collect();
    let (mx, my) = xy.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let (sxy, sxx) = xy.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + (x - mx) * (y - my), b + (x - mx) * (x - mx)));
    sxy / sxx
}

/// The rows of `depth` (seen through `camera`) with a finite `h` in `[h_min, h_max]`, with their
/// `h`, top to bottom.
pub(super) fn rows_between<'a>(
    camera: &PanoCamera,
    depth: &'a DepthMap,
    h_min: f64,
    h_max: f64,
) -> impl Iterator<Item = (f64, &'a [f32])> {
    depth
        .data
        .chunks_exact(depth.width.max(1) as usize)
        .enumerate()
        .map(|(y, row)| (camera.pixel_to_theta_h(0.0, y as f64).1, row))
        .filter(move |&(h, _)| h.is_finite() && h >= h_min && h <= h_max)
}

/// Points of valid depth with `h ∈ [search.h_min, search.h_max]`, row-major, evenly subsampled
/// to at most [`MAX_POINTS`] (every `stride`-th); none when `depth` and `camera` differ in size
/// (a pixel's ray would be another pixel's). θ depends only on the column and h only on the
/// row in both projections, so each is computed once; the rows are counted first, so only the
/// points kept are ever built.
fn candidates(camera: &PanoCamera, depth: &DepthMap, search: &PlaneSearch) -> Vec<DVec3> {
    let (w, h) = camera.size();
    if (w, h) != (depth.width, depth.height) {
        return Vec::new();
    }
    let valid = |d: f32| d.is_finite() && d > 0.0;
    let rows: Vec<(f64, &[f32])> = rows_between(camera, depth, search.h_min, search.h_max).collect();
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
/// above; inliers lie within `inlier_rel` of the plane's distance. Returns the accepted plane or `None`.
fn fit_points(points: &[DVec3], sign: f64, inlier_rel: f64) -> Option<PlaneFit> {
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
        let count = points.iter().filter(|p| (normal.dot(**p) - g).abs() < inlier_rel * g).count();
        if best.is_none_or(|(k, _, _)| count > k) {
            best = Some((count, normal, g));
        }
    }
    let (count, normal, g) = best?;
    let fraction = count as f64 / points.len() as f64;
    if fraction < MIN_INLIER_FRACTION {
        return None;
    }
    let inliers: Vec<DVec3> = points.iter().copied().filter(|p| (normal.dot(*p) - g).abs() < inlier_rel * g).collect();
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

    /// Exact depth on a cylinder of ±45° of a room whose floor lies `below` and ceiling `above`
    /// the camera along `up` (both planes perpendicular to it), walls at axis distance `wall`.
    fn tilted_room(cam: &Cylinder, up: DVec3, below: f64, above: f64, wall: f64) -> DepthMap {
        DepthMap::from_fn(cam.width, cam.height, |x, y| {
            let (theta, hh) = (crate::camera::x_to_theta(f64::from(x), cam.width), cam.y_to_h(f64::from(y)));
            let ray = DVec3::new(theta.sin(), hh, theta.cos());
            let along = up.dot(ray);
            let plane = if along > 0.0 { above / along } else { below / -along };
            plane.min(wall) as f32
        })
    }

    #[test]
    fn the_ceiling_along_the_floor_normal_of_a_tilted_camera_is_exact() {
        let cyl = Cylinder::new(256, 128, 1.0).unwrap();
        // The camera pitched 8° and rolled 3°: the room's "up" seen from it.
        let up = DVec3::new(3f64.to_radians().sin(), -1.0, 8f64.to_radians().sin()).normalize();
        let depth = tilted_room(&cyl, up, 1.6, 1.1, 3.5);
        let cam = PanoCamera::Cylinder(cyl);
        let exact = fit_plane_along(&cam, &depth, &PlaneSearch::CEILING, up).unwrap();
        assert!((exact.offset - 1.1).abs() < 1e-6 && exact.normal == up, "{exact:?}");
        // Along the floor RANSAC finds (its least squares pulled a little by the walls' feet).
        let floor = fit_plane(&cam, &depth, &PlaneSearch::GROUND).unwrap();
        assert!(floor.normal.dot(-up) > 0.9999 && (floor.offset - 1.6).abs() < 0.01, "{floor:?}");
        let ceiling = fit_plane_along(&cam, &depth, &PlaneSearch::CEILING, -floor.normal).unwrap();
        assert!((ceiling.offset - 1.1).abs() < 0.01, "{ceiling:?}");
    }

    #[test]
    fn a_noisy_ceiling_is_found_to_within_its_noise() {
        // ±8% multiplicative noise on the depth of a level room, inside the 10% inlier band.
        let cyl = Cylinder::new(256, 128, 1.0).unwrap();
        let mut depth = tilted_room(&cyl, DVec3::NEG_Y, 1.5, 1.2, 4.0);
        let mut rng = Rng::new(11);
        for d in &mut depth.data {
            *d *= 1.0 + 0.16 * ((rng.next_u64() % 1001) as f32 / 1000.0 - 0.5);
        }
        let cam = PanoCamera::Cylinder(cyl);
        let ceiling = fit_plane_along(&cam, &depth, &PlaneSearch::CEILING, DVec3::NEG_Y).unwrap();
        assert!((ceiling.offset - 1.2).abs() < 0.02 && ceiling.inlier_fraction > 0.5, "{ceiling:?}");
    }

    #[test]
    fn walls_without_a_ceiling_or_the_sky_give_no_plane() {
        let cyl = Cylinder::new(128, 64, 1.0).unwrap();
        // Walls at distances that change with the azimuth, 2 to 8 units: heights h·d spread wide.
        let walls = DepthMap::from_fn(128, 64, |x, _| 2.0 + 6.0 * (x as f32 / 127.0));
        let sky = DepthMap::from_fn(128, 64, |_, y| if cyl.y_to_h(f64::from(y)) < 0.0 { f32::NAN } else { 2.0 });
        let cam = PanoCamera::Cylinder(cyl);
        assert_eq!(fit_plane_along(&cam, &walls, &PlaneSearch::CEILING, DVec3::NEG_Y), None);
        assert_eq!(fit_plane_along(&cam, &sky, &PlaneSearch::CEILING, DVec3::NEG_Y), None, "no point up there");
    }

    #[test]
    fn a_surface_at_one_distance_all_round_is_no_ceiling() {
        // Depth 3 everywhere on a cylinder of ±38°: the ceiling candidates (20°–38° up) have
        // heights 3·|h|, and the densest ±10% window of them holds over a third of the points,
        // but their depth does not fall with |h| as a plane's would (slope 0, not −1).
        let cyl = Cylinder::new(128, 256, 0.785).unwrap();
        let (w, h) = (cyl.width, cyl.height);
        let ups: Vec<f64> = (0..h).map(|y| -cyl.y_to_h(f64::from(y))).filter(|u| *u >= 0.364).collect();
        let densest = ups.iter().map(|&c| ups.iter().filter(|&&u| (u - c).abs() < 0.1 * c).count()).max().unwrap();
        assert!(densest as f64 > 0.33 * ups.len() as f64, "{densest} of {}", ups.len());
        let cam = PanoCamera::Cylinder(cyl);
        assert_eq!(fit_plane_along(&cam, &DepthMap::filled(w, h, 3.0), &PlaneSearch::CEILING, DVec3::NEG_Y), None);
    }

    #[test]
    fn the_normal_is_turned_towards_the_searched_side() {
        // The level room's ceiling searched with the floor's normal (+Y, pointing down).
        let cyl = Cylinder::new(256, 128, 1.0).unwrap();
        let depth = tilted_room(&cyl, DVec3::NEG_Y, 1.5, 1.2, 4.0);
        let cam = PanoCamera::Cylinder(cyl);
        let ceiling = fit_plane_along(&cam, &depth, &PlaneSearch::CEILING, DVec3::Y).unwrap();
        assert!(ceiling.normal == DVec3::NEG_Y && (ceiling.offset - 1.2).abs() < 1e-6, "{ceiling:?}");
    }

    #[test]
    fn a_depth_of_another_size_than_the_camera_gives_no_plane() {
        // The room of the first test at half the camera's width: its columns are other rays.
        let cyl = Cylinder::new(256, 128, 1.0).unwrap();
        let room = tilted_room(&cyl, DVec3::NEG_Y, 1.5, 1.2, 4.0);
        let cam = PanoCamera::Cylinder(Cylinder::new(512, 128, 1.0).unwrap());
        assert_eq!(fit_plane(&cam, &room, &PlaneSearch::GROUND), None);
        assert_eq!(fit_plane_along(&cam, &room, &PlaneSearch::CEILING, DVec3::NEG_Y), None);
        let cam = PanoCamera::Cylinder(cyl);
        assert!(fit_plane(&cam, &room, &PlaneSearch::GROUND).is_some(), "and the same size does");
    }
}
