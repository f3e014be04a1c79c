//! Triangle meshes for the tracer (furniture models, terrain-free props): a bounding-volume
//! hierarchy in the mesh's own frame, placed in worlds by [`MeshInstance`](super::primitive::MeshInstance)s.
//!
//! The BVH splits triangles at the median of their centroids along the longest axis of the
//! centroid bounds until at most `LEAF` (4) remain; nodes are stored depth first, so a node's left
//! child is the next node. Intersection is Möller–Trumbore, exact to rounding, and a ray starting
//! inside a closed mesh hits its inside (meshes are not solids).

use super::primitive::Ray;
use glam::{DVec2, DVec3};

/// Triangles per leaf: below about four the extra node tests cost more than the triangles.
const LEAF: usize = 4;

/// A material of a mesh: a base colour and an optional texture of the world's
/// [`super::texture::TextureLibrary`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshMaterial {
    /// Diffuse albedo (linear RGB); multiplies the texture when there is one.
    pub color: [f64; 3],
    /// Texture index, if textured.
    pub texture: Option<u32>,
}

/// One triangle: corners, per-corner texture coordinates and its material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Corners in the mesh frame (metres; X right, Y down, Z forward like the world).
    pub p: [DVec3; 3],
    /// Texture coordinates per corner.
    pub uv: [DVec2; 3],
    /// Index into [`TriMesh::materials`].
    pub material: u16,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: DVec3,
    hi: DVec3,
    /// Leaf: first triangle; inner: index of the right child (the left one follows the node).
    index: u32,
    /// Triangles in a leaf, 0 for an inner node.
    count: u32,
}

/// A mesh with its BVH.
#[derive(Debug, Clone)]
pub struct TriMesh {
    /// Triangles, reordered by the BVH.
    pub triangles: Vec<Triangle>,
    /// Materials.
    pub materials: Vec<MeshMaterial>,
    nodes: Vec<Node>,
}

/// What a ray hit on a mesh, in the mesh frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshHit {
    /// Ray parameter.
    pub t: f64,
    /// Triangle index.
    pub triangle: u32,
}

impl TriMesh {
    /// Builds the BVH over `triangles` (degenerate ones are dropped).
    pub fn new(triangles: Vec<Triangle>, materials: Vec<MeshMaterial>) -> Self {
        let mut triangles: Vec<Triangle> = triangles
            .into_iter()
            .filter(|t| (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).length_squared() > 1e-20)
            .collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF + 1);
        if !triangles.is_empty() {
            let n = triangles.len();
            build(&mut triangles, 0, n, &mut nodes);
        }
        Self { triangles, materials, nodes }
    }

    /// Bounds `(lo, hi)` in the mesh frame (zero for an empty mesh).
    pub fn bounds(&self) -> (DVec3, DVec3) {
        self.nodes.first().map_or((DVec3::ZERO, DVec3::ZERO), |n| (n.lo, n.hi))
    }

    /// The nearest hit with `t ∈ (t_min, t_max)` of a ray in the mesh frame.
    pub fn intersect(&self, ray: &Ray, t_min: f64, t_max: f64) -> Option<MeshHit> {
        let root = self.nodes.first()?;
        let t_root = ray.box_entry(root.lo, root.hi, t_min, t_max)?;
        let mut best: Option<MeshHit> = None;
        let mut t_best = t_max;
        // Nodes to visit with the ray's entry into their box; the nearer child is visited
        // first, so the best hit shrinks early and prunes the farther one.
        let mut stack = [(0u32, 0.0f64); 64];
        stack[0] = (0, t_root);
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (at, t_enter) = stack[top];
            // Hits lie in the open range (t_min, t_best): a box entered at t_best holds none.
            if t_enter >= t_best {
                continue;
            }
            let node = self.nodes[at as usize];
            if node.count > 0 {
                for i in node.index..node.index + node.count {
                    if let Some(t) = hit_triangle(&self.triangles[i as usize], ray, t_min, t_best) {
                        t_best = t;
                        best = Some(MeshHit { t, triangle: i });
                    }
                }
                continue;
            }
            // Depth-first layout: the left child follows its parent. A median split keeps the
            // depth at log2(n / LEAF), far below the stack's 64.
            let child = |i: u32| {
                let c = &self.nodes[i as usize];
                ray.box_entry(c.lo, c.hi, t_min, t_best).map(|t| (i, t))
            };
            match (child(at + 1), child(node.index)) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a.1 <= b.1 { (a, b) } else { (b, a) };
                    stack[top] = far;
                    stack[top + 1] = near;
                    top += 2;
                }
                (Some(only), None) | (None, Some(only)) => {
                    stack[top] = only;
                    top += 1;
                }
                (None, None) => {}
            }
        }
        best
    }

    /// Whether any triangle lies along `ray` within `(t_min, t_max)`: a shadow ray's test,
    /// which stops at the first triangle found instead of searching for the nearest.
    pub fn occludes(&self, ray: &Ray, t_min: f64, t_max: f64) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let at = stack[top];
            let node = self.nodes[at as usize];
            if ray.box_entry(node.lo, node.hi, t_min, t_max).is_none() {
                continue;
            }
            if node.count > 0 {
                let tris = &self.triangles[node.index as usize..(node.index + node.count) as usize];
                if tris.iter().any(|t| hit_triangle(t, ray, t_min, t_max).is_some()) {
                    return true;
                }
            } else {
                stack[top] = node.index;
                stack[top + 1] = at + 1;
                top += 2;
            }
        }
        false
    }

    /// Unit geometric normal of `triangle` (mesh frame, by the corners' winding), the texture
    /// coordinate at mesh-frame point `p` on it, and its material.
    pub fn surface(&self, triangle: u32, p: DVec3) -> (DVec3, DVec2, MeshMaterial) {
        let t = &self.triangles[triangle as usize];
        let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
        let n = e1.cross(e2);
        // Barycentric coordinates of p by areas.
        // p = p0 + b1·e1 + b2·e2 ⇒ b1 = (q × e2)·n / |n|², b2 = (e1 × q)·n / |n|².
        let inv = 1.0 / n.length_squared();
        let q = p - t.p[0];
        let b1 = q.cross(e2).dot(n) * inv;
        let b2 = e1.cross(q).dot(n) * inv;
        let uv = t.uv[0] * (1.0 - b1 - b2) + t.uv[1] * b1 + t.uv[2] * b2;
        let material = self
            .materials
            .get(usize::from(t.material))
            .copied()
            .unwrap_or(MeshMaterial { color: [0.5; 3], texture: None });
        (n.normalize(), uv, material)
    }

    /// Texture-coordinate units per metre of `triangle` (the square root of the ratio of its
    /// areas in texture and mesh space), so a footprint in metres becomes one in texture units.
    pub fn uv_per_metre(&self, triangle: u32) -> f64 {
        let t = &self.triangles[triangle as usize];
        let area = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).length();
        let (a, b) = (t.uv[1] - t.uv[0], t.uv[2] - t.uv[0]);
        let uv_area = (a.x * b.y - a.y * b.x).abs();
        if area > 0.0 { (uv_area / area).sqrt() } else { 0.0 }
    }
}

fn build(tris: &mut [Triangle], start: usize, end: usize, nodes: &mut Vec<Node>) -> u32 {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let (mut clo, mut chi) = (lo, hi);
    for t in &tris[start..end] {
        for p in t.p {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let c = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
        clo = clo.min(c);
        chi = chi.max(c);
    }
    let me = nodes.len() as u32;
    nodes.push(Node { lo, hi, index: start as u32, count: (end - start) as u32 });
    let ext = chi - clo;
    if end - start <= LEAF || ext.max_element() <= 0.0 {
        return me;
    }
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = start + (end - start) / 2;
    tris[start..end].select_nth_unstable_by(mid - start, |a, b| {
        let ca = a.p[0][axis] + a.p[1][axis] + a.p[2][axis];
        let cb = b.p[0][axis] + b.p[1][axis] + b.p[2][axis];
        ca.total_cmp(&cb)
    });
    build(tris, start, mid, nodes);
    let right = build(tris, mid, end, nodes);
    nodes[me as usize] = Node { lo, hi, index: right, count: 0 };
    me
}

/// Barycentric slack of [`hit_triangle`]: a ray through the edge two triangles share can
/// round outside both, leaving a pinhole; accepting 1e-9 beyond each edge closes it (an
/// overlap of nanometres, where the nearer hit wins anyway).
const EDGE_EPS: f64 = 1e-9;

/// Möller–Trumbore: the hit parameter of `ray` on `t` within `(t_min, t_max)`, both sides.
fn hit_triangle(t: &Triangle, ray: &Ray, t_min: f64, t_max: f64) -> Option<f64> {
    let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
    let pv = ray.dir.cross(e2);
    let det = e1.dot(pv);
    if det.abs() < 1e-18 {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - t.p[0];
    let u = s.dot(pv) * inv;
    if !(-EDGE_EPS..=1.0 + EDGE_EPS).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.dir.dot(q) * inv;
    if v < -EDGE_EPS || u + v > 1.0 + EDGE_EPS {
        return None;
    }
    let d = e2.dot(q) * inv;
    (d > t_min && d < t_max).then_some(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> TriMesh {
        // A 2 m × 2 m square in the plane z = 5, facing −Z.
        let p = |x: f64, y: f64| DVec3::new(x, y, 5.0);
        let uv = [DVec2::ZERO, DVec2::X, DVec2::ONE];
        TriMesh::new(
            vec![
                Triangle { p: [p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0)], uv, material: 0 },
                Triangle { p: [p(-1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)], uv, material: 0 },
            ],
            vec![MeshMaterial { color: [0.5; 3], texture: None }],
        )
    }

    #[test]
    fn rays_hit_both_sides_and_miss_outside() {
        let m = quad();
        let hit = m.intersect(&Ray::new(DVec3::ZERO, DVec3::Z), 0.0, 100.0).unwrap();
        assert!((hit.t - 5.0).abs() < 1e-12);
        let back = m.intersect(&Ray::new(DVec3::new(0.2, 0.3, 9.0), DVec3::NEG_Z), 0.0, 100.0).unwrap();
        assert!((back.t - 4.0).abs() < 1e-12);
        assert!(m.intersect(&Ray::new(DVec3::new(1.5, 0.0, 0.0), DVec3::Z), 0.0, 100.0).is_none());
        assert!(m.intersect(&Ray::new(DVec3::ZERO, DVec3::Z), 0.0, 4.9).is_none());
        let (n, uv, _) = m.surface(hit.triangle, DVec3::new(0.0, 0.0, 5.0));
        assert!((n.z.abs() - 1.0).abs() < 1e-12);
        assert!(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0);
    }

    #[test]
    fn bvh_matches_brute_force_on_many_triangles() {
        let mut rng = crate::rng::Rng::new(5);
        let mut tris = Vec::new();
        for _ in 0..500 {
            let c = DVec3::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
            let mut corner = || c + DVec3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(-0.5, 0.5));
            tris.push(Triangle { p: [corner(), corner(), corner()], uv: [DVec2::ZERO; 3], material: 0 });
        }
        let m = TriMesh::new(tris.clone(), Vec::new());
        for k in 0..300 {
            let a = k as f64 * 0.37;
            let ray = Ray::new(DVec3::new(0.1, 0.2, -9.0), DVec3::new(a.sin() * 0.5, a.cos() * 0.4, 1.0));
            let fast = m.intersect(&ray, 0.0, f64::INFINITY).map(|h| h.t);
            let slow = tris
                .iter()
                .filter_map(|t| hit_triangle(t, &ray, 0.0, f64::INFINITY))
                .fold(None, |b: Option<f64>, t| Some(b.map_or(t, |b| b.min(t))));
            assert_eq!(fast, slow, "ray {k}");
            // The shadow-ray test agrees, over the whole ray and up to just before the hit.
            assert_eq!(m.occludes(&ray, 0.0, f64::INFINITY), slow.is_some(), "ray {k}");
            if let Some(t) = slow {
                assert!(!m.occludes(&ray, 0.0, t * (1.0 - 1e-9)) && m.occludes(&ray, 0.0, t * (1.0 + 1e-9)), "ray {k}");
            }
        }
    }
}
