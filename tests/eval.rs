//! `cylstereo eval depth|pose` through the real binary: hand-computed metrics, scale
//! invariance of the ATE, JSON output and clear errors for missing or mismatched files.

use crate::common;

use cylstereo::camera::{Pose, StampedPose, write_tum};
use cylstereo::pano::{DepthMap, write_depth_exr};
use glam::DVec3;
use std::path::Path;

/// Runs `eval` with `args`; returns (success, stdout, stderr).
fn eval(args: &[&str]) -> (bool, String, String) {
    let mut all = vec!["eval"];
    all.extend_from_slice(args);
    let out = common::run(&all);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), stderr)
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn close(v: &serde_json::Value, expect: f64) {
    let got = v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"));
    assert!((got - expect).abs() < 1e-9, "{got} vs {expect}");
}

#[test]
fn depth_metrics_match_hand_computed_values() {
    let tmp = tempfile::tempdir().unwrap();
    let (gt, pred) = (tmp.path().join("gt/seq"), tmp.path().join("pred/seq"));
    std::fs::create_dir_all(&gt).unwrap();
    std::fs::create_dir_all(&pred).unwrap();
    // Image a: gt (2, 4, NaN, 90) – NaN and 90 > 80 are not evaluated; pred (1, 4, 7, 7).
    // Median scaling: median(2, 4) / median(1, 4) = 3 / 2.5 = 1.2 → pred (1.2, 4.8).
    let a_gt = DepthMap { width: 2, height: 2, data: vec![2.0, 4.0, f32::NAN, 90.0] };
    let a_pred = DepthMap { width: 2, height: 2, data: vec![1.0, 4.0, 7.0, 7.0] };
    // Image b: prediction = 3 × ground truth everywhere (perfect after scaling).
    let b_gt = DepthMap { width: 2, height: 1, data: vec![5.0, 10.0] };
    let b_pred = DepthMap { width: 2, height: 1, data: vec![15.0, 30.0] };
    write_depth_exr(&gt.join("a.exr"), &a_gt, false).unwrap();
    write_depth_exr(&pred.join("a.exr"), &a_pred, false).unwrap();
    write_depth_exr(&gt.join("b.exr"), &b_gt, false).unwrap();
    write_depth_exr(&pred.join("b.exr"), &b_pred, false).unwrap();
    let out = tmp.path().join("depth.json");
    let (gtd, pd) = (s(&tmp.path().join("gt")), s(&tmp.path().join("pred")));
    let (ok, stdout, err) = eval(&["depth", "--pred", &pd, "--gt", &gtd, "--json", &s(&out)]);
    assert!(ok, "{err}");
    assert!(stdout.contains("abs_rel") && stdout.contains("2 images"), "{stdout}");
    let j = json(&out);
    let img = &j["per_image"][0];
    assert_eq!(img["file"], "seq/a.exr");
    assert_eq!(img["pixels"], 2);
    close(&img["scale"], 1.2);
    // a: |2 − 1.2|/2 = 0.4, |4 − 4.8|/4 = 0.2.
    close(&img["abs_rel"], (0.4 + 0.2) / 2.0);
    close(&img["sq_rel"], (0.64 / 2.0 + 0.64 / 4.0) / 2.0);
    close(&img["rmse"], 0.8);
    close(&img["rmse_log"], (((2.0f64 / 1.2).ln().powi(2) + (4.0f64 / 4.8).ln().powi(2)) / 2.0).sqrt());
    // δ = 1.667 and 1.2: one below 1.25, one below 1.5625, both below 1.953.
    close(&img["a1"], 0.5);
    close(&img["a2"], 0.5);
    close(&img["a3"], 1.0);
    let b = &j["per_image"][1];
    close(&b["scale"], 1.0 / 3.0);
    close(&b["abs_rel"], 0.0);
    close(&j["mean"]["abs_rel"], 0.3 / 2.0);
    close(&j["mean"]["a1"], 0.75);
    // Without scaling b is off by 3×: abs_rel = 2, δ = 3 everywhere.
    let out2 = tmp.path().join("raw.json");
    let (ok, _, err) = eval(&["depth", "--pred", &pd, "--gt", &gtd, "--no-median-scaling", "--json", &s(&out2)]);
    assert!(ok, "{err}");
    let b = &json(&out2)["per_image"][1];
    close(&b["abs_rel"], 2.0);
    close(&b["a3"], 0.0);
    // Caps of 3..6 m drop gt = 2 and 90 of a and 10 of b.
    let out3 = tmp.path().join("caps.json");
    let (ok, _, err) =
        eval(&["depth", "--pred", &pd, "--gt", &gtd, "--min-depth", "3", "--max-depth", "6", "--json", &s(&out3)]);
    assert!(ok, "{err}");
    let a = &json(&out3)["per_image"][0];
    assert_eq!(a["pixels"], 1);
    close(&a["abs_rel"], 0.0);
    // The JSON file is not overwritten without --force.
    let (ok, _, err) = eval(&["depth", "--pred", &pd, "--gt", &gtd, "--json", &s(&out3)]);
    assert!(!ok && err.contains("--force"), "{err}");
}

/// `--elevation` evaluates rows of one band only, each image scaled by its band's median;
/// `--nan-is-far` reads NaN predictions as the far cap; bad bands are clear errors.
/// `--by-distance`: pixels pooled per ground-truth distance range, over all images and per
/// world kind, with the bias of a far surface predicted at half its distance.
#[test]
fn errors_by_distance_pool_pixels_per_kind() {
    let tmp = tempfile::tempdir().unwrap();
    let (gt, pred) = (tmp.path().join("gt"), tmp.path().join("pred"));
    // A town frame: 2 m and 8 m exact, 50 m predicted at 25 m (median scale 8/8 = 1).
    // A park frame: 3 m and 12 m exact.
    let frames = [
        ("town01_drive00", vec![2.0, 8.0, 50.0], vec![2.0, 8.0, 25.0]),
        ("nature01_drive00", vec![3.0, 12.0], vec![3.0, 12.0]),
    ];
    for (drive, g, p) in &frames {
        for (root, v) in [(&gt, g), (&pred, p)] {
            let dir = root.join(drive).join("fov360/depth");
            std::fs::create_dir_all(&dir).unwrap();
            let map = DepthMap { width: v.len() as u32, height: 1, data: v.clone() };
            write_depth_exr(&dir.join("000000.exr"), &map, false).unwrap();
        }
    }
    let out = tmp.path().join("d.json");
    let (ok, stdout, err) = eval(&["depth", "--pred", &s(&pred), "--gt", &s(&gt), "--json", &s(&out)]);
    assert!(ok, "{err}");
    assert!(!stdout.contains("by ground-truth distance"), "{stdout}");
    let (ok, stdout, err) =
        eval(&["depth", "--pred", &s(&pred), "--gt", &s(&gt), "--by-distance", "--json", &s(&out), "--force"]);
    assert!(ok, "{err}");
    assert!(stdout.contains("by ground-truth distance") && stdout.contains("40+"), "{stdout}");
    let j = json(&out);
    let groups: Vec<&str> = j["by_distance"].as_array().unwrap().iter().map(|g| g["kind"].as_str().unwrap()).collect();
    assert_eq!(groups, ["all", "nature", "town"]);
    let all = &j["by_distance"][0]["bins"];
    let pixels: Vec<u64> = all.as_array().unwrap().iter().map(|b| b["pixels"].as_u64().unwrap()).collect();
    assert_eq!(pixels, [2, 1, 1, 0, 1], "0-5: 2 and 3 m; 5-10: 8; 10-20: 12; 40+: 50");
    close(&all[0]["share"], 0.4);
    close(&all[4]["bias"], 0.5);
    close(&all[4]["abs_rel"], 0.5);
    close(&all[4]["a1"], 0.0);
    close(&all[0]["bias"], 1.0);
    assert!(all[3]["abs_rel"].is_null(), "an empty range has no error: {}", all[3]);
    let town = &j["by_distance"][2]["bins"];
    close(&town[4]["share"], 1.0 / 3.0);
    close(&j["by_distance"][1]["bins"][2]["share"], 0.5);
}

#[test]
fn elevation_bands_and_nan_as_far() {
    let tmp = tempfile::tempdir().unwrap();
    let (gt, pred) = (tmp.path().join("gt"), tmp.path().join("pred"));
    std::fs::create_dir_all(&gt).unwrap();
    std::fs::create_dir_all(&pred).unwrap();
    // A 1×4 equirectangular map: rows at 67.5°, 22.5°, −22.5°, −67.5°. Inside ±45° the
    // prediction is the truth halved; outside, the top row is NaN (the product's sky) over a
    // surface 2 m away and the bottom row is exact up to that scale.
    let g = DepthMap { width: 1, height: 4, data: vec![2.0, 4.0, 6.0, 8.0] };
    let p = DepthMap { width: 1, height: 4, data: vec![f32::NAN, 2.0, 3.0, 4.0] };
    write_depth_exr(&gt.join("a.exr"), &g, false).unwrap();
    write_depth_exr(&pred.join("a.exr"), &p, false).unwrap();
    let (gs, ps) = (s(&gt), s(&pred));
    let inner = tmp.path().join("inner.json");
    let (ok, stdout, err) = eval(&["depth", "--pred", &ps, "--gt", &gs, "--elevation", "0:45", "--json", &s(&inner)]);
    assert!(ok, "{err}");
    assert!(stdout.contains("0–45° elevation"), "{stdout}");
    let j = json(&inner);
    assert_eq!(j["per_image"][0]["pixels"], 2);
    close(&j["per_image"][0]["scale"], 2.0);
    close(&j["mean"]["abs_rel"], 0.0);
    // Outside the band the NaN is an error unless it reads as far.
    let (ok, _, err) = eval(&["depth", "--pred", &ps, "--gt", &gs, "--elevation", "45:75"]);
    assert!(!ok && err.contains("a.exr"), "{err}");
    // `eval depth` of the pair with `extra` arguments, its JSON written to `name`.
    let with = |extra: &[&str], name: &str| {
        let out = tmp.path().join(name);
        let out_s = s(&out);
        let mut args = vec!["depth", "--pred", &ps, "--gt", &gs, "--json", &out_s];
        args.extend_from_slice(extra);
        let (ok, stdout, err) = eval(&args);
        assert!(ok, "{extra:?}: {err}");
        (stdout, json(&out))
    };
    let (_, outer) = with(&["--elevation", "45:75", "--nan-is-far", "--max-depth", "10"], "outer.json");
    let img = &outer["per_image"][0];
    // Scale from the finite row only (8 / 4); the NaN row counts as 10 m against 2 m.
    close(&img["scale"], 2.0);
    close(&img["abs_rel"], (10.0 - 2.0) / 2.0 / 2.0);
    // A cylinder's rows are at atan(h): with h_max 2, rows of a 4-row map are at ±56° and ±27°.
    let cylinder = ["--elevation", "45:90", "--projection", "cylinder", "--h-max", "2", "--nan-is-far"];
    assert_eq!(with(&cylinder, "cyl.json").1["per_image"][0]["pixels"], 2);
    // One side of the horizon: above, only the NaN row counts (no finite prediction left to
    // scale by, so scale 1: 10 m against 2 m); below, only the bottom row (exact once scaled).
    for (side, abs_rel) in [("above", 4.0), ("below", 0.0)] {
        let args = ["--elevation", "45:75", "--side", side, "--nan-is-far", "--max-depth", "10"];
        let (stdout, j) = with(&args, &format!("{side}.json"));
        assert!(stdout.contains(&format!("45–75° elevation {side} the horizon")), "{stdout}");
        assert_eq!(j["per_image"][0]["pixels"], 1, "{side}");
        close(&j["per_image"][0]["abs_rel"], abs_rel);
    }
    let (ok, _, err) = eval(&["depth", "--pred", &ps, "--gt", &gs, "--side", "above"]);
    assert!(!ok && err.contains("--elevation"), "--side needs a band: {err}");
    for bad in ["50:40", "0:95", "x:10", "10"] {
        let (ok, _, err) = eval(&["depth", "--pred", &ps, "--gt", &gs, "--elevation", bad]);
        assert!(!ok && (err.contains("elevation") || err.contains("MIN:MAX")), "{bad}: {err}");
    }
}

#[test]
fn depth_errors_name_the_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (gt, pred) = (tmp.path().join("gt"), tmp.path().join("pred"));
    std::fs::create_dir_all(&gt).unwrap();
    std::fs::create_dir_all(&pred).unwrap();
    write_depth_exr(&gt.join("000001.exr"), &DepthMap::filled(4, 2, 3.0), false).unwrap();
    write_depth_exr(&gt.join("000002.exr"), &DepthMap::filled(4, 2, 3.0), false).unwrap();
    write_depth_exr(&pred.join("000001.exr"), &DepthMap::filled(4, 2, 1.0), false).unwrap();
    let (ok, _, err) = eval(&["depth", "--pred", &s(&pred), "--gt", &s(&gt)]);
    assert!(!ok && err.contains("1 of 2") && err.contains("000002.exr"), "{err}");
    write_depth_exr(&pred.join("000002.exr"), &DepthMap::filled(2, 2, 1.0), false).unwrap();
    let (ok, _, err) = eval(&["depth", "--pred", &s(&pred), "--gt", &s(&gt)]);
    assert!(!ok && err.contains("000002.exr") && err.contains("2x2") && err.contains("4x2"), "{err}");
    let (ok, _, err) = eval(&["depth", "--pred", &s(&pred), "--gt", &s(&tmp.path().join("nope"))]);
    assert!(!ok && err.contains("not a folder"), "{err}");
    std::fs::write(pred.join("000002.exr"), b"not an exr").unwrap();
    let (ok, _, err) = eval(&["depth", "--pred", &s(&pred), "--gt", &s(&gt)]);
    assert!(!ok && err.contains("000002.exr"), "{err}");
}

/// A wiggly 12-pose trajectory at 5 fps.
fn trajectory() -> Vec<StampedPose> {
    (0..12)
        .map(|i| {
            let t = i as f64 * 0.2;
            let pos = DVec3::new(3.0 * (0.3 * t).sin(), -1.6 + 0.02 * (5.0 * t).sin(), 2.0 * t + 0.5 * t * t);
            StampedPose { time: t, pose: Pose::from_yaw_pitch_roll(0.2 * t, 0.01 * (3.0 * t).cos(), 0.0, pos) }
        })
        .collect()
}

/// `poses` with positions perturbed deterministically and scaled by `scale`.
fn perturbed(poses: &[StampedPose], scale: f64) -> Vec<StampedPose> {
    poses
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let k = i as f64;
            let noise = DVec3::new((1.7 * k).sin(), (2.3 * k).cos(), (0.9 * k).sin()) * 0.05;
            StampedPose { time: p.time, pose: Pose::new(p.pose.rotation, (p.pose.translation + noise) * scale) }
        })
        .collect()
}

fn ate(gt: &Path, pred: &Path, out: &Path) -> serde_json::Value {
    let (ok, stdout, err) = eval(&["pose", "--pred", &s(pred), "--gt", &s(gt), "--json", &s(out), "--force"]);
    assert!(ok, "{err}");
    assert!(stdout.contains("ATE mean"), "{stdout}");
    json(out)
}

#[test]
fn ate_ignores_a_global_scale_and_catches_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let (gt, pred) = (tmp.path().join("gt/d0"), tmp.path().join("pred/d0"));
    std::fs::create_dir_all(&gt).unwrap();
    std::fs::create_dir_all(&pred).unwrap();
    let (gtd, pd, out) = (tmp.path().join("gt"), tmp.path().join("pred"), tmp.path().join("pose.json"));
    let truth = trajectory();
    write_tum(&gt.join("poses.txt"), &truth, false).unwrap();
    // The truth itself, moved rigidly: zero error on all 12 − 5 + 1 = 8 snippets.
    let moved = Pose::from_yaw_pitch_roll(1.0, 0.1, 0.05, DVec3::new(5.0, 1.0, -3.0));
    let rigid: Vec<StampedPose> =
        truth.iter().map(|p| StampedPose { time: p.time, pose: moved.compose(&p.pose) }).collect();
    write_tum(&pred.join("poses.txt"), &rigid, true).unwrap();
    let j = ate(&gtd, &pd, &out);
    assert_eq!(j["snippets"], 8);
    assert!(j["ate_mean"].as_f64().unwrap() < 1e-6, "{j}");
    // A noisy prediction has an error, and the same one at any global scale.
    write_tum(&pred.join("poses.txt"), &perturbed(&truth, 1.0), true).unwrap();
    let base = ate(&gtd, &pd, &out);
    let m = base["ate_mean"].as_f64().unwrap();
    assert!(m > 1e-3, "{base}");
    // TUM files hold 9 decimals, so at scale 0.01 positions keep about 7 significant digits.
    let same = |a: f64, b: f64| assert!((a - b).abs() <= 1e-5 * b.abs(), "{a} vs {b}");
    for scale in [0.01, 3.7] {
        write_tum(&pred.join("poses.txt"), &perturbed(&truth, scale), true).unwrap();
        let j = ate(&gtd, &pd, &out);
        same(j["ate_mean"].as_f64().unwrap(), m);
        same(j["ate_std"].as_f64().unwrap(), base["ate_std"].as_f64().unwrap());
    }
    // Longer snippets are fewer.
    let (ok, _, err) = eval(&["pose", "--pred", &s(&pd), "--gt", &s(&gtd), "--snippet", "3"]);
    assert!(ok && !err.contains("error"), "{err}");
    // Mismatched frames are errors naming both files.
    write_tum(&pred.join("poses.txt"), &perturbed(&truth[..11], 1.0), true).unwrap();
    let (ok, _, err) = eval(&["pose", "--pred", &s(&pd), "--gt", &s(&gtd)]);
    assert!(!ok && err.contains("11 predicted poses for 12") && err.contains("gt/d0/poses.txt"), "{err}");
    let mut late = perturbed(&truth, 1.0);
    late[4].time += 0.05;
    write_tum(&pred.join("poses.txt"), &late, true).unwrap();
    let (ok, _, err) = eval(&["pose", "--pred", &s(&pd), "--gt", &s(&gtd)]);
    assert!(!ok && err.contains("pose 5"), "{err}");
    std::fs::remove_file(pred.join("poses.txt")).unwrap();
    let (ok, _, err) = eval(&["pose", "--pred", &s(&pd), "--gt", &s(&gtd)]);
    assert!(!ok && err.contains("no prediction") && err.contains("d0/poses.txt"), "{err}");
}
