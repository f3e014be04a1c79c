//! Evaluating folders of predictions: per-file results, their means, a text table and JSON.

use super::EvalError;
use super::ate::{mean_std, snippet_ates};
use super::depth::{DepthErrors, DepthEvalOptions, ImageDepthResult, evaluate_depth, mean_errors};
use super::distance::{BinSummary, DISTANCE_BINS, DistanceSums};
use super::files::pair_files;
use crate::camera::{Pose, read_tum};
use crate::io::MemoryBudget;
use crate::pano::read_depth;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Largest time difference (s) at which two poses count as the same frame: SfMLearner's
/// `associate(…, max_difference=0.01)`.
pub const MAX_TIME_DIFFERENCE: f64 = 0.01;

/// The depth evaluation of a folder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DepthReport {
    /// Images evaluated.
    pub images: usize,
    /// Lower depth cap (m).
    pub min_depth: f64,
    /// Upper depth cap (m).
    pub max_depth: f64,
    /// Whether predictions were median-scaled per image.
    pub median_scaling: bool,
    /// The elevation band evaluated (e.g. `45–75° elevation (equirectangular)`); `None`: every
    /// row.
    pub band: Option<String>,
    /// Means over images.
    pub mean: DepthErrors,
    /// Means per world kind of a synthetic dataset ([`kind_of`]), in name order; empty when
    /// no file lies in a synthetic drive's folder.
    pub by_kind: Vec<KindMean>,
    /// Errors by ground-truth distance, pixels pooled over all images (`all`) and over each
    /// world kind's ([`super::distance`]).
    pub by_distance: Vec<KindDistance>,
    /// Per image, in the ground truth's order.
    pub per_image: Vec<ImageEntry>,
}

/// One image's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImageEntry {
    /// Relative path of the ground truth.
    pub file: String,
    /// Its metrics.
    #[serde(flatten)]
    pub result: ImageDepthResult,
}

/// Mean metrics of the images of one world kind.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KindMean {
    /// `town`, `indoor` or `nature`.
    pub kind: String,
    /// Images of that kind.
    pub images: usize,
    /// Their mean metrics.
    pub mean: DepthErrors,
}

/// The errors by distance of a group of images.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KindDistance {
    /// `all`, or a world kind.
    pub kind: String,
    /// One per distance range, nearest first.
    pub bins: [BinSummary; DISTANCE_BINS],
}

/// The world kind of a file of a synthetic dataset: the letters of the first path component
/// named like a drive's folder, `<kind><NN>_drive<NN>` (`test/indoor01_drive00/fov360/...`).
///
/// ```
/// use cylstereo::eval::report::kind_of;
/// assert_eq!(kind_of("indoor01_drive02/fov360/depth/000003.exr").as_deref(), Some("indoor"));
/// assert_eq!(kind_of("town03_drive04/x.exr").as_deref(), Some("town"));
/// assert_eq!(kind_of("photos/a.exr"), None);
/// ```
pub fn kind_of(file: &str) -> Option<String> {
    file.split(['/', '\\']).find_map(|c| {
        let (world, drive) = c.split_once("_drive")?;
        let letters = world.trim_end_matches(|ch: char| ch.is_ascii_digit());
        let ok = !letters.is_empty()
            && letters.len() < world.len()
            && letters.chars().all(|ch| ch.is_ascii_lowercase())
            && !drive.is_empty()
            && drive.chars().all(|ch| ch.is_ascii_digit());
        ok.then(|| letters.to_owned())
    })
}

/// The images of each world kind ([`kind_of`]) of `per_image`, in name order.
fn kind_groups(per_image: &[ImageEntry]) -> BTreeMap<String, Vec<&ImageEntry>> {
    let mut groups: BTreeMap<String, Vec<&ImageEntry>> = BTreeMap::new();
    for e in per_image {
        if let Some(k) = kind_of(&e.file) {
            groups.entry(k).or_default().push(e);
        }
    }
    groups
}

/// The distance sums of `images`, pooled.
fn pooled<'a>(images: impl IntoIterator<Item = &'a ImageEntry>) -> DistanceSums {
    let mut sums = DistanceSums::default();
    for e in images {
        sums.add(&e.result.by_distance);
    }
    sums
}

fn distance_by_kind(per_image: &[ImageEntry]) -> Vec<KindDistance> {
    let groups = kind_groups(per_image);
    let kinds = if groups.len() > 1 { groups.into_iter().collect() } else { Vec::new() };
    std::iter::once(("all".to_owned(), pooled(per_image)))
        .chain(kinds.into_iter().map(|(kind, images)| (kind, pooled(images))))
        .map(|(kind, sums)| KindDistance { kind, bins: sums.summaries() })
        .collect()
}

fn kind_means(per_image: &[ImageEntry]) -> Vec<KindMean> {
    kind_groups(per_image)
        .into_iter()
        .map(|(kind, images)| {
            let errors: Vec<DepthErrors> = images.iter().map(|e| e.result.errors).collect();
            KindMean { kind, images: images.len(), mean: mean_errors(&errors) }
        })
        .collect()
}

/// The pose evaluation of a folder.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseReport {
    /// Snippets evaluated.
    pub snippets: usize,
    /// Poses per snippet.
    pub snippet_length: usize,
    /// Mean ATE over snippets (ground-truth units, m).
    pub ate_mean: f64,
    /// Population standard deviation of the ATE over snippets.
    pub ate_std: f64,
    /// Per trajectory file.
    pub per_file: Vec<TrajectoryEntry>,
}

/// One trajectory's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrajectoryEntry {
    /// Relative path of the ground truth.
    pub file: String,
    /// Snippets it holds.
    pub snippets: usize,
    /// Mean ATE of its snippets.
    pub ate_mean: f64,
    /// Standard deviation of its snippets' ATE.
    pub ate_std: f64,
}

/// Evaluates every ground-truth depth map (`.exr`, recursively; only below a folder named
/// `within` when given) under `gt_dir` against the prediction of the same relative path under
/// `pred_dir` (`.exr`, or a 16-bit `.png`).
pub fn evaluate_depth_dirs(
    gt_dir: &Path,
    pred_dir: &Path,
    opts: &DepthEvalOptions,
    within: Option<&str>,
    budget: MemoryBudget,
) -> Result<DepthReport, EvalError> {
    let pairs = pair_files(gt_dir, pred_dir, &["exr"], &["exr", "png"], within)?;
    let per_image = pairs
        .par_iter()
        .map(|p| {
            let gt = read_depth(&p.gt, budget)?;
            let pred = read_depth(&p.pred, budget)?;
            let result = evaluate_depth(&gt, &pred, opts).map_err(|reason| EvalError::Depth {
                pred: p.pred.clone(),
                gt: p.gt.clone(),
                reason,
            })?;
            Ok(ImageEntry { file: p.name.to_string_lossy().into_owned(), result })
        })
        .collect::<Result<Vec<_>, EvalError>>()?;
    let all: Vec<DepthErrors> = per_image.iter().map(|e| e.result.errors).collect();
    Ok(DepthReport {
        images: per_image.len(),
        min_depth: opts.min_depth,
        max_depth: opts.max_depth,
        median_scaling: opts.median_scaling,
        band: opts.band.map(|b| b.to_string()),
        mean: mean_errors(&all),
        by_kind: kind_means(&per_image),
        by_distance: distance_by_kind(&per_image),
        per_image,
    })
}

/// Evaluates every ground-truth TUM trajectory (`.txt`, recursively) under `gt_dir` against the
/// prediction of the same relative path under `pred_dir`: the two must list the same frames
/// (equal counts, timestamps within [`MAX_TIME_DIFFERENCE`]); each is cut into overlapping
/// snippets of `snippet` poses.
pub fn evaluate_pose_dirs(gt_dir: &Path, pred_dir: &Path, snippet: usize) -> Result<PoseReport, EvalError> {
    if snippet < 2 {
        return Err(EvalError::Options(format!("snippet length {snippet} must be at least 2")));
    }
    let pairs = pair_files(gt_dir, pred_dir, &["txt"], &["txt"], None)?;
    let mut all = Vec::new();
    let mut per_file = Vec::with_capacity(pairs.len());
    for p in &pairs {
        let gt = read_tum(&p.gt)?;
        let pred = read_tum(&p.pred)?;
        let mismatch = |message: String| EvalError::PoseMismatch { pred: p.pred.clone(), gt: p.gt.clone(), message };
        if gt.len() != pred.len() {
            return Err(mismatch(format!("{} predicted poses for {} ground-truth poses", pred.len(), gt.len())));
        }
        if let Some((i, (g, q))) =
            gt.iter().zip(&pred).enumerate().find(|(_, (g, q))| (g.time - q.time).abs() > MAX_TIME_DIFFERENCE)
        {
            return Err(mismatch(format!(
                "pose {} is at t = {} s in the prediction but {} s in the ground truth",
                i + 1,
                q.time,
                g.time
            )));
        }
        if gt.len() < snippet {
            return Err(mismatch(format!("{} poses: fewer than one {snippet}-pose snippet", gt.len())));
        }
        let poses = |v: &[crate::camera::StampedPose]| v.iter().map(|s| s.pose).collect::<Vec<Pose>>();
        let ates = snippet_ates(&poses(&gt), &poses(&pred), snippet);
        let (m, s) = mean_std(&ates);
        per_file.push(TrajectoryEntry {
            file: p.name.to_string_lossy().into_owned(),
            snippets: ates.len(),
            ate_mean: m,
            ate_std: s,
        });
        all.extend(ates);
    }
    let (ate_mean, ate_std) = mean_std(&all);
    Ok(PoseReport { snippets: all.len(), snippet_length: snippet, ate_mean, ate_std, per_file })
}

impl DepthReport {
    /// The means as a table, SfMLearner's column order.
    pub fn table(&self) -> String {
        let m = &self.mean;
        let mut s = format!(
            "depth: {} images, caps {}..{} m, {}{}\n",
            self.images,
            self.min_depth,
            self.max_depth,
            if self.median_scaling { "per-image median scaling" } else { "no scaling" },
            self.band.as_ref().map(|b| format!(", rows at {b}")).unwrap_or_default()
        );
        let _ = writeln!(
            s,
            "{:<12}{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}",
            "", "abs_rel", "sq_rel", "rmse", "rmse_log", "a1", "a2", "a3"
        );
        let row = |s: &mut String, label: &str, m: &DepthErrors| {
            let _ = writeln!(
                s,
                "{label:<12}{:>10.4}{:>10.4}{:>10.4}{:>10.4}{:>10.4}{:>10.4}{:>10.4}",
                m.abs_rel, m.sq_rel, m.rmse, m.rmse_log, m.a1, m.a2, m.a3
            );
        };
        row(&mut s, "all", m);
        if self.by_kind.len() > 1 {
            for k in &self.by_kind {
                row(&mut s, &format!("{} ({})", k.kind, k.images), &k.mean);
            }
        }
        s
    }

    /// [`Self::by_distance`] as a table: per group and range, the share of pixels, abs_rel,
    /// δ<1.25 and the bias (geometric mean of prediction / truth; < 1: too near).
    pub fn distance_table(&self) -> String {
        let mut s = String::from("by ground-truth distance (pixels pooled over images)\n");
        let _ = writeln!(s, "{:<12}{:>10}{:>10}{:>10}{:>10}{:>10}", "", "range (m)", "share", "abs_rel", "a1", "bias");
        for k in &self.by_distance {
            for b in &k.bins {
                let range = if b.to.is_finite() { format!("{}-{}", b.from, b.to) } else { format!("{}+", b.from) };
                let _ = writeln!(
                    s,
                    "{:<12}{range:>10}{:>10.4}{:>10.4}{:>10.4}{:>10.4}",
                    k.kind, b.share, b.abs_rel, b.a1, b.bias
                );
            }
        }
        s
    }
}

impl PoseReport {
    /// The ATE as a table, per file and overall.
    pub fn table(&self) -> String {
        let mut s = format!("pose: {} snippets of {} frames\n", self.snippets, self.snippet_length);
        let width = self.per_file.iter().map(|f| f.file.len()).max().unwrap_or(4).max(4);
        let _ = writeln!(s, "{:<width$}{:>10}{:>12}{:>12}", "file", "snippets", "ATE mean", "ATE std");
        for f in &self.per_file {
            let _ = writeln!(s, "{:<width$}{:>10}{:>12.4}{:>12.4}", f.file, f.snippets, f.ate_mean, f.ate_std);
        }
        let _ = writeln!(s, "{:<width$}{:>10}{:>12.4}{:>12.4}", "all", self.snippets, self.ate_mean, self.ate_std);
        s
    }
}
