//! Random law parameters for every noisy parameter of every rule (every law kind, with extreme
//! values: shapes from 5e-324 to 1e308, widths down to one ulp, stds from subnormal to 1e308,
//! windows far in a normal's tail) on small lattices with few samples: every outcome is a finite
//! result or a clean error, and a refusal names the parameter. Bounded case count, so it runs in
//! a few seconds in release.

use forcelattice::app::{compute, ComputeOptions};
use forcelattice::finite::non_finite_paths;
use forcelattice::scenario::Scenario;
use proptest::prelude::*;
use serde_json::{json, Value};

/// A float from the whole range a hostile user might type: ordinary values, powers of ten from
/// 1e-320 to 1e308, subnormals, the ends of the f64 range.
fn wild() -> BoxedStrategy<f64> {
    prop_oneof![
        4 => -2.0f64..2.0,
        2 => 0.0f64..100.0,
        3 => (-320i32..=308).prop_map(|e| 10f64.powi(e)),
        1 => (-320i32..=308).prop_map(|e| -(10f64.powi(e))),
        1 => prop_oneof![
            Just(0.0),
            Just(5e-324),
            Just(f64::MIN_POSITIVE),
            Just(f64::MAX),
            Just(1.0 - f64::EPSILON),
            Just(1.0 + f64::EPSILON),
            Just(89.99999999999999),
            Just(90.0),
        ],
    ]
    .boxed()
}

/// A positive shape parameter: log-uniform over 1e-320 … 1e308, or ordinary.
fn shape() -> BoxedStrategy<f64> {
    prop_oneof![
        2 => 0.01f64..20.0,
        2 => (-320i32..=308).prop_map(|e| 10f64.powi(e)),
        1 => Just(5e-324),
    ]
    .boxed()
}

/// Any law: uniform (including one-ulp widths), normal, beta.
fn law() -> BoxedStrategy<Value> {
    prop_oneof![
        (wild(), wild()).prop_map(|(a, b)| json!({"uniform": [a.min(b), a.max(b)]})),
        wild().prop_map(|a| {
            let b = f64::from_bits(a.to_bits() + 1);
            json!({"uniform": [a.min(b), a.max(b)]})
        }),
        (wild(), wild()).prop_map(|(m, s)| json!({"normal": {"mean": m, "std": s.abs()}})),
        (shape(), shape(), wild(), wild()).prop_map(|(a, b, lo, hi)| {
            json!({"beta": {"a": a, "b": b, "lo": lo.min(hi), "hi": lo.max(hi)}})
        }),
    ]
    .boxed()
}

/// A q-model law for three neighbours.
fn simplex_law() -> BoxedStrategy<Value> {
    prop_oneof![
        Just(json!("uniform_simplex")),
        Just(json!("singular")),
        shape().prop_map(|a| json!({"dirichlet": a})),
    ]
    .boxed()
}

/// A rule with one noisy parameter (the law) and the key it sits at.
fn rule() -> BoxedStrategy<(Value, &'static str)> {
    prop_oneof![
        law().prop_map(|l| (json!({"kind": "symmetric", "theta_deg": l}), "theta_deg")),
        law().prop_map(|l| (
            json!({"kind": "asymmetric", "theta_left_deg": l, "theta_right_deg": 20}),
            "theta_left_deg"
        )),
        law().prop_map(|l| (
            json!({"kind": "asymmetric", "theta_left_deg": 35, "theta_right_deg": l}),
            "theta_right_deg"
        )),
        law().prop_map(|l| (
            json!({"kind": "three_neighbour", "theta_deg": l, "alpha": 0.5}),
            "theta_deg"
        )),
        law().prop_map(|l| (
            json!({"kind": "three_neighbour", "theta_deg": 40, "alpha": l}),
            "alpha"
        )),
        law().prop_map(|l| (json!({"kind": "trollope", "theta_deg": 30, "k": l}), "k")),
        law().prop_map(|l| (json!({"kind": "q_model", "neighbours": 2, "q": l}), "q")),
        simplex_law().prop_map(|l| (json!({"kind": "q_model", "neighbours": 3, "q": l}), "q")),
    ]
    .boxed()
}

fn scenario() -> BoxedStrategy<(Value, &'static str)> {
    (
        rule(),
        prop_oneof![Just("walls"), Just("periodic")],
        prop_oneof![
            Just(json!({"grain_weight": 1})),
            Just(json!({"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}))
        ],
        1u64..4,
    )
        .prop_map(|((rule, key), sides, load, samples)| {
            let trollope = rule["kind"] == "trollope";
            (
                json!({
                    "name": "laws",
                    "lattice": {"kind": "slab", "width": 7, "layers": 5,
                                "sides": if trollope { "walls" } else { sides }},
                    "rule": rule,
                    "load": load,
                    "output": if trollope { json!({"profiles": [2], "row_forces": [0, 4]}) }
                              else { json!({"profiles": [2]}) },
                    "samples": samples,
                }),
                key,
            )
        })
        .boxed()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn every_law_gives_a_result_or_a_clean_error((v, key) in scenario()) {
        let sc = match Scenario::from_value(v.clone(), "laws").and_then(|s| s.validate()) {
            Ok(sc) => sc,
            Err(e) => {
                let m = e.to_string();
                // a refusal names the parameter (or the q-model's law) or the lattice key it clashes with
                prop_assert!(
                    m.contains(key) || m.contains("q-model") || m.contains("lattice.") || m.contains("rule."),
                    "{v}: the refusal does not name rule.{key}: {m}"
                );
                return Ok(());
            }
        };
        match compute(&sc, &ComputeOptions::default(), None, &()) {
            Ok(c) => {
                if std::env::var_os("LAWS_VERBOSE").is_some() {
                    eprintln!("RAN {}", v["rule"]);
                }
                // every non-finite value is flagged in result.json (never a silent null); the
                // only known source is the mean-ray theory's small-k expansion for laws a few ulp
                // wide (see the report of this branch), so only theory paths may be flagged
                let bad = non_finite_paths(&c.doc);
                prop_assert_eq!(&bad, &c.doc.non_finite, "{}: not flagged", v);
                prop_assert!(
                    bad.iter().all(|p| p.starts_with("theory")),
                    "{v}: non-finite floats outside the theory {bad:?}"
                );
                let rel = c.doc.conservation.relative;
                prop_assert!(rel < 1e-9, "{v}: conservation {rel}");
            }
            Err(e) => prop_assert!(!e.to_string().trim().is_empty(), "{v}: empty error"),
        }
    }
}
