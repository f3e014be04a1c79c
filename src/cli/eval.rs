//! `cylstereo eval depth|pose`: the paper's metrics over folders of predictions (see
//! [`cylstereo::eval`]).

use super::common::ProjectionArg;
use anyhow::Result;
use clap::{Args, Subcommand};
use cylstereo::eval::{
    DEFAULT_SNIPPET, DepthEvalOptions, ElevationBand, Side, evaluate_depth_dirs, evaluate_pose_dirs,
};
use cylstereo::io::{MemoryBudget, write_atomic};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// What to evaluate.
    #[command(subcommand)]
    pub what: EvalCommand,
}

/// `eval` subcommands.
#[derive(Debug, Subcommand)]
pub enum EvalCommand {
    /// Depth metrics (abs_rel, sq_rel, rmse, rmse_log, δ<1.25ᵏ) as SfMLearner's compute_errors.
    Depth(DepthArgs),
    /// Absolute trajectory error on 5-frame snippets as SfMLearner's compute_ate.
    Pose(PoseArgs),
}

/// Arguments of `eval depth`.
#[derive(Debug, Args)]
pub struct DepthArgs {
    /// Folder of predicted depth maps (.exr float32 or 16-bit .png) mirroring --gt's file names.
    #[arg(long)]
    pub pred: PathBuf,
    /// Folder of ground-truth depth maps (.exr, searched recursively; NaN = no ground truth).
    #[arg(long)]
    pub gt: PathBuf,
    /// Lower depth cap (m): ground truth must exceed it, predictions are clamped to it.
    #[arg(long, default_value_t = cylstereo::eval::DEFAULT_MIN_DEPTH)]
    pub min_depth: f64,
    /// Upper depth cap (m): ground truth must be below it, predictions are clamped to it.
    #[arg(long, default_value_t = cylstereo::eval::DEFAULT_MAX_DEPTH)]
    pub max_depth: f64,
    /// Only ground truth below a folder of this name (e.g. fov360: one crop of a synth dataset,
    /// whose drives hold all crops).
    #[arg(long, value_name = "FOLDER")]
    pub within: Option<String>,
    /// Do not scale each prediction by median(gt)/median(pred) (for metric predictions).
    #[arg(long)]
    pub no_median_scaling: bool,
    /// Evaluate only rows with MIN ≤ |elevation| < MAX degrees, above and below the horizon
    /// (e.g. 0:45, the paper's band, or 45:75); each image is median-scaled over the band.
    #[arg(long, value_name = "MIN:MAX", value_parser = parse_band)]
    pub elevation: Option<(f64, f64)>,
    /// Keep the --elevation band's rows on one side of the horizon only (above: the upper half
    /// of the map, where the product fills a ceiling or sky; below: the floor or ground).
    #[arg(long, value_enum, default_value = "both", requires = "elevation")]
    pub side: SideArg,
    /// Read NaN predictions as infinitely far (the sky of `cylstereo depth` beyond the network's
    /// band): they count as --max-depth and stay out of the median scale.
    #[arg(long)]
    pub nan_is_far: bool,
    /// Projection of the ground-truth maps, for --elevation.
    #[arg(long, value_enum, default_value = "equirect", requires = "elevation")]
    pub projection: ProjectionArg,
    /// tan of the half vertical field of view of cylindrical ground truth, for --elevation.
    #[arg(long, default_value_t = 1.0, requires = "elevation")]
    pub h_max: f64,
    /// Also print the errors by ground-truth distance (0–5, 5–10, 10–20, 20–40, ≥ 40 m): share
    /// of pixels, abs_rel, δ<1.25 and bias (geometric mean of prediction / truth), overall and
    /// per world kind. The JSON always has them.
    #[arg(long)]
    pub by_distance: bool,
    /// Also write the results (means, by distance, and per image) as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Overwrite an existing --json file.
    #[arg(long)]
    pub force: bool,
}

/// Side of the horizon for `--side`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum SideArg {
    /// Above and below the horizon.
    Both,
    /// Above the horizon only.
    Above,
    /// Below the horizon only.
    Below,
}

impl From<SideArg> for Side {
    fn from(s: SideArg) -> Self {
        match s {
            SideArg::Both => Side::Both,
            SideArg::Above => Side::Above,
            SideArg::Below => Side::Below,
        }
    }
}

/// Arguments of `eval pose`.
#[derive(Debug, Args)]
pub struct PoseArgs {
    /// Folder of predicted TUM trajectories (.txt) mirroring --gt's file names and timestamps.
    #[arg(long)]
    pub pred: PathBuf,
    /// Folder of ground-truth TUM trajectories (.txt, searched recursively).
    #[arg(long)]
    pub gt: PathBuf,
    /// Poses per snippet.
    #[arg(long, default_value_t = DEFAULT_SNIPPET)]
    pub snippet: usize,
    /// Also write the results (overall and per file) as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Overwrite an existing --json file.
    #[arg(long)]
    pub force: bool,
}

/// Runs `eval`.
pub fn run(args: EvalArgs) -> Result<()> {
    match args.what {
        EvalCommand::Depth(a) => {
            let projection = a.projection.kind(a.h_max);
            let band = a
                .elevation
                .map(|(min, max)| ElevationBand::new(min, max, projection).map(|b| b.side(a.side.into())))
                .transpose()?;
            let opts = DepthEvalOptions {
                min_depth: a.min_depth,
                max_depth: a.max_depth,
                median_scaling: !a.no_median_scaling,
                band,
                nan_is_far: a.nan_is_far,
            };
            let report = evaluate_depth_dirs(&a.gt, &a.pred, &opts, a.within.as_deref(), MemoryBudget::default())?;
            print!("{}", report.table());
            if a.by_distance {
                print!("{}", report.distance_table());
            }
            write_json(a.json.as_deref(), a.force, &report)
        }
        EvalCommand::Pose(a) => {
            let report = evaluate_pose_dirs(&a.gt, &a.pred, a.snippet)?;
            print!("{}", report.table());
            write_json(a.json.as_deref(), a.force, &report)
        }
    }
}

/// Parses `MIN:MAX` (degrees).
fn parse_band(s: &str) -> Result<(f64, f64), String> {
    let (min, max) = s.split_once(':').ok_or_else(|| format!("{s:?} is not MIN:MAX (degrees, e.g. 45:75)"))?;
    let num = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("{v:?} in {s:?}: {e}"));
    Ok((num(min)?, num(max)?))
}

fn write_json(path: Option<&Path>, force: bool, value: &impl Serialize) -> Result<()> {
    if let Some(path) = path {
        let text = serde_json::to_string_pretty(value)? + "\n";
        write_atomic(path, force, |w| w.write_all(text.as_bytes()).map_err(|e| e.to_string()))?;
    }
    Ok(())
}
