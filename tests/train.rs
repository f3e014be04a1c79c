//! Behaviour tests of `cylstereo train`, `export-weights` and `prepare-video` on tiny data.

use crate::common;

use burn::optim::AdamConfig;
use burn::tensor::{Device, Tensor, TensorData};
use common::{bin, run, run_ok};
use cylstereo::camera::{Cylinder, read_tum};
use cylstereo::depth::read_weights_info;
use cylstereo::io::MemoryBudget;
use cylstereo::pano::read_depth_exr;
use cylstereo::train::augment::{AugmentOptions, Augmentation};
use cylstereo::train::checkpoint::{load_checkpoint, models_to_bytes};
use cylstereo::train::data::Sample;
use cylstereo::train::gt::{GtScale, SI_LAMBDA, si_log_loss};
use cylstereo::train::log::{LogEntry, read_log};
use cylstereo::train::loss::Supervision;
use cylstereo::train::view::CylView;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

fn train(data: &Path, run_dir: &Path, extra: &[&str]) -> std::process::Output {
    let args = common::train_args(data, run_dir, extra);
    run_ok(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// Resumes the run in `run_dir` on `data` with `extra` options.
fn resume(data: &Path, run_dir: &Path, extra: &[&str]) -> std::process::Output {
    let args =
        [&["train", "--data", data.to_str().unwrap(), "-o", run_dir.to_str().unwrap(), "--resume"], extra].concat();
    run_ok(&args)
}

/// A run's `log.jsonl` as text.
fn log_text(run_dir: &Path) -> String {
    std::fs::read_to_string(run_dir.join("log.jsonl")).unwrap()
}

/// Trains `args` into `resumed`, stopped after `stop` steps and resumed, and straight through
/// into `full`, and asserts that the two logs are the same line for line (`what` says which run).
fn assert_resume_is_bit_for_bit(data: &Path, resumed: &Path, full: &Path, args: &[&str], stop: &str, what: &str) {
    train(data, resumed, &[args, &["--stop-after", stop]].concat());
    resume(data, resumed, &[]);
    train(data, full, args);
    assert_eq!(log_text(resumed), log_text(full), "{what}");
}

fn entries(run_dir: &Path, kind: &str) -> Vec<LogEntry> {
    read_log(&run_dir.join("log.jsonl")).unwrap().into_iter().filter(|e| e.kind == kind).collect()
}

fn value(e: &LogEntry, key: &str) -> f64 {
    e.values[key].as_f64().unwrap()
}

/// Training lowers the photometric loss by ≥ 30 % and the validation abs_rel, and a second run
/// with the same seed retraces the first one's log exactly. A 10× learning rate and a light
/// smoothness weight let depth emerge within 150 steps on this tiny set.
#[test]
fn short_training_learns_deterministically() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    let opts = |steps: &'static str| {
        ["--steps", steps, "--lr", "2e-3", "--smooth-weight", "0.01", "--val-every", "150", "--checkpoint-every", "150"]
    };
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    train(&data, &a, &opts("150"));
    train(&data, &b, &opts("20"));
    let (log_a, log_b) = (log_text(&a), log_text(&b));
    // b = the step-0 validation, 20 steps, and its final validation (step 20 is its last).
    let prefix: Vec<&str> = log_b.lines().take(21).collect();
    assert_eq!(prefix, log_a.lines().take(21).collect::<Vec<_>>(), "same seed, same trajectory");

    let t = entries(&a, "train");
    assert_eq!(t.len(), 150);
    let mean = |es: &[LogEntry]| es.iter().map(|e| value(e, "photometric")).sum::<f64>() / es.len() as f64;
    let (first, last) = (mean(&t[..10]), mean(&t[t.len() - 10..]));
    assert!(last <= 0.7 * first, "photometric {first:.4} → {last:.4}");
    let v = entries(&a, "val");
    assert_eq!((v[0].step, v.last().unwrap().step), (0, 150));
    let (r0, r1) = (value(&v[0], "abs_rel"), value(v.last().unwrap(), "abs_rel"));
    assert!(r1 < r0, "abs_rel {r0:.3} → {r1:.3}");
}

/// Interrupting after 7 steps and resuming gives the same networks, log and exported weights
/// as an uninterrupted 12-step run.
#[test]
fn resume_continues_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    let (full, split) = (tmp.path().join("full"), tmp.path().join("split"));
    let args = ["--steps", "12", "--checkpoint-every", "3", "--val-every", "0", "--explain"];
    train(&data, &full, &args);
    let mut first: Vec<&str> = args.to_vec();
    first.extend(["--stop-after", "7"]);
    train(&data, &split, &first);
    // The run stopped after step 7 but its last checkpoint is step 7 too (the stop saves one);
    // pretend it died later by appending a line the resume must drop.
    let log = split.join("log.jsonl");
    let mut text = std::fs::read_to_string(&log).unwrap();
    text.push_str("{\"step\":8,\"kind\":\"train\",\"total\":1.0}\n");
    std::fs::write(&log, text).unwrap();
    resume(&data, &split, &[]);

    let read = |p: &Path| std::fs::read(p).unwrap();
    // Both networks (the optimiser state's byte order follows a hash map, so compare through
    // the weights it produced).
    let weights = |r: &Path| {
        let (state, models, _) = load_checkpoint(r, &Device::flex(), AdamConfig::new().init()).unwrap();
        (state, models_to_bytes(&models).unwrap())
    };
    let ((sa, ma), (sb, mb)) = (weights(&full), weights(&split));
    assert_eq!(sa, sb);
    let (ta, tb) = (common::safetensors_tensors(&ma), common::safetensors_tensors(&mb));
    assert!(ta.len() > 40 && ta.keys().eq(tb.keys()));
    for (k, v) in &ta {
        assert!(v == &tb[k], "tensor {k} differs");
    }
    assert_eq!(String::from_utf8(read(&full.join("log.jsonl"))).unwrap(), String::from_utf8(read(&log)).unwrap());
    let (wa, wb) = (tmp.path().join("a.safetensors"), tmp.path().join("b.safetensors"));
    for (r, w) in [(&full, &wa), (&split, &wb)] {
        run_ok(&["export-weights", r.to_str().unwrap(), "-o", w.to_str().unwrap()]);
    }
    assert_eq!(read_weights_info(&wa).unwrap(), read_weights_info(&wb).unwrap());
    assert!(
        common::safetensors_tensors(&read(&wa)) == common::safetensors_tensors(&read(&wb)),
        "exported weights differ"
    );
}

/// Both networks' weights in a run's checkpoint, tensor by tensor.
fn network_weights(run_dir: &Path) -> BTreeMap<String, (serde_json::Value, Vec<u8>)> {
    common::checkpoint_tensors(run_dir).1
}

/// `--lr-decay-step` scales the learning rate from that step on, fresh or on `--resume`, and
/// the exported metadata's retrain command carries it. A factor of 0 freezes the networks, so
/// a 4-step run decayed to 0 at step 2 ends with the 2-step run's weights.
#[test]
fn learning_rate_decay_applies_from_its_step_and_is_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    let (two, frozen, resumed, four) =
        (tmp.path().join("two"), tmp.path().join("frozen"), tmp.path().join("resumed"), tmp.path().join("four"));
    let base = ["--val-every", "0", "--checkpoint-every", "2"];
    train(&data, &two, &[&base[..], &["--steps", "2"]].concat());
    train(&data, &four, &[&base[..], &["--steps", "4"]].concat());
    let decay = ["--lr-decay-step", "2", "--lr-decay", "0"];
    train(&data, &frozen, &[&base[..], &["--steps", "4"], &decay[..]].concat());
    train(&data, &resumed, &[&base[..], &["--steps", "2"]].concat());
    run_ok(
        &[
            &["train", "--data", data.to_str().unwrap(), "-o", resumed.to_str().unwrap()][..],
            &["--resume", "--steps", "4"],
            &decay[..],
        ]
        .concat(),
    );
    let w2 = network_weights(&two);
    assert!(network_weights(&four) != w2, "the undecayed run kept learning");
    assert!(network_weights(&frozen) == w2, "a zero learning rate from step 2 still changed weights");
    assert!(network_weights(&resumed) == w2, "the decay given on --resume was not applied");
    let w = tmp.path().join("m.safetensors");
    run_ok(&["export-weights", resumed.to_str().unwrap(), "-o", w.to_str().unwrap()]);
    let info = read_weights_info(&w).unwrap();
    assert!(info.training_data.contains("--lr-decay-step 2 --lr-decay 0"), "{}", info.training_data);
}

/// Exported weights are what `cylstereo depth` loads.
#[test]
fn exported_weights_run_in_the_depth_command() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    let r = tmp.path().join("run");
    train(&data, &r, &["--steps", "2", "--val-every", "0"]);
    let w = tmp.path().join("m.safetensors");
    run_ok(&["export-weights", r.to_str().unwrap(), "-o", w.to_str().unwrap(), "--note", "on a test machine"]);
    // The metadata records how to retrain: the run's options with the steps done.
    let info = read_weights_info(&w).unwrap();
    for part in ["for 2 steps", "retrain: cylstereo train --data ", "--steps 2 ", "--seed 3 ", "on a test machine"] {
        assert!(info.training_data.contains(part), "{part:?} not in {}", info.training_data);
    }
    // Refuses to overwrite without --force.
    let again = run(&["export-weights", r.to_str().unwrap(), "-o", w.to_str().unwrap()]);
    assert!(!again.status.success());
    let frame = data.join("drive00/fov360/rgb/000001.png");
    let depth = tmp.path().join("d.exr");
    run_ok(&[
        "depth",
        frame.to_str().unwrap(),
        "--weights",
        w.to_str().unwrap(),
        "--projection",
        "cylinder",
        "-o",
        depth.to_str().unwrap(),
    ]);
    assert!(depth.exists());
}

/// `--snapshots`: the depth network as weights at every checkpoint, each the export of that
/// checkpoint, which `average-weights` averages.
#[test]
fn snapshots_are_the_checkpoints_weights_and_average() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    let r = tmp.path().join("run");
    train(
        &data,
        &r,
        &["--steps", "4", "--checkpoint-every", "2", "--snapshots", "--val-every", "0", "--stop-after", "3"],
    );
    // Resumed without --snapshots, then with: the checkpoint interval is the run's.
    resume(&data, &r, &["--steps", "5"]);
    resume(&data, &r, &["--steps", "6", "--snapshots"]);
    let snaps = r.join("snapshots");
    let mut names: Vec<String> =
        std::fs::read_dir(&snaps).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    // Steps 2 and 3 (the stop) of the first run, 6 of the third.
    assert_eq!(names, ["step-0000002.safetensors", "step-0000003.safetensors", "step-0000006.safetensors"]);
    for (name, steps) in names.iter().zip(["for 2 steps", "for 3 steps", "for 6 steps"]) {
        let info = read_weights_info(&snaps.join(name)).unwrap();
        assert!(info.training_data.contains(steps), "{name}: {}", info.training_data);
    }
    // The last snapshot is the run's final network and record, as `export-weights` writes them.
    let exported = tmp.path().join("final.safetensors");
    run_ok(&["export-weights", r.to_str().unwrap(), "-o", exported.to_str().unwrap()]);
    let tensors = |p: &Path| common::safetensors_tensors(&std::fs::read(p).unwrap());
    assert_eq!(tensors(&exported), tensors(&snaps.join(&names[2])));
    assert_eq!(read_weights_info(&exported).unwrap(), read_weights_info(&snaps.join(&names[2])).unwrap());
    assert_ne!(tensors(&snaps.join(&names[0])), tensors(&snaps.join(&names[1])));
    // A snapshot that cannot be written stops training at its checkpoint, naming the folder.
    let r2 = tmp.path().join("run2");
    std::fs::create_dir_all(&r2).unwrap();
    std::fs::write(r2.join("snapshots"), "in the way").unwrap();
    let args =
        common::train_args(&data, &r2, &["--steps", "4", "--checkpoint-every", "2", "--snapshots", "--val-every", "0"]);
    let out = run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!out.status.success());
    assert_stderr_has(&out, "after step 2: ");
    assert_stderr_has(&out, "snapshots: cannot make the folder");
    assert_eq!(common::checkpoint_tensors(&r2).0, 2);
    let mean = tmp.path().join("mean.safetensors");
    let paths: Vec<String> = names.iter().map(|n| snaps.join(n).to_str().unwrap().to_owned()).collect();
    run_ok(&["average-weights", &paths[0], &paths[1], "-o", mean.to_str().unwrap()]);
    let info = read_weights_info(&mean).unwrap();
    assert!(info.training_data.starts_with("mean of 2 weight files"), "{}", info.training_data);
    assert_eq!(info.input_size, (128, 32));
}

#[test]
fn train_reports_bad_inputs() {
    let tmp = tempfile::tempdir().unwrap();
    let r = tmp.path().join("run");
    let missing = tmp.path().join("nothing");
    let out = run(&["train", "--data", missing.to_str().unwrap(), "-o", r.to_str().unwrap(), "--steps", "1"]);
    assert!(!out.status.success());
    assert_stderr_has(&out, "dataset.json");
    let out = run(&["train", "--data", missing.to_str().unwrap(), "-o", r.to_str().unwrap(), "--resume"]);
    assert_stderr_has(&out, "no checkpoint");
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    let out = run(&["train", "--data", data.to_str().unwrap(), "-o", r.to_str().unwrap(), "--size", "100x32"]);
    assert_stderr_has(&out, "multiple of 128");
}

/// Fails unless the command's standard error contains `needle`, showing what it said.
fn assert_stderr_has(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "expected {needle:?} in: {err}");
}

/// Writes `f00.png` … `f05.png` into `dir`: frames 0, 1, 1, 2, 2, 3 of a bright band sweeping
/// around a 256×128 equirectangular image, each shift changing many pixels.
fn write_repeated_frames(dir: &Path) {
    for (i, k) in [0u32, 1, 1, 2, 2, 3].iter().enumerate() {
        let img = image::RgbImage::from_fn(256, 128, |x, y| {
            let band = (x + 32 * k) % 256 < 64;
            image::Rgb(if band { [230, 200, 60] } else { [20, (y * 2) as u8, 90] })
        });
        img.save(dir.join(format!("f{i:02}.png"))).unwrap();
    }
}

/// A folder of equirectangular frames with repeated (static) frames becomes a dataset without
/// them, and a video file without ffmpeg on PATH is a clear error.
#[test]
fn prepare_video_skips_static_frames_and_needs_ffmpeg_for_files() {
    let tmp = tempfile::tempdir().unwrap();
    let frames = tmp.path().join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    write_repeated_frames(&frames);
    let out_dir = tmp.path().join("ds");
    run_ok(&["prepare-video", frames.to_str().unwrap(), "-o", out_dir.to_str().unwrap(), "--size", "128x32"]);
    let kept = std::fs::read_dir(out_dir.join("video/fov360/rgb")).unwrap().count();
    assert_eq!(kept, 4);
    assert_eq!(std::fs::read_to_string(out_dir.join("train.txt")).unwrap().lines().count(), 2);
    let r = tmp.path().join("run");
    train(&out_dir, &r, &["--steps", "1", "--batch", "2"]);

    let video = tmp.path().join("clip.mp4");
    std::fs::write(&video, b"not really a video").unwrap();
    let out = Command::new(bin())
        .args(["prepare-video", video.to_str().unwrap(), "-o", tmp.path().join("v").to_str().unwrap()])
        .env("PATH", "")
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert_stderr_has(&out, "ffmpeg");
}

/// A 180° crop of a synthetic drive trains (zero padding, columns masked beyond the crop), and a
/// FOV the dataset lacks is named in the error.
/// A synthetic dataset of two towns (one held out) with one 6-frame drive each, 256×32, with
/// 360° and 180° crops.
fn synth_data(dir: &Path) {
    run_ok(&[
        "synth",
        "--towns",
        "2",
        "--drives",
        "1",
        "--frames",
        "6",
        "--size",
        "256x32",
        "--fov",
        "360,180",
        "-o",
        dir.to_str().unwrap(),
    ]);
}

#[test]
fn trains_on_a_field_of_view_crop() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("synth");
    synth_data(&data);
    let r = tmp.path().join("run");
    // The 180° crop is 128×32: the helper's --size.
    train(&data, &r, &["--fov", "180", "--steps", "2", "--batch", "2", "--val-every", "0"]);
    assert_eq!(entries(&r, "train").len(), 2);
    let out =
        run(&["train", "--data", data.to_str().unwrap(), "-o", tmp.path().join("r2").to_str().unwrap(), "--fov", "90"]);
    assert_stderr_has(&out, "no 90° crop");
}

/// `predict` writes one depth map per frame at the frame's size (whatever size the network
/// runs at, with or without mirror averaging, upsampled bilinearly or guided, with the run's
/// depth network or exported weights) and one trajectory per drive with the ground
/// truth's timestamps, where `eval depth --within fov360` and `eval pose` pair
/// them with the ground truth.
#[test]
fn predictions_are_laid_out_for_eval() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("synth");
    synth_data(&data);
    let r = tmp.path().join("run");
    train(&data, &r, &["--steps", "1", "--batch", "1", "--val-every", "0"]);
    let pred = tmp.path().join("pred");
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    run_ok(&["predict", &s(&r), "-o", &s(&pred)]);
    let drive = std::fs::read_dir(data.join("test")).unwrap().next().unwrap().unwrap().file_name();
    let pred_drive = pred.join("test").join(&drive);
    for i in 0..6 {
        let d = read_depth_exr(&pred_drive.join(format!("fov360/depth/{i:06}.exr")), MemoryBudget::default()).unwrap();
        assert_eq!((d.width, d.height), (256, 32));
        assert!(d.data.iter().all(|v| v.is_finite() && *v > 0.0));
    }
    let gt_poses = read_tum(&data.join("test").join(&drive).join("poses.txt")).unwrap();
    let poses = read_tum(&pred_drive.join("poses.txt")).unwrap();
    let times = |p: &[cylstereo::camera::StampedPose]| p.iter().map(|p| p.time).collect::<Vec<_>>();
    assert_eq!(times(&poses), times(&gt_poses));
    assert!(poses[0].pose.translation.length() < 1e-12, "the chain starts at the identity");
    let gt = data.join("test");
    let pred_test = s(&pred.join("test"));
    run_ok(&["eval", "depth", "--gt", &s(&gt), "--pred", &pred_test, "--within", "fov360"]);
    // Without the filter the 180° crop's ground truth has no predictions.
    assert_stderr_has(&run(&["eval", "depth", "--gt", &s(&gt), "--pred", &pred_test]), "fov180");
    run_ok(&["eval", "pose", "--gt", &s(&gt), "--pred", &pred_test, "--snippet", "3"]);
    // The network alone (no mirror averaging) and at another size: other maps, same layout.
    let plain = tmp.path().join("plain");
    run_ok(&["predict", &s(&r), "-o", &s(&plain), "--depth-only", "--no-mirror", "--net-size", "384x32"]);
    let frame = |root: &Path| {
        read_depth_exr(&root.join("test").join(&drive).join("fov360/depth/000000.exr"), MemoryBudget::default())
            .unwrap()
    };
    let (a, b) = (frame(&pred), frame(&plain));
    assert_eq!((b.width, b.height), (256, 32));
    assert!(a.data.iter().zip(&b.data).any(|(x, y)| (x - y).abs() > 1e-4 * x.abs()));
    assert_stderr_has(
        &run(&["predict", &s(&r), "-o", &s(&tmp.path().join("p3")), "--net-size", "100x32"]),
        "--net-size",
    );
    // The run's own depth network, exported and passed as --weights, predicts the same maps;
    // a missing weights file is named.
    let w = tmp.path().join("w.safetensors");
    run_ok(&["export-weights", &s(&r), "-o", &s(&w)]);
    let via = tmp.path().join("via_weights");
    run_ok(&["predict", &s(&r), "-o", &s(&via), "--depth-only", "--weights", &s(&w)]);
    assert_eq!(frame(&via).data, a.data);
    let missing = tmp.path().join("none.safetensors");
    assert_stderr_has(
        &run(&["predict", &s(&r), "-o", &s(&tmp.path().join("p4")), "--weights", &s(&missing)]),
        "none.safetensors",
    );
    // Guided upsampling (as `cylstereo depth`): the frame's size, finite, near the bilinear maps.
    let guided = tmp.path().join("guided");
    run_ok(&["predict", &s(&r), "-o", &s(&guided), "--depth-only", "--upsample", "guided"]);
    let g = frame(&guided);
    assert_eq!((g.width, g.height), (256, 32));
    assert!(g.data.iter().all(|v| v.is_finite() && *v > 0.0));
    let mean_rel = g.data.iter().zip(&a.data).map(|(x, y)| ((x - y) / y).abs()).sum::<f32>() / g.data.len() as f32;
    assert!(mean_rel < 0.05, "guided vs bilinear: {mean_rel}");
    // Existing outputs are kept unless --force; a folder without a run is named.
    assert_stderr_has(&run(&["predict", &s(&r), "-o", &s(&pred)]), "exists");
    assert_stderr_has(&run(&["predict", &s(&tmp.path().join("none")), "-o", &s(&pred)]), "checkpoint.bin");
}

/// A real video file goes through the system ffmpeg: frames 0, 1, 1, 2, 2, 3 encoded
/// losslessly (FFV1) at 5 fps come back as the 4 distinct frames.
#[test]
fn prepare_video_decodes_a_video_file_with_ffmpeg() {
    let ffmpeg = Command::new("ffmpeg").arg("-version").output();
    assert!(
        ffmpeg.is_ok_and(|o| o.status.success()),
        "ffmpeg is not installed: `apt-get install ffmpeg` (done by .ci/run)"
    );
    let tmp = tempfile::tempdir().unwrap();
    write_repeated_frames(tmp.path());
    let video = tmp.path().join("clip.mkv");
    let enc = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-framerate", "5", "-i"])
        .arg(tmp.path().join("f%02d.png"))
        .args(["-c:v", "ffv1", "-pix_fmt", "bgr0"])
        .arg(&video)
        .output()
        .unwrap();
    assert!(enc.status.success(), "{}", String::from_utf8_lossy(&enc.stderr));
    let out_dir = tmp.path().join("ds");
    run_ok(&[
        "prepare-video",
        video.to_str().unwrap(),
        "--fps",
        "5",
        "--size",
        "128x32",
        "-o",
        out_dir.to_str().unwrap(),
    ]);
    let kept = std::fs::read_dir(out_dir.join("video/fov360/rgb")).unwrap().count();
    assert_eq!(kept, 4, "static frames of the video were not skipped");
}

/// `--device gpu` in a build without the `gpu` feature says how to get one, before training.
#[test]
fn gpu_training_without_the_feature_is_a_clear_error() {
    if cfg!(feature = "gpu") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("toy");
    common::toy_train_data(&data);
    let run_dir = tmp.path().join("run");
    let out = run(&[
        "train",
        "--data",
        data.to_str().unwrap(),
        "-o",
        run_dir.to_str().unwrap(),
        "--size",
        "128x32",
        "--steps",
        "1",
        "--device",
        "gpu",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--features gpu"), "{err}");
}

/// `--device gpu` trains what the CPU trains: a CPU run's checkpoint resumed on the GPU (wgpu;
/// lavapipe on a machine without one) logs the CPU's losses, every term of `--supervision both`,
/// and then the same validation, to float rounding. Needs a build with `--features gpu`, which CI
/// does not make ([testing.md](../docs/testing.md)): `cargo test --release --features gpu --test
/// it -- gpu_training`.
#[cfg(feature = "gpu")]
#[test]
fn gpu_training_continues_a_cpu_run_with_its_losses() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("synth");
    synth_gt_data(&data);
    let base = tmp.path().join("base");
    train(&data, &base, &["--steps", "3", "--supervision", "both", "--val-every", "3", "--checkpoint-every", "3"]);
    let mut logs = Vec::new();
    for device in ["cpu", "gpu"] {
        let r = tmp.path().join(device);
        std::fs::create_dir(&r).unwrap();
        for f in ["checkpoint.bin", "log.jsonl"] {
            std::fs::copy(base.join(f), r.join(f)).unwrap();
        }
        resume(&data, &r, &["--steps", "5", "--device", device]);
        logs.push(read_log(&r.join("log.jsonl")).unwrap());
    }
    let (cpu, gpu) = (&logs[0], &logs[1]);
    assert_eq!(cpu.len(), gpu.len());
    let terms = ["total", "gt", "photometric", "smooth", "abs_rel", "a1", "rmse"];
    let mut compared = 0;
    for (c, g) in cpu.iter().zip(gpu).filter(|(c, _)| c.step > 3) {
        assert_eq!((c.step, &c.kind), (g.step, &g.kind));
        for key in terms.iter().filter(|k| c.values.contains_key(**k)) {
            let (a, b) = (value(c, key), value(g, key));
            assert!((a - b).abs() <= 1e-4 * a.abs().max(1e-3), "step {} {key}: CPU {a}, GPU {b}", c.step);
            compared += 1;
        }
    }
    assert!(compared >= 10, "{compared} values compared");
}

/// A synthetic dataset of two towns with one 8-frame drive each at 128×32 (360° only), whose
/// held-out town's samples (`test.txt`) serve as the validation split.
fn synth_gt_data(dir: &Path) {
    run_ok(&[
        "synth",
        "--towns",
        "2",
        "--drives",
        "1",
        "--frames",
        "8",
        "--size",
        "128x32",
        "--fov",
        "360",
        "--min-step",
        "0",
        "-o",
        dir.to_str().unwrap(),
    ]);
    std::fs::copy(dir.join("test.txt"), dir.join("val.txt")).unwrap();
}

fn si_loss(pred: &[f32], gt: &[f32], lambda: f64) -> f64 {
    let dev = Device::flex();
    let n = gt.len();
    let g = GtScale::from_maps(&[gt], (n, 1), &dev);
    let p = Tensor::<4>::from_data(TensorData::new(pred.to_vec(), [1, 1, 1, n]), &dev);
    f64::from(si_log_loss(p, &g, lambda).into_scalar::<f32>())
}

/// The scale-invariant log loss: with λ = 1 it vanishes for any rescaled ground truth (with the
/// training λ = 0.85 exactly (1 − λ)·ln²k is left, the part that pins the metric scale), it is
/// positive for anything else, ignores invalid pixels (NaN, ≤ 0.1 m, ≥ 80 m) and matches a hand
/// computation.
#[test]
fn scale_invariant_loss_is_scale_free_ignores_invalid_pixels_and_matches_by_hand() {
    let nan = f32::NAN;
    let gt = [2.0f32, nan, 5.0, 0.05, 11.0, 95.0, 0.7];
    let valid = [0usize, 2, 4, 6];
    for k in [0.2f32, 1.0, 3.0, 40.0] {
        // Invalid pixels get arbitrary predictions: they must not matter.
        let pred: Vec<f32> =
            gt.iter().enumerate().map(|(i, d)| if valid.contains(&i) { k * d } else { 1.0 + i as f32 }).collect();
        assert!(si_loss(&pred, &gt, 1.0).abs() < 1e-6, "k = {k}: {}", si_loss(&pred, &gt, 1.0));
        let ln_k = f64::from(k).ln();
        let want = (1.0 - SI_LAMBDA) * ln_k * ln_k;
        assert!((si_loss(&pred, &gt, SI_LAMBDA) - want).abs() < 1e-5, "k = {k}");
    }
    let bent = [2.0f32, 1.0, 5.0 * 1.3, 1.0, 11.0, 1.0, 0.7 * 0.8];
    assert!(si_loss(&bent, &gt, 1.0) > 1e-3 && si_loss(&bent, &gt, SI_LAMBDA) > 1e-3);
    let moved: Vec<f32> = bent.iter().enumerate().map(|(i, p)| if valid.contains(&i) { *p } else { 7.0 }).collect();
    assert_eq!(si_loss(&bent, &gt, SI_LAMBDA), si_loss(&moved, &gt, SI_LAMBDA));
    // By hand: g = ln(pred/gt) = (ln 2, 0, −ln 2, ln 4) over the valid pixels.
    let pred = [4.0f32, 0.3, 5.0, 9.0, 5.5, 3.0, 2.8];
    let g = [2f64.ln(), 0.0, -(2f64.ln()), 4f64.ln()];
    let mean = g.iter().sum::<f64>() / 4.0;
    let mean_sq = g.iter().map(|x| x * x).sum::<f64>() / 4.0;
    assert!((mean - 2f64.ln() / 2.0).abs() < 1e-12 && (mean_sq - 6.0 * 2f64.ln().powi(2) / 4.0).abs() < 1e-12);
    let want = mean_sq - 0.85 * mean * mean; // = ln²2·(1.5 − 0.85/4)
    assert!((si_loss(&pred, &gt, 0.85) - want).abs() < 1e-5, "{} vs {want}", si_loss(&pred, &gt, 0.85));
}

/// With the same seed and 50 steps, ground-truth supervision takes the held-out town's
/// validation abs_rel far below where the self-supervised run leaves it, and its ground-truth
/// loss falls by more than 30 %; the choice is recorded in the checkpoint and in the retrain
/// command of exported weights.
#[test]
fn ground_truth_supervision_beats_self_supervision_on_a_small_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("synth");
    synth_gt_data(&data);
    let opts = |sup: &'static str| {
        [
            "--steps",
            "50",
            "--lr",
            "2e-3",
            "--smooth-weight",
            "0.01",
            "--val-every",
            "50",
            "--checkpoint-every",
            "50",
            "--supervision",
            sup,
        ]
    };
    let (gt_run, none_run) = (tmp.path().join("gt"), tmp.path().join("none"));
    train(&data, &gt_run, &opts("gt"));
    train(&data, &none_run, &opts("none"));
    let last_abs_rel = |r: &Path| value(entries(r, "val").last().unwrap(), "abs_rel");
    let (with_gt, without) = (last_abs_rel(&gt_run), last_abs_rel(&none_run));
    assert!(with_gt < 0.7 * without, "abs_rel: gt {with_gt:.3}, none {without:.3}");
    let t = entries(&gt_run, "train");
    let mean = |es: &[LogEntry]| es.iter().map(|e| value(e, "gt")).sum::<f64>() / es.len() as f64;
    let (first, last) = (mean(&t[..5]), mean(&t[t.len() - 5..]));
    assert!(last < 0.7 * first, "gt loss {first:.4} → {last:.4}");
    assert!(t.iter().all(|e| value(e, "photometric") == 0.0), "gt alone runs no view synthesis");
    // The self-supervised run's log has no gt key at all (its lines are as before).
    assert!(entries(&none_run, "train").iter().all(|e| !e.values.contains_key("gt")));
    let (state, _, _) = load_checkpoint(&gt_run, &Device::flex(), AdamConfig::new().init()).unwrap();
    assert_eq!(state.config.loss.supervision, Supervision::Gt);
    let w = tmp.path().join("m.safetensors");
    run_ok(&["export-weights", gt_run.to_str().unwrap(), "-o", w.to_str().unwrap()]);
    let info = read_weights_info(&w).unwrap();
    assert!(info.training_data.contains("--supervision gt --gt-weight 1"), "{}", info.training_data);
}

/// `both` adds the ground-truth term to the self-supervised objective, resumes as it ran, and
/// augmentation (with tilts under `gt`) trains too.
#[test]
fn both_supervisions_and_augmentation_train_and_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("synth");
    synth_gt_data(&data);
    let r = tmp.path().join("both");
    let args = [
        "--steps",
        "4",
        "--batch",
        "2",
        "--val-every",
        "0",
        "--checkpoint-every",
        "2",
        "--supervision",
        "both",
        "--gt-weight",
        "0.5",
        "--augment",
    ];
    let full = tmp.path().join("full");
    assert_resume_is_bit_for_bit(&data, &r, &full, &args, "2", "augmented `both` runs resume bit for bit");
    for e in entries(&r, "train") {
        let (photo, gt, total) = (value(&e, "photometric"), value(&e, "gt"), value(&e, "total"));
        assert!(photo > 0.0 && gt > 0.0 && total > photo + 0.5 * gt - 1e-6, "{e:?}");
    }
    let tilted = tmp.path().join("tilted");
    train(&data, &tilted, &["--steps", "2", "--batch", "2", "--val-every", "0", "--supervision", "gt", "--augment"]);
    let plain = tmp.path().join("plain");
    train(&data, &plain, &["--steps", "2", "--batch", "2", "--val-every", "0", "--supervision", "gt"]);
    assert_ne!(log_text(&tilted), log_text(&plain), "augmentation changed nothing");
}

/// `--sky-depth` supervises the sky (the synthetic towns' upper rows have no depth): it changes
/// the ground-truth loss, is kept by a resumed run (bit for bit), lands in the weights' retrain
/// command, and is refused without ground-truth supervision or outside the loss's range.
#[test]
fn sky_supervision_counts_the_sky_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("synth");
    synth_gt_data(&data);
    let base = ["--steps", "2", "--batch", "2", "--val-every", "0", "--checkpoint-every", "1", "--supervision", "gt"];
    let plain = tmp.path().join("plain");
    train(&data, &plain, &base);
    let sky = tmp.path().join("sky");
    let with_sky = [&base[..], &["--sky-depth", "79"]].concat();
    let full = tmp.path().join("full");
    assert_resume_is_bit_for_bit(&data, &sky, &full, &with_sky, "1", "the sky option survives a resume");
    let gt = |p: &Path| value(&entries(p, "train")[0], "gt");
    assert!(gt(&sky) > gt(&plain), "the sky adds error on the first step: {} vs {}", gt(&sky), gt(&plain));
    let weights = tmp.path().join("sky.safetensors");
    run_ok(&["export-weights", sky.to_str().unwrap(), "-o", weights.to_str().unwrap()]);
    let info = read_weights_info(&weights).unwrap();
    assert!(info.training_data.contains("--sky-depth 79"), "{}", info.training_data);
    for (extra, needle) in [
        (&["--sky-depth", "79"][..], "--sky-depth needs --supervision gt or both"),
        (&["--sky-depth", "200", "--supervision", "gt"][..], "--sky-depth must lie between"),
    ] {
        let r = tmp.path().join("refused");
        let args = common::train_args(&data, &r, &[&["--steps", "1"][..], extra].concat());
        let out = run(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(!out.status.success());
        assert_stderr_has(&out, needle);
    }
}

/// Ground-truth supervision on data without ground truth (here a toy dataset whose depth maps of
/// one drive were removed) stops before training, naming the dataset and a missing file.
#[test]
fn ground_truth_supervision_without_ground_truth_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("toy");
    common::toy_train_data(&data);
    std::fs::remove_dir_all(data.join("drive00/fov360/depth")).unwrap();
    for sup in ["gt", "both"] {
        let r = tmp.path().join(sup);
        let out = run(&[
            "train",
            "--data",
            data.to_str().unwrap(),
            "-o",
            r.to_str().unwrap(),
            "--steps",
            "1",
            "--supervision",
            sup,
        ]);
        assert!(!out.status.success());
        assert_stderr_has(&out, &format!("--supervision {sup} needs ground-truth depth"));
        assert_stderr_has(&out, data.to_str().unwrap());
        assert_stderr_has(&out, "6 of the 12 samples");
        assert_stderr_has(&out, "depth/000001.exr");
        assert!(!r.join("log.jsonl").exists(), "no step was taken");
    }
    // Self-supervised training does not need it.
    train(&data, &tmp.path().join("none"), &["--steps", "1", "--val-every", "0"]);
}

/// A sample of three different frames and a ground-truth map, 16×4.
fn aug_sample() -> (Sample, CylView) {
    let (w, h) = (16usize, 4usize);
    let frames =
        [0u64, 1, 2].map(|f| (0..3 * w * h).map(|i| ((i as u64 * 37 + f * 11) % 101) as f32 / 100.0).collect());
    let gt = (0..w * h).map(|i| if i % 7 == 3 { f32::NAN } else { 1.0 + i as f32 / 8.0 }).collect();
    let view = CylView::full(Cylinder::new(w as u32, h as u32, 1.0).unwrap());
    (Sample { frames, depth: None, gt: Some(gt) }, view)
}

fn nan_eq(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

#[test]
fn mirror_and_roll_move_columns_of_all_frames_and_the_ground_truth_alike() {
    let (sample, view) = aug_sample();
    let w = 16;
    let planes = |s: &Sample| {
        let mut v: Vec<Vec<f32>> = s.frames.to_vec();
        v.push(s.gt.clone().unwrap());
        v
    };
    let mut mirrored = sample.clone();
    Augmentation { mirror: true, ..Augmentation::IDENTITY }.apply(&mut mirrored, &view);
    for (a, b) in planes(&sample).iter().zip(planes(&mirrored)) {
        // Column x of each row (of every channel) is column w − 1 − x of the original.
        let want: Vec<f32> = (0..a.len()).map(|i| a[i / w * w + (w - 1 - i % w)]).collect();
        assert!(nan_eq(&b, &want));
    }
    let mut rolled = sample.clone();
    Augmentation { roll: 5, ..Augmentation::IDENTITY }.apply(&mut rolled, &view);
    for (a, b) in planes(&sample).iter().zip(planes(&rolled)) {
        let want: Vec<f32> = (0..a.len()).map(|i| a[i / w * w + (i % w + w - 5) % w]).collect();
        assert!(nan_eq(&b, &want));
        // The same pixels, rearranged.
        let sorted = |v: &[f32]| {
            let mut v: Vec<u32> = v.iter().map(|x| x.to_bits()).collect();
            v.sort_unstable();
            v
        };
        assert_eq!(sorted(a), sorted(&b));
    }
}

/// Jitter (and every geometric draw) is shared by the three frames: identical frames stay
/// identical, however augmented. Draws depend only on seed, step and place in the batch.
#[test]
fn augmentation_is_shared_by_the_frames_and_deterministic() {
    let (mut sample, view) = aug_sample();
    sample.frames = [(); 3].map(|()| sample.frames[0].clone());
    let opts = AugmentOptions::for_run(360, Supervision::Gt);
    assert!(opts.roll && opts.tilt);
    assert!(!AugmentOptions::for_run(360, Supervision::Both).tilt);
    assert!(!AugmentOptions::for_run(180, Supervision::Gt).roll);
    let mut changed = 0;
    for step in 0..8 {
        let a = Augmentation::draw(7, step, 1, 16, opts);
        assert_eq!(a, Augmentation::draw(7, step, 1, 16, opts));
        assert!((0.8..=1.2).contains(&a.brightness) && (0.9..=1.1).contains(&a.gamma));
        assert!(a.gains.iter().all(|g| (0.9..=1.1).contains(g)));
        assert!(a.tilt.unwrap().to_axis_angle().1 <= 3f64.to_radians() + 1e-12);
        let (mut x, mut y) = (sample.clone(), sample.clone());
        a.apply(&mut x, &view);
        Augmentation::draw(7, step, 1, 16, opts).apply(&mut y, &view);
        assert!(x.frames.iter().chain(&y.frames).all(|f| f == &x.frames[0]), "step {step}");
        assert!(nan_eq(x.gt.as_ref().unwrap(), y.gt.as_ref().unwrap()));
        changed += usize::from(x.frames[0] != sample.frames[0]);
    }
    assert_eq!(changed, 8);
    let draws: Vec<Augmentation> = [(7, 0, 0), (7, 1, 0), (7, 0, 1), (8, 0, 0)]
        .iter()
        .map(|&(s, k, i)| Augmentation::draw(s, k, i, 16, opts))
        .collect();
    for i in 0..draws.len() {
        for j in i + 1..draws.len() {
            assert_ne!(draws[i], draws[j]);
        }
    }
}

/// `--init-depth` starts the depth network from a weights file: a run started from another
/// run's exported weights begins at that run's validation error (not an untrained one's), the
/// weights' width must match, and the retrain command records the flag.
#[test]
fn init_depth_starts_from_exported_weights() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    common::toy_train_data(&data);
    let first = tmp.path().join("first");
    train(&data, &first, &["--steps", "6", "--val-every", "6", "--val-samples", "4"]);
    let w = tmp.path().join("first.safetensors");
    run_ok(&["export-weights", first.to_str().unwrap(), "-o", w.to_str().unwrap()]);
    let val = |r: &Path| entries(r, "val").iter().map(|e| value(e, "abs_rel")).collect::<Vec<_>>();
    let trained = *val(&first).last().unwrap();
    let untrained = val(&first)[0];
    assert_ne!(trained, untrained, "six steps changed nothing");
    let second = tmp.path().join("second");
    let init = ["--steps", "1", "--val-every", "1", "--val-samples", "4", "--init-depth", w.to_str().unwrap()];
    train(&data, &second, &init);
    assert!((val(&second)[0] - trained).abs() < 1e-9, "started at {} not {trained}", val(&second)[0]);
    let w2 = tmp.path().join("second.safetensors");
    run_ok(&["export-weights", second.to_str().unwrap(), "-o", w2.to_str().unwrap()]);
    assert!(read_weights_info(&w2).unwrap().training_data.contains(" --init-depth "));
    let wide = run(&[
        "train",
        "--data",
        data.to_str().unwrap(),
        "-o",
        tmp.path().join("wide").to_str().unwrap(),
        "--width",
        "0.5",
        "--size",
        "128x32",
        "--steps",
        "1",
        "--init-depth",
        w.to_str().unwrap(),
    ]);
    assert_stderr_has(&wide, "width 0.25 with wrap padding, but this run trains width 0.5");
    let missing = run(&[
        "train",
        "--data",
        data.to_str().unwrap(),
        "-o",
        tmp.path().join("missing").to_str().unwrap(),
        "--size",
        "128x32",
        "--steps",
        "1",
        "--init-depth",
        tmp.path().join("none.safetensors").to_str().unwrap(),
    ]);
    assert_stderr_has(&missing, "none.safetensors");
}
