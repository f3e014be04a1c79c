//! Writes the bundled analytic sample: the ray caster's open scene (floor, spheres, boxes, sky)
//! as a 2048×1024 equirectangular PNG with its exact depth (EXR, metres from the vertical axis;
//! NaN for sky). Usage: `cargo run --release --example analytic_sample -- OUT_DIR`.

use cylstereo::camera::{Equirect, PanoCamera};
use cylstereo::pano::{srgb8, write_depth_exr, write_png};
use cylstereo::render::raycast::AnalyticScene;
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "assets/samples".into()));
    let cam = PanoCamera::Equirect(Equirect::new(2048, 1024)?);
    let (img, depth) = AnalyticScene::floor_and_objects().render_panorama(&cam);
    write_png(&dir.join("objects.png"), true, &srgb8(&img))?;
    write_depth_exr(&dir.join("objects_depth.exr"), &depth, true)?;
    println!("{}: objects.png, objects_depth.exr", dir.display());
    Ok(())
}
