//! `cylstereo info FILE`: what the tool makes of an input.

use super::InputArgs;
use anyhow::Result;
use clap::Args;
use cylstereo::depth::read_weights_info;
use cylstereo::pano::{read_depth, read_panorama};
use std::path::{Path, PathBuf};

/// Arguments of `info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// A panorama (JPEG/PNG/EXR/HDR), a depth map (single-channel EXR, 16-bit PNG) or depth
    /// network weights (.safetensors).
    pub file: PathBuf,
    /// Input interpretation.
    #[command(flatten)]
    pub input: InputArgs,
}

/// Prints the file's size, projection, dynamic range and, for depth maps, value statistics; for
/// weights, the network's shape and its training record.
pub fn run(args: InfoArgs) -> Result<()> {
    let path = &args.file;
    if !path.exists() {
        anyhow::bail!("{}: no such file", path.display());
    }
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("safetensors")) {
        return weights_info(path);
    }
    // A single-channel EXR or a 16-bit gray PNG is a depth map; anything else a panorama.
    if let Ok(depth) = read_depth(path, args.input.budget()) {
        let valid: Vec<f32> = depth.data.iter().copied().filter(|v| v.is_finite()).collect();
        println!("{}: depth map {}x{}", path.display(), depth.width, depth.height);
        println!("  valid pixels: {} of {}", valid.len(), depth.data.len());
        if let Some(med) = depth.median() {
            let lo = valid.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = valid.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            println!("  depth min {lo:.4}  median {med:.4}  max {hi:.4} (scene units)");
        }
        return Ok(());
    }
    let pano = read_panorama(path, &args.input.read_options())?;
    let (w, h) = pano.size();
    println!("{}: panorama {w}x{h}", path.display());
    println!("  projection: {}", pano.camera.kind());
    println!(
        "  dynamic range: {}",
        if pano.linear.is_some() { "HDR (scene-linear kept, Reinhard tone-mapped for display)" } else { "LDR (sRGB)" }
    );
    Ok(())
}

/// `info` of a weights file: its metadata, read from the header alone.
fn weights_info(path: &Path) -> Result<()> {
    let info = read_weights_info(path)?;
    let (w, h) = info.input_size;
    let params = burn::module::Module::num_params(&info.config.init(&burn::tensor::Device::flex()));
    println!("{}: depth network weights, written by cylstereo {}", path.display(), info.version);
    println!(
        "  width {} ({params} parameters), {} padding",
        info.config.width,
        if info.config.wrap { "wrap" } else { "zero" }
    );
    println!("  cylinder {w}x{h}, h_max {} (±{:.1}°)", info.h_max, info.h_max.atan().to_degrees());
    println!("  training: {}", info.training_data);
    Ok(())
}
