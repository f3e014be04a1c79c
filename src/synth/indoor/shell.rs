//! The building shell: floors, walls with their openings, ceilings, window frames, door
//! leaves and trim.
//!
//! Each side of a wall line is its own slab ([`T_ROOM`] thick on a room's side, [`T_OUT`] on
//! the outside), so each room's walls carry its own paint and a ray from inside a room always
//! meets a slab's face (a ray starting inside an analytic shape would not hit it). Slabs stop at
//! the room's corners; at a reflex corner the slab along X runs on by the thickness of the
//! slab it meets, so the corner is closed without two slabs sharing a face.

use super::paths::{Obb, seg_obb};
use super::plan::{Axis, DM, OUTSIDE, Opening, OpeningKind, Plan, VOID, room_of};
use super::{Builder, FLOOR, WALK_MARGIN, y};
use crate::rng::Rng;
use glam::{DVec2, DVec3};

/// Thickness (m) of a room's side of a wall: 12 cm partitions.
pub(super) const T_ROOM: f64 = 0.06;
/// Thickness (m) of the outside leaf of an outer wall: with the room side a 26 cm outer wall.
pub(super) const T_OUT: f64 = 0.2;

/// How a floor is laid.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum FloorStyle {
    /// Wooden planks `width` wide, 1.0–2.4 m long, along X or Z, each one of `shades`.
    Planks { shades: Vec<u16>, width: f64, along_x: bool },
    /// Square tiles of side `size`, each one of `shades`.
    Tiles { shades: Vec<u16>, size: f64 },
    /// One material over the whole floor (carpet, a photo texture).
    Whole(u16),
}

/// A room's finishes.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RoomStyle {
    pub wall: u16,
    /// A differently painted wall: the slab run (index into [`slab_runs`]) and its paint.
    pub accent: Option<(usize, u16)>,
    pub ceiling: u16,
    pub floor: FloorStyle,
    pub skirting: Option<u16>,
    /// Tiles or panelling on the lower wall: material and height (m).
    pub wainscot: Option<(u16, f64)>,
}

/// One side of a wall line, merged along the line: `[a, b]` (m, plan frame), on the `neg`
/// side of the line or the other, facing the room `label` (or the outside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SlabRun {
    pub axis: Axis,
    pub line: i32,
    pub a: f64,
    pub b: f64,
    pub neg: bool,
    pub label: u16,
}

impl SlabRun {
    pub fn thickness(&self) -> f64 {
        if self.label == OUTSIDE { T_OUT } else { T_ROOM }
    }

    /// Unit normal pointing away from the wall line into the slab's side.
    pub fn normal(&self) -> DVec2 {
        let s = if self.neg { -1.0 } else { 1.0 };
        match self.axis {
            Axis::X => DVec2::new(0.0, s),
            Axis::Z => DVec2::new(s, 0.0),
        }
    }

    /// Unit direction along the line.
    pub fn along(&self) -> DVec2 {
        match self.axis {
            Axis::X => DVec2::X,
            Axis::Z => DVec2::Y,
        }
    }

    /// Point at position `s` along the line, `off` from the line into the slab's side.
    pub fn point(&self, s: f64, off: f64) -> DVec2 {
        let l = f64::from(self.line) * DM;
        let n = self.normal();
        match self.axis {
            Axis::X => DVec2::new(s, l) + n * off,
            Axis::Z => DVec2::new(l, s) + n * off,
        }
    }

    /// Openings on this run.
    pub fn openings<'p>(&self, plan: &'p Plan) -> Vec<&'p Opening> {
        let mut v: Vec<&Opening> = plan
            .openings
            .iter()
            .filter(|o| o.axis == self.axis && o.line == self.line && o.a < self.b && o.b > self.a)
            .collect();
        v.sort_by(|x, y| x.a.total_cmp(&y.a));
        v
    }
}

/// Every slab run of the plan (void sides have none).
pub(super) fn slab_runs(plan: &Plan) -> Vec<SlabRun> {
    let mut out = Vec::new();
    for axis in [Axis::X, Axis::Z] {
        let (lines, len) = match axis {
            Axis::X => (plan.nz + 1, plan.nx),
            Axis::Z => (plan.nx + 1, plan.nz),
        };
        for line in 0..lines {
            for neg in [true, false] {
                let side = |k: i32| {
                    let (n, p) = plan.sides(axis, line, k);
                    if neg { (n, p) } else { (p, n) }
                };
                let mut k = 0;
                while k < len {
                    let (l, o) = side(k);
                    if l == o || l == VOID {
                        k += 1;
                        continue;
                    }
                    let a = k;
                    while k < len {
                        let (l2, o2) = side(k);
                        if l2 != l || l2 == o2 {
                            break;
                        }
                        k += 1;
                    }
                    let t = if l == OUTSIDE { T_OUT } else { T_ROOM };
                    let (mut am, mut bm) = (f64::from(a) * DM, f64::from(k) * DM);
                    if axis == Axis::X {
                        // Reflex corner: the cell beyond the end on this side is the same space.
                        let beyond = |i: i32| {
                            if neg { plan.label(i, line - 1) } else { plan.label(i, line) }
                        };
                        if beyond(k) == l {
                            bm += t;
                        }
                        if beyond(a - 1) == l {
                            am -= t;
                        }
                    }
                    out.push(SlabRun { axis, line, a: am, b: bm, neg, label: l });
                }
            }
        }
    }
    out
}

/// A box between heights `h0` and `h1` above the floor (a bottom at 0 goes down to `Y = 0`,
/// under the floor boards), over the plan-frame rectangle `lo`–`hi`.
fn slab(b: &mut Builder<'_>, lo: DVec2, hi: DVec2, h0: f64, h1: f64, m: u16, obj: u32) {
    let y0 = if h0 <= 0.0 { 0.0 } else { y(h0) };
    b.add_box(DVec3::new(lo.x, y(h1), lo.y), DVec3::new(hi.x, y0, hi.y), m, obj);
}

/// Corners of the piece `[s0, s1]` of `run` from `off0` to `off1` off its line.
fn piece(run: &SlabRun, s0: f64, s1: f64, off0: f64, off1: f64) -> (DVec2, DVec2) {
    let (p, q) = (run.point(s0, off0), run.point(s1, off1));
    (p.min(q), p.max(q))
}

/// The walls: every slab run cut around its openings (sill below, lintel above), with
/// skirting boards and wainscots on the room sides.
pub(super) fn walls(b: &mut Builder<'_>, plan: &Plan, runs: &[SlabRun], styles: &[RoomStyle], ext: u16, roof: f64) {
    for (ri, run) in runs.iter().enumerate() {
        let t = run.thickness();
        let room = room_of(run.label);
        let (height, mat, style) = match room {
            Some(k) => {
                let s = &styles[k];
                let m = match s.accent {
                    Some((i, m)) if i == ri => m,
                    _ => s.wall,
                };
                (plan.rooms[k].ceiling, m, Some(s))
            }
            None => (roof, ext, None),
        };
        let obj = b.object();
        let wainscot = style.and_then(|s| s.wainscot);
        let skirting = style.and_then(|s| s.skirting);
        let full = |b: &mut Builder<'_>, s0: f64, s1: f64, h0: f64, h1: f64| {
            if s1 - s0 < 1e-6 || h1 - h0 < 1e-6 {
                return;
            }
            let (lo, hi) = piece(run, s0, s1, 0.0, t);
            match wainscot {
                Some((wm, wh)) if h0 < wh && h1 > wh => {
                    slab(b, lo, hi, h0, wh, wm, obj);
                    slab(b, lo, hi, wh, h1, mat, obj);
                }
                Some((wm, wh)) if h1 <= wh => slab(b, lo, hi, h0, h1, wm, obj),
                _ => slab(b, lo, hi, h0, h1, mat, obj),
            }
            if h0 <= 0.0
                && let Some(sm) = skirting
                && wainscot.is_none()
            {
                let (lo, hi) = piece(run, s0, s1, t, t + 0.015);
                slab(b, lo, hi, 0.0, 0.08, sm, obj);
            }
        };
        let mut cursor = run.a;
        for o in run.openings(plan) {
            full(b, cursor, o.a, 0.0, height);
            full(b, o.a, o.b, 0.0, o.bottom);
            full(b, o.a, o.b, o.top, height);
            cursor = o.b;
        }
        full(b, cursor, run.b, 0.0, height);
    }
}

/// Floors and ceilings of every room rectangle; the ceiling slabs reach up to `roof`.
pub(super) fn floors_and_ceilings(b: &mut Builder<'_>, plan: &Plan, styles: &[RoomStyle], roof: f64, rng: &mut Rng) {
    for (k, room) in plan.rooms.iter().enumerate() {
        let style = &styles[k];
        let floor_obj = b.object();
        let ceil_obj = b.object();
        for r in &room.rects {
            let m = r.metres();
            let (lo, hi) = (DVec2::new(m[0], m[1]), DVec2::new(m[2], m[3]));
            floor(b, lo, hi, &style.floor, floor_obj, rng);
            b.add_box(
                DVec3::new(lo.x, y(roof), lo.y),
                DVec3::new(hi.x, y(room.ceiling), hi.y),
                style.ceiling,
                ceil_obj,
            );
        }
    }
}

fn floor(b: &mut Builder<'_>, lo: DVec2, hi: DVec2, style: &FloorStyle, obj: u32, rng: &mut Rng) {
    let top = -FLOOR;
    let put = |b: &mut Builder<'_>, p: DVec2, q: DVec2, m: u16| {
        b.add_box(DVec3::new(p.x, top, p.y), DVec3::new(q.x, 0.0, q.y), m, obj);
    };
    match style {
        FloorStyle::Whole(m) => put(b, lo, hi, *m),
        FloorStyle::Planks { shades, width, along_x } => {
            // Rows across the short way, planks along the long way with staggered joints.
            let (u0, u1, v0, v1) = if *along_x { (lo.x, hi.x, lo.y, hi.y) } else { (lo.y, hi.y, lo.x, hi.x) };
            // Rows follow a grid from the plan origin so neighbouring rooms' rows line up.
            let rows = ((v0 / width).floor() as i64)..((v1 / width).ceil() as i64);
            for row in rows {
                let (v, vn) = ((row as f64 * width).max(v0), ((row + 1) as f64 * width).min(v1));
                if vn - v < 1e-6 {
                    continue;
                }
                let mut u = u0;
                let mut first = true;
                while u < u1 - 1e-6 {
                    let len = if first { rng.range(0.2, 2.0) } else { rng.range(1.0, 2.4) };
                    first = false;
                    let un = (u + len).min(u1);
                    let m = shades[rng.below(shades.len())];
                    let (p, q) = if *along_x {
                        (DVec2::new(u, v), DVec2::new(un, vn))
                    } else {
                        (DVec2::new(v, u), DVec2::new(vn, un))
                    };
                    put(b, p, q, m);
                    u = un;
                }
            }
        }
        FloorStyle::Tiles { shades, size } => {
            let cells = |lo: f64, hi: f64| ((lo / size).floor() as i64)..((hi / size).ceil() as i64);
            for j in cells(lo.y, hi.y) {
                let (z, zn) = ((j as f64 * size).max(lo.y), ((j + 1) as f64 * size).min(hi.y));
                for i in cells(lo.x, hi.x) {
                    let (x, xn) = ((i as f64 * size).max(lo.x), ((i + 1) as f64 * size).min(hi.x));
                    if zn - z < 1e-6 || xn - x < 1e-6 {
                        continue;
                    }
                    let m = shades[rng.below(shades.len())];
                    put(b, DVec2::new(x, z), DVec2::new(xn, zn), m);
                }
            }
        }
    }
}

/// Frames in the windows and glass doors (in the middle of the outer leaf) and sill boards
/// inside.
pub(super) fn window_frames(b: &mut Builder<'_>, plan: &Plan, frame: u16, sill: u16) {
    for o in plan.openings.iter().filter(|o| !o.kind.passage()) {
        let obj = b.object();
        let out_side = if o.neg == OUTSIDE { o.neg } else { o.pos };
        let room_label = o.other(out_side);
        // The frame sits in the outer leaf, 8–15 cm outside the wall line.
        let (f0, f1) = (0.08, 0.15);
        let fw = 0.06;
        let run = o.run_on(OUTSIDE, o.neg == out_side);
        let part = |b: &mut Builder<'_>, s0: f64, s1: f64, h0: f64, h1: f64| {
            let (lo, hi) = piece(&run, s0, s1, f0, f1);
            slab(b, lo, hi, h0, h1, frame, obj);
        };
        part(b, o.a, o.a + fw, o.bottom, o.top);
        part(b, o.b - fw, o.b, o.bottom, o.top);
        part(b, o.a + fw, o.b - fw, o.top - fw, o.top);
        if o.kind == OpeningKind::Window {
            part(b, o.a + fw, o.b - fw, o.bottom, o.bottom + fw);
        }
        if o.width() > 1.1 {
            let c = o.centre();
            part(b, c - 0.5 * fw, c + 0.5 * fw, o.bottom, o.top);
        }
        if o.top - o.bottom > 1.9 {
            // A transom bar at 2.0 m above the floor... or three quarters of the height.
            let h = (o.bottom + 0.78 * (o.top - o.bottom)).min(o.top - 0.3);
            part(b, o.a + fw, o.b - fw, h - 0.5 * fw, h + 0.5 * fw);
        }
        if o.kind == OpeningKind::Window {
            let inside = o.run(room_label);
            let (lo, hi) = piece(&inside, o.a - 0.05, o.b + 0.05, -0.05, T_ROOM + 0.04);
            slab(b, lo, hi, o.bottom - 0.025, o.bottom, sill, obj);
        }
    }
}

/// What a door leaf needs to know about the walk paths.
pub(super) struct LeafContext<'a> {
    /// Walk segments through the doorways (plan frame).
    pub segments: &'a [(DVec2, DVec2)],
    pub door: u16,
    pub handle: u16,
    pub trim: u16,
}

/// A door leaf: its outline (handles included), object and the room it swings into.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Leaf {
    pub obb: Obb,
    pub object: u32,
    pub room: usize,
}

/// Door leaves, swung back against the wall (150–175°), or square to it, or a little open,
/// into one of the two rooms — the first that keeps the walk through the doorway clear — and
/// architraves round every walkable doorway.
pub(super) fn doors(b: &mut Builder<'_>, plan: &Plan, ctx: &LeafContext<'_>, rng: &mut Rng) -> Vec<Leaf> {
    let mut leaves = Vec::new();
    for o in plan.openings.iter().filter(|o| o.kind.passage()) {
        let obj = b.object();
        for label in [o.neg, o.pos] {
            architrave(b, o, label, ctx.trim, obj);
        }
        if o.kind != OpeningKind::Door {
            continue;
        }
        let len = o.width() - 0.02;
        let mut options = Vec::new();
        let first_side = rng.chance(0.5);
        let first_hinge = rng.chance(0.5);
        for angle in [rng.range(150.0f64, 175.0), rng.range(85.0, 95.0), rng.range(100.0, 130.0)] {
            for side in [first_side, !first_side] {
                for hinge in [first_hinge, !first_hinge] {
                    options.push((angle.to_radians(), side, hinge));
                }
            }
        }
        for (angle, neg_side, hinge_at_a) in options {
            let label = if neg_side { o.neg } else { o.pos };
            let run = o.run_on(label, neg_side);
            let n = run.normal();
            let along = run.along();
            let (hinge_s, d0) = if hinge_at_a { (o.a, along) } else { (o.b, -along) };
            // The hinge side of the leaf is 2 cm inside the room face, behind the jamb.
            let hinge = run.point(hinge_s, T_ROOM + 0.025);
            let d = d0 * angle.cos() + n * angle.sin();
            let c = hinge + d * (0.5 * len);
            let yaw = d.x.atan2(d.y);
            let obb = Obb::new(c, DVec2::new(0.02, 0.5 * len), yaw);
            let with_handles = Obb::new(c, DVec2::new(0.075, 0.5 * len), yaw);
            if ctx.segments.iter().any(|&(p, q)| seg_obb(p, q, &with_handles) < WALK_MARGIN) {
                continue;
            }
            if !obb.samples().iter().all(|&p| super::furnish::inside(plan, label, p, T_ROOM)) {
                continue;
            }
            let leaf_obj = b.object();
            let h = o.top - 0.01;
            b.add_shape_box(
                DVec3::new(c.x, y(0.5 * h + 0.005), c.y),
                DVec3::new(0.02, 0.5 * h - 0.005, 0.5 * len),
                yaw,
                ctx.door,
                leaf_obj,
            );
            // Handles 1.0 m high, 6 cm from the free edge, on both faces.
            let tip = hinge + d * (len - 0.07);
            let side = DVec2::new(d.y, -d.x);
            for s in [-1.0, 1.0] {
                let p = tip + side * (s * 0.045);
                b.add_shape_box(
                    DVec3::new(p.x, y(1.0), p.y),
                    DVec3::new(0.012, 0.012, 0.06),
                    yaw,
                    ctx.handle,
                    leaf_obj,
                );
            }
            leaves.push(Leaf { obb: with_handles, object: leaf_obj, room: room_of(label).unwrap_or(0) });
            break;
        }
    }
    leaves
}

/// How far door trim stands proud of the room's wall slab (m).
pub(super) const TRIM_PROUD: f64 = 0.015;

/// Door trim on the `label` side of a doorway: two 7 cm jambs and a head, [`TRIM_PROUD`] proud.
fn architrave(b: &mut Builder<'_>, o: &Opening, label: u16, m: u16, obj: u32) {
    if room_of(label).is_none() {
        return;
    }
    let run = o.run(label);
    let (w, p) = (0.07, TRIM_PROUD);
    for (s0, s1) in [(o.a - w, o.a), (o.b, o.b + w)] {
        let (lo, hi) = piece(&run, s0, s1, T_ROOM, T_ROOM + p);
        slab(b, lo, hi, 0.0, o.top + w, m, obj);
    }
    let (lo, hi) = piece(&run, o.a, o.b, T_ROOM, T_ROOM + p);
    slab(b, lo, hi, o.top, o.top + w, m, obj);
}

/// Closed doors drawn on walls (leaf 2 cm proud of the wall, trim, handle).
pub(super) fn closed_doors(b: &mut Builder<'_>, plan: &Plan, door: u16, trim: u16, handle: u16) {
    for cd in &plan.closed_doors {
        let obj = b.object();
        let (a, bb) = (cd.centre - 0.5 * cd.width, cd.centre + 0.5 * cd.width);
        let on_neg = plan.sides(cd.axis, cd.line, (cd.centre / DM).floor() as i32).0 == cd.label;
        let (neg, pos) = if on_neg { (cd.label, VOID) } else { (VOID, cd.label) };
        let o = Opening {
            axis: cd.axis,
            line: cd.line,
            a,
            b: bb,
            bottom: 0.0,
            top: 2.05,
            kind: OpeningKind::Door,
            neg,
            pos,
        };
        architrave(b, &o, cd.label, trim, obj);
        let run = SlabRun { axis: o.axis, line: o.line, a, b: bb, neg: o.neg == cd.label, label: cd.label };
        let (lo, hi) = piece(&run, a, bb, T_ROOM, T_ROOM + 0.02);
        slab(b, lo, hi, 0.0, 2.05, door, obj);
        let (lo, hi) = piece(&run, bb - 0.12, bb - 0.06, T_ROOM + 0.02, T_ROOM + 0.05);
        slab(b, lo, hi, 0.99, 1.01, handle, obj);
    }
}
