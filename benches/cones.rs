//! 3D layers against 2D rows: grain updates per second of the same rule (the symmetric one).
//!
//! `cargo bench --bench cones`. Three cases, each about 4e6 grain updates per iteration:
//! a 2D periodic slab of 100,000 grains per row (the 2D engine), a 3D periodic slab of
//! 300 × 300 grains per layer, 45 layers (triangular stacking) and a sieved cone of 100 layers. The
//! throughput is in grains (elements) per second; the ratio of the 3D to the 2D rate is the
//! per-grain cost of a 3D layer relative to a 2D row.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use forcelattice::engine::propagate;
use forcelattice::scenario::three_d::Scenario3d;
use forcelattice::scenario::Scenario;
use forcelattice::three_d::compute;
use serde_json::json;

fn per_grain(c: &mut Criterion) {
    let mut g = c.benchmark_group("cones/per_grain");
    let sc2 = Scenario::from_value(
        json!({"lattice": {"kind": "slab", "width": 100_000, "layers": 40},
               "rule": {"kind": "symmetric", "theta_deg": 30}, "tension": "unchecked"}),
        "bench",
    )
    .and_then(|s| s.validate())
    .expect("valid 2D scenario");
    let updates = propagate(&sc2).expect("runs").grain_updates;
    g.throughput(Throughput::Elements(updates));
    g.bench_function("2d_slab_100000x40", |b| {
        b.iter(|| propagate(std::hint::black_box(&sc2)).expect("runs"))
    });
    for (name, lattice) in [
        (
            "3d_slab_300x300x45",
            json!({"kind": "slab3d", "width": 300, "layers": 45, "sides": "periodic"}),
        ),
        (
            "3d_cone_100",
            json!({"kind": "cone", "layers": 100, "surface_slope": 1.7320508075688772}),
        ),
    ] {
        let sc3 = Scenario3d::from_value(
            json!({"lattice": lattice, "rule": {"kind": "symmetric", "theta_deg": 30}}),
            "bench",
        )
        .and_then(|s| s.validate())
        .expect("valid 3D scenario");
        let visited = compute(&sc3).expect("runs").outcome.visited;
        g.throughput(Throughput::Elements(visited));
        g.bench_function(name, |b| {
            b.iter(|| compute(std::hint::black_box(&sc3)).expect("runs"))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = criterion::Criterion::default()
        .sample_size(10)
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(2000))
        .without_plots();
    targets = per_grain
}
criterion_main!(benches);
