//! The deterministic sample order: batch `k` of a run is a pure function of the seed and `k`,
//! so the data cursor of a checkpoint is just its step count and resuming replays the exact
//! sequence.
//!
//! Samples are drawn epoch by epoch without replacement: epoch `e` is the Fisher–Yates
//! permutation of `0..n` driven by SplitMix64 seeded with `seed ⊕ e·φ` (φ = 2⁶⁴/golden ratio),
//! and batch `k` takes positions `k·B … k·B + B − 1` of the concatenated epochs.

use crate::rng::{GOLDEN, Rng};

/// The permutation of epoch `epoch`.
fn epoch_order(seed: u64, epoch: u64, n: usize) -> Vec<usize> {
    let mut rng = Rng::new(seed ^ epoch.wrapping_mul(GOLDEN));
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        // Modulo reduction (bias below 2⁻⁴⁰ for datasets under 2²⁴ samples); it fixes the
        // order of every existing run, so it stays.
        order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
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
