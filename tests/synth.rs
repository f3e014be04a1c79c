//! `cylstereo synth` end to end: the layout the training loop reads, determinism, the split,
//! and that images, depth and poses agree (GT depth + GT pose warp one frame onto the next).

use crate::common;

use cylstereo::camera::{Cylinder, Pose, read_tum};
use cylstereo::io::MemoryBudget;
use cylstereo::pano::{DepthMap, read_depth, sample_bilinear};
use cylstereo::synth::Manifest;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Runs `synth` into `dir` with the given extra flags; returns (success, stderr).
fn synth(dir: &Path, extra: &[&str]) -> (bool, String) {
    synth_threads(dir, extra, None)
}

/// [`synth`] on `threads` rayon threads (the default when `None`).
fn synth_threads(dir: &Path, extra: &[&str], threads: Option<usize>) -> (bool, String) {
    let d = dir.to_string_lossy().into_owned();
    let mut cmd = std::process::Command::new(common::bin());
    cmd.args(["synth", "-o", &d]).args(extra);
    if let Some(n) = threads {
        cmd.env("RAYON_NUM_THREADS", n.to_string());
    }
    let out = cmd.output().expect("binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    (out.status.success(), stderr)
}

/// Every file under `dir` with its bytes, keyed by relative path.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.strip_prefix(dir).unwrap().to_owned(), std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn rgb(path: &Path) -> (u32, u32, Vec<f32>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
    let (w, h) = img.dimensions();
    (w, h, img.as_raw().iter().map(|&v| f32::from(v) / 255.0).collect())
}

fn mask(path: &Path) -> Vec<bool> {
    image::open(path).unwrap().to_luma8().as_raw().iter().map(|&v| v > 127).collect()
}

fn depth(path: &Path) -> DepthMap {
    read_depth(path, MemoryBudget::default()).unwrap()
}

#[test]
fn same_seed_gives_identical_files_on_any_thread_count_and_another_seed_does_not() {
    let tmp = tempfile::tempdir().unwrap();
    let flags = [
        "--towns",
        "2",
        "--drives",
        "1",
        "--frames",
        "3",
        "--size",
        "128x32",
        "--fov",
        "360,100",
        "--noise",
        "0.02",
        "--camera-fx",
        "none",
    ];
    let run = |name: &str, seed: &str, threads: Option<usize>| {
        let dir = tmp.path().join(name);
        let mut f = flags.to_vec();
        f.extend(["--seed", seed]);
        let (ok, err) = synth_threads(&dir, &f, threads);
        assert!(ok, "{err}");
        snapshot(&dir)
    };
    let a = run("a", "7", None);
    let b = run("b", "7", Some(1));
    assert!(a.len() > 20, "{} files", a.len());
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in &a {
        assert!(*v == b[k], "{} differs between two runs with the same seed", k.display());
    }
    let c = run("c", "8", None);
    let frame = Path::new("train/town00_drive00/fov360/rgb/000000.png");
    assert_ne!(a[frame], c[frame], "another seed gives another frame");
}

#[test]
fn layout_split_and_static_frames_follow_the_manifest() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ds");
    let (ok, err) =
        synth(&dir, &["--towns", "3", "--drives", "2", "--frames", "12", "--size", "96x24", "--min-step", "0.5"]);
    assert!(ok, "{err}");
    let m = Manifest::read(&dir).unwrap();
    assert_eq!(
        (m.header.camera.width, m.header.camera.height, m.header.camera.h_max, m.header.fps),
        (96, 24, 1.0, Some(5.0))
    );
    assert_eq!(
        m.header.crops.iter().map(|c| (c.fov_deg, c.width)).collect::<Vec<_>>(),
        [(360, 96), (270, 72), (180, 48), (100, 26)]
    );
    assert_eq!(m.split.test_towns, ["town02"]);
    assert_eq!(m.split.train_towns, ["town00", "town01"]);
    // Lists: test only from the held-out town, train and val never share a drive.
    let lines = |f: &str| -> Vec<(String, usize)> {
        std::fs::read_to_string(dir.join(f))
            .unwrap()
            .lines()
            .map(|l| {
                let (d, t) = l.split_once(' ').unwrap();
                (d.to_owned(), t.parse().unwrap())
            })
            .collect()
    };
    let (train, val, test) = (lines("train.txt"), lines("val.txt"), lines("test.txt"));
    assert_eq!((train.len(), val.len(), test.len()), (m.split.counts.train, m.split.counts.val, m.split.counts.test));
    assert!(!train.is_empty() && !val.is_empty() && !test.is_empty());
    assert!(test.iter().all(|(d, _)| d.starts_with("test/town02_")));
    assert!(train.iter().chain(&val).all(|(d, _)| d.starts_with("train/") && !d.contains("town02")));
    assert!(train.iter().all(|(d, _)| val.iter().all(|(v, _)| v != d)));
    for town in &m.towns {
        for drive in &town.drives {
            let poses = read_tum(&dir.join(&drive.dir).join("poses.txt")).unwrap();
            assert_eq!(poses.len(), 12);
            for (i, p) in poses.iter().enumerate() {
                assert!((p.time - i as f64 / 5.0).abs() < 1e-9);
            }
            // A frame is a target exactly when the camera moved ≥ 0.5 m on both sides of it.
            let step = |a: usize, b: usize| poses[a].pose.translation.distance(poses[b].pose.translation);
            let listed: Vec<usize> =
                train.iter().chain(&val).chain(&test).filter(|(d, _)| *d == drive.dir).map(|(_, t)| *t).collect();
            let expect: Vec<usize> = (1..11).filter(|&t| step(t - 1, t) >= 0.5 && step(t, t + 1) >= 0.5).collect();
            assert_eq!(listed, expect, "{}", drive.dir);
            assert_eq!(drive.samples, expect.len());
            for c in &m.header.crops {
                for i in 0..12 {
                    let base = dir.join(&drive.dir).join(&c.dir);
                    let (w, h, _) = rgb(&base.join(format!("rgb/{i:06}.png")));
                    assert_eq!((w, h), (c.width, c.height));
                    let d = depth(&base.join(format!("depth/{i:06}.exr")));
                    assert_eq!((d.width, d.height), (c.width, c.height));
                    assert_eq!(mask(&base.join(format!("moving/{i:06}.png"))).len(), (w * h) as usize);
                }
            }
        }
    }
    // A crop is the middle of the full frame.
    let drive = dir.join(&m.towns[0].drives[0].dir);
    let full = depth(&drive.join("fov360/depth/000003.exr"));
    let crop = depth(&drive.join("fov100/depth/000003.exr"));
    let c = &m.header.crops[3];
    for y in 0..crop.height {
        for x in 0..crop.width {
            let (a, b) = (crop.get(x, y), full.get(x + c.x0, y));
            assert!(a == b || (a.is_nan() && b.is_nan()));
        }
    }
}

#[test]
fn refuses_a_non_empty_folder_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("keep.txt"), b"mine").unwrap();
    let flags = ["--towns", "2", "--drives", "1", "--frames", "3", "--size", "64x16", "--fov", "360"];
    let (ok, err) = synth(tmp.path(), &flags);
    assert!(!ok && err.contains("not empty") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    let mut forced = flags.to_vec();
    forced.push("--force");
    let (ok, err) = synth(tmp.path(), &forced);
    assert!(ok, "{err}");
    assert!(tmp.path().join("dataset.json").is_file() && tmp.path().join("keep.txt").is_file());
    let (ok, err) = synth(&tmp.path().join("bad"), &["--towns", "1", "--frames", "3"]);
    assert!(!ok && err.contains("held-out"), "{err}");
}

/// Warps frame `s` into frame `t` with `t`'s GT depth and both GT poses; returns the PSNR (dB)
/// over static, non-occluded pixels and how many there were.
fn warp_psnr(drive: &Path, poses: &[Pose], cyl: &Cylinder, t: usize, s: usize) -> (f64, usize) {
    let base = drive.join("fov360");
    let (w, h, target) = rgb(&base.join(format!("rgb/{t:06}.png")));
    let (_, _, source) = rgb(&base.join(format!("rgb/{s:06}.png")));
    let (dt, ds) = (depth(&base.join(format!("depth/{t:06}.exr"))), depth(&base.join(format!("depth/{s:06}.exr"))));
    let (mt, ms) = (mask(&base.join(format!("moving/{t:06}.png"))), mask(&base.join(format!("moving/{s:06}.png"))));
    let t_to_s = poses[s].inverse().compose(&poses[t]);
    let (mut warped, mut keep) = (vec![0.0f32; target.len()], vec![false; target.len()]);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let d = f64::from(dt.get(x, y));
            if !d.is_finite() || mt[i] {
                continue;
            }
            let p = t_to_s.transform_point(cyl.unproject(f64::from(x), f64::from(y), d));
            let Some((xs, ys, d_s)) = cyl.project(p) else { continue };
            // Bilinear needs both rows inside the image.
            if ys < 0.0 || ys > f64::from(h - 1) {
                continue;
            }
            // Occluded or disoccluded: the source sees another depth there (1 % tolerates
            // bilinear blending on smooth surfaces, not across edges); moving things in the
            // source break the static-scene model.
            let [seen] = sample_bilinear::<1>(&ds.data, w, h, xs, ys);
            let moving = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)].iter().any(|(ox, oy)| {
                let (xi, yi) =
                    (((xs.floor() + ox) as i64).rem_euclid(i64::from(w)), ((ys.floor() + oy) as u32).min(h - 1));
                ms[(yi * w) as usize + xi as usize]
            });
            if !(f64::from(seen) - d_s).abs().lt(&(0.01 * d_s)) || moving {
                continue;
            }
            let c: [f32; 3] = sample_bilinear(&source, w, h, xs, ys);
            warped[i * 3..i * 3 + 3].copy_from_slice(&c);
            keep[i] = true;
        }
    }
    let mask3: Vec<bool> = keep.iter().flat_map(|&k| [k, k, k]).collect();
    (common::psnr(&target, &warped, 1.0, Some(&mask3)), keep.iter().filter(|&&k| k).count())
}

#[test]
fn gt_depth_and_pose_warp_each_frame_onto_the_next() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ds");
    let (ok, err) = synth(
        &dir,
        &["--towns", "2", "--drives", "2", "--frames", "4", "--size", "512x128", "--fov", "360", "--seed", "3"],
    );
    assert!(ok, "{err}");
    let m = Manifest::read(&dir).unwrap();
    let cyl = Cylinder::new(m.header.camera.width, m.header.camera.height, m.header.camera.h_max).unwrap();
    for town in &m.towns {
        for drive in &town.drives {
            let path = dir.join(&drive.dir);
            let poses: Vec<Pose> = read_tum(&path.join("poses.txt")).unwrap().iter().map(|p| p.pose).collect();
            for t in 0..3 {
                let (db, n) = warp_psnr(&path, &poses, &cyl, t, t + 1);
                eprintln!("{} frame {t} ← {}: {db:.1} dB over {n} pixels", drive.dir, t + 1);
                assert!(n > 512 * 128 / 4, "{}: only {n} static visible pixels", drive.dir);
                assert!(db >= 30.0, "{} frame {t}: {db:.1} dB", drive.dir);
            }
        }
    }
}

/// Town 0's first drive (seed 0, 400 frames) has a traffic car drive through the camera at
/// frames 24–27: with `--clearance 0` (the rule off) the camera sees the car's inside there,
/// nearer than a metre in 43 % of directions; by default that car is left out of the drive and
/// the manifest says so.
#[test]
fn traffic_that_would_drive_through_the_camera_is_left_out() {
    let tmp = tempfile::tempdir().unwrap();
    let flags = ["--towns", "2", "--drives", "1", "--frames", "400", "--size", "64x16", "--fov", "360"];
    let make = |name: &str, extra: &[&str]| {
        let dir = tmp.path().join(name);
        let mut f = flags.to_vec();
        f.extend_from_slice(extra);
        let (ok, err) = synth(&dir, &f);
        assert!(ok, "{err}");
        dir
    };
    let (off, on) = (make("off", &["--clearance", "0"]), make("on", &[]));
    let near_share = |dir: &Path, frame: usize| {
        let d = depth(&dir.join(format!("train/town00_drive00/fov360/depth/{frame:06}.exr")));
        d.data.iter().filter(|v| **v < 1.0).count() as f64 / d.data.len() as f64
    };
    let worst = |dir: &Path| (24..=27).map(|i| near_share(dir, i)).fold(0.0, f64::max);
    eprintln!("share of pixels nearer than 1 m: {} with the rule off, {} on", worst(&off), worst(&on));
    assert!(worst(&off) > 0.3, "inside the car: {}", worst(&off));
    assert!(worst(&on) < 0.05, "car left out: {}", worst(&on));
    let (m_off, m_on) = (Manifest::read(&off).unwrap(), Manifest::read(&on).unwrap());
    assert_eq!((m_off.clearance_m, m_on.clearance_m), (0.0, 1.0));
    assert_eq!(m_off.towns[0].drives[0].hidden_movers, 0);
    assert!(m_on.towns[0].drives[0].hidden_movers >= 1);
    // A negative clearance is refused.
    let (ok, err) = synth(&tmp.path().join("bad"), &["--towns", "2", "--frames", "3", "--clearance=-1"]);
    assert!(!ok && err.contains("clearance"), "{err}");
}

/// Every kind of world in one dataset: identical files on one and two threads, kinds and
/// per-kind test lists in the manifest, and a layout the training loader opens.
#[test]
fn mixed_worlds_are_deterministic_recorded_per_kind_and_readable_by_training() {
    let tmp = tempfile::tempdir().unwrap();
    let flags = [
        "--worlds",
        "town,indoor,nature",
        "--towns",
        "2",
        "--drives",
        "1",
        "--frames",
        "4",
        "--size",
        "128x64",
        "--h-max",
        "2",
        "--fov",
        "360",
        "--min-step",
        "0",
    ];
    let a_dir = tmp.path().join("a");
    let (ok, err) = synth_threads(&a_dir, &flags, None);
    assert!(ok, "{err}");
    let (ok, err) = synth_threads(&tmp.path().join("b"), &flags, Some(1));
    assert!(ok, "{err}");
    let (a, b) = (snapshot(&a_dir), snapshot(&tmp.path().join("b")));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in &a {
        assert!(*v == b[k], "{} differs between 1 and 2 threads", k.display());
    }
    let m = Manifest::read(&a_dir).unwrap();
    assert_eq!(m.header.version, 2);
    let kinds: Vec<String> = m.worlds.iter().map(|k| k.to_string()).collect();
    assert_eq!(kinds, ["town", "indoor", "nature"]);
    assert_eq!(m.split.test_towns, ["town01", "indoor01", "nature01"]);
    assert_eq!(m.split.test_by_kind.len(), 3);
    for list in &m.split.test_by_kind {
        let text = std::fs::read_to_string(a_dir.join(&list.file)).unwrap();
        assert_eq!(text.lines().count(), list.samples);
        assert!(list.samples > 0, "{}: no test samples", list.file);
        assert!(text.lines().all(|l| l.starts_with(&format!("test/{}01_drive", list.kind))), "{text}");
    }
    for w in &m.towns {
        let rigs: Vec<String> = w.drives.iter().map(|d| format!("{:?}", d.rig)).collect();
        assert!(w.name.starts_with(w.kind.name()), "{} is a {}", w.name, w.kind);
        assert!(w.drives.iter().all(|d| d.sun.is_some()), "{}: {rigs:?}", w.name);
    }
    // Indoor frames have depth nearly everywhere; every kind has both near and far depth.
    let indoor = depth(&a_dir.join("train/indoor00_drive00/fov360/depth/000001.exr"));
    let nan = indoor.data.iter().filter(|d| d.is_nan()).count();
    assert!(nan * 5 < indoor.data.len(), "{nan} of {} indoor pixels are sky", indoor.data.len());
    let open = cylstereo::train::data::Dataset::open(&a_dir, "train", 360);
    assert!(open.is_ok(), "{:?}", open.err());
}

/// The whole sphere: an equirectangular dataset has depth below the horizon everywhere a
/// surface is hit and records its camera model.
#[test]
fn equirect_datasets_cover_the_whole_sphere() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("eq");
    let flags = [
        "--worlds",
        "indoor",
        "--towns",
        "2",
        "--drives",
        "1",
        "--frames",
        "3",
        "--size",
        "128x64",
        "--projection",
        "equirect",
        "--fov",
        "360",
    ];
    let (ok, err) = synth(&dir, &flags);
    assert!(ok, "{err}");
    let m = Manifest::read(&dir).unwrap();
    assert_eq!((m.header.camera.model.as_str(), m.header.camera.width, m.header.camera.height), ("equirect", 128, 64));
    let d = depth(&dir.join("train/indoor00_drive00/fov360/depth/000000.exr"));
    // Rows next to the poles (floor under the camera, ceiling above) have depth.
    for y in [0usize, 1, 62, 63] {
        let row = &d.data[y * 128..(y + 1) * 128];
        assert!(row.iter().all(|v| v.is_finite() && *v >= 0.0), "row {y}: {row:?}");
    }
}

#[test]
fn bad_world_options_give_clear_errors_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["--worlds", "town,castle"], "castle"),
        (&["--worlds", "town,town"], "twice"),
        (&["--projection", "equirect", "--size", "512x128"], "2:1"),
        (&["--size", "8x2"], "too small"),
        (&["--size", "40000x100"], "too large"),
    ];
    for (i, (flags, needle)) in cases.iter().enumerate() {
        let dir = tmp.path().join(format!("bad{i}"));
        let (ok, err) = synth(&dir, flags);
        assert!(!ok && err.contains(needle), "{flags:?}: {err}");
        assert!(!dir.exists(), "{flags:?} left {}", dir.display());
    }
}
