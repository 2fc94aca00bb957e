//! Shared by the continuum-limit tests (tests/continuum_limit.rs, tests/theory_wiring.rs):
//! the FPA-like rule at φ = 15°, scenarios from JSON parts, and one run with its theory and
//! comparison.

use forcelattice::comparison::{self, Comparison};
use forcelattice::engine::{propagate, Outcome};
use forcelattice::scenario::{Scenario, Valid};
use forcelattice::theory::{self, Theory};
use serde_json::{json, Value};

pub const DEG: f64 = std::f64::consts::PI / 180.0;

/// FPA-like poured pile: repose angle φ = 15°, principal axes at 45° ± φ/2 from the vertical.
/// The right half's inward bond is at θL = 45° + φ/2 = 52.5°, the outward one at
/// θR = 45° − φ/2 = 37.5°: tan θL tan θR = 1 (η = 1) and tan θR − tan θL = −2 tan φ (μ of the
/// FPA), and the surface is at repose, χ = cot φ. (Any φ runs: tests/fpa_repose.rs covers
/// φ = 25°–40°.)
pub const FPA_PHI: f64 = 15.0;

pub fn fpa_chi() -> f64 {
    1.0 / (FPA_PHI * DEG).tan()
}

pub fn fpa_rule() -> Value {
    json!({"kind": "asymmetric", "theta_left_deg": 45.0 + FPA_PHI / 2.0,
           "theta_right_deg": 45.0 - FPA_PHI / 2.0})
}

pub fn scenario_with(lattice: Value, rule: Value, load: Value, output: Value) -> Valid {
    let v = json!({"name": "continuum", "lattice": lattice, "rule": rule, "load": load,
                   "output": output});
    let sc = Scenario::from_value(v, "test").expect("valid scenario json");
    sc.validate().expect("valid scenario")
}

pub struct Run {
    pub sc: Valid,
    pub out: Outcome,
    pub theory: Theory,
    pub cmp: Comparison,
}

pub fn run_full(lattice: Value, rule: Value, load: Value, output: Value) -> Run {
    let sc = scenario_with(lattice, rule, load, output);
    let out = propagate(&sc).expect("propagates");
    let theory = theory::predict(&sc, &out.base.x).expect("theory");
    let cmp = comparison::compare(&sc, &out, &theory);
    Run {
        sc,
        out,
        theory,
        cmp,
    }
}

pub fn wedge(layers: usize, chi: f64, construction: &str) -> Value {
    json!({"kind": "wedge", "layers": layers, "surface_slope": chi, "construction": construction})
}
