//! DispNet's 2× up-convolution (transposed convolution, kernel 3, stride 2, padding 1, output
//! padding 1) as four small convolutions, one per output pixel parity.
//!
//! # The maths
//!
//! The transposed convolution writes `y[o, oy, ox] = b[o] + Σ_{c,u,v} x[c, iy, ix]·w[c, o, u, v]`
//! over `oy = 2·iy − 1 + u`, `ox = 2·ix − 1 + v`. Solving for the input pixel, the output pixel
//! `(2i + a, 2j + e)` of parity `(a, e)` reads
//! - rows: `a = 0`: `iy = i` with `u = 1`; `a = 1`: `iy = i` with `u = 2` and `iy = i + 1` with
//!   `u = 0`;
//! - columns likewise with `e` and `v`.
//!
//! So each parity is an ordinary stride-1 [`TapConv`] over the input with taps `{0}` or `{0, 1}`
//! per axis (1, 2, 2 and 4 taps: the 9 of the kernel, no multiplication by inserted zeros). Row
//! `H` (read by the last odd row) is zero; column `W` (read by the last odd column) is column 0
//! when wrapping — the cylinder's `x[W] = x[0]` of [`super::super::WrapUpConv2d`] — and zero
//! otherwise. The four results are interleaved into the `2H × 2W` output with the ReLU that
//! DispNet applies after every up-convolution.

use super::conv::{Epilogue, TapConv};
use super::map::FeatureMap;

/// Taps `(offset, kernel index)` along one axis for output parity 0 and 1.
const PARITY_TAPS: [&[(isize, usize)]; 2] = [&[(0, 1)], &[(0, 2), (1, 0)]];
/// Kernel size the parity split is written for.
const KERNEL: usize = 3;

/// A 2× up-convolution followed by ReLU, as four parity convolutions.
#[derive(Debug, Clone)]
pub struct ParityUpConv {
    out_channels: usize,
    /// Parities `(a, e)` in the order `(0,0), (0,1), (1,0), (1,1)`.
    phases: [TapConv; 4],
}

impl ParityUpConv {
    /// Packs burn's transposed-convolution weights `[in, out, 3, 3]` and `bias` `[out]`.
    ///
    /// # Panics
    /// If the weight length is not `in · out · 9`.
    pub fn new(in_channels: usize, weight: &[f32], bias: Vec<f32>, wrap: bool) -> Self {
        let out_channels = bias.len();
        assert_eq!(weight.len(), in_channels * out_channels * KERNEL * KERNEL, "weight size");
        let phases = [(0, 0), (0, 1), (1, 0), (1, 1)].map(|(a, e): (usize, usize)| {
            let (rows, cols) = (PARITY_TAPS[a], PARITY_TAPS[e]);
            let mut packed = Vec::with_capacity(out_channels * in_channels * rows.len() * cols.len());
            for o in 0..out_channels {
                for c in 0..in_channels {
                    for &(_, u) in rows {
                        for &(_, v) in cols {
                            packed.push(weight[((c * out_channels + o) * KERNEL + u) * KERNEL + v]);
                        }
                    }
                }
            }
            let dy = rows.iter().map(|t| t.0).collect();
            let dx = cols.iter().map(|t| t.0).collect();
            TapConv::new(in_channels, dy, dx, 1, wrap, packed, bias.clone())
        });
        Self { out_channels, phases }
    }

    /// `relu(upconv(x))`, `[C, H, W] → [C', rows, 2W]` keeping the first `rows ≤ 2H` rows
    /// (DispNet crops to the skip connection's height).
    pub fn forward(&self, x: &FeatureMap, rows: usize) -> FeatureMap {
        let (h, w) = (x.height, x.width);
        let rows = rows.min(2 * h);
        let phases = self.phases.each_ref().map(|p| p.forward(&[x], Epilogue::Relu));
        let mut out = FeatureMap::zeros(self.out_channels, rows, 2 * w);
        for (o, plane) in out.data.chunks_exact_mut(rows * 2 * w).enumerate() {
            for (oy, line) in plane.chunks_exact_mut(2 * w).enumerate() {
                let (i, a) = (oy / 2, oy % 2);
                let even = &phases[2 * a].channel(o)[i * w..(i + 1) * w];
                let odd = &phases[2 * a + 1].channel(o)[i * w..(i + 1) * w];
                for ((pair, &e), &d) in line.chunks_exact_mut(2).zip(even).zip(odd) {
                    pair[0] = e;
                    pair[1] = d;
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::cpu::test_values as values;

    /// The transposed convolution straight from its definition (scatter form), then ReLU.
    fn reference(x: &FeatureMap, weight: &[f32], bias: &[f32], wrap: bool) -> FeatureMap {
        let (c_in, h, w) = (x.channels, x.height, x.width);
        let o_n = bias.len();
        let mut out = FeatureMap::zeros(o_n, 2 * h, 2 * w);
        for o in 0..o_n {
            out.data[o * 4 * h * w..(o + 1) * 4 * h * w].fill(bias[o]);
            for c in 0..c_in {
                for iy in 0..h {
                    for ix in 0..w {
                        for u in 0..3 {
                            for v in 0..3 {
                                let oy = (2 * iy + u) as isize - 1;
                                let mut ox = (2 * ix + v) as isize - 1;
                                if wrap {
                                    ox = ox.rem_euclid(2 * w as isize);
                                }
                                if oy < 0 || ox < 0 || ox >= 2 * w as isize {
                                    continue;
                                }
                                out.data[(o * 2 * h + oy as usize) * 2 * w + ox as usize] +=
                                    x.data[(c * h + iy) * w + ix] * weight[((c * o_n + o) * 3 + u) * 3 + v];
                            }
                        }
                    }
                }
            }
        }
        out.data.iter_mut().for_each(|v| *v = v.max(0.0));
        out
    }

    #[test]
    fn equals_the_transposed_convolution_with_and_without_wrap() {
        let (c, o, h, w) = (3, 2, 4, 6);
        let x = FeatureMap::from_vec(c, h, w, values(c * h * w, 11));
        let (weight, bias) = (values(c * o * 9, 12), values(o, 13));
        for wrap in [true, false] {
            let got = ParityUpConv::new(c, &weight, bias.clone(), wrap).forward(&x, 2 * h);
            let want = reference(&x, &weight, &bias, wrap);
            let err = got.max_abs_diff(&want);
            assert!(err < 1e-5, "wrap={wrap}: {err}");
        }
    }

    #[test]
    fn crops_rows() {
        let x = FeatureMap::from_vec(1, 3, 4, values(12, 14));
        let up = ParityUpConv::new(1, &values(9, 15), vec![0.1], true);
        let (full, cropped) = (up.forward(&x, 6), up.forward(&x, 5));
        assert_eq!((cropped.height, cropped.width), (5, 8));
        assert_eq!(cropped.data[..], full.data[..5 * 8]);
    }
}
