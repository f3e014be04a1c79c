//! Depth-network forward pass: burn (flex CPU backend) against a peer running the same
//! architecture and the same weights on onnxruntime (`benches/peer_dispnet.py`), at
//! 1×3×128×512 and 1×3×512×2048, widths 1.0 and 0.25, both on 2 threads.
//!
//! Reports per case: median forward time (ms), peak memory above the loaded model (MiB, the
//! process's resident high-water mark over the warm-up and timed runs), their burn/peer ratios,
//! the largest difference between the two networks' finest disparity (they must agree), and
//! where burn's time goes (convolution, wrap-padding copies, upsampling, concatenation,
//! element-wise).
//!
//! Each side runs every case in a fresh process so peaks do not carry over. The peer needs
//! `onnxruntime onnx numpy` for the Python named by `DEPTH_PEER_PYTHON` (default `python3`);
//! without them only burn's numbers are printed. `DEPTH_BENCH_RUNS` sets the timed runs
//! (default 3); `DEPTH_BENCH_QUICK=1` runs only the small size.

use burn::tensor::{Device, Tensor, TensorData};
use cylstereo::depth::{DispNetConfig, OPS, OpProfile, WeightsInfo, save_weights};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// Threads for both sides: the benchmark machine's core count, fixed so runs compare.
const THREADS: usize = 2;
/// Environment variable that makes this binary run one burn case and print JSON.
const CASE_VAR: &str = "DEPTH_BENCH_CASE";

fn vm_kib(key: &str) -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(':')?.trim().strip_suffix("kB")?.trim().parse().ok())
        .unwrap_or(0)
}

/// Resets the resident high-water mark to the current size (Linux `clear_refs` 5).
fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn random_input(h: usize, w: usize) -> Vec<f32> {
    // A fixed LCG so both sides see the same image.
    let mut s = 0x2545_f491_u32;
    (0..3 * h * w)
        .map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        })
        .collect()
}

/// Child: loads the weights, times the forward pass, prints one JSON line.
fn run_case(spec: &str) {
    let parts: Vec<&str> = spec.split(',').collect();
    let (weights, input, output) = (Path::new(parts[0]), Path::new(parts[1]), Path::new(parts[2]));
    let (h, w, runs): (usize, usize, usize) = (parts[3].parse().unwrap(), parts[4].parse().unwrap(), parts[5].parse().unwrap());
    let device = Device::flex();
    let (model, _) = cylstereo::depth::load_weights(weights, &device).expect("bench weights");
    let bytes = std::fs::read(input).unwrap();
    let data: Vec<f32> = bytes.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect();
    let x = Tensor::<4>::from_data(TensorData::new(data, [1, 3, h, w]), &device);
    reset_peak();
    let base = vm_kib("VmRSS");
    let warm = model.forward(x.clone());
    let finest: Vec<f32> = warm.finest().clone().into_data().try_into_vec().unwrap();
    drop(warm);
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        let out = model.forward(x.clone());
        // Reading the result back forces completion on any backend.
        let _ = out.finest().clone().into_data();
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let peak = vm_kib("VmHWM");
    let mut profile = OpProfile::enabled();
    let t = Instant::now();
    let _ = model.forward_profiled(x, &mut profile).finest().clone().into_data();
    let profiled = t.elapsed().as_secs_f64() * 1e3;
    std::fs::write(output, finest.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
    times.sort_by(f64::total_cmp);
    let ops: Vec<String> = OPS.iter().map(|&op| format!("{:.1}", profile.get(op).as_secs_f64() * 1e3)).collect();
    println!(
        "{{\"median_ms\": {}, \"peak_mib\": {}, \"profiled_ms\": {profiled}, \"ops_ms\": [{}]}}",
        times[times.len() / 2],
        peak.saturating_sub(base) as f64 / 1024.0,
        ops.join(", ")
    );
}

fn json_field(json: &str, key: &str) -> Option<f64> {
    let v: serde_json::Value = serde_json::from_str(json.lines().last()?).ok()?;
    v.get(key)?.as_f64()
}

fn read_f32(path: &Path) -> Vec<f32> {
    std::fs::read(path).unwrap().chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect()
}

fn main() {
    if let Ok(spec) = std::env::var(CASE_VAR) {
        run_case(&spec);
        return;
    }
    let runs: usize = std::env::var("DEPTH_BENCH_RUNS").ok().and_then(|r| r.parse().ok()).unwrap_or(3);
    let python = std::env::var("DEPTH_PEER_PYTHON").unwrap_or_else(|_| "python3".into());
    let peer = cylstereo_root().join("benches/peer_dispnet.py");
    let quick = std::env::var("DEPTH_BENCH_QUICK").is_ok_and(|v| v == "1");
    let sizes: &[(usize, usize)] = if quick { &[(128, 512)] } else { &[(128, 512), (512, 2048)] };
    let dir = tempfile::tempdir().unwrap();
    println!("depth forward, {THREADS} threads, median of {runs} runs (burn flex vs onnxruntime peer, same weights)");
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>7} {:>9} {:>9} {:>7} {:>9}   burn time: {}",
        "width", "input", "burn ms", "peer ms", "ratio", "burn MiB", "peer MiB", "ratio", "max diff",
        OPS.iter().map(|o| format!("{o:?}")).collect::<Vec<_>>().join(" / ")
    );
    for &width in &[1.0, 0.25] {
        for &(h, w) in sizes {
            let weights = dir.path().join(format!("w{width}.safetensors"));
            if !weights.exists() {
                let device = Device::flex();
                device.seed(1);
                let config = DispNetConfig::new(width);
                let info = WeightsInfo::untrained(config, (w as u32, h as u32), 1.0, 1);
                save_weights(&weights, &config.init(&device), &info, true).unwrap();
            }
            let input = dir.path().join(format!("in{h}.f32"));
            std::fs::write(&input, random_input(h, w).iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
            let (burn_out, peer_out) = (dir.path().join("burn.f32"), dir.path().join("peer.f32"));
            let spec = format!("{},{},{},{h},{w},{runs}", weights.display(), input.display(), burn_out.display());
            let child = Command::new(std::env::current_exe().unwrap())
                .env(CASE_VAR, spec)
                .env("RAYON_NUM_THREADS", THREADS.to_string())
                .output()
                .expect("bench child runs");
            let burn = String::from_utf8_lossy(&child.stdout).into_owned();
            assert!(child.status.success(), "burn case failed: {}", String::from_utf8_lossy(&child.stderr));
            let peer = Command::new(&python)
                .arg(&peer)
                .args(["--weights", &weights.to_string_lossy(), "--input", &input.to_string_lossy()])
                .args(["--output", &peer_out.to_string_lossy(), "--height", &h.to_string(), "--width", &w.to_string()])
                .args(["--threads", &THREADS.to_string(), "--runs", &runs.to_string()])
                .env("OMP_NUM_THREADS", THREADS.to_string())
                .output();
            let peer = match peer {
                Ok(o) if o.status.success() => Some(String::from_utf8_lossy(&o.stdout).into_owned()),
                Ok(o) => {
                    eprintln!("peer failed: {}", String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or(""));
                    None
                }
                Err(e) => {
                    eprintln!("peer not run ({python}: {e})");
                    None
                }
            };
            let b_ms = json_field(&burn, "median_ms").unwrap();
            let b_mib = json_field(&burn, "peak_mib").unwrap();
            let ops = serde_json::from_str::<serde_json::Value>(burn.lines().last().unwrap()).unwrap()["ops_ms"].clone();
            let ops: Vec<String> = ops.as_array().unwrap().iter().map(|v| format!("{:.0}", v.as_f64().unwrap())).collect();
            let (p_ms, p_mib, diff) = match &peer {
                Some(p) => {
                    let (a, b) = (read_f32(&burn_out), read_f32(&peer_out));
                    let d = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
                    (json_field(p, "median_ms"), json_field(p, "peak_mib"), Some(d))
                }
                None => (None, None, None),
            };
            let fmt = |v: Option<f64>, p: usize| v.map_or("-".into(), |v| format!("{v:.p$}"));
            println!(
                "{width:>6} {:>10} {b_ms:>10.1} {:>10} {:>7} {b_mib:>9.1} {:>9} {:>7} {:>9}   {} ms",
                format!("{h}x{w}"),
                fmt(p_ms, 1),
                fmt(p_ms.map(|p| b_ms / p), 2),
                fmt(p_mib, 1),
                fmt(p_mib.map(|p| b_mib / p.max(1e-3)), 2),
                diff.map_or("-".into(), |d| format!("{d:.1e}")),
                ops.join(" / ")
            );
        }
    }
}

fn cylstereo_root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}
