//! ODS "fast": one pass per eye, each vertex projected to its exact ODS pixel in the vertex
//! shader (`shaders/ods.wgsl`, mirroring [`OdsCamera::project`]).
//!
//! Triangles that can reach the ±180° seam are drawn by vertex pulling, unwrapped and three
//! times (shifted by −2π, 0, +2π; the viewport clips the copies), so the seam shows no smear.
//! Near the poles the viewing-circle radius merges to zero, so polar vertices project as in a
//! mono panorama; triangles that wind around the axis are left to the backdrop.

use super::gpu_mesh::index_buffer;
use super::pipeline::{Params, PipelineKind};
use super::seam::split_at_seam;
use super::target::render_frame;
use super::{Frame, RenderError, Scene};
use crate::camera::{Eye, OdsCamera, Pose};

/// One part's triangles split for one view centre, uploaded.
#[derive(Debug)]
struct PartSplit {
    direct: wgpu::Buffer,
    direct_count: u32,
    seam: wgpu::Buffer,
    seam_triangles: u32,
}

/// The triangles of every part of the mesh split for one view centre, uploaded.
#[derive(Debug)]
pub(crate) struct SplitBuffers {
    parts: Vec<PartSplit>,
}

impl SplitBuffers {
    /// Splits and uploads `scene`'s triangles, part by part, for centre `pose` and eye radius
    /// `radius`.
    pub(crate) fn new(scene: &Scene, pose: &Pose, radius: f64) -> Self {
        let parts = scene
            .parts
            .iter()
            .map(|mesh| {
                let split = split_at_seam(mesh, pose, radius);
                PartSplit {
                    direct: index_buffer(scene.renderer, &split.direct, "direct triangles"),
                    direct_count: split.direct.len() as u32,
                    seam: index_buffer(scene.renderer, &split.seam, "seam triangles"),
                    seam_triangles: (split.seam.len() / 3) as u32,
                }
            })
            .collect();
        Self { parts }
    }
}

/// Draws each part's direct triangles with `vs_ods` and its seam triangles with `vs_ods_seam`.
pub(crate) fn render_exact(
    scene: &Scene,
    split: &SplitBuffers,
    size: (u32, u32),
    params: &Params,
) -> Result<Frame, RenderError> {
    let renderer = scene.renderer;
    let gpu = &scene.gpu;
    let pulled: Vec<&wgpu::Buffer> = split.parts.iter().map(|p| &p.seam).collect();
    render_frame(scene, size, params, &pulled, |pass, k| {
        let part = &split.parts[k];
        if part.direct_count > 0 {
            pass.set_pipeline(renderer.pipeline(PipelineKind::Ods));
            pass.set_vertex_buffer(0, gpu.parts[k].vertices.slice(..));
            pass.set_index_buffer(part.direct.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..part.direct_count, 0, 0..1);
        }
        if part.seam_triangles > 0 {
            pass.set_pipeline(renderer.pipeline(PipelineKind::OdsSeam));
            // Instances 0, 1, 2 shift by −2π, 0, +2π.
            pass.draw(0..3 * part.seam_triangles, 0..3);
        }
    })
}

/// Renders both eyes of `ods` (left first) centred at `pose`; the triangle split is shared.
pub fn render_ods_fast(scene: &Scene, ods: &OdsCamera, pose: &Pose) -> Result<[Frame; 2], RenderError> {
    let split = SplitBuffers::new(scene, pose, 0.5 * ods.ipd);
    let eye = |e| {
        render_exact(scene, &split, (ods.width, ods.height), &Params::new(pose, ods.width, ods.height).with_eye(ods, e))
    };
    Ok([eye(Eye::Left)?, eye(Eye::Right)?])
}
