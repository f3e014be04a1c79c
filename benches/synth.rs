//! Synthetic data speed, per world kind: frames per second of the ray tracer with shadows and
//! ambient occlusion at 512×128 (cylinder, ±45°) and 1024×512 (equirectangular), beside the
//! flat-shaded tracer measured in the same run, and of the whole `synth` pipeline (render,
//! camera look, PNG/EXR writing) for a small mixed dataset, with the projected time of the next
//! model's training set against the 60-minute target. The machine may be shared: the load
//! average is printed before and after, and every number is measured in this run.
//!
//! `CYLSTEREO_SYNTH_ASSETS=DIR` dresses the worlds with the fetched photo textures and models
//! (`scripts/fetch-synth-assets.sh DIR`); without it the worlds are procedural.

use cylstereo::camera::{PanoCamera, ProjectionKind};
use cylstereo::synth::dataset::{DatasetConfig, drive_samples_for, generate_world};
use cylstereo::synth::shade::ShadeOptions;
use cylstereo::synth::{Assets, RenderOptions, Scene, WorldKind, render, write_dataset_with};
use std::time::Instant;

/// The next model's training set: 3 kinds × 5 worlds × 4 walks or drives × 250 frames.
const TRAINING_FRAMES: f64 = 3.0 * 5.0 * 4.0 * 250.0;
/// Its frame: 512×256 on a cylinder of h_max 2 (±63°), one 360° crop.
const TRAINING_SIZE: (u32, u32) = (512, 256);
/// The target for the training set (s).
const TARGET_S: f64 = 60.0 * 60.0;

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map_or_else(|_| "n/a".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

/// Median frames per second over three passes of rendering `frames` poses of drive 0.
fn render_fps(
    cfg: &DatasetConfig,
    scene: &Scene,
    kind: WorldKind,
    camera: &PanoCamera,
    frames: usize,
    shade: ShadeOptions,
) -> f64 {
    let drive = drive_samples_for(cfg, scene, kind, 0, 11);
    let mut times = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        for (i, s) in drive.iter().take(frames).enumerate() {
            let opts = RenderOptions { noise: 0.0, seed: 1, frame: i as u64, shade };
            std::hint::black_box(render(&scene.at(s.time), camera, &s.pose, &opts));
        }
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    frames.min(drive.len()) as f64 / times[1]
}

fn main() {
    println!("threads: {}, load average before: {}", rayon::current_num_threads(), load());
    let assets = match std::env::var_os("CYLSTEREO_SYNTH_ASSETS") {
        Some(dir) => cylstereo::synth::assets::load(std::path::Path::new(&dir)).expect("assets load"),
        None => Assets::default(),
    };
    println!(
        "assets: {} textures, {} photo textures, {} models",
        assets.textures.textures.len(),
        assets.photos.len(),
        assets.models.len()
    );
    let cfg = DatasetConfig { frames: 60, ..DatasetConfig::v2() };
    let small = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).unwrap();
    let large = PanoCamera::new(ProjectionKind::Equirect, 1024, 512).unwrap();
    let training = PanoCamera::new(ProjectionKind::Cylinder { h_max: 2.0 }, TRAINING_SIZE.0, TRAINING_SIZE.1).unwrap();
    let mut training_fps = Vec::new();
    for kind in WorldKind::ALL {
        let t = Instant::now();
        let scene = Scene::new(generate_world(&cfg, kind, 0, &assets));
        println!(
            "{kind}: {} static primitives, {} movers, {} meshes, generated in {:.3} s",
            scene.world.statics.len(),
            scene.world.movers.len(),
            scene.world.meshes.len(),
            t.elapsed().as_secs_f64()
        );
        let flat = render_fps(&cfg, &scene, kind, &small, 30, ShadeOptions::FLAT);
        let full = render_fps(&cfg, &scene, kind, &small, 30, ShadeOptions::default());
        println!(
            "  512x128 cylinder: {full:.1} frames/s with shadows + AO (target ≥ 10: ×{:.2}); flat shading {flat:.1} frames/s (×{:.2} the cost)",
            full / 10.0,
            flat / full
        );
        let big = render_fps(&cfg, &scene, kind, &large, 4, ShadeOptions::default());
        println!("  1024x512 equirect: {big:.2} frames/s with shadows + AO (target ≥ 2: ×{:.2})", big / 2.0);
        let tr = render_fps(&cfg, &scene, kind, &training, 8, ShadeOptions::default());
        println!("  {}x{} cylinder h_max 2 (training set): {tr:.1} frames/s", TRAINING_SIZE.0, TRAINING_SIZE.1);
        training_fps.push(tr);
    }

    let dir = tempfile::tempdir().unwrap();
    let cfg = DatasetConfig {
        towns: 2,
        drives: 1,
        frames: 20,
        width: TRAINING_SIZE.0,
        height: TRAINING_SIZE.1,
        h_max: 2.0,
        fovs: vec![360],
        ..DatasetConfig::v2()
    };
    let t = Instant::now();
    let summary = write_dataset_with(&cfg, &assets, dir.path(), false, &|| {}).unwrap();
    let secs = t.elapsed().as_secs_f64();
    let e2e = summary.frames as f64 / secs;
    let projected = TRAINING_FRAMES / e2e;
    println!(
        "synth {}x{} end to end, all kinds (6 world generations, render, camera look, PNG + EXR + mask): {e2e:.1} frames/s",
        TRAINING_SIZE.0, TRAINING_SIZE.1
    );
    println!(
        "projected training set ({TRAINING_FRAMES} frames): {:.1} min (target 60 min; projected/target = {:.2}); render-only mean {:.1} frames/s",
        projected / 60.0,
        projected / TARGET_S,
        training_fps.iter().sum::<f64>() / training_fps.len() as f64
    );
    println!("load average after: {}", load());
}
