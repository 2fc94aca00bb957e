//! Random-number generation for noisy rules: which generator is fastest here.
//!
//! `cargo bench --bench rng`. Fills a row of 4096 uniform doubles per iteration with:
//! - `scalar_xoshiro`: one xoshiro256++ stream (`rng::stream`, what ensembles used before),
//!   through `Sampler::fill`;
//! - `block_xoshiro`: eight interleaved xoshiro256++ lanes generated in bulk (`rng::block_stream`,
//!   what ensembles use now), through `Sampler::fill`;
//! - `counter_splitmix`: a counter-based generator, `mix64(key + k·γ)` (SplitMix64 output of
//!   draw number k), computed in a vectorisable loop: the alternative to buffering.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use forcelattice::noise::Param;
use forcelattice::rng::{block_stream, mix64, stream};
use forcelattice::rules::three_neighbour::ALPHA_RANGE;

const N: usize = 4096;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,avx")]
unsafe fn counter_fill_avx512(key: u64, start: u64, out: &mut [f64]) {
    counter_fill(key, start, out)
}

#[inline(always)]
fn counter_fill(key: u64, start: u64, out: &mut [f64]) {
    for (k, o) in out.iter_mut().enumerate() {
        let u = mix64(key.wrapping_add((start + k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)));
        *o = f64::from_bits((u >> 12) | 0x3FF0_0000_0000_0000) - 1.0;
    }
}

fn generators(c: &mut Criterion) {
    let s = Param::Uniform { lo: 0.0, hi: 1.0 }
        .sampler("q", ALPHA_RANGE)
        .expect("valid");
    let mut out = vec![0.0; N];
    let mut g = c.benchmark_group("rng/uniform_row_4096");
    g.throughput(Throughput::Elements(N as u64));
    let mut scalar = stream(1, 2);
    g.bench_function("scalar_xoshiro", |b| {
        b.iter(|| s.fill(&mut scalar, std::hint::black_box(&mut out)))
    });
    let mut block = block_stream(1, 2);
    g.bench_function("block_xoshiro", |b| {
        b.iter(|| s.fill(&mut block, std::hint::black_box(&mut out)))
    });
    let mut counter = 0u64;
    let avx512 = cfg!(target_arch = "x86_64") && std::arch::is_x86_feature_detected!("avx512dq");
    g.bench_function("counter_splitmix", |b| {
        b.iter(|| {
            #[cfg(target_arch = "x86_64")]
            if avx512 {
                // SAFETY: guarded by the runtime feature check above.
                unsafe { counter_fill_avx512(0x1234, counter, &mut out) };
                counter += N as u64;
                return;
            }
            counter_fill(0x1234, counter, &mut out);
            counter += N as u64;
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = criterion::Criterion::default()
        .sample_size(20)
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(1000))
        .without_plots();
    targets = generators
}
criterion_main!(benches);
