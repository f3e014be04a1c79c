//! `cylstereo predict`: a training run's depth maps and trajectories on a dataset split, laid
//! out for `cylstereo eval` ([`cylstereo::train::predict`]).

use super::depth::DeviceArg;
use super::{OutputArgs, parse_size, with_progress};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use cylstereo::depth::load_weights;
use cylstereo::train::predict::{PredictOptions, TrainedRun, Upsample, predict};
use std::path::PathBuf;

/// `--upsample` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum UpsampleArg {
    /// Depth resized bilinearly.
    Bilinear,
    /// Joint bilateral upsampling guided by the frame.
    Guided,
}

/// Arguments of `predict`.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Run folder written by `cylstereo train` (its checkpoint.bin holds both networks).
    pub run: PathBuf,
    /// Dataset folder (default: the one the run was trained on).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Split to predict: every frame of every drive its list `<split>.txt` names.
    #[arg(long, default_value = "test")]
    pub split: String,
    /// Output folder; files mirror the dataset's relative paths
    /// (`<drive>/<crop>/depth/<frame>.exr`, `<drive>/poses.txt`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Only depth maps (no trajectories).
    #[arg(long, conflicts_with = "poses_only")]
    pub depth_only: bool,
    /// Only trajectories (no depth maps).
    #[arg(long)]
    pub poses_only: bool,
    /// Use the network's disparity alone, not its mean with that of the mirror image (the
    /// default of `depth` and `stereo` too).
    #[arg(long)]
    pub no_mirror: bool,
    /// Size WxH the depth network runs at (width a multiple of 128); default: the run's
    /// training size. Poses are always predicted at the training size.
    #[arg(long, value_parser = parse_size)]
    pub net_size: Option<(u32, u32)>,
    /// Depth network weights (.safetensors from `export-weights`) to use instead of the run's
    /// depth network, e.g. the bundled model's file; the run still gives the pose network, the
    /// dataset and the crop. The network runs at the weights' size unless --net-size.
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// How depth maps are brought to the frame's size: `bilinear` (SfMLearner's protocol) or
    /// `guided` (joint bilateral, as `cylstereo depth` does; 360° runs only).
    #[arg(long, value_enum, default_value_t = UpsampleArg::Bilinear)]
    pub upsample: UpsampleArg,
    /// Frames per network call.
    #[arg(long, default_value_t = 8)]
    pub batch: usize,
    /// Where the networks run.
    #[arg(long, value_enum, default_value_t = DeviceArg::Cpu)]
    pub device: DeviceArg,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `predict`.
pub fn run(args: PredictArgs) -> Result<()> {
    if args.batch == 0 {
        bail!("--batch must be at least 1");
    }
    let device = args.device.choice().device()?;
    let mut run = TrainedRun::load(&args.run, &device)?;
    let mut net_size = args.net_size;
    if let Some(w) = &args.weights {
        let (net, info) = load_weights(w, &device)?;
        run.models.depth = net;
        net_size = net_size.or(Some(info.input_size));
    }
    let data = args.data.unwrap_or_else(|| run.state.config.data.clone());
    let opts = PredictOptions {
        split: args.split,
        batch: args.batch,
        depth: !args.poses_only,
        poses: !args.depth_only,
        mirror: !args.no_mirror,
        net_size,
        upsample: match args.upsample {
            UpsampleArg::Bilinear => Upsample::Bilinear,
            UpsampleArg::Guided => Upsample::Guided,
        },
        force: args.out.force,
    };
    let summary = with_progress("predict", |progress| predict(&run, &data, &args.output, &opts, &device, progress))?;
    let depth_from = args.weights.map(|w| format!(", depth network {}", w.display())).unwrap_or_default();
    eprintln!(
        "{}: {} depth maps and {} trajectories of {} drives ({} split of {}, run {} after {} steps{depth_from})",
        args.output.display(),
        summary.depth_maps,
        summary.trajectories,
        summary.drives,
        opts.split,
        data.display(),
        args.run.display(),
        run.state.step
    );
    Ok(())
}
