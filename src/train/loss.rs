//! The training objective over four scales.
//!
//! At scale `s` (disparity `D_s` at `1/2^s` resolution, images area-downsampled to match), for
//! each source `i`: warp it into the target with depth `1/D_s` ([`super::warp`]) and take the
//! per-pixel error `e_i` ([`super::photometric`]), optionally weighted by the explainability mask
//! `E_i`. The photometric term is
//! - default: `mean_i Σ(e_i·v_i) / Σ v_i` over the valid pixels `v_i` of each source;
//! - `min_reprojection` (Monodepth2): `Σ(min_i e_i · v) / Σ v`, the minimum over the valid
//!   sources and `v` = valid in at least one;
//! - `auto_mask` (Monodepth2) additionally keeps only pixels whose warped error beats the error
//!   of the unwarped source (`e_i < e_i^id`; with `min_reprojection`, `min e < min e^id`), which
//!   drops static scenes and objects moving with the camera.
//!
//! `total = (1/S) Σ_s [photo_s + λ_m·smooth_s / 2^s + λ_e·explain_s]` ([`super::smooth`],
//! [`super::explain`]); the `1/2^s` weighting of the smoothness is SfMLearner's.
//!
//! With [`Supervision::Gt`] the objective is instead `λ_gt·(1/S) Σ_s L_s`, the scale-invariant
//! log loss against the target's ground-truth depth ([`super::gt`]); with [`Supervision::Both`]
//! that term is added to the self-supervised total above.

use super::explain::explain_reg;
use super::gt::{GtPyramid, gt_loss};
use super::photometric::photo_error;
use super::smooth::{SmoothKind, smoothness};
use super::view::CylView;
use super::warp::CylWarp;
use burn::tensor::module::avg_pool2d;
use burn::tensor::ops::AvgPoolOptions;
use burn::tensor::{Bool, Device, Tensor};

/// Number of scales of the objective (the depth network's four disparity outputs).
pub const NUM_SCALES: usize = 4;

/// Error given to invalid warps before the per-pixel minimum so a valid source always wins; far
/// above any photometric error (≤ 1 for images in `[0, 1]`).
const INVALID_ERROR: f64 = 1e3;

/// What the depth network learns from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Supervision {
    /// Self-supervised: view synthesis only (SfMLearner).
    #[default]
    None,
    /// Ground-truth depth only ([`super::gt`]); the pose network is not run.
    Gt,
    /// The self-supervised objective plus the ground-truth term.
    Both,
}

impl Supervision {
    /// True when the view-synthesis objective (and so the pose network) is used.
    pub fn photometric(self) -> bool {
        self != Self::Gt
    }

    /// True when the ground-truth term is used.
    pub fn ground_truth(self) -> bool {
        self != Self::None
    }
}

/// Default weight `λ_gt` of the ground-truth term.
pub const DEFAULT_GT_WEIGHT: f64 = 1.0;

fn default_gt_weight() -> f64 {
    DEFAULT_GT_WEIGHT
}

/// Objective options.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LossConfig {
    /// Mix SSIM into the photometric error (`α = 0.85`); plain L1 otherwise.
    pub ssim: bool,
    /// Smoothness term.
    pub smooth: SmoothKind,
    /// Smoothness weight `λ_m`.
    pub smooth_weight: f64,
    /// Explainability regulariser weight `λ_e` (used when the pose net predicts masks).
    pub explain_weight: f64,
    /// Monodepth2's per-pixel minimum reprojection over sources.
    pub min_reprojection: bool,
    /// Monodepth2's auto-masking of pixels the warp does not improve.
    pub auto_mask: bool,
    /// Wrap the warp's neighbourhoods (SSIM, smoothness) across the seam.
    pub wrap: bool,
    /// Ground-truth supervision (absent in checkpoints written before it existed: none).
    #[serde(default)]
    pub supervision: Supervision,
    /// Weight `λ_gt` of the ground-truth term.
    #[serde(default = "default_gt_weight")]
    pub gt_weight: f64,
    /// Depth (m) the ground-truth term takes for sky pixels (NaN in a synthetic dataset's
    /// depth), so the network is told the sky is far; `None` (and in checkpoints written before
    /// it existed): the sky is not supervised. Below [`super::gt::GT_MAX_DEPTH`] to count.
    #[serde(default)]
    pub sky_depth: Option<f32>,
}

impl Default for LossConfig {
    /// The paper's setting: L1, second-order smoothness with `λ_m = 0.2`, `λ_e = 0.2`, wrap on,
    /// self-supervised.
    fn default() -> Self {
        Self {
            ssim: false,
            smooth: SmoothKind::SecondOrder,
            smooth_weight: 0.2,
            explain_weight: 0.2,
            min_reprojection: false,
            auto_mask: false,
            wrap: true,
            supervision: Supervision::None,
            gt_weight: DEFAULT_GT_WEIGHT,
            sky_depth: None,
        }
    }
}

/// Network outputs for one batch.
#[derive(Debug, Clone)]
pub struct Predictions {
    /// Target disparities, finest first, `[B, 1, ⌈H/2^s⌉, W/2^s]`.
    pub disps: Vec<Tensor<4>>,
    /// Target→source pose vectors, one `[B, 6]` per source.
    pub poses: Vec<Tensor<2>>,
    /// Explainability masks per scale, `[B, N, h_s, w_s]`, when predicted.
    pub masks: Option<Vec<Tensor<4>>>,
}

/// The objective and its parts (scalars, averaged over scales).
#[derive(Debug, Clone)]
pub struct LossParts {
    /// What is minimised.
    pub total: Tensor<1>,
    /// Photometric term.
    pub photometric: Tensor<1>,
    /// Smoothness term (before `λ_m`).
    pub smooth: Tensor<1>,
    /// Explainability term (before `λ_e`; 0 without masks).
    pub explain: Tensor<1>,
    /// Ground-truth term (before `λ_gt`), with ground-truth supervision.
    pub gt: Option<Tensor<1>>,
}

impl LossParts {
    /// All parts zero (the self-supervised parts of a [`Supervision::Gt`] objective).
    pub fn zero(device: &Device) -> Self {
        let zero = || Tensor::<1>::zeros([1], device);
        Self { total: zero(), photometric: zero(), smooth: zero(), explain: zero(), gt: None }
    }
}

/// The objective for one image size: the warps of all scales, built once.
#[derive(Debug, Clone)]
pub struct Objective {
    config: LossConfig,
    warps: Vec<CylWarp>,
}

/// Halves width and height (rounding up) by 2×2 averaging; partial windows average what they
/// cover.
pub fn downsample2(x: Tensor<4>) -> Tensor<4> {
    avg_pool2d(x, AvgPoolOptions::new([2, 2]).with_ceil_mode(true).with_count_include_pad(false))
}

fn masked_mean(e: Tensor<4>, valid: Tensor<4>) -> Tensor<1> {
    (e * valid.clone()).sum() / valid.sum().clamp_min(1.0)
}

impl Objective {
    /// The objective on `view` at full network resolution (`w` divisible by `2^(S−1)`).
    pub fn new(config: LossConfig, view: CylView, device: &Device) -> Self {
        let warps = (0..NUM_SCALES).map(|s| CylWarp::new(view.scaled(s), device)).collect();
        Self { config, warps }
    }

    /// The options.
    pub fn config(&self) -> &LossConfig {
        &self.config
    }

    /// The objective of `pred` for `target` and `sources` (`[B, 3, H, W]` in `[0, 1]`).
    pub fn compute(&self, target: Tensor<4>, sources: &[Tensor<4>], pred: &Predictions) -> LossParts {
        let cfg = &self.config;
        let device = target.device();
        let zero = || Tensor::<1>::zeros([1], &device);
        let (mut photo, mut smooth, mut explain) = (zero(), zero(), zero());
        let mut tgt = target;
        let mut srcs: Vec<Tensor<4>> = sources.to_vec();
        for (s, warp) in self.warps.iter().enumerate() {
            if s > 0 {
                tgt = downsample2(tgt);
                srcs = srcs.into_iter().map(downsample2).collect();
            }
            let disp = pred.disps[s].clone();
            let depth = disp.clone().recip();
            let mut errors = Vec::with_capacity(srcs.len());
            let mut valids = Vec::with_capacity(srcs.len());
            let mut identity = Vec::with_capacity(srcs.len());
            for (i, src) in srcs.iter().enumerate() {
                let w = warp.warp(src.clone(), depth.clone(), pred.poses[i].clone());
                let mut e = photo_error(w.image, tgt.clone(), cfg.ssim, cfg.wrap);
                if let Some(masks) = &pred.masks {
                    e = e * masks[s].clone().narrow(1, i, 1);
                }
                if cfg.auto_mask {
                    identity.push(photo_error(src.clone(), tgt.clone(), cfg.ssim, cfg.wrap));
                }
                errors.push(e);
                valids.push(w.valid);
            }
            photo = photo + self.photometric(errors, valids, identity);
            smooth = smooth + smoothness(cfg.smooth, disp, tgt.clone(), cfg.wrap) / f64::from(1u32 << s);
            if let Some(masks) = &pred.masks {
                explain = explain + explain_reg(masks[s].clone());
            }
        }
        let n = NUM_SCALES as f64;
        let (photo, smooth, explain) = (photo / n, smooth / n, explain / n);
        let total = photo.clone() + smooth.clone() * cfg.smooth_weight + explain.clone() * cfg.explain_weight;
        LossParts { total, photometric: photo, smooth, explain, gt: None }
    }

    /// `parts` with the ground-truth term of `disps` against `gt` added (`λ_gt`-weighted to the
    /// total, [`super::gt::gt_loss`]).
    pub fn add_ground_truth(&self, mut parts: LossParts, disps: &[Tensor<4>], gt: &GtPyramid) -> LossParts {
        let term = gt_loss(disps, gt);
        parts.total = parts.total + term.clone() * self.config.gt_weight;
        parts.gt = Some(term);
        parts
    }

    /// The photometric term of one scale from per-source errors, valid masks and (with
    /// auto-masking) identity errors.
    fn photometric(&self, errors: Vec<Tensor<4>>, valids: Vec<Tensor<4>>, identity: Vec<Tensor<4>>) -> Tensor<1> {
        let cfg = &self.config;
        if cfg.min_reprojection {
            let penalised: Vec<Tensor<4>> = errors
                .into_iter()
                .zip(&valids)
                .map(|(e, v)| e * v.clone() + (v.clone().neg() + 1.0) * INVALID_ERROR)
                .collect();
            let min = Tensor::cat(penalised, 1).min_dim(1);
            let mut valid = Tensor::cat(valids, 1).max_dim(1);
            if cfg.auto_mask {
                let id_min = Tensor::cat(identity, 1).min_dim(1);
                valid = valid * keep(min.clone().lower(id_min));
            }
            return masked_mean(min, valid);
        }
        let n = errors.len() as f64;
        let mut total: Option<Tensor<1>> = None;
        for (i, (e, mut v)) in errors.into_iter().zip(valids).enumerate() {
            if cfg.auto_mask {
                v = v * keep(e.clone().lower(identity[i].clone()));
            }
            let term = masked_mean(e, v);
            total = Some(match total {
                Some(t) => t + term,
                None => term,
            });
        }
        total.expect("at least one source") / n
    }
}

/// A boolean mask as a constant float weight (no gradient through the comparison).
fn keep(mask: Tensor<4, Bool>) -> Tensor<4> {
    mask.float().detach()
}

#[cfg(test)]
mod tests {
    use super::super::pose_vec::{pose_to_vec, pose_vecs};
    use super::super::toy::ToyRoom;
    use super::*;
    use crate::camera::{Cylinder, Pose};
    use burn::tensor::TensorData;
    use glam::DVec3;

    /// Photometric L1 loss of the warp as a function of depth and pose, over the pixels
    /// `valid` (the validity mask is a step function, so it is held fixed for the comparison).
    fn warp_loss(
        warp: &CylWarp,
        src: &Tensor<4>,
        tgt: &Tensor<4>,
        depth: Tensor<4>,
        pose: Tensor<2>,
        valid: &Tensor<4>,
    ) -> Tensor<1> {
        let w = warp.warp(src.clone(), depth, pose);
        masked_mean(photo_error(w.image, tgt.clone(), false, true), valid.clone())
    }

    /// Autodiff gradients w.r.t. depth (along a random direction) and every pose component match
    /// central finite differences.
    #[test]
    fn warp_loss_gradient_matches_finite_differences() {
        let dev = Device::flex().autodiff();
        let (w, h) = (64usize, 16usize);
        let cyl = Cylinder::new(w as u32, h as u32, 1.0).unwrap();
        let room = ToyRoom::default();
        let t_pose = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, DVec3::ZERO);
        let s_pose = Pose::from_yaw_pitch_roll(0.1, 0.0, 0.0, DVec3::new(0.3, 0.0, 0.4));
        let t = room.render(&cyl, &t_pose);
        let s = room.render(&cyl, &s_pose);
        let img = |v: Vec<f32>| Tensor::<4>::from_data(TensorData::new(v, [1, 3, h, w]), &dev);
        let (src, tgt) = (img(s.rgb), img(t.rgb));
        // A wrong depth (×1.3) and pose (off by a few cm / mrad) so the loss has slope.
        let depth0: Vec<f32> = t.depth.iter().map(|d| d * 1.3).collect();
        let mut pose0 = pose_to_vec(&t_pose.relative_to(&s_pose));
        for (p, d) in pose0.iter_mut().zip([0.05, -0.03, 0.04, 0.02, -0.03, 0.01]) {
            *p += d;
        }
        let dir: Vec<f32> = (0..w * h).map(|i| ((i * 7919) % 13) as f32 / 13.0 - 0.5).collect();
        let warp = CylWarp::new(CylView::full(cyl), &dev);
        let dtensor = |v: &[f32]| Tensor::<4>::from_data(TensorData::new(v.to_vec(), [1, 1, h, w]), &dev);

        let depth = dtensor(&depth0).require_grad();
        let pose = pose_vecs(&[pose0], &dev).require_grad();
        let valid = warp.warp(src.clone(), depth.clone(), pose.clone()).valid.detach();
        let grads = warp_loss(&warp, &src, &tgt, depth.clone(), pose.clone(), &valid).backward();
        let gd = depth.grad(&grads).unwrap().into_data().try_to_vec::<f32>().unwrap();
        let gp = pose.grad(&grads).unwrap().into_data().try_to_vec::<f32>().unwrap();
        let loss_at = |dv: &[f32], pv: [f32; 6]| {
            warp_loss(&warp, &src, &tgt, dtensor(dv), pose_vecs(&[pv], &dev), &valid).into_scalar::<f32>() as f64
        };
        let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs());

        let eps = 1e-2f32;
        let plus: Vec<f32> = depth0.iter().zip(&dir).map(|(d, v)| d + eps * v).collect();
        let minus: Vec<f32> = depth0.iter().zip(&dir).map(|(d, v)| d - eps * v).collect();
        let fd = (loss_at(&plus, pose0) - loss_at(&minus, pose0)) / (2.0 * f64::from(eps));
        let an: f64 = gd.iter().zip(&dir).map(|(g, v)| f64::from(g * v)).sum();
        assert!(rel(fd, an) < 1e-2, "depth: fd {fd} vs autodiff {an}");

        // Bilinear sampling is piecewise linear, so central differences carry an O(eps) error
        // from the kinks they straddle: keep the step small (f32 still resolves it).
        let eps = 2.5e-4f32;
        for k in 0..6 {
            let (mut p, mut m) = (pose0, pose0);
            p[k] += eps;
            m[k] -= eps;
            let fd = (loss_at(&depth0, p) - loss_at(&depth0, m)) / (2.0 * f64::from(eps));
            assert!(rel(fd, f64::from(gp[k])) < 1e-2, "pose[{k}]: fd {fd} vs autodiff {}", gp[k]);
        }
    }
}
