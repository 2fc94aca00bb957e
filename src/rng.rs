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

// Lane loops index several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use crate::arch::Isa;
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

/// The four state words derived from key words by the mixing documented in the module.
fn keyed_words(words: &[u64]) -> [u64; 4] {
    let mut s = [0u64; 4];
    for (j, sj) in s.iter_mut().enumerate() {
        let mut h = mix64((j as u64 + 1).wrapping_mul(GAMMA));
        for &w in words {
            h = mix64(h ^ w);
        }
        *sj = mix64(h ^ words.len() as u64);
    }
    s
}

/// Derives a generator from key words by the mixing documented in the module.
fn keyed(words: &[u64]) -> LatticeRng {
    let mut bytes = [0u8; 32];
    for (chunk, w) in bytes.chunks_exact_mut(8).zip(keyed_words(words)) {
        chunk.copy_from_slice(&w.to_le_bytes());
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

/// Independent xoshiro256++ lanes of a [`BlockRng`].
pub const LANES: usize = 8;
/// Rounds (outputs per lane) generated per refill of a [`BlockRng`].
const ROUNDS: usize = 64;
/// Values buffered by a [`BlockRng`].
const BUFFERED: usize = LANES * ROUNDS;
/// Key word separating the lanes of a [`BlockRng`] from every [`stream`] and [`substream`].
const BLOCK_TAG: u64 = 0x424C_4F43_4B52_4E47; // "BLOCKRNG"

/// The generator of one realisation of an ensemble: [`LANES`] interleaved xoshiro256++ lanes,
/// generated in bulk (vectorised) and buffered.
///
/// **Sequence.** Lane `l` (0 ≤ l < 8) of [`block_stream`]`(seed, index)` is the xoshiro256++
/// generator whose state words are derived from the four key words `(seed, index, l, BLOCK_TAG)`
/// by the mixing of the module documentation (`BLOCK_TAG = 0x424C4F434B524E47`). Draw number `k`
/// of the realisation is output number `k / 8` of lane `k % 8`. The sequence is fixed by this
/// definition: it does not depend on the buffer size, the CPU's vector width or the thread.
///
/// A scalar xoshiro256++ has a serial dependency from one output to the next (about 1 ns per
/// value here); eight independent lanes advance together in one 512-bit (or two 256-bit) vector
/// registers, a tenth of that cost per value. Refills run at the instruction-set level of the
/// [`Isa`] token detected once when the generator is made ([`Isa::detect`]: `FORCELATTICE_ISA`
/// applies); the lane arithmetic is integer, so every level gives the same values.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BlockRng {
    /// State word `w` of lane `l` is `s[w][l]`.
    s: [[u64; LANES]; 4],
    buf: Box<[u64; BUFFERED]>,
    /// Next unread value of `buf` (`BUFFERED`: empty).
    pos: usize,
    /// The instruction-set level refills run at (detected once, when the generator is made).
    isa: Isa,
}

/// The generator of realisation `index` of a run with seed `seed` (ensembles).
pub fn block_stream(seed: u64, index: u64) -> BlockRng {
    let mut s = [[0u64; LANES]; 4];
    for l in 0..LANES {
        let w = keyed_words(&[seed, index, l as u64, BLOCK_TAG]);
        for (j, wj) in w.iter().enumerate() {
            s[j][l] = *wj;
        }
    }
    BlockRng {
        s,
        buf: Box::new([0; BUFFERED]),
        pos: BUFFERED,
        isa: Isa::detect(),
    }
}

#[inline(always)]
fn refill_body(s: &mut [[u64; LANES]; 4], buf: &mut [u64; BUFFERED]) {
    let [mut s0, mut s1, mut s2, mut s3] = *s;
    for r in 0..ROUNDS {
        let out = &mut buf[r * LANES..(r + 1) * LANES];
        for l in 0..LANES {
            out[l] = s0[l]
                .wrapping_add(s3[l])
                .rotate_left(23)
                .wrapping_add(s0[l]);
            let t = s1[l] << 17;
            s2[l] ^= s0[l];
            s3[l] ^= s1[l];
            s1[l] ^= s2[l];
            s0[l] ^= s3[l];
            s2[l] ^= t;
            s3[l] = s3[l].rotate_left(45);
        }
    }
    *s = [s0, s1, s2, s3];
}

/// Whole rounds of the lanes straight into `out` (`out.len()` a multiple of [`LANES`]), mapped by
/// `f`: the same values, in the same order, as refilling the buffer and reading it.
#[inline(always)]
fn generate_map(s: &mut [[u64; LANES]; 4], out: &mut [f64], f: &impl Fn(u64) -> f64) {
    let [mut s0, mut s1, mut s2, mut s3] = *s;
    for chunk in out.chunks_exact_mut(LANES) {
        // one round of the lanes (integer only, vectorised as `refill_body` is), then `f` over it
        // in a loop of its own (with `f` inside the round the compiler left both scalar)
        let mut u = [0u64; LANES];
        for l in 0..LANES {
            u[l] = s0[l]
                .wrapping_add(s3[l])
                .rotate_left(23)
                .wrapping_add(s0[l]);
            let t = s1[l] << 17;
            s2[l] ^= s0[l];
            s3[l] ^= s1[l];
            s1[l] ^= s2[l];
            s0[l] ^= s3[l];
            s2[l] ^= t;
            s3[l] = s3[l].rotate_left(45);
        }
        for l in 0..LANES {
            chunk[l] = f(u[l]);
        }
    }
    *s = [s0, s1, s2, s3];
}

crate::arch::multiversioned! {
    /// Generate the next `BUFFERED` values of the lanes into `buf`, compiled for the level of
    /// `isa` (integer operations only: every level gives the same values).
    fn refill_lanes(s: &mut [[u64; LANES]; 4], buf: &mut [u64; BUFFERED]) -> () = refill_body
}

impl BlockRng {
    /// Generate the next `BUFFERED` values (all SIMD levels give the same integers).
    #[cold]
    fn refill(&mut self) {
        refill_lanes(self.isa, &mut self.s, &mut self.buf);
        self.pos = 0;
    }

    /// The next value of the sequence.
    #[inline(always)]
    pub fn next_u64(&mut self) -> u64 {
        if self.pos == BUFFERED {
            self.refill();
        }
        let v = self.buf[self.pos];
        self.pos += 1;
        v
    }

    /// `out[i] = f(next value)` for each `i` in order, from whole runs of the buffer (so `f` is
    /// applied in a loop the compiler can vectorise). Whole rounds that start on an empty buffer
    /// are generated straight into `out`, with `f` applied in the same loop (no buffer pass).
    #[inline(always)]
    pub fn fill_map(&mut self, out: &mut [f64], f: impl Fn(u64) -> f64) {
        let mut done = 0;
        if self.pos == BUFFERED && out.len() >= LANES {
            let rounds = out.len() / LANES;
            generate_map(&mut self.s, &mut out[..rounds * LANES], &f);
            done = rounds * LANES;
        }
        while done < out.len() {
            if self.pos == BUFFERED {
                self.refill();
            }
            let take = (out.len() - done).min(BUFFERED - self.pos);
            let src = &self.buf[self.pos..self.pos + take];
            for (o, &u) in out[done..done + take].iter_mut().zip(src) {
                *o = f(u);
            }
            self.pos += take;
            done += take;
        }
    }
}

impl rand::TryRng for BlockRng {
    type Error = core::convert::Infallible;

    #[inline(always)]
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        // the upper bits, as xoshiro256++ itself does
        Ok((self.next_u64() >> 32) as u32)
    }

    #[inline(always)]
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.next_u64())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        for chunk in dst.chunks_mut(8) {
            let v = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&v[..chunk.len()]);
        }
        Ok(())
    }
}

/// A source of random draws: any [`rand::Rng`], plus bulk mapping of raw 64-bit values (the
/// sampler's fast path for uniform laws).
pub trait Draws: rand::Rng {
    /// `out[i] = f(next u64)` for each `i`, in order.
    #[inline(always)]
    fn fill_map(&mut self, out: &mut [f64], f: impl Fn(u64) -> f64) {
        for o in out {
            *o = f(self.next_u64());
        }
    }
}

impl Draws for LatticeRng {}

impl Draws for BlockRng {
    #[inline(always)]
    fn fill_map(&mut self, out: &mut [f64], f: impl Fn(u64) -> f64) {
        BlockRng::fill_map(self, out, f)
    }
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
    fn block_lanes_are_keyed_xoshiro256plusplus_interleaved() {
        let mut b = block_stream(42, 7);
        let mut lanes: Vec<LatticeRng> = (0..LANES as u64)
            .map(|l| keyed(&[42, 7, l, BLOCK_TAG]))
            .collect();
        // across several refills, and through both access paths
        for k in 0..3 * BUFFERED + 5 {
            let want = lanes[k % LANES].next_u64();
            if k % 3 == 0 {
                let mut one = [0.0];
                b.fill_map(&mut one, f64::from_bits);
                assert_eq!(one[0].to_bits(), want, "draw {k}");
            } else {
                assert_eq!(b.next_u64(), want, "draw {k}");
            }
        }
    }

    #[test]
    fn long_fills_match_the_lane_sequence() {
        // runs that start on an empty buffer are generated straight into the output
        let mut b = block_stream(3, 4);
        let mut lanes: Vec<LatticeRng> = (0..LANES as u64)
            .map(|l| keyed(&[3, 4, l, BLOCK_TAG]))
            .collect();
        let mut k = 0usize;
        for len in [3usize, 1000, 509, 8, 2048, 1, 77] {
            let mut out = vec![0.0; len];
            b.fill_map(&mut out, f64::from_bits);
            for (j, v) in out.iter().enumerate() {
                assert_eq!(
                    v.to_bits(),
                    lanes[k % LANES].next_u64(),
                    "fill of {len}, value {j}"
                );
                k += 1;
            }
        }
    }

    #[test]
    fn block_stream_values_are_stable() {
        let mut b = block_stream(42, 7);
        let got: Vec<u64> = (0..4).map(|_| b.next_u64()).collect();
        assert_eq!(got, BLOCK_42_7);
    }

    // Computed by an independent (Python) implementation of the key mixing and xoshiro256++:
    // the first output of lanes 0..3 of block_stream(42, 7).
    const BLOCK_42_7: [u64; 4] = [
        11868423413840615071,
        616811088141808419,
        12806353000590809126,
        15983524390372847313,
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
