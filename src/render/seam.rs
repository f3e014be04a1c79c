//! Which triangles can cross the ±180° seam of a panorama or ODS image.
//!
//! A triangle whose longitudes (seen from the view centre, widened by the largest ODS eye
//! shift `asin(r/ρ)`) stay inside `(−π, π)` is drawn directly; the rest — near the seam, or
//! winding around the vertical axis — go to the vertex-pulling seam pass (`vs_ods_seam`), which
//! unwraps them and draws them shifted by −2π, 0 and +2π.

use crate::camera::{Pose, wrap_angle};
use crate::mesh::Mesh;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

/// The mesh's triangles split for one view centre.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct SeamSplit {
    /// Indices of triangles that stay inside the image (three per triangle).
    pub direct: Vec<u32>,
    /// Indices of triangles that reach the seam or enclose the axis.
    pub seam: Vec<u32>,
}

/// Longitude `θ` and largest eye shift `asin(min(radius/ρ, 1))` of each vertex, in the frame of
/// `view` (a camera-to-world pose of the view centre).
pub(crate) fn vertex_angles(mesh: &Mesh, view: &Pose, radius: f64) -> Vec<(f64, f64)> {
    let to_view = view.inverse();
    mesh.positions
        .par_iter()
        .map(|p| {
            let q = to_view.transform_point(DVec3::from(p.map(f64::from)));
            let rho = q.x.hypot(q.z);
            let shift = if rho > radius { (radius / rho).asin() } else { FRAC_PI_2 };
            (q.x.atan2(q.z), shift)
        })
        .collect()
}

/// Longitude interval `[lo, hi]` (unwrapped around the first corner, so `hi − lo < 2π`) that
/// triangle `t` can cover for eye shifts between `−shift_left` and `+shift_right` times each
/// vertex's shift, or `None` if the triangle winds around the axis.
pub(crate) fn triangle_interval(
    angles: &[(f64, f64)],
    t: [u32; 3],
    shift_left: f64,
    shift_right: f64,
) -> Option<(f64, f64)> {
    let [a, b, c] = t.map(|i| angles[i as usize]);
    let winding = wrap_angle(b.0 - a.0) + wrap_angle(c.0 - b.0) + wrap_angle(a.0 - c.0);
    // A closed loop's wrapped steps sum to 0, or to ±2π when it goes round the axis.
    if winding.abs() > PI {
        return None;
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (theta, shift) in [a, b, c] {
        let u = a.0 + wrap_angle(theta - a.0);
        lo = lo.min(u - shift_left * shift);
        hi = hi.max(u + shift_right * shift);
    }
    Some((lo, hi))
}

/// Splits `mesh`'s triangles for a view centred at `view` with viewing-circle radius `radius`
/// (0 for a mono panorama).
pub(crate) fn split_at_seam(mesh: &Mesh, view: &Pose, radius: f64) -> SeamSplit {
    let angles = vertex_angles(mesh, view, radius);
    let flags: Vec<bool> = mesh
        .indices
        .par_chunks_exact(3)
        .map(|t| match triangle_interval(&angles, [t[0], t[1], t[2]], 1.0, 1.0) {
            Some((lo, hi)) => lo <= -PI || hi >= PI,
            None => true,
        })
        .collect();
    let mut split = SeamSplit::default();
    for (t, &seam) in mesh.indices.chunks_exact(3).zip(&flags) {
        if seam { &mut split.seam } else { &mut split.direct }.extend_from_slice(t);
    }
    split
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(positions: Vec<[f32; 3]>) -> Mesh {
        let indices = (0..positions.len() as u32).collect();
        Mesh { positions, indices, ..Default::default() }
    }

    #[test]
    fn triangles_behind_go_to_the_seam_pass() {
        // In front, straddling the back (θ = ±π), and one around the axis (the floor below).
        let m = mesh(vec![
            [-0.1, 0.0, 1.0],
            [0.1, 0.0, 1.0],
            [0.0, 0.1, 1.0],
            [-0.1, 0.0, -1.0],
            [0.1, 0.0, -1.0],
            [0.0, 0.1, -1.0],
            [-1.0, 1.0, -1.0],
            [1.0, 1.0, -1.0],
            [0.0, 1.0, 1.0],
        ]);
        let split = split_at_seam(&m, &Pose::IDENTITY, 0.0);
        assert_eq!(split.direct, vec![0, 1, 2]);
        assert_eq!(split.seam, vec![3, 4, 5, 6, 7, 8]);
    }

    #[test]
    fn eye_shift_widens_the_seam_zone() {
        // 0.05 rad from the seam: direct in mono, seam candidate once eyes shift by ~0.1 rad.
        let (s, c) = (PI - 0.05).sin_cos();
        let m = mesh(vec![[s as f32, 0.0, c as f32], [s as f32, 0.1, c as f32], [s as f32 * 0.9, 0.0, c as f32 * 0.9]]);
        assert!(split_at_seam(&m, &Pose::IDENTITY, 0.0).seam.is_empty());
        assert_eq!(split_at_seam(&m, &Pose::IDENTITY, 0.1).seam.len(), 3);
    }
}
