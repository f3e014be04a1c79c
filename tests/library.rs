//! The public API a Rust user calls: [`cylstereo::Converter`] converts a bundled sample in a
//! few calls, and gives exactly what `cylstereo stereo` writes (same eyes, anaglyph, depth,
//! mesh and scale).

use crate::common;

use cylstereo::pano::{ReadOptions, read_depth_exr, read_panorama};
use cylstereo::{Converter, StereoOptions};

fn png(path: &std::path::Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8()
}

#[test]
fn the_converter_gives_what_the_stereo_command_writes() {
    let photo = common::sample("venice.exr");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    common::run_ok(&["stereo", photo.to_str().unwrap(), "-o", out.to_str().unwrap()]);

    let pano = read_panorama(&photo, &ReadOptions::default()).unwrap();
    let converter = Converter::new().unwrap();
    assert!(converter.weights_name().unwrap().contains("bundled"));
    let stereo = converter.convert(pano, &StereoOptions::default()).unwrap();
    assert!(stereo.left == png(&out.join("left.png")), "left eye differs from the CLI's");
    assert!(stereo.right == png(&out.join("right.png")), "right eye differs from the CLI's");
    assert!(stereo.anaglyph == png(&out.join("anaglyph.png")), "anaglyph differs from the CLI's");
    let depth = read_depth_exr(&out.join("depth.exr"), Default::default()).unwrap();
    assert_eq!((depth.width, depth.height), (stereo.scene.depth.width, stereo.scene.depth.height));
    assert!(
        depth.data.iter().zip(&stereo.scene.depth.data).all(|(a, b)| a.to_bits() == b.to_bits()),
        "metric depth differs from the CLI's depth.exr"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["scale_m_per_unit"].as_f64().unwrap(), stereo.scene.scale.metres_per_unit);
    assert_eq!(report["triangles"].as_u64().unwrap(), stereo.scene.mesh.triangle_count() as u64);
}

#[test]
fn given_depth_needs_no_network_and_asking_one_for_depth_is_an_error() {
    let photo = read_panorama(&common::sample("objects.png"), &ReadOptions::default()).unwrap();
    let depth = read_depth_exr(&common::sample("objects_depth.exr"), Default::default()).unwrap();
    let converter = Converter::without_network();
    assert!(converter.weights_name().is_none());
    let opts = StereoOptions::default();
    let e = converter.depth(&photo, &opts).unwrap_err();
    assert!(matches!(e, cylstereo::Error::NoNetwork), "{e}");
    let out = converter.convert_with(photo, Some(depth), &opts, &mut ()).unwrap();
    assert_eq!(out.left.dimensions(), out.right.dimensions());
    assert!(out.left != out.right, "the eyes of a scene with depth differ");
    assert!(out.scene.planes.is_none());
}

#[test]
fn the_steps_one_by_one_give_what_scene_gives() {
    let photo = read_panorama(&common::sample("venice.exr"), &ReadOptions::default()).unwrap();
    let converter = Converter::new().unwrap();
    let opts = StereoOptions::default();
    let depth = converter.depth(&photo, &opts).unwrap();
    assert!(depth.planes.is_some() && depth.scale.is_some());
    let stepped = converter.mesh(photo.clone(), depth, &opts).unwrap();
    let whole = converter.scene(photo, None, &opts, &mut ()).unwrap();
    assert_eq!(stepped.scale, whole.scale);
    assert!(stepped.mesh.positions == whole.mesh.positions && stepped.mesh.indices == whole.mesh.indices);
    assert!(stepped.depth.data.iter().zip(&whole.depth.data).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn a_photo_over_the_triangle_budget_is_meshed_on_a_grid_with_its_own_colours() {
    let photo = read_panorama(&common::sample("objects.png"), &ReadOptions::default()).unwrap();
    let depth = read_depth_exr(&common::sample("objects_depth.exr"), Default::default()).unwrap();
    let (w, h) = photo.size();
    // A quarter of the photo's triangles: the mesh is built on a coarser grid.
    let opts = StereoOptions { max_triangles: u64::from(w) * u64::from(h) / 2, ..StereoOptions::default() };
    let grid = cylstereo::mesh::grid_size(w, h, opts.max_triangles);
    assert!(grid.0 < w && grid.1 < h, "{grid:?}");
    let given = cylstereo::PanoDepth { depth, planes: None, scale: None };
    let scene = Converter::without_network().mesh(photo, given, &opts).unwrap();
    assert_eq!((scene.depth.width, scene.depth.height), grid);
    assert!(scene.mesh.triangle_count() as u64 <= opts.max_triangles);
    assert_eq!(scene.pano.size(), (w, h), "the backdrop stays the full photo");
    assert!(scene.mesh.texture.is_some(), "coloured from the full photo as a texture");
}

/// Pinhole views and panoramas of the marker (a red square 0.5 m ahead): it lies where the
/// pose puts it. 90° over 64 px: fx = 32 px, so a camera 0.1 m to the right sees the marker
/// 32·0.1/0.5 = 6.4 px left of the centre.
#[test]
fn render_view_puts_the_marker_where_the_pose_says() {
    use cylstereo::View;
    use cylstereo::camera::{Equirect, PanoCamera, Pinhole, Pose};
    use cylstereo::render::background::Fill;
    let mesh = common::marker_mesh();
    let converter = Converter::without_network();
    let pinhole = View::Pinhole(Pinhole::from_hfov(64, 48, 90.0).unwrap());
    let centre = converter.render_view(&mesh, None, &pinhole, &Pose::IDENTITY, Fill::Backdrop).unwrap();
    assert_eq!(centre.dimensions(), (64, 48));
    assert!((common::red_centroid(&centre) - 31.5).abs() < 0.5, "{}", common::red_centroid(&centre));
    let right = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, glam::DVec3::new(0.1, 0.0, 0.0));
    let moved = converter.render_view(&mesh, None, &pinhole, &right, Fill::Backdrop).unwrap();
    assert!((common::red_centroid(&moved) - (31.5 - 6.4)).abs() < 0.5, "{}", common::red_centroid(&moved));
    // Equirectangular, 256 px around: straight ahead is column 127.5; turned 90° right
    // (yaw +90°), the marker is a quarter turn to the left, at column 63.5.
    let pano = View::Panorama(PanoCamera::Equirect(Equirect::new(256, 128).unwrap()));
    let ahead = converter.render_view(&mesh, None, &pano, &Pose::IDENTITY, Fill::Backdrop).unwrap();
    assert!((common::red_centroid(&ahead) - 127.5).abs() < 0.5, "{}", common::red_centroid(&ahead));
    let turned = Pose::from_yaw_pitch_roll(90f64.to_radians(), 0.0, 0.0, glam::DVec3::ZERO);
    let side = converter.render_view(&mesh, None, &pano, &turned, Fill::Backdrop).unwrap();
    assert!((common::red_centroid(&side) - 63.5).abs() < 0.5, "{}", common::red_centroid(&side));
}

/// An application's own wgpu device (lavapipe, WebGPU's downlevel limits): the converter
/// renders through it, fitted to its limits, as the shared renderer does on its own device.
#[test]
fn a_renderer_on_the_callers_device_renders_through_it() {
    use cylstereo::View;
    use cylstereo::camera::{Pinhole, Pose};
    use cylstereo::render::background::Fill;
    use cylstereo::render::{RenderError, Renderer};
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: true,
        compatible_surface: None,
        apply_limit_buckets: false,
    }))
    .expect("lavapipe must be installed for the tests");
    let limits = wgpu::Limits::downlevel_defaults();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("the application's device"),
        required_limits: limits.clone(),
        ..Default::default()
    }))
    .unwrap();
    let own = Converter::without_network().with_renderer(Renderer::new(&device, &queue).unwrap());
    assert!(own.renderer().unwrap().ctx.device == device);
    let mesh = common::marker_mesh();
    let view = View::Pinhole(Pinhole::from_hfov(64, 48, 90.0).unwrap());
    let mine = own.render_view(&mesh, None, &view, &Pose::IDENTITY, Fill::Backdrop).unwrap();
    let shared = Converter::without_network();
    let theirs = shared.render_view(&mesh, None, &view, &Pose::IDENTITY, Fill::Backdrop).unwrap();
    if own.renderer().unwrap().ctx.info.name == shared.renderer().unwrap().ctx.info.name {
        assert!(mine == theirs, "the same adapter draws the same pixels");
    } else {
        assert!((common::red_centroid(&mine) - common::red_centroid(&theirs)).abs() < 0.5);
    }
    // Its limits, not the adapter's: downlevel devices have 2048-pixel textures.
    let wide = View::Pinhole(Pinhole::from_hfov(limits.max_texture_dimension_2d + 1, 8, 90.0).unwrap());
    let e = own.render_view(&mesh, None, &wide, &Pose::IDENTITY, Fill::Backdrop).unwrap_err();
    assert!(
        matches!(e, cylstereo::Error::Render(RenderError::Size { max, .. }) if max == limits.max_texture_dimension_2d),
        "{e}"
    );
}
