//! Wide ensembles: rows wide enough that the engine splits each layer across threads while the
//! ensemble runs realisations in parallel (a worker then takes up another realisation while it
//! waits inside a layer); each worker records into sums of its own. The sums are the same bits
//! for any thread count, and the partial file is what serde alone writes.

use forcelattice::engine::PARALLEL_MIN_WIDTH;
use forcelattice::ensemble::{self, EnsembleOptions};
use forcelattice::scenario::{Scenario, Valid};
use serde_json::json;

fn wide(samples: u64) -> Valid {
    Scenario::from_value(
        json!({
            "name": "wide-ensemble",
            "lattice": {"kind": "slab", "width": PARALLEL_MIN_WIDTH + 1000, "layers": 4, "sides": "walls"},
            "rule": {"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}},
            "load": {"grain_weight": 1.0},
            "output": {"profiles": [2], "force_histogram": {"layer": 4, "bins": 6, "max": 3}},
            "seed": 17,
            "samples": samples
        }),
        "test",
    )
    .and_then(Scenario::validate)
    .expect("valid scenario")
}

#[test]
fn wide_rows_same_sums_on_any_thread_count() {
    let sc = wide(11);
    let run = |threads: usize| {
        let opts = EnsembleOptions {
            threads,
            ..EnsembleOptions::default()
        };
        ensemble::run(&sc, &opts, None).expect("ensemble")
    };
    let one = run(1);
    assert_eq!(one.sums.count, 11);
    assert_eq!(one.sums.profiles.len(), 2);
    assert!(one.sums.profiles[1].fz.0.iter().any(|&v| v != 0));
    for threads in [2, 3] {
        let p = run(threads);
        assert_eq!(p.sums, one.sums, "{threads} threads");
        assert_eq!(
            p.to_json().expect("json"),
            one.to_json().expect("json"),
            "{threads} threads"
        );
    }
    // the sums of a resumed run (2 of 3 shards, then merged) are those of one run
    let shards: Vec<_> = (0..3)
        .map(|k| {
            let opts = EnsembleOptions {
                threads: 2,
                shard: Some((k, 3)),
                ..EnsembleOptions::default()
            };
            ensemble::run(&sc, &opts, None).expect("shard")
        })
        .collect();
    let merged = ensemble::merge(&shards).expect("merge");
    assert_eq!(merged.sums, one.sums);
}
