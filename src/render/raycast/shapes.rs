//! Analytic primitives and their exact ray intersections.
//!
//! Every intersection takes a ray `o + t·d` with **unit** `d` and returns the nearest
//! `t > T_MIN` together with surface coordinates `(u, v)` in scene units, which textures are
//! defined on. Solids (boxes, spheres) are hit on the outside from outside and on the inside
//! from inside, so a box doubles as a room.

use glam::{DVec2, DVec3};

/// Hits closer than this (scene units) are ignored, so a ray starting on a surface does not hit
/// it again through rounding; far below any scene feature in metres.
pub(super) const T_MIN: f64 = 1e-9;
/// Rays more parallel than this to a plane (|cos| of the angle to its normal) miss it: the
/// hit would lie beyond any finite scene (1e-12 is a picometre at a metre).
const PARALLEL_EPS: f64 = 1e-12;

/// A surface: the geometry of one scene object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// The infinite plane `n·p = offset` (`n` unit). Surface coordinates along two fixed
    /// tangents.
    Plane {
        /// Unit normal.
        normal: DVec3,
        /// Signed distance of the plane from the origin along `normal`.
        offset: f64,
    },
    /// The parallelogram `centre + a·half_u + b·half_v`, `|a|, |b| ≤ 1`; `half_u ⟂ half_v`.
    /// Surface coordinates `(u, v)` measured from the centre along the two axes.
    Rect {
        /// Centre.
        centre: DVec3,
        /// Half of the first edge.
        half_u: DVec3,
        /// Half of the second edge (perpendicular to the first).
        half_v: DVec3,
    },
    /// A solid axis-aligned box. Surface coordinates on a face are the other two coordinates
    /// (faces ⟂ X: `(z, y)`, ⟂ Y: `(x, z)`, ⟂ Z: `(x, y)`).
    Cuboid {
        /// Minimum corner.
        min: DVec3,
        /// Maximum corner.
        max: DVec3,
    },
    /// A solid sphere; surface coordinates `(R·longitude, R·latitude)` about its centre with
    /// longitude `atan2(X, Z)` and latitude `asin(Y/R)`.
    Sphere {
        /// Centre.
        centre: DVec3,
        /// Radius.
        radius: f64,
    },
    /// An infinite open vertical tube `(X − cx)² + (Z − cz)² = R²` (the wall of a cylindrical
    /// room); surface coordinates `(R·atan2(X − cx, Z − cz), Y)`.
    Tube {
        /// Axis position `(cx, cz)`.
        centre: DVec2,
        /// Radius.
        radius: f64,
    },
}

/// The nearest positive root of the interval `[t0, t1]` a ray spends inside a solid.
fn first_positive(t0: f64, t1: f64) -> Option<f64> {
    if t0 > t1 {
        None
    } else if t0 > T_MIN {
        Some(t0)
    } else if t1 > T_MIN {
        Some(t1)
    } else {
        None
    }
}

/// Two unit tangents spanning the plane with unit normal `n`.
fn tangents(n: DVec3) -> (DVec3, DVec3) {
    // Cross with whichever axis is least parallel to n, so the tangent never degenerates.
    let helper = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Z };
    let t1 = n.cross(helper).normalize();
    (t1, n.cross(t1))
}

impl Shape {
    /// Nearest hit `(t, (u, v))` of the ray `origin + t·dir` (unit `dir`), if any.
    pub fn intersect(&self, origin: DVec3, dir: DVec3) -> Option<(f64, DVec2)> {
        match *self {
            Self::Plane { normal, offset } => {
                let t = plane_t(normal, offset, origin, dir)?;
                let p = origin + dir * t;
                let (t1, t2) = tangents(normal);
                Some((t, DVec2::new(p.dot(t1), p.dot(t2))))
            }
            Self::Rect { centre, half_u, half_v } => {
                let normal = half_u.cross(half_v).normalize();
                let t = plane_t(normal, normal.dot(centre), origin, dir)?;
                let q = origin + dir * t - centre;
                let (lu, lv) = (half_u.length(), half_v.length());
                let (u, v) = (q.dot(half_u) / lu, q.dot(half_v) / lv);
                (u.abs() <= lu && v.abs() <= lv).then_some((t, DVec2::new(u, v)))
            }
            Self::Cuboid { min, max } => {
                let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                let (mut axis0, mut axis1) = (0, 0);
                for k in 0..3 {
                    let inv = 1.0 / dir[k];
                    let (a, b) = ((min[k] - origin[k]) * inv, (max[k] - origin[k]) * inv);
                    let (a, b) = if a <= b { (a, b) } else { (b, a) };
                    if a > t0 {
                        (t0, axis0) = (a, k);
                    }
                    if b < t1 {
                        (t1, axis1) = (b, k);
                    }
                }
                let t = first_positive(t0, t1)?;
                let axis = if t == t0 { axis0 } else { axis1 };
                let p = origin + dir * t;
                Some((
                    t,
                    match axis {
                        0 => DVec2::new(p.z, p.y),
                        1 => DVec2::new(p.x, p.z),
                        _ => DVec2::new(p.x, p.y),
                    },
                ))
            }
            Self::Sphere { centre, radius } => {
                let oc = origin - centre;
                let b = oc.dot(dir);
                let disc = b * b - (oc.length_squared() - radius * radius);
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t = first_positive(-b - s, -b + s)?;
                let n = (origin + dir * t - centre) / radius;
                Some((t, DVec2::new(n.x.atan2(n.z), n.y.clamp(-1.0, 1.0).asin()) * radius))
            }
            Self::Tube { centre, radius } => {
                let (ox, oz) = (origin.x - centre.x, origin.z - centre.y);
                let a = dir.x * dir.x + dir.z * dir.z;
                if a < PARALLEL_EPS {
                    return None;
                }
                let b = ox * dir.x + oz * dir.z;
                let disc = b * b - a * (ox * ox + oz * oz - radius * radius);
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t = first_positive((-b - s) / a, (-b + s) / a)?;
                let p = origin + dir * t;
                let angle = (p.x - centre.x).atan2(p.z - centre.y);
                Some((t, DVec2::new(radius * angle, p.y)))
            }
        }
    }
}

/// `t` where the ray meets the plane `n·p = offset`, if ahead of the origin.
fn plane_t(normal: DVec3, offset: f64, origin: DVec3, dir: DVec3) -> Option<f64> {
    let denom = normal.dot(dir);
    if denom.abs() < PARALLEL_EPS {
        return None;
    }
    let t = (offset - normal.dot(origin)) / denom;
    (t > T_MIN).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solids_are_hit_from_outside_and_inside() {
        let s = Shape::Sphere { centre: DVec3::new(0.0, 0.0, 5.0), radius: 1.0 };
        assert!((s.intersect(DVec3::ZERO, DVec3::Z).unwrap().0 - 4.0).abs() < 1e-12);
        assert!((s.intersect(DVec3::new(0.0, 0.0, 5.0), DVec3::Z).unwrap().0 - 1.0).abs() < 1e-12);
        assert!(s.intersect(DVec3::ZERO, -DVec3::Z).is_none());
        let b = Shape::Cuboid { min: DVec3::new(-1.0, -2.0, -3.0), max: DVec3::new(4.0, 5.0, 6.0) };
        let (t, uv) = b.intersect(DVec3::ZERO, DVec3::X).unwrap();
        assert!((t - 4.0).abs() < 1e-12 && uv == DVec2::ZERO);
        assert!((b.intersect(DVec3::ZERO, -DVec3::Z).unwrap().0 - 3.0).abs() < 1e-12);
        let outside = DVec3::new(0.0, 0.0, -10.0);
        assert!((b.intersect(outside, DVec3::Z).unwrap().0 - 7.0).abs() < 1e-12);
    }

    #[test]
    fn planes_rects_and_tubes() {
        let floor = Shape::Plane { normal: DVec3::Y, offset: 1.6 };
        let d = DVec3::new(0.0, 1.0, 1.0).normalize();
        assert!((floor.intersect(DVec3::ZERO, d).unwrap().0 - 1.6 * 2f64.sqrt()).abs() < 1e-12);
        assert!(floor.intersect(DVec3::ZERO, -d).is_none());
        assert!(floor.intersect(DVec3::ZERO, DVec3::X).is_none());
        let r = Shape::Rect { centre: DVec3::new(0.0, 0.0, 2.0), half_u: DVec3::X, half_v: DVec3::Y };
        assert!(r.intersect(DVec3::ZERO, DVec3::Z).is_some());
        assert!(r.intersect(DVec3::ZERO, DVec3::new(0.6, 0.0, 1.0).normalize()).is_none());
        let t = Shape::Tube { centre: DVec2::ZERO, radius: 2.0 };
        let dir = DVec3::new(1.0, -3.0, 1.0).normalize();
        let (tt, uv) = t.intersect(DVec3::ZERO, dir).unwrap();
        let p = dir * tt;
        assert!((p.x.hypot(p.z) - 2.0).abs() < 1e-12 && (uv.y - p.y).abs() < 1e-12);
        assert!(t.intersect(DVec3::ZERO, DVec3::Y).is_none());
    }
}
