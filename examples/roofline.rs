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

/// `n` rounds of `A` independent multiply-add chains (8 vector registers at every level: enough
/// to cover the FMA latency on two pipes, few enough not to spill), compiled for the caller's
/// target features.
#[inline(always)]
fn fma_body<const FUSED: bool, const A: usize>(n: usize, seed: f64) -> f64 {
    let mut acc = [0.0f64; A];
    for (i, a) in acc.iter_mut().enumerate() {
        *a = seed + i as f64;
    }
    let (m, c) = (black_box(0.999_999_9), black_box(1e-7));
    for _ in 0..n {
        for a in acc.iter_mut() {
            *a = if FUSED { a.mul_add(m, c) } else { *a * m + c };
        }
    }
    acc.iter().sum()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,avx,fma")]
unsafe fn fma_avx512(n: usize, seed: f64) -> f64 {
    fma_body::<true, 64>(n, seed)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx,fma")]
unsafe fn fma_avx2(n: usize, seed: f64) -> f64 {
    fma_body::<true, 32>(n, seed)
}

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
    // peak flops: 64 accumulators, 2 flops per FMA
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
                _ => fma_body::<false, 16>(n, 1.0),
            };
            black_box(r);
        });
        let chains = match l {
            "avx512" => 64,
            "avx2" => 32,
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
