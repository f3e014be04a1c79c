//! `cylstereo stereo` and `cylstereo render` from the outside: real files in, real files out.

use crate::common;

use common::run;
use cylstereo::camera::{Cylinder, Equirect, PanoCamera};
use cylstereo::export::{write_glb, write_obj};
use cylstereo::pano::{srgb8, write_depth_exr, write_png};
use cylstereo::render::psnr;
use cylstereo::render::raycast::AnalyticScene;
use image::RgbImage;
use std::path::{Path, PathBuf};

/// Ray-casts the open analytic scene into `dir` as `pano.png` + `depth.exr` (sky NaN).
fn write_scene(dir: &Path, camera: PanoCamera) -> (PathBuf, PathBuf) {
    let (img, depth) = AnalyticScene::floor_and_objects().render_panorama(&camera);
    let (p, d) = (dir.join("pano.png"), dir.join("depth.exr"));
    write_png(&p, false, &srgb8(&img)).unwrap();
    write_depth_exr(&d, &depth, false).unwrap();
    (p, d)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(args: &[&str]) -> String {
    String::from_utf8(common::run_ok(args).stdout).unwrap()
}

fn fails(args: &[&str]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    err
}

/// The triangle count of `mesh`'s line `PATH: N vertices, M triangles`.
fn triangle_count(line: &str) -> u64 {
    let count = line.trim_end().rsplit(", ").next().and_then(|t| t.strip_suffix(" triangles"));
    count.and_then(|t| t.parse().ok()).unwrap_or_else(|| panic!("no triangle count in {line:?}"))
}

fn load(p: &Path) -> RgbImage {
    image::open(p).unwrap().to_rgb8()
}

#[test]
fn stereo_writes_every_output_with_the_left_eye_on_top() {
    let dir = tempfile::tempdir().unwrap();
    let (pano, depth) = write_scene(dir.path(), PanoCamera::Equirect(Equirect::new(256, 128).unwrap()));
    let out = dir.path().join("out");
    // --format png: the layouts are lossless, so they hold the eyes exactly.
    let stdout = ok(&[
        "stereo",
        "--image",
        s(&pano),
        "--depth",
        s(&depth),
        "--allow-missing",
        "-o",
        s(&out),
        "--side-by-side",
        "--format",
        "png",
    ]);
    // The scene's floor is 1.6 m below the camera, and the default camera height is 1.6 m.
    assert!(stdout.contains("ground plane"), "{stdout}");
    let (l, r) = (load(&out.join("left.png")), load(&out.join("right.png")));
    assert_eq!(l.dimensions(), (256, 128));
    let ou = load(&out.join("pano_360_TB.png"));
    assert_eq!(ou.dimensions(), (256, 256));
    assert_eq!(image::imageops::crop_imm(&ou, 0, 0, 256, 128).to_image(), l);
    assert_eq!(image::imageops::crop_imm(&ou, 0, 128, 256, 128).to_image(), r);
    let sbs = load(&out.join("pano_360_LR.png"));
    assert_eq!(image::imageops::crop_imm(&sbs, 0, 0, 256, 128).to_image(), l);
    assert_eq!(load(&out.join("anaglyph.png")).dimensions(), (256, 128));
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let scale = report["scale_m_per_unit"].as_f64().unwrap();
    assert!((scale - 1.0).abs() < 0.02, "ground-plane scale {scale}");
    assert!(report["timings_s"]["render"].as_f64().unwrap() > 0.0);
    // Eyes differ (there is parallax) but little: the same scene from 64 mm apart.
    assert_ne!(l, r);
    let db = psnr(&l, &r, None).unwrap();
    assert!(db > 15.0, "eyes differ too much: {db:.1} dB");

    // Existing outputs are kept without --force, and nothing is rewritten.
    let before = std::fs::read(out.join("left.png")).unwrap();
    let err =
        fails(&["stereo", "--image", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&out), "--ipd", "0.1"]);
    assert!(err.contains("already exists") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(out.join("left.png")).unwrap(), before);
    ok(&[
        "stereo",
        "--image",
        s(&pano),
        "--depth",
        s(&depth),
        "--allow-missing",
        "-o",
        s(&out),
        "--ipd",
        "0.1",
        "--force",
    ]);
    assert_ne!(std::fs::read(out.join("left.png")).unwrap(), before);
}

#[test]
fn any_mesh_file_is_a_scene_and_the_eyes_are_not_swapped() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("marker.glb");
    write_glb(&glb, &common::marker_mesh(), false).unwrap();
    for method in ["fast", "columns"] {
        let out = dir.path().join(format!("out-{method}"));
        let stdout = ok(&[
            "stereo",
            "--mesh",
            s(&glb),
            "-o",
            s(&out),
            "--size",
            "512x256",
            "--method",
            method,
            "--format",
            "png",
        ]);
        assert!(stdout.contains("given"), "mesh units are metres: {stdout}");
        let ou = load(&out.join("marker_360_TB.png"));
        let top = image::imageops::crop_imm(&ou, 0, 0, 512, 256).to_image();
        let bottom = image::imageops::crop_imm(&ou, 0, 256, 512, 256).to_image();
        // The left eye (top) sits left of centre, so the near marker appears further right.
        let (xl, xr) = (common::red_centroid(&top), common::red_centroid(&bottom));
        assert!(xl > xr + 3.0, "{method}: left-eye marker at {xl:.1}, right-eye at {xr:.1}");
        // The marker is straight ahead: centred between the eyes.
        assert!(((xl + xr) / 2.0 - 255.5).abs() < 1.0, "{method}: marker centre {:.1}", (xl + xr) / 2.0);
    }
}

#[test]
fn glb_and_obj_of_one_mesh_render_the_same_view() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = common::marker_mesh();
    let (glb, obj) = (dir.path().join("m.glb"), dir.path().join("m.obj"));
    write_glb(&glb, &mesh, false).unwrap();
    write_obj(&obj, &mesh, false).unwrap();
    let mut views = Vec::new();
    for file in [&glb, &obj] {
        let png = dir.path().join(format!("{}.png", file.extension().unwrap().to_str().unwrap()));
        ok(&[
            "render",
            "--mesh",
            s(file),
            "--pose",
            "0.05,0,0,10,5,0",
            "--fov",
            "60",
            "--size",
            "160x120",
            "-o",
            s(&png),
        ]);
        views.push(load(&png));
    }
    let db = psnr(&views[0], &views[1], None).unwrap();
    assert!(db > 40.0, "GLB and OBJ views differ: {db:.1} dB");
    // Turned 10° right and moved 5 cm right, the marker ahead sits left of the image centre.
    assert!(common::red_centroid(&views[0]) < 79.5, "marker at {:.1}", common::red_centroid(&views[0]));
}

#[test]
fn render_from_the_centre_reproduces_the_panorama() {
    let dir = tempfile::tempdir().unwrap();
    let (pano, depth) = write_scene(dir.path(), PanoCamera::Equirect(Equirect::new(256, 128).unwrap()));
    let out = dir.path().join("same.png");
    ok(&[
        "render",
        "--image",
        s(&pano),
        "--depth",
        s(&depth),
        "--allow-missing",
        "--view",
        "equirect",
        "--size",
        "256x128",
        "-o",
        s(&out),
    ]);
    let db = psnr(&load(&out), &load(&pano), None).unwrap();
    assert!(db >= 35.0, "re-rendered panorama {db:.1} dB");
    // A moved centre changes the view.
    let moved = dir.path().join("moved.png");
    ok(&[
        "render",
        "--image",
        s(&pano),
        "--depth",
        s(&depth),
        "--allow-missing",
        "--view",
        "equirect",
        "--size",
        "256x128",
        "--pose",
        "0.3,0,0.3",
        "-o",
        s(&moved),
    ]);
    assert!(psnr(&load(&moved), &load(&pano), None).unwrap() < db - 5.0);
}

#[test]
fn cylinder_band_edges_are_filled_unless_black_is_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let (pano, depth) = write_scene(dir.path(), PanoCamera::Cylinder(Cylinder::new(256, 82, 1.0).unwrap()));
    let top_row = |img: &RgbImage| {
        (0..img.width()).map(|x| img.get_pixel(x, 2).0.iter().map(|&c| u32::from(c)).sum::<u32>()).sum::<u32>()
    };
    for (fill, expect_black) in [("backdrop", false), ("black", true)] {
        let out = dir.path().join(fill);
        ok(&[
            "stereo",
            "--image",
            s(&pano),
            "--depth",
            s(&depth),
            "--allow-missing",
            "--projection",
            "cylinder",
            "--fill",
            fill,
            "--size",
            "256x128",
            "-o",
            s(&out),
        ]);
        let l = load(&out.join("left.png"));
        // Row 2 looks 86° up, far above the ±45° band.
        assert_eq!(top_row(&l) == 0, expect_black, "{fill}");
    }
}

#[test]
fn bad_render_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (pano, depth) = write_scene(dir.path(), PanoCamera::Equirect(Equirect::new(64, 32).unwrap()));
    let out = dir.path().join("o");
    // A scene file that is not one.
    let bad = dir.path().join("bad.glb");
    std::fs::write(&bad, b"glTF garbage").unwrap();
    let err = fails(&["stereo", "--mesh", s(&bad), "-o", s(&out)]);
    assert!(err.contains("bad.glb") && err.contains("glTF"), "{err}");
    let err = fails(&["render", "--mesh", s(&dir.path().join("missing.obj")), "-o", s(&dir.path().join("v.png"))]);
    assert!(err.contains("missing.obj"), "{err}");
    // Both a mesh and an image.
    fails(&["stereo", "--image", s(&pano), "--depth", s(&depth), "--mesh", s(&bad), "-o", s(&out)]);
    // Output folder that is a file.
    let err = fails(&["stereo", "--image", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&pano)]);
    assert!(err.contains("not a folder"), "{err}");
    // Impossible parameters.
    for (flag, value) in [("--ipd", "-1"), ("--merge-from", "80"), ("--scale", "0"), ("--camera-height", "nan")] {
        let mut a = vec!["stereo", "--image", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&out)];
        let arg = format!("{flag}={value}");
        a.push(&arg);
        let err = fails(&a);
        assert!(err.contains(flag), "{flag}={value}: {err}");
    }
    let err = fails(&[
        "render",
        "--image",
        s(&pano),
        "--depth",
        s(&depth),
        "--allow-missing",
        "--pose",
        "1,2",
        "-o",
        s(&dir.path().join("v.png")),
    ]);
    assert!(err.contains("X,Y,Z"), "{err}");
    // Nothing was left behind by the failures.
    assert!(!dir.path().join("v.png").exists());
    assert!(std::fs::read_dir(&out).map_or(true, |mut d| d.next().is_none()));
}

#[test]
fn our_own_textured_and_coloured_glb_and_obj_render_like_the_panorama() {
    let dir = tempfile::tempdir().unwrap();
    let (pano, depth) = write_scene(dir.path(), PanoCamera::Equirect(Equirect::new(256, 128).unwrap()));
    let direct = dir.path().join("direct.png");
    let view = ["--view", "equirect", "--size", "256x128", "--pose", "0.2,0,0.1", "--black"];
    // `mesh` writes no far layer: compare with the direct render of the same single layer.
    let mut a = vec![
        "render",
        "--image",
        s(&pano),
        "--depth",
        s(&depth),
        "--allow-missing",
        "--scale",
        "1",
        "--no-layers",
        "-o",
        s(&direct),
    ];
    a.extend(view);
    ok(&a);
    // Textured meshes are adaptive unless `--uniform-mesh`; vertex colours need every vertex.
    let mut triangles = std::collections::BTreeMap::new();
    for (flags, ext) in [
        (&[][..], "glb"),
        (&["--texture"][..], "glb"),
        (&["--texture", "--uniform-mesh"][..], "glb"),
        (&[][..], "obj"),
        (&["--texture"][..], "obj"),
    ] {
        let name = format!("m{}.{ext}", flags.join(""));
        let glb = dir.path().join(&name);
        let mut m = vec!["mesh", "--image", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&glb)];
        m.extend(flags);
        triangles.insert(name.clone(), triangle_count(&ok(&m)));
        let png = dir.path().join(format!("view-{name}.png"));
        let mut a = vec!["render", "--mesh", s(&glb), "-o", s(&png)];
        a.extend(view);
        ok(&a);
        let db = psnr(&load(&png), &load(&direct), None).unwrap();
        assert!(db >= 30.0, "{name}: mesh-file render vs direct render {db:.1} dB");
    }
    assert_eq!(triangles["m--texture--uniform-mesh.glb"], triangles["m.glb"], "{triangles:?}");
    assert!(triangles["m--texture.glb"] <= triangles["m.glb"], "{triangles:?}");
    let uniform = dir.path().join("u.glb");
    let err = fails(&["mesh", "--image", s(&pano), "--depth", s(&depth), "--uniform-mesh", "-o", s(&uniform)]);
    assert!(err.contains("--texture"), "{err}");
}

/// `mesh --texture` is adaptive: on the analytic sample (every second pixel, a 1024×512 grid) it
/// writes several times fewer triangles than `--uniform-mesh`, and a view off the centre looks
/// the same. The tolerances are angles, so a 256-wide grid, whose cells span 1.4°, merges little
/// (the test above); at the photo's resolution most blocks are flat.
#[test]
fn textured_meshes_are_adaptive_and_render_like_the_uniform_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let (png, exr) = (common::sample("objects.png"), common::sample("objects_depth.exr"));
    let mut views = Vec::new();
    let mut triangles = Vec::new();
    for flags in [&[][..], &["--uniform-mesh"][..]] {
        let glb = dir.path().join(format!("m{}.glb", flags.len()));
        let mut m = vec!["mesh", "--image", s(&png), "--depth", s(&exr), "--allow-missing", "--texture", "--step", "2"];
        m.extend(flags);
        m.extend(["-o", s(&glb)]);
        triangles.push(triangle_count(&ok(&m)));
        let view = dir.path().join(format!("v{}.png", flags.len()));
        ok(&[
            "render",
            "--mesh",
            s(&glb),
            "--view",
            "equirect",
            "--size",
            "1024x512",
            "--pose",
            "0.2,0,0.1",
            "--black",
            "-o",
            s(&view),
        ]);
        views.push(load(&view));
    }
    let (adaptive, uniform) = (triangles[0], triangles[1]);
    assert!(4 * adaptive < uniform, "{adaptive} adaptive against {uniform} uniform triangles");
    // Rows within 2.8° of the view's poles are left out: the renderer leaves triangles round
    // the vertical axis to the backdrop (docs/rendering.md), and the adaptive mesh's are larger.
    let (w, h) = views[0].dimensions();
    let mask: Vec<bool> = (0..w * h).map(|k| (8..h - 8).contains(&(k / w))).collect();
    let db = psnr(&views[0], &views[1], Some(&mask)).unwrap();
    assert!(db >= 40.0, "adaptive vs uniform mesh: {db:.1} dB");
}

#[test]
fn no_adapter_says_how_to_get_one() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("m.glb");
    write_glb(&glb, &common::marker_mesh(), false).unwrap();
    // Only a backend that does not exist on Linux: no adapter at all.
    let out = std::process::Command::new(common::bin())
        .args(["stereo", "--mesh", s(&glb), "-o", s(&dir.path().join("o"))])
        .env("WGPU_BACKEND", "dx12")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("no GPU adapter") && err.contains("apt-get install mesa-vulkan-drivers libvulkan1"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_photo_alone_runs_depth_mesh_and_stereo() {
    let dir = tempfile::tempdir().unwrap();
    let weights = dir.path().join("w.safetensors");
    // Untrained weights: this checks the pipeline and its outputs, not the depth's quality.
    ok(&["init-weights", "-o", s(&weights), "--width", "0.125", "--size", "256x64"]);
    let out = dir.path().join("out");
    let photo = common::sample("venice.exr");
    ok(&["stereo", s(&photo), "--weights", s(&weights), "-o", s(&out)]);
    for name in [
        "left.png",
        "right.png",
        "venice_360_TB.jpg",
        "venice.vr.jpg",
        "anaglyph.png",
        "depth.exr",
        "depth_preview.png",
        "mesh.glb",
        "report.json",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["depth"], "estimated by the depth network, averaged with its mirror image's");
    for stage in ["read", "depth", "mesh", "render", "composite", "write"] {
        assert!(report["timings_s"][stage].as_f64().is_some(), "stage {stage} not timed: {report}");
    }
    // The depth map is the photo's own projection and size, in metres, NaN outside the band.
    let depth = cylstereo::pano::read_depth(&out.join("depth.exr"), Default::default()).unwrap();
    assert_eq!((depth.width, depth.height), (512, 256));
    assert!(depth.get(0, 0).is_nan() && depth.get(256, 128).is_finite());
    let (errors, warnings, report) = common::validate_gltf(&out.join("mesh.glb"));
    assert_eq!((errors, warnings), (0, 0), "{report}");
    // Without weights: the bundled model, or (in a build without one) an error saying what to
    // pass.
    let bundled_out = dir.path().join("o2");
    if cylstereo::depth::BUNDLED.is_some() {
        ok(&["stereo", s(&photo), "-o", s(&bundled_out)]);
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(bundled_out.join("report.json")).unwrap()).unwrap();
        assert!(report["weights"].as_str().unwrap().contains("assets/model/default.safetensors"), "{report}");
    } else {
        let err = fails(&["stereo", s(&photo), "-o", s(&bundled_out)]);
        assert!(err.contains("--weights"), "{err}");
    }
}

/// The main job with no options but the photo takes every input kind: the same CC0 photo as
/// equirectangular EXR, JPEG, PNG and Radiance HDR, and reprojected to a cylinder (PNG, with
/// `--projection cylinder`); each gives every output, a depth map in the input's own size and a
/// printed scale. (A build without a bundled model passes untrained weights.)
#[test]
fn the_main_job_takes_equirectangular_and_cylindrical_jpeg_png_exr_hdr() {
    let dir = tempfile::tempdir().unwrap();
    let venice = common::sample("venice.exr");
    let mut extra: Vec<String> = Vec::new();
    if cylstereo::depth::BUNDLED.is_none() {
        let w = dir.path().join("w.safetensors");
        ok(&["init-weights", "-o", s(&w), "--size", "256x64"]);
        extra = vec!["--weights".into(), s(&w).into()];
    }
    let mut inputs = vec![(venice.clone(), (512, 256), vec![])];
    for ext in ["jpg", "png", "hdr"] {
        let p = dir.path().join(format!("venice.{ext}"));
        ok(&["convert", s(&venice), "--to", "equirect", "-o", s(&p)]);
        inputs.push((p, (512, 256), vec![]));
    }
    let cyl = dir.path().join("venice_cyl.png");
    ok(&["convert", s(&venice), "--to", "cylinder", "--out-h-max", "1", "--size", "512x128", "-o", s(&cyl)]);
    inputs.push((cyl, (512, 128), vec!["--projection", "cylinder", "--h-max", "1"]));
    for (i, (photo, size, flags)) in inputs.iter().enumerate() {
        let out = dir.path().join(format!("out{i}"));
        let mut args = vec!["stereo", s(photo), "-o", s(&out)];
        args.extend(flags.iter().copied());
        args.extend(extra.iter().map(String::as_str));
        let stdout = ok(&args);
        assert!(stdout.contains("scale: "), "{}: {stdout}", photo.display());
        let stem = photo.file_stem().unwrap().to_str().unwrap();
        let (tb, vr) = (format!("{stem}_360_TB.jpg"), format!("{stem}.vr.jpg"));
        for name in [
            "left.png",
            "right.png",
            tb.as_str(),
            vr.as_str(),
            "anaglyph.png",
            "depth_preview.png",
            "mesh.glb",
            "report.json",
        ] {
            assert!(out.join(name).is_file(), "{}: {name} missing", photo.display());
        }
        let depth = cylstereo::pano::read_depth(&out.join("depth.exr"), Default::default()).unwrap();
        assert_eq!((depth.width, depth.height), *size, "{}", photo.display());
    }
}

/// The main job fills the network's depth beyond its band (±atan h_max of the bundled model:
/// 63.4° for v2) with the ground plane, so the floor below the band has parallax up to the pole
/// merge (75°), and the rows
/// near the nadir, where the merge has taken the IPD to zero, render as the panorama seen from
/// the centre. `--band-only` keeps the old behaviour: NaN beyond the band, and there the
/// backdrop, the same in both eyes. Both take the scale from the band alone, so it is the same.
#[test]
fn the_floor_beyond_the_band_has_parallax_up_to_the_pole_merge() {
    let Some(h_max) = common::bundled_h_max() else { return };
    let edge = h_max.atan().to_degrees();
    let dir = tempfile::tempdir().unwrap();
    let photo = common::sample("venice.exr");
    let (full, band) = (dir.path().join("full"), dir.path().join("band"));
    let full_out = ok(&["stereo", s(&photo), "-o", s(&full)]);
    let band_out = ok(&["stereo", s(&photo), "-o", s(&band), "--band-only"]);
    let scale_line = |out: &str| out.lines().find(|l| l.starts_with("scale: ")).unwrap().to_owned();
    assert_eq!(scale_line(&full_out), scale_line(&band_out));
    assert!(full_out.contains("beyond the band: ground plane"), "{full_out}");
    assert!(!band_out.contains("beyond the band"), "{band_out}");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(full.join("report.json")).unwrap()).unwrap();
    assert!(report["beyond_band"]["ground"]["distance"].as_f64().unwrap() > 0.0, "{report}");

    let eq = Equirect::new(512, 256).unwrap();
    let rows = |lo: f64, hi: f64| {
        (0..256).filter(move |&y| (lo..hi).contains(&eq.y_to_phi(f64::from(y)).to_degrees())).collect::<Vec<u32>>()
    };
    let depth = |dir: &Path| cylstereo::pano::read_depth(&dir.join("depth.exr"), Default::default()).unwrap();
    let (d_full, d_band) = (depth(&full), depth(&band));
    // Below the band: NaN with --band-only, the ground plane's depth otherwise.
    for y in rows(edge + 1.0, 90.0) {
        for x in 0..512 {
            assert!(d_band.get(x, y).is_nan(), "--band-only ({x}, {y})");
            assert!(d_full.get(x, y).is_finite() && d_full.get(x, y) > 0.0, "({x}, {y})");
        }
    }
    // Between the band and the merge's end (8° or up to 72° down) the eyes differ only where
    // there is depth.
    let differing = |dir: &Path, rows: &[u32]| {
        let (l, r) = (load(&dir.join("left.png")), load(&dir.join("right.png")));
        let pixels = rows.iter().flat_map(|&y| (0..512).map(move |x| (x, y)));
        pixels.filter(|&(x, y)| l.get_pixel(x, y) != r.get_pixel(x, y)).count() as f64 / (rows.len() * 512) as f64
    };
    let below = rows(edge + 1.0, (edge + 9.0).min(72.0));
    let (with_fill, without) = (differing(&full, &below), differing(&band, &below));
    let (f, b) = (100.0 * with_fill, 100.0 * without);
    eprintln!(
        "eyes differ on {f:.1}% of pixels {:.0}°–{:.0}° down ({b:.1}% with --band-only)",
        edge + 1.0,
        (edge + 9.0).min(72.0)
    );
    assert!(without == 0.0, "--band-only shows the backdrop there, the same in both eyes");
    assert!(with_fill > 0.3, "the floor below the band should have parallax");
    // Past the merge (the IPD is zero from 75°) both eyes see the panorama from the centre: the
    // mesh near the nadir renders like the backdrop (the source pixels), up to resampling.
    let nadir = rows(78.0, 90.0);
    assert!(differing(&full, &nadir) < 0.01, "eyes differ past the merge");
    let crop = |img: &RgbImage| image::imageops::crop_imm(img, 0, nadir[0], 512, nadir.len() as u32).to_image();
    let db = psnr(&crop(&load(&full.join("left.png"))), &crop(&load(&band.join("left.png"))), None).unwrap();
    eprintln!("nadir rows: mesh vs backdrop {db:.1} dB");
    assert!(db > 25.0, "the mesh near the nadir should show the panorama: {db:.1} dB");
}

#[test]
fn the_far_layer_is_on_by_default_and_no_layers_leaves_the_mesh_alone() {
    let dir = tempfile::tempdir().unwrap();
    let (pano, depth) = write_scene(dir.path(), PanoCamera::Equirect(Equirect::new(256, 128).unwrap()));
    let stereo = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["stereo", "--image", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&out)];
        args.extend(extra);
        ok(&args);
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        let (doc, _, _) = gltf::import(out.join("mesh.glb")).unwrap();
        let primitives = doc.meshes().next().unwrap().primitives().count();
        (load(&out.join("left.png")), report["far_layer_triangles"].as_u64().unwrap(), primitives)
    };
    let (with, far, primitives) = stereo("layers", &[]);
    assert!(far > 0 && primitives == 2, "{far} far-layer triangles, {primitives} primitives");
    let (without, far, primitives) = stereo("none", &["--no-layers"]);
    assert_eq!((far, primitives), (0, 1));
    assert_ne!(with, without);

    // `render` builds the far layer for its pose: none from the centre, so the view is the same.
    let view = |name: &str, pose: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["render", "--image", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&out)];
        args.extend(["--pose", pose, "--size", "160x120"]);
        args.extend(extra);
        ok(&args);
        load(&out)
    };
    assert_eq!(view("c1.png", "0,0,0", &[]), view("c2.png", "0,0,0", &["--no-layers"]));
    assert_ne!(view("m1.png", "0.3,0,0", &[]), view("m2.png", "0.3,0,0", &["--no-layers"]));
}
