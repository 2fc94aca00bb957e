//! Portable, reproducible random-number streams.
//!
//! Every random draw in forcelattice comes from a [`LatticeRng`], a named
//! generator (xoshiro256++) whose output sequence is fixed by its algorithm and
//! does not depend on the platform, the `rand` version's choice of "standard"
//! generator, the thread count or how an ensemble is sharded.
//!
//! A run has one user-facing `seed`. Realisation number `index` of that run
//! draws from its own generator [`stream(seed, index)`](stream); a realisation
//! that wants separate generators for separate purposes (for example one per
//! layer, so that a layer can be regenerated on its own) uses
//! [`substream(seed, index, layer)`](substream). Because each generator is a
//! pure function of its key, realisation 17 produces the same numbers whether it
//! runs first on one thread or last on the eighth.
//!
//! # Key mixing
//!
//! The 256-bit xoshiro state is derived from the key words `w_1, …, w_m`
//! (`m = 2` for a stream: `seed, index`; `m = 3` for a substream:
//! `seed, index, layer`) as follows. For each state word `j = 0, 1, 2, 3`:
//!
//! ```text
//! h = mix64((j + 1) · γ)          γ = 0x9E3779B97F4A7C15 (SplitMix64 increment)
//! h = mix64(h ^ w_1)
//! …
//! h = mix64(h ^ w_m)
//! s_j = mix64(h ^ m)              (domain separation: stream ≠ substream)
//! ```
//!
//! where `mix64` is the SplitMix64 output function (Stafford's "Mix13"
//! finaliser), a bijection of `u64` with full avalanche. Each step is a
//! bijection of the previous value for a fixed key word, so two keys that differ
//! in exactly one word (for example neighbouring indices of one seed) give four
//! state words that *all* differ; a collision of the full 256-bit state between
//! any two keys would need four simultaneous independent 64-bit collisions. The
//! state bytes are the little-endian words `s_0 … s_3`, passed to
//! [`SeedableRng::from_seed`].

use rand::SeedableRng;

/// The generator used for every random draw in forcelattice: xoshiro256++.
///
/// It is named explicitly (never `StdRng`/`SmallRng`, whose algorithm may
/// change between `rand` releases) so that a seed reproduces a run exactly.
pub type LatticeRng = rand_xoshiro::Xoshiro256PlusPlus;

/// The SplitMix64 increment (2^64 / golden ratio).
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function: a bijective, fully avalanching mix of a
/// 64-bit word (Stafford's variant 13, as in Vigna's `splitmix64.c`).
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One step of the SplitMix64 generator: advances `state` by the golden-ratio
/// increment and returns [`mix64`] of the new state.
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(GAMMA);
    mix64(*state)
}

/// Derives a generator from key words by the mixing documented in the module.
fn keyed(words: &[u64]) -> LatticeRng {
    let mut bytes = [0u8; 32];
    for (j, chunk) in bytes.chunks_exact_mut(8).enumerate() {
        let mut h = mix64((j as u64 + 1).wrapping_mul(GAMMA));
        for &w in words {
            h = mix64(h ^ w);
        }
        h = mix64(h ^ words.len() as u64);
        chunk.copy_from_slice(&h.to_le_bytes());
    }
    LatticeRng::from_seed(bytes)
}

/// The generator for realisation `index` of a run with seed `seed`.
///
/// Pure function of `(seed, index)`: the same key always yields the same
/// sequence, independent of thread count, sharding or the order in which
/// realisations are run. Different keys yield statistically independent
/// sequences (see the module documentation for the mixing).
pub fn stream(seed: u64, index: u64) -> LatticeRng {
    keyed(&[seed, index])
}

/// A generator for a sub-purpose `layer` of realisation `index` (for example
/// the random coefficients of one lattice layer), independent of
/// [`stream(seed, index)`](stream) and of every other `(seed, index, layer)`.
///
/// Use it when part of a realisation must be regenerated or processed on its
/// own without replaying everything before it; otherwise one [`stream`] per
/// realisation is enough (and cheaper: no re-keying per layer).
pub fn substream(seed: u64, index: u64, layer: u64) -> LatticeRng {
    keyed(&[seed, index, layer])
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn first(mut rng: LatticeRng, n: usize) -> Vec<u64> {
        (0..n).map(|_| rng.next_u64()).collect()
    }

    #[test]
    fn splitmix64_matches_reference_sequence() {
        // Reference: Vigna's splitmix64.c started from state 0.
        let mut s = 0u64;
        let got: Vec<u64> = (0..3).map(|_| splitmix64(&mut s)).collect();
        assert_eq!(
            got,
            [
                0xE220_A839_7B1D_CDAF,
                0x6E78_9E6A_A1B9_65F4,
                0x06C4_5D18_8009_454F
            ]
        );
    }

    #[test]
    fn lattice_rng_is_xoshiro256plusplus() {
        // Reference output of xoshiro256plusplus.c from state {1, 2, 3, 4}.
        let mut bytes = [0u8; 32];
        for (j, c) in bytes.chunks_exact_mut(8).enumerate() {
            c.copy_from_slice(&(j as u64 + 1).to_le_bytes());
        }
        let got = first(LatticeRng::from_seed(bytes), 4);
        assert_eq!(
            got,
            [41943041, 58720359, 3588806011781223, 3591011842654386]
        );
    }

    #[test]
    fn stream_values_are_stable() {
        assert_eq!(first(stream(0, 0), 4), STREAM_0_0);
        assert_eq!(first(stream(42, 7), 4), STREAM_42_7);
        assert_eq!(first(substream(42, 7, 3), 4), SUBSTREAM_42_7_3);
    }

    // These values were computed by an independent (Python) implementation of
    // the key mixing documented in the module and of xoshiro256++.
    const STREAM_0_0: [u64; 4] = [
        621752056788752231,
        14247594455791089142,
        9312278445168456649,
        10492478466569173761,
    ];
    const STREAM_42_7: [u64; 4] = [
        5502984380554450587,
        8852811973608462751,
        15015224706245880827,
        13263972237846930034,
    ];
    const SUBSTREAM_42_7_3: [u64; 4] = [
        16938535027214122661,
        14242794932492228759,
        3958408382809430266,
        12296298146172532987,
    ];

    #[test]
    fn stream_is_a_pure_function_of_its_key() {
        assert_eq!(first(stream(9, 1234), 16), first(stream(9, 1234), 16));
        assert_eq!(
            first(substream(9, 1234, 5), 16),
            first(substream(9, 1234, 5), 16)
        );
    }

    #[test]
    fn different_keys_give_different_streams() {
        let mut seen = std::collections::HashSet::new();
        for seed in 0..8u64 {
            for index in 0..64u64 {
                assert!(seen.insert(first(stream(seed, index), 2)));
                for layer in 0..4u64 {
                    assert!(seen.insert(first(substream(seed, index, layer), 2)));
                }
            }
        }
        // Swapping seed and index must not give the same stream.
        assert_ne!(first(stream(1, 2), 4), first(stream(2, 1), 4));
    }

    #[test]
    fn neighbouring_indices_are_uncorrelated() {
        // Bitwise agreement between the first outputs of streams (s, i) and
        // (s, i + 1): for independent streams each bit agrees with probability
        // 1/2. Over 64 · 4000 bits the count has std 256; allow 5 std.
        let n = 4000u64;
        let mut agree = 0u64;
        for i in 0..n {
            let a = first(stream(2024, i), 1)[0];
            let b = first(stream(2024, i + 1), 1)[0];
            agree += u64::from((!(a ^ b)).count_ones());
        }
        let expected = 32.0 * n as f64;
        let sd = (64.0 * n as f64 * 0.25).sqrt();
        assert!(
            (agree as f64 - expected).abs() < 5.0 * sd,
            "agreeing bits {agree}, expected {expected} ± {sd}"
        );
    }

    #[test]
    fn stream_outputs_are_uniform_bits() {
        // Each of the 64 bit positions of stream outputs is set half the time.
        let mut counts = [0u32; 64];
        let mut rng = stream(5, 5);
        let n = 20_000;
        for _ in 0..n {
            let x = rng.next_u64();
            for (b, c) in counts.iter_mut().enumerate() {
                *c += ((x >> b) & 1) as u32;
            }
        }
        let sd = (n as f64 * 0.25).sqrt();
        for (b, &c) in counts.iter().enumerate() {
            assert!(
                (f64::from(c) - n as f64 / 2.0).abs() < 5.0 * sd,
                "bit {b} set {c} times of {n}"
            );
        }
    }
}
