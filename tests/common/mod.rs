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
    let out = Command::new("node").arg(root().join("scripts/threejs-project.mjs")).arg(glb).output().expect("node runs");
    assert!(out.status.success(), "three.js failed: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ndc = v["ndc"].as_array().unwrap().iter().map(|p| [0, 1, 2].map(|k| p[k].as_f64().unwrap())).collect();
    let indices = v["indices"].as_array().unwrap().iter().map(|i| i.as_u64().unwrap() as u32).collect();
    (ndc, indices)
}
