//! Plane geometry of the nature generator: how far a primitive's ground plan is from a path
//! segment, a grid of path segments for nearby look-ups, and a grid of occupied discs that
//! keeps trunks, rocks and benches apart.
//!
//! Plans follow [`super::path_clearance`]: yawed boxes are rectangles, cylinders circles,
//! ellipsoids the circle of their larger horizontal semi-axis, meshes their world bounds.

use crate::synth::primitive::Shape;
use glam::DVec2;
use std::collections::HashMap;

/// A primitive's outline on the ground plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Plan {
    /// A disc.
    Disc {
        /// Centre `(x, z)`.
        c: DVec2,
        /// Radius (m).
        r: f64,
    },
    /// A rectangle of half sides `half` about `c`, turned like [`crate::synth::primitive::YawBox`].
    Rect {
        /// Centre `(x, z)`.
        c: DVec2,
        /// Half sides along the rectangle's own x and z.
        half: DVec2,
        /// `cos(yaw)`.
        cos: f64,
        /// `sin(yaw)`.
        sin: f64,
    },
}

impl Plan {
    /// The outline of `shape`.
    pub(super) fn of(shape: &Shape) -> Self {
        match *shape {
            Shape::Box(b) => Plan::Rect {
                c: DVec2::new(b.centre.x, b.centre.z),
                half: DVec2::new(b.half.x, b.half.z),
                cos: b.cos,
                sin: b.sin,
            },
            Shape::Cylinder(c) => Plan::Disc { c: DVec2::new(c.x, c.z), r: c.radius },
            Shape::Ellipsoid(e) => Plan::Disc { c: DVec2::new(e.centre.x, e.centre.z), r: e.radii.x.max(e.radii.z) },
            Shape::Mesh(m) => Plan::Rect {
                c: DVec2::new(0.5 * (m.lo.x + m.hi.x), 0.5 * (m.lo.z + m.hi.z)),
                half: DVec2::new(0.5 * (m.hi.x - m.lo.x), 0.5 * (m.hi.z - m.lo.z)),
                cos: 1.0,
                sin: 0.0,
            },
        }
    }

    /// Axis-aligned bounds `(lo, hi)`.
    pub(super) fn bounds(&self) -> (DVec2, DVec2) {
        match *self {
            Plan::Disc { c, r } => (c - DVec2::splat(r), c + DVec2::splat(r)),
            Plan::Rect { c, half, cos, sin } => {
                let e = DVec2::new(half.x * cos.abs() + half.y * sin.abs(), half.x * sin.abs() + half.y * cos.abs());
                (c - e, c + e)
            }
        }
    }

    /// Distance from the outline to the segment `a`–`b` (0 where they overlap).
    pub(super) fn distance_to_segment(&self, a: DVec2, b: DVec2) -> f64 {
        match *self {
            Plan::Disc { c, r } => (point_segment(c, a, b) - r).max(0.0),
            Plan::Rect { c, half, cos, sin } => {
                // World → rectangle frame, as YawBox::to_local.
                let local = |p: DVec2| {
                    let d = p - c;
                    DVec2::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y)
                };
                segment_rect(local(a), local(b), half)
            }
        }
    }
}

/// Distance from `p` to the segment `a`–`b`.
pub(super) fn point_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(d) / len2).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + d * t)
}

/// Distance from a point to the rectangle `[−h, h]`.
fn point_rect(p: DVec2, h: DVec2) -> f64 {
    (p.abs() - h).max(DVec2::ZERO).length()
}

/// Distance from the segment `a`–`b` to the rectangle `[−h, h]`: 0 when they meet, else the
/// least of the endpoints' distances to the rectangle and the corners' to the segment (two
/// disjoint convex polygons are nearest at a vertex of one of them).
fn segment_rect(a: DVec2, b: DVec2, h: DVec2) -> f64 {
    // Liang–Barsky clipping of the segment against the rectangle.
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let mut meets = true;
    for axis in 0..2 {
        let (o, v, hh) = (a[axis], d[axis], h[axis]);
        if v == 0.0 {
            if o.abs() > hh {
                meets = false;
            }
        } else {
            let (p, q) = ((-hh - o) / v, (hh - o) / v);
            t0 = t0.max(p.min(q));
            t1 = t1.min(p.max(q));
        }
    }
    if meets && t0 <= t1 {
        return 0.0;
    }
    let mut best = point_rect(a, h).min(point_rect(b, h));
    for corner in [DVec2::new(-h.x, -h.y), DVec2::new(h.x, -h.y), DVec2::new(-h.x, h.y), h] {
        best = best.min(point_segment(corner, a, b));
    }
    best
}

/// World `Y` range `(top, bottom)` of a shape (top is the smaller, since Y is down).
pub(super) fn y_range(shape: &Shape) -> (f64, f64) {
    match *shape {
        Shape::Box(b) => (b.centre.y - b.half.y, b.centre.y + b.half.y),
        Shape::Cylinder(c) => (c.y0, c.y1),
        Shape::Ellipsoid(e) => (e.centre.y - e.radii.y, e.centre.y + e.radii.y),
        Shape::Mesh(m) => (m.lo.y, m.hi.y),
    }
}

/// One path segment with the ground's `Y` at its ends and the path's half width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Seg {
    /// Start `(x, z)`.
    pub a: DVec2,
    /// End `(x, z)`.
    pub b: DVec2,
    /// The lesser ground `Y` of the ends (the higher ground).
    pub y_min: f64,
    /// The greater ground `Y` of the ends.
    pub y_max: f64,
    /// Half width of the laid path (m; 0 for bare walking lines).
    pub half_width: f64,
}

impl Seg {
    /// True when the `Y` range `(top, bottom)` reaches into the band `lo..hi` metres above the
    /// ground anywhere along the segment (the union of the bands at its ends).
    pub(super) fn band_overlaps(&self, top: f64, bottom: f64, lo: f64, hi: f64) -> bool {
        top < self.y_max - lo && bottom > self.y_min - hi
    }
}

/// Path segments bucketed in square cells for look-ups near a point.
#[derive(Debug, Clone, Default)]
pub(super) struct SegmentIndex {
    segs: Vec<Seg>,
    cell: f64,
    cells: HashMap<(i64, i64), Vec<u32>>,
}

impl SegmentIndex {
    /// An empty index with cells of side `cell` (m).
    pub(super) fn new(cell: f64) -> Self {
        Self { segs: Vec::new(), cell, cells: HashMap::new() }
    }

    /// Every segment.
    pub(super) fn segments(&self) -> &[Seg] {
        &self.segs
    }

    fn key(&self, p: DVec2) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    /// Adds a segment.
    pub(super) fn push(&mut self, seg: Seg) {
        let i = self.segs.len() as u32;
        let (lo, hi) = (self.key(seg.a.min(seg.b)), self.key(seg.a.max(seg.b)));
        for kx in lo.0..=hi.0 {
            for kz in lo.1..=hi.1 {
                self.cells.entry((kx, kz)).or_default().push(i);
            }
        }
        self.segs.push(seg);
    }

    /// Adds the segments of a polyline of ground points `(x, Y, z)`.
    pub(super) fn push_polyline(&mut self, points: &[glam::DVec3], half_width: f64) {
        for w in points.windows(2) {
            self.push(Seg {
                a: DVec2::new(w[0].x, w[0].z),
                b: DVec2::new(w[1].x, w[1].z),
                y_min: w[0].y.min(w[1].y),
                y_max: w[0].y.max(w[1].y),
                half_width,
            });
        }
    }

    /// Calls `f` with every segment in the cells within `reach` of the box `lo..hi` (a segment
    /// may come more than once).
    pub(super) fn near(&self, lo: DVec2, hi: DVec2, reach: f64, mut f: impl FnMut(&Seg)) {
        let (a, b) = (self.key(lo - DVec2::splat(reach)), self.key(hi + DVec2::splat(reach)));
        for kx in a.0..=b.0 {
            for kz in a.1..=b.1 {
                if let Some(list) = self.cells.get(&(kx, kz)) {
                    for &i in list {
                        f(&self.segs[i as usize]);
                    }
                }
            }
        }
    }
}

/// Discs of occupied ground (trunks, rocks, benches) for keeping new objects apart.
#[derive(Debug, Clone, Default)]
pub(super) struct Discs {
    cell: f64,
    max_r: f64,
    cells: HashMap<(i64, i64), Vec<(DVec2, f64)>>,
}

impl Discs {
    /// Empty, with cells of side `cell` (m).
    pub(super) fn new(cell: f64) -> Self {
        Self { cell, max_r: 0.0, cells: HashMap::new() }
    }

    fn key(&self, p: DVec2) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    /// True when a disc of radius `r` at `c` stays clear of every disc.
    pub(super) fn free(&self, c: DVec2, r: f64) -> bool {
        let reach = r + self.max_r;
        let (a, b) = (self.key(c - DVec2::splat(reach)), self.key(c + DVec2::splat(reach)));
        for kx in a.0..=b.0 {
            for kz in a.1..=b.1 {
                if let Some(list) = self.cells.get(&(kx, kz))
                    && list.iter().any(|&(o, ro)| o.distance(c) < r + ro)
                {
                    return false;
                }
            }
        }
        true
    }

    /// Marks a disc as occupied.
    pub(super) fn insert(&mut self, c: DVec2, r: f64) {
        self.max_r = self.max_r.max(r);
        let k = self.key(c);
        self.cells.entry(k).or_default().push((c, r));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::primitive::{VCylinder, YawBox};
    use glam::DVec3;

    #[test]
    fn distances_to_discs_and_turned_rectangles() {
        let disc = Plan::of(&Shape::Cylinder(VCylinder { x: 0.0, z: 3.0, radius: 1.0, y0: -2.0, y1: 0.0 }));
        assert!((disc.distance_to_segment(DVec2::new(-5.0, 0.0), DVec2::new(5.0, 0.0)) - 2.0).abs() < 1e-12);
        // A 2 × 4 box turned by 90°: 4 m along x, so its end is 2 m from the centre.
        let b = YawBox::new(DVec3::new(0.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 2.0), std::f64::consts::FRAC_PI_2);
        let rect = Plan::of(&Shape::Box(b));
        let d = rect.distance_to_segment(DVec2::new(3.0, -5.0), DVec2::new(3.0, 5.0));
        assert!((d - 1.0).abs() < 1e-9, "{d}");
        assert_eq!(rect.distance_to_segment(DVec2::new(-9.0, 0.5), DVec2::new(9.0, 0.5)), 0.0);
        // Nearest at a corner: (2, 1) to the point segment at (5, 5).
        let d = rect.distance_to_segment(DVec2::new(5.0, 5.0), DVec2::new(5.0, 5.0));
        assert!((d - 5.0).abs() < 1e-9, "{d}");
        let (lo, hi) = rect.bounds();
        assert!((lo - DVec2::new(-2.0, -1.0)).length() < 1e-9 && (hi - DVec2::new(2.0, 1.0)).length() < 1e-9);
    }

    #[test]
    fn discs_keep_apart_and_index_finds_neighbours() {
        let mut d = Discs::new(2.0);
        d.insert(DVec2::new(1.0, 1.0), 0.5);
        assert!(!d.free(DVec2::new(1.8, 1.0), 0.4));
        assert!(d.free(DVec2::new(2.0, 1.0), 0.4));
        let mut idx = SegmentIndex::new(4.0);
        idx.push_polyline(&[DVec3::new(0.0, 0.0, 0.0), DVec3::new(10.0, -1.0, 0.0)], 1.0);
        let mut n = 0;
        idx.near(DVec2::new(5.0, 1.0), DVec2::new(5.0, 1.0), 1.0, |s| {
            n += 1;
            assert!(s.band_overlaps(-1.5, -0.5, 1.0, 2.0));
            assert!(!s.band_overlaps(-0.5, 0.0, 1.0, 2.0));
        });
        assert!(n >= 1);
        idx.near(DVec2::new(5.0, 30.0), DVec2::new(5.0, 30.0), 1.0, |_| panic!("far away"));
    }
}
