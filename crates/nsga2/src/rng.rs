//! The engine's portable random number generator.
//!
//! Everything random in a run (initial sampling, mating, crossover, mutation, tournament
//! ties) draws from one [`Rng`], so a `u64` seed determines the whole run on every machine
//! and the generator's state is part of a checkpoint. The generator is implemented here, not
//! taken from a crate, so results can never change with a dependency's version:
//!
//! * the generator is xoshiro256\*\* 1.0 (Blackman & Vigna, <https://prng.di.unimi.it/>);
//! * the seed is expanded into the 256-bit state by four outputs of SplitMix64 started at the
//!   seed (the seeding the xoshiro authors recommend);
//! * [`Rng::next_f64`] is `(x >> 11) * 2^-53`, uniform on the 2^53 multiples of 2^-53 in `[0, 1)`;
//! * [`Rng::below`] draws an integer in `[0, n)` without modulo bias by Lemire's
//!   multiply-and-reject method ("Fast random integer generation in an interval", 2019);
//! * [`Rng::uniform`] is `lo + (hi - lo) * next_f64()`, as Python's `random.uniform`.

use serde::{Deserialize, Serialize};

/// SplitMix64 step: advances `state` and returns the next output.
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256\*\* seeded through SplitMix64; see the [module documentation](self).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// The generator for `seed`: its state is four consecutive SplitMix64 outputs.
    pub fn seed_from_u64(seed: u64) -> Rng {
        let mut sm = seed;
        let mut s = [0u64; 4];
        for word in &mut s {
            *word = splitmix64(&mut sm);
        }
        if s == [0; 4] {
            // Unreachable for SplitMix64 in practice; xoshiro must never be all zero.
            s[0] = 1;
        }
        Rng { s }
    }

    /// The generator with this raw state (for tests against the reference vectors).
    ///
    /// An all-zero state is replaced by `[1, 0, 0, 0]`, since xoshiro would stay at zero.
    pub fn from_state(state: [u64; 4]) -> Rng {
        let mut s = state;
        if s == [0; 4] {
            s[0] = 1;
        }
        Rng { s }
    }

    /// The raw 256-bit state.
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform `f64` in `[0, 1)`: `(x >> 11) * 2^-53`.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        (self.next_u64() >> 11) as f64 * SCALE
    }

    /// A uniform integer in `[0, n)` without modulo bias (Lemire); `n` must be positive.
    ///
    /// # Panics
    /// If `n == 0`.
    #[inline]
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "below(0) has no value to return");
        let mut m = u128::from(self.next_u64()) * u128::from(n);
        let mut low = m as u64;
        if low < n {
            let threshold = n.wrapping_neg() % n;
            while low < threshold {
                m = u128::from(self.next_u64()) * u128::from(n);
                low = m as u64;
            }
        }
        (m >> 64) as u64
    }

    /// A uniform index in `[0, n)`; see [`Rng::below`].
    #[inline]
    pub fn index(&mut self, n: usize) -> usize {
        self.below(n as u64) as usize
    }

    /// `lo + (hi - lo) * next_f64()`, as Python's `random.uniform(lo, hi)`.
    #[inline]
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Two distinct uniform indices in `[0, n)`, in draw order, as Python's
    /// `random.sample(range(n), 2)`; `n` must be at least 2.
    #[inline]
    pub fn two_distinct(&mut self, n: usize) -> (usize, usize) {
        let i = self.index(n);
        let mut j = self.index(n - 1);
        if j >= i {
            j += 1;
        }
        (i, j)
    }

    /// `true` with probability `p` (`next_f64() < p`).
    #[inline]
    pub fn chance(&mut self, p: f64) -> bool {
        self.next_f64() < p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_vector() {
        let mut s = 1_234_567u64;
        let out: Vec<u64> = (0..3).map(|_| splitmix64(&mut s)).collect();
        assert_eq!(
            out,
            [
                6457827717110365317,
                3203168211198807973,
                9817491932198370423
            ]
        );
    }

    #[test]
    fn xoshiro256starstar_reference_vector() {
        let mut r = Rng::from_state([1, 2, 3, 4]);
        let out: Vec<u64> = (0..6).map(|_| r.next_u64()).collect();
        assert_eq!(
            out,
            [
                11520,
                0,
                1509978240,
                1215971899390074240,
                1216172134540287360,
                607988272756665600
            ]
        );
    }

    #[test]
    fn f64_in_unit_interval_and_below_in_range() {
        let mut r = Rng::seed_from_u64(7);
        for _ in 0..10_000 {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
            assert!(r.below(3) < 3);
            let (i, j) = r.two_distinct(5);
            assert!(i < 5 && j < 5 && i != j);
        }
    }

    #[test]
    fn below_is_unbiased_enough() {
        let mut r = Rng::seed_from_u64(11);
        let mut counts = [0u32; 6];
        for _ in 0..60_000 {
            counts[r.index(6)] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn seeding_is_pinned() {
        // Pins the seeding procedure: any change here changes every run of every user.
        let mut r = Rng::seed_from_u64(0);
        let a = r.next_u64();
        let mut sm = 0u64;
        let s: Vec<u64> = (0..4).map(|_| splitmix64(&mut sm)).collect();
        let mut expected = Rng::from_state([s[0], s[1], s[2], s[3]]);
        assert_eq!(a, expected.next_u64());
    }
}
