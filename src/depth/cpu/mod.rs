//! The CPU inference engine: [`CpuDispNet`] runs a trained [`super::DispNet`] without burn.
//!
//! burn's flex backend trains the network (it needs autodiff); for inference its generic
//! convolution re-lays out the weights on every call, and the wrap padding, skip concatenation
//! and activations are separate passes over memory. This engine packs the weights once and
//! fuses all of that into the convolution: padding is read on the fly while gathering patches
//! ([`conv`]), skip connections are read in place, bias and activation are applied to each
//! output tile while it is in cache, and the up-convolution runs as four parity convolutions
//! without inserted zeros ([`upconv`]). `benches/depth.rs` compares it with burn and
//! onnxruntime; unit tests check it against burn's network to 1e-4 and for roll equivariance.
//!
//! - [`map`]: the `[C, H, W]` [`FeatureMap`];
//! - [`conv`]: tap convolution ([`TapConv`]) with wrap/zero padding and fused epilogue;
//! - [`upconv`]: the 2× up-convolution by output parity ([`ParityUpConv`]);
//! - [`upsample`]: wrap-aware 2× bilinear upsampling;
//! - [`net`]: the network ([`CpuDispNet`]).

pub mod conv;
pub mod map;
pub mod net;
pub mod upconv;
pub mod upsample;

pub use conv::{Epilogue, TapConv};
pub use map::FeatureMap;
pub use net::CpuDispNet;
pub use upconv::ParityUpConv;

/// `n` reproducible test values in `[−1, 1)`.
#[cfg(test)]
pub(crate) fn test_values(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = crate::rng::Rng::new(seed);
    (0..n).map(|_| rng.range(-1.0, 1.0) as f32).collect()
}
