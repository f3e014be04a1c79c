//! Elevation bands: evaluating depth over some rows of a panorama only (e.g. the paper's ±45°
//! band, or 45–75° above and below it, where a network on a ±45° cylinder sees nothing).
//!
//! A row's elevation (angle above or below the horizon, degrees) is, for a map of height `H`:
//! * equirectangular: `|φ| = |90° − 180°·(y + 0.5)/H|`;
//! * cylindrical: `|atan h|` with `h = h_max(2(y + 0.5)/H − 1)` ([`crate::camera::Cylinder`]).
//!
//! A band keeps the rows with `min ≤ |elevation| < max`, above and below the horizon alike, or
//! on one [`Side`] of it only (row 0, the top, is above).

use crate::camera::ProjectionKind;
use std::fmt;

/// Which side of the horizon a band keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Side {
    /// Rows above and below the horizon alike.
    #[default]
    Both,
    /// Rows above the horizon only (elevation > 0: the upper half of the map).
    Above,
    /// Rows below the horizon only (elevation < 0: the lower half).
    Below,
}

/// The rows with `min_deg ≤ |elevation| < max_deg` of maps in one projection, on one side of
/// the horizon or both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElevationBand {
    /// Smallest kept elevation (degrees, ≥ 0).
    pub min_deg: f64,
    /// Elevations from this on are dropped (degrees, ≤ 90).
    pub max_deg: f64,
    /// Projection of the depth maps the band applies to.
    pub projection: ProjectionKind,
    /// Side of the horizon kept ([`Side::Both`] from [`ElevationBand::new`]).
    pub side: Side,
}

/// A band whose limits are not `0 ≤ min < max ≤ 90`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("elevation band {min}..{max}° must satisfy 0 <= min < max <= 90")]
pub struct BadBand {
    /// Lower limit (degrees).
    pub min: f64,
    /// Upper limit (degrees).
    pub max: f64,
}

impl ElevationBand {
    /// The band `min_deg ≤ |elevation| < max_deg` of maps in `projection`.
    ///
    /// ```
    /// use cylstereo::camera::ProjectionKind;
    /// use cylstereo::eval::ElevationBand;
    /// let band = ElevationBand::new(45.0, 75.0, ProjectionKind::Equirect).unwrap();
    /// // Row 0 of a 180-row map is at 89.5°, row 30 at 59.5°, row 90 at −0.5°.
    /// assert!(!band.contains_row(0, 180) && band.contains_row(30, 180) && !band.contains_row(90, 180));
    /// ```
    pub fn new(min_deg: f64, max_deg: f64, projection: ProjectionKind) -> Result<Self, BadBand> {
        if !(min_deg >= 0.0 && max_deg > min_deg && max_deg <= 90.0) {
            return Err(BadBand { min: min_deg, max: max_deg });
        }
        Ok(Self { min_deg, max_deg, projection, side: Side::Both })
    }

    /// The same band on one side of the horizon only.
    ///
    /// ```
    /// use cylstereo::camera::ProjectionKind;
    /// use cylstereo::eval::{ElevationBand, Side};
    /// let band = ElevationBand::new(45.0, 75.0, ProjectionKind::Equirect).unwrap().side(Side::Below);
    /// // Row 30 of a 180-row map is at +59.5°, row 149 at −59.5°.
    /// assert!(!band.contains_row(30, 180) && band.contains_row(149, 180));
    /// ```
    pub fn side(self, side: Side) -> Self {
        Self { side, ..self }
    }

    /// `|elevation|` (degrees) of the centre of row `y` of a map `height` rows tall.
    pub fn row_elevation_deg(&self, y: u32, height: u32) -> f64 {
        let t = (f64::from(y) + 0.5) / f64::from(height);
        match self.projection {
            ProjectionKind::Equirect => (90.0 - 180.0 * t).abs(),
            ProjectionKind::Cylinder { h_max } => (h_max * (2.0 * t - 1.0)).atan().to_degrees().abs(),
        }
    }

    /// Whether row `y` of a map `height` rows tall lies in the band. Rows in the upper half
    /// (`2y + 1 < height`) are above the horizon, in both projections.
    pub fn contains_row(&self, y: u32, height: u32) -> bool {
        let e = self.row_elevation_deg(y, height);
        let above = 2 * u64::from(y) + 1 < u64::from(height);
        let on_side = match self.side {
            Side::Both => true,
            Side::Above => above,
            Side::Below => !above,
        };
        on_side && e >= self.min_deg && e < self.max_deg
    }
}

impl fmt::Display for ElevationBand {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = match self.side {
            Side::Both => "",
            Side::Above => " above the horizon",
            Side::Below => " below the horizon",
        };
        write!(f, "{}–{}° elevation{side} ({})", self.min_deg, self.max_deg, self.projection)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equirect_rows_split_at_the_band_limits() {
        let band = ElevationBand::new(0.0, 45.0, ProjectionKind::Equirect).unwrap();
        // 8 rows: centres at ±78.75, ±56.25, ±33.75, ±11.25°.
        let kept: Vec<u32> = (0..8).filter(|&y| band.contains_row(y, 8)).collect();
        assert_eq!(kept, vec![2, 3, 4, 5]);
        let outer = ElevationBand::new(45.0, 75.0, ProjectionKind::Equirect).unwrap();
        let kept: Vec<u32> = (0..8).filter(|&y| outer.contains_row(y, 8)).collect();
        assert_eq!(kept, vec![1, 6]);
    }

    #[test]
    fn cylinder_rows_use_the_arctangent_of_h() {
        let band = ElevationBand::new(45.0, 90.0, ProjectionKind::Cylinder { h_max: 2.0 }).unwrap();
        // h = 2(2(y + 0.5)/4 − 1) = −1.5, −0.5, 0.5, 1.5: only the outer rows pass 45°.
        assert!((band.row_elevation_deg(0, 4) - 1.5f64.atan().to_degrees()).abs() < 1e-12);
        let kept: Vec<u32> = (0..4).filter(|&y| band.contains_row(y, 4)).collect();
        assert_eq!(kept, vec![0, 3]);
    }

    #[test]
    fn a_side_keeps_its_half_of_the_rows() {
        let band = ElevationBand::new(0.0, 90.0, ProjectionKind::Equirect).unwrap();
        let rows = |b: ElevationBand| (0..8).filter(|&y| b.contains_row(y, 8)).collect::<Vec<u32>>();
        assert_eq!(rows(band.side(Side::Above)), vec![0, 1, 2, 3]);
        assert_eq!(rows(band.side(Side::Below)), vec![4, 5, 6, 7]);
        // An odd height: the middle row's centre is on the horizon (0°), counted below.
        let b = ElevationBand::new(0.0, 90.0, ProjectionKind::Cylinder { h_max: 1.0 }).unwrap();
        let rows5 = |b: ElevationBand| (0..5).filter(|&y| b.contains_row(y, 5)).collect::<Vec<u32>>();
        assert_eq!(rows5(b.side(Side::Above)), vec![0, 1]);
        assert_eq!(rows5(b.side(Side::Below)), vec![2, 3, 4]);
        assert_eq!(band.side(Side::Above).to_string(), "0–90° elevation above the horizon (equirectangular)");
    }

    #[test]
    fn bad_limits_are_refused() {
        for (min, max) in [(-1.0, 10.0), (30.0, 30.0), (50.0, 40.0), (0.0, 91.0), (f64::NAN, 10.0)] {
            assert!(ElevationBand::new(min, max, ProjectionKind::Equirect).is_err(), "{min}..{max}");
        }
    }
}
