//! Explicit SIMD vectors of `f64` behind the [`Isa`] token: [`Simd`] is implemented by one
//! zero-sized token type per level ([`V512`] for AVX-512, [`V256`] for AVX2, [`V128`] for the
//! portable baseline), and a token value exists only when its level was proven by an [`Isa`]
//! (`V512::new(isa)` is `None` below AVX-512). Code generic over `S: Simd` is written once and
//! runs, through [`with_simd!`](crate::arch::with_simd), as real 8-, 4- or 2-lane vector code,
//! with no help from the auto-vectoriser (which turns loops that keep folds in registers into
//! scalar code).
//!
//! Every operation is one IEEE operation per lane (`add`, `sub`, `mul`, `div`; never a fused
//! multiply-add), so vector code gives the bits of the same expression evaluated lane by lane in
//! scalar code. `min(a, b)` is `if a < b { a } else { b }` and `max(a, b)` is
//! `if a > b { a } else { b }` lane by lane, exactly (that is what `minpd`/`maxpd` compute,
//! NaN and signed-zero cases included).
//!
//! The AVX2 and AVX-512 methods are `#[inline(always)]` wrappers of `std::arch` intrinsics: they
//! are meant to be inlined into a function compiled with the level's target features (the
//! versions [`multiversioned!`](crate::arch::multiversioned) makes), where each becomes one
//! instruction.

use super::Isa;

/// A vector of `f64` lanes at one instruction-set level. Methods take the token `self`, whose
/// existence proves that the CPU runs the level's instructions.
pub trait Simd: Copy {
    /// Lanes per vector.
    const LANES: usize;
    /// The vector type.
    type V: Copy;
    /// Every lane `v`.
    fn splat(self, v: f64) -> Self::V;
    /// Lanes `s[0..LANES]` (panics if `s` is shorter).
    fn load(self, s: &[f64]) -> Self::V;
    /// Writes the lanes to `d[0..LANES]` (panics if `d` is shorter).
    fn store(self, d: &mut [f64], v: Self::V);
    /// Lanes `*p .. *p.add(LANES)`, unaligned.
    ///
    /// # Safety
    /// `p .. p + LANES` must be readable `f64`s of one allocation.
    unsafe fn load_ptr(self, p: *const f64) -> Self::V;
    /// Writes the lanes to `*p .. *p.add(LANES)`, unaligned.
    ///
    /// # Safety
    /// `p .. p + LANES` must be writable `f64`s of one allocation, not aliased by a live
    /// reference.
    unsafe fn store_ptr(self, p: *mut f64, v: Self::V);
    /// `a + b` lane by lane.
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a − b` lane by lane.
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a · b` lane by lane.
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a / b` lane by lane.
    fn div(self, a: Self::V, b: Self::V) -> Self::V;
    /// `if a < b { a } else { b }` lane by lane.
    fn min(self, a: Self::V, b: Self::V) -> Self::V;
    /// `if a > b { a } else { b }` lane by lane.
    fn max(self, a: Self::V, b: Self::V) -> Self::V;
    /// The pulls among the lanes of `v`: `(if v < 0 { 1 } else { 0 }, if v < 0 { v } else { −∞ })`
    /// lane by lane.
    fn pulls(self, v: Self::V) -> (Self::V, Self::V);
}

/// The portable level: two lanes in plain Rust (SSE2 registers on x86-64).
#[derive(Clone, Copy, Debug)]
pub struct V128(());

impl V128 {
    /// The portable token: every CPU runs it.
    pub fn new(_isa: Isa) -> V128 {
        V128(())
    }
}

impl Simd for V128 {
    const LANES: usize = 2;
    type V = [f64; 2];
    #[inline(always)]
    fn splat(self, v: f64) -> [f64; 2] {
        [v; 2]
    }
    #[inline(always)]
    fn load(self, s: &[f64]) -> [f64; 2] {
        [s[0], s[1]]
    }
    #[inline(always)]
    fn store(self, d: &mut [f64], v: [f64; 2]) {
        d[..2].copy_from_slice(&v);
    }
    #[inline(always)]
    unsafe fn load_ptr(self, p: *const f64) -> [f64; 2] {
        // SAFETY: the caller promises two readable f64 from p
        unsafe { [*p, *p.add(1)] }
    }
    #[inline(always)]
    unsafe fn store_ptr(self, p: *mut f64, v: [f64; 2]) {
        // SAFETY: the caller promises two writable, unaliased f64 from p
        unsafe {
            *p = v[0];
            *p.add(1) = v[1];
        }
    }
    #[inline(always)]
    fn add(self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] + b[0], a[1] + b[1]]
    }
    #[inline(always)]
    fn sub(self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] - b[0], a[1] - b[1]]
    }
    #[inline(always)]
    fn mul(self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] * b[0], a[1] * b[1]]
    }
    #[inline(always)]
    fn div(self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [a[0] / b[0], a[1] / b[1]]
    }
    #[inline(always)]
    fn min(self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [
            if a[0] < b[0] { a[0] } else { b[0] },
            if a[1] < b[1] { a[1] } else { b[1] },
        ]
    }
    #[inline(always)]
    fn max(self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [
            if a[0] > b[0] { a[0] } else { b[0] },
            if a[1] > b[1] { a[1] } else { b[1] },
        ]
    }
    #[inline(always)]
    fn pulls(self, v: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let one = |x: f64| if x < 0.0 { 1.0 } else { 0.0 };
        let pull = |x: f64| if x < 0.0 { x } else { f64::NEG_INFINITY };
        ([one(v[0]), one(v[1])], [pull(v[0]), pull(v[1])])
    }
}

#[cfg(target_arch = "x86_64")]
pub use x86::{V256, V512};

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Simd;
    use crate::arch::{Isa, Level};
    use std::arch::x86_64::*;

    /// The AVX2 level: four lanes in a `ymm` register. Made only from an [`Isa`] at level AVX2
    /// or above.
    #[derive(Clone, Copy, Debug)]
    pub struct V256(());

    impl V256 {
        /// The AVX2 token, if `isa` allows AVX2.
        pub fn new(isa: Isa) -> Option<V256> {
            (isa.level() >= Level::Avx2).then_some(V256(()))
        }
    }

    /// The AVX-512 level: eight lanes in a `zmm` register. Made only from an [`Isa`] at level
    /// AVX-512.
    #[derive(Clone, Copy, Debug)]
    pub struct V512(());

    impl V512 {
        /// The AVX-512 token, if `isa` allows AVX-512.
        pub fn new(isa: Isa) -> Option<V512> {
            (isa.level() >= Level::Avx512).then_some(V512(()))
        }
    }

    // SAFETY (every `unsafe` block below): a `V256` exists only when an `Isa` of level AVX2 or
    // above was shown to `V256::new`, and such an `Isa` exists only after `Isa::best` detected
    // avx2, avx and fma on this CPU (or the caller of `Isa::new_unchecked` vouched for them);
    // likewise a `V512` proves avx512f (with dq and vl). The intrinsics called need no more than
    // those features. Loads and stores go through slices whose length was checked first
    // (`assert!`), and they are the unaligned forms.
    impl Simd for V256 {
        const LANES: usize = 4;
        type V = __m256d;
        #[inline(always)]
        fn splat(self, v: f64) -> __m256d {
            unsafe { _mm256_set1_pd(v) }
        }
        #[inline(always)]
        fn load(self, s: &[f64]) -> __m256d {
            assert!(s.len() >= 4);
            unsafe { _mm256_loadu_pd(s.as_ptr()) }
        }
        #[inline(always)]
        fn store(self, d: &mut [f64], v: __m256d) {
            assert!(d.len() >= 4);
            unsafe { _mm256_storeu_pd(d.as_mut_ptr(), v) }
        }
        #[inline(always)]
        unsafe fn load_ptr(self, p: *const f64) -> __m256d {
            // and the caller promises 4 readable f64 from p
            unsafe { _mm256_loadu_pd(p) }
        }
        #[inline(always)]
        unsafe fn store_ptr(self, p: *mut f64, v: __m256d) {
            // and the caller promises 4 writable, unaliased f64 from p
            unsafe { _mm256_storeu_pd(p, v) }
        }
        #[inline(always)]
        fn add(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_add_pd(a, b) }
        }
        #[inline(always)]
        fn sub(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_sub_pd(a, b) }
        }
        #[inline(always)]
        fn mul(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_mul_pd(a, b) }
        }
        #[inline(always)]
        fn div(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_div_pd(a, b) }
        }
        #[inline(always)]
        fn min(self, a: __m256d, b: __m256d) -> __m256d {
            // vminpd: a < b ? a : b per lane (b when either is NaN or both are zeros)
            unsafe { _mm256_min_pd(a, b) }
        }
        #[inline(always)]
        fn max(self, a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_max_pd(a, b) }
        }
        #[inline(always)]
        fn pulls(self, v: __m256d) -> (__m256d, __m256d) {
            unsafe {
                // all-ones lanes where v < 0 (ordered: NaN is no pull)
                let m = _mm256_cmp_pd::<_CMP_LT_OQ>(v, _mm256_setzero_pd());
                (
                    _mm256_and_pd(m, _mm256_set1_pd(1.0)),
                    _mm256_blendv_pd(_mm256_set1_pd(f64::NEG_INFINITY), v, m),
                )
            }
        }
    }

    impl Simd for V512 {
        const LANES: usize = 8;
        type V = __m512d;
        #[inline(always)]
        fn splat(self, v: f64) -> __m512d {
            unsafe { _mm512_set1_pd(v) }
        }
        #[inline(always)]
        fn load(self, s: &[f64]) -> __m512d {
            assert!(s.len() >= 8);
            unsafe { _mm512_loadu_pd(s.as_ptr()) }
        }
        #[inline(always)]
        fn store(self, d: &mut [f64], v: __m512d) {
            assert!(d.len() >= 8);
            unsafe { _mm512_storeu_pd(d.as_mut_ptr(), v) }
        }
        #[inline(always)]
        unsafe fn load_ptr(self, p: *const f64) -> __m512d {
            // and the caller promises 8 readable f64 from p
            unsafe { _mm512_loadu_pd(p) }
        }
        #[inline(always)]
        unsafe fn store_ptr(self, p: *mut f64, v: __m512d) {
            // and the caller promises 8 writable, unaliased f64 from p
            unsafe { _mm512_storeu_pd(p, v) }
        }
        #[inline(always)]
        fn add(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_add_pd(a, b) }
        }
        #[inline(always)]
        fn sub(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_sub_pd(a, b) }
        }
        #[inline(always)]
        fn mul(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_mul_pd(a, b) }
        }
        #[inline(always)]
        fn div(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_div_pd(a, b) }
        }
        #[inline(always)]
        fn min(self, a: __m512d, b: __m512d) -> __m512d {
            // vminpd: a < b ? a : b per lane (b when either is NaN or both are zeros)
            unsafe { _mm512_min_pd(a, b) }
        }
        #[inline(always)]
        fn max(self, a: __m512d, b: __m512d) -> __m512d {
            unsafe { _mm512_max_pd(a, b) }
        }
        #[inline(always)]
        fn pulls(self, v: __m512d) -> (__m512d, __m512d) {
            unsafe {
                // lanes where v < 0 (ordered: NaN is no pull)
                let m = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(v, _mm512_setzero_pd());
                (
                    _mm512_maskz_mov_pd(m, _mm512_set1_pd(1.0)),
                    _mm512_mask_blend_pd(m, _mm512_set1_pd(f64::NEG_INFINITY), v),
                )
            }
        }
    }
}

/// Runs `$body` with `$s` bound to the widest [`Simd`] token the [`Isa`] `$isa` allows (the
/// body is instantiated once per level). Use inside a function compiled for that level
/// ([`multiversioned!`](crate::arch::multiversioned)) so that the vector operations inline.
macro_rules! with_simd {
    ($isa:expr, |$s:ident| $body:expr) => {{
        let isa: $crate::arch::Isa = $isa;
        match isa.level() {
            #[cfg(target_arch = "x86_64")]
            $crate::arch::Level::Avx512 => match $crate::arch::simd::V512::new(isa) {
                Some($s) => $body,
                None => {
                    let $s = $crate::arch::simd::V128::new(isa);
                    $body
                }
            },
            #[cfg(target_arch = "x86_64")]
            $crate::arch::Level::Avx2 => match $crate::arch::simd::V256::new(isa) {
                Some($s) => $body,
                None => {
                    let $s = $crate::arch::simd::V128::new(isa);
                    $body
                }
            },
            _ => {
                let $s = $crate::arch::simd::V128::new(isa);
                $body
            }
        }
    }};
}

pub(crate) use with_simd;

#[cfg(test)]
mod tests {
    use super::*;

    /// The lane operations against the scalar expressions they stand for, every level the CPU
    /// has, including NaN, signed zeros and infinities.
    #[test]
    fn lanes_are_the_scalar_operations() {
        let a = [1.5, -0.0, 0.0, f64::NAN, 3.0, f64::INFINITY, -2.0, 1e-310];
        let b = [0.1, 0.0, -0.0, 1.0, f64::NAN, -1.0, -2.0, 7.0];
        fn check<S: Simd>(s: S, a: &[f64; 8], b: &[f64; 8]) {
            for c in (0..8).step_by(S::LANES) {
                let (va, vb) = (s.load(&a[c..]), s.load(&b[c..]));
                let mut out = [0.0; 8];
                type Op = fn(f64, f64) -> f64;
                let ops: [(&str, Op); 6] = [
                    ("add", |x, y| x + y),
                    ("sub", |x, y| x - y),
                    ("mul", |x, y| x * y),
                    ("div", |x, y| x / y),
                    ("min", |x, y| if x < y { x } else { y }),
                    ("max", |x, y| if x > y { x } else { y }),
                ];
                for (name, f) in ops {
                    let v = match name {
                        "add" => s.add(va, vb),
                        "sub" => s.sub(va, vb),
                        "mul" => s.mul(va, vb),
                        "div" => s.div(va, vb),
                        "min" => s.min(va, vb),
                        _ => s.max(va, vb),
                    };
                    s.store(&mut out[c..], v);
                    for l in 0..S::LANES {
                        let want = f(a[c + l], b[c + l]);
                        assert_eq!(
                            out[c + l].to_bits(),
                            want.to_bits(),
                            "{name} lane {l} of {} lanes",
                            S::LANES
                        );
                    }
                }
                let (one, pull) = s.pulls(va);
                let mut o2 = [0.0; 8];
                s.store(&mut out[c..], one);
                s.store(&mut o2[c..], pull);
                for l in 0..S::LANES {
                    let x = a[c + l];
                    assert_eq!(
                        out[c + l],
                        if x < 0.0 { 1.0 } else { 0.0 },
                        "pull count of {x}"
                    );
                    let want = if x < 0.0 { x } else { f64::NEG_INFINITY };
                    assert_eq!(o2[c + l].to_bits(), want.to_bits(), "pull of {x}");
                }
                s.store(&mut out[c..], s.splat(a[c]));
                assert_eq!(out[c + S::LANES - 1].to_bits(), a[c].to_bits());
            }
        }
        for isa in Isa::available() {
            with_simd!(isa, |s| check(s, &a, &b));
        }
    }
}
