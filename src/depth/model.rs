//! DispNet (SfMLearner's `DispNetS`) on the cylinder: every convolution wraps horizontally.
//!
//! Encoder: seven stages of channels `32, 64, 128, 256, 512, 512, 512` × width, kernels
//! `7, 5, 3, 3, 3, 3, 3`, each a stride-2 then a stride-1 convolution with ReLU. Decoder: seven
//! stages, each a stride-2 [up-convolution](super::WrapUpConv2d) (channels
//! `512, 512, 256, 128, 64, 32, 16` × width, ReLU) concatenated with the encoder output of the
//! same resolution (and, in the last three, the 2× [upsampled](super::upsample2x) coarser
//! disparity), then a 3×3 convolution with ReLU. Disparity heads (3×3 convolution,
//! `10·sigmoid + 0.01`, so disparity ∈ (0.01, 10.01)) sit on the last four decoder stages:
//! scales 1/8, 1/4, 1/2 and 1 of the input. At width 1.0 it has 31 596 900 parameters.
//!
//! The input is sRGB in `[0, 1]`; [`DispNet::forward`] maps it to `[−1, 1]` first (SfMLearner's
//! normalisation). Width must be a multiple of [`TOTAL_STRIDE`] so that every stride-2 layer
//! sees an even width and the wrap maths of [`super::wrap`] holds; any height ≥ 1 works (the
//! decoder crops rows to the skip connection, as SfMLearner's `crop_like`).

use super::profile::{Op, OpProfile};
use super::upconv::{WrapUpConv2d, WrapUpConv2dConfig};
use super::upsample::upsample2x;
use super::wrap::{WrapConv2d, WrapConv2dConfig};
use burn::module::Module;
use burn::tensor::activation::{relu, sigmoid};
use burn::tensor::{Device, Tensor};

/// Encoder channels at width 1.0 (SfMLearner).
const ENCODER_CHANNELS: [usize; 7] = [32, 64, 128, 256, 512, 512, 512];
/// Encoder kernel sizes (SfMLearner).
const ENCODER_KERNELS: [usize; 7] = [7, 5, 3, 3, 3, 3, 3];
/// Decoder (up-convolution) channels at width 1.0, coarsest first (SfMLearner).
const DECODER_CHANNELS: [usize; 7] = [512, 512, 256, 128, 64, 32, 16];
/// Kernel of the decoder's `iconv` layers and the disparity heads.
const DECODER_KERNEL: usize = 3;
/// Decoder stages that end in a disparity head (the last four).
pub(crate) const FIRST_HEAD_STAGE: usize = 3;
/// Disparity = `ALPHA·sigmoid + BETA` (SfMLearner): bounded away from 0 so depth stays finite.
pub(crate) const ALPHA: f32 = 10.0;
/// See [`ALPHA`].
pub(crate) const BETA: f32 = 0.01;

/// Product of the encoder strides (`2⁷`): the input width must be a multiple of it, and rolls
/// by multiples of it commute with the network.
pub const TOTAL_STRIDE: usize = 128;
/// Downscale factor of each output of [`Disparities`], finest first.
pub const SCALES: [usize; 4] = [1, 2, 4, 8];

/// Architecture name stored in weight files.
pub const ARCHITECTURE: &str = "cylstereo-dispnet";

/// Hyper-parameters of a [`DispNet`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DispNetConfig {
    /// Channel multiplier (1.0 = SfMLearner, 31.6 M parameters; 0.25 ≈ 2 M).
    pub width: f64,
    /// Wrap padding (`false` = zero padding, the `--no-wrap` ablation).
    pub wrap: bool,
}

impl Default for DispNetConfig {
    fn default() -> Self {
        Self { width: 1.0, wrap: true }
    }
}

impl DispNetConfig {
    /// Width `width`, wrapping.
    pub fn new(width: f64) -> Self {
        Self { width, wrap: true }
    }

    /// The same configuration with wrap padding on or off.
    pub fn with_wrap(self, wrap: bool) -> Self {
        Self { wrap, ..self }
    }

    /// `channels · width`, rounded, at least 1.
    fn scaled(&self, channels: usize) -> usize {
        ((channels as f64 * self.width).round() as usize).max(1)
    }

    /// Builds a randomly initialised (untrained) network on `device`.
    ///
    /// # Panics
    /// If `width` is not finite and positive (validated by the weights loader and the CLI).
    pub fn init(&self, device: &Device) -> DispNet {
        assert!(self.width.is_finite() && self.width > 0.0, "width multiplier must be positive");
        let wrap = self.wrap;
        let enc = ENCODER_CHANNELS.map(|c| self.scaled(c));
        let dec = DECODER_CHANNELS.map(|c| self.scaled(c));
        let mut c_in = 3;
        let encoder = enc
            .iter()
            .zip(ENCODER_KERNELS)
            .map(|(&c, k)| {
                let stage = EncoderStage {
                    down: WrapConv2dConfig::new([c_in, c], k, wrap).with_stride(2).init(device),
                    conv: WrapConv2dConfig::new([c, c], k, wrap).init(device),
                };
                c_in = c;
                stage
            })
            .collect();
        let mut c_in = enc[6];
        let decoder = (0..7)
            .map(|d| {
                let skip = if d < 6 { enc[5 - d] } else { 0 };
                let disp = usize::from(d > FIRST_HEAD_STAGE);
                let stage = DecoderStage {
                    up: WrapUpConv2dConfig { channels: [c_in, dec[d]], wrap }.init(device),
                    iconv: WrapConv2dConfig::new([dec[d] + skip + disp, dec[d]], DECODER_KERNEL, wrap).init(device),
                };
                c_in = dec[d];
                stage
            })
            .collect();
        let heads = dec[FIRST_HEAD_STAGE..]
            .iter()
            .map(|&c| WrapConv2dConfig::new([c, 1], DECODER_KERNEL, wrap).init(device))
            .collect();
        DispNet { encoder, decoder, heads, wrap }
    }
}

/// One encoder stage: stride-2 then stride-1 convolution, both with ReLU.
#[derive(Module, Debug)]
pub struct EncoderStage {
    /// Stride-2 convolution.
    pub down: WrapConv2d,
    /// Stride-1 convolution.
    pub conv: WrapConv2d,
}

/// One decoder stage: up-convolution (ReLU), concatenation, 3×3 convolution (ReLU).
#[derive(Module, Debug)]
pub struct DecoderStage {
    /// 2× up-convolution.
    pub up: WrapUpConv2d,
    /// Convolution over `[up, skip, upsampled disparity]`.
    pub iconv: WrapConv2d,
}

/// Disparities at the four output scales, finest first (see [`SCALES`]); each `[N, 1, H/s, W/s]`
/// (rows rounded up), values in `(0.01, 10.01)`.
#[derive(Debug, Clone)]
pub struct Disparities(pub [Tensor<4>; 4]);

impl Disparities {
    /// The full-resolution disparity.
    pub fn finest(&self) -> &Tensor<4> {
        &self.0[0]
    }
}

/// The cylindrical DispNet. Build it with [`DispNetConfig::init`] or load it with
/// [`super::load_weights`].
#[derive(Module, Debug)]
pub struct DispNet {
    /// Seven encoder stages, finest first.
    pub encoder: Vec<EncoderStage>,
    /// Seven decoder stages, coarsest first.
    pub decoder: Vec<DecoderStage>,
    /// Disparity heads on the last four decoder stages (scales 1/8 … 1).
    pub heads: Vec<WrapConv2d>,
    /// Wrap padding on.
    pub wrap: bool,
}

impl DispNet {
    /// Runs the network on sRGB `[N, 3, H, W]` in `[0, 1]`.
    ///
    /// # Panics
    /// If the input does not have 3 channels or its width is not a positive multiple of
    /// [`TOTAL_STRIDE`] (check with [`check_input_size`] first).
    pub fn forward(&self, image: Tensor<4>) -> Disparities {
        self.forward_profiled(image, &mut OpProfile::disabled())
    }

    /// [`Self::forward`], charging each operation's time to `profile`.
    pub fn forward_profiled(&self, image: Tensor<4>, profile: &mut OpProfile) -> Disparities {
        let [_, c, h, w] = image.dims();
        assert_eq!(c, 3, "DispNet takes RGB input");
        assert!(check_input_size(w, h).is_ok(), "DispNet input width {w} is not a multiple of {TOTAL_STRIDE}");
        let mut x = profile.time(Op::Pointwise, || image * 2.0 - 1.0);
        let mut skips = Vec::with_capacity(self.encoder.len());
        for stage in &self.encoder {
            let y = stage.down.forward_profiled(x, profile);
            let y = profile.time(Op::Pointwise, || relu(y));
            let y = stage.conv.forward_profiled(y, profile);
            x = profile.time(Op::Pointwise, || relu(y));
            skips.push(x.clone());
        }
        let mut disps: Vec<Tensor<4>> = Vec::with_capacity(SCALES.len());
        for (d, stage) in self.decoder.iter().enumerate() {
            let rows = if d < 6 { skips[5 - d].dims()[2] } else { h };
            let up = stage.up.forward_profiled(x, profile);
            let mut parts = vec![profile.time(Op::Pointwise, || relu(up)).narrow(2, 0, rows)];
            if d < 6 {
                parts.push(skips[5 - d].clone());
            }
            if let Some(coarser) = disps.last() {
                let u = profile.time(Op::Upsample, || upsample2x(coarser.clone(), self.wrap));
                parts.push(u.narrow(2, 0, rows));
            }
            let cat = profile.time(Op::Concat, || Tensor::cat(parts, 1));
            let y = stage.iconv.forward_profiled(cat, profile);
            x = profile.time(Op::Pointwise, || relu(y));
            if d >= FIRST_HEAD_STAGE {
                let logits = self.heads[d - FIRST_HEAD_STAGE].forward_profiled(x.clone(), profile);
                disps.push(profile.time(Op::Pointwise, || sigmoid(logits) * ALPHA + BETA));
            }
        }
        let [d8, d4, d2, d1]: [Tensor<4>; 4] = disps.try_into().expect("four disparity heads");
        Disparities([d1, d2, d4, d8])
    }
}

/// The values of a weight tensor, row-major (the network's parameters are `f32`).
pub(crate) fn weight_values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().expect("f32 weights")
}

/// Input size requirement: width a positive multiple of [`TOTAL_STRIDE`], height ≥ 1.
pub fn check_input_size(width: usize, height: usize) -> Result<(), String> {
    if width == 0 || !width.is_multiple_of(TOTAL_STRIDE) || height == 0 {
        return Err(format!("network input {width}x{height}: width must be a positive multiple of {TOTAL_STRIDE}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Distribution;

    #[test]
    fn parameter_counts_match_sfmlearner() {
        let dev = Device::flex();
        assert_eq!(DispNetConfig::new(1.0).init(&dev).num_params(), 31_596_900);
        let quarter = DispNetConfig::new(0.25).init(&dev).num_params();
        assert!((1_900_000..2_100_000).contains(&quarter), "{quarter}");
    }

    #[test]
    fn outputs_four_scales_in_range() {
        let dev = Device::flex();
        let net = DispNetConfig::new(0.125).init(&dev);
        let x = Tensor::<4>::random([1, 3, 40, 256], Distribution::Uniform(0.0, 1.0), &dev);
        let out = net.forward(x);
        for (t, s) in out.0.iter().zip(SCALES) {
            assert_eq!(t.dims(), [1, 1, 40usize.div_ceil(s), 256 / s]);
            let v = t.clone().into_data().try_into_vec::<f32>().unwrap();
            assert!(v.iter().all(|&d| d > BETA && d < ALPHA + BETA + 1e-3));
        }
    }

    /// Largest `|f(roll_k x)[s] − roll_{k/s} f(x)[s]|` over the four scales, and the column of
    /// the finest scale where it is largest.
    fn roll_error(wrap: bool) -> (f32, usize) {
        let dev = Device::flex();
        let net = DispNetConfig::new(0.125).with_wrap(wrap).init(&dev);
        let (w, k) = (2 * TOTAL_STRIDE, TOTAL_STRIDE);
        let x = Tensor::<4>::random([1, 3, 24, w], Distribution::Uniform(0.0, 1.0), &dev);
        let rolled = net.forward(x.clone().roll_dim(k, 3));
        let plain = net.forward(x);
        let mut worst = 0.0f32;
        let mut worst_col = 0;
        for ((a, b), s) in rolled.0.into_iter().zip(plain.0).zip(SCALES) {
            let diff = (a - b.roll_dim(k / s, 3)).abs();
            let per_col = diff.max_dim(2).into_data().try_into_vec::<f32>().unwrap();
            for (col, &v) in per_col.iter().enumerate() {
                if v > worst {
                    worst = v;
                    worst_col = col * s;
                }
            }
        }
        (worst, worst_col)
    }

    #[test]
    fn rolling_the_input_rolls_every_scale() {
        let (err, _) = roll_error(true);
        assert!(err < 1e-4, "wrap DispNet is not roll-equivariant: {err}");
    }

    #[test]
    fn zero_padding_breaks_roll_equivariance_at_the_seam() {
        let (err, col) = roll_error(false);
        assert!(err > 1e-3, "zero-padded DispNet unexpectedly roll-equivariant: {err}");
        // The mismatch comes from the seams of the rolled and unrolled inputs, which after
        // rolling back sit at columns 0 and k = 128 (±the receptive field of the last layers).
        let near_seam = [0, TOTAL_STRIDE, 2 * TOTAL_STRIDE].iter().any(|&s| col.abs_diff(s) <= 16);
        assert!(near_seam, "largest mismatch at column {col}, far from the seams");
    }

    #[test]
    fn rejects_widths_off_the_total_stride() {
        assert!(check_input_size(512, 128).is_ok());
        assert!(check_input_size(500, 128).is_err());
        assert!(check_input_size(0, 128).is_err());
    }
}
