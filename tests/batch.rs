//! `cylstereo batch`: the real binary over seven small photos: two slices at once cover every
//! photo exactly once, a batch SIGKILLed mid-way and rerun does not redo completed photos, a
//! corrupt photo is logged and skipped, `--force` redoes, and the Kubernetes and Slurm
//! variables choose the slice.

use crate::common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Scheduler variables the host may have set; every run starts without them.
const SCHEDULER_VARS: [&str; 4] =
    ["JOB_COMPLETION_INDEX", "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_MIN"];

/// Seven photos (the three 512×256 HDRI samples, copied under new names) in `dir/photos`, and
/// the `stereo` options of the runs: small eyes for speed, and untrained weights when the
/// build has no bundled model.
fn setup(dir: &Path) -> (PathBuf, Vec<String>) {
    let photos = dir.join("photos");
    std::fs::create_dir_all(&photos).unwrap();
    let samples = ["venice.exr", "city.exr", "forest.exr"];
    for k in 0..7 {
        std::fs::copy(common::sample(samples[k % 3]), photos.join(format!("p{k}.exr"))).unwrap();
    }
    let mut opts = vec!["--size".to_owned(), "256x128".to_owned()];
    if cylstereo::depth::BUNDLED.is_none() {
        let w = dir.join("untrained.safetensors");
        let w = w.to_str().unwrap();
        common::run_ok(&["init-weights", "-o", w, "--width", "0.25", "--size", "512x128"]);
        opts.extend(["--weights".to_owned(), w.to_owned()]);
    }
    (photos, opts)
}

fn batch(inputs: &[&Path], out: &Path, extra: &[&str], stereo: &[String]) -> Command {
    let mut cmd = Command::new(common::bin());
    cmd.arg("batch").args(inputs).arg("-o").arg(out).args(extra).arg("--").args(stereo);
    for v in SCHEDULER_VARS {
        cmd.env_remove(v);
    }
    cmd
}

fn output(mut cmd: Command) -> Output {
    cmd.output().expect("binary runs")
}

/// Every log record under `out` as JSON.
fn records(out: &Path) -> Vec<serde_json::Value> {
    let Ok(entries) = std::fs::read_dir(out.join("batch-logs")) else { return Vec::new() };
    let mut all = Vec::new();
    for e in entries {
        for line in std::fs::read_to_string(e.unwrap().path()).unwrap().lines() {
            all.push(serde_json::from_str(line).unwrap());
        }
    }
    all
}

/// Names of the photo folders under `out` holding a completion marker.
fn complete(out: &Path) -> BTreeSet<String> {
    std::fs::read_dir(out)
        .map(|d| {
            d.filter_map(|e| {
                let e = e.ok()?;
                e.path().join("done.json").is_file().then(|| e.file_name().into_string().unwrap())
            })
            .collect()
        })
        .unwrap_or_default()
}

fn names(range: impl IntoIterator<Item = usize>) -> BTreeSet<String> {
    range.into_iter().map(|k| format!("p{k}")).collect()
}

fn with_status<'a>(recs: &'a [serde_json::Value], status: &str) -> Vec<&'a serde_json::Value> {
    recs.iter().filter(|r| r["status"] == status).collect()
}

#[test]
fn two_slices_at_once_render_every_photo_exactly_once() {
    let dir = tempfile::tempdir().unwrap();
    let (photos, opts) = setup(dir.path());
    let out = dir.path().join("out");
    let spawn = |s: &str| batch(&[&photos], &out, &["--shard", s], &opts).spawn().unwrap();
    let (a, b) = (spawn("0/2"), spawn("1/2"));
    for child in [a, b] {
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(complete(&out), names(0..7));
    let recs = records(&out);
    let done = with_status(&recs, "done");
    assert_eq!(done.len(), 7, "{recs:#?}");
    let inputs: BTreeSet<&str> = done.iter().map(|r| r["input"].as_str().unwrap()).collect();
    assert_eq!(inputs.len(), 7, "a photo was rendered twice");
    // Slice 0 of 2 takes list positions 0, 2, 4, 6 (the folder sorted by name).
    let slice0: BTreeSet<String> = done
        .iter()
        .filter(|r| r["shard"] == "0/2")
        .map(|r| r["output"].as_str().unwrap().rsplit('/').next().unwrap().to_owned())
        .collect();
    assert_eq!(slice0, names([0, 2, 4, 6]));
    for r in &done {
        let outputs: Vec<&str> = r["outputs"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        for f in ["left.png", "right.png", "report.json", "depth.exr", "mesh.glb"] {
            assert!(outputs.contains(&f), "{f} missing from {outputs:?}");
        }
        assert!(r["timings_s"]["render"].as_f64().unwrap() > 0.0);
        assert!(r["error"].is_null());
    }
}

/// The children of process `pid` (Linux `/proc/PID/task/PID/children`).
fn children(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .map(|p| p.parse().unwrap())
        .collect()
}

/// SIGKILLs the one process `pid` (never a group: a negative or zero id would reach others).
fn kill_one(pid: u32) {
    assert!(pid > 1, "refusing to signal pid {pid}");
    // The process may have exited in between; that is fine.
    let _ = Command::new("kill").args(["-s", "KILL", "--", &pid.to_string()]).status();
}

#[test]
fn a_killed_batch_reruns_without_redoing_completed_photos() {
    let dir = tempfile::tempdir().unwrap();
    let (photos, opts) = setup(dir.path());
    let out = dir.path().join("out");
    let mut child = batch(&[&photos], &out, &[], &opts).spawn().unwrap();
    let started = std::time::Instant::now();
    while complete(&out).len() < 2 {
        assert!(started.elapsed().as_secs() < 300, "no progress");
        assert!(child.try_wait().unwrap().is_none(), "the batch ended before it was killed");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // The batch and its running `stereo` child, as a node failure or an eviction would.
    let running = children(child.id());
    child.kill().unwrap();
    for pid in running {
        kill_one(pid);
    }
    child.wait().unwrap();
    let before = complete(&out);
    assert!(before.len() >= 2 && before.len() < 7, "{before:?}");
    let stamp = |n: &str| std::fs::metadata(out.join(n).join("done.json")).unwrap().modified().unwrap();
    let stamps: Vec<_> = before.iter().map(|n| stamp(n)).collect();
    let first_log = records(&out).len();

    let o = output(batch(&[&photos], &out, &[], &opts));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(complete(&out), names(0..7));
    let rerun = records(&out).split_off(first_log);
    let skipped: BTreeSet<String> = with_status(&rerun, "skipped")
        .iter()
        .map(|r| r["output"].as_str().unwrap().rsplit('/').next().unwrap().to_owned())
        .collect();
    assert_eq!(skipped, before, "the rerun must skip exactly the photos completed before the kill");
    assert_eq!(with_status(&rerun, "done").len(), 7 - before.len());
    for (n, t) in before.iter().zip(stamps) {
        assert_eq!(stamp(n), t, "{n} was redone");
    }
}

#[test]
fn a_corrupt_photo_is_logged_and_the_others_complete() {
    let dir = tempfile::tempdir().unwrap();
    let (photos, opts) = setup(dir.path());
    // A JPEG cut short after its header, and a list naming it between two good photos.
    let good = std::fs::read(common::sample("objects.png")).unwrap();
    std::fs::write(photos.join("broken.jpg"), [&[0xFF, 0xD8, 0xFF, 0xE0][..], &good[..64]].concat()).unwrap();
    let list = dir.path().join("list.txt");
    std::fs::write(&list, "photos/p0.exr\nphotos/broken.jpg\n# a comment\nphotos/p1.exr\n").unwrap();
    let out = dir.path().join("out");
    let o = output(batch(&[&list], &out, &[], &opts));
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("1 photo(s) failed"), "{stderr}");
    assert_eq!(complete(&out), names([0, 1]));
    let recs = records(&out);
    let failed = with_status(&recs, "failed");
    assert_eq!(failed.len(), 1);
    assert!(failed[0]["input"].as_str().unwrap().ends_with("broken.jpg"));
    let error = failed[0]["error"].as_str().unwrap();
    assert!(error.contains("broken.jpg"), "the error must name the file: {error}");
    assert!(!out.join("broken").join("done.json").exists());

    // A rerun skips the two and tries the broken one again; --force redoes all three.
    let o = output(batch(&[&list], &out, &[], &opts));
    assert!(!o.status.success());
    let rerun = records(&out).split_off(recs.len());
    assert_eq!((with_status(&rerun, "skipped").len(), with_status(&rerun, "failed").len()), (2, 1));
    let n = records(&out).len();
    let o = output(batch(&[&list], &out, &["--force"], &opts));
    assert!(!o.status.success());
    let forced = records(&out).split_off(n);
    assert_eq!((with_status(&forced, "done").len(), with_status(&forced, "failed").len()), (2, 1));
}

#[test]
fn kubernetes_and_slurm_variables_choose_the_slice() {
    let dir = tempfile::tempdir().unwrap();
    let (photos, opts) = setup(dir.path());
    // Kubernetes Indexed Job: index 1 of 3 takes list positions 1 and 4.
    let k8s = dir.path().join("k8s");
    let mut cmd = batch(&[&photos], &k8s, &["--shards", "3"], &opts);
    cmd.env("JOB_COMPLETION_INDEX", "1");
    let o = output(cmd);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(complete(&k8s), names([1, 4]));
    assert!(k8s.join("batch-logs/shard-1-of-3.jsonl").is_file());
    // Slurm array --array=1-3: task 3 is index 2 of 3, positions 2 and 5.
    let slurm = dir.path().join("slurm");
    let mut cmd = batch(&[&photos], &slurm, &[], &opts);
    cmd.envs([("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_MIN", "1")]);
    let o = output(cmd);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(complete(&slurm), names([2, 5]));
    // An index without its count is refused before any work.
    let mut cmd = batch(&[&photos], &dir.path().join("bad"), &[], &opts);
    cmd.env("JOB_COMPLETION_INDEX", "0");
    let o = output(cmd);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shards"));
    assert!(!dir.path().join("bad").exists());
}
