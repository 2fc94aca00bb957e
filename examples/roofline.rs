//! The machine's roofline, measured: copy bandwidth (`dst = k·src`, L1-, L2-resident and from
//! memory) and peak double-precision flops (independent fused multiply-adds), at AVX-512, AVX2
//! and baseline SSE2 (a multiply and an add).
//!
//! `cargo run --release --example roofline` prints one line per measurement: the best of several
//! repetitions, in GB/s (bytes read + bytes written, as a `copy` moves them; write-allocate
//! traffic not counted) and GFlop/s (an FMA counts 2). On a shared machine the best repetition is
//! the one least disturbed by other tenants. `docs/performance.md` places the kernels against it.

use std::hint::black_box;
use std::time::Instant;

/// Best time of `reps` calls of `f`, in seconds.
fn best(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut b = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        f();
        b = b.min(t.elapsed().as_secs_f64());
    }
    b
}

/// `n` rounds of `A` independent multiply-add chains in plain Rust (baseline SSE2 has no FMA: a
/// multiply and an add, the same 2 flops).
#[inline(always)]
fn fma_body<const A: usize>(n: usize, seed: f64) -> f64 {
    let mut acc = [0.0f64; A];
    for (i, a) in acc.iter_mut().enumerate() {
        *a = seed + i as f64;
    }
    let (m, c) = (black_box(0.999_999_9), black_box(1e-7));
    for _ in 0..n {
        for a in acc.iter_mut() {
            *a = *a * m + c;
        }
    }
    acc.iter().sum()
}

/// Independent FMA chains held in vector registers, written with explicit intrinsics (the
/// auto-vectoriser left the AVX2 version of the plain loop scalar): `CHAINS` registers of
/// `$lanes` lanes, enough to cover the FMA latency on two pipes.
macro_rules! fma_probe {
    ($name:ident, $feat:literal, $v:ty, $lanes:expr, $set1:ident, $fmadd:ident, $store:ident) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feat)]
        unsafe fn $name(n: usize, seed: f64) -> f64 {
            use std::arch::x86_64::*;
            const CHAINS: usize = 10;
            let (m, c) = ($set1(black_box(0.999_999_9)), $set1(black_box(1e-7)));
            let mut acc: [$v; CHAINS] = [$set1(seed); CHAINS];
            for (i, a) in acc.iter_mut().enumerate() {
                *a = $set1(seed + i as f64);
            }
            for _ in 0..n {
                for a in acc.iter_mut() {
                    *a = $fmadd(*a, m, c);
                }
            }
            let mut out = [0.0f64; $lanes];
            let mut total = 0.0;
            for a in acc {
                $store(out.as_mut_ptr(), a);
                total += out.iter().sum::<f64>();
            }
            total
        }
    };
}

fma_probe!(
    fma_avx512,
    "avx512f,avx2,avx,fma",
    __m512d,
    8,
    _mm512_set1_pd,
    _mm512_fmadd_pd,
    _mm512_storeu_pd
);
fma_probe!(
    fma_avx2,
    "avx2,avx,fma",
    __m256d,
    4,
    _mm256_set1_pd,
    _mm256_fmadd_pd,
    _mm256_storeu_pd
);

/// `dst = k · src`: one load, one multiply and one store per element (not turned into `memcpy`).
#[inline(always)]
fn copy_body(dst: &mut [f64], src: &[f64]) {
    let k = black_box(1.000_000_1);
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s * k;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,avx")]
unsafe fn copy_avx512(dst: &mut [f64], src: &[f64]) {
    copy_body(dst, src)
}

fn main() {
    let levels: Vec<&str> = {
        let mut v = vec!["portable"];
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                v.push("avx2");
            }
            if is_x86_feature_detected!("avx512f") {
                v.push("avx512");
            }
        }
        v
    };
    // peak flops: independent chains, 2 flops per FMA
    let n = 2_000_000;
    for &l in &levels {
        let t = best(5, || {
            let r = match l {
                // SAFETY: the features were detected above
                #[cfg(target_arch = "x86_64")]
                "avx512" => unsafe { fma_avx512(n, 1.0) },
                // SAFETY: likewise
                #[cfg(target_arch = "x86_64")]
                "avx2" => unsafe { fma_avx2(n, 1.0) },
                // baseline SSE2 has no FMA: a multiply and an add (the same 2 flops)
                _ => fma_body::<16>(n, 1.0),
            };
            black_box(r);
        });
        // flops per round: chains × lanes (10 registers of 8 or 4 lanes; 16 scalars in 8 SSE2
        // registers)
        let chains = match l {
            "avx512" => 80,
            "avx2" => 40,
            _ => 16,
        };
        println!(
            "peak fma {l:>8}: {:.1} GFlop/s",
            (n * chains * 2) as f64 / t / 1e9
        );
    }
    // copy bandwidth: L1 (16 KiB each way), L2 (512 KiB), memory (256 MiB)
    for (what, len, reps) in [
        ("L1  (2 × 16 KiB)", 2048, 200_000),
        ("L2  (2 × 512 KiB)", 65_536, 4_000),
        ("DRAM (2 × 256 MiB)", 32 << 20, 5),
    ] {
        let src = vec![1.0f64; len];
        let mut dst = vec![0.0f64; len];
        let inner = (reps / 5).max(1);
        let t = best(5, || {
            for _ in 0..inner {
                #[cfg(target_arch = "x86_64")]
                if levels.contains(&"avx512") {
                    // SAFETY: avx512f was detected
                    unsafe { copy_avx512(&mut dst, black_box(&src)) };
                    continue;
                }
                copy_body(&mut dst, black_box(&src));
            }
            black_box(&dst);
        });
        println!(
            "copy {what}: {:.1} GB/s (read + write)",
            (2 * 8 * len * inner) as f64 / t / 1e9
        );
    }
}
