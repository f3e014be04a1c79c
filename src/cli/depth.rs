//! `cylstereo depth`: relative depth of a panorama with the cylindrical DispNet.

use super::scene::DepthNetArgs;
use super::{InputArgs, OutputArgs, progress_bar};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use cylstereo::depth::{
    DeviceChoice, InferOptions, InferenceNet, OutputCamera, WeightsSource, estimate_depth, fill_beyond_band,
};
use cylstereo::io::check_output;
use cylstereo::pano::{read_panorama, write_depth_exr, write_depth_preview};
use std::path::PathBuf;

/// `--device` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum DeviceArg {
    /// The CPU: cylstereo's inference engine for `depth`/`stereo`, burn's flex backend for
    /// training.
    #[default]
    Cpu,
    /// burn's wgpu backend (needs a build with `--features gpu`).
    Gpu,
}

impl DeviceArg {
    /// The device this names.
    pub fn choice(self) -> DeviceChoice {
        match self {
            Self::Cpu => DeviceChoice::Cpu,
            Self::Gpu => DeviceChoice::Gpu,
        }
    }
}

/// Arguments of `depth`.
#[derive(Debug, Args)]
pub struct DepthArgs {
    /// Input panorama (JPEG/PNG/EXR/HDR), equirectangular or cylindrical.
    pub input: PathBuf,
    /// Output depth map (.exr, one float channel): relative depth = 1/disparity, no metric
    /// scale. Beyond the network cylinder's band, the ground plane below (or, when none fits, a
    /// level floor continuing the band's bottom rows) and a ceiling plane above (when one fits)
    /// fitted to the band's depth, or without a ceiling the band's top continued upwards as
    /// walls to 75° where it is not the sky; NaN only for sky, or with --band-only everywhere
    /// outside the band.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write an 8-bit colour preview of the depth (.png).
    #[arg(long)]
    pub preview: Option<PathBuf>,
    /// The network and where it runs.
    #[command(flatten)]
    pub net: DepthNetArgs,
    /// Write depth on the network's cylinder (its h_max and aspect, at the input's width)
    /// instead of the input's own projection and size.
    #[arg(long)]
    pub cylinder: bool,
    /// Input interpretation.
    #[command(flatten)]
    pub input_args: InputArgs,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `depth`.
pub fn run(args: DepthArgs) -> Result<()> {
    if args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("exr") {
        bail!("{}: depth is written as .exr", args.output.display());
    }
    check_output(&args.output, args.out.force)?;
    if let Some(p) = &args.preview {
        check_output(p, args.out.force)?;
    }
    let source = WeightsSource::resolve(args.net.weights.clone())?;
    let choice = args.net.device.choice();
    let device = choice.device()?;
    let bar = progress_bar(4, "depth");
    let (model, info) = source.load(&device)?;
    let model = InferenceNet::new(model, choice, &device);
    bar.inc(1);
    let pano = read_panorama(&args.input, &args.input_args.read_options())?;
    bar.inc(1);
    let options = InferOptions {
        net_size: args.net.net_size,
        output: if args.cylinder { OutputCamera::Cylinder } else { OutputCamera::Input },
        mirror: !args.net.no_mirror,
        ..InferOptions::default()
    };
    let mut est = estimate_depth(&model, &info, &pano, &options)?;
    let planes =
        (!args.net.band_only).then(|| fill_beyond_band(&est.camera, &mut est.depth, est.net.h_max)).transpose()?;
    bar.inc(1);
    write_depth_exr(&args.output, &est.depth, args.out.force)?;
    if let Some(p) = &args.preview {
        write_depth_preview(p, &est.depth, args.out.force)?;
    }
    bar.finish_and_clear();
    println!(
        "{}: relative depth {}x{} ({}), network {}x{} at h_max {}",
        args.output.display(),
        est.depth.width,
        est.depth.height,
        est.camera.kind(),
        est.net.width,
        est.net.height,
        est.net.h_max
    );
    if let Some(planes) = planes {
        println!("beyond the band: {planes}");
    }
    Ok(())
}
