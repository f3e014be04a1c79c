//! Crash safety through the binary: real runs killed with SIGKILL at random times.
//!
//! * `stereo` writes every output temp-then-rename ([`cylstereo::io::write_atomic`]), so a
//!   kill at any moment leaves each output name either absent or complete (only
//!   `.cylstereo-*.partial` temporaries may remain).
//! * `train` killed at a random step and resumed loses at most one checkpoint interval and
//!   then ends with the uninterrupted run's networks and log, bit for bit.
//!
//! The kill times come from `CYLSTEREO_KILL_SEED` (default: the clock, printed), so a failing
//! run can be repeated.

use crate::common;

use common::{bin, run_ok};
use cylstereo::camera::{Equirect, PanoCamera};
use cylstereo::pano::{srgb8, write_depth_exr, write_png};
use cylstereo::render::raycast::AnalyticScene;
use cylstereo::train::checkpoint::CHECKPOINT_FILE;
use cylstereo::train::log::read_log;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Kills of `stereo` per test run (the acceptance: 20 in a row).
const STEREO_KILLS: usize = 20;
/// Kills of `train` per test run: each costs a killed and a resumed run (~2 s here).
const TRAIN_KILLS: usize = 4;

/// xorshift64*: kill times only, seeded from `CYLSTEREO_KILL_SEED` or the clock.
struct Rng(u64);

impl Rng {
    fn new() -> Self {
        let seed = std::env::var("CYLSTEREO_KILL_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or_else(|| {
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as u64
        });
        println!("CYLSTEREO_KILL_SEED={seed}");
        Self(seed | 1)
    }

    /// Uniform in `[0, 1)`.
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Starts the binary with `args`, kills it (SIGKILL) `after` it started or, with `watch`, `after`
/// the first file appeared in that folder; whether it was still running.
fn kill_after(args: &[&str], after: Duration, watch: Option<&Path>) -> bool {
    let mut child = Command::new(bin()).args(args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    if let Some(dir) = watch {
        while names(dir).is_empty() && child.try_wait().unwrap().is_none() {
            std::thread::sleep(Duration::from_micros(200));
        }
    }
    std::thread::sleep(after);
    let running = child.try_wait().unwrap().is_none();
    // `Child::kill` sends SIGKILL on Unix: no handler, no cleanup.
    child.kill().unwrap();
    child.wait().unwrap();
    running
}

/// A temporary file of `write_atomic`, left behind by a kill; never under an output name.
fn is_temporary(name: &str) -> bool {
    name.starts_with(".cylstereo-") && name.ends_with(".partial")
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn killed_stereo_runs_leave_no_partial_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let (img, depth) =
        AnalyticScene::floor_and_objects().render_panorama(&PanoCamera::Equirect(Equirect::new(512, 256).unwrap()));
    let (pano, depth_path) = (tmp.path().join("pano.png"), tmp.path().join("depth.exr"));
    write_png(&pano, false, &srgb8(&img)).unwrap();
    write_depth_exr(&depth_path, &depth, false).unwrap();
    let args = |out: &Path| {
        [
            "stereo",
            "--image",
            pano.to_str().unwrap(),
            "--depth",
            depth_path.to_str().unwrap(),
            "--allow-missing",
            "--side-by-side",
            "-o",
            out.to_str().unwrap(),
            "--force",
        ]
        .map(str::to_owned)
    };
    let reference = tmp.path().join("reference");
    // The faster of two runs (the first also warms the caches) sets the kill times.
    let full = (0..2)
        .map(|_| {
            let started = Instant::now();
            run_ok(&args(&reference).each_ref().map(String::as_str));
            started.elapsed()
        })
        .min()
        .unwrap();
    let expected = names(&reference);
    assert!(expected.len() >= 6 && expected.iter().all(|n| !is_temporary(n)), "{expected:?}");

    let mut rng = Rng::new();
    let (mut mid_run, mut partial_outputs, mut temporaries) = (0, 0, 0);
    for i in 0..STEREO_KILLS {
        let out = tmp.path().join(format!("killed{i}"));
        // Half the runs overwrite a complete earlier result (--force) and are killed at a random
        // time of the run; half start empty and are killed while writing: within 60 ms (the
        // writing takes ~50 ms here) of the first file appearing.
        let watch = (i % 2 == 0).then_some(out.as_path());
        if watch.is_none() {
            std::fs::create_dir_all(&out).unwrap();
            for n in &expected {
                std::fs::copy(reference.join(n), out.join(n)).unwrap();
            }
        }
        let after = match watch {
            Some(_) => Duration::from_millis(60).mul_f64(rng.unit()),
            None => full.mul_f64(1.05 * rng.unit()),
        };
        if watch.is_some() {
            std::fs::create_dir_all(&out).unwrap();
        }
        mid_run += usize::from(kill_after(&args(&out).each_ref().map(String::as_str), after, watch));
        let found = names(&out);
        let outputs: Vec<&String> = found.iter().filter(|n| !is_temporary(n)).collect();
        temporaries += found.len() - outputs.len();
        if !outputs.is_empty() && outputs.len() < expected.len() {
            partial_outputs += 1;
        }
        for n in outputs {
            assert!(expected.contains(n), "kill {i} after {after:?}: unexpected file {n}");
            let (got, want) = (out.join(n), reference.join(n));
            if n.ends_with(".png") {
                let (a, b) = (image::open(&got), image::open(&want).unwrap());
                let a = a.unwrap_or_else(|e| panic!("kill {i} after {after:?}: {n} is damaged: {e}"));
                assert_eq!(a.to_rgb8(), b.to_rgb8(), "kill {i} after {after:?}: {n} differs from the reference");
            } else if n.ends_with(".json") {
                let text = std::fs::read(&got).unwrap();
                serde_json::from_slice::<serde_json::Value>(&text)
                    .unwrap_or_else(|e| panic!("kill {i} after {after:?}: {n} is damaged: {e}"));
            } else {
                assert_eq!(std::fs::read(&got).unwrap(), std::fs::read(&want).unwrap(), "kill {i}: {n}");
            }
        }
    }
    println!(
        "{STEREO_KILLS} kills within {full:?}: {mid_run} mid-run, {partial_outputs} with only some outputs, \
         {temporaries} temporaries left"
    );
    // The kill times must reach into the run, or nothing was tested.
    assert!(mid_run >= STEREO_KILLS / 4, "only {mid_run} kills landed while the run was going");
}

#[test]
fn training_killed_at_a_random_step_resumes_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    const EVERY: u64 = 3;
    let every = EVERY.to_string();
    let train_args = |run: &Path| {
        common::train_args(&data, run, &["--steps", "12", "--checkpoint-every", &every, "--val-every", "0", "--force"])
    };
    let full = tmp.path().join("full");
    let started = Instant::now();
    run_ok(&train_args(&full).iter().map(String::as_str).collect::<Vec<_>>());
    let duration = started.elapsed();
    let (full_step, full_weights) = common::checkpoint_tensors(&full);
    assert_eq!(full_step, 12);
    assert!(full_weights.len() > 40);
    let full_log = std::fs::read_to_string(full.join("log.jsonl")).unwrap();

    let mut rng = Rng::new();
    let mut killed_at = Vec::new();
    for k in 0..TRAIN_KILLS {
        let run = tmp.path().join(format!("killed{k}"));
        let after = duration.mul_f64(0.1 + 0.8 * rng.unit());
        kill_after(&train_args(&run).iter().map(String::as_str).collect::<Vec<_>>(), after, None);
        let logged = read_log(&run.join("log.jsonl")).map_or(0, |l| l.iter().map(|e| e.step).max().unwrap_or(0));
        let saved = run.join(CHECKPOINT_FILE).exists().then(|| common::checkpoint_tensors(&run).0);
        // At most one interval of work is lost: the checkpoint is no older than that.
        let kept = saved.unwrap_or(0);
        assert!(logged <= kept + EVERY, "kill {k} after {after:?}: logged step {logged}, checkpoint {saved:?}");
        killed_at.push((logged, saved));
        match saved {
            Some(_) => {
                run_ok(&["train", "--data", data.to_str().unwrap(), "-o", run.to_str().unwrap(), "--resume"]);
            }
            // Killed before the first checkpoint: nothing to resume, so it starts over.
            None => {
                run_ok(&train_args(&run).iter().map(String::as_str).collect::<Vec<_>>());
            }
        }
        let (step, weights) = common::checkpoint_tensors(&run);
        assert_eq!(step, 12, "kill {k}");
        assert!(
            weights == full_weights,
            "kill {k} after {after:?} (checkpoint {saved:?}): weights differ from the uninterrupted run"
        );
        assert_eq!(std::fs::read_to_string(run.join("log.jsonl")).unwrap(), full_log, "kill {k}: log differs");
    }
    println!("uninterrupted run {duration:?}; killed at (last logged step, checkpoint): {killed_at:?}");
}
