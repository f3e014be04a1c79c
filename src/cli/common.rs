//! Arguments and helpers shared by several commands.

use clap::{Args, ValueEnum};
use cylstereo::camera::ProjectionKind;
use cylstereo::io::MemoryBudget;
use cylstereo::pano::ReadOptions;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Projection names accepted by `--projection`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProjectionArg {
    /// Equirectangular (longitude/latitude, 2:1).
    Equirect,
    /// Cylindrical (full 360° around, `h ∈ [−h_max, h_max]`).
    Cylinder,
}

impl ProjectionArg {
    /// The projection, a cylinder of half-height `h_max`.
    pub fn kind(self, h_max: f64) -> ProjectionKind {
        match self {
            Self::Equirect => ProjectionKind::Equirect,
            Self::Cylinder => ProjectionKind::Cylinder { h_max },
        }
    }
}

/// How to interpret input panoramas.
#[derive(Debug, Clone, Args)]
pub struct InputArgs {
    /// Projection of the input image; inferred from a 2:1 aspect ratio (equirectangular) if omitted.
    #[arg(long, value_enum)]
    pub projection: Option<ProjectionArg>,
    /// tan of the half vertical field of view of a cylindrical input (1 = ±45°).
    #[arg(long, default_value_t = 1.0)]
    pub h_max: f64,
    /// Refuse inputs whose processing would need more memory than this (MiB).
    #[arg(long, default_value_t = 4096)]
    pub memory_budget_mib: u64,
    /// Use a truncated or corrupt photo anyway (its missing part decodes grey), with a warning.
    #[arg(long)]
    pub allow_truncated: bool,
}

impl InputArgs {
    /// The projection the user chose, if any.
    pub fn projection_kind(&self) -> Option<ProjectionKind> {
        self.projection.map(|p| p.kind(self.h_max))
    }

    /// The memory budget.
    pub fn budget(&self) -> MemoryBudget {
        MemoryBudget::from_mib(self.memory_budget_mib)
    }

    /// Options for [`cylstereo::pano::read_panorama`].
    pub fn read_options(&self) -> ReadOptions {
        ReadOptions { projection: self.projection_kind(), budget: self.budget(), allow_truncated: self.allow_truncated }
    }
}

/// Output policy.
#[derive(Debug, Clone, Args)]
pub struct OutputArgs {
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

/// Where weights are written and what their training record adds (`export-weights`,
/// `average-weights`).
#[derive(Debug, Args)]
pub struct WeightsOutArgs {
    /// Output weights (.safetensors).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Free text appended to the recorded training description (e.g. the hardware and wall time
    /// of the run).
    #[arg(long)]
    pub note: Option<String>,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// The depth network's shape on the command line (`init-weights`, `train`).
#[derive(Debug, Clone, Args)]
pub struct NetShapeArgs {
    /// Depth network channel multiplier (1.0 = SfMLearner's DispNet, 31.6 M parameters; 0.25 ≈ 2 M).
    #[arg(long, default_value_t = 0.25)]
    pub width: f64,
    /// Network cylinder size WxH (width a multiple of 128); training frames are resized to it.
    #[arg(long, value_parser = parse_size, default_value = "512x128")]
    pub size: (u32, u32),
}

impl NetShapeArgs {
    /// Fails unless `--width` is a positive, finite multiplier.
    pub fn check_width(&self) -> anyhow::Result<()> {
        if !(self.width.is_finite() && self.width > 0.0) {
            anyhow::bail!("--width {} must be a positive multiplier", self.width);
        }
        Ok(())
    }
}

/// A progress bar on stderr for `len` steps of `what` (hidden when stderr is not a terminal).
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_owned());
    bar
}

/// Runs `work` with a `(done, total)` callback that drives a progress bar of `what`, cleared at
/// the end.
pub fn with_progress<T>(what: &str, work: impl FnOnce(&mut dyn FnMut(usize, usize)) -> T) -> T {
    let bar = progress_bar(0, what);
    let result = work(&mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    });
    bar.finish_and_clear();
    result
}

/// One progress bar across the stages of a job, and the wall time of each stage.
#[derive(Debug)]
pub struct Stages {
    bar: ProgressBar,
    started: std::time::Instant,
    /// `(stage, seconds)` in the order they finished.
    pub timings: Vec<(String, f64)>,
}

impl Stages {
    /// A bar for `count` stages of `what`.
    pub fn new(count: u64, what: &str) -> Self {
        Self { bar: progress_bar(count, what), started: std::time::Instant::now(), timings: Vec::new() }
    }

    /// Shows `name` as the stage now running.
    pub fn start(&self, name: &str) {
        self.bar.set_message(name.to_owned());
    }

    /// Ends the running stage as `name`, recording its time since the previous stage ended.
    pub fn done(&mut self, name: &str) {
        let now = std::time::Instant::now();
        self.timings.push((name.to_owned(), (now - self.started).as_secs_f64()));
        self.started = now;
        self.bar.inc(1);
    }

    /// Prints a line above the bar.
    pub fn println(&self, line: String) {
        self.bar.println(line);
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }

    /// The timings as a JSON object `{stage: seconds}`.
    pub fn timings_json(&self) -> serde_json::Value {
        self.timings.iter().map(|(k, v)| (k.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>().into()
    }
}

impl cylstereo::Progress for Stages {
    fn start(&mut self, stage: &'static str) {
        Stages::start(self, stage);
    }

    fn done(&mut self, stage: &'static str) {
        Stages::done(self, stage);
    }
}

/// [`cylstereo::pano::parse_size`] as a clap value parser.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    cylstereo::pano::parse_size(s).map_err(|e| e.to_string())
}
