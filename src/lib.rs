//! # cylstereo
//!
//! Turns one monocular 360° panorama into stereo VR content. The modules are the pipeline:
//! [`camera`] (projections) → [`pano`] (I/O, resampling) → [`mesh`] → [`render`] →
//! [`export`], with [`io`] for atomic outputs and memory budgets and [`rng`] for deterministic
//! randomness; [`Converter`] ([`pipeline`]) runs the whole job. [`depth`] is the learned depth
//! network (a cylindrical DispNet), trained by [`train`].
//! [`synth`] renders synthetic panoramic driving video with ground truth, and [`eval`]
//! scores predicted depth and poses against it with the paper's (SfMLearner's) metrics.
//!
//! Conventions (camera frame X right, Y down, Z forward; cylindrical `θ, h, d`) are documented in
//! [`camera`].

#![warn(missing_docs)]

pub mod batch;
pub mod camera;
pub mod dataset;
pub mod depth;
pub mod error;
pub mod eval;
pub mod export;
pub mod io;
pub mod mesh;
pub mod pano;
pub mod pipeline;
pub mod render;
pub mod rng;
pub mod synth;
pub mod train;
pub mod video;
pub mod view;

pub use error::Error;
pub use pipeline::{Converter, PanoDepth, PanoScene, Progress, StereoOptions, StereoOutput, View};
