//! The three layouts: terrain, paths and walks first, then everything else placed around them.

use super::plants::{Habit, Species};
use super::props::PathLook;
use super::{Builder, LOD_DISTANCE as LOD, NatureConfig, NatureStyle, within};
use crate::rng::Rng;
use crate::synth::assets::Assets;
use crate::synth::light::Lighting;
use crate::synth::terrain::{Hill, Terrain, Wave};
use crate::synth::world::World;
use glam::DVec2;
use std::f64::consts::{PI, TAU};

/// Largest gradient bound of a terrain per style (park, forest, garden): under
/// [`super::MAX_WALK_SLOPE`], so every walk is walkable, and small because the tracer's march
/// along a ray at a small angle α to the ground takes about `ln(gap/ε)·L/tan α` steps: at
/// L = 0.12 a ray from 1.5 m meeting the ground 50 m away takes 64 steps, at L = 0.22 it takes
/// 111, and each step evaluates every hill and wave (so worlds have two or three of them).
pub(super) const MAX_LIPSCHITZ: [f64; 3] = [0.12, 0.14, 0.15];
/// Range of ambient occlusion (m): a bush's or a bench's size, so the ground darkens under
/// bushes and beside trunks, while a tree 3 m away does not darken the path.
const AO_RADIUS: f64 = 1.2;

pub(super) type Mix = [(Species, f64); 4];

pub(super) const PARK_MIX: Mix =
    [(Species::Broadleaf, 0.65), (Species::Spruce, 0.15), (Species::Birch, 0.2), (Species::Pine, 0.0)];
const FOREST_MIXES: [Mix; 4] = [
    [(Species::Spruce, 0.7), (Species::Pine, 0.1), (Species::Birch, 0.1), (Species::Broadleaf, 0.1)],
    [(Species::Broadleaf, 0.45), (Species::Spruce, 0.3), (Species::Birch, 0.15), (Species::Pine, 0.1)],
    [(Species::Pine, 0.6), (Species::Spruce, 0.15), (Species::Birch, 0.15), (Species::Broadleaf, 0.1)],
    [(Species::Broadleaf, 0.8), (Species::Spruce, 0.1), (Species::Birch, 0.1), (Species::Pine, 0.0)],
];
pub(super) const EDGE_MIX: Mix =
    [(Species::Broadleaf, 0.45), (Species::Spruce, 0.4), (Species::Birch, 0.15), (Species::Pine, 0.0)];

pub(super) fn pick_species(rng: &mut Rng, mix: &Mix) -> Species {
    let total: f64 = mix.iter().map(|m| m.1).sum();
    let mut u = rng.range(0.0, total);
    for &(s, w) in mix {
        u -= w;
        if u < 0.0 {
            return s;
        }
    }
    mix[0].0
}

pub(super) fn build(cfg: &NatureConfig, seed: u64, assets: &Assets, style: NatureStyle) -> World {
    let mut rng = Rng::derive(seed, 3);
    let side = rng.range(cfg.size.0.min(cfg.size.1), cfg.size.0.max(cfg.size.1));
    // A garden needs less room around it: most of its walks then lie inside the hedges.
    let side = if style == NatureStyle::Garden { 0.7 * side } else { side }.max(60.0);
    let mut b = Builder::new(cfg, assets, style, seed, side);
    match style {
        NatureStyle::Park => park(&mut b),
        NatureStyle::Forest => forest(&mut b),
        NatureStyle::Garden => super::garden::garden(&mut b),
    }
    let mut light = Lighting::random(&mut Rng::derive(seed, 5));
    light.ao_radius = AO_RADIUS;
    b.finish(light)
}

/// A terrain from its parts, with the hills and waves scaled down together until the gradient
/// bound is at most `limit` (`fixed` hills are kept as they are).
pub(super) fn terrain(limit: f64, fixed: Vec<Hill>, hills: Vec<Hill>, waves: Vec<Wave>, material: u16) -> Terrain {
    let bound = |h: &[Hill]| h.iter().map(|h| h.height.abs() / (h.sigma * std::f64::consts::E.sqrt())).sum::<f64>();
    let fixed_l = bound(&fixed);
    let free_l = bound(&hills) + waves.iter().map(|w| w.amplitude.abs() * w.k.length()).sum::<f64>();
    let s = if free_l > 0.0 { ((limit - fixed_l).max(0.0) / free_l).min(1.0) } else { 1.0 };
    let mut all = fixed;
    all.extend(hills.into_iter().map(|h| Hill { height: h.height * s, ..h }));
    let waves = waves.into_iter().map(|w| Wave { amplitude: w.amplitude * s, ..w }).collect();
    Terrain::new(DVec2::ZERO, all, waves, material)
}

fn random_waves(rng: &mut Rng, n: usize, amplitude: (f64, f64), wavelength: (f64, f64)) -> Vec<Wave> {
    (0..n)
        .map(|_| {
            let a = rng.range(0.0, TAU);
            let k = TAU / rng.range(wavelength.0, wavelength.1);
            let amplitude = rng.range(amplitude.0, amplitude.1);
            Wave { amplitude, k: DVec2::new(a.cos(), a.sin()) * k, phase: rng.range(0.0, TAU) }
        })
        .collect()
}

fn random_hills(rng: &mut Rng, n: usize, extent: [f64; 4], height: (f64, f64), sigma: (f64, f64)) -> Vec<Hill> {
    (0..n)
        .map(|_| Hill {
            centre: DVec2::new(rng.range(extent[0], extent[2]), rng.range(extent[1], extent[3])),
            height: rng.range(height.0, height.1) * if rng.chance(0.3) { -1.0 } else { 1.0 },
            sigma: rng.range(sigma.0, sigma.1),
        })
        .collect()
}

/// A meandering line from `start` towards `goal` in 1 m steps: the heading aims at the goal
/// plus a sum of three sinusoids of arc length (at most 0.9 rad together, so it always gets
/// nearer); stops at the goal, after `max_len`, or where `keep` fails.
fn meander(
    rng: &mut Rng,
    start: DVec2,
    goal: DVec2,
    swing: f64,
    max_len: f64,
    keep: impl Fn(DVec2) -> bool,
) -> Vec<DVec2> {
    let waves: Vec<(f64, f64, f64)> = (0..3)
        .map(|i| (swing * [0.5, 0.3, 0.2][i], rng.range(25.0, 90.0) / (i as f64 + 1.0), rng.range(0.0, TAU)))
        .collect();
    let mut pts = vec![start];
    let mut p = start;
    let mut s = 0.0;
    while s < max_len {
        let to = goal - p;
        if to.length() < 1.5 {
            pts.push(goal);
            break;
        }
        let off: f64 = waves.iter().map(|&(a, l, ph)| a * (TAU * s / l + ph).sin()).sum();
        let heading = to.x.atan2(to.y) + off.clamp(-0.9, 0.9);
        p += DVec2::new(heading.sin(), heading.cos());
        if !keep(p) {
            break;
        }
        pts.push(p);
        s += 1.0;
    }
    pts
}

/// Offsets a polyline sideways by `d` (positive to the right of its direction).
fn offset(line: &[DVec2], d: f64) -> Vec<DVec2> {
    (0..line.len())
        .map(|i| {
            let (a, b) = (line[i.saturating_sub(1)], line[(i + 1).min(line.len() - 1)]);
            let t = (b - a).normalize_or(DVec2::Y);
            line[i] + DVec2::new(t.y, -t.x) * d
        })
        .collect()
}

impl Builder<'_> {
    /// Plants a tree if its disc of radius `room` is free; returns whether it stands.
    pub(super) fn plant(&mut self, species: Species, habit: Habit, p: DVec2, room: f64) -> bool {
        if !self.in_world(p, 1.0) || !self.discs.free(p, room) || self.path_gap(p, 4.0) < 0.6 {
            return false;
        }
        self.simple = self.walk_gap(p, LOD) >= LOD;
        let parts = self.tree(species, habit, p.x, p.y);
        self.simple = false;
        let r = Builder::trunk_radius(&parts);
        if !self.commit(&parts) {
            return false;
        }
        self.discs.insert(p, room.max(r));
        true
    }

    pub(super) fn plant_bush(&mut self, p: DVec2, size: f64) -> bool {
        if !self.in_world(p, 1.0) || !self.discs.free(p, 0.5 * size) || self.path_gap(p, 4.0) < 0.3 {
            return false;
        }
        self.simple = self.walk_gap(p, LOD) >= LOD;
        let parts = self.bush(p.x, p.y, size);
        self.simple = false;
        if !self.commit(&parts) {
            return false;
        }
        self.discs.insert(p, 0.5 * size);
        true
    }

    pub(super) fn random_point(&mut self) -> DVec2 {
        let e = self.extent;
        DVec2::new(self.rng.range(e[0], e[2]), self.rng.range(e[1], e[3]))
    }

    /// The woodland belt: dense edge trees and bushes along the world's border, reaching
    /// `inside` metres into the walkable area.
    pub(super) fn belt(&mut self, mix: &Mix, inside: f64) {
        self.rng = Rng::derive(self.seed, 20);
        let e = self.extent;
        let w = self.inner[0] - e[0] + inside;
        let area = 2.0 * w * (e[2] - e[0] + e[3] - e[1]);
        let density = self.cfg.tree_density.max(0.05);
        for _ in 0..(area / 16.0 * 3.0 * density) as usize {
            let p = self.random_point();
            if self.inside(p, inside) {
                continue;
            }
            let s = pick_species(&mut self.rng, mix);
            let room = self.rng.range(1.6, 2.3) / density.sqrt();
            self.plant(s, Habit::Edge, p, room);
        }
        for _ in 0..(area / 9.0) as usize {
            let p = self.random_point();
            if self.inside(p, inside) {
                continue;
            }
            let size = self.rng.range(0.8, 1.8);
            self.plant_bush(p, size);
        }
    }

    /// Lays a path and adds its walk.
    pub(super) fn path(&mut self, line: &[DVec2], look: PathLook) {
        self.lay_path(line, look);
        self.add_walk(line);
    }
}

fn park(b: &mut Builder) {
    let mut rng = Rng::derive(b.seed, 10);
    let r = b.inner;
    let (w, d) = (r[2] - r[0], r[3] - r[1]);
    let centre = DVec2::new(r[0] + 0.5 * w + rng.range(-0.05, 0.05) * w, r[1] + 0.5 * d + rng.range(-0.05, 0.05) * d);
    let (rx, rz) = (0.5 * w * rng.range(0.45, 0.62), 0.5 * d * rng.range(0.45, 0.62));
    let (a2, p2, a3, p3) = (rng.range(0.0, 0.12), rng.range(0.0, TAU), rng.range(0.0, 0.08), rng.range(0.0, TAU));
    let n = (PI * (rx + rz)).ceil() as usize;
    let mut ring: Vec<DVec2> = (0..n)
        .map(|k| {
            let t = TAU * k as f64 / n as f64;
            let f = 1.0 + a2 * (2.0 * t + p2).cos() + a3 * (3.0 * t + p3).cos();
            centre + DVec2::new(rx * f * t.cos(), rz * f * t.sin())
        })
        .collect();
    ring.push(ring[0]);
    let inner = b.inner;
    let inside = |p: DVec2, m: f64| within(inner, p, m);
    let mut spurs = Vec::new();
    let first = rng.range(0.0, TAU);
    for k in 0..rng.below(3) + 1 {
        let t = first + TAU * k as f64 / 3.0 + rng.range(-0.4, 0.4);
        let i = ((t.rem_euclid(TAU) / TAU) * n as f64) as usize % n;
        let start = ring[i];
        let out = (start - centre).normalize();
        // Where the outward ray leaves the walkable area, 1.5 m inside it.
        let mut goal = start;
        while inside(goal + out, 1.5) {
            goal += out;
        }
        if goal.distance(start) < 10.0 {
            continue;
        }
        spurs.push(meander(&mut rng, start, goal, 0.5, 200.0, |p| inside(p, 1.0)));
    }
    let near_paths = |p: DVec2, gap: f64| ring.iter().chain(spurs.iter().flatten()).any(|q| q.distance(p) < gap);
    // A pond inside the loop or beside it, clear of the paths by its radius and 8 m. The water
    // stands 35 % of the hollow's depth below the ground around it, which puts the shore at
    // 1.45 σ from the centre; σ keeps the bank's slope under 0.07.
    let mut pond = None;
    if rng.chance(0.65) {
        let depth = rng.range(0.8, 1.2);
        let sigma = (rng.range(5.0, 9.0) / 1.45).max(depth / (0.07 * std::f64::consts::E.sqrt()));
        let radius = 1.45 * sigma;
        for _ in 0..20 {
            let c = if rng.chance(0.5) {
                centre + DVec2::new(rng.range(-0.4, 0.4) * rx, rng.range(-0.4, 0.4) * rz)
            } else {
                DVec2::new(rng.range(inner[0], inner[2]), rng.range(inner[1], inner[3]))
            };
            if inside(c, radius + 8.0) && !near_paths(c, radius + 8.0) {
                pond = Some((c, depth, sigma));
                break;
            }
        }
    }
    let hills = random_hills(&mut rng, 1, b.extent, (1.0, 3.0), (20.0, 40.0));
    let waves = random_waves(&mut rng, 1, (0.2, 0.4), (40.0, 90.0));
    let mut fixed = Vec::new();
    let mut pond_level = None;
    if let Some((c, depth, sigma)) = pond {
        fixed.push(Hill { centre: c, height: -depth, sigma });
        pond_level = Some((c, depth));
    }
    b.terrain = terrain(MAX_LIPSCHITZ[0], fixed, hills, waves, b.terrain.material);
    // The hollow's bottom is `depth` under the ground around it.
    let pond_level = pond_level.map(|(c, depth)| (c, b.h(c.x, c.y) + 0.65 * depth));
    let gravel = b.mats.gravel;
    let loop_w = rng.range(1.0, 1.5);
    b.path(&ring, PathLook { half_width: loop_w, flat: gravel, riser: 0.03, steps: None, sunk: false });
    let spur_w = rng.range(0.8, 1.2);
    for s in &spurs {
        b.path(s, PathLook { half_width: spur_w, flat: gravel, riser: 0.03, steps: None, sunk: false });
    }
    b.rng = Rng::derive(b.seed, 11);
    if let Some((c, level)) = pond_level {
        // The water and the stones on its bank, sometimes a fence along part of it.
        if let Some(shore) = b.pond(c, level) {
            b.discs.insert(c, shore + 1.0);
            for _ in 0..b.rng.below(10) + 5 {
                let a = b.rng.range(0.0, TAU);
                let rr = shore + b.rng.range(-0.2, 0.8);
                let size = b.rng.range(0.25, 0.7);
                let parts = b.rock(c.x + rr * a.cos(), c.y + rr * a.sin(), size);
                b.commit(&parts);
            }
            if b.rng.chance(0.4) {
                let (a0, span) = (b.rng.range(0.0, TAU), b.rng.range(1.5, 3.0));
                let fr = shore + 2.0;
                let steps = (span * fr / 2.4).ceil() as usize;
                for k in 0..steps {
                    let (t0, t1) = (a0 + span * k as f64 / steps as f64, a0 + span * (k + 1) as f64 / steps as f64);
                    let (p0, p1) = (c + DVec2::new(t0.cos(), t0.sin()) * fr, c + DVec2::new(t1.cos(), t1.sin()) * fr);
                    b.run(p0, p1, 2.5, |b, m, half, yaw| b.fence_piece(m, half, yaw, 1.0));
                }
            }
        }
    }
    // Benches and lamp posts along the loop.
    let mut s = b.rng.range(5.0, 20.0);
    let side = if b.rng.chance(0.5) { 1.0 } else { -1.0 };
    while (s as usize) < ring.len() - 1 {
        let i = s as usize;
        let t = (ring[i + 1] - ring[i]).normalize();
        let normal = DVec2::new(t.y, -t.x) * side;
        let c = ring[i] + normal * (loop_w + 0.9);
        if b.discs.free(c, 1.0) {
            let parts = b.bench(c, -normal);
            if b.commit(&parts) {
                b.discs.insert(c, 1.0);
            }
        }
        s += b.rng.range(25.0, 45.0);
    }
    if b.rng.chance(0.6) {
        let mut s = b.rng.range(0.0, 15.0);
        while (s as usize) < ring.len() - 1 {
            let i = s as usize;
            let t = (ring[i + 1] - ring[i]).normalize();
            let c = ring[i] - DVec2::new(t.y, -t.x) * side * (loop_w + 0.6);
            let parts = b.lamp_post(c);
            if b.commit(&parts) {
                b.discs.insert(c, 0.3);
            }
            s += 30.0;
        }
    }
    if b.rng.chance(0.45) {
        // A hedge along a stretch of the loop, outside it.
        let start = b.rng.below(ring.len() - 1);
        let len = b.rng.range(20.0, 45.0) as usize;
        let stretch: Vec<DVec2> = (start..start + len).map(|i| ring[i % (ring.len() - 1)]).collect();
        let off = offset(&stretch, -side * (loop_w + 1.6));
        let (height, thick) = (b.rng.range(1.1, 1.8), b.rng.range(0.7, 0.9));
        for pair in off.chunks(3).collect::<Vec<_>>().windows(2) {
            let (p0, p1) = (pair[0][0], pair[1][0]);
            let hedge = b.mats.hedge;
            b.run(p0, p1, 3.0, |b, m, half, yaw| b.wall_piece(m, half, yaw, thick, height, hedge));
        }
    }
    if b.rng.chance(0.5) {
        for _ in 0..b.rng.below(3) + 1 {
            let i = b.rng.below(ring.len() - 1);
            let t = (ring[i + 1] - ring[i]).normalize();
            let normal = DVec2::new(t.y, -t.x) * if b.rng.chance(0.5) { 1.0 } else { -1.0 };
            let half = DVec2::new(b.rng.range(0.8, 1.5), b.rng.range(2.0, 4.0));
            let c = ring[i] + normal * (loop_w + 0.5 + half.x);
            let parts = b.flower_bed(c, half, t.x.atan2(t.y));
            if b.commit(&parts) {
                b.discs.insert(c, half.x);
            }
        }
    }
    // Mature trees alone or in groups, and groups of bushes.
    b.rng = Rng::derive(b.seed, 12);
    let density = b.cfg.tree_density.max(0.05);
    let area = w * d;
    let solitary = (area / b.rng.range(180.0, 320.0) * density) as usize;
    for _ in 0..solitary * 3 {
        let p = b.random_point();
        if !b.inside(p, 0.0) {
            continue;
        }
        let s = pick_species(&mut b.rng, &PARK_MIX);
        let room = b.rng.range(4.0, 7.0);
        if b.plant(s, Habit::Open, p, room) && b.rng.chance(0.3) {
            for _ in 0..b.rng.below(4) + 1 {
                let a = b.rng.range(0.0, TAU);
                let q = p + DVec2::new(a.cos(), a.sin()) * b.rng.range(5.0, 9.0);
                let s = pick_species(&mut b.rng, &PARK_MIX);
                b.plant(s, Habit::Open, q, 2.5);
            }
        }
    }
    for _ in 0..(area / 900.0) as usize {
        let p = b.random_point();
        if !b.inside(p, 0.0) {
            continue;
        }
        for _ in 0..b.rng.below(4) + 2 {
            let q = p + DVec2::new(b.rng.range(-2.5, 2.5), b.rng.range(-2.5, 2.5));
            let size = b.rng.range(0.6, 1.4);
            b.plant_bush(q, size);
        }
    }
    b.belt(&EDGE_MIX, 3.0);
    b.rng = Rng::derive(b.seed, 13);
    let walkers = b.cfg.walkers;
    b.walkers(walkers);
}

fn forest(b: &mut Builder) {
    let mut rng = Rng::derive(b.seed, 10);
    let mix = FOREST_MIXES[rng.below(FOREST_MIXES.len())];
    let hills = random_hills(&mut rng, 1, b.extent, (3.0, 7.0), (25.0, 50.0));
    let waves = random_waves(&mut rng, 1, (0.4, 1.0), (35.0, 80.0));
    b.terrain = terrain(MAX_LIPSCHITZ[1], Vec::new(), hills, waves, b.terrain.material);
    let r = b.inner;
    let inner = b.inner;
    let inside = move |p: DVec2, m: f64| within(inner, p, m);
    // From one side to the opposite one, 20 m or more from the corners.
    let along = |rng: &mut Rng, lo: f64, hi: f64| rng.range(lo + 20.0, (hi - 20.0).max(lo + 21.0));
    let (start, goal) = if rng.chance(0.5) {
        (DVec2::new(r[0] + 1.5, along(&mut rng, r[1], r[3])), DVec2::new(r[2] - 1.5, along(&mut rng, r[1], r[3])))
    } else {
        (DVec2::new(along(&mut rng, r[0], r[2]), r[1] + 1.5), DVec2::new(along(&mut rng, r[0], r[2]), r[3] - 1.5))
    };
    let (start, goal) = if rng.chance(0.5) { (goal, start) } else { (start, goal) };
    let main = meander(&mut rng, start, goal, 0.9, 3.0 * start.distance(goal), |p| inside(p, 1.0));
    let mut trails = vec![main];
    if rng.chance(0.5) && trails[0].len() > 40 {
        let m = &trails[0];
        let from = m[m.len() / 3 + rng.below(m.len() / 3)];
        let corners = [DVec2::new(r[0], r[1]), DVec2::new(r[2], r[1]), DVec2::new(r[0], r[3]), DVec2::new(r[2], r[3])];
        let to = *rng.pick(&corners);
        let goal = to + (DVec2::new(0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3])) - to).normalize() * 20.0;
        let branch = meander(&mut rng, from, goal, 0.8, 200.0, |p| inside(p, 1.0));
        trails.push(branch);
    }
    let half_width = rng.range(0.5, 0.8);
    let earth = b.mats.earth;
    for t in &trails {
        b.path(t, PathLook { half_width, flat: earth, riser: 0.04, steps: None, sunk: true });
    }
    b.rng = Rng::derive(b.seed, 12);
    let density = b.cfg.tree_density.max(0.05);
    let e = b.extent;
    let area = (e[2] - e[0]) * (e[3] - e[1]);
    // Mature trees 4.5–6.5 m apart (240–490 a hectare), then an understory of young trees.
    let spacing = b.rng.range(4.5, 6.5) / density.sqrt();
    for _ in 0..(area / (spacing * spacing) * 2.5) as usize {
        let p = b.random_point();
        let edge = !b.inside(p, 0.0);
        let s = pick_species(&mut b.rng, &mix);
        let room = 0.5 * spacing * b.rng.range(0.8, 1.2);
        b.plant(s, if edge { Habit::Edge } else { Habit::Stand }, p, room);
    }
    for _ in 0..(area / 70.0 * density) as usize {
        let p = b.random_point();
        let s = pick_species(&mut b.rng, &mix);
        b.plant(s, Habit::Young, p, 1.2);
    }
    b.rng = Rng::derive(b.seed, 13);
    for _ in 0..(area / 40.0) as usize {
        let p = b.random_point();
        let size = b.rng.range(0.5, 1.3);
        b.plant_bush(p, size);
    }
    // Ferns where they are seen: within 15 m of a walk.
    for _ in 0..(area / 12.0) as usize {
        let p = b.random_point();
        if b.path_gap(p, 2.0) < 0.1 || b.walk_gap(p, 15.0) >= 15.0 {
            continue;
        }
        let parts = b.fern(p.x, p.y);
        b.commit(&parts);
    }
    for _ in 0..b.rng.below(40) + 20 {
        let p = b.random_point();
        let size = if b.rng.chance(0.2) { b.rng.range(0.8, 1.8) } else { b.rng.range(0.2, 0.6) };
        if b.discs.free(p, size) && b.path_gap(p, 3.0) > size + 0.3 {
            let parts = b.rock(p.x, p.y, size);
            if b.commit(&parts) {
                b.discs.insert(p, size);
            }
        }
    }
    for _ in 0..b.rng.below(12) + 8 {
        let p = b.random_point();
        if b.path_gap(p, 6.0) > 5.0 && b.discs.free(p, 0.5) {
            let parts = b.deadwood(p.x, p.y);
            b.commit(&parts);
        }
    }
}
