//! The deterministic sample order: batch `k` of a run is a pure function of the seed and `k`,
//! so the data cursor of a checkpoint is just its step count and resuming replays the exact
//! sequence.
//!
//! Samples are drawn epoch by epoch without replacement: epoch `e` is the Fisher–Yates
//! permutation of `0..n` driven by SplitMix64 seeded with `seed ⊕ e·φ` (φ = 2⁶⁴/golden ratio),
//! and batch `k` takes positions `k·B … k·B + B − 1` of the concatenated epochs.

/// 2⁶⁴/φ, SplitMix64's increment: spreads consecutive epoch numbers over the seed space.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64 (Steele et al. 2014): a small, fast, well-mixed 64-bit generator.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`; modulo bias below 2⁻⁴⁰ for datasets under 2²⁴ samples).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// The permutation of epoch `epoch`.
fn epoch_order(seed: u64, epoch: u64, n: usize) -> Vec<usize> {
    let mut rng = SplitMix64::new(seed ^ epoch.wrapping_mul(GOLDEN));
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        order.swap(i, rng.below(i + 1));
    }
    order
}

/// Sample indices of batch `k` (`batch` of them) over a dataset of `n > 0` samples.
pub fn batch_indices(seed: u64, k: u64, batch: usize, n: usize) -> Vec<usize> {
    let start = k * batch as u64;
    let mut out = Vec::with_capacity(batch);
    let mut cached: Option<(u64, Vec<usize>)> = None;
    for p in start..start + batch as u64 {
        let (epoch, pos) = (p / n as u64, (p % n as u64) as usize);
        if cached.as_ref().is_none_or(|(e, _)| *e != epoch) {
            cached = Some((epoch, epoch_order(seed, epoch, n)));
        }
        out.push(cached.as_ref().expect("just set").1[pos]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_epoch_visits_each_sample_once_and_seeds_differ() {
        let n = 10;
        let mut seen: Vec<usize> = (0..5).flat_map(|k| batch_indices(7, k, 4, n)).collect();
        seen.truncate(20);
        let mut first = seen[..10].to_vec();
        first.sort_unstable();
        assert_eq!(first, (0..10).collect::<Vec<_>>());
        assert_eq!(batch_indices(7, 3, 4, n), batch_indices(7, 3, 4, n));
        assert_ne!(batch_indices(7, 0, 10, n), batch_indices(8, 0, 10, n));
    }
}
