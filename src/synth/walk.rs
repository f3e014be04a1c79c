//! Walking cameras: a person carrying a 360° camera along one of a world's walk paths
//! ([`super::world::WalkPath`]) — slowly, with turns, stops and looking around.
//!
//! The walker moves along the path polyline by arc length `s(t)`, back and forth (a path end
//! turns them round), at a cruise speed drawn per walk that eases to a stop at chosen vertices
//! (trapezoidal speed profile with [`WalkParams::accel`]) and waits there. The body heading is
//! the path direction low-passed with time constant [`HEADING_TAU`], so corners become smooth
//! turns; the camera adds a slow look-around yaw, pitch/roll sway, a vertical bob at the step
//! frequency while walking, and a small sideways sway. Camera height above the local floor
//! (the path's `y`, or the terrain) is drawn per walk from the rig's range, within 1.1–1.9 m.
//!
//! Sway stays below [`MAX_SWAY`], so a path with [`WALK_CLEARANCE`] keeps the camera
//! [`CAMERA_CLEARANCE`] from all geometry ([`camera_clearance`] measures it in tests).

use super::drive::{DriveSample, Rig};
use super::primitive::Ray;
use super::scene::Snapshot;
use super::world::{Ground, WALK_CLEARANCE, WalkPath, World};
use crate::camera::Pose;
use crate::rng::Rng;
use glam::{DVec2, DVec3};

/// Time constant (s) of the heading's low-pass: a person turns a corner over about a second.
pub const HEADING_TAU: f64 = 0.6;
/// Largest sideways sway of the camera from the path (m).
pub const MAX_SWAY: f64 = 0.15;
/// The free space no camera may come nearer to geometry than (m).
pub const CAMERA_CLEARANCE: f64 = 0.3;
/// Simulation step (s).
const DT: f64 = 0.02;

/// How a rig walks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkParams {
    /// Camera height range above the floor (m).
    pub height: (f64, f64),
    /// Cruise speed range (m/s): 0.5–1.4 m/s is slow to normal walking.
    pub speed: (f64, f64),
    /// Acceleration and braking (m/s²).
    pub accel: f64,
    /// Chance of stopping at a path vertex.
    pub stop_probability: f64,
    /// Range of waits (s).
    pub stop_duration: (f64, f64),
    /// Amplitude of the look-around yaw (rad).
    pub look: f64,
    /// Amplitudes of pitch and roll sway (rad).
    pub sway: (f64, f64),
    /// Amplitude of the vertical bob while walking (m).
    pub bob: f64,
}

impl WalkParams {
    /// The parameters of a walking rig (`None` for vehicles).
    ///
    /// * hand-held: 1.1–1.6 m, looks around ±25°, sways ±3° — a phone or a 360° camera on a
    ///   selfie stick;
    /// * helmet: 1.7–1.9 m, turns with the head ±35°, bobs 3 cm with every step;
    /// * monopod: 1.2–1.8 m, steady (±1°), stops often and long, as for a real-estate tour.
    pub fn of(rig: Rig) -> Option<Self> {
        match rig {
            Rig::Handheld => Some(Self {
                height: (1.1, 1.6),
                speed: (0.5, 1.3),
                accel: 0.8,
                stop_probability: 0.3,
                stop_duration: (1.0, 4.0),
                look: 25f64.to_radians(),
                sway: (3f64.to_radians(), 3f64.to_radians()),
                bob: 0.015,
            }),
            Rig::Helmet => Some(Self {
                height: (1.7, 1.9),
                speed: (0.7, 1.4),
                accel: 1.0,
                stop_probability: 0.2,
                stop_duration: (1.0, 3.0),
                look: 35f64.to_radians(),
                sway: (2f64.to_radians(), 2f64.to_radians()),
                bob: 0.03,
            }),
            Rig::Tripod => Some(Self {
                height: (1.2, 1.8),
                speed: (0.4, 1.0),
                accel: 0.6,
                stop_probability: 0.6,
                stop_duration: (2.0, 6.0),
                look: 10f64.to_radians(),
                sway: (1f64.to_radians(), 1f64.to_radians()),
                bob: 0.005,
            }),
            Rig::Car | Rig::Bike => None,
        }
    }
}

/// A walk path by arc length.
struct Polyline {
    points: Vec<DVec3>,
    /// Arc length (horizontal) at each point.
    s: Vec<f64>,
}

impl Polyline {
    fn new(points: &[DVec3]) -> Self {
        let mut s = vec![0.0];
        for w in points.windows(2) {
            let d = DVec2::new(w[1].x - w[0].x, w[1].z - w[0].z).length();
            s.push(s.last().copied().unwrap_or(0.0) + d);
        }
        Self { points: points.to_vec(), s }
    }

    fn length(&self) -> f64 {
        self.s.last().copied().unwrap_or(0.0)
    }

    /// Point and unit horizontal direction at arc length `s` (clamped to the path).
    fn at(&self, s: f64) -> (DVec3, DVec2) {
        let s = s.clamp(0.0, self.length());
        let i = self.s.partition_point(|&a| a <= s).clamp(1, self.points.len().max(2) - 1);
        let (a, b) = (self.points[i - 1], self.points[i]);
        let len = self.s[i] - self.s[i - 1];
        let f = if len > 0.0 { (s - self.s[i - 1]) / len } else { 0.0 };
        let dir = DVec2::new(b.x - a.x, b.z - a.z);
        let dir = if dir.length() > 0.0 { dir.normalize() } else { DVec2::Y };
        (a.lerp(b, f), dir)
    }
}

/// A sum of three sinusoids of random frequency in `freq` (Hz) and phase, peak about `amp`.
struct Wobble {
    terms: [(f64, f64); 3],
    amp: f64,
}

impl Wobble {
    fn new(rng: &mut Rng, amp: f64, freq: (f64, f64)) -> Self {
        let mut term = || (rng.range(freq.0, freq.1) * std::f64::consts::TAU, rng.range(0.0, std::f64::consts::TAU));
        Self { terms: [term(), term(), term()], amp }
    }

    fn at(&self, t: f64) -> f64 {
        self.terms.iter().map(|(w, p)| (w * t + p).sin()).sum::<f64>() * self.amp / 3.0
    }
}

/// Simulates `frames` frames at `fps` of `rig` walking one of `world.walks` (chosen by `seed`);
/// empty when the world has no usable path or the rig does not walk.
pub fn simulate_walk(world: &World, rig: Rig, frames: usize, fps: f64, seed: u64) -> Vec<DriveSample> {
    let Some(p) = WalkParams::of(rig) else { return Vec::new() };
    let mut rng = Rng::derive(seed, 7);
    let usable: Vec<&WalkPath> = world.walks.iter().filter(|w| w.len() >= 2).collect();
    if usable.is_empty() {
        return Vec::new();
    }
    let line = Polyline::new(usable[rng.below(usable.len())]);
    let total = line.length();
    if total <= 0.0 {
        return Vec::new();
    }
    let height = rng.range(p.height.0, p.height.1);
    let cruise = rng.range(p.speed.0, p.speed.1);
    // Vertices where the walker stops, with their waits.
    let mut stops: Vec<(f64, f64)> = Vec::new();
    for &s in &line.s[1..line.s.len() - 1] {
        if rng.chance(p.stop_probability) {
            stops.push((s, rng.range(p.stop_duration.0, p.stop_duration.1)));
        }
    }
    let look = Wobble::new(&mut rng, p.look, (0.03, 0.15));
    let pitch = Wobble::new(&mut rng, p.sway.0, (0.2, 1.5));
    let roll = Wobble::new(&mut rng, p.sway.1, (0.2, 1.5));
    let side = Wobble::new(&mut rng, MAX_SWAY, (0.1, 0.5));
    let step_hz = rng.range(1.6, 2.0);
    let mut s = rng.range(0.0, 0.5) * total;
    let mut forward = rng.chance(0.5);
    let (mut v, mut wait) = (0.0f64, 0.0f64);
    let mut heading: Option<f64> = None;
    let mut stride_phase = 0.0f64;
    let steps_per_frame = (1.0 / (fps * DT)).round().max(1.0) as u64;
    let mut out = Vec::with_capacity(frames);
    let mut step = 0u64;
    while out.len() < frames {
        let t = step as f64 * DT;
        let (pt, dir) = line.at(s);
        let dir = if forward { dir } else { -dir };
        let target = dir.x.atan2(dir.y);
        let h = heading.get_or_insert(target);
        // Low-pass towards the target along the shorter way round.
        let diff = (target - *h + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        *h += diff * (DT / HEADING_TAU).min(1.0);
        if step.is_multiple_of(steps_per_frame) {
            let right = DVec2::new(h.cos(), -h.sin());
            let off = right * side.at(t);
            let floor = match &world.ground {
                Ground::Terrain(terrain) => -terrain.height(pt.x + off.x, pt.z + off.y),
                _ => pt.y,
            };
            let bob = p.bob * (v / p.speed.1.max(1e-9)).min(1.0) * stride_phase.sin();
            let pos = DVec3::new(pt.x + off.x, floor - height - bob, pt.z + off.y);
            let pose = Pose::from_yaw_pitch_roll(*h + look.at(t), pitch.at(t), roll.at(t), pos);
            out.push(DriveSample { time: t, pose, speed: v });
        }
        step += 1;
        stride_phase += std::f64::consts::TAU * step_hz * DT * (v / cruise.max(1e-9)).min(1.5);
        if wait > 0.0 {
            wait -= DT;
            continue;
        }
        // Distance to the next stop or path end in the walking direction.
        let ahead = |x: f64, s: f64| if forward { x - s } else { s - x };
        let next_stop = stops.iter().map(|&(x, _)| ahead(x, s)).filter(|&d| d > 1e-6).fold(f64::INFINITY, f64::min);
        let to_end = if forward { total - s } else { s };
        let brake = next_stop.min(to_end);
        let v_max = (2.0 * p.accel * brake).sqrt();
        v = (v + p.accel * DT).min(cruise).min(v_max);
        let ds = (v * DT).min(brake);
        s += if forward { ds } else { -ds };
        if brake - ds <= 1e-9 {
            v = 0.0;
            if to_end <= next_stop {
                forward = !forward;
                wait = rng.range(p.stop_duration.0, p.stop_duration.1);
            } else if let Some(&(_, w)) = stops.iter().find(|&&(x, _)| ahead(x, s).abs() <= 1e-6) {
                wait = w;
            }
        }
    }
    out
}

/// Nearest geometry (m) around camera position `p`, by 26 rays (the cube's face, edge and
/// corner directions) up to `radius`; `radius` when nothing is nearer.
pub fn camera_clearance(snap: &Snapshot<'_>, p: DVec3, radius: f64) -> f64 {
    let mut best = radius;
    for i in -1..=1i32 {
        for j in -1..=1i32 {
            for k in -1..=1i32 {
                if i == 0 && j == 0 && k == 0 {
                    continue;
                }
                let d = DVec3::new(f64::from(i), f64::from(j), f64::from(k)).normalize();
                if let Some(hit) = snap.trace_between(&Ray::new(p, d), 0.0, best) {
                    best = best.min(hit.t);
                }
            }
        }
    }
    best
}

/// The clearance walk paths promise: [`WALK_CLEARANCE`] less the sway.
pub const PATH_PROMISE: f64 = WALK_CLEARANCE - MAX_SWAY;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::light::Lighting;
    use crate::synth::texture::TextureLibrary;
    use crate::synth::world::WorldKind;
    use std::sync::Arc;

    fn world_with(walks: Vec<WalkPath>) -> World {
        World {
            kind: WorldKind::Indoor,
            extent: [-20.0, -20.0, 20.0, 20.0],
            statics: Vec::new(),
            movers: Vec::new(),
            materials: Vec::new(),
            meshes: Vec::new(),
            textures: Arc::new(TextureLibrary::default()),
            ground: Ground::Plane { material: 0 },
            light: Lighting::random(&mut Rng::new(1)),
            walks,
            max_height: 3.0,
            cell: 1.0,
            seed: 0,
        }
    }

    #[test]
    fn walks_stay_on_the_path_at_walking_speed_and_height() {
        let path = vec![DVec3::ZERO, DVec3::new(0.0, 0.0, 8.0), DVec3::new(6.0, 0.0, 8.0)];
        let world = world_with(vec![path]);
        for rig in [Rig::Handheld, Rig::Helmet, Rig::Tripod] {
            let p = WalkParams::of(rig).unwrap();
            let walk = simulate_walk(&world, rig, 300, 5.0, 3);
            assert_eq!(walk.len(), 300);
            for w in walk.windows(2) {
                let step = w[0].pose.translation.distance(w[1].pose.translation);
                // 1.4 m/s at 5 fps is 0.28 m, plus sway and bob.
                assert!(step < 0.4, "{rig:?}: {step} m in one frame");
            }
            for s in &walk {
                let c = s.pose.translation;
                let h = -c.y;
                assert!(h >= p.height.0 - p.bob - 1e-9 && h <= p.height.1 + p.bob + 1e-9, "{rig:?}: height {h}");
                // Within the sway of one of the two segments.
                let d0 = c.x.abs().max((c.z - 8.0).max(0.0)).max(-c.z);
                let d1 = (c.z - 8.0).abs().max((c.x - 6.0).max(0.0)).max(-c.x);
                assert!(d0.min(d1) <= MAX_SWAY + 1e-9, "{rig:?}: {c} off the path");
            }
            let moved = walk.first().unwrap().pose.translation.distance(walk.last().unwrap().pose.translation);
            let travelled: f64 = walk.windows(2).map(|w| w[0].pose.translation.distance(w[1].pose.translation)).sum();
            assert!(travelled > 5.0 && moved >= 0.0, "{rig:?}: walked {travelled} m");
        }
    }

    #[test]
    fn same_seed_same_walk_and_vehicles_or_no_paths_give_none() {
        let path = vec![DVec3::ZERO, DVec3::new(3.0, 0.0, 4.0)];
        let world = world_with(vec![path]);
        assert_eq!(simulate_walk(&world, Rig::Handheld, 20, 5.0, 9), simulate_walk(&world, Rig::Handheld, 20, 5.0, 9));
        assert_ne!(simulate_walk(&world, Rig::Handheld, 20, 5.0, 9), simulate_walk(&world, Rig::Handheld, 20, 5.0, 8));
        assert!(simulate_walk(&world, Rig::Car, 20, 5.0, 9).is_empty());
        assert!(simulate_walk(&world_with(vec![]), Rig::Helmet, 20, 5.0, 9).is_empty());
    }

    /// No camera of any walking rig ever comes within [`CAMERA_CLEARANCE`] of geometry, in
    /// rooms and parks of many seeds (measured by rays, independently of the generators' own
    /// path checks).
    mod clearance {
        use super::*;
        use crate::synth::assets::Assets;
        use crate::synth::scene::Scene;
        use crate::synth::{indoor, nature};
        use proptest::prelude::*;

        fn check(world: World, seed: u64) {
            let scene = Scene::new(world);
            for rig in [Rig::Handheld, Rig::Helmet, Rig::Tripod] {
                let walk = simulate_walk(&scene.world, rig, 120, 5.0, seed ^ 0x9e37);
                assert!(walk.len() == 120, "{:?} world {seed}: no walk", scene.world.kind);
                for s in &walk {
                    let snap = scene.at(s.time);
                    let c = camera_clearance(&snap, s.pose.translation, CAMERA_CLEARANCE);
                    assert!(
                        c >= CAMERA_CLEARANCE - 1e-9,
                        "{:?} seed {seed} {rig:?} t = {}: geometry {c:.3} m from the camera at {}",
                        scene.world.kind,
                        s.time,
                        s.pose.translation
                    );
                }
            }
        }

        proptest! {
            #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
            #[test]
            fn indoor_cameras_keep_clear(seed in any::<u64>()) {
                check(indoor::generate(&indoor::IndoorConfig::default(), seed, &Assets::default()), seed);
            }

            #[test]
            fn nature_cameras_keep_clear(seed in any::<u64>()) {
                check(nature::generate(&nature::NatureConfig::default(), seed, &Assets::default()), seed);
            }
        }
    }
}
