//! Discontinuity cutting: which triangles of the pixel grid are real surface.
//!
//! A triangle of the grid joins three neighbouring pixels. Where depth jumps (a foreground
//! object against the background), that triangle is a "rubber sheet" that smears the
//! foreground over what is behind it once the viewpoint moves. It is dropped when
//! * the ratio of its largest to smallest vertex depth exceeds `max_depth_ratio`, or
//! * the angle between its normal and the view ray through its centroid exceeds
//!   `max_grazing_deg` (a surface seen almost edge-on is more likely an edge than a wall).

use glam::Vec3;

/// Thresholds for dropping triangles; `None` disables a test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutOptions {
    /// Maximum `max(d)/min(d)` over a triangle's vertices. The default 1.3 keeps a floor seen
    /// from 1.6 m up to ~120 m away on a 512-row panorama (neighbouring rows there differ by
    /// `1 + Δh/h` < 1.3) while cutting object edges, whose depth ratios are usually ≥ 1.5.
    pub max_depth_ratio: Option<f32>,
    /// Maximum angle in degrees between a triangle's normal and the view ray. The default 88°
    /// drops sheets stretched along the view ray and keeps surfaces seen at least 2° off
    /// edge-on (a floor 1.6 m below up to ~45 m away).
    pub max_grazing_deg: Option<f32>,
}

impl Default for CutOptions {
    fn default() -> Self {
        Self { max_depth_ratio: Some(1.3), max_grazing_deg: Some(88.0) }
    }
}

impl CutOptions {
    /// No cutting: every grid triangle is kept.
    pub const NONE: Self = Self { max_depth_ratio: None, max_grazing_deg: None };

    /// True when the triangle `(a, b, c)` with axis distances `d` is kept; degenerate
    /// (zero-area) triangles are only kept when no test is enabled.
    pub fn keep(&self, a: Vec3, b: Vec3, c: Vec3, d: [f32; 3]) -> bool {
        if let Some(r) = self.max_depth_ratio {
            let lo = d[0].min(d[1]).min(d[2]);
            let hi = d[0].max(d[1]).max(d[2]);
            if hi > lo * r {
                return false;
            }
        }
        if let Some(deg) = self.max_grazing_deg {
            let n = (b - a).cross(c - a);
            let centroid = (a + b + c) / 3.0;
            let denom = n.length() * centroid.length();
            if denom <= 0.0 || !denom.is_finite() {
                return false;
            }
            let cos = n.dot(centroid).abs() / denom;
            if cos < deg.to_radians().cos() {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frontal_kept_edge_dropped() {
        let o = CutOptions::default();
        let (a, b, c) = (Vec3::new(-0.1, -0.1, 1.0), Vec3::new(0.1, -0.1, 1.0), Vec3::new(-0.1, 0.1, 1.0));
        assert!(o.keep(a, b, c, [1.0, 1.0, 1.0]));
        // Same directions, one vertex pushed far behind: a depth edge.
        assert!(!o.keep(a, b * 3.0, c, [1.0, 3.0, 1.0]));
        assert!(CutOptions::NONE.keep(a, b * 3.0, c, [1.0, 3.0, 1.0]));
    }

    #[test]
    fn grazing_alone_catches_smooth_ramps() {
        let o = CutOptions { max_depth_ratio: None, max_grazing_deg: Some(80.0) };
        // A thin sheet almost along the view ray (+Z).
        let (a, b, c) = (Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.01, 0.0, 2.0), Vec3::new(0.0, 0.01, 1.0));
        assert!(!o.keep(a, b, c, [1.0, 2.0, 1.0]));
    }

    #[test]
    fn degenerate_dropped_when_testing() {
        let a = Vec3::ONE;
        assert!(!CutOptions::default().keep(a, a, a, [1.0; 3]));
    }
}
