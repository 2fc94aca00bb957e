//! Value-stability tests: exact outputs of small scenarios, pinned bit for bit.
//!
//! If one of these fails, a change altered the numbers a user gets from a scenario. That may be
//! intended (then update the pins and say so in the commit message) but it must never be silent.
//! The pinned literals are the shortest decimal forms that round-trip to the exact f64 values.

mod common;
use common::*;
use serde_json::json;

fn pin(rule: serde_json::Value, fz: &[f64], fx: &[f64]) {
    let o = run(
        json!({"kind": "slab", "width": 7, "layers": 5, "sides": "walls"}),
        rule.clone(),
        json!({"grain_weight": 1.0, "point_loads": [{"x": 0.3, "layer": 2, "fz": 1.5}]}),
    );
    assert_eq!(o.base.force_z, fz, "{rule}: base force_z changed");
    assert_eq!(o.base.force_x, fx, "{rule}: base force_x changed");
}

#[test]
fn symmetric_rule_values_are_stable() {
    pin(
        json!({"kind": "symmetric", "theta_deg": 30}),
        &[3.0, 4.75, 5.0, 5.0, 4.75, 3.0],
        &[
            -1.1547005383792512,
            -1.010362971081845,
            0.0,
            0.0,
            1.010362971081845,
            1.1547005383792512,
        ],
    );
}

#[test]
fn asymmetric_rule_values_are_stable() {
    pin(
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        &[
            1.5126728909132536,
            3.605069156365302,
            5.453801867273976,
            5.0,
            4.697465421817349,
            5.138594398178071,
            3.7898616872693975,
        ],
        &[
            -1.269283264857181,
            -0.5077133059428721,
            -0.3807849794571536,
            -2.220446049250313e-16,
            0.2538566529714368,
            1.1423549383714633,
            1.0154266118857451,
        ],
    );
}

#[test]
fn three_neighbour_rule_values_are_stable() {
    pin(
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        &[
            3.3294734014370775,
            3.9938812729172812,
            4.2375150163282,
            4.35162467900848,
            4.2375150163282,
            3.9938812729172812,
            3.3294734014370775,
        ],
        &[
            -1.199620827862529,
            -0.8680009108466138,
            -0.46781215357059974,
            0.0,
            0.46781215357059974,
            0.8680009108466138,
            1.199620827862529,
        ],
    );
}

#[test]
fn trollope_rule_values_are_stable() {
    pin(
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
        &[
            2.1428571428571432,
            4.000000000000001,
            5.0,
            5.0,
            5.5,
            3.857142857142857,
        ],
        &[
            -0.41239304942116123,
            0.16495721976846456,
            1.2371791482634835,
            1.2371791482634835,
            2.1856831619321544,
            1.8970080273373415,
        ],
    );
}

#[test]
fn q_model_values_are_stable() {
    pin(
        json!({"kind": "q_model", "neighbours": 2, "q": 0.3}),
        &[
            2.628399999999999,
            4.560299999999999,
            5.283499999999998,
            5.661499999999998,
            5.498299999999999,
            4.564399999999999,
        ],
        &[0.0; 6],
    );
    pin(
        json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
        &[
            2.45609,
            4.236800000000001,
            5.071320000000001,
            5.418700000000001,
            5.354629999999999,
            4.8233,
            3.3365599999999995,
        ],
        &[0.0; 7],
    );
}

/// Pin the ensemble-mean base of a 3-realisation run of a noisy rule (seed 17): this covers the
/// generator streams, the samplers, the noisy kernels and the exact reduction.
fn pin_noisy(rule: serde_json::Value, fz: &[f64]) {
    use forcelattice::ensemble::{self, EnsembleOptions};
    let sc = forcelattice::scenario::Scenario::from_value(
        json!({
            "name": "vs",
            "lattice": {"kind": "slab", "width": 7, "layers": 5, "sides": "walls"},
            "rule": rule.clone(),
            "load": {"grain_weight": 1.0, "point_loads": [{"x": 0.3, "layer": 2, "fz": 1.5}]},
            "seed": 17,
            "samples": 3
        }),
        "test",
    )
    .unwrap();
    let p = ensemble::run(
        &sc,
        &EnsembleOptions {
            threads: 1,
            ..Default::default()
        },
        None,
    )
    .unwrap();
    let e = ensemble::finish(&sc, &p).unwrap();
    assert_eq!(
        e.outcome.base.force_z, fz,
        "{rule}: ensemble-mean base force_z changed"
    );
}

#[test]
fn noisy_rule_values_are_stable() {
    pin_noisy(
        json!({"kind": "symmetric", "theta_deg": {"uniform": [25, 35]}}),
        &[
            3.193602430397924,
            4.297142714117151,
            5.30293875178753,
            5.096662911848178,
            4.610214660620153,
            2.977918856554197,
        ],
    );
    pin_noisy(
        json!({"kind": "asymmetric", "theta_left_deg": {"normal": {"mean": 40, "std": 3}}, "theta_right_deg": {"beta": {"a": 2, "b": 3, "lo": 15, "hi": 25}}}),
        &[
            3.3052317691175763,
            5.674068753996035,
            4.676282810044607,
            4.7481547431977935,
            5.052608101227938,
            3.8367113075918957,
            3.710984785809392,
        ],
    );
    pin_noisy(
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}),
        &[
            4.42850019310628,
            2.91140591731098,
            3.427279107605102,
            5.34192814346254,
            4.126042848188523,
            2.933561782046572,
            3.9033550109546624,
        ],
    );
    pin_noisy(
        json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 0.8]}}),
        &[
            2.374630573488253,
            3.9747271071488317,
            4.920724661373707,
            5.032304386058169,
            5.580909423554228,
            3.685064087640326,
        ],
    );
    pin_noisy(
        json!({"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}),
        &[
            3.625689591902274,
            2.8519132641103515,
            5.950918042876673,
            6.556173255993998,
            5.485736940654985,
            3.174011326059698,
            3.5926323549136625,
        ],
    );
    pin_noisy(
        json!({"kind": "q_model", "neighbours": 2, "q": "singular"}),
        &[3.3333333333333335, 1.0, 13.0, 4.5, 0.6666666666666666, 7.0],
    );
}
