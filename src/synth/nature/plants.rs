//! Trees, bushes, ferns and flowers built from cylinders, thin boxes and ellipsoid clumps (sizes
//! in the module docs of [`super`]), or from the assets' models.

use super::Builder;
use crate::synth::assets::ModelClass;
use crate::synth::primitive::{Ellipsoid, MeshInstance, Shape, VCylinder, YawBox};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

/// Trunks are sunk this far below the lowest ground under them (m), so no gap shows on slopes.
const SINK: f64 = 0.2;

/// Tree species.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Species {
    Broadleaf,
    Spruce,
    Pine,
    Birch,
}

/// Where a tree grows, which sets its proportions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Habit {
    /// Alone on a lawn: wide low crown.
    Open,
    /// In a forest: tall, narrow, high crown.
    Stand,
    /// At a wood's edge: crown down low, to close the view.
    Edge,
    /// A small garden tree.
    Fruit,
    /// A young tree of a forest's understory, 2–7 m.
    Young,
}

type Parts = Vec<(Shape, u16)>;

fn cyl(x: f64, z: f64, r: f64, y0: f64, y1: f64) -> Shape {
    Shape::Cylinder(VCylinder { x, z, radius: r, y0, y1 })
}

fn ell(c: DVec3, r: DVec3) -> Shape {
    Shape::Ellipsoid(Ellipsoid { centre: c, radii: r })
}

/// A thin horizontal box from `(x, z)` along `yaw` for `len` metres at world `y`.
fn branch(x: f64, z: f64, y: f64, yaw: f64, len: f64, thick: f64) -> Shape {
    let (s, c) = yaw.sin_cos();
    let centre = DVec3::new(x + s * len * 0.5, y, z + c * len * 0.5);
    Shape::Box(YawBox::new(centre, DVec3::new(thick, thick, len * 0.5), yaw))
}

impl Builder<'_> {
    /// Bottom `Y` for a trunk of radius `r` at `(x, z)`.
    fn trunk_foot(&self, x: f64, z: f64, r: f64) -> f64 {
        let (lo, _) = self.h_range(DVec2::new(x, z), r);
        -lo + SINK
    }

    /// A tree of `species` with its height drawn for `habit`, or a model tree.
    pub(super) fn tree(&mut self, species: Species, habit: Habit, x: f64, z: f64) -> Parts {
        let height = match (species, habit) {
            (_, Habit::Fruit) => self.rng.range(4.0, 7.0),
            (Species::Birch, Habit::Young) => self.rng.range(3.0, 7.0),
            (_, Habit::Young) => self.rng.range(2.0, 6.0),
            (Species::Broadleaf, Habit::Stand) => self.rng.range(15.0, 28.0),
            (Species::Broadleaf, _) => self.rng.range(8.0, 20.0),
            (Species::Spruce, Habit::Stand) => self.rng.range(12.0, 30.0),
            (Species::Spruce, Habit::Edge) => self.rng.range(10.0, 24.0),
            (Species::Spruce, _) => self.rng.range(6.0, 16.0),
            (Species::Pine, _) => self.rng.range(14.0, 28.0),
            (Species::Birch, _) => self.rng.range(8.0, 18.0),
        };
        if matches!(species, Species::Broadleaf | Species::Spruce)
            && let Some(parts) = self.model(ModelClass::Tree, x, z, height, 0.4, None)
        {
            return parts;
        }
        match species {
            Species::Broadleaf => self.broadleaf(habit, x, z, height),
            Species::Spruce => self.spruce(habit, x, z, height),
            Species::Pine if habit == Habit::Young => self.spruce(habit, x, z, height),
            Species::Pine => self.pine(x, z, height),
            Species::Birch => self.birch(habit, x, z, height),
        }
    }

    /// Trunk radius (m) of a tree spaced for the disc grid: the parts' first cylinder.
    pub(super) fn trunk_radius(parts: &Parts) -> f64 {
        parts
            .iter()
            .find_map(|(s, _)| match s {
                Shape::Cylinder(c) => Some(c.radius),
                Shape::Mesh(m) => Some(0.25 * (m.hi.x - m.lo.x).min(m.hi.z - m.lo.z)),
                _ => None,
            })
            .unwrap_or(0.3)
    }

    fn broadleaf(&mut self, habit: Habit, x: f64, z: f64, h: f64) -> Parts {
        let g = self.h(x, z);
        let rng = &mut self.rng;
        let (r, clear, crown_r) = match habit {
            Habit::Open => {
                // Trunk diameter 0.3–1 m growing with height.
                let r = 0.15 + (h - 8.0) / 12.0 * 0.3 + rng.range(-0.02, 0.05);
                (r, rng.range(2.5, 5.0).min(0.4 * h), rng.range(0.28, 0.4) * h)
            }
            Habit::Stand => {
                let r = 0.15 + (h - 15.0) / 13.0 * 0.15 + rng.range(0.0, 0.03);
                (r, rng.range(0.45, 0.6) * h, rng.range(0.15, 0.2) * h)
            }
            Habit::Edge => (0.15 + rng.range(0.0, 0.15), rng.range(0.8, 2.0), rng.range(0.25, 0.35) * h),
            Habit::Fruit => (rng.range(0.07, 0.12), rng.range(0.9, 1.6), rng.range(0.3, 0.42) * h),
            Habit::Young => (rng.range(0.04, 0.08), rng.range(0.5, 1.2), rng.range(0.25, 0.35) * h),
        };
        let crown_v = 0.5 * (h - clear);
        let centre_y = -(g + clear + crown_v);
        let mat = *rng.pick(&self.mats.broadleaf);
        let bark = self.mats.bark;
        let foot = self.trunk_foot(x, z, r);
        let mut parts = vec![
            (cyl(x, z, r, -(g + clear + 0.3 * crown_v), foot), bark),
            (cyl(x, z, 0.6 * r, -(g + clear + 1.2 * crown_v), foot), bark),
        ];
        let rng = &mut self.rng;
        let (limbs, branches, clumps) = if self.simple {
            (0, 0, 1)
        } else if habit == Habit::Young {
            (0, 1, rng.below(2) + 2)
        } else {
            (rng.below(2) + 2, rng.below(3) + 2, rng.below(3) + 4)
        };
        for _ in 0..limbs {
            let a = rng.range(0.0, TAU);
            let off = 0.7 * r;
            let (lx, lz) = (x + off * a.sin(), z + off * a.cos());
            let top = -(g + clear + crown_v * rng.range(0.8, 1.3));
            parts.push((cyl(lx, lz, rng.range(0.35, 0.5) * r, top, -(g + clear - 0.4)), bark));
        }
        for _ in 0..branches {
            let y = -(g + clear + rng.range(-0.1, 0.5) * crown_v);
            let len = rng.range(0.45, 0.75) * crown_r;
            parts.push((branch(x, z, y, rng.range(0.0, TAU), len, (0.25 * r).max(0.03)), self.mats.twig));
        }
        let centre = DVec3::new(x, centre_y, z);
        parts.push((ell(centre, DVec3::new(0.72 * crown_r, 0.78 * crown_v, 0.72 * crown_r)), mat));
        let n = clumps;
        let phase = rng.range(0.0, TAU);
        for k in 0..n {
            let a = phase + TAU * k as f64 / n as f64 + rng.range(-0.3, 0.3);
            let up = rng.range(-0.55, 0.75);
            let rr = rng.range(0.42, 0.6) * crown_r;
            let rv = (rng.range(0.4, 0.6) * crown_v).max(0.5 * rr);
            let d = (crown_r - rr).max(0.2 * crown_r) * (1.0 - 0.5 * up.abs());
            let mut c = centre + DVec3::new(d * a.sin(), -up * (crown_v - rv).max(0.0), d * a.cos());
            // Keep clumps above the clear trunk and under the top.
            c.y = c.y.clamp(-(g + h) + rv, -(g + clear) - rv);
            let m = if rng.chance(0.25) { *rng.pick(&self.mats.broadleaf) } else { mat };
            parts.push((ell(c, DVec3::new(rr, rv, rr * rng.range(0.85, 1.15))), m));
        }
        parts
    }

    fn spruce(&mut self, habit: Habit, x: f64, z: f64, h: f64) -> Parts {
        let g = self.h(x, z);
        let rng = &mut self.rng;
        let (base, radius) = match habit {
            Habit::Stand => (rng.range(0.2, 0.45) * h, rng.range(0.12, 0.17) * h),
            Habit::Edge | Habit::Young => (rng.range(0.02, 0.08) * h, rng.range(0.17, 0.22) * h),
            _ => (rng.range(0.05, 0.3) * h, rng.range(0.17, 0.23) * h),
        };
        let r = if habit == Habit::Young { 0.05 } else { 0.12 + 0.01 * h + rng.range(-0.02, 0.03) };
        let mat = *rng.pick(&self.mats.conifer);
        let foot = self.trunk_foot(x, z, r);
        let mut parts = vec![(cyl(x, z, r, -(g + 0.92 * h), foot), self.mats.conifer_bark)];
        let rng = &mut self.rng;
        let n = if self.simple { 3 } else { (((h - base) / 2.4).round() as usize).clamp(5, 9) };
        let span = h - base;
        let step = span / n as f64;
        for i in 0..n {
            let f = i as f64 / (n - 1) as f64;
            let rr = radius * (1.0 - f).powf(0.85) + 0.35;
            let rv = (step * 0.85).max(0.55 * rr.min(2.0));
            let cy = base + step * (i as f64 + 0.5);
            let c = DVec3::new(x + rng.range(-0.1, 0.1), -(g + cy.min(h - rv)), z + rng.range(-0.1, 0.1));
            parts.push((ell(c, DVec3::new(rr, rv, rr)), mat));
        }
        if habit == Habit::Stand && base > 2.5 && !self.simple {
            // Dead lower branches below the green crown.
            for _ in 0..rng.below(5) + 2 {
                let y = -(g + rng.range(1.8, base));
                parts.push((branch(x, z, y, rng.range(0.0, TAU), rng.range(0.5, 1.4), 0.03), self.mats.twig));
            }
        }
        parts
    }

    fn pine(&mut self, x: f64, z: f64, h: f64) -> Parts {
        let g = self.h(x, z);
        let rng = &mut self.rng;
        let r = 0.13 + 0.01 * h + rng.range(-0.02, 0.03);
        let clear = rng.range(0.6, 0.75) * h;
        let mat = *rng.pick(&self.mats.conifer);
        let foot = self.trunk_foot(x, z, r);
        let mut parts = vec![
            (cyl(x, z, r, -(g + 0.45 * h), foot), self.mats.conifer_bark),
            (cyl(x, z, 0.75 * r, -(g + 0.92 * h), -(g + 0.4 * h)), self.mats.pine_upper),
        ];
        let rng = &mut self.rng;
        let n = if self.simple { 2 } else { rng.below(3) + 4 };
        for k in 0..n {
            let a = rng.range(0.0, TAU);
            let d = if k == 0 { 0.0 } else { rng.range(0.5, 1.8) };
            let rr = rng.range(1.0, 2.0);
            let rv = rr * rng.range(0.55, 0.75);
            let cy = rng.range(clear + rv, (h - rv).max(clear + rv));
            parts.push((ell(DVec3::new(x + d * a.sin(), -(g + cy), z + d * a.cos()), DVec3::new(rr, rv, rr)), mat));
            if d > 0.8 && !self.simple {
                parts.push((branch(x, z, -(g + cy - 0.6 * rv), a, d, 0.05), self.mats.pine_upper));
            }
        }
        parts
    }

    fn birch(&mut self, habit: Habit, x: f64, z: f64, h: f64) -> Parts {
        let g = self.h(x, z);
        let rng = &mut self.rng;
        let r = if habit == Habit::Young { rng.range(0.04, 0.07) } else { rng.range(0.1, 0.2) };
        let clear = match habit {
            Habit::Edge => rng.range(1.0, 2.5),
            Habit::Young => rng.range(0.6, 1.4),
            _ => rng.range(0.25, 0.4) * h,
        };
        let mat = *rng.pick(&self.mats.birch);
        let dark = rng.range(0.5, 1.0);
        let foot = self.trunk_foot(x, z, r);
        let mut parts = vec![
            (cyl(x, z, r + 0.01, -(g + dark), foot), self.mats.birch_foot),
            (cyl(x, z, r, -(g + 0.9 * h), -(g + dark - 0.05)), self.mats.birch_bark),
        ];
        let rng = &mut self.rng;
        let n = if self.simple { 2 } else { rng.below(3) + 3 };
        let span = h - clear;
        for k in 0..n {
            let f = (k as f64 + 0.5) / n as f64;
            let rv = rng.range(0.3, 0.45) * span;
            let rr = (rng.range(0.08, 0.14) * h).max(0.6) * (1.0 - 0.35 * f);
            let a = rng.range(0.0, TAU);
            let d = rng.range(0.4, 1.4) * (1.0 - 0.5 * f);
            let cy = (clear + f * span).clamp(clear + rv, h - rv);
            parts.push((ell(DVec3::new(x + d * a.sin(), -(g + cy), z + d * a.cos()), DVec3::new(rr, rv, rr)), mat));
        }
        for _ in 0..if self.simple { 0 } else { rng.below(3) + 1 } {
            let y = -(g + clear + rng.range(0.0, 0.3) * span);
            parts.push((branch(x, z, y, rng.range(0.0, TAU), rng.range(0.6, 1.5), 0.025), self.mats.birch_bark));
        }
        parts
    }

    /// A bush of overall radius about `size` (height about 1.3 × `size`), or a bush model.
    pub(super) fn bush(&mut self, x: f64, z: f64, size: f64) -> Parts {
        if let Some(parts) = self.model(ModelClass::Bush, x, z, 1.3 * size, 0.5 * size, None) {
            return parts;
        }
        let g = self.h(x, z);
        let (lo, _) = self.h_range(DVec2::new(x, z), size);
        let rng = &mut self.rng;
        let mat = *rng.pick(&self.mats.bush);
        let flowering = rng.chance(0.12);
        let n = if self.simple { rng.below(2) + 1 } else { rng.below(4) + 3 };
        let mut parts = Vec::with_capacity(n);
        for k in 0..n {
            let a = rng.range(0.0, TAU);
            let d = if k == 0 { 0.0 } else { rng.range(0.25, 0.55) * size };
            let rr = rng.range(0.45, 0.65) * size;
            let rv = rr * rng.range(0.65, 0.95);
            // Sink by a third so the clump sits in the ground (and below its lowest side).
            let cy = -(g + rv * 0.67) + (g - lo).max(0.0);
            let m = if flowering && k % 2 == 1 { *rng.pick(&self.mats.flowers) } else { mat };
            parts.push((ell(DVec3::new(x + d * a.sin(), cy, z + d * a.cos()), DVec3::new(rr, rv, rr)), m));
        }
        parts
    }

    /// A fern or low ground plant (0.3–0.8 m).
    pub(super) fn fern(&mut self, x: f64, z: f64) -> Parts {
        let g = self.h(x, z);
        let rng = &mut self.rng;
        let mut parts = Vec::new();
        for _ in 0..rng.below(2) + 1 {
            let rr = rng.range(0.3, 0.65);
            let rv = rng.range(0.18, 0.4);
            let (dx, dz) = (rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
            parts.push((ell(DVec3::new(x + dx, -(g + 0.4 * rv), z + dz), DVec3::new(rr, rv, rr)), self.mats.fern));
        }
        parts
    }

    /// A model of `class` standing at `(x, z)`, scaled to `height`, sunk below the lowest ground
    /// within `foot` metres, turned by `yaw` (random if `None`); `None` without such models or
    /// when the draw says procedural.
    pub(super) fn model(
        &mut self,
        class: ModelClass,
        x: f64,
        z: f64,
        height: f64,
        foot: f64,
        yaw: Option<f64>,
    ) -> Option<Parts> {
        let assets = self.assets;
        let models = assets.models_of(class);
        if models.is_empty() || !self.rng.chance(self.cfg.model_share) {
            return None;
        }
        let model = *self.rng.pick(&models);
        let s = if class == ModelClass::Bench { 1.0 } else { (height / model.size.y.max(0.1)).clamp(0.3, 4.0) };
        let turn = self.rng.range(0.0, TAU);
        let yaw = yaw.unwrap_or(turn);
        let tint = *self.rng.pick(&self.mats.model);
        let (lo, _) = self.h_range(DVec2::new(x, z), foot);
        let id = self.mesh_index(&model.mesh);
        let inst = MeshInstance::new(id, &model.mesh, DVec3::splat(s), yaw, DVec3::ZERO, DVec3::new(x, -lo + 0.1, z));
        Some(vec![(Shape::Mesh(inst), tint)])
    }
}
