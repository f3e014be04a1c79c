//! `cylstereo depth` and `init-weights` from the outside: weight files round trip, every bad
//! weight file or option gets a clear error (and no output), and the depth map comes back in
//! the input's projection and size with NaN exactly outside the network cylinder's band.

mod common;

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
            image::Rgb([
                ((x / 32) * 30) as u8,
                (y * 2) as u8,
                if (x / 16) % 2 == 0 { 200 } else { 40 },
            ])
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
    let range = |v: &Value| {
        (
            v["data_offsets"][0].as_u64().unwrap() as usize,
            v["data_offsets"][1].as_u64().unwrap() as usize,
        )
    };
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
    let d =
        (model.forward(x.clone()).finest().clone() - again.forward(x).finest().clone()).abs().max();
    assert_eq!(d.into_scalar::<f32>(), 0.0, "reloaded network differs");
    // A different seed gives a different network; the same seed the same file.
    case.init_weights("same.safetensors", &["--seed", "7"]);
    case.init_weights("other.safetensors", &["--seed", "8"]);
    assert_eq!(split(&case.path("w.safetensors")).1, split(&case.path("same.safetensors")).1);
    assert_ne!(split(&case.path("w.safetensors")).1, split(&case.path("other.safetensors")).1);
}

#[test]
fn depth_comes_back_in_the_input_projection_with_nan_outside_the_band() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let (ok, err) = case.depth(Some("w.safetensors"), &["--preview", &case.s("preview.png")]);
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
            assert!(
                row.iter().all(|d| d.is_finite() && *d > 0.0),
                "row {y} (h = {h}) should be depth"
            );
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
    assert!(
        depth.data.iter().all(|d| d.is_finite() && *d > 0.0),
        "a cylinder has no rows outside its band"
    );
}

#[test]
fn cylindrical_input_gets_depth_of_its_own_size() {
    let case = Case::new();
    case.init_weights("w.safetensors", &[]);
    let img = image::RgbImage::from_fn(384, 40, |x, y| {
        image::Rgb([(x % 200) as u8, (y * 5) as u8, 60])
    });
    img.save(case.path("cyl.png")).unwrap();
    let (i, o, w) = (case.s("cyl.png"), case.s("depth.exr"), case.s("w.safetensors"));
    // A narrower band (h_max 0.5) than the network's (π/4): every row is inside.
    let args =
        ["depth", &i, "-o", &o, "--weights", &w, "--projection", "cylinder", "--h-max", "0.5"];
    let (ok, err) = case.run(&args);
    assert!(ok, "{err}");
    let depth = read_depth(&case.path("depth.exr"), MemoryBudget::default()).unwrap();
    assert_eq!((depth.width, depth.height), (384, 40));
    assert!(depth.data.iter().all(|d| d.is_finite() && *d > 0.0));
    // A taller band (h_max 1.5): the top and bottom rows lie outside the network's and are NaN.
    std::fs::remove_file(case.path("depth.exr")).unwrap();
    let args =
        ["depth", &i, "-o", &o, "--weights", &w, "--projection", "cylinder", "--h-max", "1.5"];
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
    case.expect_depth_error(
        Some("long.safetensors"),
        &[],
        &["long.safetensors", "corrupt", "16 bytes after"],
    );
    let mut garbled = bytes.clone();
    garbled[8..40].fill(b'#');
    std::fs::write(case.path("bad.safetensors"), &garbled).unwrap();
    case.expect_depth_error(Some("bad.safetensors"), &[], &["bad.safetensors", "corrupt"]);
    case.expect_depth_error(
        Some("absent.safetensors"),
        &[],
        &["absent.safetensors", "cannot read"],
    );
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
    case.expect_depth_error(
        Some("bare.safetensors"),
        &[],
        &["wrong architecture", "no cylstereo metadata"],
    );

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
    case.expect_depth_error(
        Some("w.safetensors"),
        &["--net-size", "300x64"],
        &["--net-size", "128"],
    );
    let (ok, err) = case.run(&[
        "depth",
        &case.s("pano.png"),
        "-o",
        &case.s("depth.png"),
        "--weights",
        &case.s("w.safetensors"),
    ]);
    assert!(!ok && err.contains(".exr"), "{err}");
    #[cfg(not(feature = "gpu"))]
    case.expect_depth_error(Some("w.safetensors"), &["--device", "gpu"], &["--features gpu"]);
    let (ok, err) =
        case.run(&["init-weights", "-o", &case.s("x.safetensors"), "--size", "500x128"]);
    assert!(!ok && err.contains("128"), "{err}");
    assert!(!case.path("x.safetensors").exists());
}

/// The bundled model on the analytic sample, a scene unlike its training towns (shapes on a
/// finite 16 m floor, sky below the horizon beyond it). On the floor, the part of the scene the
/// towns taught it (a street seen from 1.6 m), it must recover the geometry: of random pairs of
/// floor pixels whose exact depths differ by more than 25 %, over 90 % are ordered right
/// (chance, or a constant depth, gets half; this model 99.8 %). The floating shapes in front of the sky it does not separate
/// (README: the default model), so they are not scored.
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
    let gt = read_depth(
        &common::sample("objects_depth.exr"),
        MemoryBudget::default(),
    )
    .unwrap();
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
    assert!(
        floor.len() > 10_000,
        "{} floor pixels in the band",
        floor.len()
    );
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
    eprintln!(
        "{} floor pixels; {ordered:.3} of {pairs} pairs ordered right",
        floor.len()
    );
    assert!(ordered > 0.9, "floor pairs ordered right: {ordered:.3}");
}
