//! Convolution with pre-packed weights, padding read on the fly, and a fused epilogue.
//!
//! # The maths
//!
//! A [`TapConv`] has vertical tap offsets `dy[a]`, horizontal offsets `dx[b]` and stride `s`:
//!
//! `y[o, i, j] = f(bias[o] + Σ_{c, a, b} w[o, (c, a, b)] · x[c, s·i + dy[a], s·j + dx[b]])`
//!
//! where a row outside `0 … H−1` reads zero (the cylinder's top and bottom are real borders), a
//! column outside `0 … W−1` reads column `mod W` when wrapping (the seam) and zero otherwise, and
//! `f` is the [`Epilogue`]. A `k × k` convolution with padding `p = (k−1)/2` has
//! `dy = dx = −p … p`, which is exactly [`super::super::WrapConv2d`] (wrap padding `(p, p)` or
//! `(p, p−1)` only decides which padded columns exist; every column it reads is `s·j + v − p`
//! mod `W`). The output is `⌈H/s⌉ × ⌈W/s⌉`.
//!
//! # How it runs
//!
//! Output rows are cut into tiles. For each tile the input patches are gathered into a column
//! matrix `[C·|dy|·|dx|, pixels]` (im2col, padding computed, never stored), the output tile is
//! filled with the bias, `W · columns` is accumulated into it by one GEMM (the `gemm` crate, the
//! kernels burn's flex backend uses, with AVX-512 where the CPU has it), and the epilogue is
//! applied while the tile is in cache. Several input maps are read as one channel-concatenated
//! input, so skip connections are never copied. Tiles run in parallel when there are enough of
//! them; a layer with few output pixels runs as one tile with a multi-threaded GEMM instead.

use super::map::FeatureMap;
use rayon::prelude::*;

/// im2col values per tile at most (512 KiB of `f32`): the tile's columns stay in the core's L2
/// (2 MiB here) beside the GEMM's packed copies. Measured on the 2-core bench machine, whole
/// network at width 1.0, 128×512, fastest of 8: 2²⁰ values (4 MiB, spilling to L3) took
/// 103 ms; 2¹⁶, 2¹⁷ and 2¹⁸ took 69–79 ms, within the noise of each other.
const TILE_VALUES: usize = 1 << 17;

/// What happens to each output value after the bias is added.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Epilogue {
    /// Nothing.
    Identity,
    /// `max(v, 0)`.
    Relu,
    /// DispNet's disparity head: `alpha · sigmoid(v) + beta`.
    Disparity {
        /// Scale of the sigmoid.
        alpha: f32,
        /// Offset (keeps disparity away from 0).
        beta: f32,
    },
}

impl Epilogue {
    fn apply(self, values: &mut [f32]) {
        match self {
            Self::Identity => {}
            Self::Relu => values.iter_mut().for_each(|v| *v = v.max(0.0)),
            Self::Disparity { alpha, beta } => values.iter_mut().for_each(|v| *v = alpha / (1.0 + (-*v).exp()) + beta),
        }
    }
}

/// A convolution over arbitrary tap offsets (see the module docs), weights packed as the GEMM
/// reads them.
#[derive(Debug, Clone)]
pub struct TapConv {
    in_channels: usize,
    out_channels: usize,
    dy: Vec<isize>,
    dx: Vec<isize>,
    stride: usize,
    wrap: bool,
    /// `[out, in · |dy| · |dx|]`, row-major, column index `(c·|dy| + a)·|dx| + b`.
    weight: Vec<f32>,
    /// `[out]`.
    bias: Vec<f32>,
}

impl TapConv {
    /// A convolution from packed weights `[out, in · |dy| · |dx|]` and `bias` `[out]`.
    ///
    /// # Panics
    /// If the weight or bias length does not match, or the stride is 0.
    pub fn new(
        in_channels: usize,
        dy: Vec<isize>,
        dx: Vec<isize>,
        stride: usize,
        wrap: bool,
        weight: Vec<f32>,
        bias: Vec<f32>,
    ) -> Self {
        let out_channels = bias.len();
        assert!(stride > 0, "stride must be positive");
        assert_eq!(weight.len(), out_channels * in_channels * dy.len() * dx.len(), "weight size");
        Self { in_channels, out_channels, dy, dx, stride, wrap, weight, bias }
    }

    /// A `k × k` convolution with padding `(k−1)/2` (zero rows, wrapped or zero columns) from
    /// weights in burn's `[out, in, k, k]` layout, which already is the packed layout.
    ///
    /// ```
    /// use cylstereo::depth::cpu::{Epilogue, FeatureMap, TapConv};
    /// // "Take the left neighbour" on a 1×4 ring: column 0 reads column 3 across the seam.
    /// let x = FeatureMap::from_vec(1, 1, 4, vec![1.0, 2.0, 3.0, 4.0]);
    /// let kernel = vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    /// let wrap = TapConv::square(1, 3, 1, true, kernel.clone(), vec![0.0]);
    /// assert_eq!(wrap.forward(&[&x], Epilogue::Identity).data, [4.0, 1.0, 2.0, 3.0]);
    /// let zero = TapConv::square(1, 3, 1, false, kernel, vec![0.0]);
    /// assert_eq!(zero.forward(&[&x], Epilogue::Identity).data, [0.0, 1.0, 2.0, 3.0]);
    /// ```
    pub fn square(
        in_channels: usize,
        kernel: usize,
        stride: usize,
        wrap: bool,
        weight: Vec<f32>,
        bias: Vec<f32>,
    ) -> Self {
        let p = (kernel as isize - 1) / 2;
        let taps: Vec<isize> = (-p..=p).collect();
        Self::new(in_channels, taps.clone(), taps, stride, wrap, weight, bias)
    }

    /// Output channels.
    pub fn out_channels(&self) -> usize {
        self.out_channels
    }

    /// Runs the convolution on the channel concatenation of `inputs` (all the same `H × W`,
    /// channels summing to the layer's input channels).
    ///
    /// # Panics
    /// On mismatched input shapes (the network builds consistent layers).
    pub fn forward(&self, inputs: &[&FeatureMap], epilogue: Epilogue) -> FeatureMap {
        let (h, w) = (inputs[0].height, inputs[0].width);
        assert!(inputs.iter().all(|m| m.height == h && m.width == w), "inputs differ in size");
        let channels: usize = inputs.iter().map(|m| m.channels).sum();
        assert_eq!(channels, self.in_channels, "input channels");
        let (ho, wo) = (h.div_ceil(self.stride), w.div_ceil(self.stride));
        let mut out = FeatureMap::zeros(self.out_channels, ho, wo);
        let k = self.in_channels * self.dy.len() * self.dx.len();
        let threads = rayon::current_num_threads();
        let dst = SharedOut(out.data.as_mut_ptr());
        let plane = ho * wo;
        let run = |rows: std::ops::Range<usize>, columns: &mut Vec<f32>, threads: usize| {
            self.gather(inputs, rows.clone(), columns, threads);
            let (start, pixels) = (rows.start * wo, rows.len() * wo);
            // SAFETY: tiles cover disjoint row ranges, so each call writes only the values
            // `[start, start + pixels)` of every channel plane, which no other call touches; the
            // output buffer outlives the calls (they finish before `out` is returned).
            unsafe { self.tile(dst, plane, start, pixels, columns, epilogue, threads) };
        };
        // Enough rows for every thread to take a few tiles: tiles in parallel, each one
        // single-threaded. Otherwise (the deep layers, a handful of rows of few pixels) one tile
        // whose gather and GEMM are parallel inside.
        let tiles_wanted = 2 * threads;
        let rows_per_tile = (TILE_VALUES / (k * wo).max(1)).clamp(1, ho.div_ceil(tiles_wanted));
        let tiles = ho.div_ceil(rows_per_tile);
        if tiles >= tiles_wanted && threads > 1 {
            (0..tiles).into_par_iter().for_each_init(Vec::new, |columns, t| {
                let r0 = t * rows_per_tile;
                run(r0..(r0 + rows_per_tile).min(ho), columns, 1);
            });
        } else {
            run(0..ho, &mut Vec::new(), threads);
        }
        out
    }

    /// im2col of output rows `rows` into `columns` (`[k, rows.len()·Wo]`, row-major), over
    /// `threads` threads (split by input channel).
    fn gather(&self, inputs: &[&FeatureMap], rows: std::ops::Range<usize>, columns: &mut Vec<f32>, threads: usize) {
        let w = inputs[0].width;
        let wo = w.div_ceil(self.stride);
        let pixels = rows.len() * wo;
        let taps = self.dy.len() * self.dx.len();
        columns.clear();
        columns.resize(self.in_channels * taps * pixels, 0.0);
        let planes: Vec<&[f32]> = inputs.iter().flat_map(|m| (0..m.channels).map(|c| m.channel(c))).collect();
        let gather = |(block, plane): (&mut [f32], &&[f32])| {
            self.gather_channel(plane, w, rows.clone(), block);
        };
        if threads > 1 {
            columns.par_chunks_exact_mut(taps * pixels).zip(&planes).for_each(gather);
        } else {
            // The caller is itself one of many parallel tiles.
            columns.chunks_exact_mut(taps * pixels).zip(&planes).for_each(gather);
        }
    }

    /// im2col rows `(a, b)` of one input channel (`plane`, `H × W`) for output rows `rows`.
    ///
    /// Stride 2 on an even width reads columns `2j + dx`, which are the columns `j + ⌊dx/2⌋`
    /// of the even (`dx` even) or odd (`dx` odd) half of the row, taken `mod W/2` when wrapping:
    /// each row is split into its halves once and every tap becomes a contiguous copy.
    fn gather_channel(&self, plane: &[f32], w: usize, rows: std::ops::Range<usize>, block: &mut [f32]) {
        let h = plane.len() / w.max(1);
        let (s, wo) = (self.stride, w.div_ceil(self.stride));
        let pixels = rows.len() * wo;
        let split = s == 2 && w.is_multiple_of(2);
        let mut halves = if split { vec![0.0f32; w] } else { Vec::new() };
        for (a, &dy) in self.dy.iter().enumerate() {
            for (t, i) in rows.clone().enumerate() {
                let r = (s * i) as isize + dy;
                if r < 0 || r >= h as isize {
                    continue; // the column rows stay zero
                }
                let src = &plane[r as usize * w..(r as usize + 1) * w];
                if split {
                    let (even, odd) = halves.split_at_mut(w / 2);
                    for ((e, o), pair) in even.iter_mut().zip(odd.iter_mut()).zip(src.chunks_exact(2)) {
                        (*e, *o) = (pair[0], pair[1]);
                    }
                }
                for (b, &dx) in self.dx.iter().enumerate() {
                    let at = (a * self.dx.len() + b) * pixels + t * wo;
                    let dst = &mut block[at..at + wo];
                    if split {
                        let half = &halves[(dx.rem_euclid(2) as usize) * (w / 2)..][..w / 2];
                        gather_row(half, dst, 1, dx.div_euclid(2), self.wrap);
                    } else {
                        gather_row(src, dst, s, dx, self.wrap);
                    }
                }
            }
        }
    }

    /// Bias, GEMM and epilogue for output pixels `[start, start + pixels)` of every channel.
    ///
    /// # Safety
    /// `dst` must point at an `[out_channels, plane]` buffer that nothing else reads or writes
    /// in those pixel ranges during the call.
    #[allow(clippy::too_many_arguments)]
    unsafe fn tile(
        &self,
        dst: SharedOut,
        plane: usize,
        start: usize,
        pixels: usize,
        columns: &[f32],
        epilogue: Epilogue,
        threads: usize,
    ) {
        let k = columns.len() / pixels.max(1);
        let base = dst.0;
        for (o, &b) in self.bias.iter().enumerate() {
            // SAFETY: in bounds of the caller's buffer and disjoint from other tiles.
            let out = unsafe { std::slice::from_raw_parts_mut(base.add(o * plane + start), pixels) };
            out.fill(b);
        }
        let parallelism = if threads > 1 { gemm::Parallelism::Rayon(threads) } else { gemm::Parallelism::None };
        // SAFETY: `lhs` is `[out, k]` row-major, `rhs` `[k, pixels]` row-major, `dst` `[out,
        // pixels]` with row stride `plane`, all in bounds; dst := 1·dst + 1·lhs·rhs.
        unsafe {
            gemm::gemm(
                self.out_channels,
                pixels,
                k,
                base.add(start),
                1,
                plane as isize,
                true,
                self.weight.as_ptr(),
                1,
                k as isize,
                columns.as_ptr(),
                1,
                pixels as isize,
                1.0,
                1.0,
                false,
                false,
                false,
                parallelism,
            );
        }
        for o in 0..self.out_channels {
            // SAFETY: as above.
            let out = unsafe { std::slice::from_raw_parts_mut(base.add(o * plane + start), pixels) };
            epilogue.apply(out);
        }
    }
}

/// `dst[j] = src[s·j + dx]` for `j < dst.len()`, the column taken `mod W` when `wrap` and zero
/// (left as is: `dst` starts zeroed) when it falls outside `0 … W−1` otherwise.
fn gather_row(src: &[f32], dst: &mut [f32], s: usize, dx: isize, wrap: bool) {
    let w = src.len() as isize;
    let si = s as isize;
    // Interior: 0 ≤ s·j + dx < W  ⇔  ⌈−dx / s⌉ ≤ j ≤ ⌊(W − 1 − dx) / s⌋.
    let lo = ((-dx).max(0) as usize).div_ceil(s).min(dst.len());
    let hi = (((w - 1 - dx).max(-1) + si) / si).clamp(lo as isize, dst.len() as isize) as usize;
    if s == 1 {
        let from = (lo as isize + dx) as usize;
        dst[lo..hi].copy_from_slice(&src[from..from + (hi - lo)]);
    } else {
        for (j, d) in dst.iter_mut().enumerate().take(hi).skip(lo) {
            *d = src[(si * j as isize + dx) as usize];
        }
    }
    if wrap {
        for j in (0..lo).chain(hi..dst.len()) {
            dst[j] = src[(si * j as isize + dx).rem_euclid(w) as usize];
        }
    }
}

/// The output buffer shared by tiles that write disjoint parts of it.
#[derive(Clone, Copy)]
struct SharedOut(*mut f32);

// SAFETY: only used by `TapConv::forward`, whose tiles write disjoint ranges (see there).
unsafe impl Send for SharedOut {}
// SAFETY: as above.
unsafe impl Sync for SharedOut {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::cpu::test_values as values;

    /// Direct evaluation of the module-doc formula.
    fn reference(conv: &TapConv, x: &FeatureMap) -> FeatureMap {
        let (h, w) = (x.height as isize, x.width as isize);
        let (ho, wo) = (x.height.div_ceil(conv.stride), x.width.div_ceil(conv.stride));
        let mut out = FeatureMap::zeros(conv.out_channels, ho, wo);
        let taps = conv.dy.len() * conv.dx.len();
        for o in 0..conv.out_channels {
            for i in 0..ho {
                for j in 0..wo {
                    let mut acc = conv.bias[o];
                    for c in 0..conv.in_channels {
                        for (a, &dy) in conv.dy.iter().enumerate() {
                            for (b, &dx) in conv.dx.iter().enumerate() {
                                let r = (conv.stride * i) as isize + dy;
                                let mut col = (conv.stride * j) as isize + dx;
                                if conv.wrap {
                                    col = col.rem_euclid(w);
                                }
                                if r < 0 || r >= h || col < 0 || col >= w {
                                    continue;
                                }
                                let wv = conv.weight
                                    [o * conv.in_channels * taps + (c * conv.dy.len() + a) * conv.dx.len() + b];
                                acc += wv * x.data[(c * x.height + r as usize) * x.width + col as usize];
                            }
                        }
                    }
                    out.data[(o * ho + i) * wo + j] = acc;
                }
            }
        }
        out
    }

    #[test]
    fn matches_the_formula_for_every_padding_and_stride() {
        for (k, s, wrap) in [(3, 1, true), (3, 2, true), (7, 2, true), (5, 1, false), (3, 2, false)] {
            let (c, o, h, w) = (3, 4, 7, 10);
            let x = FeatureMap::from_vec(c, h, w, values(c * h * w, 1));
            let conv = TapConv::square(c, k, s, wrap, values(o * c * k * k, 2), values(o, 3));
            let (got, want) = (conv.forward(&[&x], Epilogue::Identity), reference(&conv, &x));
            assert_eq!((got.channels, got.height, got.width), (o, h.div_ceil(s), w.div_ceil(s)));
            let err = got.max_abs_diff(&want);
            assert!(err < 1e-4, "k={k} s={s} wrap={wrap}: {err}");
        }
    }

    #[test]
    fn reads_several_inputs_as_one_concatenation() {
        let (h, w) = (5, 8);
        let a = FeatureMap::from_vec(2, h, w, values(2 * h * w, 4));
        let b = FeatureMap::from_vec(1, h, w, values(h * w, 5));
        let mut joined = a.data.clone();
        joined.extend_from_slice(&b.data);
        let joined = FeatureMap::from_vec(3, h, w, joined);
        let conv = TapConv::square(3, 3, 1, true, values(2 * 27, 6), values(2, 7));
        let split = conv.forward(&[&a, &b], Epilogue::Relu);
        let whole = conv.forward(&[&joined], Epilogue::Relu);
        assert_eq!(split, whole);
        assert!(split.data.iter().all(|&v| v >= 0.0));
    }

    #[test]
    fn tiles_in_parallel_give_the_same_result() {
        // Enough rows that the layer splits into many tiles (rows_per_tile = 1 here).
        let (c, h, w) = (64, 40, 2048);
        let x = FeatureMap::from_vec(c, h, w, values(c * h * w, 8));
        let conv = TapConv::square(c, 3, 1, true, values(2 * c * 9, 9), values(2, 10));
        let tiled = conv.forward(&[&x], Epilogue::Identity);
        let want = reference(&conv, &x);
        let err = tiled.max_abs_diff(&want);
        assert!(err < 1e-3, "{err}");
    }

    #[test]
    fn gather_row_wraps_or_zeroes_the_edges() {
        let src = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let mut dst = [0.0; 3];
        gather_row(&src, &mut dst, 2, -1, true);
        assert_eq!(dst, [5.0, 1.0, 3.0]);
        let mut dst = [0.0; 6];
        gather_row(&src, &mut dst, 1, 2, false);
        assert_eq!(dst, [2.0, 3.0, 4.0, 5.0, 0.0, 0.0]);
        let mut dst = [0.0; 6];
        gather_row(&src, &mut dst, 1, -2, true);
        assert_eq!(dst, [4.0, 5.0, 0.0, 1.0, 2.0, 3.0]);
    }
}
