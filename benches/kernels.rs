//! Deterministic rules on slabs of width 1e3 to 1e6: grain updates per second.
//!
//! `cargo bench --bench kernels`. One iteration propagates a slab with unit grain weight through
//! about 4e6 grain updates; throughput is reported in grain updates (elements) per second. Rows of
//! at least `PARALLEL_MIN_WIDTH` grains are split across threads (all cores). Each case runs with
//! the per-layer contact diagnostics (`tension` = `allow`, the default) and without (`unchecked`).

mod common;
use common::*;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use forcelattice::engine::propagate;

fn deterministic(c: &mut Criterion) {
    for (name, rule, walls) in deterministic_rules() {
        for tension in TENSION {
            let mut g = c.benchmark_group(format!("deterministic/{name}/{tension}"));
            for width in WIDTHS {
                let sc = slab_with(&rule, width, layers_for(width), walls, 1, tension);
                let updates = propagate(&sc).expect("runs").grain_updates;
                g.throughput(Throughput::Elements(updates));
                g.bench_with_input(BenchmarkId::from_parameter(width), &sc, |b, sc| {
                    b.iter(|| propagate(std::hint::black_box(sc)).expect("runs"))
                });
            }
            g.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = quick();
    targets = deterministic
}
criterion_main!(benches);
