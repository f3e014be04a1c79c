//! Things built of boxes and ellipsoids: path slabs and steps, rocks, logs, benches, lamp
//! posts, fences, hedges, walls, flower beds, a shed, a pond, and people walking on lawns.

use super::geom::{Plan, y_range};
use super::{Builder, WALK_CLEARANCE};
use crate::synth::actor::{Actor, Motion};
use crate::synth::assets::ModelClass;
use crate::synth::material::Material;
use crate::synth::primitive::{Ellipsoid, Shape, VCylinder, YawBox};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

type Parts = Vec<(Shape, u16)>;

/// How a path is laid.
#[derive(Debug, Clone, Copy)]
pub(super) struct PathLook {
    /// Half width (m).
    pub half_width: f64,
    /// Material of level slabs.
    pub flat: u16,
    /// Largest step between consecutive slabs (m): a slab is as long as the slope allows.
    pub riser: f64,
    /// Sunk into the ground: the slab's top is at the ground's middle height under it (a
    /// trail, partly covered where the ground rises beside it), not its highest (a laid path).
    pub sunk: bool,
    /// Steps: `(material, riser, from slope)` where the ground is at least that steep.
    pub steps: Option<(u16, f64, f64)>,
}

/// Shortest and longest slab (m).
const SLAB: (f64, f64) = (0.3, 3.0);

/// A yawed box between world heights `top` and `bottom` (heights above `Y = 0`).
fn slab(c: DVec2, half: DVec2, yaw: f64, top: f64, bottom: f64) -> Shape {
    let centre = DVec3::new(c.x, -(top + bottom) * 0.5, c.y);
    Shape::Box(YawBox::new(centre, DVec3::new(half.x, 0.5 * (top - bottom), half.y), yaw))
}

/// Point and unit tangent at arc length `s` along a polyline with cumulative lengths `cum`.
fn along(line: &[DVec2], cum: &[f64], s: f64) -> (DVec2, DVec2) {
    let s = s.clamp(0.0, *cum.last().unwrap_or(&0.0));
    let i = cum.partition_point(|&c| c <= s).clamp(1, line.len() - 1);
    let (a, b) = (line[i - 1], line[i]);
    let len = (cum[i] - cum[i - 1]).max(1e-12);
    let t = ((s - cum[i - 1]) / len).clamp(0.0, 1.0);
    (a.lerp(b, t), (b - a).normalize_or(DVec2::Y))
}

fn cumulative(line: &[DVec2]) -> Vec<f64> {
    let mut cum = vec![0.0];
    for w in line.windows(2) {
        cum.push(cum.last().expect("starts with 0") + w[0].distance(w[1]));
    }
    cum
}

impl Builder<'_> {
    /// Lays slabs along the polyline and registers the path; walks are added separately.
    pub(super) fn lay_path(&mut self, line: &[DVec2], look: PathLook) {
        if line.len() < 2 {
            return;
        }
        self.register_path(line, look.half_width);
        let cum = cumulative(line);
        let total = *cum.last().expect("two points");
        let mut s = 0.0;
        while s < total - 0.05 {
            let (p, t) = along(line, &cum, s);
            let slope = self.terrain.gradient(p.x, p.y).dot(t).abs();
            let (mat, riser) = match look.steps {
                Some((m, r, from)) if slope >= from => (m, r),
                _ => (look.flat, look.riser),
            };
            let len = (riser / slope.max(1e-6)).clamp(SLAB.0, SLAB.1).min(total - s).max(0.05);
            let (q, t1) = along(line, &cum, s + len);
            let dir = (q - p).normalize_or(t);
            let turn = t.angle_to(t1).abs();
            // Overlap so the outside of a bend has no wedge-shaped gap.
            let ext = 0.03 + look.half_width * turn.min(0.5);
            let c = (p + q) * 0.5;
            let half = DVec2::new(look.half_width, 0.5 * p.distance(q) + ext);
            let yaw = dir.x.atan2(dir.y);
            let (lo, hi) = self.h_range_rect(c, half, yaw);
            let top = if look.sunk {
                // The highest ground along the middle line, so consecutive slabs meet.
                [c - dir * half.y, c, c + dir * half.y].iter().map(|p| self.h(p.x, p.y)).fold(lo, f64::max) + 0.01
            } else {
                hi + 0.015
            };
            self.commit_unchecked(&[(slab(c, half, yaw, top, lo - 0.12), mat)]);
            s += len;
        }
    }

    /// A rock of radius about `r`, half buried.
    pub(super) fn rock(&mut self, x: f64, z: f64, r: f64) -> Parts {
        let (lo, _) = self.h_range(DVec2::new(x, z), r);
        let rng = &mut self.rng;
        let rad = DVec3::new(r * rng.range(0.8, 1.2), r * rng.range(0.45, 0.8), r * rng.range(0.8, 1.2));
        let m = *rng.pick(&self.mats.rock);
        let centre = DVec3::new(x, -lo + 0.35 * rad.y, z);
        let mut parts = vec![(Shape::Ellipsoid(Ellipsoid { centre, radii: rad }), m)];
        if r > 0.5 && rng.chance(0.5) {
            let a = rng.range(0.0, TAU);
            let small = rad * rng.range(0.4, 0.6);
            let c = DVec3::new(x + 0.8 * r * a.sin(), -lo + 0.3 * small.y, z + 0.8 * r * a.cos());
            parts.push((Shape::Ellipsoid(Ellipsoid { centre: c, radii: small }), m));
        }
        parts
    }

    /// A fallen log lying along `yaw`, or a stump.
    pub(super) fn deadwood(&mut self, x: f64, z: f64) -> Parts {
        let c = DVec2::new(x, z);
        if self.rng.chance(0.4) {
            let r = self.rng.range(0.2, 0.4);
            let (lo, hi) = self.h_range(c, r);
            let top = hi + self.rng.range(0.2, 0.6);
            return vec![(Shape::Cylinder(VCylinder { x, z, radius: r, y0: -top, y1: -lo + 0.1 }), self.mats.bark)];
        }
        // A log: an ellipsoid lying east–west or north–south, resting on the ground at its
        // middle and sunk where the ground rises under it.
        let len = self.rng.range(3.0, 9.0);
        let t = self.rng.range(0.15, 0.3);
        let radii = if self.rng.chance(0.5) { DVec3::new(0.5 * len, t, t) } else { DVec3::new(t, t, 0.5 * len) };
        let g = self.h(x, z);
        let ends = [(x - radii.x, z - radii.z), (x + radii.x, z + radii.z)];
        let rise = ends.iter().map(|&(ex, ez)| self.h(ex, ez) - g).fold(0.0, f64::max);
        let centre = DVec3::new(x, -(g + 0.8 * t) + (0.5 * rise).min(0.8 * t), z);
        vec![(Shape::Ellipsoid(Ellipsoid { centre, radii }), self.mats.log)]
    }

    /// A bench at `c` whose seat faces `facing` (unit), or a bench model.
    pub(super) fn bench(&mut self, c: DVec2, facing: DVec2) -> Parts {
        let yaw = facing.x.atan2(facing.y);
        // Models face their +Z, turned by `yaw` towards the path.
        if let Some(parts) = self.model(ModelClass::Bench, c.x, c.y, 0.0, 0.9, Some(yaw)) {
            return parts;
        }
        let g = self.h(c.x, c.y);
        let (lo, _) = self.h_range(c, 1.0);
        let foot = lo - 0.1;
        let (wood, metal) = (self.mats.wood, self.mats.metal);
        // Local frame: +z towards the path (the sitter's front), x along the seat.
        let at = |lx: f64, lz: f64| c + DVec2::new(lz * facing.x + lx * facing.y, lz * facing.y - lx * facing.x);
        let side = DVec2::new(-facing.y, facing.x);
        let along_yaw = side.x.atan2(side.y);
        let mut parts = vec![
            (slab(at(0.0, 0.0), DVec2::new(0.22, 0.9), along_yaw, g + 0.46, g + 0.41), wood),
            (slab(at(0.0, -0.24), DVec2::new(0.03, 0.9), along_yaw, g + 0.88, g + 0.55), wood),
        ];
        for lx in [-0.75, 0.75] {
            parts.push((slab(at(lx, -0.02), DVec2::new(0.25, 0.03), along_yaw, g + 0.41, foot), metal));
        }
        parts
    }

    /// A lamp post 3.6–4.2 m tall.
    pub(super) fn lamp_post(&mut self, c: DVec2) -> Parts {
        let (lo, _) = self.h_range(c, 0.1);
        let g = self.h(c.x, c.y);
        let h = g + self.rng.range(3.6, 4.2);
        vec![
            (Shape::Cylinder(VCylinder { x: c.x, z: c.y, radius: 0.06, y0: -h, y1: -lo + 0.15 }), self.mats.metal),
            (slab(c, DVec2::splat(0.15), 0.0, h + 0.45, h), self.mats.lantern),
            (slab(c, DVec2::splat(0.2), 0.0, h + 0.5, h + 0.45), self.mats.metal),
        ]
    }

    /// Lays a run of box segments about `seg` metres long from `a` to `b`, each built by `make`
    /// from its centre, half length and yaw, and committed on its own (failures leave gaps).
    pub(super) fn run(
        &mut self,
        a: DVec2,
        b: DVec2,
        seg: f64,
        mut make: impl FnMut(&mut Self, DVec2, f64, f64) -> Parts,
    ) {
        let len = a.distance(b);
        if len < 0.5 {
            return;
        }
        let n = (len / seg).ceil().max(1.0) as usize;
        let dir = (b - a) / len;
        let yaw = dir.x.atan2(dir.y);
        let half = 0.5 * len / n as f64;
        for k in 0..n {
            let c = a + dir * ((2 * k + 1) as f64 * half);
            let parts = make(self, c, half, yaw);
            self.commit(&parts);
        }
    }

    /// One segment of a wall-like run: a box `thick` wide whose top is `height` above the
    /// ground at its middle, its foot below the lowest ground.
    pub(super) fn wall_piece(&self, c: DVec2, half_len: f64, yaw: f64, thick: f64, height: f64, mat: u16) -> Parts {
        let half = DVec2::new(0.5 * thick, half_len + 0.01);
        let (lo, _) = self.h_range_rect(c, half, yaw);
        let g = self.h(c.x, c.y);
        vec![(slab(c, half, yaw, g + height, lo - 0.15), mat)]
    }

    /// A picket fence segment with a post at its start.
    pub(super) fn fence_piece(&self, c: DVec2, half_len: f64, yaw: f64, height: f64) -> Parts {
        let mut parts = self.wall_piece(c, half_len, yaw, 0.04, height, self.mats.fence);
        let (s, co) = yaw.sin_cos();
        let post = c - DVec2::new(s, co) * half_len;
        parts.extend(self.wall_piece(post, 0.05, yaw, 0.1, height + 0.1, self.mats.wood));
        parts
    }

    /// A flower bed: a low box of soil with flower clumps, `half` its half sides along `yaw`.
    pub(super) fn flower_bed(&mut self, c: DVec2, half: DVec2, yaw: f64) -> Parts {
        let (lo, hi) = self.h_range_rect(c, half, yaw);
        let top = hi + self.rng.range(0.06, 0.15);
        let mut parts = vec![(slab(c, half, yaw, top, lo - 0.1), self.mats.soil)];
        let (s, co) = yaw.sin_cos();
        let rows = ((2.0 * half.x / 0.32).floor() as usize).max(1);
        let cols = ((2.0 * half.y / 0.32).floor() as usize).max(1);
        let flowers = &self.mats.flowers;
        let colours = [*self.rng.pick(flowers), *self.rng.pick(flowers), *self.rng.pick(&self.mats.bush)];
        for i in 0..rows {
            for j in 0..cols {
                let lx = -half.x + (i as f64 + 0.5) * 2.0 * half.x / rows as f64 + self.rng.range(-0.08, 0.08);
                let lz = -half.y + (j as f64 + 0.5) * 2.0 * half.y / cols as f64 + self.rng.range(-0.08, 0.08);
                let p = c + DVec2::new(co * lx + s * lz, -s * lx + co * lz);
                let r = self.rng.range(0.1, 0.18);
                let rv = r * self.rng.range(0.6, 1.1);
                // Drifts of one colour along the bed, with green between.
                let m = colours[((j * 3 / cols.max(1)) + i) % 3];
                let centre = DVec3::new(p.x, -(top + 0.6 * rv), p.y);
                parts.push((Shape::Ellipsoid(Ellipsoid { centre, radii: DVec3::new(r, rv, r) }), m));
            }
        }
        parts
    }

    /// A clipped ball or cone of hedge of radius `r` at `p`.
    pub(super) fn topiary(&mut self, p: DVec2, r: f64) -> Parts {
        let (lo, _) = self.h_range(p, r);
        let g = self.h(p.x, p.y);
        let hedge = self.mats.hedge;
        if self.rng.chance(0.5) {
            let centre = DVec3::new(p.x, -(g + 0.9 * r), p.y);
            return vec![(Shape::Ellipsoid(Ellipsoid { centre, radii: DVec3::splat(r) }), hedge)];
        }
        // A cone of three shrinking tiers on the ground.
        let mut parts = vec![(slab(p, DVec2::splat(0.05), 0.0, g + 0.1, lo - 0.1), self.mats.soil)];
        for k in 0..3 {
            let f = 1.0 - 0.3 * f64::from(k);
            let c = DVec3::new(p.x, -(g + r * (0.8 + 1.1 * f64::from(k))), p.y);
            parts.push((Shape::Ellipsoid(Ellipsoid { centre: c, radii: DVec3::new(r * f, 0.75 * r, r * f) }), hedge));
        }
        parts
    }

    /// A pergola from `a` to `b` over a path: posts `half_width` to either side every 2 m, beams
    /// along both rows and across, their undersides 2.55 m over the highest ground.
    pub(super) fn pergola(&mut self, a: DVec2, b: DVec2, half_width: f64) -> Parts {
        let len = a.distance(b);
        let dir = (b - a) / len;
        let side = DVec2::new(-dir.y, dir.x);
        let yaw = dir.x.atan2(dir.y);
        let mid = (a + b) * 0.5;
        let (lo, hi) = self.h_range_rect(mid, DVec2::new(half_width + 0.2, 0.5 * len + 0.2), yaw);
        let under = hi + 2.55;
        let wood = self.mats.wood;
        let mut out = Vec::new();
        let n = (len / 2.0).ceil() as usize;
        for k in 0..=n {
            let c = a + dir * (len * k as f64 / n as f64);
            for sgn in [-1.0, 1.0] {
                let p = c + side * (sgn * half_width);
                out.push((slab(p, DVec2::splat(0.06), yaw, under + 0.12, lo - 0.1), wood));
            }
        }
        for sgn in [-1.0, 1.0] {
            let c = mid + side * (sgn * half_width);
            out.push((slab(c, DVec2::new(0.05, 0.5 * len + 0.3), yaw, under + 0.12, under), wood));
        }
        let m = (len / 0.6).floor() as usize;
        for k in 0..=m {
            let c = a + dir * (len * k as f64 / m.max(1) as f64);
            out.push((slab(c, DVec2::new(half_width + 0.3, 0.03), yaw, under + 0.24, under + 0.12), wood));
        }
        out
    }

    /// A vegetable bed: rows of green clumps on a low box of soil.
    pub(super) fn vegetable_bed(&mut self, c: DVec2, half: DVec2, yaw: f64) -> Parts {
        let (lo, hi) = self.h_range_rect(c, half, yaw);
        let top = hi + 0.12;
        let mut parts = vec![(slab(c, half, yaw, top, lo - 0.1), self.mats.soil)];
        let (s, co) = yaw.sin_cos();
        let green = *self.rng.pick(&self.mats.bush);
        let n = (2.0 * half.y / 0.4).floor() as usize;
        for j in 0..n {
            let lz = -half.y + (j as f64 + 0.5) * 2.0 * half.y / n as f64;
            for lx in [-0.5 * half.x, 0.5 * half.x] {
                let p = c + DVec2::new(co * lx + s * lz, -s * lx + co * lz);
                let r = self.rng.range(0.12, 0.2);
                let centre = DVec3::new(p.x, -(top + 0.5 * r), p.y);
                parts.push((Shape::Ellipsoid(Ellipsoid { centre, radii: DVec3::new(r, 0.8 * r, r) }), green));
            }
        }
        parts
    }

    /// A garden shed `w` × `d` (m) at `c` with its door facing `yaw`.
    pub(super) fn shed(&mut self, c: DVec2, yaw: f64, w: f64, d: f64) -> Parts {
        let half = DVec2::new(0.5 * w, 0.5 * d);
        let (lo, hi) = self.h_range_rect(c, half, yaw);
        let wall_top = hi + self.rng.range(2.0, 2.3);
        let (s, co) = yaw.sin_cos();
        let front = c + DVec2::new(s, co) * (0.5 * d + 0.02);
        let mut parts = vec![
            (slab(c, half, yaw, wall_top, lo - 0.1), self.mats.shed),
            (slab(c, half + DVec2::splat(0.25), yaw, wall_top + 0.12, wall_top), self.mats.roof),
            (slab(c, half + DVec2::splat(0.28), yaw, wall_top + 0.02, wall_top - 0.12), self.mats.door),
            (slab(front, DVec2::new(0.45, 0.03), yaw, hi + 1.9, hi), self.mats.door),
        ];
        // A window on one side wall.
        let side = c + DVec2::new(co, -s) * (0.5 * w + 0.02);
        parts.push((slab(side, DVec2::new(0.03, 0.4), yaw, hi + 1.6, hi + 1.0), self.mats.glass));
        parts
    }

    /// The water of a pond over the hollow at `c` with its surface `level` m above `Y = 0`;
    /// returns the water's radius, or `None` if the hollow holds no water there.
    pub(super) fn pond(&mut self, c: DVec2, level: f64) -> Option<f64> {
        if self.h(c.x, c.y) >= level - 0.2 {
            return None;
        }
        // The shore: per direction, where the ground climbs above the level.
        let mut shore: f64 = 0.0;
        for k in 0..48 {
            let a = TAU * f64::from(k) / 48.0;
            let dir = DVec2::new(a.cos(), a.sin());
            let mut r = 0.0;
            while self.h(c.x + r * dir.x, c.y + r * dir.y) < level + 0.05 {
                r += 0.1;
                if r > 40.0 {
                    return None;
                }
            }
            shore = shore.max(r);
        }
        // The disc reaches a little past the farthest shore, under the bank everywhere.
        let radius = shore + 0.4;
        let buried = (0..96).all(|k| {
            let a = TAU * f64::from(k) / 96.0;
            self.h(c.x + radius * a.cos(), c.y + radius * a.sin()) > level + 0.04
        });
        if !buried {
            return None;
        }
        let radii = DVec3::new(radius, 0.03, radius);
        let water = Shape::Ellipsoid(Ellipsoid { centre: DVec3::new(c.x, -level, c.y), radii });
        if !self.commit(&[(water, self.mats.water)]) {
            return None;
        }
        Some(shore)
    }

    /// People walking to and fro on open ground away from the walks (a few attempts each).
    pub(super) fn walkers(&mut self, n: usize) {
        let mut placed = 0;
        for _ in 0..n * 30 {
            if placed >= n {
                break;
            }
            let r = self.inner;
            let a = DVec2::new(self.rng.range(r[0], r[2]), self.rng.range(r[1], r[3]));
            let heading = self.rng.range(0.0, TAU);
            let len = self.rng.range(8.0, 20.0);
            let b = a + DVec2::new(heading.sin(), heading.cos()) * len;
            if !self.inside(a, 2.0) || !self.inside(b, 2.0) {
                continue;
            }
            // Nearly level (the person's feet are sunk by the height range), away from walks and
            // paths, and clear of everything taller than grass.
            let samples: Vec<DVec2> = (0..=len.ceil() as usize).map(|k| a.lerp(b, k as f64 / len.ceil())).collect();
            let heights: Vec<f64> = samples.iter().map(|p| self.h(p.x, p.y)).collect();
            let (lo, hi) = heights.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| (l.min(v), h.max(v)));
            if hi - lo > 0.12 || samples.iter().any(|&p| self.path_gap(p, 3.0) < 2.5) {
                continue;
            }
            let mut walks_near = false;
            for &p in &samples {
                self.walk_index.near(p, p, 3.0, |s| {
                    walks_near |= super::geom::point_segment(p, s.a, s.b) < 2.0 + WALK_CLEARANCE;
                });
            }
            if walks_near || !self.segment_free(a, b, -hi - 2.0, 0.6) {
                continue;
            }
            self.next_object += 1;
            let shirt = *self.rng.pick(&self.palette.clothes);
            let trousers = *self.rng.pick(&self.palette.clothes);
            let m = self.material(Material::Person { shirt, trousers: super::scale3(trousers, 0.6) });
            let motion = Motion::Walk { a, b, speed: self.rng.range(0.9, 1.5), phase: self.rng.unit() };
            let mut actor = Actor::person(m, self.mats.skin, motion, self.next_object);
            let base = lo - 0.02;
            for (shape, _) in &mut actor.parts {
                match shape {
                    Shape::Cylinder(c) => {
                        c.y0 -= base;
                        c.y1 -= base;
                    }
                    Shape::Ellipsoid(e) => e.centre.y -= base,
                    Shape::Box(bx) => bx.centre.y -= base,
                    Shape::Mesh(_) => {}
                }
            }
            self.movers.push(actor);
            placed += 1;
        }
    }

    /// True when no static primitive reaching above world `Y` = `top` comes within `gap` of
    /// the segment `a`–`b`.
    fn segment_free(&self, a: DVec2, b: DVec2, top: f64, gap: f64) -> bool {
        let (lo, hi) = (a.min(b) - DVec2::splat(gap + 10.0), a.max(b) + DVec2::splat(gap + 10.0));
        self.statics.iter().all(|p| {
            let plan = Plan::of(&p.shape);
            let (plo, phi) = plan.bounds();
            if phi.x < lo.x || plo.x > hi.x || phi.y < lo.y || plo.y > hi.y {
                return true;
            }
            let (ptop, pbottom) = y_range(&p.shape);
            // Between the ankles (grass-high things are walked over) and above the head.
            let c = plan_centre(&plan);
            let reaches = ptop < -(self.h(c.x, c.y) + 0.15) && pbottom > top;
            !reaches || plan.distance_to_segment(a, b) >= gap
        })
    }
}

fn plan_centre(plan: &Plan) -> DVec2 {
    let (lo, hi) = plan.bounds();
    (lo + hi) * 0.5
}
