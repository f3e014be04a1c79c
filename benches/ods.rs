//! ODS pair timing: a 2048×512 mesh → both eyes at 2048×1024 (over-under 2048×2048), by the
//! columns method and the fast method, on whatever adapter wgpu picks (lavapipe without a GPU).
//! Targets on 2-core lavapipe: fast ≤ 1.5 s and columns ≤ 10 s per pair.

use cylstereo::camera::{Cylinder, OdsCamera, PanoCamera};
use cylstereo::mesh::{MeshOptions, build_mesh};
use cylstereo::pano::{DepthMap, Panorama};
use cylstereo::render::ods_columns::ColumnOptions;
use cylstereo::render::stereo::{OdsMethod, render_eyes};
use cylstereo::render::{Renderer, Scene, psnr};
use std::time::Instant;

/// Best of this many runs (the first also warms caches and the shader JIT).
const RUNS: usize = 3;

fn main() {
    let cam = Cylinder::new(2048, 512, 1.0).unwrap();
    // A 6 × 3.2 × 8 m box room seen from 1.6 m above the floor, checker-textured.
    let depth = DepthMap::from_fn(2048, 512, |x, y| {
        let (theta, h) = cam.pixel_to_angles(f64::from(x), f64::from(y));
        let (s, c) = theta.sin_cos();
        let walls = (3.0 / s.abs()).min(4.0 / c.abs());
        let floors = 1.6 / h.abs();
        walls.min(floors) as f32
    });
    let image = image::Rgb32FImage::from_fn(2048, 512, |x, y| {
        let on = ((x / 32) + (y / 32)) % 2 == 0;
        let v = if on { 0.8 } else { 0.2 };
        image::Rgb([v, 0.5 * v + 0.2, 1.0 - v])
    });
    let pano = Panorama::from_srgb(PanoCamera::Cylinder(cam), image);
    let mesh = build_mesh(&pano, &depth, &MeshOptions::default()).unwrap();
    let renderer = Renderer::shared().expect("no adapter");
    println!("adapter: {}", renderer.ctx.describe());
    println!("mesh: {} triangles", mesh.triangle_count());
    let scene = Scene::new(&mesh).unwrap();
    let ods = OdsCamera::with_default_merge(2048, 1024, 0.064).unwrap();

    let time = |method: OdsMethod| {
        let mut best = f64::INFINITY;
        let mut frames = None;
        for _ in 0..RUNS {
            let t = Instant::now();
            let f = render_eyes(&scene, &ods, method).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            frames = Some(f);
        }
        (best, frames.unwrap())
    };
    let (fast, fast_frames) = time(OdsMethod::Fast);
    println!("fast:    {fast:.3} s per pair (target ≤ 1.5 s)");
    for sector_width in [1, 2, 4] {
        let (cols, col_frames) = time(OdsMethod::Columns(ColumnOptions { sector_width }));
        let db = psnr(&fast_frames[0].to_rgb(), &col_frames[0].to_rgb(), None).unwrap();
        println!(
            "columns: {cols:.3} s per pair with {sector_width}-column sectors (target ≤ 10 s); \
             columns/fast = {:.1}; left-eye PSNR fast vs columns {db:.1} dB",
            cols / fast
        );
    }
}
