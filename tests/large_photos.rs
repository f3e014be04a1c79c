//! Photos larger than a per-pixel mesh allows: the split path (buffers and textures cut to a
//! deliberately small device limit) draws the same eyes as the unsplit one, what cannot be
//! split is a typed error, large photos run end to end with every output, and the eyes keep
//! the photo's sharpness through the full-resolution texture.

use crate::common;

use cylstereo::camera::{OdsCamera, PanoCamera, ProjectionKind};
use cylstereo::mesh::{CutOptions, MeshOptions, Simplify, build_mesh, build_mesh_textured};
use cylstereo::pano::{Interp, Panorama, ReadOptions, read_depth, read_panorama, resample_depth, resample_rgb};
use cylstereo::render::stereo::{OdsMethod, render_eyes};
use cylstereo::render::{Frame, RenderError, RenderLimits, Scene, psnr};
use std::path::Path;

/// Split and unsplit eyes must agree to this PSNR (dB): the bar. Splitting changes only
/// the draw order (ties between coincident triangles) and the rounding of re-based UVs.
const SPLIT_PSNR_DB: f64 = 45.0;

/// The analytic sample's mesh on a 512×256 grid, textured with the 2048×1024 photo.
fn textured_sample_mesh() -> cylstereo::mesh::Mesh {
    sample_mesh_on_grid(None)
}

/// [`textured_sample_mesh`], adaptive with `simplify`.
fn sample_mesh_on_grid(simplify: Option<Simplify>) -> cylstereo::mesh::Mesh {
    let photo = read_panorama(&common::sample("objects.png"), &ReadOptions::default()).unwrap();
    let depth = read_depth(&common::sample("objects_depth.exr"), Default::default()).unwrap();
    let grid = PanoCamera::new(ProjectionKind::Equirect, 512, 256).unwrap();
    let pano = Panorama::from_srgb(grid, resample_rgb(&photo.image, &photo.camera, &grid, Interp::Bilinear));
    let depth = resample_depth(&depth, &photo.camera, &grid, Interp::Nearest);
    let texture = image::DynamicImage::ImageRgb32F(photo.image.clone()).to_rgb8();
    let opts = MeshOptions { cut: CutOptions::default(), allow_missing: true, simplify, ..Default::default() };
    build_mesh_textured(&pano, &depth, &opts, texture).unwrap()
}

/// Both eyes at 576×288, within the 600-texel cap below (the cap limits the output too).
fn eyes(scene: &Scene) -> [Frame; 2] {
    let ods = OdsCamera::new(576, 288, 0.064, 60.0, 75.0).unwrap();
    render_eyes(scene, &ods, OdsMethod::Fast).unwrap()
}

fn assert_same_eyes(a: &[Frame; 2], b: &[Frame; 2]) {
    for (x, y) in a.iter().zip(b) {
        let db = psnr(&x.to_rgb(), &y.to_rgb(), None).unwrap();
        println!("split vs unsplit eye: {db:.1} dB");
        assert!(db >= SPLIT_PSNR_DB, "split eye differs: {db:.1} dB");
        let coverage = |f: &Frame| f.rgba.chunks_exact(4).filter(|p| p[3] > 0).count();
        assert!(coverage(x).abs_diff(coverage(y)) <= x.rgba.len() / 4 / 1000, "coverage differs");
    }
}

/// The adaptive mesh's eyes against the uniform mesh's (dB): the 2048×1024 samples give 66–72.
const ADAPTIVE_PSNR_DB: f64 = 55.0;

#[test]
fn the_adaptive_mesh_draws_the_uniform_eyes_with_fewer_triangles() {
    let uniform = textured_sample_mesh();
    let adaptive = sample_mesh_on_grid(Some(Simplify::default()));
    let (u, a) = (uniform.triangle_count(), adaptive.triangle_count());
    println!("triangles: uniform {u}, adaptive {a} ({:.2}x fewer)", u as f64 / a as f64);
    assert!(a * 2 < u, "{a} of {u}");
    assert!(adaptive.positions.len() < uniform.positions.len(), "unused vertices are dropped");
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("adaptive.glb");
    cylstereo::export::write_glb(&glb, &adaptive, false).unwrap();
    let (errors, warnings, report) = common::validate_gltf(&glb);
    assert_eq!((errors, warnings), (0, 0), "{report}");
    let (eu, ea) = (eyes(&Scene::new(&uniform).unwrap()), eyes(&Scene::new(&adaptive).unwrap()));
    for (x, y) in eu.iter().zip(&ea) {
        let db = psnr(&x.to_rgb(), &y.to_rgb(), None).unwrap();
        // No cracks: a pixel the uniform mesh covers is covered by the adaptive one.
        let lost = x.rgba.chunks_exact(4).zip(y.rgba.chunks_exact(4)).filter(|(p, q)| p[3] > 0 && q[3] == 0).count();
        println!("adaptive vs uniform eye: {db:.1} dB, {lost} pixels no longer covered");
        assert!(db >= ADAPTIVE_PSNR_DB, "{db:.1} dB");
        assert!(lost <= x.rgba.len() / 4 / 10_000, "{lost} pixels lost");
    }
}

#[test]
fn split_buffers_and_tiled_textures_draw_the_unsplit_eyes() {
    let mesh = textured_sample_mesh();
    let whole = Scene::new(&mesh).unwrap();
    assert_eq!((whole.gpu.part_count(), whole.gpu.texture_count()), (1, 1));
    // 4 MiB bindings (131 072 vertices) and 600-texel textures: the 261 632-triangle mesh in
    // several parts, its 2048×1024 texture in 4×2 tiles.
    let caps = RenderLimits { max_binding_bytes: Some(4 << 20), max_texture_side: Some(600), ..Default::default() };
    let split = Scene::with_limits(&mesh, &caps).unwrap();
    assert!(split.gpu.part_count() >= 8, "{} parts", split.gpu.part_count());
    assert_eq!(split.gpu.texture_count(), 8);
    assert_same_eyes(&eyes(&whole), &eyes(&split));
}

#[test]
fn a_vertex_coloured_mesh_over_the_binding_limit_is_split() {
    let photo = read_panorama(&common::sample("venice.exr"), &ReadOptions::default()).unwrap();
    let depth = cylstereo::pano::DepthMap::from_fn(512, 256, |x, y| 3.0 + ((x / 16 + y / 16) % 2) as f32);
    let mesh = build_mesh(&photo, &depth, &MeshOptions { cut: CutOptions::NONE, ..Default::default() }).unwrap();
    let whole = Scene::new(&mesh).unwrap();
    // 1 MiB: 32 768 vertices a part, for 131 072.
    let split =
        Scene::with_limits(&mesh, &RenderLimits { max_binding_bytes: Some(1 << 20), ..Default::default() }).unwrap();
    assert!(split.gpu.part_count() >= 4, "{} parts", split.gpu.part_count());
    assert_same_eyes(&eyes(&whole), &eyes(&split));
}

#[test]
fn what_cannot_fit_is_a_typed_error() {
    let mesh = textured_sample_mesh();
    // One triangle's vertices are 96 bytes.
    let tiny = RenderLimits { max_binding_bytes: Some(64), ..Default::default() };
    let e = Scene::with_limits(&mesh, &tiny).unwrap_err();
    assert!(matches!(e, RenderError::Limit { needed: 96, max: 64, .. }), "{e}");
    assert!(e.to_string().contains("max_storage_buffer_binding_size"), "{e}");
    // Tiles need margins of the largest triangle's texels on both sides: 8 texels is too few.
    let e = Scene::with_limits(&mesh, &RenderLimits { max_texture_side: Some(8), ..Default::default() }).unwrap_err();
    assert!(matches!(e, RenderError::Limit { name: "max_texture_dimension_2d", .. }), "{e}");
    // An output over the texture limit.
    let scene =
        Scene::with_limits(&mesh, &RenderLimits { max_texture_side: Some(1000), ..Default::default() }).unwrap();
    let ods = OdsCamera::new(2048, 1024, 0.064, 60.0, 75.0).unwrap();
    let e = render_eyes(&scene, &ods, OdsMethod::Fast).unwrap_err();
    assert!(matches!(e, RenderError::Size { width: 2048, max: 1000, .. }), "{e}");
}

/// `venice.exr` upscaled to `w×h` (bilinear) with a ±24-level pixel checkerboard on top, so the
/// photo has detail at its own resolution, as PNG under `dir`.
fn large_photo(dir: &Path, w: u32, h: u32) -> std::path::PathBuf {
    let small = image::open(common::sample("venice.exr")).unwrap().to_rgb8();
    let mut big = image::imageops::resize(&small, w, h, image::imageops::FilterType::Triangle);
    for (x, y, p) in big.enumerate_pixels_mut() {
        let d: i16 = if (x + y) % 2 == 0 { 24 } else { -24 };
        p.0 = p.0.map(|v| (i16::from(v) + d).clamp(0, 255) as u8);
    }
    let path = dir.join(format!("photo_{w}x{h}.png"));
    big.save(&path).unwrap();
    path
}

/// Weights for a stereo run: the bundled model, or untrained weights in `dir`.
fn weights_args(dir: &Path) -> Vec<String> {
    if cylstereo::depth::BUNDLED.is_some() {
        return Vec::new();
    }
    let w = dir.join("untrained.safetensors");
    common::run_ok(&["init-weights", "-o", w.to_str().unwrap(), "--width", "0.25", "--size", "512x128"]);
    vec!["--weights".into(), w.to_str().unwrap().into()]
}

/// Runs `stereo` on a `w×h` photo and checks every output and the report.
fn end_to_end(w: u32, h: u32, extra: &[&str], eye: (u32, u32)) {
    let dir = tempfile::tempdir_in("/var/tmp").unwrap();
    let photo = large_photo(dir.path(), w, h);
    let out = dir.path().join("out");
    let mut args = vec!["stereo", photo.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend(extra);
    let weights = weights_args(dir.path());
    args.extend(weights.iter().map(String::as_str));
    common::run_ok(&args);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["input_size"], serde_json::json!([w, h]));
    assert_eq!(report["eye_size"], serde_json::json!([eye.0, eye.1]));
    assert!(report["triangles"].as_u64().unwrap() <= cylstereo::mesh::DEFAULT_MAX_TRIANGLES);
    for f in ["left.png", "right.png", "anaglyph.png", "depth.exr", "depth_preview.png", "mesh.glb"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 0, "{f}");
    }
    assert_eq!(image::image_dimensions(out.join("left.png")).unwrap(), eye);
}

#[test]
fn an_8k_photo_runs_end_to_end() {
    end_to_end(7680, 3840, &[], (7680, 3840));
}

/// 16384×8192: about a minute and 5 GB on two cores.
#[test]
fn a_16k_photo_runs_end_to_end() {
    // The read budget counts the decoder's float buffers (40 bytes a pixel): 5 GiB for 16K.
    end_to_end(16384, 8192, &["--memory-budget-mib", "8192"], (8192, 4096));
}

#[test]
fn the_eyes_keep_the_photos_sharpness() {
    // With zero IPD the eye is the photo seen from its own centre: the 2048×1024 mesh of a
    // 4096×2048 photo, coloured by the full-size texture, must give back the photo's pixel
    // checkerboard. Vertex colours on that mesh would average it away (an error of 24 per
    // sample alone is 20·log10(255/24) = 20.5 dB); 30 dB leaves room for the resampling at depth edges.
    let dir = tempfile::tempdir_in("/var/tmp").unwrap();
    let photo = large_photo(dir.path(), 4096, 2048);
    let out = dir.path().join("out");
    let weights = weights_args(dir.path());
    let mut args = vec!["stereo", photo.to_str().unwrap(), "-o", out.to_str().unwrap(), "--ipd", "0"];
    args.extend(weights.iter().map(String::as_str));
    common::run_ok(&args);
    let left = image::open(out.join("left.png")).unwrap().to_rgb8();
    let source = image::open(&photo).unwrap().to_rgb8();
    let db = psnr(&left, &source, None).unwrap();
    println!("left eye (zero IPD) vs the 4096x2048 photo: {db:.1} dB");
    assert!(db >= 30.0, "left eye vs photo: {db:.1} dB");
}
