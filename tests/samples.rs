//! The bundled analytic sample is exactly what the ray caster makes, so it can be regenerated:
//! `CYLSTEREO_REGENERATE=1 cargo test --release --test it samples::` rewrites it.

use crate::common;

use cylstereo::camera::{Equirect, PanoCamera};
use cylstereo::io::MemoryBudget;
use cylstereo::pano::{read_depth, srgb8, write_depth_exr, write_png};
use cylstereo::render::raycast::AnalyticScene;

#[test]
fn the_analytic_sample_is_the_ray_casters_scene() {
    let cam = PanoCamera::Equirect(Equirect::new(2048, 1024).unwrap());
    let (img, depth) = AnalyticScene::floor_and_objects().render_panorama(&cam);
    let (png, exr) = (common::sample("objects.png"), common::sample("objects_depth.exr"));
    if std::env::var_os("CYLSTEREO_REGENERATE").is_some() {
        write_png(&png, true, &srgb8(&img)).unwrap();
        write_depth_exr(&exr, &depth, true).unwrap();
    }
    let bundled = image::open(&png).unwrap().to_rgb8();
    assert!(bundled == srgb8(&img).to_rgb8(), "{} differs from the ray caster's image", png.display());
    let bundled = read_depth(&exr, MemoryBudget::default()).unwrap();
    let same = bundled.data.iter().zip(&depth.data).all(|(a, b)| a == b || (a.is_nan() && b.is_nan()));
    assert!(same && bundled.width == 2048, "{} differs from the exact depth", exr.display());
}
