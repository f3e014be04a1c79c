//! Floor plans: rooms as unions of rectangles on a 0.1 m grid, the walls between them, and
//! their doors and windows.
//!
//! A plan is a grid of labels (0 outside, `k + 1` room `k`, [`VOID`] for building space that is
//! not modelled, such as the hotel rooms across a corridor). Walls run along the grid lines
//! wherever the labels on both sides differ ([`Plan::runs`]), so every room is closed by
//! construction; openings are intervals of those lines.

use super::IndoorConfig;
use super::paths::MIN_CORRIDOR;
use crate::rng::Rng;
use glam::DVec2;

/// Grid step (m).
pub(super) const DM: f64 = 0.1;
/// Label of the outside.
pub(super) const OUTSIDE: u16 = 0;
/// Label of unmodelled building space (no walls face it).
pub(super) const VOID: u16 = u16::MAX;
/// Inset (m) of a room rectangle's free box from its sides: a doorway's front point this far
/// from a rectangle side is 0.54 m from the 6 cm wall slab on it, the walk clearance plus the
/// planner's cell slack.
pub(super) const FREE_INSET: f64 = 0.6;
/// How far (m) into a room a walk path goes straight through a doorway before turning.
pub(super) const FRONT_DEPTH: f64 = 0.7;
/// Wall left beside a doorway before a corner or a crossing wall (m): room for the door
/// frame and, on the walk side, part of the walk clearance.
const JAMB: f64 = 0.3;
/// Walkable passages are at least this wide (m): twice the walk clearance plus the door leaf's
/// thickness, so a camera going through the middle stays 0.5 m from the jambs.
pub(super) const PASSAGE_MIN: f64 = 1.05;
/// Shortest shared edge (m) between the two rectangles of an L-shaped room: the walk path
/// crosses it in the middle, 0.5 m from the walls at its ends with margin.
const JUNCTION_MIN: f64 = 1.6;

/// An axis-aligned rectangle in grid steps, `[x0, x1) × [z0, z1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Rect {
    pub x0: i32,
    pub z0: i32,
    pub x1: i32,
    pub z1: i32,
}

impl Rect {
    pub fn new(x0: i32, z0: i32, x1: i32, z1: i32) -> Self {
        Self { x0, z0, x1, z1 }
    }

    pub fn w(&self) -> i32 {
        self.x1 - self.x0
    }

    pub fn d(&self) -> i32 {
        self.z1 - self.z0
    }

    pub fn area(&self) -> f64 {
        f64::from(self.w()) * f64::from(self.d()) * DM * DM
    }

    fn transposed(self) -> Self {
        Self::new(self.z0, self.x0, self.z1, self.x1)
    }

    fn mirrored_x(self, nx: i32) -> Self {
        Self::new(nx - self.x1, self.z0, nx - self.x0, self.z1)
    }

    /// Metres, plan frame: `(x0, z0, x1, z1)`.
    pub fn metres(&self) -> [f64; 4] {
        [f64::from(self.x0) * DM, f64::from(self.z0) * DM, f64::from(self.x1) * DM, f64::from(self.z1) * DM]
    }

    /// The free box (plan metres) walk points of this rectangle stay in, if any.
    pub fn free_box(&self) -> Option<[f64; 4]> {
        let m = self.metres();
        let b = [m[0] + FREE_INSET, m[1] + FREE_INSET, m[2] - FREE_INSET, m[3] - FREE_INSET];
        (b[0] <= b[2] + 1e-9 && b[1] <= b[3] + 1e-9).then_some(b)
    }
}

/// What a room is used for (decides its furniture and finishes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RoomKind {
    /// Sofa, TV, coffee table, shelves.
    Living,
    /// Counters, wall cabinets, a small table.
    Kitchen,
    /// A dining table with chairs, a sideboard.
    Dining,
    /// A bed with nightstands, a wardrobe.
    Bedroom,
    /// A desk, shelves.
    Office,
    /// Bath or shower, toilet, basin.
    Bathroom,
    /// Corridors and entrance halls.
    Hallway,
    /// A hotel room: bed, desk, TV, armchair, wardrobe in the entry.
    Hotel,
}

/// One room.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Room {
    pub kind: RoomKind,
    /// One rectangle, or two for an L-shaped room.
    pub rects: Vec<Rect>,
    /// Ceiling height (m above the floor).
    pub ceiling: f64,
    /// A living room with a kitchen corner (open plan).
    pub kitchen_corner: bool,
}

impl Room {
    pub fn area(&self) -> f64 {
        self.rects.iter().map(Rect::area).sum()
    }
}

/// Direction of a wall line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Axis {
    /// The line `z = line` running along X.
    X,
    /// The line `x = line` running along Z.
    Z,
}

/// A straight stretch `[a, b)` of the grid line `line` between two labels: `neg` on the
/// smaller-coordinate side, `pos` on the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Run {
    pub axis: Axis,
    pub line: i32,
    pub a: i32,
    pub b: i32,
    pub neg: u16,
    pub pos: u16,
}

impl Run {
    pub fn len_m(&self) -> f64 {
        f64::from(self.b - self.a) * DM
    }
}

/// What fills an opening.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum OpeningKind {
    /// A walkable doorway with a door leaf.
    Door,
    /// A walkable opening without a leaf (wide openings between living spaces).
    Arch,
    /// A window.
    Window,
    /// A glass door to the outside (an opening down to the floor).
    GlassDoor,
}

impl OpeningKind {
    /// Walk paths go through it.
    pub fn passage(self) -> bool {
        matches!(self, OpeningKind::Door | OpeningKind::Arch)
    }
}

/// An opening in a wall: the interval `[a, b]` (m, plan frame) along the grid line `line`,
/// from `bottom` to `top` above the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Opening {
    pub axis: Axis,
    pub line: i32,
    pub a: f64,
    pub b: f64,
    pub bottom: f64,
    pub top: f64,
    pub kind: OpeningKind,
    pub neg: u16,
    pub pos: u16,
}

impl Opening {
    pub fn centre(&self) -> f64 {
        0.5 * (self.a + self.b)
    }

    /// The wall run along the opening on the side facing the space `label`.
    pub fn run(&self, label: u16) -> super::shell::SlabRun {
        self.run_on(label, self.neg == label)
    }

    /// The run along the opening facing `label` on the negative side when `neg`.
    pub fn run_on(&self, label: u16, neg: bool) -> super::shell::SlabRun {
        super::shell::SlabRun { axis: self.axis, line: self.line, a: self.a, b: self.b, neg, label }
    }

    pub fn width(&self) -> f64 {
        self.b - self.a
    }

    /// The label on the other side from `label`.
    pub fn other(&self, label: u16) -> u16 {
        if self.neg == label { self.pos } else { self.neg }
    }

    /// A point at lateral position `s` (m along the line) and `depth` into the side of `label`.
    pub fn point(&self, s: f64, depth: f64, label: u16) -> DVec2 {
        let l = f64::from(self.line) * DM;
        let sign = if label == self.neg { -1.0 } else { 1.0 };
        match self.axis {
            Axis::X => DVec2::new(s, l + sign * depth),
            Axis::Z => DVec2::new(l + sign * depth, s),
        }
    }
}

/// Where the two rectangles of an L-shaped room meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Junction {
    pub room: usize,
    /// The rectangle on the `neg` and on the `pos` side of the line.
    pub rects: (usize, usize),
    pub axis: Axis,
    pub line: i32,
    pub a: f64,
    pub b: f64,
}

/// A closed door drawn on a wall (hotel corridors: the doors of the other rooms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct ClosedDoor {
    pub axis: Axis,
    pub line: i32,
    pub centre: f64,
    pub width: f64,
    /// The room it is seen from.
    pub label: u16,
}

/// A stretch of wall kept free of openings for a staircase: `[a, b]` (m) of `line`, on the
/// side (`neg` or not) of room `label`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StairSite {
    pub axis: Axis,
    pub line: i32,
    pub a: f64,
    pub b: f64,
    pub label: u16,
    pub neg: bool,
}

/// A floor plan in its own frame (grid steps from its south-west corner).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Plan {
    pub nx: i32,
    pub nz: i32,
    labels: Vec<u16>,
    pub rooms: Vec<Room>,
    pub void: Vec<Rect>,
    pub openings: Vec<Opening>,
    pub junctions: Vec<Junction>,
    pub closed_doors: Vec<ClosedDoor>,
    pub stair: Option<StairSite>,
}

/// Label of room `k`.
pub(super) fn label_of(room: usize) -> u16 {
    room as u16 + 1
}

/// Room of a label (`None` for the outside and the void).
pub(super) fn room_of(label: u16) -> Option<usize> {
    (label != OUTSIDE && label != VOID).then(|| usize::from(label) - 1)
}

fn dm(m: f64) -> i32 {
    (m / DM).round() as i32
}

fn range_dm(rng: &mut Rng, lo: f64, hi: f64) -> i32 {
    dm(rng.range(lo, hi))
}

/// A corridor width (dm) drawn from `lo..hi` m, never under [`MIN_CORRIDOR`] so that the walk
/// fits down its middle.
fn corridor_dm(rng: &mut Rng, lo: f64, hi: f64) -> i32 {
    range_dm(rng, lo, hi).max((MIN_CORRIDOR / DM).ceil() as i32)
}

impl Plan {
    fn new(nx: i32, nz: i32, rooms: Vec<Room>, void: Vec<Rect>) -> Self {
        let mut labels = vec![OUTSIDE; (nx * nz) as usize];
        let mut fill = |r: &Rect, l: u16| {
            for j in r.z0.max(0)..r.z1.min(nz) {
                for i in r.x0.max(0)..r.x1.min(nx) {
                    labels[(j * nx + i) as usize] = l;
                }
            }
        };
        for r in &void {
            fill(r, VOID);
        }
        for (k, room) in rooms.iter().enumerate() {
            for r in &room.rects {
                fill(r, label_of(k));
            }
        }
        Self {
            nx,
            nz,
            labels,
            rooms,
            void,
            openings: Vec::new(),
            junctions: Vec::new(),
            closed_doors: Vec::new(),
            stair: None,
        }
    }

    /// Label of grid cell `(i, j)` (outside beyond the grid).
    pub fn label(&self, i: i32, j: i32) -> u16 {
        if i < 0 || j < 0 || i >= self.nx || j >= self.nz { OUTSIDE } else { self.labels[(j * self.nx + i) as usize] }
    }

    /// Label at a plan point (m).
    pub fn label_at(&self, p: DVec2) -> u16 {
        self.label((p.x / DM).floor() as i32, (p.y / DM).floor() as i32)
    }

    /// Labels either side of position `k` of `line`: `(neg, pos)`.
    pub fn sides(&self, axis: Axis, line: i32, k: i32) -> (u16, u16) {
        match axis {
            Axis::X => (self.label(k, line - 1), self.label(k, line)),
            Axis::Z => (self.label(line - 1, k), self.label(line, k)),
        }
    }

    fn line_count(&self, axis: Axis) -> (i32, i32) {
        match axis {
            Axis::X => (self.nz + 1, self.nx),
            Axis::Z => (self.nx + 1, self.nz),
        }
    }

    /// Every wall stretch between two different labels, merged along each line.
    pub fn runs(&self) -> Vec<Run> {
        let mut out = Vec::new();
        for axis in [Axis::X, Axis::Z] {
            let (lines, len) = self.line_count(axis);
            for line in 0..lines {
                let mut k = 0;
                while k < len {
                    let (neg, pos) = self.sides(axis, line, k);
                    if neg == pos {
                        k += 1;
                        continue;
                    }
                    let a = k;
                    while k < len && self.sides(axis, line, k) == (neg, pos) {
                        k += 1;
                    }
                    out.push(Run { axis, line, a, b: k, neg, pos });
                }
            }
        }
        out
    }

    /// Runs between labels `a` and `b` (either order), longest first.
    fn runs_between(&self, runs: &[Run], a: u16, b: u16) -> Vec<Run> {
        let mut v: Vec<Run> =
            runs.iter().copied().filter(|r| (r.neg == a && r.pos == b) || (r.neg == b && r.pos == a)).collect();
        v.sort_by_key(|r| std::cmp::Reverse(r.b - r.a));
        v
    }

    /// The rectangle of `room` a walk point at lateral position `s` beside the wall line
    /// belongs to, and that point (`depth` into the room): `None` if it is not in a free box.
    pub fn front(&self, room: usize, axis: Axis, line: i32, s: f64, label_side_neg: bool) -> Option<(usize, DVec2)> {
        let l = f64::from(line) * DM;
        for (ri, r) in self.rooms[room].rects.iter().enumerate() {
            let m = r.metres();
            let Some(fb) = r.free_box() else { continue };
            let (on_edge, lat_ok, size) = match axis {
                Axis::X => {
                    let edge = if label_side_neg { r.z1 == line } else { r.z0 == line };
                    (edge, s >= fb[0] - 1e-9 && s <= fb[2] + 1e-9, m[3] - m[1])
                }
                Axis::Z => {
                    let edge = if label_side_neg { r.x1 == line } else { r.x0 == line };
                    (edge, s >= fb[1] - 1e-9 && s <= fb[3] + 1e-9, m[2] - m[0])
                }
            };
            if !on_edge || !lat_ok {
                continue;
            }
            let depth = FRONT_DEPTH.min(0.5 * size);
            if depth < FREE_INSET - 1e-9 {
                continue;
            }
            let sign = if label_side_neg { -1.0 } else { 1.0 };
            let p = match axis {
                Axis::X => DVec2::new(s, l + sign * depth),
                Axis::Z => DVec2::new(l + sign * depth, s),
            };
            return Some((ri, p));
        }
        None
    }

    /// Whether `[a, b]` on the line keeps `gap` from every opening already on it.
    fn free_on_line(&self, axis: Axis, line: i32, a: f64, b: f64, gap: f64) -> bool {
        let stair_free =
            self.stair.is_none_or(|s| s.axis != axis || s.line != line || b + gap <= s.a || a - gap >= s.b);
        stair_free && self.openings.iter().all(|o| o.axis != axis || o.line != line || b + gap <= o.a || a - gap >= o.b)
    }

    /// Keeps a stretch of wall free of openings for a staircase: 4.6 m (or what there is) of
    /// a wall at least 5 m long in a living or dining room at least 3.5 m wide.
    fn reserve_stair(&mut self, rng: &mut Rng) {
        let runs = self.runs();
        let mut sites = Vec::new();
        for r in &runs {
            for (label, neg) in [(r.neg, true), (r.pos, false)] {
                let Some(k) = room_of(label) else { continue };
                let room = &self.rooms[k];
                let wide = room.rects[0].w().min(room.rects[0].d()) >= 35;
                if matches!(room.kind, RoomKind::Living | RoomKind::Dining) && wide && r.len_m() >= 5.0 {
                    sites.push((*r, label, neg));
                }
            }
        }
        if sites.is_empty() {
            return;
        }
        let (r, label, neg) = sites[rng.below(sites.len())];
        let len = (r.len_m() - 0.6).min(4.6);
        let a = f64::from(r.a) * DM + 0.3 + rng.range(0.0, r.len_m() - 0.6 - len);
        self.stair = Some(StairSite { axis: r.axis, line: r.line, a, b: a + len, label, neg });
    }

    /// Tries to open a walkable passage between rooms `u` and `v`.
    fn passage(&mut self, runs: &[Run], u: usize, v: usize, rng: &mut Rng) -> bool {
        let (lu, lv) = (label_of(u), label_of(v));
        let living =
            |k: RoomKind| matches!(k, RoomKind::Living | RoomKind::Dining | RoomKind::Kitchen | RoomKind::Hallway);
        let (ku, kv) = (self.rooms[u].kind, self.rooms[v].kind);
        let wide = living(ku) && living(kv) && ku != kv && rng.chance(0.5);
        let ceiling = self.rooms[u].ceiling.min(self.rooms[v].ceiling);
        // Passages are 2.25–2.4 m high (a lintel of at least 5 cm under a 2.3 m ceiling): a
        // 1.9 m camera bobbing 3 cm passes 0.3 m under it.
        let top = rng.range(2.25, 2.4).min(ceiling - 0.05);
        for run in self.runs_between(runs, lu, lv) {
            let len = run.len_m();
            let max_w = len - 2.0 * JAMB;
            if max_w < PASSAGE_MIN {
                continue;
            }
            let w = if wide { rng.range(1.4, 2.4) } else { rng.range(PASSAGE_MIN, 1.2) }.min(max_w);
            let (ra, rb) = (f64::from(run.a) * DM + JAMB + 0.5 * w, f64::from(run.b) * DM - JAMB - 0.5 * w);
            for _ in 0..12 {
                let c = (rng.range(ra, rb.max(ra)) / DM).round() * DM;
                let (a, b) = (c - 0.5 * w, c + 0.5 * w);
                if a < f64::from(run.a) * DM + JAMB - 1e-9 || b > f64::from(run.b) * DM - JAMB + 1e-9 {
                    continue;
                }
                if !self.free_on_line(run.axis, run.line, a, b, 0.4) {
                    continue;
                }
                let (nr, pr) = (room_of(run.neg).unwrap_or(0), room_of(run.pos).unwrap_or(0));
                if self.front(nr, run.axis, run.line, c, true).is_none()
                    || self.front(pr, run.axis, run.line, c, false).is_none()
                {
                    continue;
                }
                let kind = if wide || rng.chance(0.1) { OpeningKind::Arch } else { OpeningKind::Door };
                self.openings.push(Opening {
                    axis: run.axis,
                    line: run.line,
                    a,
                    b,
                    bottom: 0.0,
                    top,
                    kind,
                    neg: run.neg,
                    pos: run.pos,
                });
                return true;
            }
        }
        false
    }

    /// Joins all rooms by passages along a random spanning tree (bathrooms are leaves), plus a
    /// few extra passages that make loops. False if some room cannot be reached.
    fn connect(&mut self, rng: &mut Rng, root: usize) -> bool {
        let runs = self.runs();
        let n = self.rooms.len();
        let adjacent = |a: usize, b: usize| {
            runs.iter().any(|r| {
                (r.neg == label_of(a) && r.pos == label_of(b)) || (r.neg == label_of(b) && r.pos == label_of(a))
            })
        };
        let mut linked = vec![false; n];
        linked[root] = true;
        let mut tree = Vec::new();
        loop {
            let mut cands: Vec<(usize, usize)> = Vec::new();
            for u in 0..n {
                if !linked[u] || self.rooms[u].kind == RoomKind::Bathroom {
                    continue;
                }
                for (v, &done) in linked.iter().enumerate() {
                    if !done && adjacent(u, v) {
                        cands.push((u, v));
                    }
                }
            }
            if cands.is_empty() {
                break;
            }
            let mut done = false;
            while !cands.is_empty() {
                let k = rng.below(cands.len());
                let (u, v) = cands.swap_remove(k);
                if self.passage(&runs, u, v, rng) {
                    linked[v] = true;
                    tree.push((u.min(v), u.max(v)));
                    done = true;
                    break;
                }
            }
            if !done {
                break;
            }
        }
        if linked.iter().any(|&l| !l) {
            return false;
        }
        for u in 0..n {
            for v in u + 1..n {
                let bath = self.rooms[u].kind == RoomKind::Bathroom || self.rooms[v].kind == RoomKind::Bathroom;
                if !bath && !tree.contains(&(u, v)) && adjacent(u, v) && rng.chance(0.2) {
                    self.passage(&runs, u, v, rng);
                }
            }
        }
        true
    }

    /// Windows (and some glass doors) on the outside walls of every room.
    fn add_windows(&mut self, cfg: &IndoorConfig, rng: &mut Rng) {
        let runs = self.runs();
        for run in runs {
            let (label, other) = if run.neg == OUTSIDE { (run.pos, run.neg) } else { (run.neg, run.pos) };
            let Some(room) = room_of(label) else { continue };
            if other != OUTSIDE {
                continue;
            }
            let kind = self.rooms[room].kind;
            let ceiling = self.rooms[room].ceiling;
            let want = match kind {
                RoomKind::Hallway => 0.4,
                RoomKind::Bathroom => 0.7,
                _ => 0.95,
            };
            let len = run.len_m();
            if len < 1.6 || !rng.chance(want) {
                continue;
            }
            let glass = matches!(kind, RoomKind::Living | RoomKind::Dining | RoomKind::Bedroom | RoomKind::Hotel)
                && rng.chance(cfg.glass_door_probability);
            let count = ((len / rng.range(2.6, 4.2)).floor() as usize).clamp(1, 4);
            let slot = len / count as f64;
            for k in 0..count {
                let max_w = slot - 0.8;
                if max_w < 0.6 {
                    continue;
                }
                let w = match kind {
                    RoomKind::Bathroom => rng.range(0.6, 0.9),
                    RoomKind::Living | RoomKind::Hotel => rng.range(1.0, 2.4),
                    _ => rng.range(0.8, 1.8),
                }
                .min(max_w);
                let mid = f64::from(run.a) * DM + slot * (k as f64 + 0.5) + rng.range(-0.15, 0.15) * (slot - w - 0.8);
                let (a, b) = (((mid - 0.5 * w) / DM).round() * DM, ((mid + 0.5 * w) / DM).round() * DM);
                if a < f64::from(run.a) * DM + 0.4 - 1e-9 || b > f64::from(run.b) * DM - 0.4 + 1e-9 {
                    continue;
                }
                if !self.free_on_line(run.axis, run.line, a, b, 0.4) {
                    continue;
                }
                let (bottom, top, kind) = if glass && k == 0 {
                    (0.0, (ceiling - 0.15).min(rng.range(2.1, 2.4)), OpeningKind::GlassDoor)
                } else {
                    // Sill 0.8–1.0 m, window 1.2–1.6 m high, at least 0.15 m under the ceiling.
                    let sill = if kind == RoomKind::Bathroom { rng.range(0.95, 1.2) } else { rng.range(0.8, 1.0) };
                    let h = rng.range(1.2, 1.6).min(ceiling - 0.15 - sill);
                    (sill, sill + h, OpeningKind::Window)
                };
                self.openings.push(Opening {
                    axis: run.axis,
                    line: run.line,
                    a,
                    b,
                    bottom,
                    top,
                    kind,
                    neg: run.neg,
                    pos: run.pos,
                });
            }
        }
    }

    /// The junctions of L-shaped rooms.
    fn find_junctions(&mut self) {
        for (k, room) in self.rooms.iter().enumerate() {
            if room.rects.len() != 2 {
                continue;
            }
            let (r0, r1) = (room.rects[0], room.rects[1]);
            let shared = |lo0: i32, hi0: i32, lo1: i32, hi1: i32| (lo0.max(lo1), hi0.min(hi1));
            let j = if r0.z1 == r1.z0 || r1.z1 == r0.z0 {
                let (a, b) = shared(r0.x0, r0.x1, r1.x0, r1.x1);
                let (line, neg) = if r0.z1 == r1.z0 { (r0.z1, 0) } else { (r0.z0, 1) };
                Some((Axis::X, line, a, b, neg))
            } else if r0.x1 == r1.x0 || r1.x1 == r0.x0 {
                let (a, b) = shared(r0.z0, r0.z1, r1.z0, r1.z1);
                let (line, neg) = if r0.x1 == r1.x0 { (r0.x1, 0) } else { (r0.x0, 1) };
                Some((Axis::Z, line, a, b, neg))
            } else {
                None
            };
            if let Some((axis, line, a, b, neg)) = j {
                self.junctions.push(Junction {
                    room: k,
                    rects: if neg == 0 { (0, 1) } else { (1, 0) },
                    axis,
                    line,
                    a: f64::from(a) * DM,
                    b: f64::from(b) * DM,
                });
            }
        }
    }

    /// The rooms' rectangles all within the grid, sides in range, L junctions wide enough.
    fn valid(&self, cfg: &IndoorConfig) -> bool {
        let max = dm(cfg.room_side.1);
        let sizes_ok = self.rooms.iter().all(|room| {
            let (mut x0, mut z0, mut x1, mut z1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
            for r in &room.rects {
                x0 = x0.min(r.x0);
                z0 = z0.min(r.z0);
                x1 = x1.max(r.x1);
                z1 = z1.max(r.z1);
            }
            let (w, d) = (x1 - x0, z1 - z0);
            // Rooms other than corridors at most 2.6 times as long as wide.
            let slim = room.kind != RoomKind::Hallway && f64::from(w.max(d)) > 2.6 * f64::from(w.min(d));
            w <= max && d <= max && !slim && room.rects.iter().all(|r| r.free_box().is_some())
        });
        sizes_ok
            && self.junctions.iter().all(|j| j.b - j.a >= JUNCTION_MIN - 1e-9)
            && self.junctions.len() == self.rooms.iter().filter(|r| r.rects.len() == 2).count()
    }
}

/// Ceiling heights: one storey height per building, a little lower over corridors and
/// bathrooms (dropped ceilings over ducts), sometimes higher over the living room.
fn ceiling_heights(cfg: &IndoorConfig, rng: &mut Rng, rooms: &mut [Room]) {
    let (lo, hi) = cfg.ceiling;
    // Most homes have 2.4–2.8 m; old town houses and lofts 3–4 m.
    let base = if rng.chance(0.2) { rng.range(3.0, hi) } else { rng.range(lo.max(2.4), 2.8f64.min(hi)) };
    for room in rooms.iter_mut() {
        let h = match room.kind {
            RoomKind::Hallway | RoomKind::Bathroom if rng.chance(0.4) => base - rng.range(0.05, 0.25),
            RoomKind::Living if rng.chance(0.2) => base + rng.range(0.2, 0.8),
            _ => base,
        };
        room.ceiling = h.clamp(lo.max(2.3), hi);
    }
}

/// Splits `r` in two across its longer side at 30–70 %, both parts at least `min` long.
fn split(r: Rect, min: i32, rng: &mut Rng) -> Option<(Rect, Rect)> {
    let along_x = if r.w() >= 2 * min && r.d() >= 2 * min {
        if f64::from(r.w()) > 1.3 * f64::from(r.d()) {
            true
        } else if f64::from(r.d()) > 1.3 * f64::from(r.w()) {
            false
        } else {
            rng.chance(0.5)
        }
    } else if r.w() >= 2 * min {
        true
    } else if r.d() >= 2 * min {
        false
    } else {
        return None;
    };
    let len = if along_x { r.w() } else { r.d() };
    let t = (f64::from(len) * rng.range(0.3, 0.7)).round() as i32;
    let t = t.clamp(min, len - min);
    Some(if along_x {
        (Rect::new(r.x0, r.z0, r.x0 + t, r.z1), Rect::new(r.x0 + t, r.z0, r.x1, r.z1))
    } else {
        (Rect::new(r.x0, r.z0, r.x1, r.z0 + t), Rect::new(r.x0, r.z0 + t, r.x1, r.z1))
    })
}

/// Length of the edge rectangles `a` and `b` share (0 if they only touch at a corner).
fn shared_edge(a: &Rect, b: &Rect) -> i32 {
    if a.x1 == b.x0 || b.x1 == a.x0 {
        (a.z1.min(b.z1) - a.z0.max(b.z0)).max(0)
    } else if a.z1 == b.z0 || b.z1 == a.z0 {
        (a.x1.min(b.x1) - a.x0.max(b.x0)).max(0)
    } else {
        0
    }
}

/// A home: a rectangle cut into rooms by a slicing tree, optionally with a corridor strip
/// along its long side first, and two rooms merged into an L.
fn home(cfg: &IndoorConfig, rng: &mut Rng) -> Option<Plan> {
    let min = dm(cfg.room_side.0.max(2.5)) + 1;
    let (lo, hi) = (cfg.rooms.0.clamp(2, 6), cfg.rooms.1.clamp(2, 6).max(cfg.rooms.0.clamp(2, 6)));
    let n = lo + rng.below(hi - lo + 1);
    let merge = n >= 3 && rng.chance(cfg.l_room_probability);
    let corridor = n >= 4 && rng.chance(cfg.corridor_probability);
    let leaves_wanted = n + usize::from(merge);
    // Floor area: a 16–35 m² living room, 9–20 m² for each other room.
    let mut area = rng.range(16.0, 35.0);
    for _ in 1..leaves_wanted {
        area += rng.range(9.0, 20.0);
    }
    let aspect = rng.range(1.0, 1.8);
    let mut w = dm((area * aspect).sqrt());
    let mut d = dm(area / (area * aspect).sqrt());
    let cw = corridor_dm(rng, cfg.corridor_width.0, cfg.corridor_width.1);
    if corridor {
        d = d.max(2 * min + cw);
        w = w.max(2 * min + 2);
    }
    w = w.max(min);
    d = d.max(min);
    let mut leaves: Vec<Rect> = Vec::new();
    let mut fixed: Vec<Rect> = Vec::new();
    let mut corridor_rect = None;
    if corridor {
        let zc = min + rng.below((d - 2 * min - cw + 1).max(1) as usize) as i32;
        let end = rng.chance(0.5) && w - 2 * min >= 28;
        let xe = if end { w - range_dm(rng, 2.8, 5.0).min(w - 2 * min) } else { w };
        leaves.push(Rect::new(0, 0, xe, zc));
        leaves.push(Rect::new(0, zc + cw, xe, d));
        let c = Rect::new(0, zc, xe, zc + cw);
        corridor_rect = Some(c);
        fixed.push(c);
        if xe < w {
            fixed.push(Rect::new(xe, 0, w, d));
        }
    } else {
        leaves.push(Rect::new(0, 0, w, d));
    }
    while leaves.len() + fixed.len() < leaves_wanted {
        let splittable: Vec<usize> =
            (0..leaves.len()).filter(|&k| leaves[k].w() >= 2 * min || leaves[k].d() >= 2 * min).collect();
        if splittable.is_empty() {
            return None;
        }
        // The biggest leaf is split most often.
        let total: f64 = splittable.iter().map(|&k| leaves[k].area()).sum();
        let mut x = rng.range(0.0, total);
        let mut pick = splittable[0];
        for &k in &splittable {
            x -= leaves[k].area();
            if x <= 0.0 {
                pick = k;
                break;
            }
        }
        let (a, b) = split(leaves[pick], min, rng)?;
        leaves[pick] = a;
        leaves.push(b);
    }
    if leaves.len() + fixed.len() > leaves_wanted {
        return None;
    }
    let mut all: Vec<Rect> = leaves;
    all.extend(fixed.iter().copied());
    // Orientation: transpose and mirror the whole plan at random.
    let (mut nx, mut nz) = (w, d);
    if rng.chance(0.5) {
        all = all.into_iter().map(Rect::transposed).collect();
        corridor_rect = corridor_rect.map(Rect::transposed);
        std::mem::swap(&mut nx, &mut nz);
    }
    if rng.chance(0.5) {
        all = all.into_iter().map(|r| r.mirrored_x(nx)).collect();
        corridor_rect = corridor_rect.map(|r| r.mirrored_x(nx));
    }
    let mut rooms: Vec<Room> = all
        .iter()
        .map(|&r| Room {
            kind: if Some(r) == corridor_rect { RoomKind::Hallway } else { RoomKind::Bedroom },
            rects: vec![r],
            ceiling: 2.5,
            kitchen_corner: false,
        })
        .collect();
    if merge {
        let mut pairs = Vec::new();
        for i in 0..rooms.len() {
            for j in i + 1..rooms.len() {
                if rooms[i].kind == RoomKind::Hallway || rooms[j].kind == RoomKind::Hallway {
                    continue;
                }
                let (a, b) = (rooms[i].rects[0], rooms[j].rects[0]);
                let s = shared_edge(&a, &b);
                let vertical = a.x1 == b.x0 || b.x1 == a.x0;
                let (la, lb) = if vertical { (a.d(), b.d()) } else { (a.w(), b.w()) };
                // An L: the shared edge is shorter than one of the two sides it lies on.
                if f64::from(s) * DM >= JUNCTION_MIN + 0.4 && (s < la || s < lb) {
                    pairs.push((i, j));
                }
            }
        }
        if pairs.is_empty() {
            return None;
        }
        let (i, j) = *rng.pick(&pairs);
        let (big, small) = if rooms[i].area() >= rooms[j].area() { (i, j) } else { (j, i) };
        let r = rooms[small].rects[0];
        rooms[big].rects.push(r);
        rooms.remove(small);
    }
    assign_kinds(rng, &mut rooms);
    ceiling_heights(cfg, rng, &mut rooms);
    let mut plan = Plan::new(nx, nz, rooms, Vec::new());
    plan.find_junctions();
    if !plan.valid(cfg) {
        return None;
    }
    let root = plan
        .rooms
        .iter()
        .position(|r| r.kind == RoomKind::Hallway)
        .or_else(|| plan.rooms.iter().position(|r| r.kind == RoomKind::Living))
        .unwrap_or(0);
    if rng.chance(cfg.stair_probability) {
        plan.reserve_stair(rng);
    }
    if !plan.connect(rng, root) {
        return None;
    }
    plan.add_windows(cfg, rng);
    plan.openings.iter().any(|o| !o.kind.passage()).then_some(plan)
}

/// Room uses by size: the largest is the living room, the smallest a bathroom (with three
/// rooms or more), then a kitchen, bedrooms, an office or a dining room.
fn assign_kinds(rng: &mut Rng, rooms: &mut [Room]) {
    let mut order: Vec<usize> = (0..rooms.len()).filter(|&k| rooms[k].kind != RoomKind::Hallway).collect();
    order.sort_by(|&a, &b| rooms[b].area().total_cmp(&rooms[a].area()).then(a.cmp(&b)));
    // The living room is the largest room at least 3.2 m wide (a sofa facing a TV).
    let wide = |k: usize| rooms[k].rects[0].w().min(rooms[k].rects[0].d()) >= 32;
    if let Some(i) = order.iter().position(|&k| wide(k)) {
        let k = order.remove(i);
        order.insert(0, k);
    }
    let Some((&living, rest)) = order.split_first() else {
        return;
    };
    rooms[living].kind = RoomKind::Living;
    let mut rest: Vec<usize> = rest.to_vec();
    if rest.len() >= 2 {
        let bath = rest.pop().unwrap_or(living);
        rooms[bath].kind = RoomKind::Bathroom;
    }
    let open_plan = rooms[living].rects.len() == 2 && rng.chance(0.6) || rest.is_empty();
    rooms[living].kitchen_corner = open_plan && rng.chance(0.7);
    if !rooms[living].kitchen_corner && !rest.is_empty() {
        let k = rng.below(rest.len());
        let kitchen = rest.remove(k);
        rooms[kitchen].kind = RoomKind::Kitchen;
    }
    // The first bedroom is the squarest room left (a bed needs 2 m plus room to walk round).
    let side = |k: usize| rooms[k].rects.iter().map(|r| r.w().min(r.d())).max().unwrap_or(0);
    if let Some(i) = (0..rest.len()).max_by_key(|&i| (side(rest[i]), std::cmp::Reverse(i))) {
        rest.swap(0, i);
    }
    for (n, &k) in rest.iter().enumerate() {
        rooms[k].kind = if n == 0 {
            RoomKind::Bedroom
        } else {
            *rng.pick(&[RoomKind::Bedroom, RoomKind::Office, RoomKind::Dining, RoomKind::Bedroom])
        };
    }
}

/// A hotel: a corridor with one or two rooms on one side, each an L of entry and bedroom
/// with a bathroom off the entry; the corridor's other side is other rooms (void) with
/// their doors drawn on the wall.
fn hotel(cfg: &IndoorConfig, rng: &mut Rng) -> Option<Plan> {
    let count = if cfg.rooms.1 >= 5 && rng.chance(0.4) { 2 } else { 1 };
    let cw = corridor_dm(rng, cfg.corridor_width.0.max(1.5), cfg.corridor_width.1.max(1.6));
    let back = 40;
    let depth = range_dm(rng, 6.0, 8.0);
    let entry_w = range_dm(rng, 1.6, 1.8);
    let entry_d = range_dm(rng, 2.4, 3.0);
    let lead = range_dm(rng, 2.0, 5.0);
    let tail = range_dm(rng, 2.0, 5.0);
    let mut rooms = Vec::new();
    let mut void = vec![];
    let mut x = lead;
    let mut layouts = Vec::new();
    for _ in 0..count {
        let w = range_dm(rng, 3.4, 4.6);
        layouts.push((x, w));
        x += w;
    }
    let nx = x + tail;
    let z0 = back + cw;
    let nz = z0 + depth;
    void.push(Rect::new(0, 0, nx, back));
    void.push(Rect::new(0, z0, lead, nz));
    void.push(Rect::new(x, z0, nx, nz));
    rooms.push(Room {
        kind: RoomKind::Hallway,
        rects: vec![Rect::new(0, back, nx, z0)],
        ceiling: 2.5,
        kitchen_corner: false,
    });
    for &(x0, w) in &layouts {
        let entry = Rect::new(x0, z0, x0 + entry_w, z0 + entry_d);
        let bath = Rect::new(x0 + entry_w, z0, x0 + w, z0 + entry_d);
        let main = Rect::new(x0, z0 + entry_d, x0 + w, nz);
        rooms.push(Room { kind: RoomKind::Hotel, rects: vec![main, entry], ceiling: 2.5, kitchen_corner: false });
        rooms.push(Room { kind: RoomKind::Bathroom, rects: vec![bath], ceiling: 2.5, kitchen_corner: false });
    }
    ceiling_heights(cfg, rng, &mut rooms);
    let mirror = rng.chance(0.5);
    let transpose = rng.chance(0.5);
    let fix = |r: Rect| {
        let r = if mirror { r.mirrored_x(nx) } else { r };
        if transpose { r.transposed() } else { r }
    };
    for room in &mut rooms {
        room.rects = room.rects.iter().map(|&r| fix(r)).collect();
    }
    let void: Vec<Rect> = void.into_iter().map(fix).collect();
    let (px, pz) = if transpose { (nz, nx) } else { (nx, nz) };
    let mut plan = Plan::new(px, pz, rooms, void);
    plan.find_junctions();
    if !plan.valid(cfg) {
        return None;
    }
    let runs = plan.runs();
    for k in 0..count {
        let (hotel_room, bath) = (1 + 2 * k, 2 + 2 * k);
        if !plan.passage(&runs, 0, hotel_room, rng) || !plan.passage(&runs, hotel_room, bath, rng) {
            return None;
        }
    }
    for o in &mut plan.openings {
        o.kind = OpeningKind::Door;
    }
    plan.add_windows(cfg, rng);
    // The corridor wall facing the void gets the doors of the other rooms every 3.5–4.5 m.
    let hall = label_of(0);
    for run in runs.iter().filter(|r| (r.neg == hall && r.pos == VOID) || (r.pos == hall && r.neg == VOID)) {
        let mut s = f64::from(run.a) * DM + rng.range(1.0, 2.5);
        while s < f64::from(run.b) * DM - 1.0 {
            plan.closed_doors.push(ClosedDoor { axis: run.axis, line: run.line, centre: s, width: 0.9, label: hall });
            s += rng.range(3.5, 4.5);
        }
    }
    plan.openings.iter().any(|o| !o.kind.passage()).then_some(plan)
}

/// Two rooms side by side, for the (never expected) case that random plans keep failing.
fn fallback(cfg: &IndoorConfig) -> Plan {
    let rooms = vec![
        Room { kind: RoomKind::Living, rects: vec![Rect::new(0, 0, 50, 45)], ceiling: 2.6, kitchen_corner: true },
        Room { kind: RoomKind::Bedroom, rects: vec![Rect::new(50, 0, 90, 45)], ceiling: 2.6, kitchen_corner: false },
    ];
    let mut plan = Plan::new(90, 45, rooms, Vec::new());
    plan.openings.push(Opening {
        axis: Axis::Z,
        line: 50,
        a: 1.5,
        b: 2.7,
        bottom: 0.0,
        top: 2.3,
        kind: OpeningKind::Door,
        neg: label_of(0),
        pos: label_of(1),
    });
    plan.add_windows(cfg, &mut Rng::new(1));
    for (line, a, b) in [(0, 1.5, 3.0), (0, 6.2, 7.6)] {
        let label = if a < 5.0 { label_of(0) } else { label_of(1) };
        if plan.free_on_line(Axis::X, line, a, b, 0.4) {
            plan.openings.push(Opening {
                axis: Axis::X,
                line,
                a,
                b,
                bottom: 0.9,
                top: 2.3,
                kind: OpeningKind::Window,
                neg: OUTSIDE,
                pos: label,
            });
        }
    }
    plan
}

/// A random plan for `cfg`.
pub(super) fn generate(cfg: &IndoorConfig, rng: &mut Rng) -> Plan {
    let hotel_world = rng.chance(cfg.hotel_probability);
    for _ in 0..400 {
        let plan = if hotel_world { hotel(cfg, rng) } else { home(cfg, rng) };
        if let Some(p) = plan {
            return p;
        }
    }
    fallback(cfg)
}
