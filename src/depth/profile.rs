//! Per-operation wall-clock accounting of a forward pass (for the benchmark's breakdown).
//!
//! Meaningful on the eager CPU backend (flex), where each tensor operation has finished when it
//! returns; GPU backends queue work asynchronously, so their times land on whichever operation
//! waits. A disabled profile costs one branch per operation.

use std::time::{Duration, Instant};

/// What an operation counts as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// Convolutions (including any copy they make internally).
    Conv,
    /// Transposed (up-)convolutions, with the crop of the wrapped column.
    UpConv,
    /// Wrap-padding copies ([`super::wrap_pad_w`]).
    Pad,
    /// Bilinear upsampling of disparities (its own wrap padding included).
    Upsample,
    /// Skip-connection concatenation.
    Concat,
    /// Element-wise work: ReLU, sigmoid, input normalisation, the disparity affine map.
    Pointwise,
}

/// The kinds of [`Op`], in report order.
pub const OPS: [Op; 6] = [Op::Conv, Op::UpConv, Op::Pad, Op::Upsample, Op::Concat, Op::Pointwise];

/// Accumulated time per [`Op`] (or nothing, when disabled).
#[derive(Debug, Clone, Default)]
pub struct OpProfile {
    enabled: bool,
    times: [Duration; OPS.len()],
}

impl OpProfile {
    /// A profile that records.
    pub fn enabled() -> Self {
        Self { enabled: true, ..Self::default() }
    }

    /// A profile that records nothing.
    pub fn disabled() -> Self {
        Self::default()
    }

    /// Runs `f`, charging its time to `op` when enabled.
    pub fn time<T>(&mut self, op: Op, f: impl FnOnce() -> T) -> T {
        if !self.enabled {
            return f();
        }
        let start = Instant::now();
        let out = f();
        self.times[op as usize] += start.elapsed();
        out
    }

    /// Time charged to `op`.
    pub fn get(&self, op: Op) -> Duration {
        self.times[op as usize]
    }

    /// Total time recorded.
    pub fn total(&self) -> Duration {
        self.times.iter().sum()
    }
}
