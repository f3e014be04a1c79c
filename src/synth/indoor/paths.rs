//! Walk paths and the plane geometry that keeps them clear: oriented rectangles, distances
//! from segments to rectangles and circles.
//!
//! Every walkable doorway has a *front* point on each side: 0.7 m into the room square to the
//! doorway (the middle of a narrower corridor), inside the room rectangle's free box (its
//! sides inset by [`super::plan::FREE_INSET`]); the walk goes front → doorway centre → front
//! straight through, half the doorway's width (≥ 0.525 m) from the jambs. Inside a furnished
//! room, [`plan_room`] finds the most open spot (the *hub*) and paths from it to every front
//! round the furniture; [`tour`] strings the rooms together.

use super::plan::{Plan, room_of};
use super::shell::{T_ROOM, TRIM_PROUD};
use super::{FLOOR, LOW_MARGIN, WALK_MARGIN};
use crate::rng::Rng;
use crate::synth::primitive::{Primitive, Shape};
use glam::DVec2;

/// Parts whose lowest point is at least this high above the floor are out of a walking
/// camera's way (m): a 1.9 m camera bobbing 3 cm, and its 0.3 m.
pub(super) const OVERHEAD: f64 = 2.25;

/// An oriented rectangle in the ground plane (x, z), turned like [`crate::synth::primitive::YawBox`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Obb {
    pub c: DVec2,
    pub half: DVec2,
    pub cos: f64,
    pub sin: f64,
}

impl Obb {
    pub fn new(c: DVec2, half: DVec2, yaw: f64) -> Self {
        let (sin, cos) = yaw.sin_cos();
        Self { c, half, cos, sin }
    }

    /// Axis-aligned, between two corners.
    pub fn aabb(lo: DVec2, hi: DVec2) -> Self {
        Self { c: (lo + hi) * 0.5, half: (hi - lo).abs() * 0.5, cos: 1.0, sin: 0.0 }
    }

    /// World → own frame (as `YawBox`'s).
    pub fn local(&self, p: DVec2) -> DVec2 {
        let d = p - self.c;
        DVec2::new(self.cos * d.x - self.sin * d.y, self.sin * d.x + self.cos * d.y)
    }

    /// Own-frame axes in the world.
    fn axes(&self) -> [DVec2; 2] {
        [DVec2::new(self.cos, -self.sin), DVec2::new(self.sin, self.cos)]
    }

    pub fn corners(&self) -> [DVec2; 4] {
        let [ax, az] = self.axes();
        let (x, z) = (ax * self.half.x, az * self.half.y);
        [self.c - x - z, self.c + x - z, self.c + x + z, self.c - x + z]
    }

    /// Corners, edge midpoints and the centre.
    pub fn samples(&self) -> [DVec2; 9] {
        let k = self.corners();
        [
            k[0],
            k[1],
            k[2],
            k[3],
            (k[0] + k[1]) * 0.5,
            (k[1] + k[2]) * 0.5,
            (k[2] + k[3]) * 0.5,
            (k[3] + k[0]) * 0.5,
            self.c,
        ]
    }

    /// Separating-axis test, with both rectangles grown by `gap / 2`.
    pub fn overlaps(&self, o: &Obb, gap: f64) -> bool {
        let d = o.c - self.c;
        for axis in self.axes().into_iter().chain(o.axes()) {
            let r = |b: &Obb| {
                let [x, z] = b.axes();
                b.half.x * x.dot(axis).abs() + b.half.y * z.dot(axis).abs()
            };
            if d.dot(axis).abs() >= r(self) + r(o) + gap {
                return false;
            }
        }
        true
    }
}

/// Distance from `p` to the segment `ab`.
pub(super) fn seg_point(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 { ((p - a).dot(ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (a + ab * t).distance(p)
}

/// Distance from `p` to the axis-aligned box `[−h, h]`.
fn point_box(p: DVec2, h: DVec2) -> f64 {
    let q = p.abs() - h;
    q.max(DVec2::ZERO).length()
}

/// Whether segment `ab` meets the box `[−h, h]` (Liang–Barsky clipping).
fn seg_hits_box(a: DVec2, b: DVec2, h: DVec2) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        let (o, v, e) = (a[k], d[k], h[k]);
        if v.abs() < 1e-15 {
            if o.abs() > e {
                return false;
            }
            continue;
        }
        let (mut n, mut f) = ((-e - o) / v, (e - o) / v);
        if n > f {
            std::mem::swap(&mut n, &mut f);
        }
        t0 = t0.max(n);
        t1 = t1.min(f);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// Distance from segment `ab` to an oriented rectangle (0 where they meet).
pub(super) fn seg_obb(a: DVec2, b: DVec2, o: &Obb) -> f64 {
    let (la, lb) = (o.local(a), o.local(b));
    if seg_hits_box(la, lb, o.half) {
        return 0.0;
    }
    let h = o.half;
    let corners = [DVec2::new(-h.x, -h.y), DVec2::new(h.x, -h.y), DVec2::new(h.x, h.y), DVec2::new(-h.x, h.y)];
    let mut d = point_box(la, h).min(point_box(lb, h));
    for c in corners {
        d = d.min(seg_point(la, lb, c));
    }
    d
}

/// A shape's outline in the ground plane: a rectangle or a circle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Flat {
    Rect(Obb),
    Circle(DVec2, f64),
}

impl Flat {
    /// Distance from segment `ab` (0 where they meet).
    pub fn seg_distance(&self, a: DVec2, b: DVec2) -> f64 {
        match self {
            Flat::Rect(o) => seg_obb(a, b, o),
            Flat::Circle(c, r) => (seg_point(a, b, *c) - r).max(0.0),
        }
    }
}

/// A shape's outline and its vertical extent `(lowest, highest)` in world `Y` (Y down, so
/// `lowest` is the top). Ellipsoids are bounded by a circle, meshes by their world box.
pub(super) fn flat(shape: &Shape) -> (Flat, f64, f64) {
    match *shape {
        Shape::Box(b) => (
            Flat::Rect(Obb {
                c: DVec2::new(b.centre.x, b.centre.z),
                half: DVec2::new(b.half.x, b.half.z),
                cos: b.cos,
                sin: b.sin,
            }),
            b.centre.y - b.half.y,
            b.centre.y + b.half.y,
        ),
        Shape::Cylinder(c) => (Flat::Circle(DVec2::new(c.x, c.z), c.radius), c.y0, c.y1),
        Shape::Ellipsoid(e) => (
            Flat::Circle(DVec2::new(e.centre.x, e.centre.z), e.radii.x.max(e.radii.z)),
            e.centre.y - e.radii.y,
            e.centre.y + e.radii.y,
        ),
        Shape::Mesh(m) => {
            (Flat::Rect(Obb::aabb(DVec2::new(m.lo.x, m.lo.z), DVec2::new(m.hi.x, m.hi.z))), m.lo.y, m.hi.y)
        }
    }
}

/// A shape the walk keeps clear of: its outline, whether it reaches into the camera's band
/// (else it is low furniture), and its object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Obstacle {
    pub outline: Flat,
    pub band: bool,
    pub object: u32,
}

impl Obstacle {
    fn need(&self) -> f64 {
        if self.band { WALK_MARGIN } else { LOW_MARGIN }
    }
}

/// The obstacle a static shape is to a walker, if any: parts between 6 mm and
/// [`OVERHEAD`] above the floor, in the band from 0.98 m.
pub(super) fn obstacle(p: &Primitive) -> Option<Obstacle> {
    let (outline, y0, y1) = flat(&p.shape);
    let (top, bottom) = (-y0 - FLOOR, -y1 - FLOOR);
    (top > 0.006 && bottom < OVERHEAD).then_some(Obstacle { outline, band: top > 0.98, object: p.object })
}

/// Whether segment `ab` keeps the walk margins from every obstacle.
pub(super) fn clear(obstacles: &[Obstacle], a: DVec2, b: DVec2) -> bool {
    obstacles.iter().all(|o| o.outline.seg_distance(a, b) >= o.need())
}

/// The front points of every walkable doorway (`(room, point)` for both sides) and the
/// doorway centre, in plan order.
pub(super) fn doorways(plan: &Plan) -> Vec<[(usize, DVec2); 2]> {
    let mut out = Vec::new();
    for o in plan.openings.iter().filter(|o| o.kind.passage()) {
        let (Some(nr), Some(pr)) = (room_of(o.neg), room_of(o.pos)) else {
            continue;
        };
        let c = o.centre();
        let (Some((_, fa)), Some((_, fb))) =
            (plan.front(nr, o.axis, o.line, c, true), plan.front(pr, o.axis, o.line, c, false))
        else {
            continue;
        };
        out.push([(nr, fa), (pr, fb)]);
    }
    out
}

/// The walk segments through every doorway (front → centre → front).
pub(super) fn door_segments(plan: &Plan) -> Vec<(DVec2, DVec2)> {
    let mut out = Vec::new();
    for (o, [(_, fa), (_, fb)]) in plan.openings.iter().filter(|o| o.kind.passage()).zip(doorways(plan)) {
        let c = o.point(o.centre(), 0.0, o.neg);
        out.push((fa, c));
        out.push((c, fb));
    }
    out
}

/// How a room is walked: its hub (the most open spot), polylines from the hub to each of its
/// doorway fronts, and a second stop in big rooms.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RoomWalk {
    pub hub: DVec2,
    /// Hub → front, per front in the order given.
    pub to_front: Vec<Vec<DVec2>>,
    /// Hub → spur.
    pub spur: Option<Vec<DVec2>>,
}

/// Grid step of the walk planner (m).
const STEP: f64 = 0.1;
/// Extra margin of a free grid cell (m): more than half a diagonal step, so the segment
/// between two free neighbours keeps the margins too.
const CELL_SLACK: f64 = 0.075;
/// The narrowest corridor (m, grid line to grid line) whose middle the planner always finds
/// free: the cell margin ([`WALK_MARGIN`] + [`CELL_SLACK`]) on both sides of a cell at most
/// half a step off the middle, inside the room slabs and door trim of both walls.
pub(super) const MIN_CORRIDOR: f64 = 2.0 * (WALK_MARGIN + CELL_SLACK + 0.5 * STEP + T_ROOM + TRIM_PROUD);

/// Plans the walk in room `room` round `obstacles`: cells of a 0.1 m grid are free when they
/// are in the room and [`CELL_SLACK`] beyond the margins; the hub is the free cell with the
/// most room round it that every front reaches; paths follow the grid (Dijkstra from the
/// hub) and are then pulled straight wherever a straight segment keeps the margins exactly.
/// `None` when a front cannot reach the others.
pub(super) fn plan_room(
    plan: &Plan,
    room: usize,
    obstacles: &[Obstacle],
    fronts: &[DVec2],
    spur: bool,
    rng: &mut Rng,
) -> Option<RoomWalk> {
    let label = super::plan::label_of(room);
    let rects = &plan.rooms[room].rects;
    let (mut x0, mut z0, mut x1, mut z1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for r in rects {
        let m = r.metres();
        x0 = x0.min(m[0]);
        z0 = z0.min(m[1]);
        x1 = x1.max(m[2]);
        z1 = z1.max(m[3]);
    }
    let nx = ((x1 - x0) / STEP).round() as usize;
    let nz = ((z1 - z0) / STEP).round() as usize;
    let centre = |i: usize, j: usize| DVec2::new(x0 + (i as f64 + 0.5) * STEP, z0 + (j as f64 + 0.5) * STEP);
    // Openness of each cell: distance to the nearest band obstacle (capped), or −1 if blocked.
    let mut open = vec![-1.0f64; nx * nz];
    for j in 0..nz {
        for i in 0..nx {
            let c = centre(i, j);
            if plan.label_at(c) != label {
                continue;
            }
            let (mut band, mut ok) = (2.0f64, true);
            for o in obstacles {
                let d = o.outline.seg_distance(c, c);
                if d < o.need() + CELL_SLACK {
                    ok = false;
                    break;
                }
                if o.band {
                    band = band.min(d);
                }
            }
            if ok {
                open[j * nx + i] = band;
            }
        }
    }
    let cell_of = |p: DVec2| {
        let (i, j) = (((p.x - x0) / STEP).floor(), ((p.y - z0) / STEP).floor());
        (i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < nz).then_some((i as usize, j as usize))
    };
    // Each front joins the grid at a free cell within 0.35 m it sees in a straight line.
    let mut front_cells = Vec::with_capacity(fronts.len());
    for &f in fronts {
        let (fi, fj) = cell_of(f)?;
        let mut best: Option<(f64, usize)> = None;
        for dj in -4i64..=4 {
            for di in -4i64..=4 {
                let (i, j) = (fi as i64 + di, fj as i64 + dj);
                if i < 0 || j < 0 || i >= nx as i64 || j >= nz as i64 {
                    continue;
                }
                let k = j as usize * nx + i as usize;
                let d = centre(i as usize, j as usize).distance(f);
                if open[k] >= 0.0
                    && d <= 0.35
                    && best.is_none_or(|b| d < b.0)
                    && clear(obstacles, f, centre(i as usize, j as usize))
                {
                    best = Some((d, k));
                }
            }
        }
        front_cells.push(best?.1);
    }
    // The component of the first front (or of the most open cell without fronts).
    let start = match front_cells.first() {
        Some(&k) => k,
        None => (0..open.len()).max_by(|&a, &b| open[a].total_cmp(&open[b]))?,
    };
    if open[start] < 0.0 {
        return None;
    }
    let neighbours = |k: usize| {
        let (i, j) = ((k % nx) as i64, (k / nx) as i64);
        let mut v = [(usize::MAX, 0.0f64); 8];
        let mut n = 0;
        for (di, dj) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
            let (a, b) = (i + di, j + dj);
            if a >= 0 && b >= 0 && a < nx as i64 && b < nz as i64 {
                v[n] = (b as usize * nx + a as usize, if di != 0 && dj != 0 { std::f64::consts::SQRT_2 } else { 1.0 });
                n += 1;
            }
        }
        (v, n)
    };
    let mut comp = vec![false; open.len()];
    let mut stack = vec![start];
    comp[start] = true;
    while let Some(k) = stack.pop() {
        let (v, n) = neighbours(k);
        for &(m, _) in &v[..n] {
            if !comp[m] && open[m] >= 0.0 {
                comp[m] = true;
                stack.push(m);
            }
        }
    }
    if front_cells.iter().any(|&k| !comp[k]) {
        return None;
    }
    // The hub: open space, nearer the middle of the room, a little random.
    let mid = DVec2::new(0.5 * (x0 + x1), 0.5 * (z0 + z1));
    let scale = (x1 - x0).max(z1 - z0);
    let jitter: Vec<f64> = (0..open.len()).map(|_| rng.range(0.0, 0.15)).collect();
    let score = |k: usize| open[k].min(1.2) - 0.4 * centre(k % nx, k / nx).distance(mid) / scale + jitter[k];
    let hub = (0..open.len()).filter(|&k| comp[k]).max_by(|&a, &b| score(a).total_cmp(&score(b)))?;
    // Dijkstra from the hub.
    let mut dist = vec![f64::INFINITY; open.len()];
    let mut prev = vec![usize::MAX; open.len()];
    dist[hub] = 0.0;
    let mut heap = std::collections::BinaryHeap::new();
    heap.push(std::cmp::Reverse((0u64, hub)));
    while let Some(std::cmp::Reverse((dk, k))) = heap.pop() {
        let d = dk as f64 * 1e-6;
        if d > dist[k] + 1e-9 {
            continue;
        }
        let (v, n) = neighbours(k);
        for &(m, w) in &v[..n] {
            if comp[m] && d + w < dist[m] - 1e-9 {
                dist[m] = d + w;
                prev[m] = k;
                heap.push(std::cmp::Reverse(((dist[m] * 1e6) as u64, m)));
            }
        }
    }
    let route = |goal: usize, end: Option<DVec2>| -> Option<Vec<DVec2>> {
        let mut cells = vec![goal];
        let mut k = goal;
        while k != hub {
            k = prev[k];
            if k == usize::MAX {
                return None;
            }
            cells.push(k);
        }
        cells.reverse();
        let mut pts: Vec<DVec2> = cells.iter().map(|&k| centre(k % nx, k / nx)).collect();
        pts.extend(end);
        pull(obstacles, &pts)
    };
    let hub_p = centre(hub % nx, hub / nx);
    let mut to_front = Vec::with_capacity(fronts.len());
    for (&k, &f) in front_cells.iter().zip(fronts) {
        to_front.push(route(k, Some(f))?);
    }
    let spur = if spur {
        let cands: Vec<usize> =
            (0..open.len()).filter(|&k| comp[k] && centre(k % nx, k / nx).distance(hub_p) >= 1.5).collect();
        let best = cands
            .into_iter()
            .max_by(|&a, &b| (open[a].min(1.0) + jitter[a] * 3.0).total_cmp(&(open[b].min(1.0) + jitter[b] * 3.0)));
        best.and_then(|k| route(k, None))
    } else {
        None
    };
    Some(RoomWalk { hub: hub_p, to_front, spur })
}

/// The polyline `pts` with corners cut wherever the straight segment is [`clear`]; `None` if
/// some step of it is not.
fn pull(obstacles: &[Obstacle], pts: &[DVec2]) -> Option<Vec<DVec2>> {
    let mut out = vec![*pts.first()?];
    let mut i = 0;
    while i + 1 < pts.len() {
        let mut j = pts.len() - 1;
        while j > i + 1 && !clear(obstacles, pts[i], pts[j]) {
            j -= 1;
        }
        if !clear(obstacles, pts[i], pts[j]) {
            return None;
        }
        out.push(pts[j]);
        i = j;
    }
    Some(out)
}

/// The tour: depth first from room `root` through the doorways (`doorways[i]` joins the rooms
/// of its two fronts; `front_of[i]` is each side's index into its room's
/// [`RoomWalk::to_front`]), hub to hub, with each big room's spur; it ends where the last room
/// was first reached.
pub(super) fn tour(
    walks: &[Option<RoomWalk>],
    doorways: &[[(usize, DVec2); 2]],
    centres: &[DVec2],
    front_of: &[[usize; 2]],
    root: usize,
    rng: &mut Rng,
) -> Vec<DVec2> {
    let n = walks.len();
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (e, d) in doorways.iter().enumerate() {
        let (a, b) = (d[0].0, d[1].0);
        if walks[a].is_some() && walks[b].is_some() {
            adj[a].push(e);
            adj[b].push(e);
        }
    }
    for list in &mut adj {
        for i in (1..list.len()).rev() {
            let j = rng.below(i + 1);
            list.swap(i, j);
        }
    }
    let mut visited = vec![false; n];
    let mut path = Vec::new();
    let mut last_new = 0;
    let Some(root) = (if walks.get(root).is_some_and(Option::is_some) {
        Some(root)
    } else {
        walks.iter().position(Option::is_some)
    }) else {
        return path;
    };
    let ctx = Tour { walks, doorways, centres, front_of, adj: &adj };
    ctx.visit(root, &mut visited, &mut path, &mut last_new);
    path.truncate(last_new + 1);
    path.dedup_by(|a, b| a.distance(*b) < 1e-9);
    path
}

struct Tour<'a> {
    walks: &'a [Option<RoomWalk>],
    doorways: &'a [[(usize, DVec2); 2]],
    centres: &'a [DVec2],
    front_of: &'a [[usize; 2]],
    adj: &'a [Vec<usize>],
}

impl Tour<'_> {
    fn visit(&self, u: usize, visited: &mut [bool], path: &mut Vec<DVec2>, last_new: &mut usize) {
        visited[u] = true;
        let Some(w) = &self.walks[u] else { return };
        path.push(w.hub);
        if let Some(s) = &w.spur {
            path.extend(s.iter().skip(1));
            path.extend(s.iter().rev().skip(1));
        }
        *last_new = path.len() - 1;
        for &e in &self.adj[u] {
            let side = usize::from(self.doorways[e][0].0 != u);
            let v = self.doorways[e][1 - side].0;
            if visited[v] {
                continue;
            }
            let Some(wv) = &self.walks[v] else { continue };
            let out = &w.to_front[self.front_of[e][side]];
            let into = &wv.to_front[self.front_of[e][1 - side]];
            path.extend(out.iter().skip(1));
            path.push(self.centres[e]);
            path.extend(into.iter().rev());
            self.visit(v, visited, path, last_new);
            path.extend(into.iter().skip(1));
            path.push(self.centres[e]);
            path.extend(out.iter().rev());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distances() {
        let o = Obb::new(DVec2::ZERO, DVec2::new(1.0, 0.5), 0.0);
        assert!((seg_obb(DVec2::new(-3.0, 2.0), DVec2::new(3.0, 2.0), &o) - 1.5).abs() < 1e-12);
        assert_eq!(seg_obb(DVec2::new(-3.0, 0.0), DVec2::new(3.0, 0.0), &o), 0.0);
        // A corner nearest to the segment's interior.
        let d = seg_obb(DVec2::new(2.0, 1.5), DVec2::new(3.0, 0.5), &o);
        assert!((d - seg_point(DVec2::new(2.0, 1.5), DVec2::new(3.0, 0.5), DVec2::new(1.0, 0.5))).abs() < 1e-12);
        // Turned 90°: long along Z.
        let t = Obb::new(DVec2::ZERO, DVec2::new(1.0, 0.5), std::f64::consts::FRAC_PI_2);
        assert!((seg_obb(DVec2::new(-3.0, 2.0), DVec2::new(3.0, 2.0), &t) - 1.0).abs() < 1e-12);
        assert!(o.overlaps(&t, 0.0));
        assert!(!o.overlaps(&Obb::new(DVec2::new(2.6, 0.0), DVec2::new(1.0, 0.5), 0.3), 0.0));
    }
}
