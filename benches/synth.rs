//! Synthetic data speed: frames per second of the ray tracer at 512×128 and 2048×512, and of the
//! whole `synth` pipeline (render + PNG/EXR for all four FOV crops) at 512×128, with the
//! projected time of the paper-sized training set (4 towns × 5 drives × 1000 frames at 512×128)
//! against the 30-minute target. The machine may be shared: the load average is printed before
//! and after, and every number is measured in this run.

use cylstereo::camera::Cylinder;
use cylstereo::synth::{DatasetConfig, DriveConfig, RenderOptions, Rig, Scene, Town, TownConfig, render, simulate, write_dataset};
use std::time::Instant;

/// Frames of the full training set: 4 towns × 5 drives × 1000 frames.
const TRAINING_FRAMES: f64 = 4.0 * 5.0 * 1000.0;
/// The target for the training set (s).
const TARGET_S: f64 = 30.0 * 60.0;

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg").map_or_else(|_| "n/a".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

/// Best-of-three frames per second of rendering `frames` poses of one drive at `w×h`.
fn render_fps(scene: &Scene, w: u32, h: u32, frames: usize) -> f64 {
    let cam = Cylinder::new(w, h, 1.0).unwrap();
    let cfg = DriveConfig { rig: Rig::Car, frames, fps: 5.0, stop_probability: 0.0, stop_duration: (0.0, 0.0) };
    let drive = simulate(&scene.town.streets, &cfg, 11);
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        for (i, s) in drive.iter().enumerate() {
            let opts = RenderOptions { noise: 0.0, seed: 1, frame: i as u64 };
            std::hint::black_box(render(&scene.at(s.time), &cam, &s.pose, &opts));
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    frames as f64 / best
}

fn main() {
    println!("threads: {}, load average before: {}", rayon::current_num_threads(), load());
    let t = Instant::now();
    let scene = Scene::new(Town::generate(&TownConfig::default(), 5));
    println!(
        "town: {} static primitives, {} actors, generated in {:.3} s",
        scene.town.statics.len(),
        scene.town.movers.len(),
        t.elapsed().as_secs_f64()
    );
    let small = render_fps(&scene, 512, 128, 50);
    println!("render 512x128:   {small:.1} frames/s (target ≥ 20 on 2 cores; ratio {:.2})", small / 20.0);
    let large = render_fps(&scene, 2048, 512, 4);
    println!("render 2048x512:  {large:.2} frames/s ({:.1}× the time of a 512x128 frame for 16× the pixels)", small / large);

    let dir = tempfile::tempdir().unwrap();
    let cfg = DatasetConfig { towns: 2, drives: 1, frames: 60, ..DatasetConfig::default() };
    let t = Instant::now();
    let summary = write_dataset(&cfg, dir.path(), false, &|| {}).unwrap();
    let secs = t.elapsed().as_secs_f64();
    let e2e = summary.frames as f64 / secs;
    let projected = TRAINING_FRAMES / e2e;
    println!(
        "synth 512x128 end to end (2 town generations, render, 4 FOV crops as PNG + EXR + mask): {e2e:.1} frames/s"
    );
    println!(
        "projected 4 towns x 5 drives x 1000 frames: {:.1} min (target 30 min; projected/target = {:.2})",
        projected / 60.0,
        projected / TARGET_S
    );
    println!("load average after: {}", load());
}
