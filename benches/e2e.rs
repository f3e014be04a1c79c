//! End-to-end benchmark of the main job: a 2048×1024 equirectangular photo →
//! `cylstereo stereo PHOTO -o DIR` (depth network → mesh → ODS pair → every output), run in
//! this process so its peak memory (VmHWM) can be read. Prints the wall time per stage, the
//! peak resident memory, and their ratios to the targets (10 s, 2 GB on the 2-core machine
//! with lavapipe) and to a reference measured in the same run: decoding the photo and encoding
//! the over-under PNG (the work no pipeline can avoid).
//!
//! Uses the bundled model, or untrained weights of the default architecture (width 0.25,
//! 512×128) when none is bundled: the time does not depend on the weights' values.
//! Run: `cargo bench --bench e2e`.

use std::time::Instant;

/// Peak resident set of this process in bytes (Linux `VmHWM`).
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn main() -> anyhow::Result<()> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let photo = root.join("assets/samples/objects.png");
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("out");
    let s = |p: &std::path::Path| p.to_str().expect("UTF-8 path").to_owned();
    let mut args = vec!["cylstereo".to_owned(), "stereo".into(), s(&photo), "-o".into(), s(&out)];
    if cylstereo::depth::BUNDLED.is_none() {
        let w = dir.path().join("untrained.safetensors");
        cylstereo::cli::run_args(["cylstereo", "init-weights", "-o", &s(&w), "--width", "0.25", "--size", "512x128"])?;
        args.extend(["--weights".into(), s(&w)]);
        println!("no bundled model: untrained weights of the same architecture");
    }

    // Reference: decode the photo, encode a 2048×2048 PNG.
    let t = Instant::now();
    let img = image::open(&photo)?.to_rgb8();
    let stacked = image::RgbImage::from_fn(img.width(), 2 * img.height(), |x, y| *img.get_pixel(x, y % img.height()));
    stacked.save(dir.path().join("reference.png"))?;
    let reference = t.elapsed().as_secs_f64();

    let t = Instant::now();
    cylstereo::cli::run_args(&args)?;
    let total = t.elapsed().as_secs_f64();
    let peak = peak_rss().unwrap_or(0) as f64;
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("report.json"))?)?;
    println!("adapter: {}", report["adapter"]);
    for stage in ["read", "depth", "mesh", "render", "composite", "write"] {
        println!("  {stage:<10} {:.3} s", report["timings_s"][stage].as_f64().unwrap_or(0.0));
    }
    println!(
        "main job: {total:.2} s wall ({:.2}× the 10 s target; {:.1}× the decode+encode reference of {reference:.2} s)",
        total / 10.0,
        total / reference
    );
    println!("peak memory: {:.0} MB ({:.2}× the 2 GB target)", peak / 1e6, peak / 2e9);
    Ok(())
}
