//! The garden layout: a hedged garden on a terraced hillside (see the module docs of
//! [`super`]).

use super::plants::{Habit, Species};
use super::props::PathLook;
use super::styles::{EDGE_MIX, MAX_LIPSCHITZ, PARK_MIX, pick_species, terrain};
use super::{Builder, within};
use crate::rng::Rng;
use crate::synth::terrain::{Hill, Wave};
use glam::DVec2;
use std::f64::consts::TAU;

pub(super) fn garden(b: &mut Builder) {
    let mut rng = Rng::derive(b.seed, 10);
    let r = b.inner;
    let shift = DVec2::new(rng.range(-8.0, 8.0), rng.range(-8.0, 8.0));
    let c = DVec2::new(0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3])) + shift;
    let a = rng.range(0.0, TAU);
    let up = DVec2::new(a.cos(), a.sin());
    let across = DVec2::new(-up.y, up.x);
    // The garden lies on the flank of a broad hill, where its slope is steepest (at σ from the
    // top): slope₀ = 0.607 h/σ.
    let slope = rng.range(0.06, 0.075);
    let sigma = rng.range(45.0, 65.0);
    let hill = Hill { centre: c + up * sigma, height: slope * sigma / 0.607, sigma };
    // Terraces: a wave along the slope whose own slope nearly cancels the hill's on the flats
    // and doubles it on the banks; a bank crosses the garden's middle.
    let period = rng.range(18.0, 26.0);
    let k = TAU / period;
    let amp = slope * rng.range(0.85, 1.0) / k;
    let terrace = Wave { amplitude: amp, k: up * k, phase: -k * up.dot(c) };
    b.terrain = terrain(MAX_LIPSCHITZ[2], vec![hill], Vec::new(), vec![terrace], b.terrain.material);
    let at = |x: f64, y: f64| c + across * x + up * y;
    let half_across = rng.range(15.0, 21.0);
    let half_up = period * rng.range(0.9, 1.05);
    let inner = b.inner;
    let inside = |p: DVec2, m: f64| within(inner, p, m);
    // The main path straight up the slope, through the gates and 6 m on into the meadow.
    let mut main = Vec::new();
    let mut y = 0.0;
    while inside(at(0.0, y - 1.0), 1.5) && y > -half_up - 6.0 {
        y -= 1.0;
    }
    while inside(at(0.0, y), 1.5) && y <= half_up + 6.0 {
        main.push(at(0.0, y));
        y += 1.0;
    }
    let main_w = rng.range(0.7, 0.9);
    let (gravel, stone) = (b.mats.gravel, b.mats.stone);
    let steps = Some((stone, 0.15, 0.07));
    b.path(&main, PathLook { half_width: main_w, flat: gravel, riser: 0.03, steps, sunk: false });
    // Paths along the two terraces, inside the hedges.
    let cross_w = rng.range(0.6, 0.8);
    let terraces = [-0.5 * period, 0.5 * period];
    for &ty in &terraces {
        let reach = half_across - 1.8;
        let line: Vec<DVec2> = (0..=(2.0 * reach) as usize).map(|i| at(i as f64 - reach, ty)).collect();
        b.path(&line, PathLook { half_width: cross_w, flat: gravel, riser: 0.03, steps: None, sunk: false });
    }
    b.rng = Rng::derive(b.seed, 11);
    // The boundary: hedge, fence or low wall per side.
    let (ha, hu) = (half_across, half_up);
    let corners = [at(-ha, -hu), at(ha, -hu), at(ha, hu), at(-ha, hu)];
    let (hedge, stone_m) = (b.mats.hedge, b.mats.stone);
    for k in 0..4 {
        let (p0, p1) = (corners[k], corners[(k + 1) % 4]);
        let kind = b.rng.unit();
        let (height, thick) = (b.rng.range(1.3, 2.0), b.rng.range(0.7, 0.9));
        if kind < 0.6 {
            b.run(p0, p1, 2.5, |b, m, half, yaw| b.wall_piece(m, half, yaw, thick, height, hedge));
        } else if kind < 0.85 {
            let h = b.rng.range(0.9, 1.2);
            b.run(p0, p1, 2.4, |b, m, half, yaw| b.fence_piece(m, half, yaw, h));
        } else {
            let h = b.rng.range(0.5, 0.8);
            b.run(p0, p1, 2.0, |b, m, half, yaw| b.wall_piece(m, half, yaw, 0.35, h, stone_m));
        }
    }
    // A low wall along the top of the middle bank, with its gap where the steps come up.
    let wall_y = 0.22 * period;
    let wall_h = b.rng.range(0.45, 0.65);
    b.run(at(-half_across + 1.0, wall_y), at(half_across - 1.0, wall_y), 1.5, |b, m, half, yaw| {
        b.wall_piece(m, half, yaw, 0.35, wall_h, stone_m)
    });
    // Flower beds along the paths on the terraces.
    for &ty in &terraces {
        for sgn in [-1.0, 1.0] {
            let bw = b.rng.range(0.4, 0.7);
            let len = b.rng.range(1.2, 2.0);
            let side = if b.rng.chance(0.5) { 1.0 } else { -1.0 };
            let m = at(sgn * (main_w + 0.35 + bw), ty + sgn * b.rng.range(-0.5, 0.5) + (cross_w + 0.4 + len) * side);
            let parts = b.flower_bed(m, DVec2::new(bw, len), up.x.atan2(up.y));
            b.commit(&parts);
            let x0 = b.rng.range(main_w + 2.0, half_across - 6.0);
            let m = at(sgn * (x0 + 2.0), ty + (cross_w + 0.35 + bw) * if b.rng.chance(0.5) { 1.0 } else { -1.0 });
            let half = DVec2::new(bw, b.rng.range(1.5, 3.0));
            let parts = b.flower_bed(m, half, across.x.atan2(across.y));
            b.commit(&parts);
        }
    }
    // Clipped balls along the main path on the terraces, in pairs.
    if b.rng.chance(0.6) {
        let r = b.rng.range(0.35, 0.6);
        for &ty in &terraces {
            let mut y = ty + cross_w + 1.5;
            while y < ty + 0.25 * period {
                for sgn in [-1.0, 1.0] {
                    let p = at(sgn * (main_w + 0.35 + r), y);
                    let parts = b.topiary(p, r);
                    b.commit(&parts);
                }
                y += b.rng.range(2.5, 3.5);
            }
        }
    }
    // A pergola over part of one terrace path, its posts beside it and beams above 2.5 m.
    if b.rng.chance(0.5) {
        let ty = *b.rng.pick(&terraces);
        let sgn = if b.rng.chance(0.5) { 1.0 } else { -1.0 };
        let x0 = main_w + 2.0;
        let x1 = (x0 + b.rng.range(4.0, 8.0)).min(half_across - 3.0);
        if x1 > x0 + 2.0 {
            let parts = b.pergola(at(sgn * x0, ty), at(sgn * x1, ty), cross_w + 0.45);
            b.commit(&parts);
        }
    }
    // A vegetable patch: beds of green rows.
    if b.rng.chance(0.5) {
        let ty = *b.rng.pick(&terraces);
        let sgn = if b.rng.chance(0.5) { 1.0 } else { -1.0 };
        for k in 0..3 {
            let m = at(sgn * (half_across - 4.0 - 1.4 * k as f64), ty - cross_w - 2.5);
            let parts = b.vegetable_bed(m, DVec2::new(0.5, 1.5), across.x.atan2(across.y));
            b.commit(&parts);
        }
    }
    // The shed in a corner of one terrace, its door towards the garden.
    let sx = if b.rng.chance(0.5) { 1.0 } else { -1.0 };
    let ty = *b.rng.pick(&terraces);
    // Its width runs up the slope, its depth across it towards the door.
    let (width, depth) = (b.rng.range(2.4, 3.4), b.rng.range(2.0, 2.8));
    let sc = at(sx * (half_across - 1.7 - 0.5 * depth), ty + cross_w + 1.0 + 0.5 * width);
    let facing = -across * sx;
    let parts = b.shed(sc, facing.x.atan2(facing.y), width, depth);
    if b.commit(&parts) {
        b.discs.insert(sc, 0.5 * width.max(depth) + 0.5);
    }
    // Benches beside the terrace paths, facing them.
    for &ty in &terraces {
        if b.rng.chance(0.7) {
            let x = b.rng.range(main_w + 3.0, half_across - 3.0) * if b.rng.chance(0.5) { 1.0 } else { -1.0 };
            let sgn = if b.rng.chance(0.5) { 1.0 } else { -1.0 };
            let bc = at(x, ty + sgn * (cross_w + 0.9));
            if b.discs.free(bc, 1.0) {
                let parts = b.bench(bc, -up * sgn);
                if b.commit(&parts) {
                    b.discs.insert(bc, 1.0);
                }
            }
        }
    }
    // Fruit trees, an ornamental conifer or birch, bushes along the boundary.
    b.rng = Rng::derive(b.seed, 12);
    let local = |b: &mut Builder| at(b.rng.range(2.0 - ha, ha - 2.0), b.rng.range(2.0 - hu, hu - 2.0));
    for _ in 0..40 {
        let p = local(b);
        b.plant(Species::Broadleaf, Habit::Fruit, p, 2.5);
    }
    for _ in 0..b.rng.below(3) + 1 {
        let p = local(b);
        let s = if b.rng.chance(0.6) { Species::Spruce } else { Species::Birch };
        b.plant(s, Habit::Open, p, 3.0);
    }
    for _ in 0..b.rng.below(12) + 8 {
        let k = b.rng.below(4);
        let (p0, p1) = (corners[k], corners[(k + 1) % 4]);
        let q = p0.lerp(p1, b.rng.unit());
        let p = q + (c - q).normalize() * 1.6;
        let size = b.rng.range(0.6, 1.2);
        b.plant_bush(p, size);
    }
    // Outside: a meadow with trees and bushes, then the woodland belt.
    let keep_out = |p: DVec2| {
        let l = p - c;
        l.dot(across).abs() < half_across + 2.0 && l.dot(up).abs() < half_up + 2.0
    };
    let e = b.extent;
    let area = (e[2] - e[0]) * (e[3] - e[1]);
    let density = b.cfg.tree_density.max(0.05);
    for _ in 0..(area / 250.0 * density) as usize {
        let p = b.random_point();
        if keep_out(p) || !b.inside(p, 0.0) {
            continue;
        }
        let s = pick_species(&mut b.rng, &PARK_MIX);
        let room = b.rng.range(4.0, 7.0);
        b.plant(s, Habit::Open, p, room);
    }
    for _ in 0..(area / 1500.0) as usize {
        let p = b.random_point();
        if keep_out(p) || !b.inside(p, 0.0) {
            continue;
        }
        for _ in 0..b.rng.below(3) + 2 {
            let q = p + DVec2::new(b.rng.range(-2.0, 2.0), b.rng.range(-2.0, 2.0));
            let size = b.rng.range(0.6, 1.4);
            b.plant_bush(q, size);
        }
    }
    b.belt(&EDGE_MIX, 3.0);
}
