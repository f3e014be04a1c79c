//! `cylstereo train`: self-supervised training of the depth network on cylindrical video.

use super::depth::DeviceArg;
use super::{NetShapeArgs, OutputArgs, progress_bar};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use cylstereo::train::checkpoint::CHECKPOINT_FILE;
use cylstereo::train::config::{DEFAULT_BATCH, DEFAULT_LR, LrDecay, TrainConfig};
use cylstereo::train::loss::{DEFAULT_GT_WEIGHT, LossConfig, Supervision};
use cylstereo::train::run::{ReportError, RunOptions, Start, StepReport, train};
use cylstereo::train::smooth::SmoothKind;
use std::path::{Path, PathBuf};

/// Smoothness term on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SmoothArg {
    /// SfMLearner's second-order smoothness of disparity.
    SecondOrder,
    /// Monodepth2's image-edge-aware first-order smoothness.
    EdgeAware,
}

/// What supervises the depth network, on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum SupervisionArg {
    /// Self-supervised view synthesis only.
    #[default]
    None,
    /// The scale-invariant log loss against the ground-truth depth only (synthetic data); the
    /// pose network is not run.
    Gt,
    /// Both: the self-supervised objective plus the ground-truth term.
    Both,
}

impl SupervisionArg {
    fn supervision(self) -> Supervision {
        match self {
            Self::None => Supervision::None,
            Self::Gt => Supervision::Gt,
            Self::Both => Supervision::Both,
        }
    }

    fn name(s: Supervision) -> &'static str {
        match s {
            Supervision::None => "none",
            Supervision::Gt => "gt",
            Supervision::Both => "both",
        }
    }
}

/// Arguments of `train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Dataset folder (the layout of `cylstereo synth` or `cylstereo prepare-video`).
    #[arg(long)]
    pub data: PathBuf,
    /// Run folder: checkpoint.bin, log.jsonl.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Depth network channel multiplier and input size.
    #[command(flatten)]
    pub net: NetShapeArgs,
    /// Total optimisation steps (with --resume: a new total, default the saved one).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Samples per batch.
    #[arg(long, default_value_t = DEFAULT_BATCH)]
    pub batch: usize,
    /// Adam learning rate (β₁ = 0.9, β₂ = 0.999).
    #[arg(long, default_value_t = DEFAULT_LR)]
    pub lr: f64,
    /// Multiply the learning rate by --lr-decay from this step on (with --resume: replaces the
    /// saved decay). Default: no decay.
    #[arg(long)]
    pub lr_decay_step: Option<u64>,
    /// Learning-rate factor from --lr-decay-step on.
    #[arg(long, default_value_t = 0.1, requires = "lr_decay_step")]
    pub lr_decay: f64,
    /// Seed of the initialisation and the sample order.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Horizontal field of view of the dataset crop to train on (degrees); below 360 the crop's
    /// edges are real borders (zero padding, no wrap). Choose --size with the crop's aspect.
    #[arg(long, default_value_t = 360)]
    pub fov: u32,
    /// Zero padding and no wrapping across the seam (the paper's ablation).
    #[arg(long)]
    pub no_wrap: bool,
    /// Mix SSIM into the photometric error (0.85 SSIM + 0.15 L1) instead of plain L1.
    #[arg(long)]
    pub ssim: bool,
    /// Smoothness term.
    #[arg(long, value_enum, default_value_t = SmoothArg::SecondOrder)]
    pub smooth: SmoothArg,
    /// Smoothness weight λ_m.
    #[arg(long, default_value_t = 0.2)]
    pub smooth_weight: f64,
    /// Predict explainability masks (SfMLearner) with regulariser weight --explain-weight.
    #[arg(long)]
    pub explain: bool,
    /// Explainability regulariser weight λ_e.
    #[arg(long, default_value_t = 0.2)]
    pub explain_weight: f64,
    /// Monodepth2's per-pixel minimum reprojection error over the sources.
    #[arg(long)]
    pub min_reprojection: bool,
    /// Monodepth2's auto-masking of pixels that warping does not improve.
    #[arg(long)]
    pub auto_mask: bool,
    /// Supervision of the depth network: none (self-supervised), gt (ground-truth depth only) or
    /// both; gt and both need ground truth for every training sample.
    #[arg(long, value_enum, default_value_t)]
    pub supervision: SupervisionArg,
    /// Weight of the ground-truth (scale-invariant log) loss.
    #[arg(long, default_value_t = DEFAULT_GT_WEIGHT)]
    pub gt_weight: f64,
    /// With --supervision gt or both: supervise sky pixels (no depth in the dataset) at this
    /// depth in metres, e.g. 79 (just inside the loss's 80 m cap); default: the sky is ignored.
    #[arg(long)]
    pub sky_depth: Option<f32>,
    /// Augment training samples: mirror, yaw roll (360° crops), colour jitter, and small tilts
    /// with --supervision gt; deterministic from --seed.
    #[arg(long)]
    pub augment: bool,
    /// Start the depth network from these weights (.safetensors of the same --width and
    /// padding, any input size: the network is fully convolutional), e.g. the bundled model, to
    /// fine-tune it; ignored with --resume.
    #[arg(long, value_name = "WEIGHTS")]
    pub init_depth: Option<PathBuf>,
    /// Write a checkpoint every N steps (and at the end).
    #[arg(long, default_value_t = 1000)]
    pub checkpoint_every: u64,
    /// Also write the depth network as weights at every checkpoint, to
    /// RUN/snapshots/step-NNNNNNN.safetensors (for `average-weights`).
    #[arg(long)]
    pub snapshots: bool,
    /// Validate on val.txt every N steps when it has ground-truth depth (0 = never).
    #[arg(long, default_value_t = 1000)]
    pub val_every: u64,
    /// Validation samples per validation, spread evenly over val.txt.
    #[arg(long, default_value_t = 64)]
    pub val_samples: usize,
    /// Data-loading threads.
    #[arg(long, default_value_t = 2)]
    pub workers: usize,
    /// Where the networks train: cpu (burn flex) or gpu (burn wgpu; a build with `--features gpu`).
    #[arg(long, value_enum, default_value_t)]
    pub device: DeviceArg,
    /// Continue the run in --output from its checkpoint, bit for bit (other options are taken
    /// from the checkpoint, except --steps).
    #[arg(long)]
    pub resume: bool,
    /// Stop after this many steps (checkpointing first), as if interrupted.
    #[arg(long, hide = true)]
    pub stop_after: Option<u64>,
    /// Output policy (--force starts afresh over an existing run).
    #[command(flatten)]
    pub out: OutputArgs,
}

/// The learning-rate decay the arguments ask for.
fn lr_decay(args: &TrainArgs) -> Option<LrDecay> {
    args.lr_decay_step.map(|step| LrDecay { step, factor: args.lr_decay })
}

/// The run configuration the arguments describe (without `--resume`).
fn train_config(args: &TrainArgs) -> TrainConfig {
    let loss = LossConfig {
        ssim: args.ssim,
        smooth: match args.smooth {
            SmoothArg::SecondOrder => SmoothKind::SecondOrder,
            SmoothArg::EdgeAware => SmoothKind::EdgeAware,
        },
        smooth_weight: args.smooth_weight,
        explain_weight: args.explain_weight,
        min_reprojection: args.min_reprojection,
        auto_mask: args.auto_mask,
        wrap: !args.no_wrap,
        supervision: args.supervision.supervision(),
        gt_weight: args.gt_weight,
        sky_depth: args.sky_depth,
    };
    TrainConfig {
        data: args.data.clone(),
        width: args.net.width,
        size: args.net.size,
        steps: args.steps.unwrap_or(200_000),
        batch: args.batch,
        lr: args.lr,
        lr_decay: lr_decay(args),
        seed: args.seed,
        fov: args.fov,
        loss,
        explainability: args.explain,
        checkpoint_every: args.checkpoint_every,
        val_every: args.val_every,
        val_samples: args.val_samples,
        augment: args.augment,
        init_depth: args.init_depth.clone(),
    }
}

/// The `cylstereo train` command line that starts `config` afresh into `output` (what
/// `export-weights` records as the command that retrains a model).
pub fn command_line(config: &TrainConfig, output: &Path) -> String {
    let loss = &config.loss;
    let mut cmd = format!(
        "cylstereo train --data {} -o {} --width {} --size {}x{} --steps {} --batch {} --lr {} --seed {} --fov {}",
        config.data.display(),
        output.display(),
        config.width,
        config.size.0,
        config.size.1,
        config.steps,
        config.batch,
        config.lr,
        config.seed,
        config.fov
    );
    let smooth = match loss.smooth {
        SmoothKind::SecondOrder => "second-order",
        SmoothKind::EdgeAware => "edge-aware",
    };
    cmd += &format!(" --smooth {smooth} --smooth-weight {}", loss.smooth_weight);
    for (on, flag) in [
        (!loss.wrap, "--no-wrap"),
        (loss.ssim, "--ssim"),
        (config.explainability, "--explain"),
        (loss.min_reprojection, "--min-reprojection"),
        (loss.auto_mask, "--auto-mask"),
    ] {
        if on {
            cmd += " ";
            cmd += flag;
        }
    }
    if config.explainability {
        cmd += &format!(" --explain-weight {}", loss.explain_weight);
    }
    if loss.supervision != Supervision::None {
        cmd += &format!(" --supervision {}", SupervisionArg::name(loss.supervision));
    }
    if loss.supervision != Supervision::None || loss.gt_weight != DEFAULT_GT_WEIGHT {
        cmd += &format!(" --gt-weight {}", loss.gt_weight);
    }
    if let Some(sky) = loss.sky_depth {
        cmd += &format!(" --sky-depth {sky}");
    }
    if config.augment {
        cmd += " --augment";
    }
    if let Some(w) = &config.init_depth {
        cmd += &format!(" --init-depth {}", w.display());
    }
    if let Some(d) = config.lr_decay {
        cmd += &format!(" --lr-decay-step {} --lr-decay {}", d.step, d.factor);
    }
    cmd += &format!(
        " --checkpoint-every {} --val-every {} --val-samples {}",
        config.checkpoint_every, config.val_every, config.val_samples
    );
    cmd
}

/// Folder of a run's weight snapshots (`--snapshots`).
const SNAPSHOT_DIR: &str = "snapshots";

/// Runs `train`.
pub fn run(args: TrainArgs) -> Result<()> {
    let ckpt = args.output.join(CHECKPOINT_FILE);
    let start = if args.resume {
        if !ckpt.exists() {
            bail!("{}: no checkpoint to resume from", ckpt.display());
        }
        Start::Resume { steps: args.steps, lr_decay: lr_decay(&args) }
    } else {
        if ckpt.exists() && !args.out.force {
            bail!("{}: a run already exists here (use --resume to continue or --force to restart)", ckpt.display());
        }
        Start::Fresh
    };
    args.net.check_width()?;
    let config = train_config(&args);
    let bar = progress_bar(config.steps, "train");
    let mut report = |r: &StepReport| -> Result<(), ReportError> {
        bar.set_length(r.total);
        bar.set_position(r.step);
        let mut msg = format!("loss {:.4} photo {:.4}", r.losses.total, r.losses.photometric);
        if let Some(gt) = r.losses.gt {
            msg.push_str(&format!(" gt {gt:.4}"));
        }
        msg.push_str(&format!(" {:.2} steps/s", r.steps_per_s));
        if let Some(v) = &r.val {
            msg.push_str(&format!(" val abs_rel {:.3}", v.abs_rel));
        }
        bar.set_message(msg);
        if args.snapshots && r.checkpointed {
            let path = args.output.join(SNAPSHOT_DIR).join(format!("step-{:07}.safetensors", r.step));
            let dir = path.parent().expect("in the run folder");
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot make the folder: {e}", dir.display()))?;
            super::export_weights::export(&args.output, &path, None, true)?;
        }
        Ok(())
    };
    let opts = RunOptions { device: args.device.choice(), workers: args.workers.max(1), stop_after: args.stop_after };
    let state = train(config, &args.output, start, opts, &mut report)?;
    bar.finish();
    eprintln!("{}: {} steps done, checkpoint {}", args.output.display(), state.step, ckpt.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{Cli, Command};
    use clap::Parser;

    fn parsed(line: &str) -> TrainArgs {
        match Cli::try_parse_from(line.split_whitespace()).unwrap().command {
            Command::Train(a) => a,
            other => panic!("not train: {other:?}"),
        }
    }

    #[test]
    fn command_line_reproduces_the_configuration() {
        for line in [
            "cylstereo train --data d -o r --steps 10",
            "cylstereo train --data d -o r --size 256x64 --steps 7000 --ssim --smooth edge-aware --smooth-weight 0.001 --min-reprojection --auto-mask --lr 0.0003 --seed 4",
            "cylstereo train --data d -o r --fov 180 --size 128x64 --no-wrap --explain --explain-weight 0.1 --batch 2",
            "cylstereo train --data d -o r --steps 100 --lr-decay-step 75 --lr-decay 0.5",
            "cylstereo train --data d -o r --supervision gt --augment",
            "cylstereo train --data d -o r --supervision both --gt-weight 0.5 --ssim",
        ] {
            let config = train_config(&parsed(line));
            let again = train_config(&parsed(&command_line(&config, Path::new("r"))));
            assert_eq!(again, config, "{line}");
        }
    }
}
