//! `cylstereo info FILE`: what the tool makes of an input.

use super::InputArgs;
use anyhow::Result;
use clap::Args;
use cylstereo::pano::{read_depth, read_panorama};
use std::path::PathBuf;

/// Arguments of `info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// A panorama (JPEG/PNG/EXR/HDR) or a depth map (single-channel EXR, 16-bit PNG).
    pub file: PathBuf,
    /// Input interpretation.
    #[command(flatten)]
    pub input: InputArgs,
}

/// Prints the file's size, projection, dynamic range and, for depth maps, value statistics.
pub fn run(args: InfoArgs) -> Result<()> {
    let path = &args.file;
    if !path.exists() {
        anyhow::bail!("{}: no such file", path.display());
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
