//! Self-supervised training of the depth network on cylindrical panoramic video (SfMLearner on
//! the cylinder).
//!
//! - [`cyl`], [`pose_vec`], [`sample`], [`warp`]: the differentiable cylindrical inverse warp;

pub mod cyl;
pub mod pose_vec;
pub mod sample;
pub mod warp;
pub mod explain;
pub mod loss;
pub mod photometric;
pub mod shift;
pub mod smooth;
pub mod ssim;
pub mod toy;
pub mod pose_net;
pub mod data;
pub mod order;
pub mod prefetch;
pub mod log;
pub mod models;
pub mod step;
pub mod checkpoint;
pub mod config;
pub mod run;
pub mod validate;
pub mod video;
