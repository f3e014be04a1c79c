//! Furnishing: which pieces each kind of room gets, where they may stand, and the walk
//! through the furnished room.
//!
//! Pieces are tried in order of importance (the bed before the rug) at random spots — backs
//! against a wall, or free-standing in a group (sofa facing the TV, chairs round a table) —
//! and a spot is taken only if the piece
//! * stays inside the room, clear of the walls ([`inside`]);
//! * does not overlap an earlier piece at the same heights (a picture may hang over a sofa)
//!   nor the space in front of one (a wardrobe's doors, a bed's foot);
//! * keeps doorways free (1.3 m deep in front of each: the walk's way in) and windows free
//!   from the sill up.
//!
//! Then the walk through the room is planned round the furniture ([`plan_room`]); if a
//! doorway cannot be reached, the piece whose removal opens the way (trying the least
//! important first) is taken out again. With models in [`Assets`](crate::synth::assets::Assets),
//! a share of the pieces of each class is a real model of about the wanted size instead.

use super::paths::{Obb, Obstacle, RoomWalk, flat, obstacle, plan_room};
use super::plan::{Axis, OpeningKind, Plan, RoomKind, label_of, room_of};
use super::props::{self, Frame, Kit, Mats, PieceKind};
use super::shell::{Leaf, SlabRun, T_ROOM};
use super::{Builder, FLOOR};
use crate::rng::Rng;
use crate::synth::assets::ModelClass;
use crate::synth::material::Material;
use crate::synth::primitive::{MeshInstance, Shape};
use glam::{DVec2, DVec3};
use std::f64::consts::{FRAC_PI_2, PI};

use super::paths::OVERHEAD;

/// A piece that has been placed: its outline and vertical extent (m above the floor).
#[derive(Debug, Clone, Copy)]
struct Placed {
    body: Obb,
    lo: f64,
    hi: f64,
}

/// Space where nothing may stand between heights `lo` and `hi` (m above the floor).
#[derive(Debug, Clone, Copy)]
struct Zone {
    obb: Obb,
    lo: f64,
    hi: f64,
}

/// One placed piece for the report: its kind, its top (m above the floor) and whether it is a
/// model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Reported {
    pub kind: PieceKind,
    pub top: f64,
    pub model: bool,
    pub object: u32,
}

/// A wall face of a room: a slab run's face and the room's label.
#[derive(Debug, Clone, Copy)]
struct Face {
    run: SlabRun,
}

impl Face {
    fn len(&self) -> f64 {
        self.run.b - self.run.a
    }

    /// The frame of a piece whose back touches this face at position `s`, `gap` off it.
    fn frame(&self, s: f64, gap: f64) -> Frame {
        let n = self.run.normal();
        Frame::new(self.run.point(s, T_ROOM + gap), n.x.atan2(n.y))
    }
}

/// Whether `p` is inside the room labelled `label` with `margin` to its walls.
pub(super) fn inside(plan: &Plan, label: u16, p: DVec2, margin: f64) -> bool {
    [DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0), DVec2::new(-1.0, 1.0)]
        .iter()
        .all(|d| plan.label_at(p + *d * margin) == label)
}

/// Highest point of parts above the floor (m).
fn top_of(parts: &[(Shape, u16)]) -> f64 {
    parts.iter().map(|(s, _)| -s.top_y() - FLOOR).fold(0.0, f64::max)
}

pub(super) struct Furnisher<'a, 'b> {
    pub b: &'b mut Builder<'a>,
    pub plan: &'b Plan,
    pub runs: &'b [SlabRun],
    pub m: &'b Mats,
    pub rng: Rng,
    pub model_share: f64,
    placed: Vec<Placed>,
    zones: Vec<Zone>,
    pub report: Vec<Reported>,
    /// Placed pieces: object and room, in placement order.
    pieces: Vec<(u32, usize)>,
    /// The object each of the builder's lamps belongs to.
    lamp_objects: Vec<u32>,
    /// Door leaves: object and the room they swing into.
    leaves: Vec<(u32, usize)>,
    /// Per room, its doorway fronts and how it is walked.
    pub fronts: Vec<Vec<DVec2>>,
    pub walks: Vec<Option<RoomWalk>>,
    /// Per room, its wall paint.
    wall_paint: Vec<u16>,
    /// Per room: materials of its lamp shades, woods and fabrics picked once.
    style: RoomPick,
}

/// The few materials a room's pieces share.
#[derive(Debug, Clone, Copy, Default)]
struct RoomPick {
    wood: u16,
    wood2: u16,
    lacquer: u16,
    fabric: u16,
    cushion: u16,
    handle: u16,
}

impl<'a, 'b> Furnisher<'a, 'b> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        b: &'b mut Builder<'a>,
        plan: &'b Plan,
        runs: &'b [SlabRun],
        m: &'b Mats,
        rng: Rng,
        cfg: &super::IndoorConfig,
        leaves: &[Leaf],
        fronts: Vec<Vec<DVec2>>,
        wall_paint: Vec<u16>,
    ) -> Self {
        let lamps = b.lamps.len();
        let mut f = Self {
            b,
            plan,
            runs,
            m,
            rng,
            model_share: cfg.model_share,
            placed: Vec::new(),
            zones: Vec::new(),
            report: Vec::new(),
            pieces: Vec::new(),
            lamp_objects: vec![0; lamps],
            leaves: leaves.iter().map(|l| (l.object, l.room)).collect(),
            walks: vec![None; fronts.len()],
            fronts,
            wall_paint,
            style: RoomPick::default(),
        };
        for l in leaves {
            f.placed.push(Placed { body: l.obb, lo: 0.0, hi: 2.4 });
        }
        f.opening_zones();
        f
    }

    /// Doorways: 1.3 m deep on both sides (the walk's front point 0.7 m in and its clearance)
    /// from a rug's height to the ceiling lights'; glass doors 0.9 m. Windows: 0.6 m deep from 3 cm under the
    /// sill to the top.
    fn opening_zones(&mut self) {
        for o in &self.plan.openings {
            for label in [o.neg, o.pos] {
                if room_of(label).is_none() {
                    continue;
                }
                let run = o.run(label);
                let (depth, lo, hi, grow) = match o.kind {
                    OpeningKind::Window => (0.6, o.bottom - 0.03, o.top, 0.05),
                    OpeningKind::GlassDoor => (0.9, 0.006, OVERHEAD, 0.1),
                    _ => (1.3, 0.006, OVERHEAD, 0.15),
                };
                let c = run.point(o.centre(), 0.5 * depth);
                let half = match o.axis {
                    Axis::X => DVec2::new(0.5 * o.width() + grow, 0.5 * depth),
                    Axis::Z => DVec2::new(0.5 * depth, 0.5 * o.width() + grow),
                };
                self.zones.push(Zone { obb: Obb::new(c, half, 0.0), lo, hi });
            }
        }
    }

    /// Tries to place `kit` with outline `body` (and the space `clear` in front of it kept
    /// free) in room `label`; adds it to the world if every rule holds.
    fn commit(&mut self, label: u16, kind: PieceKind, kit: Kit, body: Obb, clear: Option<Obb>, model: bool) -> bool {
        if !body.samples().iter().all(|&p| inside(self.plan, label, p, T_ROOM)) {
            return false;
        }
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for (s, _) in &kit.parts {
            let (_, y0, y1) = flat(s);
            lo = lo.min(-y1 - FLOOR);
            hi = hi.max(-y0 - FLOOR);
        }
        let rug = hi <= 0.006;
        for p in &self.placed {
            let rug_p = p.hi <= 0.006;
            if rug != rug_p {
                continue;
            }
            if p.lo < hi && lo < p.hi && body.overlaps(&p.body, 0.02) {
                return false;
            }
        }
        for z in &self.zones {
            if z.lo < hi && lo < z.hi && body.overlaps(&z.obb, 0.0) {
                return false;
            }
        }
        if let Some(c) = clear {
            if !inside(self.plan, label, c.c, 0.0) {
                return false;
            }
            for p in &self.placed {
                if p.hi > 0.006 && p.lo < 2.0 && c.overlaps(&p.body, 0.0) {
                    return false;
                }
            }
        }
        let top = if kit.main > 0 { top_of(&kit.parts[..kit.main]) } else { hi };
        let obj = self.b.object();
        for (s, m) in kit.parts {
            self.b.add(s, m, obj);
        }
        self.lamp_objects.extend(std::iter::repeat_n(obj, kit.lamps.len()));
        self.b.lamps.extend(kit.lamps);
        self.placed.push(Placed { body, lo, hi });
        self.pieces.push((obj, room_of(label).unwrap_or(0)));
        if let Some(c) = clear {
            self.zones.push(Zone { obb: c, lo: 0.006, hi: 2.0 });
        }
        self.report.push(Reported { kind, top, model, object: obj });
        true
    }

    /// Places a piece `w × d` built by `build` against a wall of the room (its back on the
    /// wall face `gap` off it), `tries` random spots; snaps to a corner now and then.
    #[allow(clippy::too_many_arguments)]
    fn on_wall(
        &mut self,
        label: u16,
        kind: PieceKind,
        w: f64,
        d: f64,
        clear: f64,
        tries: usize,
        mut build: impl FnMut(&mut Self, &Frame) -> (Kit, bool),
    ) -> Option<Frame> {
        let faces: Vec<Face> =
            self.runs.iter().filter(|r| r.label == label && r.b - r.a >= w + 0.02).map(|&run| Face { run }).collect();
        if faces.is_empty() {
            return None;
        }
        let total: f64 = faces.iter().map(Face::len).sum();
        for _ in 0..tries {
            let mut x = self.rng.range(0.0, total);
            let mut face = faces[0];
            for f in &faces {
                x -= f.len();
                if x <= 0.0 {
                    face = *f;
                    break;
                }
            }
            let (a, b) = (face.run.a + T_ROOM + 0.01 + 0.5 * w, face.run.b - T_ROOM - 0.01 - 0.5 * w);
            if a > b {
                continue;
            }
            let s = match self.rng.below(4) {
                0 => a,
                1 => b,
                _ => self.rng.range(a, b),
            };
            let frame = face.frame(s, 0.008);
            if self.try_at(label, kind, &frame, w, d, clear, &mut build) {
                return Some(frame);
            }
        }
        None
    }

    /// Tries one frame for a piece `w × d` (local x ∈ ±w/2, z ∈ [0, d]).
    #[allow(clippy::too_many_arguments)]
    fn try_at(
        &mut self,
        label: u16,
        kind: PieceKind,
        frame: &Frame,
        w: f64,
        d: f64,
        clear: f64,
        build: &mut impl FnMut(&mut Self, &Frame) -> (Kit, bool),
    ) -> bool {
        let body = Obb::new(frame.at(0.0, 0.5 * d), DVec2::new(0.5 * w, 0.5 * d), frame.yaw);
        let clear = (clear > 0.0).then(|| {
            Obb::new(frame.at(0.0, d + 0.5 * clear), DVec2::new(0.5 * w - 0.05, 0.5 * clear - 0.01), frame.yaw)
        });
        // A cheap rejection before building the parts.
        if !body.samples().iter().all(|&p| inside(self.plan, label, p, T_ROOM)) {
            return false;
        }
        let (kit, model) = build(self, frame);
        self.commit(label, kind, kit, body, clear, model)
    }

    /// A model of `class` no bigger than `max` (w, h, d) and at least `min`, sometimes.
    fn model(&mut self, class: ModelClass, min: DVec3, max: DVec3) -> Option<usize> {
        let fits: Vec<usize> = self
            .b
            .assets
            .models
            .iter()
            .enumerate()
            .filter(|(_, m)| m.class == class && m.size.cmpge(min).all() && m.size.cmple(max).all())
            .map(|(i, _)| i)
            .collect();
        if fits.is_empty() || !self.rng.chance(self.model_share) {
            return None;
        }
        Some(fits[self.rng.below(fits.len())])
    }

    /// The kit of model `i` standing with its back at the frame's origin, at its own
    /// elevation.
    fn model_kit(&mut self, i: usize, f: &Frame) -> Kit {
        let elevation = self.b.assets.models[i].elevation;
        self.model_kit_at(i, f, elevation)
    }

    /// The kit of model `i` with its back at the frame's origin and its bottom `h` above the
    /// floor.
    fn model_kit_at(&mut self, i: usize, f: &Frame, h: f64) -> Kit {
        let model = &self.b.assets.models[i];
        let (size, mesh) = (model.size, model.mesh.clone());
        let id = self.b.mesh(i);
        let at = f.at(0.0, 0.5 * size.z);
        let inst = MeshInstance::new(id, &mesh, DVec3::ONE, f.yaw, DVec3::ZERO, DVec3::new(at.x, super::y(h), at.y));
        let m = self.b.material(Material::Model { tint: [1.0; 3] });
        Kit { parts: vec![(Shape::Mesh(inst), m)], lamps: Vec::new(), main: 0 }
    }

    /// A piece that is a model of `class` (if one fits `min`–`max` and the draw says so)
    /// or else procedural (`w × d`, built by `build`), against a wall.
    #[allow(clippy::too_many_arguments)]
    fn wall_piece(
        &mut self,
        label: u16,
        kind: PieceKind,
        class: ModelClass,
        (min, max): (DVec3, DVec3),
        (w, d): (f64, f64),
        clear: f64,
        tries: usize,
        mut build: impl FnMut(&mut Self, &Frame) -> Kit,
    ) -> Option<(Frame, f64, f64)> {
        if let Some(i) = self.model(class, min, max) {
            let size = self.b.assets.models[i].size;
            if let Some(f) = self.on_wall(label, kind, size.x, size.z, clear, tries, |s, f| (s.model_kit(i, f), true)) {
                return Some((f, size.x, size.z));
            }
        }
        self.on_wall(label, kind, w, d, clear, tries, |s, f| (build(s, f), false)).map(|f| (f, w, d))
    }

    fn pick_style(&mut self) {
        let m = self.m;
        self.style = RoomPick {
            wood: *self.rng.pick(&m.woods),
            wood2: *self.rng.pick(&m.woods),
            lacquer: *self.rng.pick(&m.lacquer),
            fabric: *self.rng.pick(&m.fabrics),
            cushion: *self.rng.pick(&m.cushions),
            handle: if self.rng.chance(0.5) { m.steel } else { m.black },
        };
    }

    /// Furnishes every room.
    pub fn all(&mut self) {
        for k in 0..self.plan.rooms.len() {
            self.pick_style();
            let room = &self.plan.rooms[k];
            match room.kind {
                RoomKind::Living => self.living(k),
                RoomKind::Kitchen => self.kitchen(k, true),
                RoomKind::Dining => self.dining(k),
                RoomKind::Bedroom => self.bedroom(k),
                RoomKind::Office => self.office(k),
                RoomKind::Bathroom => self.bathroom(k),
                RoomKind::Hallway => self.hallway(k),
                RoomKind::Hotel => self.hotel(k),
            }
            self.windows(k);
            self.decorate(k);
            self.ceiling_lights(k);
            self.walk_room(k);
        }
    }

    /// The obstacles in and round room `k` (without objects in `skip`).
    fn obstacles(&self, k: usize, skip: Option<u32>) -> Vec<Obstacle> {
        let mut bb = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
        for r in &self.plan.rooms[k].rects {
            let m = r.metres();
            bb = [bb[0].min(m[0]), bb[1].min(m[1]), bb[2].max(m[2]), bb[3].max(m[3])];
        }
        let g = 0.8;
        self.b
            .statics
            .iter()
            .filter(|p| {
                let f = p.shape.footprint();
                Some(p.object) != skip && f[0] < bb[2] + g && f[2] > bb[0] - g && f[1] < bb[3] + g && f[3] > bb[1] - g
            })
            .filter_map(obstacle)
            .collect()
    }

    /// Plans the walk through room `k`; while it is blocked, takes out the piece (or door
    /// leaf) whose removal frees it — the last placed first — or else the last placed one.
    fn walk_room(&mut self, k: usize) {
        let room = &self.plan.rooms[k];
        let spur = room.kind != RoomKind::Hallway && room.area() >= 14.0 && self.rng.chance(0.7);
        let fronts = self.fronts[k].clone();
        loop {
            let obstacles = self.obstacles(k, None);
            if let Some(w) = plan_room(self.plan, k, &obstacles, &fronts, spur, &mut self.rng) {
                self.walks[k] = Some(w);
                return;
            }
            let mut cands: Vec<u32> = self
                .pieces
                .iter()
                .rev()
                .filter(|&&(o, r)| r == k && obstacles.iter().any(|ob| ob.object == o))
                .map(|&(o, _)| o)
                .collect();
            cands.extend(
                self.leaves
                    .iter()
                    .filter(|&&(o, r)| r == k && obstacles.iter().any(|ob| ob.object == o))
                    .map(|&(o, _)| o),
            );
            let Some(&last) = cands.first() else { return };
            let mut pick = last;
            for &o in &cands {
                let without: Vec<Obstacle> = obstacles.iter().copied().filter(|ob| ob.object != o).collect();
                if plan_room(self.plan, k, &without, &fronts, spur, &mut self.rng.clone()).is_some() {
                    pick = o;
                    break;
                }
            }
            self.remove(pick);
        }
    }

    /// Takes object `obj` (its parts, lamps and report entries) out of the world.
    fn remove(&mut self, obj: u32) {
        self.b.statics.retain(|p| p.object != obj);
        let mut keep = self.lamp_objects.iter().map(|&o| o != obj);
        self.b.lamps.retain(|_| keep.next().unwrap_or(true));
        self.lamp_objects.retain(|&o| o != obj);
        self.report.retain(|r| r.object != obj);
        self.pieces.retain(|&(o, _)| o != obj);
        self.leaves.retain(|&(o, _)| o != obj);
    }

    fn living(&mut self, k: usize) {
        let label = label_of(k);
        self.staircase(k);
        if self.plan.rooms[k].kitchen_corner {
            self.kitchen(k, false);
        }
        let st = self.style;
        let tv_w = self.rng.range(0.95, 1.45);
        let stand_w = (tv_w + self.rng.range(0.1, 0.5)).max(1.2);
        let stand_h = self.rng.range(0.42, 0.55);
        let wall_tv = self.rng.chance(0.3);
        let m = self.m;
        let tv = self.wall_piece(
            label,
            PieceKind::Tv,
            ModelClass::Tv,
            (DVec3::new(0.6, 0.4, 0.05), DVec3::new(1.8, 1.6, 0.6)),
            (stand_w, 0.42),
            0.0,
            40,
            |s, f| {
                let mut kit = Kit::default();
                props::tv(&mut kit, f, stand_w, stand_h, tv_w, wall_tv, m, st.lacquer, &mut s.rng);
                kit
            },
        );
        let sofa_w = self.rng.range(1.8, 2.4);
        let sofa_d = self.rng.range(0.85, 0.95);
        let sofa_h = self.rng.range(0.8, 0.9);
        let mut sofa = None;
        let build_sofa = |s: &mut Self, f: &Frame| {
            let mut kit = Kit::default();
            props::sofa(&mut kit, f, sofa_w, sofa_d, sofa_h, st.fabric, st.cushion, s.m.black, &mut s.rng);
            (kit, false)
        };
        if let Some((tf, _, _)) = tv {
            let mut dists: Vec<f64> = (0..9).map(|i| 2.0 + 0.2 * f64::from(i)).collect();
            for i in (1..dists.len()).rev() {
                let j = self.rng.below(i + 1);
                dists.swap(i, j);
            }
            // Against the opposite wall first, if it is 2–3.6 m away.
            if let Some(wall) = self.distance_to_wall(label, tf.o, tf.dir(0.0, 1.0)) {
                let front = wall - T_ROOM - 0.03 - sofa_d;
                if (2.0..=3.6).contains(&front) {
                    dists.insert(0, front);
                }
            }
            let mut build = build_sofa;
            for dist in dists {
                let f = tf.child(0.0, dist + sofa_d, PI);
                if self.try_at(label, PieceKind::Sofa, &f, sofa_w, sofa_d, 0.0, &mut build) {
                    sofa = Some(f);
                    break;
                }
            }
        }
        if sofa.is_none() {
            let mut build = build_sofa;
            sofa = self.on_wall(label, PieceKind::Sofa, sofa_w, sofa_d, 0.0, 30, &mut build);
        }
        if let Some(sf) = sofa {
            let ct_w = self.rng.range(0.9, 1.3).min(sofa_w - 0.4);
            let ct_d = self.rng.range(0.5, 0.7);
            let ct_h = self.rng.range(0.4, 0.45);
            let gap = self.rng.range(0.38, 0.48);
            let ctf = sf.child(0.0, sofa_d + gap, 0.0);
            let rug_w = (ct_w + self.rng.range(0.7, 1.2)).min(3.0);
            let rug_d = self.rng.range(1.4, 2.0);
            let (field, border) = (*self.rng.pick(&m.rugs), *self.rng.pick(&m.rugs));
            let rf = sf.child(0.0, sofa_d + gap + 0.5 * ct_d - 0.5 * rug_d, 0.0);
            self.try_at(label, PieceKind::Rug, &rf, rug_w, rug_d, 0.0, &mut |s: &mut Self, f: &Frame| {
                let mut kit = Kit::default();
                props::rug(&mut kit, f, rug_w, rug_d, field, border, &mut s.rng);
                (kit, false)
            });
            self.try_at(label, PieceKind::CoffeeTable, &ctf, ct_w, ct_d, 0.0, &mut |s: &mut Self, f: &Frame| {
                let mut kit = Kit::default();
                props::coffee_table(&mut kit, f, ct_w, ct_d, ct_h, st.wood, st.wood, &s.m.books, &mut s.rng);
                (kit, false)
            });
            let side = if self.rng.chance(0.5) { 1.0 } else { -1.0 };
            for s in [side, -side] {
                let af = sf.child(s * (0.5 * sofa_w + 0.35 + 0.85), sofa_d + gap + 0.5 * ct_d, -s * FRAC_PI_2);
                let placed =
                    self.try_at(label, PieceKind::Armchair, &af, 0.92, 0.9, 0.0, &mut |s: &mut Self, f: &Frame| {
                        let mut kit = Kit::default();
                        let fab = if s.rng.chance(0.5) { st.fabric } else { st.cushion };
                        props::armchair(&mut kit, f, fab, st.fabric, s.m.black, &mut s.rng);
                        (kit, false)
                    });
                if placed && self.rng.chance(0.6) {
                    break;
                }
            }
            // A floor lamp at one end of the sofa, a side table with a lamp at the other.
            let lf = sf.child(side * (0.5 * sofa_w + 0.25), 0.0, 0.0);
            self.floor_lamp(label, &lf);
            let tf = sf.child(-side * (0.5 * sofa_w + 0.3), 0.05, 0.0);
            self.try_at(label, PieceKind::Misc, &tf, 0.45, 0.45, 0.0, &mut |s: &mut Self, f: &Frame| {
                let mut kit = Kit::default();
                props::table(&mut kit, f, 0.45, 0.45, 0.55, false, st.wood, st.wood);
                if s.rng.chance(0.6) {
                    props::table_lamp(&mut kit, f, 0.0, 0.22, 0.55, s.m.metal, s.m.shade, s.m.diffuser, 0.12);
                }
                (kit, false)
            });
        }
        for _ in 0..1 + self.rng.below(2) {
            self.shelf(label);
        }
        if self.plan.rooms[k].area() > 24.0 || self.plan.rooms[k].kitchen_corner {
            self.dining_table(k, false);
        }
        if self.rng.chance(0.6) {
            self.sideboard(label, false);
        }
    }

    /// A staircase up a wall to a stairwell in the ceiling: steps of 18–20 cm rise and 23–27
    /// cm run (the 2 × rise + run = 63 cm rule) to a floor 25 cm above the ceiling, 0.9–1.0 m
    /// wide. The ceiling is open above the steps that have less than 2 m headroom and over a
    /// landing of up to 0.8 m at the top, and a shaft of walls and a ceiling closes the opening.
    fn staircase(&mut self, k: usize) {
        let label = label_of(k);
        let ceiling = self.plan.rooms[k].ceiling;
        let upper = ceiling + 0.25;
        let steps = (upper / self.rng.range(0.18, 0.2)).round() as usize;
        let rise = upper / steps as f64;
        let run_d = 0.63 - 2.0 * rise;
        let width = self.rng.range(0.9, 1.0);
        let len = steps as f64 * run_d;
        let flip = self.rng.chance(0.5);
        let m = self.m;
        let tread = self.style.wood;
        let rail = if self.rng.chance(0.5) { m.black } else { m.radiator };
        // Along the stretch of wall the plan kept free, at the first position that fits.
        let Some(site) = self.plan.stair.filter(|s| s.label == label) else {
            return;
        };
        let Some(run) = self
            .runs
            .iter()
            .find(|r| {
                r.label == label
                    && r.axis == site.axis
                    && r.line == site.line
                    && r.neg == site.neg
                    && r.a <= site.a
                    && r.b >= site.b
            })
            .copied()
        else {
            return;
        };
        let slack = (site.b - site.a - len).max(0.0);
        let mut placed = None;
        for t in [0.0, 1.0, 0.5, 0.25, 0.75, 0.1, 0.9] {
            let s = site.a + 0.5 * len + slack * t;
            let frame = Face { run }.frame(s, 0.008);
            if self.try_at(label, PieceKind::Stair, &frame, len, width, 0.8, &mut |_s: &mut Self, f: &Frame| {
                let mut kit = Kit::default();
                props::stair(&mut kit, f, width, steps, rise, run_d, flip, tread, rail);
                (kit, false)
            }) {
                placed = Some(frame);
                break;
            }
        }
        let Some(f) = placed else { return };
        // The landing at the top reaches up to 0.8 m on, as far as the room goes.
        let top_end = f.at(if flip { -0.5 * len } else { 0.5 * len }, 0.5 * width);
        let ahead = f.dir(if flip { -1.0 } else { 1.0 }, 0.0);
        let room_ahead = self.distance_to_wall(label, top_end, ahead).unwrap_or(0.0) - T_ROOM - 0.06;
        let landing = room_ahead.clamp(0.0, 0.8);
        // Steps from `first` on have under 2 m over them.
        let first = ((ceiling - 2.0) / rise).floor().max(0.0) as usize;
        let x0 = -0.5 * len + first as f64 * run_d;
        let x1 = 0.5 * len + landing;
        let (x0, x1) = if flip { (-x1, -x0) } else { (x0, x1) };
        let (a, b) = (f.at(x0, -0.008), f.at(x1, width + 0.1));
        let hole = [a.x.min(b.x), a.y.min(b.y), a.x.max(b.x), a.y.max(b.y)];
        self.stairwell(k, hole, upper, top_end, if landing > 0.05 { landing } else { 0.0 });
    }

    /// Opens `hole` (x0, z0, x1, z1) in room `k`'s ceiling, builds the shaft over it up to
    /// 2.4 m above the upper floor `upper`, and the upper floor's landing `landing` deep at the
    /// end `top_end` of the flight.
    fn stairwell(&mut self, k: usize, hole: [f64; 4], upper: f64, top_end: DVec2, landing: f64) {
        let ceiling = self.plan.rooms[k].ceiling;
        let yc = super::y(ceiling);
        let rects: Vec<[f64; 4]> = self.plan.rooms[k].rects.iter().map(|r| r.metres()).collect();
        let mut cut = Vec::new();
        self.b.statics.retain(|p| {
            if let Shape::Box(bx) = p.shape
                && (bx.centre.y + bx.half.y - yc).abs() < 1e-9
                && rects.iter().any(|r| {
                    let fp = p.shape.footprint();
                    (0..4).all(|i| (fp[i] - r[i]).abs() < 1e-9)
                })
            {
                cut.push(*p);
                return false;
            }
            true
        });
        let Some(ceil) = cut.first().copied() else { return };
        let Shape::Box(cb) = ceil.shape else { return };
        let top = cb.centre.y - cb.half.y;
        for p in &cut {
            let r = p.shape.footprint();
            let h = [hole[0].max(r[0]), hole[1].max(r[1]), hole[2].min(r[2]), hole[3].min(r[3])];
            let pieces = if h[0] >= h[2] || h[1] >= h[3] {
                vec![r]
            } else {
                vec![
                    [r[0], r[1], h[0], r[3]],
                    [h[2], r[1], r[2], r[3]],
                    [h[0], r[1], h[2], h[1]],
                    [h[0], h[3], h[2], r[3]],
                ]
            };
            for q in pieces.into_iter().filter(|q| q[2] - q[0] > 1e-6 && q[3] - q[1] > 1e-6) {
                self.b.add_box(DVec3::new(q[0], top, q[1]), DVec3::new(q[2], yc, q[3]), p.material, p.object);
            }
        }
        let wall = self.wall_paint[k];
        let obj = ceil.object;
        let (ys, yt) = (super::y(upper + 2.4), super::y(upper + 2.5));
        let t = T_ROOM;
        let h = hole;
        for (lo, hi) in [
            ([h[0] - t, h[1] - t], [h[0], h[3] + t]),
            ([h[2], h[1] - t], [h[2] + t, h[3] + t]),
            ([h[0], h[1] - t], [h[2], h[1]]),
            ([h[0], h[3]], [h[2], h[3] + t]),
        ] {
            self.b.add_box(DVec3::new(lo[0], ys, lo[1]), DVec3::new(hi[0], yc, hi[1]), wall, obj);
        }
        self.b.add_box(DVec3::new(h[0] - t, yt, h[1] - t), DVec3::new(h[2] + t, ys, h[3] + t), ceil.material, obj);
        // The landing: the upper floor over the last `landing` metres of the hole.
        let along_x = h[2] - h[0] >= h[3] - h[1];
        let (lo, hi, end) = if along_x { (h[0], h[2], top_end.x) } else { (h[1], h[3], top_end.y) };
        let (l0, l1) = if (end - lo).abs() < (end - hi).abs() { (lo, lo + landing) } else { (hi - landing, hi) };
        let (lx0, lx1, lz0, lz1) = if along_x { (l0, l1, h[1], h[3]) } else { (h[0], h[2], l0, l1) };
        if landing > 0.0 {
            self.b.add_box(DVec3::new(lx0, super::y(upper), lz0), DVec3::new(lx1, yc, lz1), ceil.material, obj);
        }
    }

    /// Distance from `o` along unit `dir` to the first cell not in the room (m).
    fn distance_to_wall(&self, label: u16, o: DVec2, dir: DVec2) -> Option<f64> {
        let mut t = 0.0;
        while t < 15.0 {
            t += 0.05;
            if self.plan.label_at(o + dir * t) != label {
                return Some(t);
            }
        }
        None
    }

    fn floor_lamp(&mut self, label: u16, f: &Frame) {
        let h = self.rng.range(1.5, 1.7);
        let power = self.rng.range(0.25, 0.45);
        let m = self.m;
        let model = self.model(ModelClass::Lamp, DVec3::new(0.2, 1.3, 0.2), DVec3::new(0.6, 1.9, 0.6));
        let mut build = |s: &mut Self, f: &Frame| match model {
            Some(i) => {
                let mut kit = s.model_kit(i, f);
                let size = s.b.assets.models[i].size;
                kit.lamp(f, 0.0, 0.5 * size.z, size.y - 0.35, [power, power * 0.86, power * 0.66], 0.05);
                (kit, true)
            }
            None => {
                let mut kit = Kit::default();
                props::floor_lamp(&mut kit, f, h, m.metal, m.shade, m.diffuser, power);
                (kit, false)
            }
        };
        if !self.try_at(label, PieceKind::FloorLamp, f, 0.42, 0.42, 0.0, &mut build) {
            self.on_wall(label, PieceKind::FloorLamp, 0.42, 0.42, 0.0, 10, &mut build);
        }
    }

    fn shelf(&mut self, label: u16) {
        let bays = 1 + self.rng.below(3);
        let h = self.rng.range(1.8, 2.2).min(self.plan.rooms[room_of(label).unwrap_or(0)].ceiling - 0.1);
        let wood = if self.rng.chance(0.5) { self.style.wood } else { self.style.lacquer };
        self.wall_piece(
            label,
            PieceKind::Shelf,
            ModelClass::Shelf,
            (DVec3::new(0.5, 0.8, 0.2), DVec3::new(2.6, 2.3, 0.5)),
            (0.8 * bays as f64, 0.3),
            0.5,
            25,
            |s, f| {
                let mut kit = Kit::default();
                props::bookcase(&mut kit, f, bays, h, wood, s.m, &mut s.rng);
                kit
            },
        );
    }

    fn sideboard(&mut self, label: u16, drawers: bool) {
        let st = self.style;
        let w = if drawers { self.rng.range(0.8, 1.2) } else { self.rng.range(1.2, 2.0) };
        let d = if drawers { 0.5 } else { 0.45 };
        let h = if drawers { self.rng.range(0.8, 1.0) } else { self.rng.range(0.75, 0.9) };
        let body = if self.rng.chance(0.5) { st.wood } else { st.lacquer };
        let placed = self.wall_piece(
            label,
            PieceKind::Sideboard,
            ModelClass::Wardrobe,
            (DVec3::new(0.6, 0.5, 0.3), DVec3::new(2.0, 1.1, 0.6)),
            (w, d),
            0.5,
            25,
            |s, f| {
                let mut kit = Kit::default();
                props::sideboard(&mut kit, f, w, d, h, body, body, st.handle, drawers);
                if s.rng.chance(0.6) {
                    let x = s.rng.range(-0.3, 0.3) * w;
                    props::plant(&mut kit, f, x, 0.5 * d, h, 0.07, 0.1, h + s.rng.range(0.25, 0.45), s.m, &mut s.rng);
                }
                kit
            },
        );
        if let Some((f, pw, _)) = placed
            && self.rng.chance(0.6)
        {
            self.picture_at(label, &f, (pw * 0.8).min(1.2));
        }
    }

    /// A picture on the wall over a piece whose frame is `f`.
    fn picture_at(&mut self, label: u16, f: &Frame, max_w: f64) {
        let (w, h, c) = self.picture_size(max_w, 1.05);
        self.picture(label, f, w, h, c);
    }

    /// Tries a `w × h` picture centred at height `c` on the wall at frame `f`.
    fn picture(&mut self, label: u16, f: &Frame, w: f64, h: f64, c: f64) -> bool {
        let (frame_m, art, mount, photo) = self.picture_mats(w, h);
        let blocks = if photo { Vec::new() } else { self.m.art.clone() };
        self.try_at(label, PieceKind::Picture, f, w + 0.05, 0.035, 0.0, &mut |s: &mut Self, f: &Frame| {
            let mut kit = Kit::default();
            props::picture(&mut kit, f, w, h, c, frame_m, art, mount, &blocks, &mut s.rng);
            (kit, false)
        })
    }

    /// Size and centre height of a picture with its lower edge at least `min_bottom` (m):
    /// the edge sits on a whole multiple of the picture's height above `Y = 0`, so a photo
    /// texture (which repeats from there up) shows exactly once.
    fn picture_size(&mut self, max_w: f64, min_bottom: f64) -> (f64, f64, f64) {
        let h: f64 = *self.rng.pick(&[0.3, 0.4, 0.45, 0.5, 0.6, 0.7]);
        let aspect: f64 = *self.rng.pick(&[0.75, 1.0, 1.33, 1.5, 0.67]);
        let w = (h * aspect).min(max_w.max(0.25));
        let want = self.rng.range(min_bottom, min_bottom.max(1.05) + 0.35);
        let bottom = ((want + FLOOR) / h).ceil() * h - FLOOR;
        (w, h, bottom + 0.5 * h)
    }

    /// Frame, picture and mount materials for a `w × h` picture: a photo texture fitted to
    /// its canvas when the assets have some, else an abstract painting.
    fn picture_mats(&mut self, w: f64, h: f64) -> (u16, u16, Option<u16>, bool) {
        let m = self.m;
        let frame = *self.rng.pick(&m.frames);
        if !m.photos.is_empty() && self.rng.chance(0.7) {
            let texture = m.photos[self.rng.below(m.photos.len())];
            let art = self.b.material(Material::Photo { texture, repeat: (w, h), tint: [1.0; 3], noise: 0.0, salt: 0 });
            return (frame, art, None, true);
        }
        let art = *self.rng.pick(&m.art);
        let mount = self.rng.chance(0.3).then_some(m.ceramic);
        (frame, art, mount, false)
    }

    fn kitchen(&mut self, k: usize, table: bool) {
        let label = label_of(k);
        let m = self.m;
        let st = self.style;
        let mut first: Option<Frame> = None;
        for (run_i, fridge_p) in [(0, 0.7), (1, 0.0)] {
            if run_i == 1 && (first.is_none() || !self.rng.chance(0.5)) {
                break;
            }
            let fridge = self.rng.chance(fridge_p);
            let wall_units = self.rng.chance(0.8);
            for len in [4.2, 3.6, 3.0, 2.4, 1.8] {
                let w = (len * self.rng.range(0.9, 1.0) * 10.0).round() / 10.0;
                let placed = self.on_wall(label, PieceKind::Kitchen, w, 0.62, 0.9, 25, |s, f| {
                    let mut kit = Kit::default();
                    props::kitchen_run(&mut kit, f, w, fridge, wall_units, m, st.handle, &mut s.rng);
                    kit.main = 3;
                    (kit, false)
                });
                if let Some(f) = placed {
                    first = Some(f);
                    break;
                }
            }
        }
        if table && first.is_some() {
            self.dining_table(k, true);
        }
    }

    fn dining(&mut self, k: usize) {
        let label = label_of(k);
        self.staircase(k);
        self.dining_table(k, false);
        self.sideboard(label, false);
        if self.rng.chance(0.4) {
            self.shelf(label);
        }
    }

    /// A free-standing table with chairs round it, a pendant over it and a rug under it,
    /// near the middle of one of the room's rectangles.
    fn dining_table(&mut self, k: usize, small: bool) {
        let label = label_of(k);
        let st = self.style;
        let seats = if small { 2 + self.rng.below(3) } else { 4 + 2 * self.rng.below(2) };
        let round = small && self.rng.chance(0.4) || seats == 4 && self.rng.chance(0.2);
        let (w, d) = if round {
            let r = if seats <= 2 { 0.8 } else { self.rng.range(0.9, 1.2) };
            (r, r)
        } else if small {
            (self.rng.range(0.8, 1.2), self.rng.range(0.7, 0.8))
        } else {
            (0.6 * (seats / 2) as f64 + self.rng.range(0.2, 0.6), self.rng.range(0.8, 1.0))
        };
        let h = self.rng.range(0.72, 0.76);
        let back = self.rng.range(0.85, 0.95);
        let chair_model = self.model(ModelClass::Chair, DVec3::new(0.35, 0.7, 0.35), DVec3::new(0.6, 1.1, 0.65));
        let table_model =
            self.model(ModelClass::Table, DVec3::new(w - 0.2, 0.68, d - 0.2), DVec3::new(w + 0.2, 0.8, d + 0.2));
        let chair_d = chair_model.map_or(0.44, |i| self.b.assets.models[i].size.z);
        let mut chair_top = 0.0;
        let rects = self.plan.rooms[k].rects.clone();
        // The group's outline: the table and the chairs pushed in, 12 cm under the top.
        let reach = chair_d - 0.12;
        let (fw, fd) = if round || seats == 2 {
            let s = w.max(d) + 2.0 * reach;
            (s, s)
        } else {
            (w + 0.1, d + 2.0 * reach)
        };
        let ceiling = self.plan.rooms[k].ceiling;
        for t in 0..40 {
            let r = rects[t % rects.len()];
            let mm = r.metres();
            let along_x = (mm[2] - mm[0]) >= (mm[3] - mm[1]);
            let (ex, ez) = if along_x { (0.5 * fw, 0.5 * fd) } else { (0.5 * fd, 0.5 * fw) };
            let (lo, hi) =
                (DVec2::new(mm[0] + ex + 0.1, mm[1] + ez + 0.1), DVec2::new(mm[2] - ex - 0.1, mm[3] - ez - 0.1));
            if lo.x > hi.x || lo.y > hi.y {
                continue;
            }
            let c = DVec2::new(self.rng.range(lo.x, hi.x), self.rng.range(lo.y, hi.y));
            let yaw = if along_x { 0.0 } else { FRAC_PI_2 } + if self.rng.chance(0.5) { PI } else { 0.0 };
            let f = Frame::new(c, yaw).child(0.0, -0.5 * d, 0.0);
            let mut chairs: Vec<Frame> = Vec::new();
            if round || seats == 2 {
                for i in 0..seats {
                    let a = std::f64::consts::TAU * i as f64 / seats as f64 + if seats == 2 { FRAC_PI_2 } else { 0.0 };
                    let dir = DVec2::new(a.sin(), a.cos());
                    let dist = 0.5 * w.max(d) + chair_d - 0.12;
                    chairs.push(f.child(dir.x * dist, 0.5 * d + dir.y * dist, a + PI));
                }
            } else {
                let per = seats / 2;
                for i in 0..per {
                    let x = -0.5 * w + w * (i as f64 + 0.5) / per as f64;
                    chairs.push(f.child(x, d + chair_d - 0.12, PI));
                    chairs.push(f.child(x, -chair_d + 0.12, 0.0));
                }
            }
            let body_f = f.child(0.0, 0.5 * d - 0.5 * fd, 0.0);
            let mut build = |s: &mut Self, _bf: &Frame| {
                let mut kit = match table_model {
                    Some(i) => {
                        let size = s.b.assets.models[i].size;
                        s.model_kit(i, &f.child(0.0, 0.5 * d - 0.5 * size.z, 0.0))
                    }
                    None => {
                        let mut kit = Kit::default();
                        props::table(&mut kit, &f, w, d, h, round, st.wood, st.wood);
                        kit.main = kit.parts.len();
                        kit
                    }
                };
                let seat = if s.rng.chance(0.5) { st.fabric } else { st.wood };
                for cf in &chairs {
                    let ck = match chair_model {
                        Some(i) => s.model_kit(i, cf),
                        None => {
                            let mut ck = Kit::default();
                            props::chair(&mut ck, cf, st.wood, seat, back);
                            chair_top = top_of(&ck.parts);
                            ck
                        }
                    };
                    kit.parts.extend(ck.parts);
                }
                (kit, table_model.is_some())
            };
            if self.try_at(label, PieceKind::Table, &body_f, fw, fd, 0.0, &mut build) {
                if chair_model.is_none() {
                    let object = self.pieces.last().map_or(0, |p| p.0);
                    self.report.push(Reported { kind: PieceKind::Chair, top: chair_top, model: false, object });
                }
                let (field, border) = (*self.rng.pick(&self.m.rugs), *self.rng.pick(&self.m.rugs));
                if !small && self.rng.chance(0.6) {
                    let rf = f.child(0.0, 0.5 * d - 0.5 * (fd + 0.4), 0.0);
                    self.try_at(label, PieceKind::Rug, &rf, fw + 0.4, fd + 0.4, 0.0, &mut |s: &mut Self, f: &Frame| {
                        let mut kit = Kit::default();
                        props::rug(&mut kit, f, fw + 0.4, fd + 0.4, field, border, &mut s.rng);
                        (kit, false)
                    });
                }
                if !small && ceiling >= 2.4 {
                    let pf = f.child(0.0, 0.5 * d, 0.0);
                    let bottom = h + self.rng.range(0.7, 0.8);
                    let r = self.rng.range(0.15, 0.25);
                    let power = self.rng.range(0.35, 0.6);
                    let m = self.m;
                    self.try_at(
                        label,
                        PieceKind::CeilingLight,
                        &pf.child(0.0, -r, 0.0),
                        2.0 * r,
                        2.0 * r,
                        0.0,
                        &mut |_s: &mut Self, _f: &Frame| {
                            let mut kit = Kit::default();
                            props::ceiling_light(&mut kit, &pf, ceiling, Some(bottom), m, power, r);
                            (kit, false)
                        },
                    );
                }
                return;
            }
        }
    }

    fn bedroom(&mut self, k: usize) {
        let label = label_of(k);
        let area = self.plan.rooms[k].area();
        let single = area < 9.0 || self.rng.chance(0.15);
        let w = if single { 0.9 } else { *self.rng.pick(&[1.4, 1.6, 1.6, 1.8]) };
        // A narrower bed where the first does not fit.
        for bw in [w, 1.4, 0.9] {
            if bw <= w + 1e-9 && self.bed(label, bw, true) {
                break;
            }
        }
        let ww = self.rng.range(1.0, 2.4);
        let wh = self.rng.range(2.0, 2.2).min(self.plan.rooms[k].ceiling - 0.05);
        let st = self.style;
        let doors = if self.rng.chance(0.5) { st.lacquer } else { st.wood };
        self.wall_piece(
            label,
            PieceKind::Wardrobe,
            ModelClass::Wardrobe,
            (DVec3::new(0.8, 1.7, 0.45), DVec3::new(2.6, 2.3, 0.7)),
            (ww, 0.6),
            0.6,
            30,
            |_s, f| {
                let mut kit = Kit::default();
                props::wardrobe(&mut kit, f, ww, wh, st.wood, doors, st.handle);
                kit
            },
        );
        if self.rng.chance(0.6) {
            self.sideboard(label, true);
        }
        if self.rng.chance(0.3) {
            self.desk(label);
        }
        if self.rng.chance(0.3) {
            self.shelf(label);
        }
    }

    /// A bed with its headboard on a wall, nightstands and lamps either side (if there is
    /// room), a rug beside or under it and a picture over it.
    fn bed(&mut self, label: u16, w: f64, stands: bool) -> bool {
        let st = self.style;
        let m = self.m;
        let top = self.rng.range(0.5, 0.6);
        let head = self.rng.range(0.9, 1.2);
        let ns_h = self.rng.range(0.5, 0.6);
        let bedding = *self.rng.pick(&m.bedding);
        let pillow = *self.rng.pick(&m.bedding);
        let throw = *self.rng.pick(&m.cushions);
        let lamp_power = self.rng.range(0.08, 0.15);
        let model = self.model(ModelClass::Bed, DVec3::new(w - 0.2, 0.4, 1.9), DVec3::new(w + 0.3, 1.4, 2.3));
        let bl = model.map_or(2.06, |i| self.b.assets.models[i].size.z);
        let bw = model.map_or(w + 0.06, |i| self.b.assets.models[i].size.x);
        let mut stand_top = 0.0;
        for with_stands in [stands, false] {
            let total = if with_stands { bw + 1.0 } else { bw };
            let clear = 0.6;
            let placed = self.on_wall(label, PieceKind::Bed, total, bl, clear, 40, |s, f| {
                let mut kit = match model {
                    Some(i) => s.model_kit(i, f),
                    None => {
                        let mut kit = Kit::default();
                        props::bed(&mut kit, f, w, top, head, st.wood, bedding, pillow, throw);
                        kit.main = kit.parts.len();
                        kit
                    }
                };
                if with_stands {
                    for side in [-1.0, 1.0] {
                        let nf = f.child(side * (0.5 * bw + 0.27), 0.0, 0.0);
                        let n0 = kit.parts.len();
                        let t = props::nightstand(&mut kit, &nf, ns_h, st.wood2, st.handle);
                        stand_top = top_of(&kit.parts[n0..]);
                        if side < 0.0 || s.rng.chance(0.7) {
                            let p = if side < 0.0 { lamp_power } else { 0.0 };
                            if p > 0.0 {
                                props::table_lamp(&mut kit, &nf, 0.0, 0.2, t, m.metal, m.shade, m.diffuser, p);
                            } else {
                                props::plant(&mut kit, &nf, 0.0, 0.2, t, 0.06, 0.09, t + 0.3, m, &mut s.rng);
                            }
                        }
                    }
                }
                (kit, model.is_some())
            });
            if let Some(f) = placed {
                if with_stands {
                    let object = self.pieces.last().map_or(0, |p| p.0);
                    self.report.push(Reported { kind: PieceKind::Nightstand, top: stand_top, model: false, object });
                }
                let (field, border) = (*self.rng.pick(&m.rugs), *self.rng.pick(&m.rugs));
                let (rw, rd) = (w + self.rng.range(0.8, 1.2), self.rng.range(1.2, 1.8));
                let rf = f.child(0.0, bl - 0.6 * rd, 0.0);
                self.try_at(label, PieceKind::Rug, &rf, rw, rd, 0.0, &mut |s: &mut Self, f: &Frame| {
                    let mut kit = Kit::default();
                    props::rug(&mut kit, f, rw, rd, field, border, &mut s.rng);
                    (kit, false)
                });
                let (pw, ph, c) = self.picture_size((w * 0.9).max(0.6), head + 0.15);
                self.picture(label, &f, pw, ph, c);
                return true;
            }
        }
        false
    }

    fn desk(&mut self, label: u16) {
        let st = self.style;
        let model = self.model(ModelClass::Desk, DVec3::new(0.8, 0.68, 0.45), DVec3::new(1.8, 0.8, 0.9));
        let (w, d) = match model {
            Some(i) => (self.b.assets.models[i].size.x, self.b.assets.models[i].size.z),
            None => (self.rng.range(1.0, 1.6), self.rng.range(0.6, 0.75)),
        };
        let h = self.rng.range(0.72, 0.76);
        let office = self.rng.chance(0.6);
        let m = self.m;
        self.on_wall(label, PieceKind::Desk, w, d + 0.75, 0.0, 30, |s, f| {
            let mut kit = match model {
                Some(i) => s.model_kit(i, f),
                None => {
                    let mut kit = Kit::default();
                    props::desk(&mut kit, f, w, d, h, st.wood, st.lacquer, m, &mut s.rng);
                    kit.main = 1;
                    kit
                }
            };
            let cf = f.child(s.rng.range(-0.15, 0.15), d + 0.7, PI);
            let mut ck = Kit::default();
            if office {
                props::office_chair(&mut ck, &cf, st.fabric, m.black);
            } else {
                props::chair(&mut ck, &cf, st.wood, st.fabric, 0.9);
            }
            kit.parts.extend(ck.parts);
            (kit, model.is_some())
        });
    }

    fn office(&mut self, k: usize) {
        let label = label_of(k);
        self.desk(label);
        for _ in 0..1 + self.rng.below(2) {
            self.shelf(label);
        }
        if self.rng.chance(0.5) {
            self.sideboard(label, true);
        }
        if self.rng.chance(0.5) {
            let st = self.style;
            self.on_wall(label, PieceKind::Armchair, 0.85, 0.85, 0.0, 15, |s, f| {
                let mut kit = Kit::default();
                props::armchair(&mut kit, f, st.fabric, st.cushion, s.m.black, &mut s.rng);
                (kit, false)
            });
        }
        if self.rng.chance(0.5) {
            let f = self.free_spot(k);
            if let Some(f) = f {
                self.floor_lamp(label, &f);
            }
        }
    }

    /// A random spot near a corner of the room, facing into it.
    fn free_spot(&mut self, k: usize) -> Option<Frame> {
        let label = label_of(k);
        let faces: Vec<SlabRun> = self.runs.iter().filter(|r| r.label == label).copied().collect();
        if faces.is_empty() {
            return None;
        }
        let r = faces[self.rng.below(faces.len())];
        let s = if self.rng.chance(0.5) { r.a + T_ROOM + 0.3 } else { r.b - T_ROOM - 0.3 };
        Some(Face { run: r }.frame(s, 0.05))
    }

    fn bathroom(&mut self, k: usize) {
        let label = label_of(k);
        let m = self.m;
        let st = self.style;
        let rects = &self.plan.rooms[k].rects;
        let min_side = rects.iter().map(|r| r.w().min(r.d())).max().unwrap_or(0) as f64 * super::plan::DM;
        let tile = self.b.material(Material::Plain { color: [0.6, 0.62, 0.62], noise: 0.05, salt: 31 });
        let bath_w = self.rng.range(1.6, 1.7);
        let done = min_side >= 2.0
            && self.rng.chance(0.6)
            && self
                .wall_piece(
                    label,
                    PieceKind::Sanitary,
                    ModelClass::Bathroom,
                    (DVec3::new(1.4, 0.4, 0.6), DVec3::new(1.9, 0.7, 0.9)),
                    (bath_w, 0.75),
                    0.5,
                    30,
                    |_s, f| {
                        let mut kit = Kit::default();
                        props::bath(&mut kit, f, bath_w, 0.75, m);
                        kit
                    },
                )
                .is_some();
        if !done {
            let w = self.rng.range(0.8, 1.0);
            self.on_wall(label, PieceKind::Sanitary, w, w, 0.5, 30, |_s, f| {
                let mut kit = Kit::default();
                props::shower(&mut kit, f, w, m, tile);
                (kit, false)
            });
        }
        self.wall_piece(
            label,
            PieceKind::Sanitary,
            ModelClass::Bathroom,
            (DVec3::new(0.3, 0.6, 0.4), DVec3::new(0.5, 1.0, 0.8)),
            (0.4, 0.65),
            0.5,
            30,
            |_s, f| {
                let mut kit = Kit::default();
                props::toilet(&mut kit, f, m);
                kit
            },
        );
        let bw = self.rng.range(0.5, 0.9);
        self.on_wall(label, PieceKind::Sanitary, bw, 0.45, 0.55, 30, |_s, f| {
            let mut kit = Kit::default();
            props::basin(&mut kit, f, bw, m, st.lacquer, st.handle);
            (kit, false)
        });
        let rw = self.rng.range(0.4, 0.6);
        self.on_wall(label, PieceKind::Radiator, rw, 0.15, 0.0, 20, |_s, f| {
            let mut kit = Kit::default();
            props::radiator(&mut kit, f, rw, 1.1, m.radiator);
            (kit, false)
        });
    }

    fn hallway(&mut self, k: usize) {
        let label = label_of(k);
        let st = self.style;
        let m = self.m;
        let coats = m.fabrics.clone();
        let cw = self.rng.range(0.6, 1.2);
        self.on_wall(label, PieceKind::Misc, cw, 0.3, 0.0, 20, |s, f| {
            let mut kit = Kit::default();
            props::coat_rack(&mut kit, f, cw, st.wood, &coats, &mut s.rng);
            (kit, false)
        });
        let w = self.rng.range(0.6, 1.2);
        let placed = self.on_wall(label, PieceKind::Sideboard, w, 0.32, 0.0, 20, |_s, f| {
            let mut kit = Kit::default();
            props::sideboard(&mut kit, f, w, 0.32, 0.5, st.lacquer, st.lacquer, st.handle, false);
            (kit, false)
        });
        if let Some(f) = placed {
            let h = self.rng.range(0.6, 0.9);
            self.try_at(label, PieceKind::Picture, &f, w.min(0.6) + 0.05, 0.03, 0.0, &mut |s: &mut Self, f: &Frame| {
                let mut kit = Kit::default();
                props::picture(&mut kit, f, w.min(0.6), h, 1.2 + 0.5 * h, m.metal, m.mirror, None, &[], &mut s.rng);
                (kit, false)
            });
        }
        // A runner along the corridor.
        let r = self.plan.rooms[k].rects[0].metres();
        let (lx, lz) = (r[2] - r[0], r[3] - r[1]);
        let (len, wid, yaw) = if lx >= lz { (lx - 1.0, lz - 0.5, FRAC_PI_2) } else { (lz - 1.0, lx - 0.5, 0.0) };
        if len > 1.5 && wid > 0.6 && self.rng.chance(0.6) {
            let (rw, rl) = (wid.min(0.9), len.min(self.rng.range(2.0, 4.0)));
            let c = DVec2::new(0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3]));
            let f = Frame::new(c, yaw).child(0.0, -0.5 * rl, 0.0);
            let (field, border) = (*self.rng.pick(&m.rugs), *self.rng.pick(&m.rugs));
            self.try_at(label, PieceKind::Rug, &f, rw, rl, 0.0, &mut |s: &mut Self, f: &Frame| {
                let mut kit = Kit::default();
                props::rug(&mut kit, f, rw, rl, field, border, &mut s.rng);
                (kit, false)
            });
        }
    }

    fn hotel(&mut self, k: usize) {
        let label = label_of(k);
        let st = self.style;
        let m = self.m;
        let w = *self.rng.pick(&[1.6, 1.8]);
        if !self.bed(label, w, true) {
            self.bed(label, 1.4, true);
        }
        self.desk(label);
        let tv_w = self.rng.range(0.95, 1.25);
        self.on_wall(label, PieceKind::Tv, 1.4, 0.45, 0.0, 30, |s, f| {
            let mut kit = Kit::default();
            props::tv(&mut kit, f, 1.4, 0.75, tv_w, true, m, st.wood, &mut s.rng);
            (kit, false)
        });
        self.on_wall(label, PieceKind::Armchair, 0.85, 0.85, 0.0, 20, |s, f| {
            let mut kit = Kit::default();
            props::armchair(&mut kit, f, st.cushion, st.fabric, s.m.black, &mut s.rng);
            (kit, false)
        });
        let ww = self.rng.range(1.0, 1.4);
        self.wall_piece(
            label,
            PieceKind::Wardrobe,
            ModelClass::Wardrobe,
            (DVec3::new(0.8, 1.7, 0.45), DVec3::new(1.6, 2.3, 0.7)),
            (ww, 0.6),
            0.0,
            30,
            |_s, f| {
                let mut kit = Kit::default();
                props::wardrobe(&mut kit, f, ww, 2.1, st.wood, st.wood, st.handle);
                kit
            },
        );
        if let Some(f) = self.free_spot(k) {
            self.floor_lamp(label, &f);
        }
    }

    /// Radiators under windows (with a chance per room) and curtains either side.
    fn windows(&mut self, k: usize) {
        let label = label_of(k);
        let kind = self.plan.rooms[k].kind;
        let curtains = match kind {
            RoomKind::Hotel => 1.0,
            RoomKind::Bedroom | RoomKind::Living => 0.6,
            RoomKind::Bathroom | RoomKind::Kitchen => 0.0,
            _ => 0.3,
        };
        let radiators = self.rng.chance(0.6);
        let cloth = *self.rng.pick(&self.m.curtains);
        let m = self.m;
        let ceiling = self.plan.rooms[k].ceiling;
        let windows: Vec<_> = self
            .plan
            .openings
            .iter()
            .filter(|o| !o.kind.passage() && (o.neg == label || o.pos == label))
            .copied()
            .collect();
        let hang = self.rng.chance(curtains);
        for o in windows {
            let run = o.run(label);
            let face = Face { run };
            let f = face.frame(o.centre(), 0.005);
            if radiators && o.kind == OpeningKind::Window && o.bottom > 0.75 {
                let w = (o.width() - 0.1).min(1.4);
                let h = (o.bottom - 0.22).min(0.6);
                let model =
                    self.model(ModelClass::Radiator, DVec3::new(0.3, 0.3, 0.03), DVec3::new(w, o.bottom - 0.15, 0.2));
                let (bw, bd) = model
                    .map_or((w, 0.15), |i| (self.b.assets.models[i].size.x, self.b.assets.models[i].size.z + 0.04));
                self.try_at(label, PieceKind::Radiator, &f, bw, bd, 0.0, &mut |s: &mut Self, f: &Frame| match model {
                    Some(i) => {
                        let top = s.b.assets.models[i].elevation + s.b.assets.models[i].size.y;
                        let h0 = if top < o.bottom - 0.05 { s.b.assets.models[i].elevation } else { 0.1 };
                        (s.model_kit_at(i, &f.child(0.0, 0.04, 0.0), h0), true)
                    }
                    None => {
                        let mut kit = Kit::default();
                        props::radiator(&mut kit, f, w, h, m.radiator);
                        (kit, false)
                    }
                });
            }
            if hang {
                let top = (o.top + 0.15).min(ceiling - 0.06);
                let panel = self.rng.range(0.3, 0.5);
                let w = o.width();
                let rod_w = w + 2.0 * panel + 0.1;
                for (i, s) in [-1.0, 1.0].into_iter().enumerate() {
                    let x = s * (0.5 * w + 0.05 + 0.5 * panel);
                    let pf = f.child(x, 0.0, 0.0);
                    let rod = if i == 0 { rod_w } else { 0.0 };
                    self.try_at(
                        label,
                        PieceKind::Curtain,
                        &pf,
                        panel + 0.02,
                        0.1,
                        0.0,
                        &mut |_s: &mut Self, _f: &Frame| {
                            let mut kit = Kit::default();
                            props::curtain(&mut kit, &f, x, panel, top, rod, cloth, m.metal);
                            (kit, false)
                        },
                    );
                }
            }
        }
    }

    /// Plants and pictures anywhere on the walls.
    fn decorate(&mut self, k: usize) {
        let label = label_of(k);
        let kind = self.plan.rooms[k].kind;
        let area = self.plan.rooms[k].area();
        let plants = match kind {
            RoomKind::Bathroom | RoomKind::Hallway => self.rng.below(2),
            _ => (area / 12.0).ceil() as usize,
        };
        for _ in 0..plants {
            let pr = self.rng.range(0.12, 0.22);
            let ph = self.rng.range(0.25, 0.45);
            let h = self.rng.range(0.8, 1.8);
            let model = self.model(ModelClass::Plant, DVec3::new(0.2, 0.4, 0.2), DVec3::new(0.9, 2.0, 0.9));
            let s =
                model.map_or(2.0 * pr + 0.3, |i| self.b.assets.models[i].size.x.max(self.b.assets.models[i].size.z));
            self.on_wall(label, PieceKind::Plant, s, s, 0.0, 15, |st, f| match model {
                Some(i) => (st.model_kit(i, f), true),
                None => {
                    let mut kit = Kit::default();
                    props::plant(&mut kit, f, 0.0, 0.5 * s, 0.0, pr, ph, h, st.m, &mut st.rng);
                    (kit, false)
                }
            });
        }
        let pictures = match kind {
            RoomKind::Bathroom => 0,
            RoomKind::Kitchen => self.rng.below(2),
            _ => 1 + self.rng.below(3),
        };
        for _ in 0..pictures {
            let (w, h, c) = self.picture_size(1.2, 1.05);
            let (fm, art, mount, photo) = self.picture_mats(w, h);
            let blocks = if photo { Vec::new() } else { self.m.art.clone() };
            self.on_wall(label, PieceKind::Picture, w + 0.05, 0.035, 0.0, 15, |s, f| {
                let mut kit = Kit::default();
                props::picture(&mut kit, f, w, h, c, fm, art, mount, &blocks, &mut s.rng);
                (kit, false)
            });
        }
    }

    /// A ceiling light in the middle of each rectangle (hallways: every 3 m).
    fn ceiling_lights(&mut self, k: usize) {
        let label = label_of(k);
        let room = self.plan.rooms[k].clone();
        let m = self.m;
        for r in &room.rects {
            let mm = r.metres();
            let (lx, lz) = (mm[2] - mm[0], mm[3] - mm[1]);
            let n = if room.kind == RoomKind::Hallway { ((lx.max(lz) / 3.0).floor() as usize).max(1) } else { 1 };
            for i in 0..n {
                let t = (i as f64 + 0.5) / n as f64;
                let c = if lx >= lz {
                    DVec2::new(mm[0] + lx * t, 0.5 * (mm[1] + mm[3]))
                } else {
                    DVec2::new(0.5 * (mm[0] + mm[2]), mm[1] + lz * t)
                };
                let area = (lx * lz / n as f64).clamp(3.0, 40.0);
                // About 1 unit of irradiance at 1 m per 15 m² of floor.
                let power = self.rng.range(0.7, 1.1) * (area / 15.0).sqrt();
                let radius = self.rng.range(0.15, 0.25);
                let drop = (room.ceiling >= 2.9 && self.rng.chance(0.5)).then_some(OVERHEAD + 0.05);
                let f = Frame::new(c, 0.0);
                let hang = room.ceiling - OVERHEAD - 0.01;
                let model =
                    self.model(ModelClass::CeilingLight, DVec3::new(0.1, 0.03, 0.1), DVec3::new(0.8, hang, 0.8));
                let (bw, bd) = model.map_or((2.0 * radius, 2.0 * radius), |i| {
                    (self.b.assets.models[i].size.x, self.b.assets.models[i].size.z)
                });
                self.try_at(
                    label,
                    PieceKind::CeilingLight,
                    &f.child(0.0, -0.5 * bd, 0.0),
                    bw,
                    bd,
                    0.0,
                    &mut |s: &mut Self, _f: &Frame| match model {
                        Some(i) => {
                            let size = s.b.assets.models[i].size;
                            let bottom = room.ceiling - size.y;
                            let mut kit = s.model_kit_at(i, &f.child(0.0, -0.5 * size.z, 0.0), bottom);
                            kit.lamp(&f, 0.0, 0.0, bottom - 0.05, [power, power * 0.88, power * 0.7], 0.05);
                            (kit, true)
                        }
                        None => {
                            let mut kit = Kit::default();
                            props::ceiling_light(&mut kit, &f, room.ceiling, drop, m, power, radius);
                            (kit, false)
                        }
                    },
                );
            }
        }
    }
}
