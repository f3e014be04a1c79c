//! Deterministic randomness: the SplitMix64 generator (Steele, Lea & Flood 2014) and stateless
//! hashes built on its finaliser. The crate's one source of pseudo-randomness: the synthetic
//! data ([`crate::synth`]), the training sample order ([`crate::train::order`]) and the
//! ground-plane RANSAC ([`crate::mesh::estimate_scale`]) all draw from here, so every result is
//! reproducible.
//!
//! In the synthetic data, generators are seeded by [`Rng::derive`]`(seed, stream)`, so each
//! town, drive and actor has its own stream and adding one never shifts another; per-pixel
//! randomness (sensor noise, texture noise) uses [`hash`], which depends only on its inputs,
//! never on thread order.

/// SplitMix64's increment, the golden ratio in 64-bit fixed point (2⁶⁴/φ).
pub const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output finaliser: a bijective mix of all 64 bits.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A stateless hash of a list of integers (each word mixed in turn).
pub fn hash(words: &[u64]) -> u64 {
    words.iter().fold(GOLDEN, |h, &w| mix64(h ^ mix64(w.wrapping_add(GOLDEN))))
}

/// `hash` mapped to `[0, 1)` with 53 random bits.
pub fn hash_unit(words: &[u64]) -> f64 {
    to_unit(hash(words))
}

fn to_unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The SplitMix64 pseudo-random generator.
///
/// ```
/// use cylstereo::rng::Rng;
/// let mut a = Rng::derive(7, 1);
/// let mut b = Rng::derive(7, 1);
/// assert_eq!(a.next_u64(), b.next_u64());
/// assert_ne!(Rng::derive(7, 2).next_u64(), Rng::derive(7, 1).next_u64());
/// ```
#[derive(Debug, Clone)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// A generator started at `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// An independent generator for sub-stream `stream` of `seed`.
    pub fn derive(seed: u64, stream: u64) -> Self {
        Self::new(hash(&[seed, stream]))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix64(self.state)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        to_unit(self.next_u64())
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in `[0, n)`; `n` must be positive.
    pub fn below(&mut self, n: usize) -> usize {
        debug_assert!(n > 0);
        // Lemire's multiply-shift: unbiased enough for n ≪ 2⁶⁴ and branch-free.
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    /// One element of a non-empty slice.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_values_of_splitmix64() {
        // First outputs of SplitMix64 seeded with 0 (the published reference sequence).
        let mut r = Rng::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn unit_and_below_stay_in_range() {
        let mut r = Rng::new(3);
        for _ in 0..1000 {
            let u = r.unit();
            assert!((0.0..1.0).contains(&u));
            assert!(r.below(5) < 5);
        }
        assert!(hash_unit(&[1, 2]) < 1.0);
        assert_ne!(hash(&[1, 2]), hash(&[2, 1]));
    }
}
