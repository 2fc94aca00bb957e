//! Ensemble scaling: the same noisy ensemble on 1 and 2 threads (and on all cores).
//!
//! `cargo bench --bench ensemble`. 32 realisations of the three-neighbour rule with a random
//! vertical share on a periodic slab of width 4096, 1000 layers; throughput in grain updates.

mod common;
use common::*;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use forcelattice::ensemble::{self, EnsembleOptions};
use serde_json::json;

fn scaling(c: &mut Criterion) {
    let rule = json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}});
    let sc = slab(&rule, 4096, 1000, false, 32);
    let mut g = c.benchmark_group("ensemble/three_neighbour_alpha_4096");
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut counts = vec![1, 2];
    if cores > 2 {
        counts.push(cores);
    }
    for threads in counts {
        let opts = EnsembleOptions {
            threads,
            ..Default::default()
        };
        let updates = ensemble::run(&sc, &opts, None)
            .expect("runs")
            .sums
            .grain_updates;
        g.throughput(Throughput::Elements(updates));
        g.bench_with_input(BenchmarkId::new("threads", threads), &opts, |b, opts| {
            b.iter(|| ensemble::run(std::hint::black_box(&sc), opts, None).expect("runs"))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = quick();
    targets = scaling
}
criterion_main!(benches);
