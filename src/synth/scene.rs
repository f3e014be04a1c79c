//! A world ready for ray tracing: the static primitives in a grid, and snapshots at a time `t`
//! that add the moving actors in a second grid of the same layout.

use super::grid::{CellLists, GridLayout};
use super::primitive::{Footprint, Primitive, Ray};
use super::world::{Ground, World};
use glam::DVec3;
use std::cell::RefCell;

/// Town grid cell side (m): about a car's length, so a cell holds a handful of primitives while
/// a ray along a 300 m street crosses fewer than a hundred cells. Worlds choose their own
/// ([`World::cell`]).
pub const CELL: f64 = 4.0;
/// Camera rays start this far from the camera (m) so a camera touching a surface does not see
/// it from inside.
pub const T_MIN: f64 = 0.05;

/// A world with its acceleration grid.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The world.
    pub world: World,
    layout: GridLayout,
    statics: CellLists,
    /// `(min, max)` world Y of each static primitive: a ray passing a cell wholly above or
    /// below a primitive skips it (eye-level rays under forest crowns).
    static_y: Vec<(f64, f64)>,
    /// Footprint of each static primitive (for [`Snapshot::occluders_near`]).
    static_footprints: Vec<Footprint>,
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target<'a> {
    /// The ground ([`World::ground`]).
    Ground,
    /// A primitive: a static one, or a part of a moving actor (`id.moving`).
    Primitive {
        /// The primitive.
        prim: &'a Primitive,
        /// Which face or mesh triangle (see [`crate::synth::primitive::Shape::surface`]).
        face: u32,
        /// Where it is listed.
        id: PrimRef,
    },
}

/// The nearest hit of a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit<'a> {
    /// Ray parameter.
    pub t: f64,
    /// What was hit.
    pub target: Target<'a>,
}

/// One primitive of a [`Snapshot`]: `index` into the world's statics, or into the snapshot's
/// movers when `moving`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PrimRef {
    /// True for a moving actor's part.
    pub moving: bool,
    /// Index in its list.
    pub index: u32,
}

/// The scene at one instant.
#[derive(Debug, Clone)]
pub struct Snapshot<'a> {
    /// The scene.
    pub scene: &'a Scene,
    movers: Vec<Primitive>,
    mover_lists: CellLists,
    mover_y: Vec<(f64, f64)>,
    mover_footprints: Vec<Footprint>,
}

impl Scene {
    /// Builds the grid over the world.
    pub fn new(world: World) -> Self {
        let layout = GridLayout::covering(world.extent, world.cell);
        let statics =
            CellLists::build(&layout, world.statics.iter().enumerate().map(|(i, p)| (i as u32, p.shape.footprint())));
        let static_y = world.statics.iter().map(|p| p.shape.y_range()).collect();
        let static_footprints = world.statics.iter().map(|p| p.shape.footprint()).collect();
        Self { world, layout, statics, static_y, static_footprints }
    }

    /// The scene with the moving actors placed at time `t` (s).
    pub fn at(&self, t: f64) -> Snapshot<'_> {
        self.at_without(t, &[])
    }

    /// [`Self::at`] without the movers `hidden` marks (`hidden[i]` for `town.movers[i]`; movers
    /// past its end are shown), e.g. those in a drive's way ([`super::clearance`]).
    pub fn at_without(&self, t: f64, hidden: &[bool]) -> Snapshot<'_> {
        let mut movers = Vec::new();
        for (i, a) in self.world.movers.iter().enumerate() {
            if !hidden.get(i).copied().unwrap_or(false) {
                a.place(t, &mut movers);
            }
        }
        let mover_lists =
            CellLists::build(&self.layout, movers.iter().enumerate().map(|(i, p)| (i as u32, p.shape.footprint())));
        let mover_y = movers.iter().map(|p| p.shape.y_range()).collect();
        let mover_footprints = movers.iter().map(|p| p.shape.footprint()).collect();
        Snapshot { scene: self, movers, mover_lists, mover_y, mover_footprints }
    }
}

impl<'a> Snapshot<'a> {
    /// The nearest hit along a camera ray (origin above the ground), or `None` for the sky.
    pub fn trace(&'a self, ray: &Ray) -> Option<Hit<'a>> {
        self.trace_between(ray, T_MIN, f64::INFINITY)
    }

    /// The nearest hit with `t ∈ (t_min, t_max)`.
    pub fn trace_between(&'a self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit<'a>> {
        let world = &self.scene.world;
        if let Ground::Terrain(terrain) = &world.ground {
            // The march is the costly part: bound it by the primitives' hit first.
            let mut best = self.nearest_primitive(ray, t_min, t_max);
            let limit = best.map_or(t_max.min(self.exit(ray)), |h| h.t);
            if let Some(t) = terrain.intersect(ray, t_min, limit) {
                best = Some(Hit { t, target: Target::Ground });
            }
            return best;
        }
        let t_ground = self.flat_ground(ray);
        let ground = (t_ground > t_min && t_ground < t_max).then_some(Hit { t: t_ground, target: Target::Ground });
        let limit = t_max.min(t_ground);
        self.nearest_primitive(ray, t_min, limit).or(ground)
    }

    /// Ray parameter where the ray meets a flat ground (the plane `y = 0`); ∞ for a ray that
    /// does not descend, and for a terrain (marched on its own).
    fn flat_ground(&self, ray: &Ray) -> f64 {
        match self.scene.world.ground {
            Ground::Terrain(_) => f64::INFINITY,
            _ if ray.dir.y > 0.0 => -ray.origin.y / ray.dir.y,
            _ => f64::INFINITY,
        }
    }

    /// Ray parameter where the ray climbs above everything (∞ when it does not climb).
    fn exit(&self, ray: &Ray) -> f64 {
        let top = -(self.scene.world.max_height + 0.5);
        if ray.dir.y < 0.0 { ((top - ray.origin.y) / ray.dir.y).max(0.0) } else { f64::INFINITY }
    }

    /// The nearest static or moving primitive hit with `t ∈ (t_min, t_max)`.
    fn nearest_primitive(&'a self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit<'a>> {
        self.primitive_hit(ray, t_min, t_max, false)
    }

    /// A primitive hit with `t ∈ (t_min, t_max)`: the nearest, or with `first` the first
    /// primitive found to lie in the range (enough for a shadow ray; that hit's `t` is then
    /// only a bound, the range's end, and its `face` 0).
    ///
    /// A primitive listed in several cells is intersected once per ray ([`Mailbox`]): a second
    /// test could only search a shorter range for a hit the first one did not find nearer.
    fn primitive_hit(&'a self, ray: &Ray, t_min: f64, t_max: f64, first: bool) -> Option<Hit<'a>> {
        MAILBOX.with_borrow_mut(|mailbox| self.primitive_hit_with(ray, t_min, t_max, first, mailbox))
    }

    fn primitive_hit_with(
        &'a self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        first: bool,
        mailbox: &mut Mailbox,
    ) -> Option<Hit<'a>> {
        let world = &self.scene.world;
        let stamp = mailbox.next_ray(world.statics.len() + self.movers.len());
        let offsets = [0, world.statics.len()];
        // Above the tallest object nothing but sky: leave the walk once the ray climbs past it.
        let t_end = t_max.min(self.exit(ray).max(t_min));
        let mut best: Option<Hit<'a>> = None;
        let mut best_t = t_end;
        let mut t_enter = t_min;
        self.scene.layout.walk(ray, t_min, t_end, |cell, t_exit| {
            // The ray's Y range inside this cell (Y is linear in t).
            let (ya, yb) = (ray.origin.y + ray.dir.y * t_enter, ray.origin.y + ray.dir.y * t_exit.min(best_t));
            let (y_lo, y_hi) = (ya.min(yb), ya.max(yb));
            for (list, prims, ys, moving, offset) in [
                (self.scene.statics.cell(cell), &world.statics, &self.scene.static_y, false, offsets[0]),
                (self.mover_lists.cell(cell), &self.movers, &self.mover_y, true, offsets[1]),
            ] {
                for &i in list {
                    let (top, bottom) = ys[i as usize];
                    if top > y_hi || bottom < y_lo {
                        continue;
                    }
                    if !mailbox.first_visit(offset + i as usize, stamp) {
                        continue;
                    }
                    let prim = &prims[i as usize];
                    let id = PrimRef { moving, index: i };
                    if first {
                        if prim.shape.occludes(ray, t_min, best_t, &world.meshes) {
                            best = Some(Hit { t: best_t, target: Target::Primitive { prim, face: 0, id } });
                            return true;
                        }
                    } else if let Some((t, face)) = prim.shape.intersect(ray, t_min, best_t, &world.meshes) {
                        best_t = t;
                        best = Some(Hit { t, target: Target::Primitive { prim, face, id } });
                    }
                }
            }
            t_enter = t_exit;
            best_t <= t_exit
        });
        best
    }

    /// The primitives, static and moving, whose bounds meet the axis-aligned box `lo..hi`,
    /// each once, into `out` (cleared first): every primitive a ray can hit while it stays in
    /// the box. Short rays from one point (ambient occlusion's) share one such gathering
    /// instead of walking the grid each.
    pub fn occluders_near(&self, lo: DVec3, hi: DVec3, out: &mut Vec<PrimRef>) {
        out.clear();
        let world = &self.scene.world;
        MAILBOX.with_borrow_mut(|mailbox| {
            let stamp = mailbox.next_ray(world.statics.len() + self.movers.len());
            let offsets = [0, world.statics.len()];
            for cell in self.scene.layout.cells([lo.x, lo.z, hi.x, hi.z]) {
                for (list, ys, footprints, moving, offset) in [
                    (
                        self.scene.statics.cell(cell),
                        &self.scene.static_y,
                        &self.scene.static_footprints,
                        false,
                        offsets[0],
                    ),
                    (self.mover_lists.cell(cell), &self.mover_y, &self.mover_footprints, true, offsets[1]),
                ] {
                    for &i in list {
                        let (top, bottom) = ys[i as usize];
                        let f = footprints[i as usize];
                        if top > hi.y || bottom < lo.y || f[0] > hi.x || f[2] < lo.x || f[1] > hi.z || f[3] < lo.z {
                            continue;
                        }
                        if mailbox.first_visit(offset + i as usize, stamp) {
                            out.push(PrimRef { moving, index: i });
                        }
                    }
                }
            }
        });
    }

    /// The nearest hit `t ∈ (0, t_max)` of an ambient-occlusion ray among the primitives `near`
    /// ([`Self::occluders_near`] of a box the ray stays in for `t < t_max`) and a flat ground;
    /// a terrain does not occlude itself (its slopes bend by millimetres over an occlusion
    /// range, and marching it is most of a park frame's cost).
    pub fn nearest_occluder(&self, ray: &Ray, t_max: f64, near: &[PrimRef]) -> Option<f64> {
        let t_ground = self.flat_ground(ray);
        let mut best = if t_ground > 0.0 { t_max.min(t_ground) } else { t_max };
        for prim in near.iter().filter_map(|&id| self.primitive(id)) {
            if let Some((t, _)) = prim.shape.intersect(ray, 0.0, best, &self.scene.world.meshes) {
                best = t;
            }
        }
        (best < t_max).then_some(best)
    }

    /// The primitive `id` names, if it is in this snapshot.
    pub fn primitive(&self, id: PrimRef) -> Option<&Primitive> {
        if id.moving { &self.movers } else { &self.scene.world.statics }.get(id.index as usize)
    }

    /// True when anything (ground included) lies along `ray` for `t ∈ (t_min, t_max)`: a
    /// shadow ray's test, which stops at the first primitive found instead of the nearest. It
    /// tries the primitive `hint` first and leaves in it the primitive that blocked the ray:
    /// neighbouring pixels' shadow rays towards one light are mostly blocked by the same wall
    /// or crown, so one primitive test replaces a walk through the grid. The answer is the same
    /// for any hint (`&mut None` for none): a hint is only a primitive of this snapshot to test
    /// first (one out of range is ignored).
    pub fn occluded(&self, ray: &Ray, t_min: f64, t_max: f64, hint: &mut Option<PrimRef>) -> bool {
        let world = &self.scene.world;
        let t_ground = self.flat_ground(ray);
        if t_ground > t_min && t_ground < t_max {
            return true;
        }
        let t_end = t_max.min(self.exit(ray).max(t_min));
        if hint.and_then(|h| self.primitive(h)).is_some_and(|p| p.shape.occludes(ray, t_min, t_end, &world.meshes)) {
            return true;
        }
        if let Some(Hit { target: Target::Primitive { id, .. }, .. }) = self.primitive_hit(ray, t_min, t_end, true) {
            *hint = Some(id);
            return true;
        }
        match &world.ground {
            Ground::Terrain(terrain) => terrain.intersect(ray, t_min, t_end).is_some(),
            _ => false,
        }
    }
}

/// Per-thread "already intersected" marks: `stamps[i] == ray` when primitive `i` (statics
/// first, then the snapshot's movers) was tested along the current ray.
#[derive(Debug, Default)]
struct Mailbox {
    stamps: Vec<u32>,
    ray: u32,
}

impl Mailbox {
    /// A fresh stamp for a new ray over `n` primitives.
    fn next_ray(&mut self, n: usize) -> u32 {
        if self.stamps.len() < n {
            self.stamps.resize(n, 0);
        }
        self.ray = self.ray.wrapping_add(1);
        if self.ray == 0 {
            // After 2³² rays: forget the old stamps so none collides with the new ones.
            self.stamps.fill(0);
            self.ray = 1;
        }
        self.ray
    }

    /// Marks primitive `slot` as seen by the ray `stamp`; false when it already was.
    fn first_visit(&mut self, slot: usize, stamp: u32) -> bool {
        let seen = &mut self.stamps[slot];
        let first = *seen != stamp;
        *seen = stamp;
        first
    }
}

thread_local! {
    static MAILBOX: RefCell<Mailbox> = RefCell::new(Mailbox::default());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::town::{TownConfig, generate};
    use glam::DVec3;

    #[test]
    fn grid_trace_matches_brute_force() {
        let scene = Scene::new(generate(&TownConfig::default(), 3));
        let snap = scene.at(1.0);
        let street = scene.world.streets().unwrap();
        let origin = DVec3::new(street.xs[1] + 1.75, -1.6, street.zs[1] + 10.0);
        for k in 0..400 {
            let a = k as f64 * 0.157;
            let dir = DVec3::new(a.sin(), ((k % 7) as f64 - 3.0) * 0.2, a.cos());
            let ray = Ray::new(origin, dir);
            let fast = snap.trace(&ray).map(|h| h.t);
            let mut slow: Option<f64> = None;
            for p in scene.world.statics.iter().chain(&snap.movers) {
                if let Some((t, _)) = p.shape.intersect(&ray, T_MIN, slow.unwrap_or(f64::INFINITY), &[]) {
                    slow = Some(t);
                }
            }
            let ground = if dir.y > 0.0 { Some(-origin.y / dir.y) } else { None };
            let slow = match (slow, ground) {
                (Some(a), Some(g)) => Some(a.min(g)),
                (a, g) => a.or(g),
            };
            match (fast, slow) {
                (Some(f), Some(s)) => assert!((f - s).abs() < 1e-9, "ray {k}: {f} vs {s}"),
                (None, None) => {}
                other => panic!("ray {k}: {other:?}"),
            }
        }
    }

    #[test]
    fn hidden_movers_are_not_placed() {
        let scene = Scene::new(generate(&TownConfig::default(), 3));
        let n = scene.world.movers.len();
        assert!(n >= 2);
        let all = scene.at(1.0).movers.len();
        let mut hidden = vec![false; n];
        hidden[0] = true;
        let mut first = Vec::new();
        scene.world.movers[0].place(1.0, &mut first);
        assert_eq!(scene.at_without(1.0, &hidden).movers.len(), all - first.len());
        assert_eq!(scene.at_without(1.0, &vec![true; n]).movers.len(), 0);
        // A short mask shows the rest.
        assert_eq!(scene.at_without(1.0, &[]).movers.len(), all);
    }
}
