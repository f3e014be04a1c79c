//! Net2WiderNet (Chen, Goodfellow & Shlens 2016): a wider [`DispNet`] computing the same
//! function as a trained narrower one, to train more capacity without starting over.
//!
//! # The maths
//! A layer's `C` output channels become `C′ ≥ C` through a map `g: 0..C′ → 0..C` with
//! `g(j) = j` for `j < C` and a random old channel for the others. New channel `j` copies the
//! filter and bias of old channel `g(j)`, so after the ReLU it carries the same activation. A
//! layer reading those channels gives the copies `j ∈ g⁻¹(i)` of its old input channel `i`
//! shares `r_{o,j}` of the old weight with `Σ_{j ∈ g⁻¹(i)} r_{o,j} = 1` for every output `o`,
//! so its sum over the copies is the old sum and the network's output is unchanged (to float
//! rounding). The shares are random (`u ~ U[0.5, 1.5]`, normalised per `o` and `i`), not
//! `1/|g⁻¹(i)|`: with equal shares two copies get proportional gradients, which Adam turns into
//! identical updates, and they would stay one channel forever. Concatenations (the decoder's
//! `[up, skip, disparity]`) concatenate the maps; the RGB input, the upsampled disparity and
//! the disparity heads' single output keep their channels.
//!
//! ```
//! use burn::tensor::{Device, Tensor};
//! use cylstereo::depth::{DispNetConfig, widen};
//! let device = Device::flex();
//! let narrow = DispNetConfig::new(0.05).init(&device);
//! let wide = widen(&narrow, 0.08, 1).unwrap();
//! let image = Tensor::<4>::ones([1, 3, 4, 128], &device) * 0.5;
//! let (a, b) = (narrow.forward(image.clone()), wide.forward(image));
//! let gap: f32 = (a.finest().clone() - b.finest().clone()).abs().max().into_scalar();
//! assert!(gap < 1e-4);
//! ```

use super::model::{DispNet, DispNetConfig, FIRST_HEAD_STAGE, weight_values};
use crate::rng::Rng;
use burn::module::Param;
use burn::tensor::{Tensor, TensorData};

/// Share bounds before normalisation (two copies then keep between ¼ and ¾ of the old weight
/// each): far enough from ½ to separate their gradients, and no copy so small a share that its
/// channel starts out nearly silent.
const SHARE_RANGE: (f64, f64) = (0.5, 1.5);

/// Why a network cannot be widened to a width.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WidenError {
    /// The width is not a positive number.
    #[error("width {0} is not a positive channel multiplier")]
    NotPositive(f64),
    /// The width would give a layer fewer channels than it has.
    #[error("width {width} is narrower than the network: a layer of {old} channels would get {new}")]
    Narrower {
        /// The width asked for.
        width: f64,
        /// The layer's channels.
        old: usize,
        /// Its channels at `width`.
        new: usize,
    },
}

/// Which old channel each new channel copies (`g` of the module docs).
#[derive(Debug, Clone)]
struct ChannelMap {
    source: Vec<usize>,
}

impl ChannelMap {
    fn identity(n: usize) -> Self {
        Self { source: (0..n).collect() }
    }

    /// `new ≥ old` channels: the first `old` copy themselves, the rest random old ones.
    fn widened(old: usize, new: usize, width: f64, rng: &mut Rng) -> Result<Self, WidenError> {
        if new < old {
            return Err(WidenError::Narrower { width, old, new });
        }
        Ok(Self { source: (0..new).map(|j| if j < old { j } else { rng.below(old) }).collect() })
    }

    fn concat(parts: &[&ChannelMap]) -> Self {
        let mut source = Vec::new();
        let mut offset = 0;
        for p in parts {
            source.extend(p.source.iter().map(|s| s + offset));
            offset += p.old_len();
        }
        Self { source }
    }

    fn old_len(&self) -> usize {
        self.source.iter().max().map_or(0, |m| m + 1)
    }

    /// Random shares `r[o][j]` for `outputs` new output channels over these input channels.
    fn shares(&self, outputs: usize, rng: &mut Rng) -> Vec<f32> {
        let n = self.source.len();
        let mut r = vec![0.0f32; outputs * n];
        let mut sums = vec![0.0f64; self.old_len()];
        for o in 0..outputs {
            sums.iter_mut().for_each(|s| *s = 0.0);
            let row = &mut r[o * n..(o + 1) * n];
            let u: Vec<f64> = (0..n).map(|_| rng.range(SHARE_RANGE.0, SHARE_RANGE.1)).collect();
            for (j, &s) in self.source.iter().enumerate() {
                sums[s] += u[j];
            }
            for (j, &s) in self.source.iter().enumerate() {
                row[j] = (u[j] / sums[s]) as f32;
            }
        }
        r
    }
}

/// `new[o, i] = old[out(o), in(i)] · r[o][i]` for a weight laid out `[out, in, k, k]`
/// (`transposed`: `[in, out, k, k]`), and the bias `new[o] = old[out(o)]`.
fn widen_weight(
    old: Tensor<4>,
    bias: Option<Tensor<1>>,
    input: &ChannelMap,
    output: &ChannelMap,
    transposed: bool,
    rng: &mut Rng,
) -> (Tensor<4>, Option<Tensor<1>>) {
    let device = old.device();
    let dims = old.dims();
    let taps = dims[2] * dims[3];
    let (old_in, old_out) = if transposed { (dims[0], dims[1]) } else { (dims[1], dims[0]) };
    debug_assert_eq!((input.old_len(), output.old_len()), (old_in, old_out));
    let w = weight_values(old);
    let (n_in, n_out) = (input.source.len(), output.source.len());
    let shares = input.shares(n_out, rng);
    let mut new = vec![0.0f32; n_in * n_out * taps];
    for (o, &so) in output.source.iter().enumerate() {
        for (i, &si) in input.source.iter().enumerate() {
            let (src, dst) = if transposed {
                ((si * old_out + so) * taps, (i * n_out + o) * taps)
            } else {
                ((so * old_in + si) * taps, (o * n_in + i) * taps)
            };
            let r = shares[o * n_in + i];
            for t in 0..taps {
                new[dst + t] = w[src + t] * r;
            }
        }
    }
    let shape = if transposed { [n_in, n_out, dims[2], dims[3]] } else { [n_out, n_in, dims[2], dims[3]] };
    let weight = Tensor::from_data(TensorData::new(new, shape), &device);
    let bias = bias.map(|b| {
        let b = weight_values(b);
        let data: Vec<f32> = output.source.iter().map(|&s| b[s]).collect();
        Tensor::from_data(TensorData::new(data, [n_out]), &device)
    });
    (weight, bias)
}

/// Output channels of a (transposed when `transposed`) layer of the wide network's shape.
fn out_channels(weight: &Tensor<4>, transposed: bool) -> usize {
    weight.dims()[usize::from(transposed)]
}

/// [`widen_weight`] of one layer's parameters, as parameters.
fn widen_params(
    weight: &Param<Tensor<4>>,
    bias: Option<&Param<Tensor<1>>>,
    input: &ChannelMap,
    output: &ChannelMap,
    transposed: bool,
    rng: &mut Rng,
) -> (Param<Tensor<4>>, Option<Param<Tensor<1>>>) {
    let (w, b) = widen_weight(weight.val(), bias.map(Param::val), input, output, transposed, rng);
    (Param::from_tensor(w), b.map(Param::from_tensor))
}

/// A network of width `width` (≥ `net`'s) computing what `net` computes (module docs), on
/// `net`'s device; `seed` picks the copied channels and the shares.
///
/// # Errors
/// [`WidenError`] if `width` is not positive or gives some layer fewer channels than `net`'s.
pub fn widen(net: &DispNet, width: f64, seed: u64) -> Result<DispNet, WidenError> {
    if !(width.is_finite() && width > 0.0) {
        return Err(WidenError::NotPositive(width));
    }
    let device = net.encoder[0].down.conv.weight.val().device();
    let mut wide = DispNetConfig::new(width).with_wrap(net.wrap).init(&device);
    let mut rng = Rng::derive(seed, 0x5769_6465);
    let mut x = ChannelMap::identity(3);
    let mut skips = Vec::with_capacity(net.encoder.len());
    for (new, old) in wide.encoder.iter_mut().zip(&net.encoder) {
        for (layer, old_layer) in [(&mut new.down, &old.down), (&mut new.conv, &old.conv)] {
            let old_out = out_channels(&old_layer.conv.weight.val(), false);
            let out = ChannelMap::widened(old_out, out_channels(&layer.conv.weight.val(), false), width, &mut rng)?;
            (layer.conv.weight, layer.conv.bias) =
                widen_params(&old_layer.conv.weight, old_layer.conv.bias.as_ref(), &x, &out, false, &mut rng);
            x = out;
        }
        skips.push(x.clone());
    }
    let disparity = ChannelMap::identity(1);
    for (d, (new, old)) in wide.decoder.iter_mut().zip(&net.decoder).enumerate() {
        let (old_up, new_up) =
            (out_channels(&old.up.conv.weight.val(), true), out_channels(&new.up.conv.weight.val(), true));
        let up = ChannelMap::widened(old_up, new_up, width, &mut rng)?;
        (new.up.conv.weight, new.up.conv.bias) =
            widen_params(&old.up.conv.weight, old.up.conv.bias.as_ref(), &x, &up, true, &mut rng);
        let mut parts = vec![&up];
        if d < 6 {
            parts.push(&skips[5 - d]);
        }
        if d > FIRST_HEAD_STAGE {
            parts.push(&disparity);
        }
        let input = ChannelMap::concat(&parts);
        let old_out = out_channels(&old.iconv.conv.weight.val(), false);
        let out = ChannelMap::widened(old_out, out_channels(&new.iconv.conv.weight.val(), false), width, &mut rng)?;
        (new.iconv.conv.weight, new.iconv.conv.bias) =
            widen_params(&old.iconv.conv.weight, old.iconv.conv.bias.as_ref(), &input, &out, false, &mut rng);
        x = out;
        if d >= FIRST_HEAD_STAGE {
            let h = d - FIRST_HEAD_STAGE;
            let (head, old_head) = (&mut wide.heads[h], &net.heads[h]);
            (head.conv.weight, head.conv.bias) =
                widen_params(&old_head.conv.weight, old_head.conv.bias.as_ref(), &x, &disparity, false, &mut rng);
        }
    }
    Ok(wide)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Device;

    fn image(device: &Device) -> Tensor<4> {
        let data: Vec<f32> = (0..3 * 8 * 256).map(|i| ((i * 37 % 101) as f32) / 100.0).collect();
        Tensor::from_data(TensorData::new(data, [1, 3, 8, 256]), device)
    }

    fn max_gap(a: &Tensor<4>, b: &Tensor<4>) -> f32 {
        (a.clone() - b.clone()).abs().max().into_scalar()
    }

    #[test]
    fn the_wide_network_computes_the_same_disparities_at_every_scale() {
        let device = Device::flex();
        device.seed(3);
        let narrow = DispNetConfig::new(0.1).init(&device);
        let wide = widen(&narrow, 0.17, 9).unwrap();
        // 32 · 0.17 = 5.44 → 5 channels in the first layer, where 0.1 has 3.
        assert_eq!(wide.encoder[0].down.conv.weight.dims()[0], 5);
        assert!(burn::module::Module::num_params(&wide) > 2 * burn::module::Module::num_params(&narrow));
        let (a, b) = (narrow.forward(image(&device)), wide.forward(image(&device)));
        for s in 0..4 {
            assert!(max_gap(&a.0[s], &b.0[s]) < 1e-4, "scale {s}");
        }
    }

    #[test]
    fn the_shares_of_a_channels_copies_sum_to_one_and_differ_between_outputs() {
        let mut rng = Rng::new(5);
        let map = ChannelMap { source: vec![0, 1, 0, 0] };
        let r = map.shares(3, &mut rng);
        for o in 0..3 {
            let row = &r[o * 4..o * 4 + 4];
            assert!((row[0] + row[2] + row[3] - 1.0).abs() < 1e-6);
            assert_eq!(row[1], 1.0);
            assert!(row.iter().all(|&v| v > 0.0));
        }
        // Copies 0 and 2 are not in the same ratio for every output, so their gradients differ
        // in direction, not only in size.
        let ratio = |o: usize| r[o * 4] / r[o * 4 + 2];
        assert!((ratio(0) - ratio(1)).abs() > 1e-3 || (ratio(1) - ratio(2)).abs() > 1e-3);
    }

    #[test]
    fn the_same_width_is_the_same_function_and_a_narrower_one_is_refused() {
        let device = Device::flex();
        let narrow = DispNetConfig::new(0.1).init(&device);
        let same = widen(&narrow, 0.1, 0).unwrap();
        let (a, b) = (narrow.forward(image(&device)), same.forward(image(&device)));
        assert!(max_gap(a.finest(), b.finest()) < 1e-6);
        assert_eq!(widen(&narrow, 0.05, 0).unwrap_err(), WidenError::Narrower { width: 0.05, old: 3, new: 2 });
        assert_eq!(
            widen(&narrow, f64::NAN, 0).unwrap_err().to_string(),
            "width NaN is not a positive channel multiplier"
        );
    }

    #[test]
    fn wrap_padding_is_kept() {
        let device = Device::flex();
        let narrow = DispNetConfig::new(0.1).with_wrap(false).init(&device);
        assert!(!widen(&narrow, 0.15, 0).unwrap().wrap);
    }
}
