//! Quick throughput probe:
//! `cargo run --release --example throughput -- RULE_JSON WIDTH LAYERS [REPS [SAMPLES [THREADS]]]`.
//!
//! Runs a periodic slab with unit grain weight and prints the best grain-update rate of REPS runs
//! (wall clock), then the rate per CPU second over all runs (process CPU time from
//! `/proc/self/stat`, Linux only: on a shared machine this is the better per-core figure).
//! Noisy rules run SAMPLES realisations (default 4) per repetition through the ensemble engine on
//! THREADS threads (default 1). `TENSION=unchecked` (or `forbid`) sets the scenario's `tension` key
//! (default `allow`: the per-layer contact diagnostics run); `SIDES=walls` gives the slab walls
//! (Trollope's rule needs them). Used to iterate on kernels; the criterion benches in `benches/` are the reference.

use forcelattice::engine::propagate;
use forcelattice::ensemble::{self, EnsembleOptions};
use forcelattice::scenario::Scenario;
use std::time::Instant;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let rule: serde_json::Value = serde_json::from_str(&a[1]).expect("rule JSON");
    let width: usize = a[2].parse().expect("width");
    let layers: usize = a[3].parse().expect("layers");
    let reps: usize = a.get(4).map(|s| s.parse().expect("reps")).unwrap_or(5);
    let samples: u64 = a.get(5).map(|s| s.parse().expect("samples")).unwrap_or(4);
    let threads: usize = a.get(6).map(|s| s.parse().expect("threads")).unwrap_or(1);
    let sc = Scenario::from_value(
        serde_json::json!({
            "name": "probe",
            "lattice": {"kind": "slab", "width": width, "layers": layers, "sides": std::env::var("SIDES").unwrap_or_else(|_| "periodic".into())},
            "rule": rule,
            "load": {"grain_weight": 1.0},
            "samples": samples,
            "seed": 1,
            "tension": std::env::var("TENSION").unwrap_or_else(|_| "allow".into())
        }),
        "probe",
    )
    .and_then(Scenario::validate)
    .expect("scenario");
    let mut best = 0.0f64;
    let cpu0 = cpu_seconds();
    let mut total = 0u64;
    for _ in 0..reps {
        let t = Instant::now();
        let updates = if sc.rule.is_noisy() {
            let opts = EnsembleOptions {
                threads,
                ..Default::default()
            };
            ensemble::run(&sc, &opts, None)
                .expect("runs")
                .sums
                .grain_updates
        } else {
            propagate(&sc).expect("runs").grain_updates
        };
        best = best.max(updates as f64 / t.elapsed().as_secs_f64());
        total += updates;
    }
    match (cpu0, cpu_seconds()) {
        (Some(a), Some(b)) if b > a => println!("{best:.4e} {:.4e}", total as f64 / (b - a)),
        _ => println!("{best:.4e}"),
    }
}

/// User + system CPU time of this process, in seconds (Linux).
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}
