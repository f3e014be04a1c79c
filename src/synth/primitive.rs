//! Analytic shapes of the synthetic towns and their ray intersections.
//!
//! World frame (see [`crate::synth`]): X east, **Y down**, Z north; the ground is `Y = 0`, so a
//! height `H` above the ground is `Y = −H`. Every shape is one of three analytic primitives:
//! yawed boxes (buildings, cars, sidewalks, fences), vertical cylinders (poles, trunks, people)
//! and axis-aligned ellipsoids (tree crowns, heads) — or an instance of a triangle mesh
//! ([`super::trimesh`]: furniture models), yawed and scaled.

use super::trimesh::{MeshMaterial, TriMesh};
use glam::DVec3;
use std::sync::Arc;

/// A ray `o + t·dir` (`dir` need not be unit length; `t` is measured in units of `dir`).
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    /// Origin, world frame.
    pub origin: DVec3,
    /// Direction, world frame.
    pub dir: DVec3,
    /// Componentwise `1/dir` (±∞ for zero components), for slab tests.
    pub inv_dir: DVec3,
}

impl Ray {
    /// A ray from `origin` along `dir`.
    pub fn new(origin: DVec3, dir: DVec3) -> Self {
        Self { origin, dir, inv_dir: DVec3::ONE / dir }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.dir * t
    }

    /// Where the ray enters the box `[lo, hi]` within `[t_min, t_max]`, if it meets it there
    /// (the slab test: `t` between the largest near-plane and the smallest far-plane parameter).
    /// A NaN (0·∞ for a ray in a face's plane) is ignored by min/max.
    pub fn box_entry(&self, lo: DVec3, hi: DVec3, t_min: f64, t_max: f64) -> Option<f64> {
        let a = (lo - self.origin) * self.inv_dir;
        let b = (hi - self.origin) * self.inv_dir;
        let t0 = a.min(b).max_element().max(t_min);
        let t1 = a.max(b).min_element().min(t_max);
        (t0 <= t1).then_some(t0)
    }
}

/// The surface around a hit point, in the terms textures use.
#[derive(Debug, Clone, Copy)]
pub struct Surface {
    /// Outward unit normal, world frame.
    pub normal: DVec3,
    /// Horizontal surface coordinate in metres (along a wall, or world X on a top face).
    pub u: f64,
    /// Vertical surface coordinate in metres (height above the ground on walls, world Z on a
    /// top face).
    pub v: f64,
    /// Width of the face along `u` in metres (lets facades centre their window columns).
    pub width: f64,
    /// True for upward-facing faces (roofs, sidewalk tops).
    pub top: bool,
    /// On a mesh: the triangle's material and texture units per metre (`u`, `v` are then
    /// texture coordinates, not metres).
    pub mesh: Option<(MeshMaterial, f64)>,
}

/// A box of half extents `half` about `centre`, turned by `yaw` about +Y (positive yaw turns
/// the box's +Z axis towards +X, as [`crate::camera::Pose::from_yaw_pitch_roll`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawBox {
    /// Centre, world frame.
    pub centre: DVec3,
    /// Half extents along the box's own axes.
    pub half: DVec3,
    /// `cos(yaw)`.
    pub cos: f64,
    /// `sin(yaw)`.
    pub sin: f64,
}

/// A vertical cylinder: axis parallel to Y through `(x, z)`, spanning `y0 ≤ Y ≤ y1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VCylinder {
    /// Axis X.
    pub x: f64,
    /// Axis Z.
    pub z: f64,
    /// Radius (m).
    pub radius: f64,
    /// Top (smaller Y, since Y is down).
    pub y0: f64,
    /// Bottom.
    pub y1: f64,
}

/// An axis-aligned ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Centre.
    pub centre: DVec3,
    /// Semi-axes along X, Y, Z.
    pub radii: DVec3,
}

/// A triangle mesh of the world's mesh table placed in the world: a point `q` of the mesh
/// frame is at `origin + R(yaw)·(scale ⊙ q)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshInstance {
    /// Index into the world's meshes.
    pub mesh: u32,
    /// World position of the mesh frame's origin.
    pub origin: DVec3,
    /// Per-axis scale, mesh units → metres.
    pub scale: DVec3,
    /// `cos(yaw)`.
    pub cos: f64,
    /// `sin(yaw)`.
    pub sin: f64,
    /// World bounds (lowest corner).
    pub lo: DVec3,
    /// World bounds (highest corner).
    pub hi: DVec3,
}

impl MeshInstance {
    /// Places `mesh` (index `id`) with its mesh-frame point `anchor` at world `at`, scaled and
    /// yawed (radians, as [`YawBox::new`]).
    pub fn new(id: u32, mesh: &TriMesh, scale: DVec3, yaw: f64, anchor: DVec3, at: DVec3) -> Self {
        let (sin, cos) = yaw.sin_cos();
        let mut inst = Self { mesh: id, origin: DVec3::ZERO, scale, cos, sin, lo: DVec3::ZERO, hi: DVec3::ZERO };
        inst.origin = at - inst.rotate(anchor * scale);
        let (lo, hi) = mesh.bounds();
        (inst.lo, inst.hi) = transformed_bounds(lo, hi, |c| inst.origin + inst.rotate(c * scale));
        inst
    }

    /// Mesh-frame direction scaled → world: yaw about +Y.
    fn rotate(&self, v: DVec3) -> DVec3 {
        DVec3::new(self.cos * v.x + self.sin * v.z, v.y, -self.sin * v.x + self.cos * v.z)
    }

    fn unrotate(&self, v: DVec3) -> DVec3 {
        DVec3::new(self.cos * v.x - self.sin * v.z, v.y, self.sin * v.x + self.cos * v.z)
    }

    /// Whether the ray meets the instance's world bounding box for some `t ∈ [t_min, t_max]`.
    pub fn bounds_meet(&self, ray: &Ray, t_min: f64, t_max: f64) -> bool {
        ray.box_entry(self.lo, self.hi, t_min, t_max).is_some()
    }

    /// The ray in the mesh frame (same parameter `t`).
    pub fn local_ray(&self, ray: &Ray) -> Ray {
        Ray::new(self.unrotate(ray.origin - self.origin) / self.scale, self.unrotate(ray.dir) / self.scale)
    }

    /// World point → mesh frame.
    pub fn local_point(&self, p: DVec3) -> DVec3 {
        self.unrotate(p - self.origin) / self.scale
    }

    /// Mesh-frame normal → unit world normal (inverse transpose of the scale).
    pub fn world_normal(&self, n: DVec3) -> DVec3 {
        self.rotate(n / self.scale).normalize()
    }
}

/// The axis-aligned bounds of the box `[lo, hi]` mapped by `to_world` (exact for affine maps:
/// the bounds of its eight mapped corners).
pub fn transformed_bounds(lo: DVec3, hi: DVec3, to_world: impl Fn(DVec3) -> DVec3) -> (DVec3, DVec3) {
    let (mut wlo, mut whi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for k in 0..8 {
        let c = DVec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        let w = to_world(c);
        wlo = wlo.min(w);
        whi = whi.max(w);
    }
    (wlo, whi)
}

/// One analytic shape or mesh instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Yawed box.
    Box(YawBox),
    /// Vertical cylinder.
    Cylinder(VCylinder),
    /// Ellipsoid.
    Ellipsoid(Ellipsoid),
    /// A placed triangle mesh.
    Mesh(MeshInstance),
}

/// A shape with its material and the object it belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    /// Geometry.
    pub shape: Shape,
    /// Index into the town's material table.
    pub material: u16,
    /// Object id (0 is the ground); all parts of one car or person share an id.
    pub object: u32,
}

/// Axis-aligned bounds in the ground plane: `(x_min, z_min, x_max, z_max)`.
pub type Footprint = [f64; 4];

impl YawBox {
    /// An axis-aligned box between two corners.
    pub fn from_corners(a: DVec3, b: DVec3) -> Self {
        Self::new((a + b) * 0.5, (b - a).abs() * 0.5, 0.0)
    }

    /// A box with the given centre, half extents and yaw (radians).
    pub fn new(centre: DVec3, half: DVec3, yaw: f64) -> Self {
        let (sin, cos) = yaw.sin_cos();
        Self { centre, half, cos, sin }
    }

    /// World → box frame.
    fn to_local(self, v: DVec3) -> DVec3 {
        DVec3::new(self.cos * v.x - self.sin * v.z, v.y, self.sin * v.x + self.cos * v.z)
    }

    /// Box frame → world (vectors).
    fn to_world(self, v: DVec3) -> DVec3 {
        DVec3::new(self.cos * v.x + self.sin * v.z, v.y, -self.sin * v.x + self.cos * v.z)
    }
}

impl Shape {
    /// Its footprint on the ground plane (for the acceleration grid).
    pub fn footprint(&self) -> Footprint {
        match *self {
            Shape::Box(b) => {
                let ex = b.half.x * b.cos.abs() + b.half.z * b.sin.abs();
                let ez = b.half.x * b.sin.abs() + b.half.z * b.cos.abs();
                [b.centre.x - ex, b.centre.z - ez, b.centre.x + ex, b.centre.z + ez]
            }
            Shape::Cylinder(c) => [c.x - c.radius, c.z - c.radius, c.x + c.radius, c.z + c.radius],
            Shape::Ellipsoid(e) => {
                [e.centre.x - e.radii.x, e.centre.z - e.radii.z, e.centre.x + e.radii.x, e.centre.z + e.radii.z]
            }
            Shape::Mesh(m) => [m.lo.x, m.lo.z, m.hi.x, m.hi.z],
        }
    }

    /// Smallest world Y (the highest point).
    pub fn top_y(&self) -> f64 {
        match *self {
            Shape::Box(b) => b.centre.y - b.half.y,
            Shape::Cylinder(c) => c.y0,
            Shape::Ellipsoid(e) => e.centre.y - e.radii.y,
            Shape::Mesh(m) => m.lo.y,
        }
    }

    /// `(smallest, largest)` world Y of the shape (its highest and lowest points).
    pub fn y_range(&self) -> (f64, f64) {
        let bottom = match *self {
            Shape::Box(b) => {
                // A yawed box's Y extent does not depend on the yaw.
                b.centre.y + b.half.y
            }
            Shape::Cylinder(c) => c.y1,
            Shape::Ellipsoid(e) => e.centre.y + e.radii.y,
            Shape::Mesh(m) => m.hi.y,
        };
        (self.top_y(), bottom)
    }

    /// The nearest intersection with `t ∈ (t_min, t_max)`: `(t, face)`, where `face` tells
    /// [`Shape::surface`] which face (or mesh triangle) was hit. A ray starting inside an
    /// analytic shape does not hit it. `meshes` is the world's mesh table.
    pub fn intersect(&self, ray: &Ray, t_min: f64, t_max: f64, meshes: &[Arc<TriMesh>]) -> Option<(f64, u32)> {
        match self {
            Shape::Box(b) => intersect_box(b, ray, t_min, t_max).map(|(t, f)| (t, u32::from(f))),
            Shape::Cylinder(c) => intersect_cylinder(c, ray, t_min, t_max).map(|(t, f)| (t, u32::from(f))),
            Shape::Ellipsoid(e) => intersect_ellipsoid(e, ray, t_min, t_max).map(|(t, f)| (t, u32::from(f))),
            Shape::Mesh(m) => {
                let mesh = meshes.get(m.mesh as usize)?;
                if !m.bounds_meet(ray, t_min, t_max) {
                    return None;
                }
                mesh.intersect(&m.local_ray(ray), t_min, t_max).map(|h| (h.t, h.triangle))
            }
        }
    }

    /// Whether the shape lies along `ray` within `(t_min, t_max)` (a shadow ray's test: meshes
    /// stop at the first triangle found, [`TriMesh::occludes`]).
    pub fn occludes(&self, ray: &Ray, t_min: f64, t_max: f64, meshes: &[Arc<TriMesh>]) -> bool {
        match self {
            Shape::Mesh(m) => {
                let Some(mesh) = meshes.get(m.mesh as usize) else { return false };
                m.bounds_meet(ray, t_min, t_max) && mesh.occludes(&m.local_ray(ray), t_min, t_max)
            }
            _ => self.intersect(ray, t_min, t_max, meshes).is_some(),
        }
    }

    /// Surface frame at the hit point `p` on `face`; the normal faces the ray's side for
    /// meshes (`towards` is the ray direction).
    pub fn surface(&self, p: DVec3, face: u32, meshes: &[Arc<TriMesh>], towards: DVec3) -> Surface {
        let face8 = face.min(255) as u8;
        match self {
            Shape::Mesh(m) => {
                let mesh = &meshes[m.mesh as usize];
                let (n, uv, mat) = mesh.surface(face, m.local_point(p));
                let mut normal = m.world_normal(n);
                if normal.dot(towards) > 0.0 {
                    normal = -normal;
                }
                // Texture units per metre: the mesh's ratio over the instance's mean scale.
                let s = (m.scale.x * m.scale.y * m.scale.z).abs().cbrt().max(1e-12);
                Surface {
                    normal,
                    u: uv.x,
                    v: uv.y,
                    width: 0.0,
                    top: normal.y < -0.7,
                    mesh: Some((mat, mesh.uv_per_metre(face) / s)),
                }
            }
            _ => self.analytic_surface(p, face8),
        }
    }

    fn analytic_surface(&self, p: DVec3, face: u8) -> Surface {
        match self {
            Shape::Mesh(_) => unreachable!("meshes are handled by Shape::surface"),
            Shape::Box(b) => box_surface(b, p, face),
            Shape::Cylinder(c) => {
                if face == 1 {
                    top_surface(p)
                } else {
                    let n = DVec3::new(p.x - c.x, 0.0, p.z - c.z) / c.radius;
                    let angle = n.x.atan2(n.z) + std::f64::consts::PI;
                    Surface { normal: n, u: angle * c.radius, v: -p.y, width: 0.0, top: false, mesh: None }
                }
            }
            Shape::Ellipsoid(e) => {
                let q = (p - e.centre) / (e.radii * e.radii);
                // A fixed shear of the world position gives the crown a 2D noise domain that
                // varies over the whole surface.
                Surface {
                    normal: q.normalize(),
                    u: p.x + 0.7 * p.y,
                    v: p.z - 0.4 * p.y,
                    width: 0.0,
                    top: false,
                    mesh: None,
                }
            }
        }
    }
}

fn top_surface(p: DVec3) -> Surface {
    Surface { normal: DVec3::NEG_Y, u: p.x, v: p.z, width: 0.0, top: true, mesh: None }
}

fn intersect_box(b: &YawBox, ray: &Ray, t_min: f64, t_max: f64) -> Option<(f64, u8)> {
    let o = b.to_local(ray.origin - b.centre);
    let d = b.to_local(ray.dir);
    let (mut t0, mut t1, mut face) = (f64::NEG_INFINITY, f64::INFINITY, 0u8);
    for axis in 0..3 {
        let (oa, da, ha) = (o[axis], d[axis], b.half[axis]);
        let inv = 1.0 / da;
        let (mut near, mut far) = ((-ha - oa) * inv, (ha - oa) * inv);
        // Entering through the −axis face when moving towards +axis.
        let mut f = 2 * axis as u8;
        if near > far {
            std::mem::swap(&mut near, &mut far);
            f += 1;
        }
        if near > t0 {
            t0 = near;
            face = f;
        }
        t1 = t1.min(far);
    }
    (t0 <= t1 && t0 > t_min && t0 < t_max).then_some((t0, face))
}

/// Faces: 0 −X, 1 +X, 2 −Y (top, since Y is down), 3 +Y, 4 −Z, 5 +Z (box frame).
fn box_surface(b: &YawBox, p: DVec3, face: u8) -> Surface {
    let l = b.to_local(p - b.centre);
    let axis = usize::from(face / 2);
    let mut n_local = DVec3::ZERO;
    n_local[axis] = if face.is_multiple_of(2) { -1.0 } else { 1.0 };
    let normal = b.to_world(n_local);
    match axis {
        0 => Surface { normal, u: l.z + b.half.z, v: -p.y, width: 2.0 * b.half.z, top: false, mesh: None },
        2 => Surface { normal, u: l.x + b.half.x, v: -p.y, width: 2.0 * b.half.x, top: false, mesh: None },
        _ => Surface { normal, u: p.x, v: p.z, width: 0.0, top: face == 2, mesh: None },
    }
}

fn intersect_cylinder(c: &VCylinder, ray: &Ray, t_min: f64, t_max: f64) -> Option<(f64, u8)> {
    let (ox, oz) = (ray.origin.x - c.x, ray.origin.z - c.z);
    let (dx, dz) = (ray.dir.x, ray.dir.z);
    let a = dx * dx + dz * dz;
    let mut best: Option<(f64, u8)> = None;
    if a > 0.0 {
        let bq = ox * dx + oz * dz;
        let cq = ox * ox + oz * oz - c.radius * c.radius;
        let disc = bq * bq - a * cq;
        if disc >= 0.0 && cq > 0.0 {
            let t = (-bq - disc.sqrt()) / a;
            let y = ray.origin.y + t * ray.dir.y;
            if t > t_min && t < t_max && y >= c.y0 && y <= c.y1 {
                best = Some((t, 0));
            }
        }
    }
    // Top cap (the bottom stands on the ground and is never seen).
    if ray.dir.y > 0.0 && ray.origin.y < c.y0 {
        let t = (c.y0 - ray.origin.y) / ray.dir.y;
        let (x, z) = (ox + t * dx, oz + t * dz);
        if t > t_min && t < best.map_or(t_max, |b| b.0) && x * x + z * z <= c.radius * c.radius {
            best = Some((t, 1));
        }
    }
    best
}

fn intersect_ellipsoid(e: &Ellipsoid, ray: &Ray, t_min: f64, t_max: f64) -> Option<(f64, u8)> {
    let o = (ray.origin - e.centre) / e.radii;
    let d = ray.dir / e.radii;
    let a = d.length_squared();
    let b = o.dot(d);
    let c = o.length_squared() - 1.0;
    let disc = b * b - a * c;
    if disc < 0.0 || c <= 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    (t > t_min && t < t_max).then_some((t, 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
        Ray::new(DVec3::from(o), DVec3::from(d))
    }

    #[test]
    fn box_hit_distance_face_and_inside_origin() {
        let b = Shape::Box(YawBox::from_corners(DVec3::new(2.0, -3.0, -1.0), DVec3::new(4.0, 0.0, 1.0)));
        let (t, face) = b.intersect(&ray([0.0, -1.0, 0.0], [1.0, 0.0, 0.0]), 0.0, 100.0, &[]).unwrap();
        assert!((t - 2.0).abs() < 1e-12);
        let s = b.surface(DVec3::new(2.0, -1.0, 0.0), face, &[], DVec3::X);
        assert!((s.normal - DVec3::NEG_X).length() < 1e-12 && (s.v - 1.0).abs() < 1e-12);
        assert!(b.intersect(&ray([3.0, -1.0, 0.0], [1.0, 0.0, 0.0]), 0.0, 100.0, &[]).is_none());
        assert!(b.intersect(&ray([0.0, -1.0, 0.0], [1.0, 0.0, 0.0]), 0.0, 1.5, &[]).is_none());
    }

    #[test]
    fn yawed_box_footprint_and_normal() {
        let b = YawBox::new(DVec3::ZERO, DVec3::new(1.0, 1.0, 2.0), std::f64::consts::FRAC_PI_2);
        let fp = Shape::Box(b).footprint();
        assert!((fp[0] + 2.0).abs() < 1e-12 && (fp[3] - 1.0).abs() < 1e-12);
        let (t, face) = Shape::Box(b).intersect(&ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), 0.0, 9.0, &[]).unwrap();
        assert!((t - 3.0).abs() < 1e-12);
        assert!(
            (Shape::Box(b).surface(DVec3::new(2.0, 0.0, 0.0), face, &[], DVec3::NEG_X).normal - DVec3::X).length()
                < 1e-12
        );
    }

    #[test]
    fn cylinder_side_cap_and_miss() {
        let c = Shape::Cylinder(VCylinder { x: 0.0, z: 5.0, radius: 1.0, y0: -4.0, y1: 0.0 });
        let (t, _) = c.intersect(&ray([0.0, -2.0, 0.0], [0.0, 0.0, 1.0]), 0.0, 99.0, &[]).unwrap();
        assert!((t - 4.0).abs() < 1e-12);
        let (t, face) = c.intersect(&ray([0.0, -6.0, 5.0], [0.0, 1.0, 0.0]), 0.0, 99.0, &[]).unwrap();
        assert!((t - 2.0).abs() < 1e-12 && face == 1);
        assert!(c.intersect(&ray([0.0, -5.0, 0.0], [0.0, 0.0, 1.0]), 0.0, 99.0, &[]).is_none());
    }

    #[test]
    fn ellipsoid_hit() {
        let e = Shape::Ellipsoid(Ellipsoid { centre: DVec3::new(0.0, 0.0, 10.0), radii: DVec3::new(1.0, 2.0, 3.0) });
        let (t, _) = e.intersect(&ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]), 0.0, 99.0, &[]).unwrap();
        assert!((t - 7.0).abs() < 1e-9);
        let s = e.surface(DVec3::new(0.0, 0.0, 7.0), 0, &[], DVec3::Z);
        assert!((s.normal - DVec3::NEG_Z).length() < 1e-9);
    }
}
