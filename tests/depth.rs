//! `cylstereo depth` and `init-weights` from the outside: weight files round trip, every bad
//! weight file or option gets a clear error (and no output), and the depth map comes back in
//! the input's projection and size, with `--band-only` NaN exactly outside the network
//! cylinder's band, and by default filled there with the ground and ceiling planes (NaN only
//! for sky), continuous across the band's edge.

use crate::common;

use burn::tensor::{Device, Distribution, Tensor};
use cylstereo::camera::{PanoCamera, ProjectionKind};
use cylstereo::depth::{DispNetConfig, load_weights, save_weights};
use cylstereo::io::MemoryBudget;
use cylstereo::pano::read_depth;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Small network so each run takes well under a second: width 0.125, 256×64 cylinder.
const NET: &str = "256x64";
const WIDTH: &str = "0.125";

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        // 2:1, so detected as equirectangular: coloured stripes with a horizontal gradient.
        let img = image::RgbImage::from_fn(256, 128, |x, y| {
            image::Rgb([((x / 32) * 30) as u8, (y * 2) as u8, if (x / 16) % 2 == 0 { 200 } else { 40 }])
        });
        img.save(dir.path().join("pano.png")).unwrap();
        Self { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn s(&self, name: &str) -> String {
        self.path(name).to_string_lossy().into_owned()
    }

    fn run(&self, args: &[&str]) -> (bool, String) {
        let out = common::run(args);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!stderr.contains("panicked"), "panic: {stderr}");
        (out.status.success(), stderr)
    }

    fn init_weights(&self, name: &str, extra: &[&str]) {
        let o = self.s(name);
        let mut args = vec!["init-weights", "-o", &o, "--width", WIDTH, "--size", NET];
        args.extend_from_slice(extra);
        let (ok, err) = self.run(&args);
        assert!(ok, "init-weights failed: {err}");
    }

    fn depth(&self, weights: Option<&str>, extra: &[&str]) -> (bool, String) {
        let (i, o) = (self.s("pano.png"), self.s("depth.exr"));
        let w = weights.map(|w| self.s(w));
        let mut args = vec!["depth", &i, "-o", &o];
        if let Some(w) = &w {
            args.extend(["--weights", w]);
        }
        args.extend_from_slice(extra);
        self.run(&args)
    }

    fn expect_depth_error(&self, weights: Option<&str>, extra: &[&str], needles: &[&str]) {
        let (ok, err) = self.depth(weights, extra);
        assert!(!ok, "should fail");
        for n in needles {
            assert!(err.contains(n), "error should mention {n:?}: {err}");
        }
        assert!(!self.path("depth.exr").exists(), "no output may be left behind");
    }
}

/// Splits a safetensors file into its JSON header and data bytes.
fn split(path: &Path) -> (serde_json::Map<String, Value>, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    (serde_json::from_slice(&bytes[8..8 + n]).unwrap(), bytes[8 + n..].to_vec())
}

/// A weights file's tensors by name, as `f32` values (all of cylstereo's are `F32`).
fn f32_tensors(path: &Path) -> std::collections::BTreeMap<String, Vec<f32>> {
    let tensors = common::safetensors_tensors(&std::fs::read(path).unwrap());
    tensors
        .into_iter()
        .map(|(name, (_, bytes))| {
            (name, bytes.chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect())
        })
        .collect()
}

/// Writes a safetensors file from a header and data bytes.
fn join(path: &Path, header: &serde_json::Map<String, Value>, data: &[u8]) {
    let h = serde_json::to_vec(header).unwrap();
    let mut out = (h.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&h);
    out.extend_from_slice(data);
    std::fs::write(path, out).unwrap();
}

/// The header and data with tensor `name` cut out (safetensors data must stay contiguous).
fn without_tensor(
    header: &serde_json::Map<String, Value>,
    data: &[u8],
    name: &str,
) -> (serde_json::Map<String, Value>, Vec<u8>) {
    let range =
        |v: &Value| (v["data_offsets"][0].as_u64().unwrap() as usize, v["data_offsets"][1].as_u64().unwrap() as usize);
    let mut tensors: Vec<(String, Value)> = header
        .iter()
        .filter(|(k, _)| *k != "__metadata__" && *k != name)
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    tensors.sort_by_key(|(_, v)| range(v));
    let mut out = header.clone();
    out.remove(name);
    let mut bytes = Vec::new();
    for (k, v) in tensors {
        let (a, b) = range(&v);
        let mut v = v.clone();
        v["data_offsets"] = serde_json::json!([bytes.len(), bytes.len() + b - a]);
        bytes.extend_from_slice(&data[a..b]);
        out.insert(k, v);
    }
    (out, bytes)
}

#[test]
fn weights_round_trip_through_files() {
    let case = Case::new();
    case.init_weights("w.safetensors", &["--seed", "7"]);
    let dev = Device::flex();
    let (model, info) = load_weights(&case.path("w.safetensors"), &dev).unwrap();
    assert_eq!(info.config, DispNetConfig::new(0.125));
    assert_eq!(info.input_size, (256, 64));
    assert!((info.h_max - std::f64::consts::PI / 4.0).abs() < 1e-12, "square-pixel default h_max");
    assert!(info.training_data.contains("untrained"), "{}", info.training_data);
    save_weights(&case.path("again.safetensors"), &model, &info, false).unwrap();
    let (again, info2) = load_weights(&case.path("again.safetensors"), &dev).unwrap();
    assert_eq!(info, info2);
    let x = Tensor::<4>::random([1, 3, 64, 256], Distribution::Uniform(0.0, 1.0), &dev);
    let d = (model.forward(x.clone()).finest().clone() - again.forward(x).finest().clone()).abs().max();
    assert_eq!(d.into_scalar::<f32>(), 0.0, "reloaded network differs");
    // A different seed gives a different network; the same seed the same file.
    case.init_weights("same.safetensors", &["--seed", "7"]);
    case.init_weights("other.safetensors", &["--seed", "8"]);
    assert_eq!(split(&case.path("w.safetensors")).1, split(&case.path("same.safetensors")).1);
    assert_ne!(split(&case.path("w.safetensors")).1, split(&case.path("other.safetensors")).1);
}

/// `init-weights --widen`: a wider network (Net2WiderNet) whose depth is the narrow one's, its
/// metadata saying where it came from; a narrower width or a shape option is refused.
#[test]
fn widened_weights_give_the_same_depth() {
    let case = Case::new();
    case.init_weights("narrow.safetensors", &["--seed", "3"]);
    let (narrow, wide) = (case.s("narrow.safetensors"), case.s("wide.safetensors"));
    let (ok, err) = case.run(&["init-weights", "--widen", &narrow, "--width", "0.2", "-o", &wide]);
    assert!(ok, "{err}");
    let info = cylstereo::depth::read_weights_info(&case.path("wide.safetensors")).unwrap();
    assert_eq!((info.config, info.input_size), (DispNetConfig::new(0.2), (256, 64)));
    assert!(info.training_data.starts_with("widened from width 0.125 to 0.2"), "{}", info.training_data);
    assert!(info.training_data.ends_with("untrained (random initialisation, seed 3)"), "{}", info.training_data);
    let depth_with = |weights: &str, out: &str| {
        let o = case.s(out);
        let (ok, err) =
            case.run(&["depth", &case.s("pano.png"), "-o", &o, "--weights", &case.s(weights), "--band-only"]);
        assert!(ok, "{err}");
        read_depth(&case.path(out), MemoryBudget::default()).unwrap()
    };
    let (a, b) = (depth_with("narrow.safetensors", "a.exr"), depth_with("wide.safetensors", "b.exr"));
    let mut compared = 0;
    for (x, y) in a.data.iter().zip(&b.data) {
        assert_eq!(x.is_nan(), y.is_nan());
        if x.is_finite() {
            assert!((x - y).abs() <= 1e-4 * x, "{x} vs {y}");
            compared += 1;
        }
    }
    // The network band (±38°, the untrained default h_max) covers 42 % of the rows.
    assert!(compared > a.data.len() / 3, "{compared} of {}", a.data.len());
    let narrower = case.s("narrower.safetensors");
    let (ok, err) = case.run(&["init-weights", "--widen", &narrow, "--width", "0.05", "-o", &narrower]);
    assert!(!ok && err.contains("narrow.safetensors") && err.contains("narrower than the network"), "{err}");
    assert!(!case.path("narrower.safetensors").exists());
    let (ok, err) =
        case.run(&["init-weights", "--widen", &narrow, "--width", "0.2", "--size", "512x128", "-o", &narrower]);
    assert!(!ok && err.contains("--size"), "{err}");
}

/// `average-weights`: the parameter-wise mean of two files of one shape, recorded as such; a
/// file of another shape is refused by name and nothing is written.
#[test]
fn averaged_weights_are_the_parameters_mean() {
    let case = Case::new();
    case.init_weights("a.safetensors", &["--seed", "3"]);
    case.init_weights("b.safetensors", &["--seed", "4"]);
    let mean = case.s("mean.safetensors");
    let (ok, err) = case.run(&["average-weights", &case.s("a.safetensors"), &case.s("b.safetensors"), "-o", &mean]);
    assert!(ok, "{err}");
    let info = cylstereo::depth::read_weights_info(&case.path("mean.safetensors")).unwrap();
    assert_eq!((info.config, info.input_size), (DispNetConfig::new(0.125), (256, 64)));
    assert!(info.training_data.starts_with("mean of 2 weight files"), "{}", info.training_data);
    assert!(info.training_data.ends_with("untrained (random initialisation, seed 3)"), "{}", info.training_data);
    let (a, b, m) = (
        f32_tensors(&case.path("a.safetensors")),
        f32_tensors(&case.path("b.safetensors")),
        f32_tensors(&case.path("mean.safetensors")),
    );
    assert_eq!((a.len(), m.keys().collect::<Vec<_>>()), (b.len(), a.keys().collect()));
    let mut differ = 0;
    for (name, x) in &a {
        for ((x, y), m) in x.iter().zip(&b[name]).zip(&m[name]) {
            assert!((m - 0.5 * (x + y)).abs() < 1e-6, "{name}: {m} is not the mean of {x} and {y}");
            differ += usize::from(x != y);
        }
    }
    assert!(differ > 1000, "the two seeds' weights should differ ({differ} values do)");
    let (c, bad) = (case.s("c.safetensors"), case.s("bad.safetensors"));
    let (ok, err) = case.run(&["init-weights", "-o", &c, "--width", WIDTH, "--size", "512x64"]);
    assert!(ok, "{err}");
    let (ok, err) = case.run(&["average-weights", &case.s("a.safetensors"), &case.s("c.safetensors"), "-o", &bad]);
    assert!(!ok && err.contains("c.safetensors") && err.contains("512x64"), "{err}");
    assert!(!case.path("bad.safetensors").exists());
    let (ok, err) = case.run(&["average-weights", &case.s("a.safetensors"), "-o", &bad]);
    assert!(!ok && err.contains("2"), "one file is no average: {err}");
}

/// `info` on weights: the network's shape and training record from the header; a cut file is
/// named as truncated.
#[test]
fn info_describes_weights() {
    let case = Case::new();
    case.init_weights("w.safetensors", &["--seed", "5"]);
    let out = common::run_ok(&["info", &case.s("w.safetensors")]);
    let text = String::from_utf8(out.stdout).unwrap();
    let params = burn::module::Module::num_params(&DispNetConfig::new(0.125).init(&Device::flex()));
    for part in [
        "depth network weights".to_string(),
        format!("width 0.125 ({params} parameters), wrap padding"),
        "cylinder 256x64".into(),
        "training: untrained (random initialisation, seed 5)".into(),
    ] {
        assert!(text.contains(&part), "{part:?} not in {text}");
    }
    let bytes = std::fs::read(case.path("w.safetensors")).unwrap();
    std::fs::write(case.path("cut.safetensors"), &bytes[..bytes.len() / 2]).unwrap();
    let (ok, err) = case.run(&["info", &case.s("cut.safetensors")]);
    assert!(!ok && err.contains("cut.safetensors") && err.contains("truncated"), "{err}");
}

#[test]
fn depth_comes_back_in_the_input_projection_with_nan_outside_the_band() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let (ok, err) = case.depth(Some("w.safetensors"), &["--preview", &case.s("preview.png"), "--band-only"]);
    assert!(ok, "{err}");
    let depth = read_depth(&case.path("depth.exr"), MemoryBudget::default()).unwrap();
    assert_eq!((depth.width, depth.height), (256, 128));
    let (_, info) = load_weights(&case.path("w.safetensors"), &Device::flex()).unwrap();
    let cam = PanoCamera::new(ProjectionKind::Equirect, 256, 128).unwrap();
    let (mut inside, mut outside) = (0, 0);
    for y in 0..128 {
        let (_, h) = cam.pixel_to_theta_h(0.0, y as f64);
        let row = &depth.data[y as usize * 256..(y as usize + 1) * 256];
        // Rows straddling the band's edge (within one cylinder row) may go either way.
        let margin = 2.0 * info.h_max / 64.0;
        if h.abs() < info.h_max - margin {
            inside += 1;
            assert!(row.iter().all(|d| d.is_finite() && *d > 0.0), "row {y} (h = {h}) should be depth");
        } else if h.abs() > info.h_max + margin {
            outside += 1;
            assert!(row.iter().all(|d| d.is_nan()), "row {y} (h = {h}) is outside the band");
        }
    }
    assert!(inside > 40 && outside > 40, "band split {inside}/{outside}");
    // Disparity ∈ (0.01, 10.01), so depth ∈ (1/10.01, 100).
    assert!(depth.data.iter().filter(|d| d.is_finite()).all(|&d| d > 0.0999 && d < 100.0));
    let preview = image::open(case.path("preview.png")).unwrap();
    assert_eq!((preview.width(), preview.height()), (256, 128));
}

#[test]
fn cylinder_flag_writes_the_network_cylinder_at_the_input_width() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let (ok, err) = case.depth(Some("w.safetensors"), &["--cylinder", "--net-size", "128x64"]);
    assert!(ok, "{err}");
    let depth = read_depth(&case.path("depth.exr"), MemoryBudget::default()).unwrap();
    // Network aspect 128:64 at the input's width 256.
    assert_eq!((depth.width, depth.height), (256, 128));
    assert!(depth.data.iter().all(|d| d.is_finite() && *d > 0.0), "a cylinder has no rows outside its band");
}

#[test]
fn cylindrical_input_gets_depth_of_its_own_size() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let img = image::RgbImage::from_fn(384, 40, |x, y| image::Rgb([(x % 200) as u8, (y * 5) as u8, 60]));
    img.save(case.path("cyl.png")).unwrap();
    let (i, o, w) = (case.s("cyl.png"), case.s("depth.exr"), case.s("w.safetensors"));
    // A narrower band (h_max 0.5) than the network's (π/4): every row is inside.
    let args = ["depth", &i, "-o", &o, "--weights", &w, "--projection", "cylinder", "--h-max", "0.5"];
    let (ok, err) = case.run(&args);
    assert!(ok, "{err}");
    let depth = read_depth(&case.path("depth.exr"), MemoryBudget::default()).unwrap();
    assert_eq!((depth.width, depth.height), (384, 40));
    assert!(depth.data.iter().all(|d| d.is_finite() && *d > 0.0));
    // A taller band (h_max 1.5): the top and bottom rows lie outside the network's and are NaN
    // with --band-only (by default they may be filled with planes).
    std::fs::remove_file(case.path("depth.exr")).unwrap();
    let args = ["depth", &i, "-o", &o, "--weights", &w, "--projection", "cylinder", "--h-max", "1.5", "--band-only"];
    let (ok, err) = case.run(&args);
    assert!(ok, "{err}");
    let depth = read_depth(&case.path("depth.exr"), MemoryBudget::default()).unwrap();
    let row = |y: usize| &depth.data[y * 384..(y + 1) * 384];
    assert!(row(0).iter().chain(row(39)).all(|d| d.is_nan()));
    assert!(row(20).iter().all(|d| d.is_finite()));
}

/// Mirror averaging (the default) makes depth commute with the mirror `θ → −θ`: the depth of
/// the mirrored panorama is the mirrored depth, to float rounding. A random network alone is
/// far from that (`--no-mirror`), so the check can fail.
#[test]
fn mirror_averaged_depth_commutes_with_the_mirror() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let mut img = image::open(case.path("pano.png")).unwrap().to_rgb8();
    image::imageops::flip_horizontal_in_place(&mut img);
    img.save(case.path("mirror.png")).unwrap();
    let w = case.s("w.safetensors");
    let asymmetry = |extra: &[&str]| -> f32 {
        let mut maps = Vec::new();
        for input in ["pano.png", "mirror.png"] {
            let (i, o) = (case.s(input), case.s(&format!("{input}.exr")));
            let mut args = vec!["depth", &i, "-o", &o, "--weights", &w, "--force"];
            args.extend_from_slice(extra);
            let (ok, err) = case.run(&args);
            assert!(ok, "{err}");
            maps.push(read_depth(Path::new(&o), MemoryBudget::default()).unwrap());
        }
        let (d, m) = (&maps[0], &maps[1]);
        let mut worst = 0.0f32;
        for y in 0..d.height {
            for x in 0..d.width {
                let (a, b) = (d.get(x, y), m.get(d.width - 1 - x, y));
                if a.is_finite() || b.is_finite() {
                    worst = worst.max((a - b).abs() / a.abs().max(b.abs()));
                }
            }
        }
        worst
    };
    let averaged = asymmetry(&[]);
    let alone = asymmetry(&["--no-mirror"]);
    eprintln!("largest relative asymmetry: {averaged:e} averaged, {alone:e} alone");
    assert!(averaged < 1e-4, "mirror-averaged depth is asymmetric by {averaged}");
    // A random network's disparity is nearly flat, so its asymmetry is small but not rounding.
    assert!(alone > 1e-3, "the network alone should be asymmetric (is {alone})");
}

/// Without `--weights` the bundled default model runs (a build without one says what to pass);
/// its metadata records how it was trained.
#[test]
fn depth_without_weights_uses_the_bundled_model() {
    let case = Case::new();
    let Some(model) = cylstereo::depth::BUNDLED else {
        case.expect_depth_error(None, &[], &["--weights", "export-weights"]);
        return;
    };
    let (ok, err) = case.depth(None, &[]);
    assert!(ok, "{err}");
    let depth = cylstereo::pano::read_depth(&case.path("depth.exr"), Default::default()).unwrap();
    assert_eq!((depth.width, depth.height), (256, 128));
    assert!(depth.get(128, 64).is_finite() && depth.get(128, 64) > 0.0);
    let (_, info) =
        cylstereo::depth::load_weights_bytes(Path::new(model.name), model.bytes.to_vec(), &Device::flex()).unwrap();
    assert!(info.training_data.contains("retrain: cylstereo train"), "{}", info.training_data);
}

#[test]
fn truncated_and_corrupt_weights_are_reported() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let bytes = std::fs::read(case.path("w.safetensors")).unwrap();
    std::fs::write(case.path("cut.safetensors"), &bytes[..bytes.len() / 2]).unwrap();
    case.expect_depth_error(Some("cut.safetensors"), &[], &["cut.safetensors", "truncated"]);
    std::fs::write(case.path("tiny.safetensors"), &bytes[..5]).unwrap();
    case.expect_depth_error(Some("tiny.safetensors"), &[], &["tiny.safetensors", "truncated"]);
    let mut padded = bytes.clone();
    padded.extend_from_slice(&[0; 16]);
    std::fs::write(case.path("long.safetensors"), &padded).unwrap();
    case.expect_depth_error(Some("long.safetensors"), &[], &["long.safetensors", "corrupt", "16 bytes after"]);
    let mut garbled = bytes.clone();
    garbled[8..40].fill(b'#');
    std::fs::write(case.path("bad.safetensors"), &garbled).unwrap();
    case.expect_depth_error(Some("bad.safetensors"), &[], &["bad.safetensors", "corrupt"]);
    case.expect_depth_error(Some("absent.safetensors"), &[], &["absent.safetensors", "cannot read"]);
}

#[test]
fn wrong_architecture_and_missing_tensors_are_reported() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let (header, data) = split(&case.path("w.safetensors"));

    let mut other = header.clone();
    other["__metadata__"]["cylstereo.architecture"] = Value::from("resnet18");
    join(&case.path("arch.safetensors"), &other, &data);
    case.expect_depth_error(Some("arch.safetensors"), &[], &["wrong architecture", "resnet18"]);

    let mut bare = header.clone();
    bare.remove("__metadata__");
    join(&case.path("bare.safetensors"), &bare, &data);
    case.expect_depth_error(Some("bare.safetensors"), &[], &["wrong architecture", "no cylstereo metadata"]);

    let victim = header.keys().find(|k| k.contains("heads")).unwrap().clone();
    let (missing, rest) = without_tensor(&header, &data, &victim);
    join(&case.path("missing.safetensors"), &missing, &rest);
    case.expect_depth_error(Some("missing.safetensors"), &[], &["missing", &victim]);

    let mut wider = header.clone();
    wider["__metadata__"]["cylstereo.width"] = Value::from("0.25");
    join(&case.path("wider.safetensors"), &wider, &data);
    case.expect_depth_error(Some("wider.safetensors"), &[], &["do not fit", "Shape mismatch"]);
}

#[test]
fn bad_options_are_refused() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    case.expect_depth_error(Some("w.safetensors"), &["--net-size", "300x64"], &["--net-size", "128"]);
    let (ok, err) =
        case.run(&["depth", &case.s("pano.png"), "-o", &case.s("depth.png"), "--weights", &case.s("w.safetensors")]);
    assert!(!ok && err.contains(".exr"), "{err}");
    #[cfg(not(feature = "gpu"))]
    case.expect_depth_error(Some("w.safetensors"), &["--device", "gpu"], &["--features gpu"]);
    let (ok, err) = case.run(&["init-weights", "-o", &case.s("x.safetensors"), "--size", "500x128"]);
    assert!(!ok && err.contains("128"), "{err}");
    assert!(!case.path("x.safetensors").exists());
}

/// The bundled model on the analytic sample, a scene unlike its training towns (shapes on a
/// finite 16 m floor, sky below the horizon beyond it). On the floor, the part of the scene the
/// towns taught it (a street seen from 1.6 m), it must recover the geometry: of random pairs of
/// floor pixels whose exact depths differ by more than 25 %, over 90 % are ordered right
/// (chance, or a constant depth, gets half; this model 99.8 %). The floating shapes in front of the sky it does not separate
/// (`docs/depth-model.md`, the v1 card), so they are not scored.
#[test]
fn bundled_model_orders_the_analytic_floor_by_depth() {
    use cylstereo::camera::Equirect;
    use cylstereo::rng::Rng;
    if cylstereo::depth::BUNDLED.is_none() {
        return;
    }
    let case = Case::new();
    let (ok, err) = case.run(&["depth", common::sample("objects.png").to_str().unwrap(), "-o", &case.s("pred.exr")]);
    assert!(ok, "{err}");
    let pred = read_depth(&case.path("pred.exr"), MemoryBudget::default()).unwrap();
    let gt = read_depth(&common::sample("objects_depth.exr"), MemoryBudget::default()).unwrap();
    let camera = Equirect::new(gt.width, gt.height).unwrap();
    // Floor pixels: the exact point lies on the plane Y = +1.6 m (Y down), within 1 cm.
    let mut floor = Vec::new();
    for y in 0..gt.height {
        for x in 0..gt.width {
            let i = (y * gt.width + x) as usize;
            let (g, p) = (gt.data[i] as f64, pred.data[i] as f64);
            let dir = camera.direction(x as f64 + 0.5, y as f64 + 0.5);
            let h = dir.y / dir.x.hypot(dir.z);
            if g.is_finite() && p.is_finite() && (h * g - 1.6).abs() < 0.01 {
                floor.push((g, p));
            }
        }
    }
    assert!(floor.len() > 10_000, "{} floor pixels in the band", floor.len());
    let mut rng = Rng::new(7);
    let (mut pairs, mut right) = (0u32, 0u32);
    while pairs < 20_000 {
        let (a, b) = (*rng.pick(&floor), *rng.pick(&floor));
        if a.0 / b.0 > 1.25 || b.0 / a.0 > 1.25 {
            pairs += 1;
            right += u32::from((a.0 < b.0) == (a.1 < b.1));
        }
    }
    let ordered = f64::from(right) / f64::from(pairs);
    eprintln!("{} floor pixels; {ordered:.3} of {pairs} pairs ordered right", floor.len());
    assert!(ordered > 0.9, "floor pairs ordered right: {ordered:.3}");
}

/// `h = tan(elevation)` (positive below the horizon) of row `y` of a `w×h` equirectangular map.
fn row_h(width: u32, height: u32, y: u32) -> f64 {
    PanoCamera::new(ProjectionKind::Equirect, width, height).unwrap().pixel_to_theta_h(0.0, f64::from(y)).1
}

/// Acceptance (a): the three bundled photos through `depth` with the bundled model have depth at
/// every pixel but the sky. Sky, for this test: pixels beyond the band above the horizon when no
/// ceiling plane was fitted (the printed line says which planes were). Below the horizon there
/// is no NaN at all (a fitted ground, or the edge floor without one); inside the band none ever.
#[test]
fn bundled_samples_have_depth_everywhere_but_the_sky() {
    let Some(h_max) = common::bundled_h_max() else { return };
    let case = Case::new();
    let mut grounds = 0;
    for name in ["venice", "city", "forest"] {
        let out = case.s(&format!("{name}.exr"));
        let sample = common::sample(&format!("{name}.exr"));
        let run = common::run_ok(&["depth", sample.to_str().unwrap(), "-o", &out]);
        let stdout = String::from_utf8(run.stdout).unwrap();
        let line = stdout.lines().find(|l| l.starts_with("beyond the band: ")).unwrap_or_else(|| panic!("{stdout}"));
        let (ground, ceiling) = (!line.contains("no ground plane"), !line.contains("no ceiling plane"));
        grounds += usize::from(ground);
        eprintln!("{name}: {line}");
        let depth = read_depth(Path::new(&out), MemoryBudget::default()).unwrap();
        let (mut filled, mut sky) = (0usize, 0usize);
        for y in 0..depth.height {
            let h = row_h(depth.width, depth.height, y);
            let beyond = h.abs() > h_max;
            for x in 0..depth.width {
                let d = depth.get(x, y);
                let valid = d.is_finite() && d > 0.0;
                if valid {
                    filled += usize::from(beyond);
                    continue;
                }
                assert!(d.is_nan(), "{name} ({x}, {y}): bad depth {d}");
                sky += 1;
                assert!(beyond, "{name} ({x}, {y}): NaN inside the band");
                assert!(h < 0.0 && !ceiling, "{name} ({x}, {y}), h = {h}: NaN but {line}");
            }
        }
        eprintln!("{name}: {filled} pixels filled beyond the band, {sky} NaN");
    }
    assert!(grounds >= 1, "no sample found a ground plane: the fill was not exercised");
}

/// Acceptance (c): `--band-only` writes exactly what the network path wrote before the fill
/// existed (the library's `estimate_depth`, unfilled), byte for byte, preview included; the
/// default output keeps those values bit for bit in the inner 80% of the band. (Checked also
/// against the binary before the change on the three samples: `depth` and every `stereo`
/// output but the timings were identical.)
#[test]
fn band_only_is_the_network_depth_byte_for_byte() {
    use cylstereo::depth::{DeviceChoice, InferOptions, InferenceNet, WeightsSource, estimate_depth};
    use cylstereo::pano::{ReadOptions, read_panorama, write_depth_exr, write_depth_preview};
    let Some(h_max) = common::bundled_h_max() else { return };
    let case = Case::new();
    let sample = common::sample("venice.exr");
    let sample = sample.to_str().unwrap();
    let (bo, bp, full) = (case.s("band.exr"), case.s("band.png"), case.s("full.exr"));
    common::run_ok(&["depth", sample, "-o", &bo, "--preview", &bp, "--band-only"]);
    common::run_ok(&["depth", sample, "-o", &full]);
    let source = WeightsSource::resolve(None).unwrap();
    let device = DeviceChoice::Cpu.device().unwrap();
    let (net, info) = source.load(&device).unwrap();
    let net = InferenceNet::new(net, DeviceChoice::Cpu, &device);
    let pano = read_panorama(Path::new(sample), &ReadOptions::default()).unwrap();
    let est = estimate_depth(&net, &info, &pano, &InferOptions::default()).unwrap();
    write_depth_exr(&case.path("lib.exr"), &est.depth, false).unwrap();
    write_depth_preview(&case.path("lib.png"), &est.depth, false).unwrap();
    let bytes = |name: &str| std::fs::read(case.path(name)).unwrap();
    assert!(bytes("band.exr") == bytes("lib.exr"), "--band-only depth differs from the network's");
    assert!(bytes("band.png") == bytes("lib.png"), "--band-only preview differs from the network's");
    let (band, full) = (
        read_depth(Path::new(&bo), MemoryBudget::default()).unwrap(),
        read_depth(Path::new(&full), MemoryBudget::default()).unwrap(),
    );
    let mut changed_beyond = 0;
    for y in 0..band.height {
        let h = row_h(band.width, band.height, y);
        for x in 0..band.width {
            let (a, b) = (band.get(x, y), full.get(x, y));
            if h.abs() < 0.8 * h_max {
                assert_eq!(a.to_bits(), b.to_bits(), "({x}, {y}) changed inside the band");
            } else if h.abs() > h_max {
                changed_beyond += usize::from(a.is_nan() && b.is_finite());
            }
        }
    }
    assert!(changed_beyond > 0, "the default output should fill beyond the band");
}

/// The exact depth of a ray-cast box room seen from off-centre, and the fill of its band.
fn box_room_depths(w: u32, h: u32) -> (PanoCamera, cylstereo::pano::DepthMap, cylstereo::pano::DepthMap) {
    use cylstereo::render::raycast::AnalyticScene;
    use glam::DVec3;
    // Floor 1.6 below, ceiling 1.2 above, walls 1.0–3.5 m away: the camera is 1 m from the
    // left wall, so that wall comes before the floor down to 58° below the horizon.
    let scene = AnalyticScene::box_room(DVec3::new(-1.0, -1.2, -3.0), DVec3::new(3.5, 1.6, 2.5)).with_subsamples(1);
    let cam = PanoCamera::new(ProjectionKind::Equirect, w, h).unwrap();
    let (_, truth) = scene.render_panorama(&cam);
    let mut band = truth.clone();
    for y in 0..h {
        if row_h(w, h, y).abs() > 1.0 {
            band.data[(y * w) as usize..((y + 1) * w) as usize].fill(f32::NAN);
        }
    }
    (cam, truth, band)
}

/// Acceptance (b): the fill of a box room's exact depth inside ±45° recovers the floor and the
/// ceiling beyond it to 2% on ≥ 95% of their pixels (walls beyond the band are no plane the
/// fill knows, so pixels whose exact point is not on the floor or ceiling are left out), and
/// the depth does not step by more than 2% between the last row inside the band and the first
/// outside, in any column. At 1024×512 the floor itself changes by 1.2% between those rows
/// (`Δd/d = 2Δφ/sin 2φ` at φ = 45°).
#[test]
fn box_room_floor_and_ceiling_are_filled_from_the_band() {
    use cylstereo::depth::fill_beyond_band;
    let (w, h) = (1024, 512);
    let (cam, truth, mut depth) = box_room_depths(w, h);
    let planes = fill_beyond_band(&cam, &mut depth, 1.0).unwrap();
    eprintln!("{planes}");
    let (ground, ceiling) = (planes.ground.expect("floor plane"), planes.ceiling.expect("ceiling plane"));
    // The fit's inlier band (5% of the distance) takes in some wall points next to the floor
    // and ceiling, which pull the least-squares planes by a few millimetres.
    assert!((ground.offset - 1.6).abs() < 0.01 && (ceiling.offset - 1.2).abs() < 0.01, "{planes}");
    let (mut scored, mut good) = (0usize, 0usize);
    for y in 0..h {
        let hh = row_h(w, h, y);
        if hh.abs() <= 1.0 {
            continue;
        }
        for x in 0..w {
            let t = f64::from(truth.get(x, y));
            // The exact point's Y = h·d: on the floor (+1.6) or the ceiling (−1.2), or a wall.
            let on_plane = (hh * t - 1.6).abs() < 1e-4 || (hh * t + 1.2).abs() < 1e-4;
            if on_plane {
                scored += 1;
                good += usize::from((f64::from(depth.get(x, y)) - t).abs() <= 0.02 * t);
            }
        }
    }
    let fraction = good as f64 / scored as f64;
    eprintln!("{good} of {scored} floor/ceiling pixels beyond the band within 2%");
    assert!(scored > 100_000 && fraction >= 0.95, "{good} of {scored}");
    let last_inside_top = (0..h).find(|&y| row_h(w, h, y) >= -1.0).unwrap();
    let last_inside_bottom = (0..h).rev().find(|&y| row_h(w, h, y) <= 1.0).unwrap();
    let mut worst = 0.0f64;
    for (inside, outside) in [(last_inside_top, last_inside_top - 1), (last_inside_bottom, last_inside_bottom + 1)] {
        for x in 0..w {
            let (a, b) = (f64::from(depth.get(x, inside)), f64::from(depth.get(x, outside)));
            assert!(a.is_finite() && b.is_finite(), "column {x}: {a} / {b}");
            worst = worst.max((a - b).abs() / a.max(b));
        }
    }
    eprintln!("largest step across the band's edge: {:.3}%", 100.0 * worst);
    assert!(worst <= 0.02, "step of {:.2}% across the band's edge", 100.0 * worst);
    // Without the cross-fade the band's own (wall) depth would meet the floor with a step.
    let (_, _, band) = box_room_depths(w, h);
    let raw_step = (0..w)
        .map(|x| {
            let (a, b) = (f64::from(band.get(x, last_inside_bottom)), f64::from(depth.get(x, last_inside_bottom + 1)));
            (a - b).abs() / a.max(b)
        })
        .fold(0.0, f64::max);
    assert!(raw_step > 0.2, "the room should have a wall at the band's edge (step {raw_step})");
}

/// Acceptance (d): with no plane to fit (random depth, or one distance all round), the fill
/// finds no ground and no ceiling, without an error: the inner band stays as it was, below it the
/// level edge floor continues the band's bottom edge, and above it, the band's top being no
/// farther than the floor's distance times `SKY_RATIO`, walls go up to `WALL_TOP_DEG` and NaN
/// (sky) beyond; the `depth` command on a plain sky says it has no ceiling and no walls, leaves
/// NaN above the band and writes depth below it.
#[test]
fn no_plane_continues_the_band_with_walls_above_and_a_floor_below() {
    use cylstereo::depth::{WALL_TOP_DEG, fill_beyond_band};
    use cylstereo::pano::DepthMap;
    use cylstereo::rng::Rng;
    let cam = PanoCamera::new(ProjectionKind::Equirect, 512, 256).unwrap();
    let mut rng = Rng::new(11);
    let band = |y: u32| row_h(512, 256, y).abs() <= 1.0;
    let mut random = DepthMap::from_fn(512, 256, |_, y| if band(y) { 1.0 } else { f32::NAN });
    for d in random.data.iter_mut().filter(|d| d.is_finite()) {
        *d = 0.2 + (rng.next_u64() % 10_000) as f32 / 500.0;
    }
    let sky = DepthMap::from_fn(512, 256, |_, y| if band(y) { 100.0 } else { f32::NAN });
    for (name, depth) in [("random", &mut random), ("sky", &mut sky.clone())] {
        let before = depth.clone();
        let planes = fill_beyond_band(&cam, depth, 1.0).unwrap();
        assert!(planes.ground.is_none() && planes.ceiling.is_none(), "{name}: {planes}");
        assert!(planes.edge_floor.is_some(), "{name}: {planes}");
        assert_eq!(planes.walls.as_ref().map(|w| w.coverage()), Some(1.0), "{name}: {planes}");
        let top = WALL_TOP_DEG.to_radians().tan();
        for y in 0..256 {
            let h = row_h(512, 256, y);
            for x in 0..512 {
                let (d, b) = (depth.get(x, y), before.get(x, y));
                if h.abs() < 0.8 {
                    assert_eq!(d.to_bits(), b.to_bits(), "{name} ({x}, {y}) changed");
                } else if h < -top {
                    assert!(d.is_nan(), "{name} ({x}, {y}) above the walls: {d}");
                } else if h.abs() > 1.0 {
                    assert!(d.is_finite() && d > 0.0, "{name} ({x}, {y}) beyond the band: {d}");
                }
            }
        }
    }
    // The command: the bundled model on a plain blue sky (it was taught the sky is far) finds
    // no ceiling and no wall, and leaves NaN above the band; below it there is depth, from a
    // ground plane or the edge floor (models v2.7 to v2.9 find no plane in the gradient and take the
    // edge floor).
    if common::bundled_h_max().is_none() {
        return;
    }
    let case = Case::new();
    let sky_image = image::RgbImage::from_fn(256, 128, |_, y| image::Rgb([90, 140 + (y / 2) as u8, 230]));
    sky_image.save(case.path("sky.png")).unwrap();
    let (i, o) = (case.s("sky.png"), case.s("sky.exr"));
    let out = common::run_ok(&["depth", &i, "-o", &o]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("no ceiling plane") && stdout.contains("sky: no depth above the band"), "{stdout}");
    let depth = read_depth(Path::new(&o), MemoryBudget::default()).unwrap();
    // Row 14 of 128 is 69.6° up: above the bundled band (±63.4°), below the walls' top (75°).
    assert!(depth.get(0, 0).is_nan() && depth.get(0, 14).is_nan());
    assert!(depth.get(0, 127).is_finite() && depth.get(0, 64).is_finite());
}

/// Every model shipped in `assets/model/` (the default and the alternatives users may pick with
/// `--weights`) loads, records how it was trained, and on a real photo finds the ground.
#[test]
fn shipped_models_load_and_find_the_ground_in_a_real_photo() {
    let case = Case::new();
    let dir = common::root().join("assets/model");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "safetensors"))
        .collect();
    files.sort();
    // The default and model v1 (the comparisons' and v2's starting point) at least.
    assert!(files.len() >= 2 && files.iter().any(|p| p.ends_with("default.safetensors")), "{files:?}");
    let photo = common::sample("venice.exr");
    for w in &files {
        let (_, info) = load_weights(w, &Device::flex()).unwrap();
        assert!(info.training_data.contains("steps"), "{}: {}", w.display(), info.training_data);
        if info.h_max < 1.5 {
            continue; // model v1: the ±45° band alone, no planes beyond it to check
        }
        let o = case.s("venice.exr");
        let out = common::run_ok(&[
            "depth",
            &photo.to_string_lossy(),
            "--weights",
            &w.to_string_lossy(),
            "-o",
            &o,
            "--force",
        ]);
        let said = String::from_utf8_lossy(&out.stdout);
        assert!(said.contains("ground plane") && !said.contains("no ground"), "{}: {said}", w.display());
    }
}
