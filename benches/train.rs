//! Training-step time and peak memory: burn (flex CPU backend) against the same model, losses
//! and Adam step in PyTorch on the CPU (`benches/peer_train.py`), at 4×3×128×512 (batch 4,
//! target plus two sources), depth-net widths 1.0 and 0.25, both sides on 2 threads.
//!
//! Reports per width: median step time (ms) over the timed runs after one warm-up step, peak
//! resident memory (MiB, the process's high-water mark over warm-up and timed runs), and the
//! burn/PyTorch ratios. Each case runs in a fresh process so peaks do not carry over. The peer
//! needs `torch` for the Python named by `TRAIN_PEER_PYTHON` (default `python3`); without it only
//! burn's numbers are printed. `TRAIN_BENCH_RUNS` sets the timed runs (default 3).

use burn::optim::AdamConfig;
use burn::tensor::{Device, Distribution, Tensor};
use cylstereo::camera::Cylinder;
use cylstereo::depth::DispNetConfig;
use cylstereo::train::data::Batch;
use cylstereo::train::loss::{LossConfig, Objective};
use cylstereo::train::models::TrainModels;
use cylstereo::train::pose_net::PoseNetConfig;
use cylstereo::train::step::train_step;
use cylstereo::train::view::CylView;
use std::process::Command;
use std::time::Instant;

/// Threads for both sides: the benchmark machine's core count, fixed so runs compare.
const THREADS: usize = 2;
/// Environment variable that makes this binary run one burn case and print JSON.
const CASE_VAR: &str = "TRAIN_BENCH_CASE";
/// The benchmark size: batch 4 of 3×128×512.
const BATCH: usize = 4;
const SIZE: (usize, usize) = (512, 128);
/// The widths compared.
const WIDTHS: [f64; 2] = [1.0, 0.25];

fn peak_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:")?.trim().strip_suffix("kB")?.trim().parse().ok())
        .unwrap_or(0.0);
    kib / 1024.0
}

/// One burn case in this process: prints `{"median_ms", "peak_mib"}`.
fn run_case(width: f64, runs: usize) {
    let device = Device::flex().autodiff();
    device.seed(0);
    let (w, h) = SIZE;
    let mut models = TrainModels::init(DispNetConfig::new(width), PoseNetConfig::default(), &device);
    let mut optim = AdamConfig::new().with_beta_1(0.9).init();
    let cyl = Cylinder::new(w as u32, h as u32, std::f64::consts::PI * h as f64 / w as f64).unwrap();
    let objective = Objective::new(LossConfig::default(), CylView::full(cyl), &device);
    let img = || Tensor::<4>::random([BATCH, 3, h, w], Distribution::Uniform(0.0, 1.0), &device);
    let batch = Batch { target: img(), sources: vec![img(), img()], depth: None };
    let mut times = Vec::new();
    for i in 0..=runs {
        let t0 = Instant::now();
        let (next, _) = train_step(models, &mut optim, &objective, &batch, 2e-4);
        models = next;
        if i > 0 {
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
    }
    times.sort_by(f64::total_cmp);
    println!("{{\"median_ms\": {}, \"peak_mib\": {}}}", times[times.len() / 2], peak_mib());
}

fn field(json: &str, key: &str) -> Option<f64> {
    let v: serde_json::Value = serde_json::from_str(json.lines().last()?).ok()?;
    v[key].as_f64()
}

fn main() {
    let runs: usize = std::env::var("TRAIN_BENCH_RUNS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    if let Ok(w) = std::env::var(CASE_VAR) {
        run_case(w.parse().expect("width"), runs);
        return;
    }
    let python = std::env::var("TRAIN_PEER_PYTHON").unwrap_or_else(|_| "python3".into());
    let peer_script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/peer_train.py");
    println!(
        "train step, {BATCH}x3x{}x{} (target + 2 sources), {THREADS} threads, median of {runs} runs",
        SIZE.1, SIZE.0
    );
    println!(
        "{:>6} {:>10} {:>10} {:>7} {:>10} {:>10} {:>7}",
        "width", "burn ms", "torch ms", "ratio", "burn MiB", "torch MiB", "ratio"
    );
    for width in WIDTHS {
        let out = Command::new(std::env::current_exe().unwrap())
            .env(CASE_VAR, width.to_string())
            .env("TRAIN_BENCH_RUNS", runs.to_string())
            .env("RAYON_NUM_THREADS", THREADS.to_string())
            .output()
            .expect("bench re-runs itself");
        let burn = String::from_utf8_lossy(&out.stdout).to_string();
        let (b_ms, b_mib) = (field(&burn, "median_ms").expect("burn case output"), field(&burn, "peak_mib").unwrap());
        let peer = Command::new(&python)
            .arg(&peer_script)
            .args(["--width", &width.to_string(), "--size", &format!("{}x{}", SIZE.0, SIZE.1)])
            .args(["--batch", &BATCH.to_string(), "--runs", &runs.to_string(), "--threads", &THREADS.to_string()])
            .env("OMP_NUM_THREADS", THREADS.to_string())
            .output();
        let peer = match peer {
            Ok(o) if o.status.success() => Some(String::from_utf8_lossy(&o.stdout).to_string()),
            Ok(o) => {
                eprintln!("peer failed: {}", String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or(""));
                None
            }
            Err(e) => {
                eprintln!("peer not run ({python}: {e})");
                None
            }
        };
        let p_ms = peer.as_deref().and_then(|p| field(p, "median_ms"));
        let p_mib = peer.as_deref().and_then(|p| field(p, "peak_mib"));
        let fmt = |v: Option<f64>, d: usize| v.map_or("-".into(), |v| format!("{v:.d$}"));
        println!(
            "{width:>6} {b_ms:>10.0} {:>10} {:>7} {b_mib:>10.0} {:>10} {:>7}",
            fmt(p_ms, 0),
            fmt(p_ms.map(|p| b_ms / p), 2),
            fmt(p_mib, 0),
            fmt(p_mib.map(|p| b_mib / p), 2),
        );
    }
}
