//! End-to-end benchmark of the main job, `cylstereo stereo PHOTO -o DIR` (depth network → mesh →
//! ODS pair → every output), on a 2048×1024 photo (`assets/samples/objects.png`) and on that
//! photo upscaled to 4096×2048 and 7680×3840 (bilinear, written to a temporary folder). Each
//! case runs the `cylstereo` binary built with this bench in a fresh process under
//! `/usr/bin/time`, so its peak resident memory (maximum RSS) is its own. Prints the wall time
//! per stage and the peak memory beside the targets (≤ 1.5 s; ≤ 4 s and 2 GB; ≤ 12 s
//! and 4 GB).
//!
//! Each case's ODS stage is compared with Blender Cycles' equirectangular stereo camera (spherical
//! stereo, the same IPD and pole merge, 1 sample, unlit colours) rendering the case's own
//! `mesh.glb` at the same eye size (`benches/blender_ods.py`; Debian's `blender` and
//! `python3-numpy`), when `blender` is installed: the ratio of Cycles' render call to our
//! `render` stage.
//!
//! With `CYLSTEREO_BASELINE_BIN` set to a binary built from the code before a change, the same
//! cases run through it in the same run, printed beside the current figures.
//!
//! Then the 2048×1024 photo once more with `--max-triangles 4194304` (its per-pixel mesh instead
//! of the default 1024×512 grid textured by the photo); then, `RUNS` alternating runs each with
//! medians: the default's adaptive mesh against `--uniform-mesh` ([`cylstereo::mesh::Simplify`]),
//! and the far layer's cost ([`cylstereo::mesh::layer`]) with the network's depth and with the
//! sample's exact depth (sharp edges everywhere) against `--no-layers`, beside the issue's
//! targets (≤ +25 % time, ≤ +30 % memory).
//!
//! Uses the bundled model, or untrained weights of the default architecture (width 0.25,
//! 512×128) when none is bundled: the time does not depend on the weights' values.
//! Run: `cargo bench --bench e2e`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Stages of `report.json`'s `timings_s`, in pipeline order.
const STAGES: [&str; 6] = ["read", "depth", "mesh", "render", "composite", "write"];

/// Photo sizes and the targets: seconds and bytes (`None`: no memory target).
const CASES: [((u32, u32), f64, Option<f64>); 3] =
    [((2048, 1024), 1.5, None), ((4096, 2048), 4.0, Some(2e9)), ((7680, 3840), 12.0, Some(4e9))];

/// Runs of each side of a comparison (medians of this many).
const RUNS: usize = 5;

/// The median of `v` (the mean of the middle two for an even count).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n.is_multiple_of(2) { 0.5 * (v[n / 2 - 1] + v[n / 2]) } else { v[n / 2] }
}

fn s(p: &Path) -> String {
    p.to_str().expect("UTF-8 path").to_owned()
}

/// One measured run: wall seconds, peak bytes, the report (or the error).
struct Run {
    wall: f64,
    peak: f64,
    report: Result<serde_json::Value, String>,
}

/// `bin` on `args` under `/usr/bin/time` (maximum resident set in KiB on stderr's last line).
fn run(bin: &Path, args: &[String], out: &Path) -> anyhow::Result<Run> {
    let t = Instant::now();
    let o = Command::new("/usr/bin/time").arg("-f").arg("E2E_MAXRSS %M").arg(bin).args(args).output()?;
    let wall = t.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let kb: f64 = stderr.lines().find_map(|l| l.strip_prefix("E2E_MAXRSS ")).unwrap_or("0").trim().parse()?;
    let report = if o.status.success() {
        read_report(out)
    } else {
        Err(stderr.lines().find(|l| l.starts_with("error")).unwrap_or("failed").to_owned())
    };
    Ok(Run { wall, peak: kb * 1024.0, report })
}

fn read_report(out: &Path) -> Result<serde_json::Value, String> {
    std::fs::read(out.join("report.json"))
        .map_err(|e| e.to_string())
        .and_then(|b| serde_json::from_slice(&b).map_err(|e| e.to_string()))
}

fn stage_line(run: &Run) -> String {
    match &run.report {
        Ok(r) => STAGES
            .iter()
            .map(|k| format!("{k} {:.2}", r["timings_s"][k].as_f64().unwrap_or(0.0)))
            .collect::<Vec<_>>()
            .join(", "),
        Err(e) => format!("FAILED: {e}"),
    }
}

/// Blender Cycles' ODS render of `mesh` at `eye` per eye (`benches/blender_ods.py`, the
/// default IPD): `(import s, render s)`, or `None` without `blender` on PATH.
fn blender(root: &Path, mesh: &Path, eye: (u64, u64), out: &Path) -> anyhow::Result<Option<(f64, f64)>> {
    if Command::new("blender").arg("--version").output().is_err() {
        return Ok(None);
    }
    let o = Command::new("blender")
        .args(["-b", "--factory-startup", "-noaudio", "-P"])
        .arg(root.join("benches/blender_ods.py"))
        .arg("--")
        .arg(mesh)
        .args([eye.0.to_string(), eye.1.to_string(), "0.064".into()])
        .arg(out)
        .output()?;
    let stdout = String::from_utf8_lossy(&o.stdout);
    let value = |key: &str| -> Option<f64> {
        stdout.lines().find_map(|l| l.strip_prefix(key)).and_then(|v| v.trim().parse().ok())
    };
    match (value("CYCLES_IMPORT_S "), value("CYCLES_RENDER_S ")) {
        (Some(import), Some(render)) => Ok(Some((import, render))),
        _ => anyhow::bail!(
            "no timings in Blender's output (status {}): {}",
            o.status,
            stdout.lines().last().unwrap_or("")
        ),
    }
}

/// The photo of `size`: the 2048×1024 sample itself, or it upscaled into `dir`.
fn photo(root: &Path, dir: &Path, (w, h): (u32, u32)) -> anyhow::Result<PathBuf> {
    let sample = root.join("assets/samples/objects.png");
    if (w, h) == (2048, 1024) {
        return Ok(sample);
    }
    let img = image::open(&sample)?.to_rgb8();
    let path = dir.join(format!("objects_{w}x{h}.png"));
    image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle).save(&path)?;
    Ok(path)
}

fn main() -> anyhow::Result<()> {
    let current = Path::new(env!("CARGO_BIN_EXE_cylstereo"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir_in(std::env::temp_dir())?;
    let mut common: Vec<String> = Vec::new();
    if cylstereo::depth::BUNDLED.is_none() {
        let w = dir.path().join("untrained.safetensors");
        let init = Command::new(current)
            .args(["init-weights", "-o", &s(&w), "--width", "0.25", "--size", "512x128"])
            .status()?;
        anyhow::ensure!(init.success(), "init-weights failed");
        common.extend(["--weights".into(), s(&w)]);
        println!("no bundled model: untrained weights of the same architecture");
    }
    let baseline = std::env::var_os("CYLSTEREO_BASELINE_BIN").map(PathBuf::from);
    for (size, target_s, target_bytes) in CASES {
        let photo = photo(root, dir.path(), size)?;
        let case = |name: &str| {
            let out = dir.path().join(format!("{name}_{}", size.0));
            let mut args = vec!["stereo".to_owned(), s(&photo), "-o".into(), s(&out), "--force".into()];
            args.extend(common.iter().cloned());
            (args, out)
        };
        println!("{}x{} photo:", size.0, size.1);
        if let Some(bin) = &baseline {
            let (args, out) = case("baseline");
            let run = run(bin, &args, &out)?;
            println!("  before: {:6.2} s wall, {:5.0} MB peak ({})", run.wall, run.peak / 1e6, stage_line(&run));
        }
        let (args, out) = case("current");
        let run = run(current, &args, &out)?;
        let memory = target_bytes.map_or(String::new(), |b| format!(" / {:.0} MB", b / 1e6));
        println!(
            "  now:    {:6.2} s wall, {:5.0} MB peak ({}); target {target_s} s{memory}",
            run.wall,
            run.peak / 1e6,
            stage_line(&run)
        );
        if let Ok(r) = &run.report {
            println!(
                "          adapter {}, {} triangles ({} in the far layer), eyes {}",
                r["adapter"], r["triangles"], r["far_layer_triangles"], r["eye_size"]
            );
            let ours = r["timings_s"]["render"].as_f64().unwrap_or(f64::NAN);
            let eye = (r["eye_size"][0].as_u64().unwrap_or(0), r["eye_size"][1].as_u64().unwrap_or(0));
            match blender(root, &out.join("mesh.glb"), eye, &out) {
                Ok(Some((import, render))) => println!(
                    "          Blender Cycles ODS of mesh.glb, 1 sample, both eyes: {render:.2} s (import {import:.2} s \
                     not counted); our render stage {ours:.2} s: Cycles / ours = {:.2}",
                    render / ours
                ),
                Ok(None) => {
                    println!("          Blender Cycles: `blender` not on PATH (apt-get install blender python3-numpy)")
                }
                Err(e) => println!("          Blender Cycles failed: {e}"),
            }
        }
    }

    let photo = photo(root, dir.path(), (2048, 1024))?;
    // The mesh budget trades geometry for speed: the 2048×1024 photo with its per-pixel mesh (2²²
    // triangles, the budget before 2²⁰), beside the default's 1024×512 grid textured by the photo.
    let out = dir.path().join("budget");
    let mut args = vec!["stereo".to_owned(), s(&photo), "-o".into(), s(&out), "--force".into()];
    args.extend(common.iter().cloned());
    args.extend(["--max-triangles".into(), (1u64 << 22).to_string()]);
    let run = run(current, &args, &out)?;
    let triangles = run.report.as_ref().map_or(String::new(), |r| format!(", {} triangles", r["triangles"]));
    println!(
        "2048x1024 photo with --max-triangles 4194304 (per-pixel mesh): {:6.2} s wall, {:5.0} MB peak ({}{triangles})",
        run.wall,
        run.peak / 1e6,
        stage_line(&run)
    );
    let out = dir.path().join("compare");
    let mut args = vec!["stereo".to_owned(), s(&photo), "-o".into(), s(&out), "--force".into()];
    args.extend(common.iter().cloned());
    // The adaptive mesh (the default) against two triangles per grid cell.
    flag_cost(current, "2048x1024 photo, the mesh", &args, "--uniform-mesh", &out, None)?;
    // The far layer: the network's depth, then the analytic sample's exact depth (sharp edges
    // around every object, the far layer's worst case among the samples).
    let layers = Some((25.0, 30.0));
    flag_cost(current, "2048x1024 photo, the far layer, the network's depth", &args, "--no-layers", &out, layers)?;
    let exact = root.join("assets/samples/objects_depth.exr");
    args.extend(["--depth".into(), s(&exact), "--allow-missing".into()]);
    flag_cost(
        current,
        "2048x1024 photo, the far layer, exact depth (objects_depth.exr)",
        &args,
        "--no-layers",
        &out,
        layers,
    )
}

/// What `flag` changes: `args` with and without it, alternating, `RUNS` times each; the medians
/// of wall time and peak memory, and of the `render` stage, beside `targets` (time and memory,
/// percent) when given.
fn flag_cost(
    bin: &Path,
    what: &str,
    args: &[String],
    flag: &str,
    out: &Path,
    targets: Option<(f64, f64)>,
) -> anyhow::Result<()> {
    let mut with = args.to_vec();
    with.push(flag.into());
    let (mut base, mut flagged) = (Vec::new(), Vec::new());
    println!("{what}, {RUNS} alternating runs each, without and with {flag}:");
    for _ in 0..RUNS {
        for (a, acc) in [(args, &mut base), (&with[..], &mut flagged)] {
            let run = run(bin, a, out)?;
            let triangles = run.report.as_ref().map_or(String::new(), |r| {
                format!(", {} triangles, {} in the far layer", r["triangles"], r["far_layer_triangles"])
            });
            println!(
                "  {:<16} {:6.2} s wall, {:5.0} MB peak ({}{triangles})",
                if a.len() == args.len() { "default" } else { flag },
                run.wall,
                run.peak / 1e6,
                stage_line(&run)
            );
            let render = run.report.as_ref().ok().and_then(|r| r["timings_s"]["render"].as_f64()).unwrap_or(f64::NAN);
            acc.push((run.wall, run.peak, render));
        }
    }
    let medians = |v: &[(f64, f64, f64)]| {
        (
            median(v.iter().map(|r| r.0).collect()),
            median(v.iter().map(|r| r.1).collect()),
            median(v.iter().map(|r| r.2).collect()),
        )
    };
    let ((t0, m0, r0), (t1, m1, r1)) = (medians(&base), medians(&flagged));
    let vs = |a: f64, b: f64| 100.0 * (a / b - 1.0);
    println!(
        "  medians: default {t0:.2} s (render {r0:.2} s), {:.0} MB; {flag} {t1:.2} s (render {r1:.2} s), {:.0} MB; \
         the default's time {:+.1} %, memory {:+.1} % against {flag}",
        m0 / 1e6,
        m1 / 1e6,
        vs(t0, t1),
        vs(m0, m1)
    );
    if let Some((time, memory)) = targets {
        println!("  targets: time ≤ +{time} %, memory ≤ +{memory} %");
    }
    Ok(())
}
