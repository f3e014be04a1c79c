//! The wgpu renderer against exact ray-cast ground truth (lavapipe in CI).
//!
//! Each analytic scene is ray-cast as an equirectangular panorama with exact depth, meshed like
//! any user panorama, and rendered: ODS eyes and posed pinhole views must match the ray caster's
//! exact images outside disoccluded pixels.

use crate::common;

use cylstereo::camera::{DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG};
use cylstereo::camera::{Equirect, Eye, OdsCamera, PanoCamera, Pinhole, Pose};
use cylstereo::mesh::{LayerOptions, Mesh, MeshOptions, build_mesh};
use cylstereo::pano::{DepthMap, Panorama};
use cylstereo::render::background::{Backdrop, Fill};
use cylstereo::render::ods_columns::ColumnOptions;
use cylstereo::render::raycast::AnalyticScene;
use cylstereo::render::stereo::{OdsMethod, render_eyes};
use cylstereo::render::view::{render_panorama, render_pinhole};
use cylstereo::render::{Frame, Scene, psnr};
use glam::DVec3;
use image::{DynamicImage, Rgb32FImage, RgbImage};

/// Source panorama size: 1024 columns give 6 mm of wall per pixel at 1 m, so a 64 mm
/// baseline moves near walls by several pixels.
const SRC: (u32, u32) = (1024, 512);
/// Eye size, the same resolution as the source.
const EYE: (u32, u32) = (1024, 512);

fn scenes() -> Vec<(&'static str, AnalyticScene)> {
    vec![
        ("cylinder room", AnalyticScene::cylinder_room(2.5, 1.5, 1.0)),
        ("box room", AnalyticScene::box_room(DVec3::new(-2.0, -1.2, -3.0), DVec3::new(3.5, 1.6, 2.5))),
        ("floor and objects", AnalyticScene::floor_and_objects()),
    ]
}

fn rgb8(img: Rgb32FImage) -> RgbImage {
    DynamicImage::ImageRgb32F(img).to_rgb8()
}

/// The scene's panorama and its mesh (default cuts).
fn capture(scene: &AnalyticScene) -> (Panorama, Mesh) {
    let cam = PanoCamera::Equirect(Equirect::new(SRC.0, SRC.1).unwrap());
    let (img, depth) = scene.render_panorama(&cam);
    let pano = Panorama::from_srgb(cam, img);
    let mesh = build_mesh(&pano, &depth, &MeshOptions { allow_missing: true, ..Default::default() }).unwrap();
    (pano, mesh)
}

/// The far layer for ODS eyes 64 mm apart and view centres up to `moves` metres off centre.
fn layers(moves: f64) -> LayerOptions {
    LayerOptions { eye_radius: 0.032, merge_deg: (DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG), moves }
}

/// The mesh of `pano` with `depth` (default cuts), with the far layer of `layers` if given.
fn mesh_of(pano: &Panorama, depth: &DepthMap, layers: Option<LayerOptions>) -> Mesh {
    build_mesh(pano, depth, &MeshOptions { allow_missing: true, layers, ..Default::default() }).unwrap()
}

/// An equirectangular frame composited over the panorama at infinity.
fn finish(pano: &Panorama, frame: &Frame) -> RgbImage {
    let eq = Equirect::new(frame.width, frame.height).unwrap();
    Backdrop::new(pano, Fill::Backdrop).composite(frame, |x, y| eq.direction(f64::from(x), f64::from(y)))
}

/// `mask` shrunk by one pixel (8-neighbourhood; x wraps for panoramas and clamps otherwise is
/// not needed: border pixels just count their in-image neighbours). The ray caster's 3×3
/// antialiasing mixes both surfaces in pixels next to a silhouette, which a mesh cut at the
/// silhouette cannot reproduce, so those pixels are left out with the disocclusions.
fn erode(mask: &[bool], w: u32, h: u32) -> Vec<bool> {
    let (w, h) = (w as i64, h as i64);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            (-1..=1).all(|dy| {
                (-1..=1).all(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    !(0..w).contains(&nx) || !(0..h).contains(&ny) || mask[(ny * w + nx) as usize]
                })
            })
        })
        .collect()
}

#[test]
fn ods_eyes_match_the_ray_caster() {
    let ods = OdsCamera::with_default_merge(EYE.0, EYE.1, 0.064).unwrap();
    for (name, scene) in scenes() {
        let (pano, mesh) = capture(&scene);
        let gpu = Scene::new(&mesh).unwrap();
        let eyes = render_eyes(&gpu, &ods, OdsMethod::Fast).unwrap();
        for (eye, frame) in [Eye::Left, Eye::Right].into_iter().zip(&eyes) {
            let truth = rgb8(scene.render_ods(&ods, eye));
            let mask = erode(&scene.ods_visibility_mask(&ods, eye), ods.width, ods.height);
            let db = psnr(&finish(&pano, frame), &truth, Some(&mask)).unwrap();
            assert!(db >= 30.0, "{name}, {eye:?} eye: {db:.1} dB vs the ray caster");
        }
    }
}

#[test]
fn pinhole_views_match_the_ray_caster() {
    // 2.2 px per degree, below the source's 2.8: the view shows what the mesh resolves.
    let cam = Pinhole::from_hfov(200, 150, 90.0).unwrap();
    // Moved 20 cm right, 10 cm up and 15 cm forward, turned 30° right and 10° down.
    let pose = Pose::from_yaw_pitch_roll(30f64.to_radians(), -10f64.to_radians(), 0.0, DVec3::new(0.2, -0.1, 0.15));
    for (name, scene) in scenes() {
        let (pano, mesh) = capture(&scene);
        let gpu = Scene::new(&mesh).unwrap();
        let frame = render_pinhole(&gpu, &cam, &pose).unwrap();
        let dir = |x: u32, y: u32| pose.transform_vector(cam.ray(f64::from(x), f64::from(y))).normalize();
        let img = Backdrop::new(&pano, Fill::Backdrop).composite(&frame, dir);
        let truth = rgb8(scene.render_pinhole(&cam, &pose));
        let mask = erode(&scene.pinhole_visibility_mask(&cam, &pose), cam.width, cam.height);
        let db = psnr(&img, &truth, Some(&mask)).unwrap();
        assert!(db >= 30.0, "{name}: pinhole view {db:.1} dB vs the ray caster");
    }
}

#[test]
fn fast_and_columns_methods_agree() {
    let ods = OdsCamera::with_default_merge(EYE.0, EYE.1, 0.064).unwrap();
    for (name, scene) in scenes() {
        let (pano, mesh) = capture(&scene);
        let gpu = Scene::new(&mesh).unwrap();
        let fast = render_eyes(&gpu, &ods, OdsMethod::Fast).unwrap();
        let cols = render_eyes(&gpu, &ods, OdsMethod::Columns(ColumnOptions::default())).unwrap();
        for i in 0..2 {
            let db = psnr(&finish(&pano, &fast[i]), &finish(&pano, &cols[i]), None).unwrap();
            assert!(db >= 35.0, "{name}, eye {i}: fast vs columns {db:.1} dB");
        }
    }
}

#[test]
fn zero_ipd_gives_identical_eyes_equal_to_the_mono_panorama() {
    let ods = OdsCamera::with_default_merge(EYE.0, EYE.1, 0.0).unwrap();
    let mono_cam = PanoCamera::Equirect(Equirect::new(EYE.0, EYE.1).unwrap());
    for (name, scene) in scenes() {
        let (pano, mesh) = capture(&scene);
        let gpu = Scene::new(&mesh).unwrap();
        let [l, r] = render_eyes(&gpu, &ods, OdsMethod::Fast).unwrap();
        let mono = finish(&pano, &render_panorama(&gpu, &mono_cam, &Pose::IDENTITY).unwrap());
        let (l, r) = (finish(&pano, &l), finish(&pano, &r));
        assert_eq!(l, r, "{name}: eyes differ at zero IPD");
        let db = psnr(&l, &mono, None).unwrap();
        assert!(db >= 35.0, "{name}: zero-IPD eye vs mono re-render {db:.1} dB");
        // And the mono re-render is the source panorama itself.
        let src = rgb8(pano.image.clone());
        let db = psnr(&mono, &src, None).unwrap();
        assert!(db >= 35.0, "{name}: mono re-render vs source {db:.1} dB");
    }
}

#[test]
fn near_objects_shift_the_right_way_in_each_eye() {
    let mesh = common::marker_mesh();
    let gpu = Scene::new(&mesh).unwrap();
    let ods = OdsCamera::with_default_merge(512, 256, 0.064).unwrap();
    for method in [OdsMethod::Fast, OdsMethod::Columns(ColumnOptions::default())] {
        let [l, r] = render_eyes(&gpu, &ods, method).unwrap();
        let (xl, xr) = (common::red_centroid(&l.to_rgb()), common::red_centroid(&r.to_rgb()));
        // The left eye sits to the left, so it sees the marker further right: its tangent ray
        // through the marker turns by asin(0.032 / 0.5) = 3.7° = 5.2 columns.
        let expected = 2.0 * (0.032f64 / 0.5).asin() * 512.0 / std::f64::consts::TAU;
        assert!(xl > xr, "{method:?}: left eye x {xl:.1} ≤ right eye x {xr:.1}: eyes swapped");
        assert!((xl - xr - expected).abs() < 1.5, "{method:?}: disparity {:.1} px, expected {expected:.1}", xl - xr);
    }
}

#[test]
fn the_seam_column_is_continuous() {
    // The box room's back wall spans the ±180° seam. Each eye's first and last columns must be
    // covered (no crack) within ±80° of the horizon (nearer the poles no triangle reaches by
    // design; the backdrop fills them), and match the ray caster no worse than the other
    // columns do (a smear or a crack would make them the worst). The wall's checker has an
    // edge 0.032 m from the seam rays, so the seam columns are edge columns, like many others.
    let scene = AnalyticScene::box_room(DVec3::new(-2.0, -1.2, -3.0), DVec3::new(3.5, 1.6, 2.5));
    let (pano, mesh) = capture(&scene);
    let gpu = Scene::new(&mesh).unwrap();
    let ods = OdsCamera::with_default_merge(EYE.0, EYE.1, 0.064).unwrap();
    let (w, h) = EYE;
    let column_error = |a: &RgbImage, b: &RgbImage, x: u32| -> f64 {
        (0..h)
            .map(|y| {
                a.get_pixel(x, y)
                    .0
                    .iter()
                    .zip(b.get_pixel(x, y).0)
                    .map(|(p, q)| (f64::from(*p) - f64::from(q)).abs())
                    .sum::<f64>()
            })
            .sum::<f64>()
            / f64::from(h)
    };
    for method in [OdsMethod::Fast, OdsMethod::Columns(ColumnOptions::default())] {
        let eyes = render_eyes(&gpu, &ods, method).unwrap();
        for (eye, f) in [Eye::Left, Eye::Right].into_iter().zip(&eyes) {
            let img = finish(&pano, f);
            let truth = rgb8(scene.render_ods(&ods, eye));
            let eq = Equirect::new(w, h).unwrap();
            for y in (0..h).filter(|&y| eq.y_to_phi(f64::from(y)).abs() < 80f64.to_radians()) {
                assert!(f.covered(0, y) && f.covered(w - 1, y), "{method:?} {eye:?}: seam crack at row {y}");
            }
            let worst_inside = (2..w - 2).map(|x| column_error(&img, &truth, x)).fold(0.0, f64::max);
            for x in [0, 1, w - 2, w - 1] {
                let e = column_error(&img, &truth, x);
                assert!(
                    e <= worst_inside,
                    "{method:?} {eye:?}: column {x} error {e:.2} > worst inside {worst_inside:.2}"
                );
            }
        }
    }
}

/// Both ODS eyes of `mesh`: the frames and them composited over `pano` at infinity.
fn ods_frames(pano: &Panorama, mesh: &Mesh, ods: &OdsCamera) -> (Vec<Frame>, Vec<RgbImage>) {
    let gpu = Scene::new(mesh).unwrap();
    let frames = render_eyes(&gpu, ods, OdsMethod::Fast).unwrap();
    let images = frames.iter().map(|f| finish(pano, f)).collect();
    (frames.into(), images)
}

/// Both ODS eyes of `mesh`, composited over `pano` at infinity.
fn ods_eyes(pano: &Panorama, mesh: &Mesh, ods: &OdsCamera) -> Vec<RgbImage> {
    ods_frames(pano, mesh, ods).1
}

/// Scenes with near objects in front of surfaces (the rooms have none).
fn occluded_scenes() -> Vec<(&'static str, AnalyticScene)> {
    vec![("floor and objects", AnalyticScene::floor_and_objects()), ("pillar room", AnalyticScene::pillar_room())]
}

#[test]
fn the_far_layer_fills_ods_disocclusions_and_changes_nothing_else() {
    let ods = OdsCamera::with_default_merge(EYE.0, EYE.1, 0.064).unwrap();
    let cam = PanoCamera::Equirect(Equirect::new(SRC.0, SRC.1).unwrap());
    for (name, scene) in occluded_scenes() {
        let (img, depth) = scene.render_panorama(&cam);
        let pano = Panorama::from_srgb(cam, img);
        let (today, before) = ods_frames(&pano, &mesh_of(&pano, &depth, None), &ods);
        let after = ods_eyes(&pano, &mesh_of(&pano, &depth, Some(layers(0.0))), &ods);
        for (k, eye) in [Eye::Left, Eye::Right].into_iter().enumerate() {
            let truth = rgb8(scene.render_ods(&ods, eye));
            let hidden = scene.ods_disocclusion_mask(&ods, eye);
            let n = hidden.iter().filter(|&&h| h).count();
            let (db_before, db_after) =
                (psnr(&before[k], &truth, Some(&hidden)).unwrap(), psnr(&after[k], &truth, Some(&hidden)).unwrap());
            println!("{name}, {eye:?} eye: {n} disoccluded px, PSNR there {db_before:.2} → {db_after:.2} dB");
            assert!(db_after > db_before + 0.5, "{name} {eye:?}: {db_before:.2} → {db_after:.2} dB");
            // Elsewhere the far layer only shows where today's mesh left a hole: the cut's gap,
            // a pixel wide at each silhouette. Every pixel today's mesh covered is unchanged.
            let shown: Vec<bool> = hidden.iter().map(|h| !h).collect();
            let w = EYE.0;
            let covered: Vec<bool> =
                (0..shown.len()).map(|i| shown[i] && today[k].covered(i as u32 % w, i as u32 / w)).collect();
            let gaps = shown.iter().zip(&covered).filter(|(s, c)| **s && !**c).count();
            let same = psnr(&after[k], &before[k], Some(&covered)).unwrap();
            let all = psnr(&after[k], &before[k], Some(&shown)).unwrap();
            let (truth_before, truth_after) =
                (psnr(&before[k], &truth, Some(&shown)).unwrap(), psnr(&after[k], &truth, Some(&shown)).unwrap());
            println!(
                "{name}, {eye:?} eye: outside them, layers vs none {same:.1} dB where today's mesh covers, \
                 {all:.1} dB with its {gaps} uncovered px; vs the ray caster {truth_before:.2} → {truth_after:.2} dB"
            );
            assert!(same >= 60.0, "{name} {eye:?}: {same:.1} dB against today where today's mesh covers");
            assert!(truth_after >= truth_before, "{name} {eye:?}: {truth_before:.2} → {truth_after:.2} dB outside");
            // And on the gap pixels alone, the only ones that change, the eyes get closer to the truth.
            let gap: Vec<bool> = shown.iter().zip(&covered).map(|(s, c)| *s && !*c).collect();
            let (gap_before, gap_after) =
                (psnr(&before[k], &truth, Some(&gap)).unwrap(), psnr(&after[k], &truth, Some(&gap)).unwrap());
            println!(
                "{name}, {eye:?} eye: on the {gaps} uncovered px (gaps, sky) vs the ray caster {gap_before:.2} → {gap_after:.2} dB"
            );
            assert!(gap_after > gap_before, "{name} {eye:?}: gap pixels {gap_before:.2} → {gap_after:.2} dB");
        }
    }
}

#[test]
fn the_far_layer_fills_what_pinhole_views_moved_10_to_30_cm_uncover() {
    let cam = Pinhole::from_hfov(200, 150, 90.0).unwrap();
    let src = PanoCamera::Equirect(Equirect::new(SRC.0, SRC.1).unwrap());
    let dir = DVec3::new(0.8, -0.2, 0.55).normalize();
    for (name, scene) in occluded_scenes() {
        let (img, depth) = scene.render_panorama(&src);
        let pano = Panorama::from_srgb(src, img);
        let plain = mesh_of(&pano, &depth, None);
        let gpu_plain = Scene::new(&plain).unwrap();
        for moved in [0.1, 0.2, 0.3] {
            let layered = mesh_of(&pano, &depth, Some(layers(moved)));
            let gpu = Scene::new(&layered).unwrap();
            for yaw in [-30.0f64, 30.0, 150.0] {
                let pose = Pose::from_yaw_pitch_roll(yaw.to_radians(), -10f64.to_radians(), 0.0, dir * moved);
                let ray = |x: u32, y: u32| pose.transform_vector(cam.ray(f64::from(x), f64::from(y))).normalize();
                let view = |g: &Scene| {
                    Backdrop::new(&pano, Fill::Backdrop).composite(&render_pinhole(g, &cam, &pose).unwrap(), ray)
                };
                let (before, after) = (view(&gpu_plain), view(&gpu));
                let truth = rgb8(scene.render_pinhole(&cam, &pose));
                let hidden = scene.pinhole_disocclusion_mask(&cam, &pose);
                let n = hidden.iter().filter(|&&h| h).count();
                if n < 20 {
                    continue;
                }
                let (db_before, db_after) =
                    (psnr(&before, &truth, Some(&hidden)).unwrap(), psnr(&after, &truth, Some(&hidden)).unwrap());
                println!(
                    "{name}, moved {moved} m, yaw {yaw}°: {n} disoccluded px, PSNR {db_before:.2} → {db_after:.2} dB"
                );
                assert!(db_after > db_before, "{name} {moved} m yaw {yaw}: {db_before:.2} → {db_after:.2} dB");
            }
        }
    }
}

/// `depth` box-filtered over `(2r + 1)²` pixels in inverse depth (columns wrap; pixels without
/// depth left out): the soft edges of a network's depth, from exact depth.
fn smoothed(depth: &DepthMap, r: i64) -> DepthMap {
    let (w, h) = (i64::from(depth.width), i64::from(depth.height));
    DepthMap::from_fn(depth.width, depth.height, |x, y| {
        if !depth.get(x, y).is_finite() {
            return f32::NAN;
        }
        let (mut sum, mut n) = (0.0f64, 0.0f64);
        for dy in -r..=r {
            for dx in -r..=r {
                let (sx, sy) = ((i64::from(x) + dx).rem_euclid(w), (i64::from(y) + dy).clamp(0, h - 1));
                let d = depth.get(sx as u32, sy as u32);
                if d.is_finite() {
                    sum += 1.0 / f64::from(d);
                    n += 1.0;
                }
            }
        }
        (n / sum) as f32
    })
}

#[test]
fn with_the_far_layer_exact_depth_beats_smoothed_depth() {
    let scene = AnalyticScene::pillar_room();
    let ods = OdsCamera::with_default_merge(EYE.0, EYE.1, 0.064).unwrap();
    let cam = PanoCamera::Equirect(Equirect::new(SRC.0, SRC.1).unwrap());
    let (img, exact) = scene.render_panorama(&cam);
    let pano = Panorama::from_srgb(cam, img);
    let soft = smoothed(&exact, 3);
    let truth: Vec<RgbImage> = [Eye::Left, Eye::Right].iter().map(|&e| rgb8(scene.render_ods(&ods, e))).collect();
    let score = |depth: &DepthMap, l: Option<LayerOptions>| {
        let eyes = ods_eyes(&pano, &mesh_of(&pano, depth, l), &ods);
        eyes.iter().zip(&truth).map(|(e, t)| psnr(e, t, None).unwrap()).sum::<f64>() / 2.0
    };
    let (exact_before, soft_before) = (score(&exact, None), score(&soft, None));
    let (exact_after, soft_after) = (score(&exact, Some(layers(0.0))), score(&soft, Some(layers(0.0))));
    println!(
        "pillar room, ODS eyes vs the ray caster: no layers exact {exact_before:.2} dB, smoothed {soft_before:.2} dB"
    );
    println!("pillar room, ODS eyes vs the ray caster: layers exact {exact_after:.2} dB, smoothed {soft_after:.2} dB");
    assert!(
        exact_before < soft_before,
        "the scene must show the problem: exact {exact_before:.2} ≥ smoothed {soft_before:.2}"
    );
    assert!(exact_after > soft_after, "exact {exact_after:.2} ≤ smoothed {soft_after:.2} dB with layers");
}
