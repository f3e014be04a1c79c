//! The training loop: data → step → log, with periodic checkpoints and validation.

use super::augment::{AugmentOptions, Augmenter};
use super::checkpoint::{CheckpointError, TrainState, load_checkpoint, save_checkpoint};
use super::config::{ADAM_BETA1, LrDecay, TrainConfig};
use super::data::{DataError, Dataset, Sample, to_batch};
use super::gt::GtPyramid;
use super::log::{LogError, RunLog};
use super::loss::{Objective, Supervision};
use super::models::TrainModels;
use super::prefetch::{PrefetchConfig, Prefetcher};
use super::step::{StepLosses, train_step_with_gt};
use super::validate::validate;
use super::view::CylView;
use crate::camera::{CameraError, Cylinder};
use crate::depth::{DeviceChoice, DispNetConfig, NoGpuSupport, WeightsError, check_input_size, load_weights};
use crate::eval::DepthErrors;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::Device;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Training errors.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// Data could not be read.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The log could not be written.
    #[error(transparent)]
    Log(#[from] LogError),
    /// The cylinder is invalid.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// `--device gpu` in a build without the `gpu` feature.
    #[error(transparent)]
    Device(#[from] NoGpuSupport),
    /// The options do not fit together.
    #[error("{0}")]
    Options(String),
    /// Ground-truth supervision on a dataset (split) without ground truth for every sample.
    #[error(
        "--supervision {supervision} needs ground-truth depth for every training sample, but {missing} of the \
         {total} samples of {data} have none (first: {first}); data from `prepare-video` has none: train \
         it with --supervision none"
    )]
    NoGroundTruth {
        /// The flag's value.
        supervision: &'static str,
        /// The dataset folder.
        data: PathBuf,
        /// Samples without ground truth.
        missing: usize,
        /// Training samples.
        total: usize,
        /// The first missing file.
        first: PathBuf,
    },
    /// The `--init-depth` weights cannot be read.
    #[error(transparent)]
    InitWeights(#[from] WeightsError),
    /// The `--init-depth` weights are another network than the run's.
    #[error(
        "{}: a network of width {} with {} padding, but this run trains width {} with {} padding",
        path.display(), found.width, padding(found.wrap), wanted.width, padding(wanted.wrap)
    )]
    InitMismatch {
        /// The weights file.
        path: PathBuf,
        /// Its network.
        found: DispNetConfig,
        /// The run's network.
        wanted: DispNetConfig,
    },
    /// The run folder could not be created.
    #[error("{path}")]
    RunDir {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The caller's report after a step failed (the checkpoint due at that step is written);
    /// training stops there.
    #[error("after step {step}: {source}")]
    Report {
        /// The step just done.
        step: u64,
        /// The caller's error.
        source: ReportError,
    },
}

/// What a caller's report after a step may fail with ([`train`]).
pub type ReportError = Box<dyn std::error::Error + Send + Sync>;

/// What the loop reports after each step.
#[derive(Debug, Clone, Copy)]
pub struct StepReport {
    /// Steps completed.
    pub step: u64,
    /// Steps of the whole run.
    pub total: u64,
    /// Losses of the step.
    pub losses: StepLosses,
    /// Steps per second since this process started training.
    pub steps_per_s: f64,
    /// Validation metrics, when validation ran after this step.
    pub val: Option<DepthErrors>,
    /// Whether a checkpoint of this step was written (before the report).
    pub checkpointed: bool,
}

/// How to start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// A fresh run.
    Fresh,
    /// Continue from `RUN/checkpoint.bin`, optionally to a new total step count and with a new
    /// learning-rate decay (both otherwise as saved).
    Resume {
        /// New total steps.
        steps: Option<u64>,
        /// New learning-rate decay.
        lr_decay: Option<LrDecay>,
    },
}

/// Runtime knobs that do not change results (up to floating-point differences between
/// devices).
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Where the networks train: burn's flex CPU backend, or wgpu (`gpu` feature). Not part of
    /// the checkpoint: a run may resume on another device.
    pub device: DeviceChoice,
    /// Data-loading threads.
    pub workers: usize,
    /// Stop (after checkpointing) once this many steps are done, before the configured total:
    /// simulates an interruption in tests.
    pub stop_after: Option<u64>,
}

/// Fails unless every sample of `train` has ground truth, when `cfg` needs it.
fn check_ground_truth(cfg: &TrainConfig, train: &Dataset) -> Result<(), TrainError> {
    let supervision = match cfg.loss.supervision {
        Supervision::None => return Ok(()),
        Supervision::Gt => "gt",
        Supervision::Both => "both",
    };
    let mut missing = train.samples.iter().filter(|s| s.depth.is_none());
    let Some(first) = missing.next() else {
        return Ok(());
    };
    let frame = &first.frames[1];
    let stem = frame.file_stem().unwrap_or_default();
    let first = frame
        .parent()
        .and_then(Path::parent)
        .map_or_else(|| frame.clone(), |crop| crop.join("depth").join(stem).with_extension("exr"));
    Err(TrainError::NoGroundTruth {
        supervision,
        data: train.root.clone(),
        missing: 1 + missing.count(),
        total: train.samples.len(),
        first,
    })
}

/// The batch's ground truth on the network grid, when the objective uses it (every sample has
/// it: [`check_ground_truth`]).
fn ground_truth(cfg: &TrainConfig, samples: &[Sample], device: &burn::tensor::Device) -> Option<GtPyramid> {
    if !cfg.loss.supervision.ground_truth() {
        return None;
    }
    let maps: Option<Vec<&[f32]>> = samples.iter().map(|s| s.gt.as_deref()).collect();
    Some(GtPyramid::new(&maps.expect("checked at startup"), cfg.size, device))
}

fn padding(wrap: bool) -> &'static str {
    if wrap { "wrap" } else { "zero" }
}

/// Fresh networks for `state`: random, or the depth network from `state.config.init_depth`.
fn init_models(state: &TrainState, device: &Device) -> Result<TrainModels, TrainError> {
    device.seed(state.config.seed);
    let mut models = TrainModels::init(state.depth_config(), state.pose_config(), device);
    if let Some(path) = &state.config.init_depth {
        let (depth, info) = load_weights(path, device)?;
        let wanted = state.depth_config();
        if (info.config.width, info.config.wrap) != (wanted.width, wanted.wrap) {
            return Err(TrainError::InitMismatch { path: path.clone(), found: info.config, wanted });
        }
        models.depth = depth;
        models = models.renumbered();
    }
    Ok(models)
}

fn adam() -> ModuleOptimizer {
    AdamConfig::new().with_beta_1(ADAM_BETA1).init()
}

/// Trains into folder `run` (created), calling `report` after every step (after that step's
/// checkpoint, when one is due); an error from `report` stops training.
pub fn train(
    config: TrainConfig,
    run: &Path,
    start: Start,
    opts: RunOptions,
    report: &mut dyn FnMut(&StepReport) -> Result<(), ReportError>,
) -> Result<TrainState, TrainError> {
    let device = opts.device.device()?.autodiff();
    std::fs::create_dir_all(run).map_err(|source| TrainError::RunDir { path: run.to_owned(), source })?;
    let (mut state, mut models, mut optim) = match start {
        Start::Fresh => {
            let train = Dataset::open(&config.data, "train", config.fov)?;
            let state = TrainState { config, step: 0, h_max: train.h_max };
            let models = init_models(&state, &device)?;
            (state, models, adam())
        }
        Start::Resume { steps, lr_decay } => {
            let (mut state, models, optim) = load_checkpoint(run, &device, adam())?;
            if let Some(s) = steps {
                state.config.steps = s;
            }
            if lr_decay.is_some() {
                state.config.lr_decay = lr_decay;
            }
            (state, models, optim)
        }
    };
    let cfg = state.config.clone();
    let (w, h) = cfg.size;
    check_input_size(w as usize, h as usize).map_err(TrainError::Options)?;
    if cfg.batch == 0 || cfg.checkpoint_every == 0 {
        return Err(TrainError::Options("--batch and --checkpoint-every must be positive".into()));
    }
    if let Some(sky) = cfg.loss.sky_depth {
        if !cfg.loss.supervision.ground_truth() {
            return Err(TrainError::Options("--sky-depth needs --supervision gt or both".into()));
        }
        if !super::gt::valid_gt(sky) {
            return Err(TrainError::Options(format!(
                "--sky-depth must lie between {} and {} m (got {sky})",
                super::gt::GT_MIN_DEPTH,
                super::gt::GT_MAX_DEPTH
            )));
        }
    }
    if cfg.loss.gt_weight.is_nan() || cfg.loss.gt_weight < 0.0 {
        return Err(TrainError::Options("--gt-weight must be ≥ 0".into()));
    }
    let train_set = Arc::new(Dataset::open(&cfg.data, "train", cfg.fov)?);
    check_ground_truth(&cfg, &train_set)?;
    let val_set = Dataset::open(&cfg.data, "val", cfg.fov)?;
    let mut loss_cfg = cfg.loss;
    loss_cfg.wrap = cfg.wrap();
    let (fw, fh) = train_set.full_size;
    let view = CylView {
        frame: Cylinder::new(fw, fh, state.h_max)?,
        x0: train_set.crop_x0,
        crop_width: train_set.crop_width,
        size: cfg.size,
    };
    let objective = Objective::new(loss_cfg, view, &device);
    let mut log = RunLog::open(run, (state.step > 0).then_some(state.step))?;
    let end = opts.stop_after.map_or(cfg.steps, |s| s.min(cfg.steps));
    let mut loader = Prefetcher::start(
        Arc::clone(&train_set),
        PrefetchConfig {
            seed: cfg.seed,
            batch: cfg.batch,
            first: state.step,
            end,
            size: cfg.size,
            workers: opts.workers,
            augment: cfg.augment.then_some(Augmenter {
                seed: cfg.seed,
                options: AugmentOptions::for_run(cfg.fov, cfg.loss.supervision),
                view,
            }),
            sky_depth: cfg.loss.sky_depth,
        },
    );
    if state.step == 0 && cfg.val_every > 0 {
        // The untrained network's metrics: the baseline of the run's learning curve.
        if let Some(v) = validate(&models.depth, &val_set, cfg.size, cfg.val_samples, &device) {
            log.write(0, "val", v)?;
        }
    }
    let started = Instant::now();
    let first_step = state.step;
    while state.step < end {
        let samples = loader.next_batch().ok_or_else(|| TrainError::Options("data loader stopped early".into()))??;
        let gt = ground_truth(&cfg, &samples, &device);
        let batch = to_batch(samples, cfg.size, &device);
        let (next, losses) =
            train_step_with_gt(models, &mut optim, &objective, &batch, gt.as_ref(), cfg.lr_at(state.step));
        models = next;
        state.step += 1;
        log.write(state.step, "train", losses)?;
        let done = state.step == end;
        let checkpointed = state.step % cfg.checkpoint_every == 0 || done;
        if checkpointed {
            save_checkpoint(run, &state, &models, &optim)?;
        }
        let val_due = cfg.val_every > 0 && (state.step % cfg.val_every == 0 || state.step == cfg.steps);
        let val = if val_due { validate(&models.depth, &val_set, cfg.size, cfg.val_samples, &device) } else { None };
        if let Some(v) = &val {
            log.write(state.step, "val", v)?;
        }
        let secs = started.elapsed().as_secs_f64().max(1e-9);
        let steps_per_s = (state.step - first_step) as f64 / secs;
        report(&StepReport { step: state.step, total: cfg.steps, losses, steps_per_s, val, checkpointed })
            .map_err(|source| TrainError::Report { step: state.step, source })?;
    }
    Ok(state)
}
