//! `cylstereo prepare-video`: a panoramic video (file or folder of equirectangular frames) as a
//! training dataset for `cylstereo train`.

use super::{OutputArgs, parse_size, with_progress};
use anyhow::{Result, bail};
use clap::Args;
use cylstereo::train::video::{DEFAULT_MIN_DIFF, VideoConfig, prepare_video};
use std::path::PathBuf;

/// Arguments of `prepare-video`.
#[derive(Debug, Args)]
pub struct PrepareVideoArgs {
    /// A folder of equirectangular frames (sorted by name) or a video file (decoded with ffmpeg).
    pub input: PathBuf,
    /// Output dataset folder.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Cylinder size WxH of the written frames (width a multiple of 128 for training).
    #[arg(long, value_parser = parse_size, default_value = "512x128")]
    pub size: (u32, u32),
    /// tan of the cylinder's half vertical FOV; default: square pixels at the equator, π·H/W.
    #[arg(long)]
    pub h_max: Option<f64>,
    /// Frames per second to decode from a video file.
    #[arg(long, default_value_t = 5.0)]
    pub fps: f64,
    /// Skip frames whose mean absolute sRGB difference from the last kept frame is below this.
    #[arg(long, default_value_t = DEFAULT_MIN_DIFF)]
    pub min_diff: f64,
    /// Use truncated or corrupt frames anyway (their missing part decodes grey), with a warning.
    #[arg(long)]
    pub allow_truncated: bool,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `prepare-video`.
pub fn run(args: PrepareVideoArgs) -> Result<()> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        bail!("--fps must be positive, got {}", args.fps);
    }
    let (w, h) = args.size;
    let h_max = args.h_max.unwrap_or(std::f64::consts::PI * f64::from(h) / f64::from(w));
    let cfg = VideoConfig {
        size: args.size,
        h_max,
        fps: args.fps,
        min_diff: args.min_diff,
        force: args.out.force,
        allow_truncated: args.allow_truncated,
    };
    let summary = with_progress("frames", |progress| prepare_video(&args.input, &args.output, &cfg, progress))?;
    println!(
        "{}: {} of {} frames kept (static ones skipped), {} training samples",
        args.output.display(),
        summary.kept,
        summary.frames,
        summary.samples
    );
    Ok(())
}
