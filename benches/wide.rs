//! Wide rows and short wide ensembles (docs/performance.md, "Wide rows and ensembles"):
//! `cargo bench --bench wide`.
//!
//! - `wide/three_neighbour`: the default (checked) three-neighbour slab at width 4096 (cache
//!   resident) and 2·10⁶ (temporal blocking, `src/engine/blocked.rs`), on the global rayon pool
//!   (`RAYON_NUM_THREADS=1 cargo bench --bench wide` for one thread);
//! - `wide_ensemble/three_neighbour_alpha_1e6x16`: 4 realisations of a noisy three-neighbour slab
//!   10⁶ wide and 16 layers deep (buffers and kernels reused across a worker's realisations), on 1
//!   and 2 threads;
//! - `wide_ensemble/partial_json_1e6`: the JSON of such an ensemble's sums (partial.json and
//!   checkpoint.json, written at the end of every run: `Partial::to_json`).

mod common;
use common::*;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use forcelattice::engine::propagate;
use forcelattice::ensemble::{self, EnsembleOptions};
use serde_json::json;

fn wide(c: &mut Criterion) {
    let rule = json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5});
    let mut g = c.benchmark_group("wide/three_neighbour");
    for (width, layers) in [(4096, 4000), (2_000_000, 100)] {
        let sc = slab(&rule, width, layers, false, 1);
        g.throughput(Throughput::Elements((width * layers) as u64));
        g.bench_with_input(BenchmarkId::new("width", width), &sc, |b, sc| {
            b.iter(|| propagate(std::hint::black_box(sc)).expect("runs"))
        });
    }
    g.finish();
}

fn wide_ensemble(c: &mut Criterion) {
    let rule = json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}});
    let sc = slab(&rule, 1_000_000, 16, false, 4);
    let mut g = c.benchmark_group("wide_ensemble/three_neighbour_alpha_1e6x16");
    g.throughput(Throughput::Elements(4 * 16 * 1_000_000));
    for threads in [1, 2] {
        let opts = EnsembleOptions {
            threads,
            ..Default::default()
        };
        g.bench_with_input(BenchmarkId::new("threads", threads), &opts, |b, opts| {
            b.iter(|| ensemble::run(std::hint::black_box(&sc), opts, None).expect("runs"))
        });
    }
    g.finish();
    let p = ensemble::run(
        &slab(&rule, 1_000_000, 16, false, 2),
        &EnsembleOptions::default(),
        None,
    )
    .expect("runs");
    let mut g = c.benchmark_group("wide_ensemble");
    g.throughput(Throughput::Elements(1_000_000));
    g.bench_function("partial_json_1e6", |b| {
        b.iter(|| std::hint::black_box(&p).to_json().expect("json"))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = quick();
    targets = wide, wide_ensemble
}
criterion_main!(benches);
