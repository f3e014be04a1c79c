//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test: `$CYLSTEREO_BIN` when set (a copy keeps a run consistent while
/// another checkout sharing the target folder rebuilds it), else Cargo's.
pub fn bin() -> PathBuf {
    std::env::var_os("CYLSTEREO_BIN").map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_cylstereo")), PathBuf::from)
}

/// Runs the binary with `args`.
pub fn run(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().expect("binary runs")
}

/// Runs the binary with `args` and fails the test, showing its stderr, unless it succeeds.
pub fn run_ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(out.status.success(), "{args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A bundled CC0 sample panorama.
pub fn sample(name: &str) -> PathBuf {
    root().join("assets/samples").join(name)
}

/// Runs the Khronos glTF-Validator on `file`; returns (errors, warnings, full report JSON).
/// Panics with install instructions when the validator is missing: these tests must not pass
/// without validating.
pub fn validate_gltf(file: &Path) -> (u64, u64, String) {
    let script = root().join("scripts/validate-gltf.mjs");
    assert!(
        root().join("scripts/node_modules/gltf-validator").is_dir(),
        "gltf-validator is not installed: run `npm ci --prefix scripts` (done by .ci/run)"
    );
    let out = Command::new("node").arg(&script).arg(file).output().expect("node runs");
    assert!(out.status.success(), "validator failed: {}", String::from_utf8_lossy(&out.stderr));
    let report = String::from_utf8(out.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(&report).unwrap();
    (v["numErrors"].as_u64().unwrap(), v["numWarnings"].as_u64().unwrap(), report)
}

/// PSNR in dB between two equally long sample slices with peak `peak`, over `mask` (all if None).
pub fn psnr(a: &[f32], b: &[f32], peak: f32, mask: Option<&[bool]>) -> f64 {
    let (mut se, mut n) = (0.0f64, 0usize);
    for i in 0..a.len() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        let d = f64::from(a[i] - b[i]);
        se += d * d;
        n += 1;
    }
    let mse = se / n.max(1) as f64;
    10.0 * (f64::from(peak * peak) / mse.max(1e-20)).log10()
}

/// Projects `glb`'s first mesh with three.js (`scripts/threejs-project.mjs`): the NDC of every
/// vertex as seen by a default three.js camera at the file's camera node, and the indices.
/// Panics when three.js is missing, like [`validate_gltf`].
pub fn threejs_project(glb: &Path) -> (Vec<[f64; 3]>, Vec<u32>) {
    assert!(
        root().join("scripts/node_modules/three").is_dir(),
        "three.js is not installed: run `npm ci --prefix scripts` (done by .ci/run)"
    );
    let out =
        Command::new("node").arg(root().join("scripts/threejs-project.mjs")).arg(glb).output().expect("node runs");
    assert!(out.status.success(), "three.js failed: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ndc = v["ndc"].as_array().unwrap().iter().map(|p| [0, 1, 2].map(|k| p[k].as_f64().unwrap())).collect();
    let indices = v["indices"].as_array().unwrap().iter().map(|i| i.as_u64().unwrap() as u32).collect();
    (ndc, indices)
}

/// A far grey wall (a cylinder of radius 20 m around the viewer, camera frame) and a red 20 cm
/// square 0.5 m straight ahead: the near marker of the stereo tests.
pub fn marker_mesh() -> cylstereo::mesh::Mesh {
    let (w, h) = (64u32, 16u32);
    let cyl = cylstereo::camera::Cylinder::new(w, h, 1.0).unwrap();
    let mut m = cylstereo::mesh::Mesh { colors: Some(Vec::new()), ..Default::default() };
    for y in 0..h {
        for x in 0..w {
            let p = cyl.unproject(f64::from(x), f64::from(y), 20.0);
            m.positions.push([p.x as f32, p.y as f32, p.z as f32]);
            m.colors.as_mut().unwrap().push([0.2; 3]);
        }
    }
    for y in 0..h - 1 {
        for x in 0..w {
            let (a, b) = (y * w + x, y * w + (x + 1) % w);
            m.indices.extend([a, a + w, b, b, a + w, b + w]);
        }
    }
    let base = m.positions.len() as u32;
    m.positions.extend([[-0.1, -0.1, 0.5], [0.1, -0.1, 0.5], [-0.1, 0.1, 0.5], [0.1, 0.1, 0.5]]);
    m.colors.as_mut().unwrap().extend([[1.0, 0.0, 0.0]; 4]);
    m.indices.extend([base, base + 2, base + 1, base + 1, base + 2, base + 3]);
    m
}

/// Mean column of the red pixels (the marker of [`marker_mesh`]) of `img`; panics if none.
pub fn red_centroid(img: &image::RgbImage) -> f64 {
    let xs: Vec<f64> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] > 200 && p.0[1] < 60 && p.0[2] < 60)
        .map(|(x, _, _)| f64::from(x))
        .collect();
    assert!(!xs.is_empty(), "marker not visible");
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// The tensors of a safetensors buffer by name: `(shape, bytes)`. The byte layout of a file
/// depends on map iteration order, so weights are compared tensor by tensor.
pub fn safetensors_tensors(bytes: &[u8]) -> std::collections::BTreeMap<String, (serde_json::Value, Vec<u8>)> {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Map<String, serde_json::Value> = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let data = &bytes[8 + n..];
    header
        .into_iter()
        .filter(|(k, _)| k != "__metadata__")
        .map(|(k, v)| {
            let o = v["data_offsets"].as_array().unwrap();
            let (a, b) = (o[0].as_u64().unwrap() as usize, o[1].as_u64().unwrap() as usize);
            (k, (v["shape"].clone(), data[a..b].to_vec()))
        })
        .collect()
}

/// The bundled model's band `h_max`, or `None` in a build without one.
pub fn bundled_h_max() -> Option<f64> {
    let model = cylstereo::depth::BUNDLED?;
    let device = burn::tensor::Device::flex();
    let (_, info) = cylstereo::depth::load_weights_bytes(Path::new(model.name), model.bytes.to_vec(), &device).unwrap();
    Some(info.h_max)
}

/// The toy training set of the train and crash-safety tests: 128×32 (the depth net needs widths
/// divisible by 128), three drives of 8 frames moving 0.25 per frame through the toy room (two
/// for training, one for validation).
pub fn toy_train_data(dir: &Path) {
    let cfg = cylstereo::train::toy::ToyDataset { size: (128, 32), h_max: 1.0, drives: 3, frames: 8, step: 0.25 };
    cylstereo::train::toy::write_toy_dataset(dir, &cfg).unwrap();
}

/// `cylstereo train` on `data` into `run` with the tests' small network (width 0.25, 128×32,
/// seed 3), then `extra`.
pub fn train_args(data: &Path, run: &Path, extra: &[&str]) -> Vec<String> {
    let base = ["train", "--data", data.to_str().unwrap(), "-o", run.to_str().unwrap()];
    let net = ["--width", "0.25", "--size", "128x32", "--seed", "3"];
    base.iter().chain(&net).chain(extra).map(|s| (*s).to_owned()).collect()
}

/// Weights of a run's checkpoint by tensor: its step and both networks' tensors.
pub fn checkpoint_tensors(run: &Path) -> (u64, std::collections::BTreeMap<String, (serde_json::Value, Vec<u8>)>) {
    use cylstereo::train::checkpoint::{load_checkpoint, models_to_bytes};
    let (state, models, _) =
        load_checkpoint(run, &burn::tensor::Device::flex(), burn::optim::AdamConfig::new().init()).unwrap();
    (state.step, safetensors_tensors(&models_to_bytes(&models).unwrap()))
}

/// Fails the test unless `tool` is on the PATH, naming the Debian package `.ci/run` installs:
/// the tests that use it must not pass without it.
pub fn require_tool(tool: &str, package: &str) -> PathBuf {
    let found = std::env::var_os("PATH")
        .into_iter()
        .flat_map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .map(|d| d.join(tool))
        .find(|p| p.is_file());
    found.unwrap_or_else(|| panic!("{tool} is not installed: apt-get install {package} (done by .ci/run)"))
}

/// exiftool's tags (`-j -G1`: `GROUP:Tag` keys) of each file, in order.
pub fn exiftool_json(files: &[&Path]) -> Vec<serde_json::Value> {
    require_tool("exiftool", "libimage-exiftool-perl");
    let out = Command::new("exiftool").args(["-j", "-G1"]).args(files).output().expect("exiftool runs");
    assert!(out.status.success(), "exiftool failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice::<Vec<serde_json::Value>>(&out.stdout).expect("exiftool JSON")
}
