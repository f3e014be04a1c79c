//! Depth-network forward pass: cylstereo's two CPU implementations — the inference engine
//! `depth::CpuDispNet` (`cpu`, what `cylstereo depth` runs) and burn's flex backend (`burn`, what
//! training runs) — against a peer running the same architecture and the same weights on
//! onnxruntime (`benches/peer_dispnet.py`), at 1×3×128×512 and 1×3×512×2048, widths 1.0 and
//! 0.25, all on 2 threads.
//!
//! Reports per case and engine: median forward time (ms), peak memory above the loaded model
//! (MiB, the process's resident high-water mark over the warm-up and timed runs), their
//! ours/peer ratios, the largest difference from the peer's finest disparity (they must agree),
//! and where the time goes (convolution, up-convolution, wrap-padding copies, upsampling,
//! concatenation, element-wise).
//!
//! Each side runs every case in a fresh process so peaks do not carry over, and the sides
//! alternate for `DEPTH_BENCH_ROUNDS` rounds (default 3) of `DEPTH_BENCH_RUNS` timed runs
//! (default 3) each, so load from other processes hits all alike: it prints the median of the
//! rounds' medians and the best single run of each side (the least disturbed estimate on a
//! shared machine), and the least CPU time per run (all threads; the work done, which other
//! load disturbs less than wall time). The peer needs `onnxruntime onnx numpy` for the Python
//! named by `DEPTH_PEER_PYTHON` (default `python3`); without them only cylstereo's numbers are
//! printed. `DEPTH_BENCH_QUICK=1` runs only the small size.

use burn::tensor::{Device, Tensor, TensorData};
use cylstereo::depth::{CpuDispNet, DispNetConfig, FeatureMap, OPS, OpProfile, WeightsInfo, save_weights};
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

/// CPU time (user + system, all threads) of this process in ms, from `/proc/self/stat`.
fn cpu_ms() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are the 14th and 15th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest.split_whitespace().skip(11).take(2).filter_map(|v| v.parse().ok()).collect();
    // Clock ticks are 100 Hz on Linux (USER_HZ).
    f.iter().sum::<f64>() * 10.0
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

/// Child: loads the weights, times the forward pass of one engine, prints one JSON line.
fn run_case(spec: &str) {
    let parts: Vec<&str> = spec.split(',').collect();
    let (weights, input, output) = (Path::new(parts[0]), Path::new(parts[1]), Path::new(parts[2]));
    let (h, w, runs): (usize, usize, usize) =
        (parts[3].parse().unwrap(), parts[4].parse().unwrap(), parts[5].parse().unwrap());
    let engine = Engine::parse(parts[6]);
    let device = Device::flex();
    let (model, _) = cylstereo::depth::load_weights(weights, &device).expect("bench weights");
    let bytes = std::fs::read(input).unwrap();
    let data: Vec<f32> = bytes.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect();
    let packed = CpuDispNet::new(&model);
    let map = FeatureMap::from_vec(3, h, w, data.clone());
    let x = Tensor::<4>::from_data(TensorData::new(data, [1, 3, h, w]), &device);
    // One forward pass returning the finest disparity; reading it back forces completion.
    let forward = |profile: &mut OpProfile| -> Vec<f32> {
        match engine {
            Engine::Cpu => packed.forward_profiled(&map, profile)[0].data.clone(),
            Engine::Burn => {
                model.forward_profiled(x.clone(), profile).finest().clone().into_data().try_into_vec().unwrap()
            }
        }
    };
    reset_peak();
    let base = vm_kib("VmRSS");
    let finest = forward(&mut OpProfile::disabled());
    let mut times = Vec::with_capacity(runs);
    let cpu = cpu_ms();
    for _ in 0..runs {
        let t = Instant::now();
        let _ = forward(&mut OpProfile::disabled());
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let cpu = (cpu_ms() - cpu) / runs as f64;
    let peak = vm_kib("VmHWM");
    let mut profile = OpProfile::enabled();
    let t = Instant::now();
    let _ = forward(&mut profile);
    let profiled = t.elapsed().as_secs_f64() * 1e3;
    std::fs::write(output, finest.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
    times.sort_by(f64::total_cmp);
    let ops: Vec<String> = OPS.iter().map(|&op| format!("{:.1}", profile.get(op).as_secs_f64() * 1e3)).collect();
    println!(
        "{{\"median_ms\": {}, \"min_ms\": {}, \"cpu_ms\": {cpu}, \"peak_mib\": {}, \"profiled_ms\": {profiled}, \"ops_ms\": [{}]}}",
        times[times.len() / 2],
        times[0],
        peak.saturating_sub(base) as f64 / 1024.0,
        ops.join(", ")
    );
}

/// Which of cylstereo's two CPU implementations a child runs.
#[derive(Debug, Clone, Copy)]
enum Engine {
    /// `depth::CpuDispNet`, what `cylstereo depth` uses on the CPU.
    Cpu,
    /// burn's `DispNet` on flex, what training uses.
    Burn,
}

impl Engine {
    fn parse(s: &str) -> Self {
        if s == "burn" { Self::Burn } else { Self::Cpu }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Cpu => "cpu",
            Self::Burn => "burn",
        }
    }
}

/// Runs one engine's case in a fresh process and returns its JSON.
fn run_child(engine: Engine, spec: &str) -> serde_json::Value {
    let child = Command::new(std::env::current_exe().unwrap())
        .env(CASE_VAR, format!("{spec},{}", engine.name()))
        .env("RAYON_NUM_THREADS", THREADS.to_string())
        .output()
        .expect("bench child runs");
    assert!(child.status.success(), "{} case failed: {}", engine.name(), String::from_utf8_lossy(&child.stderr));
    json(&String::from_utf8_lossy(&child.stdout)).expect("case JSON")
}

fn json(out: &str) -> Option<serde_json::Value> {
    serde_json::from_str(out.lines().last()?).ok()
}

fn read_f32(path: &Path) -> Vec<f32> {
    std::fs::read(path).unwrap().chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect()
}

/// One side's results over all rounds of a case.
#[derive(Default)]
struct Side {
    medians: Vec<f64>,
    mins: Vec<f64>,
    cpus: Vec<f64>,
    peaks: Vec<f64>,
    /// cylstereo only: per-op times of the round with the fastest run.
    ops: Vec<f64>,
}

impl Side {
    fn add(&mut self, v: &serde_json::Value) {
        let min = v["min_ms"].as_f64().unwrap();
        if self.mins.iter().all(|&m| min < m)
            && let Some(ops) = v.get("ops_ms").and_then(|o| o.as_array())
        {
            self.ops = ops.iter().filter_map(serde_json::Value::as_f64).collect();
        }
        self.medians.push(v["median_ms"].as_f64().unwrap());
        self.mins.push(min);
        self.cpus.push(v["cpu_ms"].as_f64().unwrap());
        self.peaks.push(v["peak_mib"].as_f64().unwrap());
    }

    /// (median of the rounds' medians, best run, least CPU time per run, largest peak).
    fn summary(&self) -> Option<(f64, f64, f64, f64)> {
        if self.mins.is_empty() {
            return None;
        }
        let mut m = self.medians.clone();
        m.sort_by(f64::total_cmp);
        let best = self.mins.iter().copied().fold(f64::INFINITY, f64::min);
        let cpu = self.cpus.iter().copied().fold(f64::INFINITY, f64::min);
        Some((m[m.len() / 2], best, cpu, self.peaks.iter().copied().fold(0.0, f64::max)))
    }
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name).ok().and_then(|r| r.parse().ok()).unwrap_or(default)
}

fn main() {
    if let Ok(spec) = std::env::var(CASE_VAR) {
        run_case(&spec);
        return;
    }
    let runs = env_usize("DEPTH_BENCH_RUNS", 3);
    let rounds = env_usize("DEPTH_BENCH_ROUNDS", 3);
    let python = std::env::var("DEPTH_PEER_PYTHON").unwrap_or_else(|_| "python3".into());
    let peer_script = cylstereo_root().join("benches/peer_dispnet.py");
    let quick = std::env::var("DEPTH_BENCH_QUICK").is_ok_and(|v| v == "1");
    let sizes: &[(usize, usize)] = if quick { &[(128, 512)] } else { &[(128, 512), (512, 2048)] };
    let dir = tempfile::tempdir().unwrap();
    println!(
        "depth forward, {THREADS} threads; {rounds} alternating rounds of {runs} runs per side \
         (cylstereo's CPU engine `cpu`, burn flex `burn`, onnxruntime peer; same weights and \
         input); ratios are ours/peer"
    );
    println!(
        "{:>6} {:>5} {:>9} | {:>8} {:>8} {:>6} | {:>8} {:>8} {:>6} | {:>8} {:>8} {:>6} | {:>8} {:>8} {:>6} | {:>8} | ms: {}",
        "engine",
        "width",
        "input",
        "med",
        "peer med",
        "ratio",
        "min",
        "peer min",
        "ratio",
        "cpu",
        "peer cpu",
        "ratio",
        "MiB",
        "peer MiB",
        "ratio",
        "max diff",
        OPS.iter().map(|o| format!("{o:?}")).collect::<Vec<_>>().join(" / ")
    );
    let engines = [Engine::Cpu, Engine::Burn];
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
            std::fs::write(&input, random_input(h, w).iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>())
                .unwrap();
            let outs = engines.map(|e| dir.path().join(format!("{}.f32", e.name())));
            let peer_out = dir.path().join("peer.f32");
            let mut ours: [Side; 2] = Default::default();
            let mut peer = Side::default();
            for _ in 0..rounds {
                for ((engine, side), out) in engines.iter().zip(&mut ours).zip(&outs) {
                    let spec = format!("{},{},{},{h},{w},{runs}", weights.display(), input.display(), out.display());
                    side.add(&run_child(*engine, &spec));
                }
                let out = Command::new(&python)
                    .arg(&peer_script)
                    .args(["--weights", &weights.to_string_lossy(), "--input", &input.to_string_lossy()])
                    .args([
                        "--output",
                        &peer_out.to_string_lossy(),
                        "--height",
                        &h.to_string(),
                        "--width",
                        &w.to_string(),
                    ])
                    .args(["--threads", &THREADS.to_string(), "--runs", &runs.to_string()])
                    .env("OMP_NUM_THREADS", THREADS.to_string())
                    .output();
                match out {
                    Ok(o) if o.status.success() => {
                        peer.add(&json(&String::from_utf8_lossy(&o.stdout)).expect("peer JSON"))
                    }
                    Ok(o) => {
                        eprintln!("peer failed: {}", String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or(""));
                        break;
                    }
                    Err(e) => {
                        eprintln!("peer not run ({python}: {e})");
                        break;
                    }
                }
            }
            let p = peer.summary();
            for ((engine, side), out) in engines.iter().zip(&ours).zip(&outs) {
                let (o_med, o_min, o_cpu, o_mib) = side.summary().unwrap();
                let diff = p.map(|_| {
                    let (a, b) = (read_f32(out), read_f32(&peer_out));
                    a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max)
                });
                let f = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
                let r = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
                println!(
                    "{:>6} {width:>5} {:>9} | {o_med:>8.1} {:>8} {:>6} | {o_min:>8.1} {:>8} {:>6} | {o_cpu:>8.1} {:>8} {:>6} | {o_mib:>8.1} {:>8} {:>6} | {:>8} | {}",
                    engine.name(),
                    format!("{h}x{w}"),
                    f(p.map(|p| p.0)),
                    r(p.map(|p| o_med / p.0)),
                    f(p.map(|p| p.1)),
                    r(p.map(|p| o_min / p.1)),
                    f(p.map(|p| p.2)),
                    r(p.map(|p| o_cpu / p.2)),
                    f(p.map(|p| p.3)),
                    r(p.map(|p| o_mib / p.3.max(1e-3))),
                    diff.map_or("-".into(), |d| format!("{d:.1e}")),
                    side.ops.iter().map(|v| format!("{v:.0}")).collect::<Vec<_>>().join(" / ")
                );
            }
        }
    }
}

fn cylstereo_root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}
