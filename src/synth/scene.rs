//! A town ready for ray tracing: the static primitives in a grid, and snapshots at a time `t`
//! that add the moving actors in a second grid of the same layout.

use super::grid::{CellLists, GridLayout};
use super::primitive::{Primitive, Ray};
use super::town::Town;

/// Grid cell side (m): about a car's length, so a cell holds a handful of primitives while a
/// ray along a 300 m street crosses fewer than a hundred cells.
pub const CELL: f64 = 4.0;
/// Rays start this far from the camera (m) so a camera touching a surface does not see it
/// from inside.
const T_MIN: f64 = 0.05;

/// A town with its acceleration grid.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The town.
    pub town: Town,
    layout: GridLayout,
    statics: CellLists,
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target<'a> {
    /// The ground plane `Y = 0`.
    Ground,
    /// A primitive; `moving` for parts of moving actors.
    Primitive {
        /// The primitive.
        prim: &'a Primitive,
        /// Which face (see [`crate::synth::primitive::Shape::surface`]).
        face: u8,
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
}

impl Scene {
    /// Builds the grid over the town.
    pub fn new(town: Town) -> Self {
        let layout = GridLayout::covering(town.extent, CELL);
        let statics = CellLists::build(
            &layout,
            town.statics.iter().enumerate().map(|(i, p)| (i as u32, p.shape.footprint())),
        );
        Self { town, layout, statics }
    }

    /// The scene with the moving actors placed at time `t` (s).
    pub fn at(&self, t: f64) -> Snapshot<'_> {
        self.at_without(t, &[])
    }

    /// [`Self::at`] without the movers `hidden` marks (`hidden[i]` for `town.movers[i]`; movers
    /// past its end are shown), e.g. those in a drive's way ([`super::clearance`]).
    pub fn at_without(&self, t: f64, hidden: &[bool]) -> Snapshot<'_> {
        let mut movers = Vec::new();
        for (i, a) in self.town.movers.iter().enumerate() {
            if !hidden.get(i).copied().unwrap_or(false) {
                a.place(t, &mut movers);
            }
        }
        let mover_lists = CellLists::build(
            &self.layout,
            movers.iter().enumerate().map(|(i, p)| (i as u32, p.shape.footprint())),
        );
        Snapshot { scene: self, movers, mover_lists }
    }
}

impl<'a> Snapshot<'a> {
    /// The nearest hit along `ray` (origin above the ground), or `None` for the sky.
    pub fn trace(&'a self, ray: &Ray) -> Option<Hit<'a>> {
        let town = &self.scene.town;
        let t_ground = if ray.dir.y > 0.0 { -ray.origin.y / ray.dir.y } else { f64::INFINITY };
        // Above the tallest object nothing but sky: leave the walk once the ray climbs past it.
        let top = -(town.max_height + 0.5);
        let t_top = if ray.dir.y < 0.0 { (top - ray.origin.y) / ray.dir.y } else { f64::INFINITY };
        let t_end = t_ground.min(t_top.max(T_MIN));
        let mut best: Option<Hit<'a>> = None;
        let mut best_t = t_end;
        self.scene.layout.walk(ray, T_MIN, t_end, |cell, t_exit| {
            for (list, prims, moving) in [
                (self.scene.statics.cell(cell), &town.statics, false),
                (self.mover_lists.cell(cell), &self.movers, true),
            ] {
                for &i in list {
                    let prim = &prims[i as usize];
                    if let Some((t, face)) = prim.shape.intersect(ray, T_MIN, best_t) {
                        best_t = t;
                        best = Some(Hit { t, target: Target::Primitive { prim, face, moving } });
                    }
                }
            }
            best_t <= t_exit
        });
        best.or_else(|| t_ground.is_finite().then_some(Hit { t: t_ground, target: Target::Ground }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::town::TownConfig;
    use glam::DVec3;

    #[test]
    fn grid_trace_matches_brute_force() {
        let scene = Scene::new(Town::generate(&TownConfig::default(), 3));
        let snap = scene.at(1.0);
        let street = &scene.town.streets;
        let origin = DVec3::new(street.xs[1] + 1.75, -1.6, street.zs[1] + 10.0);
        for k in 0..400 {
            let a = k as f64 * 0.157;
            let dir = DVec3::new(a.sin(), ((k % 7) as f64 - 3.0) * 0.2, a.cos());
            let ray = Ray::new(origin, dir);
            let fast = snap.trace(&ray).map(|h| h.t);
            let mut slow: Option<f64> = None;
            for p in scene.town.statics.iter().chain(&snap.movers) {
                if let Some((t, _)) = p.shape.intersect(&ray, T_MIN, slow.unwrap_or(f64::INFINITY)) {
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
        let scene = Scene::new(Town::generate(&TownConfig::default(), 3));
        let n = scene.town.movers.len();
        assert!(n >= 2);
        let all = scene.at(1.0).movers.len();
        let mut hidden = vec![false; n];
        hidden[0] = true;
        let mut first = Vec::new();
        scene.town.movers[0].place(1.0, &mut first);
        assert_eq!(scene.at_without(1.0, &hidden).movers.len(), all - first.len());
        assert_eq!(scene.at_without(1.0, &vec![true; n]).movers.len(), 0);
        // A short mask shows the rest.
        assert_eq!(scene.at_without(1.0, &[]).movers.len(), all);
    }
}
