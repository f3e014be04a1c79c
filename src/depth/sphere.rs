//! Depth over the whole sphere: planes beyond the network's band.
//!
//! The network sees only its cylinder's band `|h| ≤ h_max` (±63° for the bundled model), so the
//! rows of an equirectangular panorama towards the poles come back NaN. [`fill_beyond_band`]
//! gives them the depth of planes fitted to the band's own depth:
//! - below the horizon the **ground** or floor, by the RANSAC of the metric scale
//!   ([`super::fit_plane`], [`PlaneSearch::GROUND`]: points ≥ 20° down), or when none fits the
//!   level floor that continues the band's bottom edge ([`edge_floor`]): there is always
//!   something below the camera;
//! - above it a **ceiling** ([`PlaneSearch::CEILING`]: points ≥ 20° up, the top of the band),
//!   when one fits ([`super::fit_plane_along`]: the plane parallel to the ground, or level when
//!   there is none, holding ≥ 30% of the points within 10% of its distance, at most
//!   [`MAX_CEILING_RATIO`] times as far up as the ground is down);
//! - above it without a ceiling (outdoors), **walls**: each column's top edge of the band
//!   continued upwards as a vertical surface ([`Walls`]: a façade, a trunk, a hedge), up to
//!   [`WALL_TOP_DEG`], where the band's top is not the sky (nearer than [`SKY_RATIO`] times the
//!   floor's distance); over the sky's columns, and above the walls, the sky stays NaN
//!   (infinitely far).
//!
//! A plane is `n·p = c` (`n` a unit normal pointing from the camera towards it, `c > 0`). The
//! ray of a pixel scaled to unit axis distance, `r = (sin θ, h, cos θ)`, meets it at `p = d·r`:
//!
//! ```text
//! d_plane = c / (n·r)        (no depth when n·r ≤ 0: parallel to the plane, or it is behind)
//! ```
//!
//! which is directly the axis distance `d` a depth map holds. A wall keeps its column's axis
//! distance: `d = d_wall(x)` for every row above the band up to [`WALL_TOP_DEG`].
//!
//! **Blend.** The network's depth and the plane's disagree at the band's edge, so the network's
//! is cross-faded into the plane's inside the band, in disparity, over the outer
//! [`BLEND_FRACTION`] (10%) of the band's height `2·h_max` on each side:
//!
//! ```text
//! t = clamp((h_max − |h|) / (2·BLEND_FRACTION·h_max), 0, 1),   w = t²·(3 − 2t)
//! 1/d = w / d_net + (1 − w) / d_plane
//! ```
//!
//! `w` is 1 in the inner 80% of the band (the network's depth, untouched), falls smoothly (C¹)
//! to 0 at the edge, and is 0 beyond it, where `d = d_plane`: the output is continuous across
//! the edge. Where a pixel has no plane depth (no plane fitted on its side, or its ray misses the
//! plane) the network's depth, or NaN beyond the band, is kept; where it has no network depth
//! (beyond the band, or a straddling row the network left NaN), the plane's depth is used.
//!
//! The fill is one pass of per-pixel arithmetic, in parallel over rows.

use super::plane::{PlaneFit, PlaneSearch, PlaneSide, fit_plane, fit_plane_along, rows_between};
use crate::camera::PanoCamera;
use crate::pano::DepthMap;
use glam::DVec3;
use rayon::prelude::*;

/// Half-height of the cross-fade at each edge of the band, as a fraction of the band's height:
/// 10% of a 64-row network band is 6 network rows (±3.6° at h_max = 1), wide enough that the
/// change from network to plane is gradual rather than a visible kink, narrow enough to keep
/// 80% of the band as the network saw it.
pub const BLEND_FRACTION: f64 = 0.1;

/// A ceiling is kept only if it is at most this many times as far above the camera as the
/// ground is below it: a hand-held camera at 1.6 m under a ceiling of up to 8 m (a hall) is
/// within 4×, while a "ceiling" 7× the camera height up is a sky the network gave a depth
/// (model v2 fitted one 10.7 units above a 1.5-unit ground on the Venice sample).
pub const MAX_CEILING_RATIO: f64 = 4.0;

/// A column's top edge of the band is the sky, not a wall, when its depth is over this many
/// times the floor's distance below the camera: 30 × 1.6 m = 48 m, which at the ±63° edge of
/// the bundled model's band is the top of something 96 m tall. It sits in a gap of the
/// network's outputs: its sky (trained at 79 m over a 1.6 m camera) comes out past 40× on the
/// held-out worlds and at 75–90× on the Venice sample, while 96% of the held-out outdoor walls
/// (canopies, trunks, façades) are within 20×.
pub const SKY_RATIO: f64 = 30.0;

/// Walls go up to this elevation (degrees), then the sky: a vertical surface continued to the
/// zenith would be infinitely tall (its depth along the ray is `d·√(1 + h²)`, 3.9·d here), and
/// at 75° the default pole merge has taken the stereo away
/// ([`crate::camera::DEFAULT_MERGE_TO_DEG`]).
pub const WALL_TOP_DEG: f64 = 75.0;

/// Why the fill could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FillError {
    /// The depth map is not the camera's size.
    #[error("depth map is {dw}x{dh} but its camera is {cw}x{ch}")]
    Size {
        /// Depth width.
        dw: u32,
        /// Depth height.
        dh: u32,
        /// Camera width.
        cw: u32,
        /// Camera height.
        ch: u32,
    },
    /// The band's `h_max` is not a positive finite number.
    #[error("the network band's h_max must be positive and finite (got {0})")]
    BandHMax(f64),
    /// The walls were fitted to a map of another width.
    #[error("walls fitted to {columns} columns cannot fill a map {width} wide")]
    WallColumns {
        /// Columns of the walls.
        columns: usize,
        /// Width of the map.
        width: u32,
    },
}

/// The planes that fill the depth beyond the band.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SpherePlanes {
    /// The ground or floor, below the camera, when one fits (also the metric scale's).
    pub ground: Option<PlaneFit>,
    /// A ceiling above the camera (none outdoors).
    pub ceiling: Option<PlaneFit>,
    /// Without a fitted ground, the level floor that continues the band's bottom edge
    /// ([`edge_floor`]): below the camera there is always something, and infinity there is a
    /// tear at the band's edge.
    pub edge_floor: Option<PlaneFit>,
    /// Without a ceiling, the walls that continue the band's top edge upwards (`None` with
    /// neither a ground nor an edge floor to tell the sky by).
    pub walls: Option<Walls>,
}

/// The band's top edge continued upwards as vertical surfaces, one per column.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Walls {
    /// Axis distance of each column's wall (depth units), NaN where the band's top is the sky.
    pub depth: Vec<f32>,
}

impl Walls {
    /// Each column's median depth over the band's upper cross-fade rows,
    /// `h ∈ [−band_h_max, −(1 − 2·BLEND_FRACTION)·band_h_max]` (where the fill takes over from
    /// the network, so a wall goes on without a step); NaN (sky) when that median is over
    /// [`SKY_RATIO`]` · floor`, or the column has no valid depth there.
    ///
    /// ```
    /// use cylstereo::camera::{Cylinder, PanoCamera};
    /// use cylstereo::depth::Walls;
    /// use cylstereo::pano::DepthMap;
    /// // A façade 5 units away on the left half, sky 100 away on the right, floor 1 below.
    /// let cam = PanoCamera::Cylinder(Cylinder::new(8, 10, 1.0).unwrap());
    /// let depth = DepthMap::from_fn(8, 10, |x, _| if x < 4 { 5.0 } else { 100.0 });
    /// let walls = Walls::fit(&cam, &depth, 1.0, 1.0);
    /// assert_eq!(walls.depth[..4], [5.0; 4]);
    /// assert!(walls.depth[4..].iter().all(|d| d.is_nan()));
    /// ```
    pub fn fit(camera: &PanoCamera, depth: &DepthMap, band_h_max: f64, floor: f64) -> Self {
        let rows: Vec<&[f32]> =
            cross_fade_rows(camera, depth, band_h_max, PlaneSide::Above).map(|(_, row)| row).collect();
        let depth = (0..depth.width as usize)
            .map(|x| {
                let mut column: Vec<f32> =
                    rows.iter().map(|row| row[x]).filter(|d| d.is_finite() && *d > 0.0).collect();
                if column.is_empty() {
                    return f32::NAN;
                }
                let mid = column.len() / 2;
                let median = *column.select_nth_unstable_by(mid, f32::total_cmp).1;
                if f64::from(median) > SKY_RATIO * floor { f32::NAN } else { median }
            })
            .collect();
        Self { depth }
    }

    /// Share of the columns with a wall.
    pub fn coverage(&self) -> f64 {
        self.depth.iter().filter(|d| d.is_finite()).count() as f64 / self.depth.len().max(1) as f64
    }
}

/// What fills one side of the horizon.
enum Fill<'a> {
    Plane(&'a PlaneFit),
    Walls(&'a Walls),
}

impl SpherePlanes {
    /// Fits the ground and the ceiling to `depth` (seen through `camera`, same size): the
    /// network's depth, NaN beyond its band `|h| ≤ band_h_max`.
    ///
    /// The ceiling is parallel to the ground (a room's floor and ceiling are; the ground's tilt
    /// is the camera's), or level without a ground. A ceiling more than [`MAX_CEILING_RATIO`]
    /// times as far above as the ground (or the edge floor) is below is dropped (the sky stays
    /// NaN).
    pub fn fit(camera: &PanoCamera, depth: &DepthMap, band_h_max: f64) -> Self {
        let ground = fit_plane(camera, depth, &PlaneSearch::GROUND);
        let edge_floor = if ground.is_none() { edge_floor(camera, depth, band_h_max) } else { None };
        let up = ground.map_or(DVec3::NEG_Y, |g| -g.normal);
        let floor = ground.or(edge_floor);
        let ceiling = fit_plane_along(camera, depth, &PlaneSearch::CEILING, up)
            .filter(|c| floor.is_none_or(|g| c.offset <= MAX_CEILING_RATIO * g.offset));
        let walls = match (ceiling, floor) {
            (None, Some(f)) => Some(Walls::fit(camera, depth, band_h_max, f.offset)),
            _ => None,
        };
        Self { ground, ceiling, edge_floor, walls }
    }

    /// The plane on the side of `h`: the ground (or the edge floor) below the horizon
    /// (`h > 0`), the ceiling above.
    pub fn on_side_of(&self, h: f64) -> Option<&PlaneFit> {
        if h > 0.0 {
            self.ground.as_ref().or(self.edge_floor.as_ref())
        } else if h < 0.0 {
            self.ceiling.as_ref()
        } else {
            None
        }
    }

    /// What fills row `h`: the plane on its side, or above the horizon without a ceiling the
    /// walls, up to [`WALL_TOP_DEG`].
    fn fill_at(&self, h: f64) -> Option<Fill<'_>> {
        match (self.on_side_of(h), &self.walls) {
            (Some(p), _) => Some(Fill::Plane(p)),
            (None, Some(w)) if h < 0.0 && -h <= WALL_TOP_DEG.to_radians().tan() => Some(Fill::Walls(w)),
            _ => None,
        }
    }

    /// The planes as JSON (`null` for a missing one): normal, offset (depth units), tilt from
    /// horizontal (degrees) and inlier fraction.
    pub fn to_json(&self) -> serde_json::Value {
        let plane = |p: &Option<PlaneFit>| {
            p.map(|p| {
                serde_json::json!({
                    "normal": p.normal.to_array(),
                    "distance": p.offset,
                    "tilt_deg": tilt_deg(&p),
                    "inlier_fraction": p.inlier_fraction,
                })
            })
        };
        serde_json::json!({
            "ground": plane(&self.ground),
            "ceiling": plane(&self.ceiling),
            "edge_floor": plane(&self.edge_floor),
            "walls": self.walls.as_ref().map(|w| serde_json::json!({
                "column_fraction": w.coverage(),
                "top_deg": WALL_TOP_DEG,
            })),
        })
    }
}

/// Angle between a plane and the horizontal, degrees.
fn tilt_deg(p: &PlaneFit) -> f64 {
    p.normal.y.abs().clamp(0.0, 1.0).acos().to_degrees()
}

impl std::fmt::Display for SpherePlanes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let plane = |f: &mut std::fmt::Formatter<'_>, name: &str, where_: &str, p: &Option<PlaneFit>| match p {
            Some(p) => write!(
                f,
                "{name} plane {:.3} units {where_} (tilt {:.1}°, {:.0}% of points fit)",
                p.offset,
                tilt_deg(p),
                p.inlier_fraction * 100.0
            ),
            None => write!(f, "no {name} plane"),
        };
        plane(f, "ground", "below", &self.ground)?;
        if let Some(e) = &self.edge_floor {
            write!(f, " (below the band: a level floor {:.3} units down, from its bottom rows)", e.offset)?;
        }
        f.write_str(", ")?;
        plane(f, "ceiling", "above", &self.ceiling)?;
        match (&self.ceiling, &self.walls) {
            (Some(_), _) => {}
            (None, Some(w)) if w.coverage() > 0.0 => write!(
                f,
                " (above the band: walls over {:.0}% of the columns up to {WALL_TOP_DEG}°, sky elsewhere)",
                w.coverage() * 100.0
            )?,
            (None, _) => f.write_str(" (sky: no depth above the band)")?,
        }
        Ok(())
    }
}

/// The level floor (normal `+Y`) at the median height `h·d` of the valid points of `depth` in
/// the band's lower cross-fade rows, `h ∈ [(1 − 2·BLEND_FRACTION)·band_h_max, band_h_max]`: the
/// plane that meets the network's depth where the fill takes over from it, so the floor goes on
/// without a step when no plane holds enough of the points (an uneven forest floor, a corridor
/// whose walls hide most of it). Its `inlier_fraction` is the share of those points within 10%
/// of it. `None` with fewer than 64 such points.
pub fn edge_floor(camera: &PanoCamera, depth: &DepthMap, band_h_max: f64) -> Option<PlaneFit> {
    let mut heights: Vec<f64> = cross_fade_rows(camera, depth, band_h_max, PlaneSide::Below)
        .flat_map(|(h, row)| row.iter().filter(|d| d.is_finite() && **d > 0.0).map(move |&d| h * f64::from(d)))
        .collect();
    if heights.len() < 64 {
        return None;
    }
    let mid = heights.len() / 2;
    let offset = *heights.select_nth_unstable_by(mid, f64::total_cmp).1;
    let near = heights.iter().filter(|t| (*t - offset).abs() < 0.1 * offset).count();
    Some(PlaneFit { normal: DVec3::Y, offset, inlier_fraction: near as f64 / heights.len() as f64 })
}

/// The rows of `depth` (seen through `camera`) in the band's outer cross-fade on one side,
/// `|h| ∈ [(1 − 2·BLEND_FRACTION)·band_h_max, band_h_max]` below the horizon (`h > 0`) or above
/// it, with their `h`: where [`network_weight`] falls to 0 and the fill takes over, so what
/// is fitted there goes on without a step.
fn cross_fade_rows<'a>(
    camera: &PanoCamera,
    depth: &'a DepthMap,
    band_h_max: f64,
    side: PlaneSide,
) -> impl Iterator<Item = (f64, &'a [f32])> {
    let inner = (1.0 - 2.0 * BLEND_FRACTION) * band_h_max;
    let (lo, hi) = match side {
        PlaneSide::Below => (inner, band_h_max),
        PlaneSide::Above => (-band_h_max, -inner),
    };
    rows_between(camera, depth, lo, hi)
}

/// Axis distance at which the ray `r = (sin θ, h, cos θ)` meets `plane`: `c / (n·r)`, NaN
/// when it does not (`n·r ≤ 0`: parallel, or the plane is behind).
pub fn plane_depth(plane: &PlaneFit, ray: DVec3) -> f64 {
    let along = plane.normal.dot(ray);
    if along > 0.0 { plane.offset / along } else { f64::NAN }
}

/// Weight of the network's depth at `h` in a band `|h| ≤ band_h_max`: 1 in the inner part,
/// smoothstep down to 0 over the outer [`BLEND_FRACTION`] of the band's height, 0 beyond.
pub fn network_weight(h: f64, band_h_max: f64) -> f64 {
    let t = ((band_h_max - h.abs()) / (2.0 * BLEND_FRACTION * band_h_max)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Fits [`SpherePlanes`] to `depth` (the network's, NaN beyond its band `|h| ≤ band_h_max`)
/// and fills and blends it with them in place ([`fill_with`]). Returns the planes.
pub fn fill_beyond_band(camera: &PanoCamera, depth: &mut DepthMap, band_h_max: f64) -> Result<SpherePlanes, FillError> {
    check(camera, depth, band_h_max)?;
    let planes = SpherePlanes::fit(camera, depth, band_h_max);
    fill_with(camera, depth, band_h_max, &planes)?;
    Ok(planes)
}

/// Fills `depth` (seen through `camera`) beyond the band `|h| ≤ band_h_max` with `planes` and
/// cross-fades it into them inside the band, by the formula of the [module](self) docs. Rows
/// in the inner part of the band are left bit for bit as they are.
pub fn fill_with(
    camera: &PanoCamera,
    depth: &mut DepthMap,
    band_h_max: f64,
    planes: &SpherePlanes,
) -> Result<(), FillError> {
    check(camera, depth, band_h_max)?;
    let (w, _) = camera.size();
    if let Some(walls) = planes.walls.as_ref().filter(|walls| walls.depth.len() != w as usize) {
        return Err(FillError::WallColumns { columns: walls.depth.len(), width: w });
    }
    let columns: Vec<(f64, f64)> = (0..w)
        .map(|x| {
            let theta = camera.pixel_to_theta_h(f64::from(x), 0.0).0;
            (theta.sin(), theta.cos())
        })
        .collect();
    depth.data.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
        let h = camera.pixel_to_theta_h(0.0, y as f64).1;
        let weight = network_weight(h, band_h_max);
        // Non-finite h (an equirectangular pole row, never at pixel centres) has no ray.
        let Some(fill) = planes.fill_at(h).filter(|_| weight < 1.0 && h.is_finite()) else { return };
        for (x, (d, &(s, c))) in row.iter_mut().zip(&columns).enumerate() {
            let p = match fill {
                Fill::Plane(plane) => plane_depth(plane, DVec3::new(s, h, c)),
                Fill::Walls(walls) => f64::from(walls.depth[x]),
            };
            if !(p.is_finite() && p > 0.0) {
                continue;
            }
            let net = f64::from(*d);
            *d = if weight > 0.0 && net.is_finite() && net > 0.0 {
                (weight / net + (1.0 - weight) / p).recip() as f32
            } else {
                p as f32
            };
        }
    });
    Ok(())
}

fn check(camera: &PanoCamera, depth: &DepthMap, band_h_max: f64) -> Result<(), FillError> {
    let (cw, ch) = camera.size();
    if (depth.width, depth.height) != (cw, ch) {
        return Err(FillError::Size { dw: depth.width, dh: depth.height, cw, ch });
    }
    if !(band_h_max.is_finite() && band_h_max > 0.0) {
        return Err(FillError::BandHMax(band_h_max));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Cylinder, Equirect};

    /// Exact depth of a floor `below` and a ceiling `above` the camera, NaN beyond `|h| > 1`,
    /// walls at axis distance `wall` where they come first.
    fn room(cam: &PanoCamera, below: f64, above: f64, wall: f64, band: bool) -> DepthMap {
        let (w, h) = cam.size();
        DepthMap::from_fn(w, h, |x, y| {
            let hh = cam.pixel_to_theta_h(f64::from(x), f64::from(y)).1;
            if band && hh.abs() > 1.0 {
                return f32::NAN;
            }
            let plane = if hh > 0.0 { below / hh } else { above / -hh };
            plane.min(wall) as f32
        })
    }

    #[test]
    fn weight_is_one_inside_zero_outside_and_smooth() {
        assert_eq!(network_weight(0.0, 1.0), 1.0);
        assert_eq!(network_weight(0.8, 1.0), 1.0);
        assert_eq!(network_weight(-1.0, 1.0), 0.0);
        assert_eq!(network_weight(3.0, 1.0), 0.0);
        assert!((network_weight(0.9, 1.0) - 0.5).abs() < 1e-12);
        // C¹ at both ends: the slope vanishes.
        let e = 1e-6;
        assert!((1.0 - network_weight(0.8 + e, 1.0)) < 1e-9);
        assert!(network_weight(1.0 - e, 1.0) < 1e-9);
    }

    #[test]
    fn ray_plane_depth_is_the_axis_distance() {
        let floor = PlaneFit { normal: DVec3::Y, offset: 1.6, inlier_fraction: 1.0 };
        // 45° down: the floor 1.6 below is 1.6 away along the ground.
        assert!((plane_depth(&floor, DVec3::new(0.0, 1.0, 1.0)) - 1.6).abs() < 1e-12);
        assert!(plane_depth(&floor, DVec3::new(0.0, -1.0, 1.0)).is_nan(), "behind");
        assert!(plane_depth(&floor, DVec3::new(1.0, 0.0, 0.0)).is_nan(), "parallel");
    }

    #[test]
    fn a_room_is_filled_exactly_and_the_inner_band_is_untouched() {
        let cam = PanoCamera::Equirect(Equirect::new(256, 128).unwrap());
        let truth = room(&cam, 1.5, 1.0, 100.0, false);
        let mut depth = room(&cam, 1.5, 1.0, 100.0, true);
        let before = depth.clone();
        let planes = fill_beyond_band(&cam, &mut depth, 1.0).unwrap();
        let (g, c) = (planes.ground.unwrap(), planes.ceiling.unwrap());
        assert!((g.offset - 1.5).abs() < 1e-6 && (c.offset - 1.0).abs() < 1e-6, "{planes}");
        assert!(planes.walls.is_none(), "a room with a ceiling has no walls");
        for y in 0..128 {
            let h = cam.pixel_to_theta_h(0.0, f64::from(y)).1;
            for x in 0..256 {
                let (d, t) = (depth.get(x, y), truth.get(x, y));
                if h.abs() < 0.8 {
                    assert_eq!(d.to_bits(), before.get(x, y).to_bits());
                } else {
                    assert!((d - t).abs() <= 1e-4 * t, "({x}, {y}): {d} vs {t}");
                }
            }
        }
    }

    #[test]
    fn a_ceiling_far_above_the_ground_is_the_sky() {
        let cam = PanoCamera::Equirect(Equirect::new(256, 128).unwrap());
        // A hall 4× the camera height up keeps its ceiling; a "ceiling" 5× up is dropped.
        for (above, kept) in [(4.0 * 1.5 - 1e-3, true), (5.0 * 1.5, false)] {
            let mut depth = room(&cam, 1.5, above, 100.0, true);
            let planes = fill_beyond_band(&cam, &mut depth, 1.0).unwrap();
            assert!(planes.ground.is_some(), "{planes}");
            assert_eq!(planes.ceiling.is_some(), kept, "{above}: {planes}");
        }
    }

    #[test]
    fn without_planes_the_edge_floor_continues_the_band_and_walls_go_up_to_their_top() {
        let cam = PanoCamera::Equirect(Equirect::new(128, 64).unwrap());
        let mut rng = crate::rng::Rng::new(3);
        let mut depth = DepthMap::from_fn(128, 64, |x, y| {
            let h = cam.pixel_to_theta_h(f64::from(x), f64::from(y)).1;
            if h.abs() > 1.0 { f32::NAN } else { 0.0 }
        });
        for d in depth.data.iter_mut().filter(|d| !d.is_nan()) {
            *d = 0.5 + 50.0 * (rng.next_u64() % 1000) as f32 / 1000.0;
        }
        let before = depth.clone();
        let planes = fill_beyond_band(&cam, &mut depth, 1.0).unwrap();
        assert!(planes.ground.is_none() && planes.ceiling.is_none(), "random depth has no plane: {planes}");
        let floor = planes.edge_floor.expect("an edge floor");
        assert_eq!(floor.normal, DVec3::Y);
        for y in 0..64 {
            let h = cam.pixel_to_theta_h(0.0, f64::from(y)).1;
            for x in 0..128 {
                let (d, b) = (depth.get(x, y), before.get(x, y));
                if h.abs() < 0.8 {
                    assert_eq!(d.to_bits(), b.to_bits());
                } else if h > 1.0 {
                    assert!((f64::from(d) - floor.offset / h).abs() < 1e-4 * f64::from(d), "({x}, {y}): {d}");
                } else if h < -WALL_TOP_DEG.to_radians().tan() {
                    assert!(d.is_nan(), "({x}, {y}) above the walls: {d}");
                } else if h < -1.0 {
                    // Random depth of median ~25 over an edge floor of ~20: walls, not sky.
                    let wall = planes.walls.as_ref().expect("walls").depth[x as usize];
                    assert_eq!(d.to_bits(), wall.to_bits(), "({x}, {y}) above the band");
                }
            }
        }
    }

    /// A street: a floor 1.5 below, façades at axis distance 6 on the left half of the columns
    /// (as tall as the sky), the sky (1000 away, as the network gives it) over the right half;
    /// NaN beyond `|h| > 1` when `band`.
    fn street(cam: &PanoCamera, band: bool) -> DepthMap {
        let (w, h) = cam.size();
        DepthMap::from_fn(w, h, |x, y| {
            let hh = cam.pixel_to_theta_h(f64::from(x), f64::from(y)).1;
            if band && hh.abs() > 1.0 {
                return f32::NAN;
            }
            let far = if x < w / 2 { 6.0 } else { 1000.0 };
            if hh > 0.0 { (1.5 / hh).min(far) as f32 } else { far as f32 }
        })
    }

    #[test]
    fn a_street_continues_its_facades_up_to_the_wall_top_and_leaves_the_sky() {
        let cam = PanoCamera::Equirect(Equirect::new(256, 128).unwrap());
        let truth = street(&cam, false);
        let mut depth = street(&cam, true);
        let planes = fill_beyond_band(&cam, &mut depth, 1.0).unwrap();
        assert!(planes.ceiling.is_none(), "façades and sky are no ceiling: {planes}");
        let walls = planes.walls.as_ref().expect("walls");
        assert_eq!(walls.coverage(), 0.5, "{planes}");
        assert!(planes.to_string().contains("walls over 50% of the columns"), "{planes}");
        let top = WALL_TOP_DEG.to_radians().tan();
        for y in 0..128 {
            let h = cam.pixel_to_theta_h(0.0, f64::from(y)).1;
            for x in 0..256 {
                let (d, t) = (depth.get(x, y), truth.get(x, y));
                if h < -top || (h < -1.0 && x >= 128) {
                    assert!(d.is_nan(), "({x}, {y}) sky: {d}");
                } else {
                    // The façade goes on at its distance; no step anywhere across the band edge.
                    assert!((d - t).abs() <= 1e-4 * t, "({x}, {y}): {d} vs {t}");
                }
            }
        }
    }

    #[test]
    fn a_wall_is_the_median_of_its_column_and_sky_beyond_the_ratio() {
        // Column 0's upper cross-fade rows (|h| ≥ 0.8 of a band h_max = 1: rows 0–2 of 30) hold
        // 3, 4 and 100 (a bright spot the network put far): its wall is at 4. Column 1 at
        // SKY_RATIO × the floor's 2 is still a wall, column 2 just beyond it the sky.
        let tall = PanoCamera::Cylinder(Cylinder::new(3, 30, 1.0).unwrap());
        let upper: Vec<u32> = (0..30).filter(|&y| tall.pixel_to_theta_h(0.0, f64::from(y)).1 <= -0.8).collect();
        assert_eq!(upper, vec![0, 1, 2]);
        let depth = DepthMap::from_fn(3, 30, |x, y| match (x, y) {
            (0, 0) => 3.0,
            (0, 1) => 4.0,
            (0, 2) => 100.0,
            (1, _) => (SKY_RATIO * 2.0) as f32,
            _ => (SKY_RATIO * 2.0) as f32 * 1.001,
        });
        let walls = Walls::fit(&tall, &depth, 1.0, 2.0);
        assert_eq!(walls.depth[0], 4.0);
        assert_eq!(f64::from(walls.depth[1]), SKY_RATIO * 2.0);
        assert!(walls.depth[2].is_nan());
        // The fit follows the depth map's size, whatever the camera's; walls fitted to another
        // width are refused by the fill, not read out of bounds.
        let cam6 = PanoCamera::Cylinder(Cylinder::new(6, 30, 1.0).unwrap());
        let bits = |w: &Walls| w.depth.iter().map(|d| d.to_bits()).collect::<Vec<u32>>();
        assert_eq!(bits(&Walls::fit(&cam6, &depth, 1.0, 2.0)), bits(&walls));
        let planes = SpherePlanes { walls: Some(walls), ..SpherePlanes::default() };
        let mut wide = DepthMap::filled(6, 30, 1.0);
        assert_eq!(fill_with(&cam6, &mut wide, 1.0, &planes), Err(FillError::WallColumns { columns: 3, width: 6 }));
    }

    #[test]
    fn the_edge_floor_is_the_median_height_of_the_bottom_rows() {
        // Depth 2 in the band's upper half, and below a floor 1.2 down on a third of the columns,
        // walls 0.9 away on the rest: the median height is the walls' feet's, 0.9·h.
        let cam = PanoCamera::Cylinder(Cylinder::new(300, 100, 1.0).unwrap());
        let depth = DepthMap::from_fn(300, 100, |x, y| {
            let h = cam.pixel_to_theta_h(0.0, f64::from(y)).1;
            if h <= 0.0 {
                2.0
            } else if x < 100 {
                (1.2 / h) as f32
            } else {
                (1.2 / h).min(0.9) as f32
            }
        });
        let floor = edge_floor(&cam, &depth, 1.0).unwrap();
        let heights: Vec<f64> = (0..100)
            .map(|y| cam.pixel_to_theta_h(0.0, f64::from(y)).1)
            .filter(|h| *h >= 0.8 && *h <= 1.0)
            .flat_map(|h| [1.2, 0.9 * h, 0.9 * h])
            .collect();
        let mut sorted = heights.clone();
        sorted.sort_by(f64::total_cmp);
        assert!((floor.offset - sorted[sorted.len() / 2]).abs() < 1e-6, "{floor:?}");
        // Too few points: one row of 16 columns in the lower cross-fade is no floor.
        let thin = PanoCamera::Cylinder(Cylinder::new(16, 10, 1.0).unwrap());
        assert_eq!(edge_floor(&thin, &DepthMap::filled(16, 10, 1.0), 1.0), None);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let cam = PanoCamera::Cylinder(Cylinder::new(16, 8, 1.0).unwrap());
        let mut depth = DepthMap::filled(16, 4, 1.0);
        assert!(matches!(fill_beyond_band(&cam, &mut depth, 1.0), Err(FillError::Size { .. })));
        let mut depth = DepthMap::filled(16, 8, 1.0);
        assert_eq!(fill_beyond_band(&cam, &mut depth, 0.0), Err(FillError::BandHMax(0.0)));
    }
}
