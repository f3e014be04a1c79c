//! Camera trajectories: a car roof or a cyclist's helmet driving a random route through the
//! street grid, with turns, stops at crossings, speed changes and small pitch/roll jitter.
//!
//! The vehicle follows a simple kinematic controller stepped every [`DT`] seconds: it
//! accelerates towards the current leg's cruise speed, brakes with constant deceleration for
//! the next speed limit ahead (a corner at `√(a_lat·R)` or a stop at 0), and waits at stops.
//! Poses are sampled at the frame rate, camera-to-world, with the camera frame
//! X right, Y down, Z forward (yaw, pitch and roll as in [`Pose::from_yaw_pitch_roll`]).

use super::route::{Route, StreetGrid};
use crate::camera::Pose;
use crate::rng::Rng;
use glam::DVec3;

/// Controller step (s): ten steps per frame at 5 fps, fine enough that the discrete braking
/// curve stops within centimetres of its target.
pub const DT: f64 = 0.02;
/// Gravity (m/s²), for the lean of a bicycle in a turn.
const G: f64 = 9.81;

/// What carries the camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Rig {
    /// A roof-mounted camera on a car in the right driving lane.
    Car,
    /// A helmet camera on a cyclist near the parked cars.
    Bike,
    /// A camera held in the hand by a walking person ([`super::walk`]).
    Handheld,
    /// A camera on a walking person's helmet or head strap.
    Helmet,
    /// A camera on a monopod carried by a walking person who stops now and then.
    Tripod,
}

/// Physical parameters of a rig.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigParams {
    /// Camera height above the road (m).
    pub height: f64,
    /// Distance right of the street's centre line (m).
    pub lane: f64,
    /// Range of cruise speeds (m/s).
    pub speed: (f64, f64),
    /// Acceleration (m/s²).
    pub accel: f64,
    /// Braking deceleration (m/s²).
    pub decel: f64,
    /// Lateral acceleration allowed in corners (m/s²).
    pub lateral: f64,
    /// Corner radius (m).
    pub radius: f64,
    /// Amplitudes of yaw, pitch and roll jitter (rad) and of height bob (m).
    pub jitter: [f64; 4],
    /// Pitch per m/s² of acceleration (rad): the nose dips when braking.
    pub pitch_per_accel: f64,
    /// Lean into corners like a bicycle (roll = atan(v²κ/g)).
    pub leans: bool,
}

impl Rig {
    /// Its parameters: a car at 1.65 m in the lane centre (5–13 m/s, i.e. 18–47 km/h) or a
    /// cyclist's helmet at 1.75 m, 3 m from the centre line (3–7 m/s), jitter of under a degree
    /// for the car and a couple of degrees for the helmet. `None` for the walking rigs
    /// ([`super::walk::WalkParams`]).
    pub fn params(self) -> Option<RigParams> {
        Some(match self {
            Rig::Handheld | Rig::Helmet | Rig::Tripod => return None,
            Rig::Car => RigParams {
                height: 1.65,
                lane: 1.75,
                speed: (5.0, 13.0),
                accel: 1.8,
                decel: 2.5,
                lateral: 2.0,
                radius: 7.0,
                jitter: [0.003, 0.006, 0.005, 0.01],
                pitch_per_accel: 0.004,
                leans: false,
            },
            Rig::Bike => RigParams {
                height: 1.75,
                lane: 3.0,
                speed: (3.0, 7.0),
                accel: 1.0,
                decel: 2.0,
                lateral: 2.5,
                radius: 5.0,
                jitter: [0.015, 0.015, 0.025, 0.02],
                pitch_per_accel: 0.0,
                leans: true,
            },
        })
    }

    /// True for the walking rigs of [`super::walk`].
    pub fn walks(self) -> bool {
        self.params().is_none()
    }
}

/// Parameters of one drive.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveConfig {
    /// Camera carrier.
    pub rig: Rig,
    /// Frames to sample.
    pub frames: usize,
    /// Frame rate (Hz).
    pub fps: f64,
    /// Chance of stopping at a crossing.
    pub stop_probability: f64,
    /// Range of waiting times at a stop (s).
    pub stop_duration: (f64, f64),
}

/// One camera pose of a drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveSample {
    /// Time (s) since the drive's start, also the time of the moving actors.
    pub time: f64,
    /// Camera-to-world pose.
    pub pose: Pose,
    /// Speed (m/s).
    pub speed: f64,
}

/// A smooth random signal: three sinusoids of random frequency (0.2–3 Hz) and phase, with
/// peak amplitude about `amp`.
struct Wobble {
    terms: [(f64, f64); 3],
    amp: f64,
}

impl Wobble {
    fn new(rng: &mut Rng, amp: f64) -> Self {
        let mut term = || (rng.range(0.2, 3.0) * std::f64::consts::TAU, rng.range(0.0, std::f64::consts::TAU));
        Self { terms: [term(), term(), term()], amp }
    }

    fn at(&self, t: f64) -> f64 {
        self.terms.iter().map(|(w, p)| (w * t + p).sin()).sum::<f64>() * self.amp / 3.0
    }
}

/// A speed limit at arc length `s` (a corner or a stop).
struct Limit {
    s: f64,
    v: f64,
    stop: Option<f64>,
}

/// Simulates a drive through `streets` for `seed` (none for a walking rig: see
/// [`super::walk::simulate_walk`]).
pub fn simulate(streets: &StreetGrid, cfg: &DriveConfig, seed: u64) -> Vec<DriveSample> {
    let Some(p) = cfg.rig.params() else { return Vec::new() };
    let mut rng = Rng::derive(seed, 0);
    let duration = cfg.frames as f64 / cfg.fps;
    // Long enough at top speed, plus the start offset into the first block.
    let start = 10.0;
    let nodes = streets.random_walk(&mut rng, start + duration * p.speed.1 + 50.0);
    let route = Route::through(&nodes, false, p.lane, p.radius);
    let hw = 0.5 * streets.road_width;
    let mut limits: Vec<Limit> = Vec::new();
    let mut legs = Vec::new();
    for j in &route.junctions {
        legs.push((j.s, rng.range(p.speed.0, p.speed.1)));
        let stop_at = (j.s - (hw + 4.5)).min(j.arc_start);
        if rng.chance(cfg.stop_probability) {
            limits.push(Limit { s: stop_at, v: 0.0, stop: Some(rng.range(cfg.stop_duration.0, cfg.stop_duration.1)) });
        }
        if j.radius.is_finite() {
            limits.push(Limit { s: j.arc_start, v: (p.lateral * j.radius).sqrt(), stop: None });
        }
    }
    limits.sort_by(|a, b| a.s.total_cmp(&b.s));
    let last_cruise = rng.range(p.speed.0, p.speed.1);
    let cruise = |s: f64| legs.iter().find(|(e, _)| s < *e).map_or(last_cruise, |l| l.1);
    let in_corner = |s: f64| {
        route
            .junctions
            .iter()
            .find(|j| j.radius.is_finite() && s >= j.arc_start && s <= j.arc_end)
            .map(|j| (p.lateral * j.radius).sqrt())
    };
    let wobbles: Vec<Wobble> = p.jitter.iter().map(|&a| Wobble::new(&mut rng, a)).collect();
    let (mut s, mut v, mut wait, mut next_limit) = (start, 0.5 * (p.speed.0 + p.speed.1), 0.0f64, 0usize);
    let mut accel = 0.0;
    let mut samples = Vec::with_capacity(cfg.frames);
    let mut step = 0u64;
    let steps_per_frame = (1.0 / (cfg.fps * DT)).round().max(1.0) as u64;
    while samples.len() < cfg.frames {
        if step.is_multiple_of(steps_per_frame) {
            let t = step as f64 * DT;
            let rp = route.at(s);
            let lean = if p.leans { (v * v * rp.curvature / G).atan() } else { 0.0 };
            let yaw = rp.heading + wobbles[0].at(t);
            let pitch = wobbles[1].at(t) + p.pitch_per_accel * accel;
            let roll = wobbles[2].at(t) + lean;
            let pos = DVec3::new(rp.pos.x, -(p.height + wobbles[3].at(t)), rp.pos.y);
            samples.push(DriveSample { time: t, pose: Pose::from_yaw_pitch_roll(yaw, pitch, roll, pos), speed: v });
        }
        step += 1;
        while next_limit < limits.len() && limits[next_limit].s < s - 1.0 {
            next_limit += 1;
        }
        if wait > 0.0 {
            wait -= DT;
            accel = 0.0;
            continue;
        }
        let mut target = cruise(s);
        if let Some(vc) = in_corner(s) {
            target = target.min(vc);
        }
        for lim in limits[next_limit..].iter().take_while(|l| l.s < s + 150.0) {
            if lim.s > s {
                target = target.min((lim.v * lim.v + 2.0 * p.decel * (lim.s - s)).sqrt());
            }
        }
        // Arriving at a stop line: come to rest and wait; the stop is then lifted.
        let arrived = limits[next_limit..]
            .iter_mut()
            .take_while(|l| l.s < s + 0.3)
            .find(|l| l.stop.is_some() && l.s - s < 0.3 && v < 1.0);
        if let Some(lim) = arrived {
            wait = lim.stop.take().unwrap_or(0.0);
            lim.v = f64::INFINITY;
            v = 0.0;
            accel = 0.0;
            continue;
        }
        let v_new = if v < target { (v + p.accel * DT).min(target) } else { (v - 1.5 * p.decel * DT).max(target) };
        accel = (v_new - v) / DT;
        v = v_new;
        s += v * DT;
    }
    samples
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> StreetGrid {
        StreetGrid { xs: vec![40.0, 100.0, 160.0], zs: vec![40.0, 100.0, 160.0], road_width: 12.0 }
    }

    #[test]
    fn drive_moves_stops_and_stays_level() {
        let cfg =
            DriveConfig { rig: Rig::Car, frames: 300, fps: 5.0, stop_probability: 1.0, stop_duration: (2.0, 3.0) };
        let d = simulate(&grid(), &cfg, 4);
        assert_eq!(d.len(), 300);
        assert!((d[1].time - 0.2).abs() < 1e-9);
        let stopped = d.windows(2).filter(|w| (w[1].pose.translation - w[0].pose.translation).length() < 0.05).count();
        assert!(stopped >= 5, "a stop of ≥ 2 s gives ≥ 10 still frames, found {stopped}");
        for s in &d {
            let up = s.pose.transform_vector(DVec3::NEG_Y);
            assert!(up.y < -0.99, "camera tilted: {up:?}");
            assert!((s.pose.translation.y + 1.65).abs() < 0.05);
            assert!(s.speed <= 13.0 + 1e-9);
        }
    }

    #[test]
    fn same_seed_same_drive() {
        let cfg =
            DriveConfig { rig: Rig::Bike, frames: 50, fps: 5.0, stop_probability: 0.3, stop_duration: (1.0, 2.0) };
        assert_eq!(simulate(&grid(), &cfg, 9), simulate(&grid(), &cfg, 9));
        assert_ne!(simulate(&grid(), &cfg, 9), simulate(&grid(), &cfg, 10));
    }
}
