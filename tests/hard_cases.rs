//! Grazing and steep angles and the ends of every parameter range: each case either runs with the
//! physics intact (load conserved to 1e-12, every force finite) or is refused by the documented
//! criterion (the decomposition's condition number against `limits::CONDITION_MAX`) with a message
//! naming the parameter and the limit. Never a crash or a NaN.

mod common;
use common::*;
use forcelattice::engine::propagate;
use forcelattice::limits::CONDITION_MAX;
use forcelattice::scenario::Scenario;
use serde_json::{json, Value};

enum Expect {
    Runs,
    Refused(&'static str),
}
use Expect::*;

fn slab_scenario(rule: &Value) -> Result<Scenario, forcelattice::scenario::ScenarioError> {
    let q = rule["kind"] == "q_model";
    let load = if q {
        json!({"grain_weight": 0.7, "point_loads": [{"x": 0.0, "layer": 5, "fz": 3.0}]})
    } else {
        json!({"grain_weight": 0.7, "point_loads": [{"x": 0.0, "layer": 5, "fx": 2.0, "fz": 3.0}]})
    };
    let v = json!({
        "lattice": {"kind": "slab", "width": 64, "layers": 2000, "sides": "walls"},
        "rule": rule,
        "load": load,
    });
    Scenario::from_value(v, "test")
}

fn check(rule: Value, expect: Expect) {
    let sc = slab_scenario(&rule);
    let checked = sc
        .map_err(|e| e.to_string())
        .and_then(|sc| sc.validate().map_err(|e| e.to_string()));
    match (checked, expect) {
        (Ok(sc), Runs) => {
            let o = propagate(&sc).unwrap_or_else(|e| panic!("{rule}: {e}"));
            let (ex, ez) = conservation_error(&o);
            assert!(
                ex < 1e-12 && ez < 1e-12,
                "{rule}: residual ({ex:e}, {ez:e})"
            );
            for f in o.base.force_x.iter().chain(&o.base.force_z) {
                assert!(f.is_finite(), "{rule}: non-finite base force");
            }
            let k = o.diagnostics.condition_number;
            assert!((1.0..=CONDITION_MAX).contains(&k), "{rule}: κ = {k}");
        }
        (Err(msg), Refused(key)) => {
            assert!(msg.contains(key), "{rule}: `{msg}` does not name {key}");
            assert!(
                msg.contains("condition number") || msg.contains("range") || msg.contains("[0, 1]"),
                "{rule}: `{msg}` gives no criterion"
            );
        }
        (Ok(_), Refused(key)) => panic!("{rule}: accepted, expected a refusal naming {key}"),
        (Err(e), Runs) => panic!("{rule}: refused: {e}"),
    }
}

#[test]
fn symmetric_rule_at_grazing_and_steep_angles() {
    for (theta, expect) in [
        (0.06, Runs),                      // κ = 1/sin 0.12° = 477
        (0.05, Refused("rule.theta_deg")), // κ = 573
        (1e-9, Refused("rule.theta_deg")),
        (89.94, Runs),
        (89.95, Refused("rule.theta_deg")),
        (89.999999, Refused("rule.theta_deg")),
        (0.0, Refused("rule.theta_deg")), // outside (0, 90)
        (90.0, Refused("rule.theta_deg")),
    ] {
        check(json!({"kind": "symmetric", "theta_deg": theta}), expect);
    }
}

#[test]
fn asymmetric_rule_near_parallel_bonds() {
    let key = "rule.theta_left_deg + rule.theta_right_deg";
    for (l, r, expect) in [
        (89.94, 89.94, Runs),         // θL + θR = 179.88°: κ = 477
        (89.97, 89.97, Refused(key)), // κ = 955
        (89.9, 89.98, Runs),
        (1e-6, 45.0, Runs), // one bond vertical, the other at 45°: well conditioned
        (89.999, 1.0, Runs), // one bond nearly horizontal: κ = 1/sin(91°)
        (0.02, 0.05, Refused(key)), // both nearly vertical
    ] {
        check(
            json!({"kind": "asymmetric", "theta_left_deg": l, "theta_right_deg": r}),
            expect,
        );
    }
}

#[test]
fn three_neighbour_rule_alpha_to_zero_and_infinity() {
    for (theta, alpha, expect) in [
        (35.0, 0.0, Runs),
        (35.0, 1e-300, Runs),
        (35.0, 1e12, Runs),
        (35.0, 1e300, Runs),
        (89.99, 1.0, Runs),                      // the vertical bond carries Fz
        (89.99, 0.0, Refused("rule.theta_deg")), // diagonals nearly horizontal and no vertical bond
        (0.01, 0.5, Refused("rule.theta_deg")),  // diagonals nearly vertical: Fx cannot be carried
        (35.0, -0.1, Refused("rule.alpha")),
    ] {
        check(
            json!({"kind": "three_neighbour", "theta_deg": theta, "alpha": alpha}),
            expect,
        );
    }
}

#[test]
fn trollope_k_at_both_ends_and_steep_angles() {
    for (theta, k, expect) in [
        (30.0, 1.0, Runs),
        (30.0, 1e-12, Runs),
        (30.0, 5e-324, Runs),
        (30.0, 0.0, Refused("rule.k")),
        (30.0, 1.0000001, Refused("rule.k")),
        (89.88, 0.5, Runs),
        (89.9, 0.5, Refused("rule.theta_deg")),
        (0.01, 0.5, Refused("rule.theta_deg")),
    ] {
        check(
            json!({"kind": "trollope", "theta_deg": theta, "k": k}),
            expect,
        );
    }
}

#[test]
fn q_model_fractions_at_zero_and_one() {
    for q in [
        json!(0.0),
        json!(1.0),
        json!([1.0, 0.0, 0.0]),
        json!([0.0, 1.0, 0.0]),
    ] {
        let n = if q.is_array() { 3 } else { 2 };
        check(json!({"kind": "q_model", "neighbours": n, "q": q}), Runs);
    }
    for q in [json!(-0.1), json!(1.1), json!([0.5, 0.7, -0.2])] {
        let n = if q.is_array() { 3 } else { 2 };
        check(
            json!({"kind": "q_model", "neighbours": n, "q": q}),
            Refused("rule.q"),
        );
    }
}

#[test]
fn distributed_angles_are_judged_at_their_worst_value() {
    // nominal 89.5° is fine, but the support reaches 89.99°
    check(
        json!({"kind": "symmetric", "theta_deg": {"uniform": [89.0, 89.99]}}),
        Refused("rule.theta_deg"),
    );
    let sc = slab_scenario(&json!({"kind": "symmetric", "theta_deg": {"uniform": [20.0, 40.0]}}));
    sc.unwrap()
        .validate()
        .expect("a well-conditioned support is accepted");
}

#[test]
fn limits_recover_the_exact_rules() {
    // Trollope with k = 1 is the symmetric rule (r ≡ 0)
    let lattice = json!({"kind": "slab", "width": 40, "layers": 300, "sides": "walls"});
    let load = json!({"grain_weight": 1.0, "point_loads": [{"x": 0.0, "layer": 7, "fz": 5.0}]});
    let a = run(
        lattice.clone(),
        json!({"kind": "trollope", "theta_deg": 30, "k": 1.0}),
        load.clone(),
    );
    let b = run(
        lattice.clone(),
        json!({"kind": "symmetric", "theta_deg": 30}),
        load.clone(),
    );
    for (x, y) in a.base.force_z.iter().zip(&b.base.force_z) {
        assert!((x - y).abs() < 1e-12 * y.abs().max(1.0), "{x} vs {y}");
    }
    // q = 1: everything goes to the lower-left neighbour, a point load moves ½ column left per layer
    let o = run(
        json!({"kind": "slab", "width": 81, "layers": 20, "sides": "periodic"}),
        json!({"kind": "q_model", "neighbours": 2, "q": 1.0}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]}),
    );
    let i = o
        .base
        .force_z
        .iter()
        .position(|&f| f == 1.0)
        .expect("one site holds it all");
    assert!((o.base.x[i] + 10.0).abs() < 1e-9, "x = {}", o.base.x[i]);
    // α → ∞: the three-neighbour rule sends everything straight down
    let o = run(
        json!({"kind": "slab", "width": 41, "layers": 50, "sides": "periodic"}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 1e12}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]}),
    );
    let i = o.base.x.iter().position(|x| x.abs() < 1e-9).unwrap();
    assert!(
        (o.base.force_z[i] - 1.0).abs() < 1e-9,
        "{}",
        o.base.force_z[i]
    );
}

#[test]
fn coarse_poured_wedge_near_its_apex_keeps_every_force_inside() {
    // Found by the property test: bonds of 79° and 70° on a wedge of slope 6; a bond crossing the
    // centreline lands between the partner's outermost grain and a site beyond the free surface.
    let o = run(
        json!({"kind": "wedge", "layers": 20, "surface_slope": 6.0, "construction": "poured"}),
        json!({"kind": "asymmetric", "theta_left_deg": 78.87570261197433, "theta_right_deg": 70.07263764060858}),
        json!({"grain_weight": 1.12}),
    );
    let (ex, ez) = conservation_error(&o);
    assert!(ex < 1e-12 && ez < 1e-12, "({ex:e}, {ez:e})");
}
