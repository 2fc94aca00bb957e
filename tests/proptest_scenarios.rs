//! Property tests: random scenario JSON and random parameter values through the parser, the
//! validator and the runner. Nothing panics, and every accepted scenario conserves its load.

mod common;
use common::conservation_error;
use forcelattice::engine::{propagate, PropagationError};
use forcelattice::limits::check_cost;
use forcelattice::scenario::{apply_override, Scenario};
use proptest::prelude::*;
use serde_json::{json, Value};

/// Mostly a number inside `[lo, hi]`; sometimes one from `[bad_lo, bad_hi]` (often outside the
/// valid range), a distribution (noisy: refused by the deterministic engine) or a string.
fn param(lo: f64, hi: f64, bad_lo: f64, bad_hi: f64) -> impl Strategy<Value = Value> {
    prop_oneof![
        12 => (lo..hi).prop_map(|v| json!(v)),
        2 => (bad_lo..bad_hi).prop_map(|v| json!(v)),
        1 => (bad_lo..bad_hi, bad_lo..bad_hi).prop_map(|(a, b)| json!({"uniform": [a.min(b), a.max(b)]})),
        1 => (lo..hi, 0.0..5.0f64).prop_map(|(m, s)| json!({"normal": {"mean": m, "std": s}})),
        1 => Just(json!("text")),
    ]
}

fn angle() -> impl Strategy<Value = Value> {
    param(5.0, 80.0, -10.0, 100.0)
}

fn rule() -> impl Strategy<Value = Value> {
    prop_oneof![
        angle().prop_map(|t| json!({"kind": "symmetric", "theta_deg": t})),
        (angle(), angle()).prop_map(|(l, r)| json!({
            "kind": "asymmetric", "theta_left_deg": l, "theta_right_deg": r
        })),
        (angle(), param(0.0, 5.0, -1.0, 1e6)).prop_map(|(t, a)| json!({
            "kind": "three_neighbour", "theta_deg": t, "alpha": a
        })),
        (angle(), param(0.01, 1.0, -0.5, 1.5)).prop_map(|(t, k)| json!({
            "kind": "trollope", "theta_deg": t, "k": k
        })),
        (
            prop_oneof![4 => 2usize..4, 1 => 0usize..6],
            prop_oneof![
                param(0.0, 1.0, -0.2, 1.2),
                proptest::collection::vec(-0.2..1.2f64, 1..4).prop_map(|v| json!(v)),
                Just(json!([0.25, 0.5, 0.25])),
                Just(json!([0.0, 1.0, 0.0])),
                Just(json!("uniform_simplex")),
            ]
        )
            .prop_map(|(n, q)| json!({"kind": "q_model", "neighbours": n, "q": q})),
    ]
}

fn lattice() -> impl Strategy<Value = Value> {
    let sym = prop_oneof![4 => Just("full"), 1 => Just("half")];
    prop_oneof![
        (
            prop_oneof![6 => 2usize..24, 1 => 0usize..2],
            prop_oneof![20 => 1usize..30, 1 => Just(0usize)],
            prop_oneof![Just("periodic"), Just("walls")],
            sym.clone()
        )
            .prop_map(|(w, l, sides, s)| json!({
                "kind": "slab", "width": w, "layers": l, "sides": sides, "symmetry": s
            })),
        (
            prop_oneof![20 => 1usize..30, 1 => Just(0usize)],
            prop_oneof![6 => 6.0..12.0f64, 1 => -1.0..6.0f64],
            prop_oneof![1 => Just("sieved"), 2 => Just("poured")],
            sym
        )
            .prop_map(|(l, chi, c, s)| json!({
                "kind": "wedge", "layers": l, "surface_slope": chi, "construction": c, "symmetry": s
            })),
    ]
}

fn load() -> impl Strategy<Value = Value> {
    let point = (
        prop_oneof![4 => Just(0.0), 4 => -4.0..4.0f64, 1 => -50.0..50.0f64],
        0.0..1.05f64, // layer, as a fraction of the lattice's layers
        prop_oneof![2 => Just(0.0), 1 => -5.0..5.0f64],
        -5.0..5.0f64,
    )
        .prop_map(|(x, layer, fx, fz)| json!({"x": x, "layer": layer, "fx": fx, "fz": fz}));
    (
        prop_oneof![6 => 0.0..2.0f64, 1 => -0.5..0.0f64],
        proptest::collection::vec(point, 0..3),
        prop_oneof![Just(0.0), -2.0..2.0f64],
    )
        .prop_map(|(w, p, o)| json!({"grain_weight": w, "point_loads": p, "overload": o}))
}

fn scenario_json() -> impl Strategy<Value = Value> {
    (
        lattice(),
        rule(),
        load(),
        prop_oneof![3 => Just("allow"), 1 => Just("forbid")],
        prop_oneof![30 => Just(None), 1 => Just(Some(json!({"unknown": 1})))],
    )
        .prop_map(|(l, r, ld, t, extra)| {
            let mut ld = ld;
            let layers = l["layers"].as_u64().unwrap_or(0) as f64;
            for p in ld["point_loads"].as_array_mut().unwrap() {
                p["layer"] = json!((p["layer"].as_f64().unwrap() * layers) as u64);
            }
            let mut v = json!({"name": "prop", "lattice": l, "rule": r, "load": ld, "tension": t});
            if let Some(e) = extra {
                v["extra"] = e;
            }
            v
        })
}

/// Any JSON value (for the parser's robustness).
fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<f64>()
            .prop_filter("finite", |v| v.is_finite())
            .prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        "[a-z_]{0,12}".prop_map(Value::from),
    ];
    leaf.prop_recursive(4, 32, 6, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..6).prop_map(Value::from),
            proptest::collection::btree_map(
                prop_oneof![
                    Just("lattice".to_string()),
                    Just("rule".to_string()),
                    Just("kind".to_string()),
                    Just("layers".to_string()),
                    Just("theta_deg".to_string()),
                    "[a-z_]{1,10}"
                ],
                inner,
                0..6
            )
            .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn accepted_scenarios_run_and_conserve_load(v in scenario_json()) {
        let Ok(sc) = Scenario::from_value(v.clone(), "prop") else { return Ok(()); };
        // the normalised scenario reads back as itself
        prop_assert_eq!(Scenario::from_value(sc.to_value(), "again").ok(), Some(sc.clone()));
        let Ok(sc) = sc.validate() else { return Ok(()); };
        if check_cost(&sc).is_err() {
            return Ok(());
        }
        match propagate(&sc) {
            Ok(o) => {
                let (ex, ez) = conservation_error(&o);
                // relative to the total load; cancelling loads are judged against their size
                let abs: f64 = sc.load.point_loads.iter().map(|p| p.fx.abs() + p.fz.abs()).sum::<f64>()
                    + o.grains * (sc.load.grain_weight.abs() + sc.load.overload.abs());
                let total = o.total_load.fx.hypot(o.total_load.fz);
                let scale = if total > 0.0 { abs / total } else { 1.0 };
                prop_assert!(ex.max(ez) < 1e-12 * scale.max(1.0), "{v}: residual ({ex:e}, {ez:e})");
                prop_assert!(o.base.force_z.iter().all(|f| f.is_finite()));
            }
            Err(PropagationError::NoisyRule) => prop_assert!(sc.rule.is_noisy()),
            Err(PropagationError::LoadOutside { .. }) => {}
            Err(PropagationError::Tension { .. }) => {
                prop_assert_eq!(sc.tension, forcelattice::scenario::TensionMode::Forbid)
            }
            Err(e) => prop_assert!(false, "{v}: unexpected error {e}"),
        }
    }

    #[test]
    fn the_parser_never_panics(v in any_json()) {
        if let Ok(sc) = Scenario::from_value(v, "prop") {
            if let Ok(sc) = sc.validate() {
                let _ = check_cost(&sc);
            }
        }
    }

    #[test]
    fn overrides_never_panic(path in "[a-z_.0-9]{0,20}", value in "[-a-z0-9.\\[\\]{}\":, ]{0,16}") {
        let mut v = json!({
            "lattice": {"kind": "slab", "width": 5, "layers": 3},
            "rule": {"kind": "symmetric", "theta_deg": 30},
            "load": {"point_loads": [{"x": 0, "layer": 1}]}
        });
        let spec = format!("{path}={value}");
        if apply_override(&mut v, &spec).is_ok() {
            if let Ok(sc) = Scenario::from_value(v, "prop") {
                let _ = sc.validate();
            }
        }
    }
}
