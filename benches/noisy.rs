//! Noisy rules (a parameter drawn per grain) on slabs of width 1e3 to 1e6, one thread.
//!
//! `cargo bench --bench noisy`. One iteration is an ensemble run of one realisation on one thread,
//! about 4e6 grain updates (at least 16 layers); throughput counts grain updates. Random-angle
//! rules are bound by the per-grain sin/cos. Each realisation also records its base profile into
//! the exact sums (O(width) work, plus allocating its buffers), which shows at width 1e6 and 16
//! layers. Each case runs with the per-layer contact diagnostics (`tension` = `allow`, the default)
//! and without (`unchecked`).

mod common;
use common::*;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use forcelattice::ensemble::{self, EnsembleOptions};

const SAMPLES: u64 = 1;

fn noisy(c: &mut Criterion) {
    let opts = EnsembleOptions {
        threads: 1,
        ..Default::default()
    };
    for (name, rule, walls) in noisy_rules() {
        for tension in TENSION {
            let mut g = c.benchmark_group(format!("noisy/{name}/{tension}"));
            for width in WIDTHS {
                let mut layers = (UPDATES / (width * SAMPLES as usize)).max(16);
                if name == "symmetric_angle" || name == "asymmetric_angles" {
                    // a random contact angle in a two-neighbour rule gives a negative diffusion
                    // constant: a tensile alternating pattern grows with depth and leaves the exact
                    // accumulator's range after a few hundred layers (see docs/performance.md)
                    layers = layers.min(300);
                }
                let sc = slab_with(&rule, width, layers, walls, SAMPLES, tension);
                let updates = ensemble::run(&sc, &opts, None)
                    .expect("runs")
                    .sums
                    .grain_updates;
                g.throughput(Throughput::Elements(updates));
                g.bench_with_input(BenchmarkId::from_parameter(width), &sc, |b, sc| {
                    b.iter(|| ensemble::run(std::hint::black_box(sc), &opts, None).expect("runs"))
                });
            }
            g.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = quick();
    targets = noisy
}
criterion_main!(benches);
