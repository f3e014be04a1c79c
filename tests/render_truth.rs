//! The wgpu renderer against exact ray-cast ground truth (lavapipe in CI).
//!
//! Each analytic scene is ray-cast as an equirectangular panorama with exact depth, meshed like
//! any user panorama, and rendered: ODS eyes and posed pinhole views must match the ray caster's
//! exact images outside disoccluded pixels.

mod common;

use cylstereo::camera::{Equirect, Eye, OdsCamera, PanoCamera, Pinhole, Pose};
use cylstereo::mesh::{Mesh, MeshOptions, build_mesh};
use cylstereo::pano::Panorama;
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
