//! [`CpuDispNet`]: the trained [`DispNet`] repacked for inference on the CPU.

use super::conv::{Epilogue, TapConv};
use super::map::FeatureMap;
use super::upconv::ParityUpConv;
use super::upsample::upsample2x;
use crate::depth::model::{ALPHA, BETA, DispNet, FIRST_HEAD_STAGE, weight_values};
use crate::depth::profile::{Op, OpProfile};
use crate::depth::wrap::WrapConv2d;

/// The same network as [`DispNet`], weights copied once into the layouts the CPU kernels read.
/// [`CpuDispNet::forward`] computes what [`DispNet::forward`] does (to float rounding) for one
/// image, without the autodiff graph, padding copies, concatenation copies or separate
/// activation passes.
#[derive(Debug, Clone)]
pub struct CpuDispNet {
    /// Seven `(stride-2, stride-1)` convolution pairs, finest first.
    encoder: Vec<[TapConv; 2]>,
    /// Seven `(up-convolution, iconv)` pairs, coarsest first.
    decoder: Vec<(ParityUpConv, TapConv)>,
    /// Disparity heads on the last four decoder stages.
    heads: Vec<TapConv>,
    wrap: bool,
}

fn pack_conv(layer: &WrapConv2d) -> TapConv {
    let weight = layer.conv.weight.val();
    let [out, input, k, _] = weight.dims();
    let bias = layer.conv.bias.as_ref().map_or_else(|| vec![0.0; out], |b| weight_values(b.val()));
    TapConv::square(input, k, layer.conv.stride[0], layer.wrap, weight_values(weight), bias)
}

impl CpuDispNet {
    /// Copies `net`'s weights (on any burn device) into the CPU layouts.
    pub fn new(net: &DispNet) -> Self {
        let encoder = net.encoder.iter().map(|s| [pack_conv(&s.down), pack_conv(&s.conv)]).collect();
        let decoder = net
            .decoder
            .iter()
            .map(|s| {
                let weight = s.up.conv.weight.val();
                let [input, out, _, _] = weight.dims();
                let bias = s.up.conv.bias.as_ref().map_or_else(|| vec![0.0; out], |b| weight_values(b.val()));
                (ParityUpConv::new(input, &weight_values(weight), bias, s.up.wrap), pack_conv(&s.iconv))
            })
            .collect();
        let heads = net.heads.iter().map(pack_conv).collect();
        Self { encoder, decoder, heads, wrap: net.wrap }
    }

    /// Disparities of one sRGB image `[3, H, W]` in `[0, 1]` at scales 1, 1/2, 1/4, 1/8
    /// (finest first, as [`crate::depth::Disparities`]).
    ///
    /// # Panics
    /// As [`DispNet::forward`]: 3 channels and a width that is a multiple of
    /// [`crate::depth::TOTAL_STRIDE`].
    pub fn forward(&self, image: &FeatureMap) -> [FeatureMap; 4] {
        self.forward_profiled(image, &mut OpProfile::disabled())
    }

    /// [`Self::forward`], charging each operation's time to `profile`.
    pub fn forward_profiled(&self, image: &FeatureMap, profile: &mut OpProfile) -> [FeatureMap; 4] {
        assert_eq!(image.channels, 3, "DispNet takes RGB input");
        assert!(
            crate::depth::check_input_size(image.width, image.height).is_ok(),
            "DispNet input width {} is not a multiple of {}",
            image.width,
            crate::depth::TOTAL_STRIDE
        );
        let mut x = profile.time(Op::Pointwise, || {
            let data = image.data.iter().map(|v| v * 2.0 - 1.0).collect();
            FeatureMap::from_vec(3, image.height, image.width, data)
        });
        let mut skips = Vec::with_capacity(self.encoder.len());
        for [down, conv] in &self.encoder {
            let y = profile.time(Op::Conv, || down.forward(&[&x], Epilogue::Relu));
            x = profile.time(Op::Conv, || conv.forward(&[&y], Epilogue::Relu));
            skips.push(x.clone());
        }
        let disparity = Epilogue::Disparity { alpha: ALPHA, beta: BETA };
        let mut disps: Vec<FeatureMap> = Vec::with_capacity(4);
        for (d, (up, iconv)) in self.decoder.iter().enumerate() {
            let rows = if d < 6 { skips[5 - d].height } else { image.height };
            let upped = profile.time(Op::UpConv, || up.forward(&x, rows));
            let coarser = disps.last().map(|c| profile.time(Op::Upsample, || upsample2x(c, rows, self.wrap)));
            let mut parts = vec![&upped];
            if d < 6 {
                parts.push(&skips[5 - d]);
            }
            parts.extend(coarser.as_ref());
            x = profile.time(Op::Conv, || iconv.forward(&parts, Epilogue::Relu));
            if d >= FIRST_HEAD_STAGE {
                let head = &self.heads[d - FIRST_HEAD_STAGE];
                disps.push(profile.time(Op::Conv, || head.forward(&[&x], disparity)));
            }
        }
        let [d8, d4, d2, d1]: [FeatureMap; 4] = disps.try_into().expect("four disparity heads");
        [d1, d2, d4, d8]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::DispNetConfig;
    use burn::tensor::{Device, Distribution, Tensor, TensorData};

    /// The single image of an `[1, C, H, W]` tensor.
    fn to_map(t: Tensor<4>) -> FeatureMap {
        let [_, c, h, w] = t.dims();
        FeatureMap::from_vec(c, h, w, t.into_data().try_into_vec().unwrap())
    }

    fn to_tensor(m: &FeatureMap, dev: &Device) -> Tensor<4> {
        Tensor::from_data(TensorData::new(m.data.clone(), [1, m.channels, m.height, m.width]), dev)
    }

    fn random_image(h: usize, w: usize, dev: &Device) -> Tensor<4> {
        Tensor::<4>::random([1, 3, h, w], Distribution::Uniform(0.0, 1.0), dev)
    }

    #[test]
    fn equals_the_burn_network_with_and_without_wrap() {
        let dev = Device::flex();
        // An odd height exercises the decoder's row crops.
        for (wrap, h) in [(true, 40), (false, 40), (true, 37)] {
            let net = DispNetConfig::new(0.125).with_wrap(wrap).init(&dev);
            let x = random_image(h, 256, &dev);
            let ours = CpuDispNet::new(&net).forward(&to_map(x.clone()));
            for (theirs, ours) in net.forward(x).0.into_iter().zip(&ours) {
                let err = to_map(theirs).max_abs_diff(ours);
                assert!(err < 1e-4, "wrap={wrap} h={h}: {err}");
            }
        }
    }

    #[test]
    fn rolling_the_input_rolls_every_scale() {
        let dev = Device::flex();
        let net = CpuDispNet::new(&DispNetConfig::new(0.125).init(&dev));
        let (x, k) = (random_image(24, 256, &dev), 128);
        let rolled = net.forward(&to_map(x.clone().roll_dim(k, 3)));
        let plain = net.forward(&to_map(x));
        for ((a, b), scale) in rolled.iter().zip(&plain).zip(crate::depth::SCALES) {
            let b_rolled = to_map(to_tensor(b, &dev).roll_dim(k / scale as i64, 3));
            let err = a.max_abs_diff(&b_rolled);
            assert!(err < 1e-4, "scale 1/{scale}: {err}");
        }
    }
}
