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
            1.1547005383792515,
        ],
    );
}

#[test]
fn asymmetric_rule_values_are_stable() {
    pin(
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        &[
            1.5126728909132539,
            3.6050691563653015,
            5.453801867273976,
            5.0,
            4.697465421817349,
            5.138594398178072,
            3.789861687269397,
        ],
        &[
            -1.269283264857181,
            -0.5077133059428725,
            -0.38078497945715384,
            -4.440892098500626e-16,
            0.2538566529714361,
            1.142354938371463,
            1.015426611885745,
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
            4.237515016328199,
            4.351624679008479,
            4.237515016328201,
            3.993881272917281,
            3.329473401437077,
        ],
        &[
            -1.199620827862529,
            -0.8680009108466137,
            -0.46781215357059946,
            -1.1102230246251565e-16,
            0.46781215357059974,
            0.8680009108466138,
            1.1996208278625289,
        ],
    );
}

#[test]
fn trollope_rule_values_are_stable() {
    pin(
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
        &[
            2.1428571428571432,
            4.0,
            5.0,
            5.0,
            5.499999999999999,
            3.8571428571428568,
        ],
        &[
            -0.4123930494211612,
            0.16495721976846434,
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
        &[2.6284, 4.5603, 5.2835, 5.6615, 5.4982999999999995, 4.5644],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    pin(
        json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
        &[
            2.45609,
            4.236800000000001,
            5.071320000000001,
            5.418699999999999,
            5.35463,
            4.8233,
            3.3365599999999995,
        ],
        &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
}

/// Pin the ensemble-mean base of a 3-realisation run of a noisy rule (seed 17): this covers the
/// generator streams (eight interleaved xoshiro256++ lanes per realisation, `rng::BlockRng`), the samplers, the noisy kernels and the exact reduction.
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
    .unwrap()
    .validate()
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
            2.8120189287035458,
            4.780299375393391,
            4.9681462722006,
            5.055228460425303,
            4.631886530367544,
            2.8981745851494147,
        ],
    );
    pin_noisy(
        json!({"kind": "asymmetric", "theta_left_deg": {"normal": {"mean": 40, "std": 3}}, "theta_right_deg": {"beta": {"a": 2, "b": 3, "lo": 15, "hi": 25}}}),
        &[
            3.710525091288828,
            5.314426178571555,
            5.257913965807412,
            4.367376259698882,
            5.127240740505265,
            4.064058873114842,
            3.4769029126125766,
        ],
    );
    pin_noisy(
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}),
        &[
            2.479194338676098,
            4.102864149190387,
            5.018301807231726,
            3.5839723656219946,
            4.03904459692876,
            4.826367841010897,
            2.5434933557406487,
        ],
    );
    pin_noisy(
        json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 0.8]}}),
        &[
            2.3615927061672255,
            4.042709755623641,
            5.132156712343427,
            4.986111837840069,
            5.403616521135163,
            3.598795820005822,
        ],
    );
    // Re-pinned when "uniform_simplex" changed sampler (normalised exponentials → spacings of
    // sorted uniforms, the same Dirichlet(1, 1, 1) law; see docs/performance.md): the old pin was
    // [1.6909823334009078, 7.40455152972288, 4.518277017436375, 6.617713131003433,
    //  4.123433450811397, 2.741045896265382, 2.748355831779989].
    pin_noisy(
        json!({"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}),
        &[
            3.5749626201494054,
            1.8948566365763855,
            5.581552024707754,
            4.8251779643729,
            8.46281851285576,
            2.4111014534502737,
            2.6229937917959902,
        ],
    );
    pin_noisy(
        json!({"kind": "q_model", "neighbours": 2, "q": "singular"}),
        &[
            1.6666666666666667,
            8.333333333333334,
            7.0,
            1.8333333333333333,
            6.0,
            4.333333333333333,
        ],
    );
}
