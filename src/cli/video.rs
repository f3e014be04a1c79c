//! `cylstereo video`: a 360° video → a stereo 360° MP4 (over-under, left eye on top, Spherical
//! Video V2 metadata, the source's audio), frame by frame with one network and one renderer
//! ([`cylstereo::video`]).

use super::scene::{CutArgs, DepthNetArgs, EyeArgs, ScaleArgs};
use super::{OutputArgs, parse_size};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use cylstereo::StereoOptions;
use cylstereo::export::video::{Codec, Preset};
use cylstereo::mesh::{DEFAULT_MAX_TRIANGLES, Simplify};
use cylstereo::pano::ffmpeg::Span;
use cylstereo::video::{TemporalOptions, VideoOptions, convert_video};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// `--codec` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CodecArg {
    /// H.264: plays everywhere; eyes up to 4096 wide on most headsets.
    H264,
    /// H.265 (HEVC): smaller files, eyes up to 8192 wide.
    H265,
}

/// `--preset`: one of x264's preset names.
fn parse_preset(name: &str) -> Result<Preset, String> {
    Preset::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
        format!("unknown preset {name:?}; one of {}", names.join(", "))
    })
}

/// Arguments of `video`.
#[derive(Debug, Args)]
pub struct VideoArgs {
    /// The 360° video (equirectangular, any format ffmpeg reads).
    #[arg(value_name = "VIDEO")]
    pub input: PathBuf,
    /// The stereo video to write (MP4).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Size of each eye, WxH (default: the video's width, at most 4096, 2:1). The output frame
    /// is W×2H.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Start, seconds into the video.
    #[arg(long)]
    pub start: Option<f64>,
    /// How many seconds to convert (default: to the end).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Output codec.
    #[arg(long, value_enum, default_value_t = CodecArg::H264)]
    pub codec: CodecArg,
    /// Constant rate factor, 0-51 (default: 18 for H.264, 22 for H.265; lower is better).
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=51))]
    pub crf: Option<u8>,
    /// Encoder preset, ultrafast … veryslow (x264's names): slower gives a smaller file at the
    /// same --crf.
    #[arg(long, default_value = "faster", value_parser = parse_preset)]
    pub preset: Preset,
    /// Most triangles of a frame's mesh: a frame whose per-pixel mesh would have more is meshed on
    /// a coarser grid, coloured by the full frame as a texture (default 2^20: a 1024x512 grid).
    #[arg(long, default_value_t = DEFAULT_MAX_TRIANGLES)]
    pub max_triangles: u64,
    /// Two triangles per cell of that grid, instead of large triangles where the surface is flat.
    #[arg(long)]
    pub uniform_mesh: bool,
    /// Each frame's own depth and scale: no smoothing over time.
    #[arg(long)]
    pub no_temporal: bool,
    /// The eyes.
    #[command(flatten)]
    pub eyes: EyeArgs,
    /// Mesh cutting.
    #[command(flatten)]
    pub cut: CutArgs,
    /// Metric scale.
    #[command(flatten)]
    pub scale: ScaleArgs,
    /// Depth network.
    #[command(flatten)]
    pub net: DepthNetArgs,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `video`.
pub fn run(args: VideoArgs) -> Result<()> {
    let seconds = |name: &str, v: Option<f64>, zero_ok: bool| -> Result<Option<f64>> {
        match v {
            Some(s) if !s.is_finite() || s < 0.0 || (s == 0.0 && !zero_ok) => {
                bail!("{name} must be a positive number of seconds (got {s})")
            }
            other => Ok(other),
        }
    };
    let span =
        Span { start: seconds("--start", args.start, true)?, duration: seconds("--duration", args.duration, false)? };
    if args.max_triangles == 0 {
        bail!("--max-triangles must be at least 1");
    }
    if !args.input.is_file() {
        bail!("{}: no such video file", args.input.display());
    }
    cylstereo::io::check_output(&args.output, args.out.force)?;
    let opts = VideoOptions {
        stereo: StereoOptions {
            ipd: args.eyes.ipd,
            merge_deg: args.eyes.merge_deg(),
            size: args.size,
            scale: args.scale.options()?,
            cut: args.cut.options()?,
            net_size: args.net.net_size,
            mirror: !args.net.no_mirror,
            band_only: args.net.band_only,
            max_triangles: args.max_triangles,
            simplify: if args.uniform_mesh { None } else { Some(Simplify::default()) },
            ..StereoOptions::default()
        },
        temporal: if args.no_temporal { TemporalOptions::off() } else { TemporalOptions::default() },
        span,
        codec: match args.codec {
            CodecArg::H264 => Codec::H264,
            CodecArg::H265 => Codec::H265,
        },
        crf: args.crf,
        preset: args.preset,
        force: args.out.force,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)).context("cannot install the Ctrl-C handler")?;
    let converter = args.net.converter()?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{msg:>8} [{bar:40}] {pos}/{len} frames ({per_sec}, {elapsed}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message("video");
    let summary = convert_video(
        &converter,
        &args.input,
        &args.output,
        &opts,
        &mut |done, expected| {
            if let Some(n) = expected {
                bar.set_length(n.max(done));
            }
            bar.set_position(done);
        },
        &stop,
    );
    bar.finish_and_clear();
    let summary = summary?;
    println!(
        "wrote {} ({} frames, each eye {}x{}, over-under, left eye on top) in {:.1} s ({:.2} frames/s)",
        args.output.display(),
        summary.frames,
        summary.eye.0,
        summary.eye.1,
        summary.seconds,
        summary.frames as f64 / summary.seconds
    );
    Ok(())
}
