//! Meshes of analytic scenes, and the files we export from them (validated by the Khronos
//! glTF-Validator and read back with tobj).

use crate::common;

use cylstereo::camera::{Cylinder, PanoCamera, ProjectionKind, from_gltf_frame};
use cylstereo::camera::{DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG, Equirect, OdsCamera};
use cylstereo::export::{encode_glb, write_glb, write_obj};
use cylstereo::mesh::{ColorMode, CutOptions, LayerOptions, MeshOptions, build_mesh, load_mesh};
use cylstereo::pano::{DepthMap, Panorama, ReadOptions, read_panorama};
use cylstereo::render::Scene;
use cylstereo::render::raycast::AnalyticScene;
use cylstereo::render::stereo::{OdsMethod, render_eyes};

fn cyl_pano(w: u32, h: u32, h_max: f64) -> Panorama {
    let cam = PanoCamera::new(ProjectionKind::Cylinder { h_max }, w, h).unwrap();
    let img = image::Rgb32FImage::from_fn(w, h, |x, y| {
        image::Rgb([x as f32 / w as f32, y as f32 / h as f32, ((x + y) % 7) as f32 / 7.0])
    });
    Panorama::from_srgb(cam, img)
}

/// Axis distance of the wall of an axis-aligned box room `|X| ≤ a, |Z| ≤ b` seen at longitude θ.
fn box_room_d(theta: f64, a: f64, b: f64) -> f64 {
    let (s, c) = theta.sin_cos();
    // The ray (sin θ, cos θ) hits x = ±a at t = a/|s| and z = ±b at t = b/|c|; d = t.
    let tx = if s.abs() > 1e-12 { a / s.abs() } else { f64::INFINITY };
    let tz = if c.abs() > 1e-12 { b / c.abs() } else { f64::INFINITY };
    tx.min(tz)
}

#[test]
fn cylindrical_room_meshes_to_constant_radius() {
    let (w, h, r) = (256, 64, 3.5f32);
    let pano = cyl_pano(w, h, 1.0);
    let depth = DepthMap::filled(w, h, r);
    let mesh = build_mesh(&pano, &depth, &MeshOptions::default()).unwrap();
    assert_eq!(mesh.positions.len(), (w * h) as usize);
    for p in &mesh.positions {
        let rad = p[0].hypot(p[2]);
        assert!((rad - r).abs() < 1e-5, "vertex at radius {rad}");
    }
    // Every triangle faces the origin (the viewer): (b − a) × (c − a) · a < 0.
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| glam::Vec3::from(mesh.positions[i as usize]));
        assert!((b - a).cross(c - a).dot(a) < 0.0);
    }
}

#[test]
fn box_room_walls_are_planar() {
    let (w, h) = (360, 90);
    let (a, b) = (2.0, 3.0);
    let cyl = Cylinder::new(w, h, 1.0).unwrap();
    let depth = DepthMap::from_fn(w, h, |x, _| box_room_d(cyl.pixel_to_angles(f64::from(x), 0.0).0, a, b) as f32);
    let mesh = build_mesh(&cyl_pano(w, h, 1.0), &depth, &MeshOptions::default()).unwrap();
    let mut on_wall = 0;
    for p in &mesh.positions {
        let dx = (p[0].abs() - a as f32).abs();
        let dz = (p[2].abs() - b as f32).abs();
        // Each vertex lies on one of the four wall planes.
        assert!(dx.min(dz) < 1e-4, "vertex {p:?} off the walls");
        on_wall += 1;
    }
    assert_eq!(on_wall, (w * h) as usize);
    // Corners are not depth edges: flat walls keep (almost) all triangles.
    assert!(mesh.triangle_count() as f64 > 0.99 * f64::from(2 * w * (h - 1)));
}

#[test]
fn uncut_mesh_is_closed_and_cut_mesh_drops_edges() {
    let (w, h) = (64, 32);
    let pano = cyl_pano(w, h, 1.0);
    // A foreground block at 1 m in front of a 10 m background.
    let fg = |x: u32, y: u32| (28..36).contains(&x) && (10..20).contains(&y);
    let depth = DepthMap::from_fn(w, h, |x, y| if fg(x, y) { 1.0 } else { 10.0 });
    let none = MeshOptions { cut: CutOptions::NONE, ..Default::default() };
    let mesh = build_mesh(&pano, &depth, &none).unwrap();
    assert_eq!(mesh.triangle_count(), (2 * w * (h - 1)) as usize);
    // Closed seam and no cracks: every interior edge is shared by exactly two triangles.
    let mut edges = std::collections::HashMap::new();
    for t in mesh.indices.chunks_exact(3) {
        for (i, j) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *edges.entry((i.min(j), i.max(j))).or_insert(0) += 1;
        }
    }
    let boundary = edges.values().filter(|&&n| n == 1).count();
    assert_eq!(boundary, 2 * w as usize, "only the top and bottom rings are open");
    assert!(edges.values().all(|&n| n <= 2));

    let cut = build_mesh(&pano, &depth, &MeshOptions::default()).unwrap();
    for t in cut.indices.chunks_exact(3) {
        let ds: Vec<f32> = t
            .iter()
            .map(|&i| {
                let p = cut.positions[i as usize];
                p[0].hypot(p[2])
            })
            .collect();
        let (lo, hi) = (ds.iter().cloned().fold(f32::MAX, f32::min), ds.iter().cloned().fold(0.0, f32::max));
        assert!(hi / lo < 1.3, "a triangle spans the depth edge: {ds:?}");
    }
    // The block's edges are gone (its outline rows/columns), nothing else.
    let dropped = mesh.triangle_count() - cut.triangle_count();
    assert!(dropped > 0 && dropped < 2 * 2 * (8 + 10) + 8, "dropped {dropped}");
}

#[test]
fn equirect_depth_meshes_only_the_band() {
    let (w, h) = (128, 64);
    let cam = PanoCamera::new(ProjectionKind::Equirect, w, h).unwrap();
    let pano = Panorama::from_srgb(cam, image::Rgb32FImage::new(w, h));
    // NaN outside ±45° as the depth command writes for equirectangular output.
    let depth = DepthMap::from_fn(w, h, |_, y| {
        let phi = cam.pixel_to_theta_h(0.0, f64::from(y)).1.atan();
        if phi.abs() <= std::f64::consts::FRAC_PI_4 { 2.0 } else { f32::NAN }
    });
    let mesh = build_mesh(&pano, &depth, &MeshOptions::default()).unwrap();
    let valid = depth.data.iter().filter(|d| d.is_finite()).count();
    assert_eq!(mesh.positions.len(), valid);
    assert!(mesh.positions.iter().all(|p| (p[0].hypot(p[2]) - 2.0).abs() < 1e-5));
}

fn sample_mesh(color: ColorMode, caps: bool) -> cylstereo::mesh::Mesh {
    let pano = read_panorama(&common::sample("city.exr"), &ReadOptions::default()).unwrap();
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 256, 64).unwrap();
    let pano = pano.reprojected(cyl);
    let depth = DepthMap::from_fn(256, 64, |x, y| 2.0 + ((x / 16 + y / 16) % 3) as f32);
    build_mesh(&pano, &depth, &MeshOptions { color, caps, ..Default::default() }).unwrap()
}

#[test]
fn glb_passes_the_khronos_validator() {
    let dir = tempfile::tempdir().unwrap();
    for (name, color, caps) in [
        ("vertex.glb", ColorMode::Vertex, false),
        ("texture.glb", ColorMode::Texture, false),
        ("caps.glb", ColorMode::Vertex, true),
    ] {
        let path = dir.path().join(name);
        write_glb(&path, &sample_mesh(color, caps), false).unwrap();
        let (errors, warnings, report) = common::validate_gltf(&path);
        assert_eq!((errors, warnings), (0, 0), "{name}: {report}");
    }
}

#[test]
fn glb_reads_back_with_gltf_in_y_up_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.glb");
    let mesh = sample_mesh(ColorMode::Vertex, false);
    write_glb(&path, &mesh, false).unwrap();
    let (doc, buffers, _) = gltf::import(&path).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    assert_eq!(pos.len(), mesh.positions.len());
    for (g, c) in pos.iter().zip(&mesh.positions) {
        assert_eq!(from_gltf_frame(*g), *c);
    }
    // The forward (centre) column of the panorama lies along glTF's −Z, the top above (+Y).
    let fwd = mesh.positions[128];
    assert!(fwd[2] > 0.0 && pos[128][2] < 0.0);
    assert!(pos[0][1] > 0.0, "row 0 (the top) must be up in glTF");
}

#[test]
fn obj_reads_back_with_tobj() {
    let dir = tempfile::tempdir().unwrap();
    for color in [ColorMode::Vertex, ColorMode::Texture] {
        let path = dir.path().join(format!("{color:?}.obj"));
        let mesh = sample_mesh(color, false);
        write_obj(&path, &mesh, false).unwrap();
        let opts = tobj::LoadOptions { triangulate: true, single_index: false, ..Default::default() };
        let (models, materials) = tobj::load_obj(&path, &opts).unwrap();
        let m = &models[0].mesh;
        assert_eq!(m.positions.len() / 3, mesh.positions.len());
        assert_eq!(m.indices.len(), mesh.indices.len());
        // tobj renumbers vertices in order of first use, so compare triangle by triangle.
        for (k, (&ours, &theirs)) in mesh.indices.iter().zip(&m.indices).enumerate() {
            let p = mesh.positions[ours as usize];
            let t = theirs as usize;
            let back = from_gltf_frame([m.positions[3 * t], m.positions[3 * t + 1], m.positions[3 * t + 2]]);
            for c in 0..3 {
                assert!((back[c] - p[c]).abs() < 1e-5, "{color:?} corner {k}: {back:?} vs {p:?}");
            }
        }
        match color {
            ColorMode::Vertex => assert_eq!(m.vertex_color.len(), m.positions.len()),
            ColorMode::Texture => {
                let mats = materials.unwrap();
                assert_eq!(mats[0].diffuse_texture.as_deref(), Some("Texture.png"));
                assert!(dir.path().join("Texture.png").is_file());
            }
        }
    }
}

#[test]
fn threejs_sees_the_glb_the_right_way_up_and_not_mirrored() {
    // Camera frame: A straight ahead, B right and up, C left and up (Y points down), wound
    // counter-clockwise as seen from the viewer.
    let mesh = cylstereo::mesh::Mesh {
        positions: vec![[0.0, 0.0, 2.0], [1.0, -1.0, 2.0], [-1.0, -1.0, 2.0]],
        colors: Some(vec![[1.0; 3]; 3]),
        indices: vec![0, 1, 2],
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("tri.glb");
    cylstereo::export::write_glb(&glb, &mesh, false).unwrap();
    let (ndc, indices) = common::threejs_project(&glb);
    let [a, b, c] = [0, 1, 2].map(|i| ndc[indices[i] as usize]);
    // Ahead is the image centre, in front of the camera (NDC z inside [−1, 1]).
    assert!(a[0].abs() < 1e-6 && a[1].abs() < 1e-6 && a[2].abs() < 1.0, "{a:?}");
    // Right is right and up is up: not mirrored, not upside down. 90° FOV: tan 26.6° = 0.5.
    assert!((b[0] - 0.5).abs() < 1e-6 && (b[1] - 0.5).abs() < 1e-6, "{b:?}");
    assert!((c[0] + 0.5).abs() < 1e-6 && (c[1] - 0.5).abs() < 1e-6, "{c:?}");
    // Counter-clockwise on screen: three.js' front face, so single-sided materials show it.
    let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    assert!(area > 0.0, "triangle faces away from three.js' camera");
}

#[test]
fn the_far_layer_is_a_second_primitive_that_validates_and_renders_like_the_mesh_in_memory() {
    let cam = PanoCamera::Equirect(Equirect::new(256, 128).unwrap());
    let (img, depth) = AnalyticScene::pillar_room().render_panorama(&cam);
    let pano = Panorama::from_srgb(cam, img);
    let layers =
        LayerOptions { eye_radius: 0.032, merge_deg: (DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG), moves: 0.1 };
    let ods = OdsCamera::with_default_merge(256, 128, 0.064).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for color in [ColorMode::Vertex, ColorMode::Texture] {
        let plain = build_mesh(&pano, &depth, &MeshOptions { color, ..Default::default() }).unwrap();
        let layered =
            build_mesh(&pano, &depth, &MeshOptions { color, layers: Some(layers), ..Default::default() }).unwrap();
        // The near layer is today's mesh, to the byte in the GLB.
        let mut near = layered.clone();
        near.far = None;
        assert_eq!(near, plain, "{color:?}");
        let p = dir.path().join("p.glb");
        assert_eq!(encode_glb(&near, &p).unwrap(), encode_glb(&plain, &p).unwrap());

        let path = dir.path().join(format!("{color:?}.glb"));
        write_glb(&path, &layered, false).unwrap();
        let (errors, warnings, report) = common::validate_gltf(&path);
        assert_eq!((errors, warnings), (0, 0), "{color:?}: {report}");
        let (doc, _, _) = gltf::import(&path).unwrap();
        assert_eq!(doc.meshes().next().unwrap().primitives().count(), 2);

        let loaded = load_mesh(&path).unwrap();
        assert_eq!(loaded.far_triangle_count(), layered.far_triangle_count());
        let eyes = |m: &cylstereo::mesh::Mesh| render_eyes(&Scene::new(m).unwrap(), &ods, OdsMethod::Fast).unwrap();
        let (ours, theirs) = (eyes(&layered), eyes(&loaded));
        assert_ne!(ours[0].rgba, eyes(&plain)[0].rgba, "{color:?}: the far layer shows nowhere");
        assert_eq!(ours, theirs, "{color:?}: the GLB renders differently from the mesh in memory");
    }
}
