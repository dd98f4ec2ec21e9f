//! A tiny deterministic pseudo-random number generator (SplitMix64).
//!
//! The experiments must give the same numbers on every machine and with every
//! version of the dependencies, so we do not use the `rand` crate: its
//! algorithms and seeding may change between releases. SplitMix64
//! (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014; the reference constants are Vigna's `splitmix64.c`) is a
//! 64-bit state generator with a full period of 2^64 that passes BigCrush; it
//! is more than good enough for picking samples inside trajectory intervals.

/// SplitMix64 generator. Cheap to copy; the whole state is one `u64`.
///
/// # Examples
/// ```
/// use jointly_eval::rng::SplitMix64;
/// let mut a = SplitMix64::seed_from_u64(42);
/// let mut b = SplitMix64::seed_from_u64(42);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let x = a.range(-1.0, 1.0);
/// assert!((-1.0..1.0).contains(&x));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// Creates a generator whose state is exactly `seed` (every seed, including 0,
    /// is valid).
    pub fn seed_from_u64(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Returns the next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Returns a uniform `f64` in `[0, 1)`, built from the top 53 bits of
    /// [`next_u64`](Self::next_u64) (so every value is a multiple of 2^-53).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Returns a uniform `f64` in `[lo, hi)` (`lo + (hi - lo)·u`, `u` from
    /// [`next_f64`](Self::next_f64)). If `hi <= lo` the result is `lo`.
    /// Rounding can make the result equal `hi` only when `hi - lo` is tiny
    /// relative to `lo`; callers that need a strict bound should clamp.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        if hi <= lo {
            return lo;
        }
        let x = lo + (hi - lo) * self.next_f64();
        if x >= hi { lo } else { x }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn reference_values_from_splitmix64_c() {
        // First outputs of Vigna's splitmix64.c with x = 1234567.
        let mut r = SplitMix64::seed_from_u64(1_234_567);
        assert_eq!(r.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(r.next_u64(), 3_203_168_211_198_807_973);
        assert_eq!(r.next_u64(), 9_817_491_932_198_370_423);
    }

    #[test]
    fn deterministic_for_a_seed_and_different_across_seeds() {
        let a: Vec<u64> = {
            let mut r = SplitMix64::seed_from_u64(7);
            (0..100).map(|_| r.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut r = SplitMix64::seed_from_u64(7);
            (0..100).map(|_| r.next_u64()).collect()
        };
        let c: Vec<u64> = {
            let mut r = SplitMix64::seed_from_u64(8);
            (0..100).map(|_| r.next_u64()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn f64_in_unit_interval_and_roughly_uniform() {
        let mut r = SplitMix64::seed_from_u64(0);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
            sum += x;
        }
        let mean = sum / n as f64;
        assert!((mean - 0.5).abs() < 0.01, "mean {mean}");
    }

    #[test]
    fn range_bounds() {
        let mut r = SplitMix64::seed_from_u64(3);
        for _ in 0..10_000 {
            let x = r.range(2.0, 2.5);
            assert!((2.0..2.5).contains(&x));
        }
        assert_eq!(r.range(1.0, 1.0), 1.0);
        assert_eq!(r.range(1.0, 0.0), 1.0);
    }
}
