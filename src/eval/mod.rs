//! The paper's evaluation metrics, as SfMLearner computes them.
//!
//! * [`depth`]: the seven depth metrics (abs_rel, sq_rel, rmse, rmse_log, δ < 1.25, 1.25²,
//!   1.25³) with per-image median scaling and depth caps.
//! * [`band`]: elevation bands, to evaluate some rows only (e.g. 45–75°).
//! * [`distance`]: the errors by ground-truth distance (0–5, 5–10, 10–20, 20–40, ≥ 40 m).
//! * [`ate`]: absolute trajectory error on 5-frame snippets with least-squares scale.
//! * [`report`]: whole folders of predictions against ground truth ([`files`] pairs them by
//!   relative path), as a table or JSON.

pub mod ate;
pub mod band;
pub mod depth;
pub mod distance;
pub mod files;
pub mod report;

pub use ate::{DEFAULT_SNIPPET, compute_ate, mean_std, snippet_ates};
pub use band::{BadBand, ElevationBand, Side};
pub use depth::{
    DEFAULT_MAX_DEPTH, DEFAULT_MIN_DEPTH, DepthErrors, DepthEvalError, DepthEvalOptions, compute_errors,
    evaluate_depth, mean_errors,
};
pub use report::{DepthReport, PoseReport, evaluate_depth_dirs, evaluate_pose_dirs};

use std::path::PathBuf;

/// Why an evaluation failed.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// A folder argument is not a folder.
    #[error("{}: not a folder", path.display())]
    NotAFolder {
        /// The path.
        path: PathBuf,
    },
    /// A folder cannot be listed.
    #[error("{}: cannot list folder: {reason}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
    /// The ground-truth folder holds no usable file.
    #[error("{}: no ground-truth file (looked for .{exts} files, recursively)", path.display())]
    NoGroundTruth {
        /// The folder.
        path: PathBuf,
        /// Extensions looked for.
        exts: String,
    },
    /// Some ground-truth files have no prediction.
    #[error(
        "{count} of {total} ground-truth files have no prediction of the same relative path, e.g. {} \
         (predictions are .{exts} files mirroring the ground-truth folder)",
        example.display()
    )]
    MissingPrediction {
        /// Files without prediction.
        count: usize,
        /// Ground-truth files.
        total: usize,
        /// The first expected but missing prediction.
        example: PathBuf,
        /// Accepted prediction extensions.
        exts: String,
    },
    /// A depth file cannot be read.
    #[error(transparent)]
    ReadDepth(#[from] crate::pano::DepthReadError),
    /// A trajectory file cannot be read.
    #[error(transparent)]
    ReadTrajectory(#[from] crate::camera::TrajectoryError),
    /// One image cannot be evaluated.
    #[error("{} vs {}: {reason}", pred.display(), gt.display())]
    Depth {
        /// The prediction.
        pred: PathBuf,
        /// The ground truth.
        gt: PathBuf,
        /// Why.
        reason: DepthEvalError,
    },
    /// Two trajectories do not describe the same frames.
    #[error("{} vs {}: {message}", pred.display(), gt.display())]
    PoseMismatch {
        /// The prediction.
        pred: PathBuf,
        /// The ground truth.
        gt: PathBuf,
        /// What differs.
        message: String,
    },
    /// The options are impossible.
    #[error("{0}")]
    Options(String),
}
