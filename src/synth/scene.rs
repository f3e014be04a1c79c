//! A world ready for ray tracing: the static primitives in a grid and a bounding-volume
//! hierarchy, and snapshots at a time `t` that add the moving actors in a second grid of the
//! same layout and a second hierarchy.
//!
//! Camera rays (and [`Snapshot::trace_between`]) walk the grid for the nearest hit, whose
//! primitive gives the pixel its material: where two primitives are hit at exactly the same
//! `t` (coplanar faces) the grid's walking order picks the one, and datasets depend on it, so
//! camera rays keep it. Shadow and occlusion rays need only a yes/no or a distance, which no
//! order can change, and use the [`Bvh`]: it bounds a room's or a forest's primitives in 3D,
//! where a grid column holds a room's whole height and every crown above a path.

use super::bvh::{Aabb, Bvh};
use super::grid::{CellLists, GridLayout};
use super::primitive::{Primitive, Ray};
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
    /// The hierarchy over the static primitives, for shadow and occlusion rays.
    static_bvh: Bvh,
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target<'a> {
    /// The ground ([`World::ground`]).
    Ground,
    /// A primitive; `moving` for parts of moving actors.
    Primitive {
        /// The primitive.
        prim: &'a Primitive,
        /// Which face or mesh triangle (see [`crate::synth::primitive::Shape::surface`]).
        face: u32,
        /// True for moving actors.
        moving: bool,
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

/// The scene at one instant.
#[derive(Debug, Clone)]
pub struct Snapshot<'a> {
    /// The scene.
    pub scene: &'a Scene,
    movers: Vec<Primitive>,
    mover_lists: CellLists,
    mover_y: Vec<(f64, f64)>,
    mover_bvh: Bvh,
}

/// A primitive of a [`Snapshot`]: a static one (index into [`World::statics`]) or a moving
/// one (index into the snapshot's placed movers). Ordered statics first, then by index: the
/// order in which ties between equal hits are broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum PrimRef {
    /// `World::statics[i]`.
    Static(u32),
    /// The snapshot's `i`-th placed mover part.
    Mover(u32),
}

/// The hierarchy over `prims`' world boxes.
fn hierarchy(prims: &[Primitive]) -> Bvh {
    let boxes: Vec<Aabb> = prims.iter().map(|p| p.shape.bounds()).collect();
    Bvh::new(&boxes)
}

impl Scene {
    /// Builds the grid and the hierarchy over the world.
    pub fn new(world: World) -> Self {
        let layout = GridLayout::covering(world.extent, world.cell);
        let statics =
            CellLists::build(&layout, world.statics.iter().enumerate().map(|(i, p)| (i as u32, p.shape.footprint())));
        let static_y = world.statics.iter().map(|p| p.shape.y_range()).collect();
        let static_bvh = hierarchy(&world.statics);
        Self { world, layout, statics, static_y, static_bvh }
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
        let mover_bvh = hierarchy(&movers);
        Snapshot { scene: self, movers, mover_lists, mover_y, mover_bvh }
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
        let t_ground = match &world.ground {
            Ground::Terrain(terrain) => {
                // The march is the costly part: bound it by the primitives' hit first.
                let mut best = self.nearest_primitive(ray, t_min, t_max);
                let limit = best.map_or(t_max.min(self.exit(ray)), |h| h.t);
                if let Some(t) = terrain.intersect(ray, t_min, limit) {
                    best = Some(Hit { t, target: Target::Ground });
                }
                return best;
            }
            _ if ray.dir.y > 0.0 => -ray.origin.y / ray.dir.y,
            _ => f64::INFINITY,
        };
        let ground = (t_ground > t_min && t_ground < t_max).then_some(Hit { t: t_ground, target: Target::Ground });
        let limit = t_max.min(t_ground);
        self.nearest_primitive(ray, t_min, limit).or(ground)
    }

    /// Ray parameter where the ray climbs above everything (∞ when it does not climb).
    fn exit(&self, ray: &Ray) -> f64 {
        let top = -(self.scene.world.max_height + 0.5);
        if ray.dir.y < 0.0 { ((top - ray.origin.y) / ray.dir.y).max(0.0) } else { f64::INFINITY }
    }

    /// The nearest static or moving primitive hit with `t ∈ (t_min, t_max)`.
    ///
    /// A primitive listed in several cells is intersected once per ray ([`Mailbox`]): a second
    /// test could only search a shorter range for a hit the first one did not find nearer.
    fn nearest_primitive(&'a self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit<'a>> {
        MAILBOX.with_borrow_mut(|mailbox| self.nearest_primitive_with(ray, t_min, t_max, mailbox))
    }

    fn nearest_primitive_with(&'a self, ray: &Ray, t_min: f64, t_max: f64, mailbox: &mut Mailbox) -> Option<Hit<'a>> {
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
                    let seen = &mut mailbox.stamps[offset + i as usize];
                    if *seen == stamp {
                        continue;
                    }
                    *seen = stamp;
                    let prim = &prims[i as usize];
                    if let Some((t, face)) = prim.shape.intersect(ray, t_min, best_t, &world.meshes) {
                        best_t = t;
                        best = Some(Hit { t, target: Target::Primitive { prim, face, moving } });
                    }
                }
            }
            t_enter = t_exit;
            best_t <= t_exit
        });
        best
    }

    /// The nearest hit within `(t_min, t_max)` of an ambient-occlusion ray: like
    /// [`Self::trace_between`] but a terrain does not occlude itself (its slopes bend by
    /// millimetres over an occlusion range, and marching it is most of a park frame's cost).
    pub fn occluder(&'a self, ray: &Ray, t_min: f64, t_max: f64) -> Option<Hit<'a>> {
        match self.scene.world.ground {
            Ground::Terrain(_) => self.nearest_primitive(ray, t_min, t_max),
            _ => self.trace_between(ray, t_min, t_max),
        }
    }

    /// The nearest hit distance within `(t_min, t_max)` of an ambient-occlusion ray, as
    /// [`Self::occluder`]'s `t`, testing only the primitives `near` (sorted, as
    /// [`Self::near`] gives them): exact when `near` holds every primitive within
    /// `t_max·|dir|` of the ray's origin, since no other can be hit in the range.
    pub fn occluder_among(&self, ray: &Ray, t_min: f64, t_max: f64, near: &[PrimRef]) -> Option<f64> {
        let world = &self.scene.world;
        let t_ground = match world.ground {
            Ground::Terrain(_) => f64::INFINITY,
            _ if ray.dir.y > 0.0 => -ray.origin.y / ray.dir.y,
            _ => f64::INFINITY,
        };
        let ground = (t_ground > t_min && t_ground < t_max).then_some(t_ground);
        // As `trace_between` and `nearest_primitive`: primitives up to the ground and the exit.
        let mut best = t_max.min(t_ground).min(self.exit(ray).max(t_min));
        let mut found = None;
        for &r in near {
            if let Some((t, _)) = self.primitive(r).shape.intersect(ray, t_min, best, &world.meshes) {
                best = t;
                found = Some(t);
            }
        }
        found.or(ground)
    }

    /// The primitives whose boxes meet the ball of `radius` about `centre`, into `out`
    /// (cleared first), statics first and by index.
    pub fn near(&self, centre: DVec3, radius: f64, out: &mut Vec<PrimRef>) {
        out.clear();
        self.scene.static_bvh.within(centre, radius, |i| out.push(PrimRef::Static(i)));
        self.mover_bvh.within(centre, radius, |i| out.push(PrimRef::Mover(i)));
        out.sort_unstable();
    }

    /// The primitive `r` refers to.
    pub fn primitive(&self, r: PrimRef) -> &Primitive {
        match r {
            PrimRef::Static(i) => &self.scene.world.statics[i as usize],
            PrimRef::Mover(i) => &self.movers[i as usize],
        }
    }

    /// True when anything (ground included) lies along `ray` for `t ∈ (t_min, t_max)`: a
    /// shadow ray's test, which stops at the first primitive found instead of the nearest.
    pub fn occluded(&self, ray: &Ray, t_min: f64, t_max: f64) -> bool {
        self.occluded_remembering(ray, t_min, t_max, &mut None)
    }

    /// [`Self::occluded`], testing the primitive `last` first and remembering in it the one
    /// that blocked: neighbouring pixels' shadow rays towards one light are mostly blocked by
    /// the same wall or ceiling, and the answer does not depend on the order of the tests.
    pub fn occluded_remembering(&self, ray: &Ray, t_min: f64, t_max: f64, last: &mut Option<PrimRef>) -> bool {
        let world = &self.scene.world;
        let t_ground = match &world.ground {
            Ground::Terrain(_) => f64::INFINITY,
            _ if ray.dir.y > 0.0 => -ray.origin.y / ray.dir.y,
            _ => f64::INFINITY,
        };
        if t_ground > t_min && t_ground < t_max {
            return true;
        }
        let t_end = t_max.min(self.exit(ray).max(t_min));
        if let Some(r) = *last
            && self.primitive(r).shape.occludes(ray, t_min, t_end, &world.meshes)
        {
            return true;
        }
        if let Some(r) = self.blocker(ray, t_min, t_max) {
            *last = Some(r);
            return true;
        }
        match &world.ground {
            Ground::Terrain(terrain) => terrain.intersect(ray, t_min, t_end).is_some(),
            _ => false,
        }
    }

    /// A static or moving primitive that lies along `ray` within `(t_min, t_max)`, if any.
    fn blocker(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<PrimRef> {
        let world = &self.scene.world;
        let t_end = t_max.min(self.exit(ray).max(t_min));
        let blocks = |p: &Primitive| p.shape.occludes(ray, t_min, t_end, &world.meshes);
        let statics = self.scene.static_bvh.find(ray, t_min, t_end, |i| blocks(&world.statics[i as usize]));
        statics.map(PrimRef::Static).or_else(|| {
            self.mover_bvh.find(ray, t_min, t_end, |i| blocks(&self.movers[i as usize])).map(PrimRef::Mover)
        })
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
}

thread_local! {
    static MAILBOX: RefCell<Mailbox> = RefCell::new(Mailbox::default());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::synth::Assets;
    use crate::synth::town::{TownConfig, generate};
    use crate::synth::{indoor, nature};
    use proptest::prelude::*;

    /// The nearest primitive hit by testing every primitive, statics then movers, in index
    /// order: its `t` is what [`Snapshot::nearest_primitive`] must return (which primitive
    /// wins an exact tie follows the grid's order instead).
    fn brute_nearest<'a>(
        snap: &'a Snapshot<'a>,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
    ) -> Option<(f64, *const Primitive, u32)> {
        let world = &snap.scene.world;
        let mut best: Option<(f64, *const Primitive, u32)> = None;
        for p in world.statics.iter().chain(&snap.movers) {
            if let Some((t, face)) = p.shape.intersect(ray, t_min, best.map_or(t_max, |b| b.0), &world.meshes) {
                best = Some((t, p as *const Primitive, face));
            }
        }
        best
    }

    /// Compares the grid's nearest hit and the hierarchy's shadow and occlusion tests with
    /// brute force over `rays` rays
    /// from random points of the world's box, in random directions and of random lengths.
    fn check_against_brute_force(snap: &Snapshot<'_>, seed: u64, rays: usize) {
        let world = &snap.scene.world;
        let mut rng = Rng::new(seed);
        let [x0, z0, x1, z1] = world.extent;
        for k in 0..rays {
            let o = DVec3::new(rng.range(x0, x1), -rng.range(0.1, world.max_height.max(0.2)), rng.range(z0, z1));
            let d = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            if d.length_squared() < 1e-6 {
                continue;
            }
            let ray = Ray::new(o, d);
            let t_max = if k % 2 == 0 { f64::INFINITY } else { rng.range(0.1, 5.0) };
            let fast = snap.nearest_primitive(&ray, 0.0, t_max).map(|h| h.t);
            let slow = brute_nearest(snap, &ray, 0.0, t_max).map(|b| b.0);
            assert_eq!(fast, slow, "{:?} ray {k}: {ray:?} up to {t_max}", world.kind);
            let blocked =
                world.statics.iter().chain(&snap.movers).any(|p| p.shape.occludes(&ray, 0.0, t_max, &world.meshes));
            let blocker = snap.blocker(&ray, 0.0, t_max);
            assert_eq!(blocker.is_some(), blocked, "{:?} ray {k}", world.kind);
            // The occlusion ball's primitives give the nearest hit within it.
            if t_max.is_finite() {
                let mut near = Vec::new();
                snap.near(o, t_max * d.length() * (1.0 + 1e-9), &mut near);
                let expect = snap.occluder(&ray, 0.0, t_max).map(|h| h.t);
                assert_eq!(snap.occluder_among(&ray, 0.0, t_max, &near), expect, "{:?} ray {k}", world.kind);
            }
        }
    }

    #[test]
    fn town_trace_matches_brute_force() {
        let scene = Scene::new(generate(&TownConfig::default(), 3));
        let snap = scene.at(1.0);
        assert!(!snap.movers.is_empty());
        check_against_brute_force(&snap, 1, 2000);
        // Camera rays along a street, ground included.
        let street = scene.world.streets().unwrap();
        let origin = DVec3::new(street.xs[1] + 1.75, -1.6, street.zs[1] + 10.0);
        for k in 0..400 {
            let a = k as f64 * 0.157;
            let dir = DVec3::new(a.sin(), ((k % 7) as f64 - 3.0) * 0.2, a.cos());
            let ray = Ray::new(origin, dir);
            let fast = snap.trace(&ray).map(|h| h.t);
            let slow = brute_nearest(&snap, &ray, T_MIN, f64::INFINITY).map(|b| b.0);
            let ground = if dir.y > 0.0 { Some(-origin.y / dir.y) } else { None };
            let slow = match (slow, ground) {
                (Some(a), Some(g)) => Some(a.min(g)),
                (a, g) => a.or(g),
            };
            assert_eq!(fast, slow, "ray {k}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]
        #[test]
        fn generated_worlds_trace_as_brute_force(seed in any::<u64>(), kind in 0..3u8) {
            let world = match kind {
                0 => indoor::generate(&indoor::IndoorConfig::default(), seed, &Assets::default()),
                1 => nature::generate(&nature::NatureConfig::default(), seed, &Assets::default()),
                _ => crate::synth::town::generate_with(&TownConfig::v2(), seed, &Assets::default()),
            };
            let scene = Scene::new(world);
            check_against_brute_force(&scene.at(2.0), seed, 300);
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
