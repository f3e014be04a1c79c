//! ODS by columns, the paper's construction: output column `x` (longitude `θ_x`) is rendered by
//! a slit camera on the viewing circle (`shaders/ods_columns.wgsl`), giving exactly the rays of
//! [`OdsCamera::ray`].
//!
//! Re-drawing the whole mesh for every column would cost ~100 ms a column on lavapipe. Instead
//! the triangles are sorted once per eye into angular sectors of [`ColumnOptions::sector_width`]
//! columns: a triangle goes to every sector its ODS longitudes can reach (its vertices' mono
//! longitudes widened by the eye shift `asin(r/ρ)` on the eye's side, so near geometry lands in
//! more sectors). Each sector is one instanced draw of just its triangles, one instance per
//! column, the column passed as the instance index (`first_instance` = the sector's first
//! column), so no binding changes between draws.

use super::gpu_mesh::index_buffer;
use super::pipeline::{Params, PipelineKind};
use super::seam::{triangle_interval, vertex_angles};
use super::target::render_frame;
use super::{Frame, RenderError, Scene};
use crate::camera::{Eye, OdsCamera, Pose, theta_to_x};
use crate::mesh::Mesh;
use rayon::prelude::*;
use std::f64::consts::TAU;

/// Extra columns on each side of a triangle's longitude interval: its interior can reach a
/// little beyond its corners' eye shifts, and f32 shading rounds. One column is ample for
/// per-pixel meshes and costs ~2/sector_width more triangles per sector.
const PAD_COLUMNS: i64 = 1;

/// Tuning of the columns method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnOptions {
    /// Output columns per sector (per draw). Small sectors waste less vertex work on triangles
    /// that reach only a few of the sector's columns; large ones need fewer draws.
    pub sector_width: u32,
}

impl Default for ColumnOptions {
    /// 2 columns per sector: the fastest of 2, 4 and 8 measured by `benches/ods.rs` on idle
    /// 2-core lavapipe (3.3 s per pair, against 4.2 s for 4 and 6.0 s for 8).
    fn default() -> Self {
        Self { sector_width: 2 }
    }
}

/// Triangle indices grouped by sector: sector `k`'s triangles are
/// `indices[offsets[k]..offsets[k + 1]]`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Sectors {
    pub indices: Vec<u32>,
    pub offsets: Vec<u32>,
}

/// Sorts `mesh`'s triangles into sectors of `sector_width` columns for `eye` of `ods` centred
/// at `pose`. Triangles around the axis, or inside the viewing circle, go to every sector.
pub(crate) fn sort_into_sectors(mesh: &Mesh, ods: &OdsCamera, pose: &Pose, eye: Eye, sector_width: u32) -> Sectors {
    let width = ods.width;
    let sectors = width.div_ceil(sector_width) as i64;
    let angles = vertex_angles(mesh, pose, 0.5 * ods.ipd);
    // ODS longitude = mono longitude − sign·asin(r/ρ), r ∈ [0, ipd/2].
    let (left, right) = match eye {
        Eye::Left => (0.0, 1.0),
        Eye::Right => (1.0, 0.0),
    };
    let per_px = f64::from(width) / TAU;
    let ranges: Vec<(i64, i64)> = mesh
        .indices
        .par_chunks_exact(3)
        .map(|t| match triangle_interval(&angles, [t[0], t[1], t[2]], left, right) {
            Some((lo, hi)) => {
                let x0 = theta_to_x(lo, width);
                let c0 = x0.floor() as i64 - PAD_COLUMNS;
                let c1 = (x0 + (hi - lo) * per_px).ceil() as i64 + PAD_COLUMNS;
                let s0 = c0.div_euclid(i64::from(sector_width));
                let s1 = c1.div_euclid(i64::from(sector_width));
                (s0, (s1 - s0 + 1).min(sectors))
            }
            None => (0, sectors),
        })
        .collect();
    let mut counts = vec![0u32; sectors as usize + 1];
    for &(s0, n) in &ranges {
        for k in s0..s0 + n {
            counts[k.rem_euclid(sectors) as usize + 1] += 3;
        }
    }
    let mut offsets = counts;
    for k in 1..offsets.len() {
        offsets[k] += offsets[k - 1];
    }
    let mut fill = offsets.clone();
    let mut indices = vec![0u32; *offsets.last().expect("at least one sector") as usize];
    for (t, &(s0, n)) in mesh.indices.chunks_exact(3).zip(&ranges) {
        for k in s0..s0 + n {
            let at = &mut fill[k.rem_euclid(sectors) as usize];
            indices[*at as usize..*at as usize + 3].copy_from_slice(t);
            *at += 3;
        }
    }
    Sectors { indices, offsets }
}

/// Renders one eye of `ods` centred at `pose` column by column.
pub fn render_ods_columns_eye(
    scene: &Scene,
    ods: &OdsCamera,
    pose: &Pose,
    eye: Eye,
    options: &ColumnOptions,
) -> Result<Frame, RenderError> {
    let sw = options.sector_width.max(1);
    let ctx = &scene.renderer.ctx;
    // Per part: its sectors and their index buffer (bound as an index buffer only, so it must
    // fit one buffer, not one binding).
    let mut parts = Vec::with_capacity(scene.parts.len());
    for mesh in &scene.parts {
        let sectors = sort_into_sectors(mesh, ods, pose, eye, sw);
        let bytes = sectors.indices.len() as u64 * 4;
        let what = format!("the sector index buffer of {} triangles (bytes)", sectors.indices.len() / 3);
        ctx.check_limit(&what, bytes, "max_buffer_size", scene.limits.buffer_bytes)?;
        let buffer = index_buffer(scene.renderer, &sectors.indices, "sector triangles");
        parts.push((sectors, buffer));
    }
    let params = Params::new(pose, ods.width, ods.height).with_eye(ods, eye);
    render_frame(scene, (ods.width, ods.height), &params, &[], |pass, k| {
        let (sectors, buffer) = &parts[k];
        pass.set_pipeline(scene.renderer.pipeline(PipelineKind::Columns));
        pass.set_vertex_buffer(0, scene.gpu.parts[k].vertices.slice(..));
        pass.set_index_buffer(buffer.slice(..), wgpu::IndexFormat::Uint32);
        for (s, range) in sectors.offsets.windows(2).enumerate() {
            if range[0] == range[1] {
                continue;
            }
            let first = s as u32 * sw;
            let last = (first + sw).min(ods.width);
            pass.set_scissor_rect(first, 0, last - first, ods.height);
            pass.draw_indexed(range[0]..range[1], 0, first..last);
        }
    })
}

/// Renders both eyes (left first) by columns.
pub fn render_ods_columns(
    scene: &Scene,
    ods: &OdsCamera,
    pose: &Pose,
    options: &ColumnOptions,
) -> Result<[Frame; 2], RenderError> {
    Ok([
        render_ods_columns_eye(scene, ods, pose, Eye::Left, options)?,
        render_ods_columns_eye(scene, ods, pose, Eye::Right, options)?,
    ])
}
