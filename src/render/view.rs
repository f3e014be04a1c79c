//! Novel views of a mesh: a pinhole camera at any pose, and a whole panorama
//! (equirectangular or cylindrical) seen from a moved centre.

use super::pipeline::{Params, PipelineKind};
use super::target::render_frame;
use super::{Frame, RenderError, Scene, ods_fast};
use crate::camera::{PanoCamera, Pinhole, Pose};

/// Renders `scene` through pinhole `camera` at `pose` (camera-to-world: the camera sits at
/// `pose.translation` and looks along `pose.rotation·Z`).
pub fn render_pinhole(scene: &Scene, camera: &Pinhole, pose: &Pose) -> Result<Frame, RenderError> {
    let mut params = Params::new(pose, camera.width, camera.height);
    params.intrinsics = [camera.fx, camera.fy, camera.cx, camera.cy].map(|v| v as f32);
    render_frame(scene, (camera.width, camera.height), &params, &[], |pass, k| {
        let part = &scene.gpu.parts[k];
        pass.set_pipeline(scene.renderer.pipeline(PipelineKind::Pinhole));
        pass.set_vertex_buffer(0, part.vertices.slice(..));
        pass.set_index_buffer(part.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..part.index_count, 0, 0..1);
    })
}

/// Renders the full panorama `camera` seen from `pose` (a translated and/or rotated centre):
/// each vertex goes to the pixel of its direction from the centre, exactly as
/// [`PanoCamera::project`], with the seam handled as in [`ods_fast`].
pub fn render_panorama(scene: &Scene, camera: &PanoCamera, pose: &Pose) -> Result<Frame, RenderError> {
    let (w, h) = camera.size();
    let mut params = Params::new(pose, w, h);
    if let PanoCamera::Cylinder(c) = camera {
        params.flags[0] = 1;
        params.size[3] = c.h_max as f32;
    }
    let split = ods_fast::SplitBuffers::new(scene, pose, 0.0);
    ods_fast::render_exact(scene, &split, (w, h), &params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Cylinder, Equirect};
    use crate::mesh::Mesh;
    use glam::DVec3;

    /// A red unit-ish quad 2 units ahead, spanning x ∈ [−0.5, 0.5], y ∈ [−0.5, 0.5].
    fn quad(z: f32) -> Mesh {
        Mesh {
            positions: vec![[-0.5, -0.5, z], [0.5, -0.5, z], [-0.5, 0.5, z], [0.5, 0.5, z]],
            colors: Some(vec![[1.0, 0.0, 0.0]; 4]),
            indices: vec![0, 2, 1, 1, 2, 3],
            ..Default::default()
        }
    }

    #[test]
    fn pinhole_sees_the_quad_centred() {
        let mesh = quad(2.0);
        let scene = Scene::new(&mesh).unwrap();
        let cam = Pinhole::from_hfov(64, 48, 90.0).unwrap();
        let f = render_pinhole(&scene, &cam, &Pose::IDENTITY).unwrap();
        // The quad covers x = 32 ± 0.25·32 = [24, 40) in pixels.
        assert!(f.covered(32, 24) && f.covered(25, 24) && !f.covered(22, 24) && !f.covered(42, 24));
        assert_eq!(&f.rgba[(24 * 64 + 32) * 4..][..4], &[255, 0, 0, 255]);
        // Moving the camera right by 0.5 moves the quad left in the image.
        let moved = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, DVec3::new(0.5, 0.0, 0.0));
        let g = render_pinhole(&scene, &cam, &moved).unwrap();
        assert!(g.covered(17, 24) && !g.covered(32, 24));
    }

    #[test]
    fn panorama_places_the_quad_ahead_and_behind() {
        let eq = PanoCamera::Equirect(Equirect::new(64, 32).unwrap());
        let ahead = quad(2.0);
        let scene = Scene::new(&ahead).unwrap();
        let f = render_panorama(&scene, &eq, &Pose::IDENTITY).unwrap();
        assert!(f.covered(31, 15) && f.covered(32, 16) && !f.covered(0, 16) && !f.covered(16, 16));
        // Behind the viewer, the quad straddles the seam: both image edges, nothing between.
        let behind = quad(-2.0);
        let scene = Scene::new(&behind).unwrap();
        let g = render_panorama(&scene, &eq, &Pose::IDENTITY).unwrap();
        assert!(g.covered(0, 16) && g.covered(63, 16) && !g.covered(32, 16) && !g.covered(16, 16));
        // A cylindrical output of the quad ahead: h ∈ [−0.25, 0.25] of h_max = 1 → rows 12..20.
        let cyl = PanoCamera::Cylinder(Cylinder::new(64, 32, 1.0).unwrap());
        let scene = Scene::new(&ahead).unwrap();
        let c = render_panorama(&scene, &cyl, &Pose::IDENTITY).unwrap();
        assert!(c.covered(32, 13) && c.covered(32, 18) && !c.covered(32, 10) && !c.covered(32, 21));
    }
}
