//! SfMLearner's PoseExpNet on the cylinder: every convolution wraps horizontally like the depth
//! network's ([`crate::depth::WrapConv2d`]).
//!
//! Input: the target and its `N` sources stacked on channels, `[B, 3(1+N), H, W]` in `[0, 1]`
//! (mapped to `[−1, 1]`). Pose: seven stride-2 convolutions (channels
//! `16, 32, 64, 128, 256, 256, 256`, kernels `7, 5, 3, 3, 3, 3, 3`, ReLU), a 1×1 convolution to
//! `6N`, the spatial mean, ×[`POSE_SCALE`] → per source `[tx, ty, tz, rx, ry, rz]` (target→source).
//! Explainability (optional): up-convolutions from the fifth stage (channels
//! `256, 128, 64, 32, 16`), with sigmoid mask heads of `N` channels at scales 1/8, 1/4, 1/2, 1.

use crate::depth::{WrapConv2d, WrapConv2dConfig, WrapUpConv2d, WrapUpConv2dConfig};
use burn::module::Module;
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Tensor};

/// SfMLearner's scaling of the raw pose output, keeping initial motions small.
pub const POSE_SCALE: f64 = 0.01;
/// Encoder channels.
const CHANNELS: [usize; 7] = [16, 32, 64, 128, 256, 256, 256];
/// Encoder kernels.
const KERNELS: [usize; 7] = [7, 5, 3, 3, 3, 3, 3];
/// Explainability decoder channels (from the fifth encoder stage up).
const UP_CHANNELS: [usize; 5] = [256, 128, 64, 32, 16];
/// Kernel of the mask heads.
const HEAD_KERNEL: usize = 3;

/// PoseExpNet hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PoseNetConfig {
    /// Number of source frames `N`.
    pub sources: usize,
    /// Predict explainability masks.
    pub explainability: bool,
    /// Wrap padding (`false` = zero padding, the ablation).
    pub wrap: bool,
}

impl Default for PoseNetConfig {
    /// Two sources (3-frame samples), no masks, wrapping.
    fn default() -> Self {
        Self { sources: 2, explainability: false, wrap: true }
    }
}

/// The explainability decoder.
#[derive(Module, Debug)]
pub struct ExpDecoder {
    /// Up-convolutions, coarsest first.
    pub up: Vec<WrapUpConv2d>,
    /// Mask heads at scales 1/8, 1/4, 1/2, 1.
    pub heads: Vec<WrapConv2d>,
}

/// The pose (and explainability) network.
#[derive(Module, Debug)]
pub struct PoseExpNet {
    /// Seven stride-2 stages.
    pub convs: Vec<WrapConv2d>,
    /// 1×1 pose head.
    pub pose: WrapConv2d,
    /// Optional mask decoder.
    pub exp: Option<ExpDecoder>,
    /// Number of sources.
    pub sources: usize,
}

/// Pose net outputs.
#[derive(Debug, Clone)]
pub struct PoseOutput {
    /// Per source, `[B, 6]`.
    pub poses: Vec<Tensor<2>>,
    /// Masks `[B, N, H/2^s, W/2^s]`, finest first, when the decoder exists.
    pub masks: Option<Vec<Tensor<4>>>,
}

impl PoseNetConfig {
    /// A randomly initialised network on `device`.
    pub fn init(&self, device: &Device) -> PoseExpNet {
        let wrap = self.wrap;
        let mut c_in = 3 * (1 + self.sources);
        let convs = CHANNELS
            .iter()
            .zip(KERNELS)
            .map(|(&c, k)| {
                let layer = WrapConv2dConfig::new([c_in, c], k, wrap).with_stride(2).init(device);
                c_in = c;
                layer
            })
            .collect();
        let pose = WrapConv2dConfig::new([CHANNELS[6], 6 * self.sources], 1, wrap).init(device);
        let exp = self.explainability.then(|| {
            let mut c_in = CHANNELS[4];
            let up = UP_CHANNELS
                .iter()
                .map(|&c| {
                    let layer = WrapUpConv2dConfig { channels: [c_in, c], wrap }.init(device);
                    c_in = c;
                    layer
                })
                .collect();
            let heads = UP_CHANNELS[1..]
                .iter()
                .map(|&c| WrapConv2dConfig::new([c, self.sources], HEAD_KERNEL, wrap).init(device))
                .collect();
            ExpDecoder { up, heads }
        });
        PoseExpNet { convs, pose, exp, sources: self.sources }
    }
}

impl PoseExpNet {
    /// Runs on the target `[B, 3, H, W]` and sources (each `[B, 3, H, W]`, in `[0, 1]`); `W` must
    /// be a multiple of 128 (seven stride-2 wrap convolutions).
    pub fn forward(&self, target: Tensor<4>, sources: &[Tensor<4>]) -> PoseOutput {
        let [b, _, h, _] = target.dims();
        let mut parts = vec![target];
        parts.extend(sources.iter().cloned());
        let mut x = Tensor::cat(parts, 1) * 2.0 - 1.0;
        let mut fifth = None;
        for (i, conv) in self.convs.iter().enumerate() {
            x = relu(conv.forward(x));
            if i == 4 {
                fifth = Some(x.clone());
            }
        }
        let p = self.pose.forward(x).mean_dims(&[2, 3]).reshape([b, self.sources, 6]) * POSE_SCALE;
        let poses = (0..self.sources).map(|i| p.clone().narrow(1, i, 1).reshape([b, 6])).collect();
        let masks = self.exp.as_ref().map(|exp| {
            let mut y = fifth.expect("seven stages");
            let mut masks = Vec::with_capacity(exp.heads.len());
            for (k, up) in exp.up.iter().enumerate() {
                // Stage k brings the map to scale 1/2^(4−k); rows cropped to ⌈H/2^(4−k)⌉.
                let rows = h.div_ceil(1 << (4 - k));
                y = relu(up.forward(y)).narrow(2, 0, rows);
                if k >= 1 {
                    masks.push(sigmoid(exp.heads[k - 1].forward(y.clone())));
                }
            }
            masks.reverse();
            masks
        });
        PoseOutput { poses, masks }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    #[test]
    fn outputs_small_poses_and_masks_at_four_scales() {
        let dev = Device::flex();
        let net = PoseNetConfig { explainability: true, ..Default::default() }.init(&dev);
        let img = || Tensor::<4>::random([2, 3, 16, 128], Distribution::Uniform(0.0, 1.0), &dev);
        let out = net.forward(img(), &[img(), img()]);
        assert_eq!(out.poses.len(), 2);
        assert_eq!(out.poses[0].dims(), [2, 6]);
        assert!(out.poses[1].clone().abs().max().into_scalar::<f32>() < 0.1);
        let masks = out.masks.unwrap();
        for (s, m) in masks.iter().enumerate() {
            assert_eq!(m.dims(), [2, 2, 16 >> s, 128 >> s]);
        }
    }

    /// With wrap padding, rolling all inputs by 128 columns (the total stride) leaves the pose
    /// unchanged.
    #[test]
    fn pose_is_invariant_to_rolls_by_the_total_stride() {
        let dev = Device::flex();
        let net = PoseNetConfig::default().init(&dev);
        let imgs: Vec<Tensor<4>> =
            (0..3).map(|_| Tensor::<4>::random([1, 3, 8, 256], Distribution::Uniform(0.0, 1.0), &dev)).collect();
        let a = net.forward(imgs[0].clone(), &imgs[1..]).poses[0].clone();
        let rolled: Vec<Tensor<4>> = imgs.iter().map(|t| t.clone().roll_dim(128, 3)).collect();
        let b = net.forward(rolled[0].clone(), &rolled[1..]).poses[0].clone();
        let diff = (a - b).abs().max().into_scalar::<f32>();
        assert!(diff < 1e-5, "{diff}");
    }
}
