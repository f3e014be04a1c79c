//! The depth network: a cylindrical DispNet with wrap padding.
//!
//! - [`wrap`]: horizontal wrap padding and [`WrapConv2d`]; [`im2col`]: convolution as one
//!   matrix product for small layers;
//! - [`upconv`]: wrap-aware 2× transposed convolution [`WrapUpConv2d`];
//! - [`upsample`]: wrap-aware 2× bilinear upsampling of disparities;
//! - [`model`]: the network ([`DispNet`], [`DispNetConfig`]);
//! - [`cpu`]: the CPU inference engine ([`CpuDispNet`]: packed weights, fused padding and
//!   activations);
//! - [`weights`]: safetensors weight files with metadata;
//! - [`widen`](mod@widen): a trained network widened to more channels computing the same function;
//! - [`average`](mod@average): the parameter-wise mean of snapshots of one training run;
//! - [`guided`]: joint bilateral (image-guided) upsampling of disparity to any panorama camera;
//! - [`mirror`]: disparity averaged with that of the mirror image (θ → −θ);
//! - [`infer`]: panorama in, relative depth out; [`device`]: CPU (flex) or GPU (wgpu);
//! - [`plane`]: the ground and ceiling planes fitted to depth (RANSAC);
//! - [`sphere`]: depth over the whole sphere, the ground and ceiling planes beyond the band;
//! - [`source`]: weights from a file or compiled into the binary;
//! - [`profile`]: per-operation time of a forward pass (benchmarks).

pub mod average;
pub mod cpu;
pub mod device;
pub mod guided;
pub mod im2col;
pub mod infer;
pub mod mirror;
pub mod model;
pub mod plane;
pub mod profile;
pub mod source;
pub mod sphere;
pub mod upconv;
pub mod upsample;
pub mod weights;
pub mod widen;
pub mod wrap;

pub use average::{AverageError, average};
pub use cpu::{CpuDispNet, FeatureMap};
pub use device::{DeviceChoice, NoGpuSupport};
pub use guided::{GuidedConfig, guided_upsample};
pub use infer::{
    DepthEstimate, InferError, InferOptions, InferenceNet, OutputCamera, estimate_depth, image_to_map, map_to_tensor,
};
pub use mirror::mirror_average;
pub use model::{ARCHITECTURE, DispNet, DispNetConfig, Disparities, SCALES, TOTAL_STRIDE, check_input_size};
pub use plane::{MAX_GROUND_TILT_DEG, PlaneFit, PlaneSearch, PlaneSide, fit_plane, fit_plane_along};
pub use profile::{OPS, Op, OpProfile};
pub use source::{BUNDLED, BundledModel, NoWeights, WeightsSource};
pub use sphere::{FillError, SKY_RATIO, SpherePlanes, WALL_TOP_DEG, Walls, fill_beyond_band, fill_with};
pub use upconv::{WrapUpConv2d, WrapUpConv2dConfig};
pub use upsample::upsample2x;
pub use weights::{
    FORMAT_VERSION, WeightsError, WeightsInfo, load_weights, load_weights_bytes, read_weights_info, save_weights,
    weights_to_bytes,
};
pub use widen::{WidenError, widen};
pub use wrap::{WrapConv2d, WrapConv2dConfig, wrap_pad_w, wrap_padding};
