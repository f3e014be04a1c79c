//! The ground plane `Y = 0`: asphalt with lane markings, crossings and stop lines on the
//! streets, a field outside the town. (Blocks stand on it as raised boxes and hide the rest.)

use super::material::Rgb;
use super::pattern::{fbm, mix, pulse, scale};
use super::primitive::Footprint;
use super::route::StreetGrid;

/// Width of painted lines (m).
const LINE: f64 = 0.15;
/// Lane width (m) of the two driving lanes; the rest up to the kerb is the parking lane.
pub const LANE_WIDTH: f64 = 3.5;
/// Zebra crossing: starts this far past the crossing street's kerb and is this long (m).
const CROSSING: (f64, f64) = (0.8, 3.0);
/// Stop line distance past the crossing's far edge (m).
const STOP_LINE: f64 = 0.6;

/// Colours of a town's ground.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadStyle {
    /// Asphalt.
    pub asphalt: Rgb,
    /// Paint of the centre line.
    pub centre_paint: Rgb,
    /// Paint of the other markings.
    pub paint: Rgb,
    /// Outside the town.
    pub field: Rgb,
    /// Noise salt.
    pub salt: u64,
}

fn nearest(values: &[f64], v: f64) -> f64 {
    let i = values.partition_point(|&a| a < v);
    let mut best = f64::INFINITY;
    for k in [i.wrapping_sub(1), i] {
        if let Some(&a) = values.get(k)
            && (v - a).abs() < best.abs()
        {
            best = v - a;
        }
    }
    best
}

/// Albedo of the ground at `(x, z)` with footprint `fw` (m).
pub fn ground_albedo(grid: &StreetGrid, style: &RoadStyle, extent: &Footprint, x: f64, z: f64, fw: f64) -> Rgb {
    let inside = x >= extent[0] && x <= extent[2] && z >= extent[1] && z <= extent[3];
    if !inside {
        return scale(style.field, 1.0 + 0.3 * fbm(style.salt + 9, x, z, 6.0, 6, fw));
    }
    let asphalt = scale(style.asphalt, 1.0 + 0.25 * fbm(style.salt, x, z, 3.0, 7, fw));
    let hw = 0.5 * grid.road_width;
    let (dx, dz) = (nearest(&grid.xs, x), nearest(&grid.zs, z));
    let (in_ns, in_ew) = (dx.abs() < hw, dz.abs() < hw);
    // Across = offset from the street's centre line, along = distance past the crossing
    // street's kerb; `approach` is the side of `across` whose traffic drives towards it.
    let (across, along, along_coord, approach) = match (in_ns, in_ew) {
        (true, false) => (dx, dz.abs() - hw, z, if dz < 0.0 { 1.0 } else { -1.0 }),
        (false, true) => (dz, dx.abs() - hw, x, if dx < 0.0 { -1.0 } else { 1.0 }),
        _ => return asphalt,
    };
    let a = across.abs();
    // Every marking is a product of box-filtered windows, so its edges are as smooth as its
    // stripes and look alike from every frame.
    let (zebra_from, zebra_to) = (CROSSING.0, CROSSING.0 + CROSSING.1);
    let stop_from = zebra_to + STOP_LINE;
    let lines_from = stop_from + 0.4;
    // Zebra stripes 0.5 m wide every metre across the driving lanes.
    let zebra =
        window(along, zebra_from, zebra_to, fw) * window(a, 0.0, LANE_WIDTH, fw) * pulse(across + 0.25, 1.0, 0.5, fw);
    // A 0.4 m stop line across the lane that approaches the crossing.
    let stop = window(along, stop_from, lines_from, fw) * window(across * approach, 0.0, LANE_WIDTH, fw);
    // Past the stop line: dashed centre line (3 m dash, 3 m gap), solid line at each parking lane.
    let lines = window(along, lines_from, f64::INFINITY, fw);
    let centre = lines * window(across, -0.5 * LINE, 0.5 * LINE, fw) * pulse(along_coord, 6.0, 0.5, fw);
    let edge = lines * window(a, LANE_WIDTH, LANE_WIDTH + LINE, fw);
    let white = mix(asphalt, style.paint, 0.9 * (zebra + stop + edge).min(1.0));
    mix(white, style.centre_paint, 0.9 * centre)
}

/// Box-filtered indicator of `[lo, hi]` over `[x − fw/2, x + fw/2]`: the covered share in `[0, 1]`.
fn window(x: f64, lo: f64, hi: f64, fw: f64) -> f64 {
    // Below this footprint the filter is a point sample (avoids 0/0).
    if fw < 1e-9 {
        return if x >= lo && x < hi { 1.0 } else { 0.0 };
    }
    let (a, b) = ((x - 0.5 * fw).max(lo), (x + 0.5 * fw).min(hi));
    ((b - a) / fw).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markings_on_streets_only() {
        let grid = StreetGrid { xs: vec![50.0], zs: vec![50.0], road_width: 12.0 };
        let style = RoadStyle {
            asphalt: [0.08; 3],
            centre_paint: [0.8, 0.7, 0.1],
            paint: [0.8; 3],
            field: [0.2, 0.3, 0.1],
            salt: 1,
        };
        let ext = [0.0, 0.0, 100.0, 100.0];
        // A point on the centre line's dash, far from the junction.
        let on = ground_albedo(&grid, &style, &ext, 50.0, 1.5, 0.0);
        let off = ground_albedo(&grid, &style, &ext, 52.0, 1.5, 0.0);
        assert!(on[0] > 0.5 && off[0] < 0.2, "{on:?} {off:?}");
        assert_eq!(nearest(&[1.0, 5.0], 4.0), -1.0);
        // Half-way across the stop line's near edge, with a footprint, the paint is half on.
        assert!((window(1.0, 1.0, 2.0, 0.5) - 0.5).abs() < 1e-12);
        assert_eq!(window(0.0, 1.0, f64::INFINITY, 0.1), 0.0);
    }
}
