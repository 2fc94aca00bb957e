//! Shared helpers of the benches: scenarios and the list of rules.
#![allow(dead_code)]

use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};

/// Widths every rule is benchmarked at.
pub const WIDTHS: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];

/// Grain updates per benchmark iteration (layers = this / width, at least 64).
pub const UPDATES: usize = 4_000_000;

/// Layers for a slab of `width` so one iteration does about [`UPDATES`] grain updates (at least
/// 64 layers, so the O(width) set-up of a wide slab does not dominate).
pub fn layers_for(width: usize) -> usize {
    (UPDATES / width).max(64)
}

/// Deterministic rules: (name, rule, needs walls).
pub fn deterministic_rules() -> Vec<(&'static str, Value, bool)> {
    vec![
        (
            "symmetric",
            json!({"kind": "symmetric", "theta_deg": 30}),
            false,
        ),
        (
            "asymmetric",
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            false,
        ),
        (
            "three_neighbour",
            json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
            false,
        ),
        (
            "trollope",
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
            true,
        ),
        (
            "trollope_rectified",
            json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.6}),
            true,
        ),
        (
            "q_model_2",
            json!({"kind": "q_model", "neighbours": 2, "q": 0.3}),
            false,
        ),
        (
            "q_model_3",
            json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
            false,
        ),
    ]
}

/// Noisy rules: (name, rule, needs walls).
pub fn noisy_rules() -> Vec<(&'static str, Value, bool)> {
    vec![
        (
            "q_model_2_uniform",
            json!({"kind": "q_model", "neighbours": 2, "q": {"uniform": [0, 1]}}),
            false,
        ),
        (
            "three_neighbour_alpha",
            json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}),
            false,
        ),
        (
            "three_neighbour_angle",
            json!({"kind": "three_neighbour", "theta_deg": {"uniform": [30, 40]}, "alpha": 0.7}),
            false,
        ),
        (
            "symmetric_angle",
            json!({"kind": "symmetric", "theta_deg": {"normal": {"mean": 30, "std": 3}}}),
            false,
        ),
        (
            "asymmetric_angles",
            json!({"kind": "asymmetric", "theta_left_deg": {"uniform": [35, 45]}, "theta_right_deg": {"uniform": [15, 25]}}),
            false,
        ),
        (
            "trollope_k",
            json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 0.8]}}),
            true,
        ),
        (
            "q_model_3_simplex",
            json!({"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}),
            false,
        ),
    ]
}

/// Per-layer contact diagnostics in the benches: `"allow"` (the default of a scenario: every
/// contact is checked each layer) and `"unchecked"` (the propagation alone).
pub const TENSION: [&str; 2] = ["allow", "unchecked"];

/// A slab scenario with unit grain weight and the given `tension` key.
pub fn slab_with(
    rule: &Value,
    width: usize,
    layers: usize,
    walls: bool,
    samples: u64,
    tension: &str,
) -> Valid {
    Scenario::from_value(
        json!({
            "name": "bench",
            "lattice": {"kind": "slab", "width": width, "layers": layers,
                        "sides": if walls { "walls" } else { "periodic" }},
            "rule": rule,
            "load": {"grain_weight": 1.0},
            "samples": samples,
            "seed": 1,
            "tension": tension
        }),
        "bench",
    )
    .and_then(Scenario::validate)
    .expect("valid bench scenario")
}

/// A slab scenario with unit grain weight and the scenario defaults (contacts checked).
pub fn slab(rule: &Value, width: usize, layers: usize, walls: bool, samples: u64) -> Valid {
    slab_with(rule, width, layers, walls, samples, "allow")
}

/// Short measurements, so `cargo bench` finishes in a few minutes.
pub fn quick() -> criterion::Criterion {
    criterion::Criterion::default()
        .sample_size(10)
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_millis(1000))
        .without_plots()
}
