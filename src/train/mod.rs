//! Self-supervised training of the depth network on cylindrical panoramic video: SfMLearner
//! (Zhou et al. 2017) on the cylinder, with Monodepth2's refinements behind options.
//!
//! A target frame's disparity (the [depth network](crate::depth::DispNet)) and the target→source
//! motions ([`pose_net::PoseExpNet`]) warp the neighbouring frames into the target; the
//! photometric error of that view synthesis, plus smoothness, is minimised with Adam. On
//! synthetic data the target's ground-truth depth can supervise instead or as well.
//!
//! - The warp: [`cyl`] (tensor forms of [`crate::camera::Cylinder`]'s formulas), [`view`] (a
//!   full cylinder or field-of-view crop at network resolution), [`pose_vec`]
//!   (6-vector → rigid transform), [`sample`] (bilinear sampling that wraps horizontally and
//!   masks rows outside the band), [`warp`] (the inverse warp).
//! - The objective: [`photometric`] (L1, SSIM mix via [`ssim`]), [`smooth`], [`explain`],
//!   [`shift`] (wrapped neighbourhoods), [`loss`] (four scales, min-reprojection, auto-mask),
//!   [`gt`] (optional ground-truth supervision: the scale-invariant log loss).
//! - The networks and the step: [`pose_net`], [`models`], [`step`].
//! - The run: [`config`], [`data`] (the dataset layout), [`order`] (deterministic sample order),
//!   [`prefetch`] (loader threads), [`augment`] (optional per-sample augmentation),
//!   [`checkpoint`], [`log`] (JSONL), [`validate`] (depth metrics), [`run`] (the loop),
//!   [`predict`] (a run's depth and trajectories on a split, for `cylstereo eval`).
//! - Data preparation: [`video`] (`prepare-video`), `toy` (feature `testkit`: an analytic scene with exact depth
//!   for tests and benchmarks).

pub mod augment;
pub mod checkpoint;
pub mod config;
pub mod cyl;
pub mod data;
pub mod explain;
pub mod gt;
pub mod log;
pub mod loss;
pub mod models;
pub mod order;
pub mod photometric;
pub mod pose_net;
pub mod pose_vec;
pub mod predict;
pub mod prefetch;
pub mod run;
pub mod sample;
pub mod shift;
pub mod smooth;
pub mod ssim;
pub mod step;
#[cfg(any(test, feature = "testkit"))]
pub mod toy;
pub mod validate;
pub mod video;
pub mod view;
pub mod warp;
