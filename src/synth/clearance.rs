//! Keeping traffic out of the camera: a moving actor that would come within [`CLEARANCE`] of a
//! drive's camera is left out of that drive.
//!
//! Traffic loops ([`super::town`]) and camera drives ([`super::drive`]) are drawn
//! independently, and traffic keeps to the same lane as a camera car, so without this a car
//! can drive straight through the camera. The frame then shows the inside of a car (ground-truth
//! depth under a metre all round), which no real camera records; such frames are noise for
//! training and meaningless for evaluation.
//!
//! An actor is in the way at time `t` when the camera's ground position `(x, z)` lies within
//! `clearance` of the ground rectangle of any of its parts ([`Shape::footprint`]: axis-aligned,
//! so a turning car counts as slightly larger than it is). An actor in the way at any frame
//! is hidden for the **whole** drive: one vanishing between frames would break the photometric
//! consistency the training relies on.
//!
//! [`Shape::footprint`]: super::primitive::Shape::footprint

use super::drive::DriveSample;
use super::world::World;

/// Clearance (m) around the camera: a car carrying it reaches 0.9 m to either side (1.8 m
/// wide), so a mover nearer than this has run into the carrier. Traffic in the next lane
/// passes 3.5 m away, centre to centre, so its footprint stays at least 1.7 m off.
pub const CLEARANCE: f64 = 1.0;

/// For each of `town.movers`, whether it comes within `clearance` (m) of the camera at any of
/// `samples`.
pub fn movers_in_the_way(town: &World, samples: &[DriveSample], clearance: f64) -> Vec<bool> {
    let mut parts = Vec::new();
    town.movers
        .iter()
        .map(|actor| {
            samples.iter().any(|s| {
                parts.clear();
                actor.place(s.time, &mut parts);
                let c = s.pose.translation;
                parts.iter().any(|p| {
                    let [x0, z0, x1, z1] = p.shape.footprint();
                    // Distance from the camera's ground point to the rectangle (0 inside).
                    let dx = (x0 - c.x).max(c.x - x1).max(0.0);
                    let dz = (z0 - c.z).max(c.z - z1).max(0.0);
                    dx.hypot(dz) < clearance
                })
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Pose;
    use crate::synth::actor::{Actor, Motion};
    use crate::synth::route::Route;
    use crate::synth::town::TownConfig;
    use glam::{DVec2, DVec3};

    /// A town with only `movers` (statics are irrelevant here).
    fn town_with(movers: Vec<Actor>) -> crate::synth::World {
        let mut town = crate::synth::town::generate(&TownConfig::default(), 1);
        town.movers = movers;
        town
    }

    /// The camera standing at ground point `(x, z)` for `n` frames at 1 s.
    fn standing(x: f64, z: f64, n: usize) -> Vec<DriveSample> {
        (0..n)
            .map(|i| DriveSample {
                time: i as f64,
                pose: Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, DVec3::new(x, -1.65, z)),
                speed: 0.0,
            })
            .collect()
    }

    #[test]
    fn a_car_driving_through_the_camera_is_in_the_way_and_one_passing_is_not() {
        // A car driving north along x = 0 at 10 m/s, starting 50 m south of the camera.
        let route = Route::through(&[DVec2::new(0.0, -100.0), DVec2::new(0.0, 100.0)], false, 0.0, 7.0);
        let drive = Motion::Drive { route, s0: 50.0, speed: 10.0 };
        let town = town_with(vec![Actor::car(0, 0, drive.clone(), 1), Actor::car(0, 0, drive, 2)]);
        // On its path: reached after 5 s.
        assert_eq!(movers_in_the_way(&town, &standing(0.0, 0.0, 12), CLEARANCE), [true, true]);
        // Not yet reached when the drive ends.
        assert_eq!(movers_in_the_way(&town, &standing(0.0, 0.0, 5), CLEARANCE), [false, false]);
        // One lane over (3.5 m): it passes.
        assert_eq!(movers_in_the_way(&town, &standing(3.5, 0.0, 12), CLEARANCE), [false, false]);
        // Just inside the clearance of its 0.9 m half-width.
        assert_eq!(movers_in_the_way(&town, &standing(1.85, 0.0, 12), CLEARANCE), [true, true]);
    }

    #[test]
    fn a_person_walking_into_the_camera_is_in_the_way() {
        let walk = Motion::Walk { a: DVec2::new(-5.0, 0.0), b: DVec2::new(5.0, 0.0), speed: 1.0, phase: 0.0 };
        let town = town_with(vec![Actor::person(0, 0, walk, 1)]);
        assert_eq!(movers_in_the_way(&town, &standing(2.0, 0.0, 10), CLEARANCE), [true]);
        assert_eq!(movers_in_the_way(&town, &standing(2.0, 3.0, 10), CLEARANCE), [false]);
    }

    #[test]
    fn no_movers_no_samples() {
        let town = town_with(Vec::new());
        assert!(movers_in_the_way(&town, &standing(0.0, 0.0, 3), CLEARANCE).is_empty());
        let town = town_with(vec![Actor::person(
            0,
            0,
            Motion::Walk { a: DVec2::ZERO, b: DVec2::X, speed: 1.0, phase: 0.0 },
            1,
        )]);
        assert_eq!(movers_in_the_way(&town, &[], CLEARANCE), [false]);
    }
}
