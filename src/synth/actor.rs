//! Cars and people, parked or moving: rigid sets of primitives placed by a motion over time.

use super::primitive::{Ellipsoid, MeshInstance, Primitive, Shape, VCylinder, YawBox, transformed_bounds};
use super::route::Route;
use glam::{DVec2, DVec3};

/// Car dimensions (m): a compact hatchback.
const CAR_LENGTH: f64 = 4.2;
const CAR_WIDTH: f64 = 1.8;
const CAR_BODY_TOP: f64 = 1.0;
const CAR_ROOF: f64 = 1.5;
/// Person dimensions (m): body cylinder to the shoulders and an ellipsoid head.
const PERSON_RADIUS: f64 = 0.22;
const PERSON_SHOULDER: f64 = 1.45;
const HEAD_CENTRE: f64 = 1.6;

/// How an actor moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Never moves.
    Parked {
        /// Ground position `(x, z)`.
        pos: DVec2,
        /// Heading (rad).
        heading: f64,
    },
    /// Drives around a (closed) route at constant speed: arc length `s0 + speed·t`.
    Drive {
        /// The route.
        route: Route,
        /// Arc length at `t = 0` (m).
        s0: f64,
        /// Speed (m/s).
        speed: f64,
    },
    /// Walks back and forth between `a` and `b`.
    Walk {
        /// One end.
        a: DVec2,
        /// Other end.
        b: DVec2,
        /// Speed (m/s).
        speed: f64,
        /// Phase in `[0, 1)` of the round trip at `t = 0`.
        phase: f64,
    },
}

impl Motion {
    /// Ground position and heading at time `t` (s).
    pub fn at(&self, t: f64) -> (DVec2, f64) {
        match self {
            Motion::Parked { pos, heading } => (*pos, *heading),
            Motion::Drive { route, s0, speed } => {
                let p = route.at(s0 + speed * t);
                (p.pos, p.heading)
            }
            Motion::Walk { a, b, speed, phase } => {
                let len = a.distance(*b).max(1e-9);
                // Triangle wave over one round trip of length 2·len.
                let u = (phase + speed * t / (2.0 * len)).rem_euclid(1.0);
                let f = if u < 0.5 { 2.0 * u } else { 2.0 - 2.0 * u };
                let d = *b - *a;
                (*a + d * f, d.x.atan2(d.y))
            }
        }
    }

    /// True unless parked.
    pub fn moves(&self) -> bool {
        !matches!(self, Motion::Parked { .. })
    }
}

/// A rigid object: parts in its own frame (origin on the ground, +Z forward) and a motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Actor {
    /// Parts in the actor's frame.
    pub parts: Vec<(Shape, u16)>,
    /// Motion over time.
    pub motion: Motion,
    /// Object id shared by all its primitives.
    pub object: u32,
}

impl Actor {
    /// A car whose body and cabin use materials `body` and `cabin`.
    pub fn car(body: u16, cabin: u16, motion: Motion, object: u32) -> Self {
        let hl = CAR_LENGTH * 0.5;
        let hw = CAR_WIDTH * 0.5;
        let body_box = YawBox::from_corners(DVec3::new(-hw, -CAR_BODY_TOP, -hl), DVec3::new(hw, -0.15, hl));
        // The cabin sits slightly behind the middle, narrower than the body.
        let cabin_box = YawBox::from_corners(
            DVec3::new(-hw + 0.1, -CAR_ROOF, -hl + 0.7),
            DVec3::new(hw - 0.1, -CAR_BODY_TOP, hl - 1.3),
        );
        Self { parts: vec![(Shape::Box(body_box), body), (Shape::Box(cabin_box), cabin)], motion, object }
    }

    /// A person (clothes material `body`, skin material `head`).
    pub fn person(body: u16, head: u16, motion: Motion, object: u32) -> Self {
        let torso = VCylinder { x: 0.0, z: 0.0, radius: PERSON_RADIUS, y0: -PERSON_SHOULDER, y1: 0.0 };
        let skull = Ellipsoid { centre: DVec3::new(0.0, -HEAD_CENTRE, 0.0), radii: DVec3::new(0.11, 0.14, 0.12) };
        Self { parts: vec![(Shape::Cylinder(torso), body), (Shape::Ellipsoid(skull), head)], motion, object }
    }

    /// Its primitives in the world at time `t`.
    pub fn place(&self, t: f64, out: &mut Vec<Primitive>) {
        let (pos, heading) = self.motion.at(t);
        let (sin, cos) = heading.sin_cos();
        // Actor frame → world: yaw about +Y then translate, as for camera poses.
        let to_world = |p: DVec3| DVec3::new(cos * p.x + sin * p.z + pos.x, p.y, -sin * p.x + cos * p.z + pos.y);
        for &(shape, material) in &self.parts {
            let shape = match shape {
                Shape::Box(b) => {
                    let c = to_world(b.centre);
                    Shape::Box(YawBox {
                        centre: c,
                        half: b.half,
                        cos: b.cos * cos - b.sin * sin,
                        sin: b.sin * cos + b.cos * sin,
                    })
                }
                Shape::Cylinder(c) => {
                    let p = to_world(DVec3::new(c.x, 0.0, c.z));
                    Shape::Cylinder(VCylinder { x: p.x, z: p.z, ..c })
                }
                // Heads are nearly round: their small X/Z asymmetry is not turned with the body.
                Shape::Ellipsoid(e) => Shape::Ellipsoid(Ellipsoid { centre: to_world(e.centre), ..e }),
                // A mesh turns with the actor; its world bounds are those of its turned box.
                Shape::Mesh(m) => {
                    let (lo, hi) = transformed_bounds(m.lo, m.hi, to_world);
                    Shape::Mesh(MeshInstance {
                        origin: to_world(m.origin),
                        cos: m.cos * cos - m.sin * sin,
                        sin: m.sin * cos + m.cos * sin,
                        lo,
                        hi,
                        ..m
                    })
                }
            };
            out.push(Primitive { shape, material, object: self.object });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walker_goes_back_and_forth() {
        let m = Motion::Walk { a: DVec2::ZERO, b: DVec2::new(10.0, 0.0), speed: 1.0, phase: 0.0 };
        assert!((m.at(5.0).0.x - 5.0).abs() < 1e-9);
        assert!((m.at(15.0).0.x - 5.0).abs() < 1e-9);
        assert!((m.at(20.0).0.x).abs() < 1e-9);
    }

    #[test]
    fn car_faces_its_heading() {
        let car =
            Actor::car(0, 1, Motion::Parked { pos: DVec2::new(5.0, 5.0), heading: std::f64::consts::FRAC_PI_2 }, 3);
        let mut prims = Vec::new();
        car.place(0.0, &mut prims);
        // Facing east, the car is long in X.
        let fp = prims[0].shape.footprint();
        assert!((fp[2] - fp[0] - CAR_LENGTH).abs() < 1e-9, "{fp:?}");
        assert!(prims.iter().all(|p| p.object == 3));
    }
}
