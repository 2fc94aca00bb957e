//! The combination grid: every rule (fixed and noisy laws) × lattice (slab with periodic sides or
//! walls, sieved and poured wedges, full and half symmetry) × size (width 1 … 5, 1 … 4 layers)
//! × loads (weight, weightless point loads, point loads on and beyond the edges, on the last
//! layer, through the contacts, overload) × outputs (profiles at the base, row forces at the last
//! layer, histograms at the base, a one-layer field) × tension mode × sample count, on tiny
//! lattices. Each case must give a result whose every written float is finite, or a clean error:
//! never a panic, and no NaN hidden in result.json (serde_json would write it as null).

use forcelattice::app::{compute, ComputeOptions};
use forcelattice::finite::non_finite_paths;
use forcelattice::pictures::{write_pictures, EnsembleInfo};
use forcelattice::scenario::Scenario;
use serde_json::{json, Value};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Every rule, with fixed parameters and with laws on each noisy parameter.
fn rules() -> Vec<Value> {
    vec![
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"kind": "symmetric", "theta_deg": {"uniform": [20, 40]}}),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        json!({"kind": "asymmetric", "theta_left_deg": {"normal": {"mean": 40, "std": 3}}, "theta_right_deg": 20}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 2]}}),
        json!({"kind": "three_neighbour", "theta_deg": {"beta": {"a": 2, "b": 3, "lo": 20, "hi": 50}}, "alpha": 0.5}),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
        json!({"kind": "trollope", "theta_deg": 30, "k": 1}),
        json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 0.8]}}),
        json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4}),
        json!({"kind": "q_model", "neighbours": 2, "q": 0.3}),
        json!({"kind": "q_model", "neighbours": 2, "q": {"uniform": [0, 1]}}),
        json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
        json!({"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}),
        json!({"kind": "q_model", "neighbours": 2, "q": "singular"}),
        json!({"kind": "q_model", "neighbours": 3, "q": {"dirichlet": 0.5}}),
    ]
}

/// Lattices: (lattice JSON, width of a slab or the surface slope of a wedge for the loads).
fn lattices() -> Vec<(Value, f64)> {
    let mut v = Vec::new();
    for sides in ["periodic", "walls"] {
        for width in [1, 2, 3, 5] {
            for layers in [1, 2, 4] {
                v.push((
                    json!({"kind": "slab", "width": width, "layers": layers, "sides": sides}),
                    width as f64,
                ));
            }
        }
    }
    for construction in ["sieved", "poured"] {
        for layers in [1, 2, 4] {
            for symmetry in ["full", "half"] {
                v.push((
                    json!({"kind": "wedge", "layers": layers, "surface_slope": 2.0,
                           "construction": construction, "symmetry": symmetry}),
                    2.0 * layers as f64,
                ));
            }
        }
    }
    v
}

/// Loads for a lattice `layers` deep and about `span` wide (`fx`: the horizontal part, 0 for the
/// scalar q-model, which refuses horizontal loads).
fn loads(layers: u64, span: f64, fx: f64) -> Vec<Value> {
    let last = layers - 1;
    let (fx3, fx5) = (0.3 * fx, 0.5 * fx);
    vec![
        json!({"grain_weight": 1}),
        json!({"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}),
        json!({"grain_weight": 1, "point_loads": [{"x": 0.5 * span, "layer": 0, "fz": 1, "fx": fx3}]}),
        json!({"grain_weight": 0.7, "point_loads": [{"x": -0.5 * span, "layer": last, "fz": 2, "fx": fx5, "via": "contacts"}]}),
        json!({"grain_weight": 0, "point_loads": [{"x": 1e6, "layer": last, "fz": 1}]}),
        json!({"grain_weight": 0, "overload": 2}),
        json!({"grain_weight": 1, "point_loads": [
            {"x": -0.5 * span, "layer": 0, "fz": 1},
            {"x": 0.5 * span, "layer": last, "fz": 1, "via": "contacts"}]}),
    ]
}

/// Outputs for a lattice `layers` deep (cycled through the cases); row forces only for
/// Trollope's rules (`rows`), which alone have them.
fn outputs(layers: u64, rows: bool) -> Vec<Value> {
    let mut v = vec![
        json!({}),
        json!({"profiles": [1, layers]}),
        json!({"profiles": [layers], "force_histogram": {"layer": layers, "bins": 4, "max": 3}}),
        json!({"field": {"bin_layers": 1, "bin_columns": 1}}),
        json!({"field": {"bin_layers": 1, "bin_columns": 1, "kernel": "gaussian"}, "profiles": [1]}),
    ];
    if rows {
        v[1]["row_forces"] = json!([0, layers - 1]);
        v[3]["row_forces"] = json!([layers - 1]);
        v[4]["row_forces"] = json!([0]);
    }
    v
}

/// One case: a clean error, or a result whose every float is finite. `Err` describes a failure.
fn try_case(v: &Value, pictures: bool) -> Result<&'static str, String> {
    let sc = match Scenario::from_value(v.clone(), "grid").and_then(|s| s.validate()) {
        Ok(sc) => sc,
        Err(e) => {
            let m = e.to_string();
            if std::env::var_os("GRID_VERBOSE").is_some() {
                eprintln!("REFUSED {}", m.chars().take(90).collect::<String>());
            }
            return if m.trim().is_empty() {
                Err("an empty validation message".into())
            } else {
                Ok("refused")
            };
        }
    };
    let opts = ComputeOptions {
        pictures,
        ..ComputeOptions::default()
    };
    let c = match compute(&sc, &opts, None, &()) {
        Ok(c) => c,
        Err(e) => {
            let m = e.to_string();
            if std::env::var_os("GRID_VERBOSE").is_some() {
                eprintln!("STOPPED {}", m.chars().take(90).collect::<String>());
            }
            return if m.trim().is_empty() {
                Err("an empty run error".into())
            } else {
                Ok("stopped")
            };
        }
    };
    let bad = non_finite_paths(&c.doc);
    if !bad.is_empty() {
        return Err(format!("non-finite floats in result.json: {bad:?}"));
    }
    if pictures {
        let dir = std::env::temp_dir().join(format!("fl-grid-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        let ens = EnsembleInfo {
            samples: c.doc.ensemble.as_ref().map(|_| c.doc.samples).unwrap_or(0),
            histogram: c.doc.force_histogram.as_ref(),
        };
        let r = write_pictures(&dir, &sc, &c.outcome, c.field.as_ref(), ens);
        let _ = std::fs::remove_dir_all(&dir);
        r.map_err(|e| format!("pictures failed: {e}"))?;
    }
    Ok("result")
}

#[test]
fn every_combination_gives_a_result_or_a_clean_error() {
    let tensions = ["allow", "forbid", "unchecked"];
    let (mut cases, mut results, mut refused, mut stopped) = (0usize, 0usize, 0usize, 0usize);
    let mut failures = Vec::new();
    for rule in rules() {
        let noisy = rule.to_string().contains('{') && rule.to_string().matches('{').count() > 1
            || rule.to_string().contains("simplex")
            || rule.to_string().contains("singular");
        let kind = rule["kind"].as_str().unwrap_or("");
        let fx = if kind == "q_model" { 0.0 } else { 1.0 };
        for (lattice, span) in lattices() {
            let layers = lattice["layers"].as_u64().unwrap_or(1);
            for load in loads(layers, span, fx) {
                let out = &outputs(layers, kind.starts_with("trollope"))[cases % 5];
                let mut v = json!({
                    "name": "grid",
                    "lattice": lattice,
                    "rule": rule,
                    "load": load,
                    "output": out,
                    "tension": tensions[cases % 3],
                });
                if noisy {
                    v["samples"] = json!(1 + (cases % 2));
                    v["seed"] = json!(cases);
                }
                let pictures = cases % 7 == 0;
                cases += 1;
                match catch_unwind(AssertUnwindSafe(|| try_case(&v, pictures))) {
                    Ok(Ok("result")) => results += 1,
                    Ok(Ok("refused")) => refused += 1,
                    Ok(Ok(_)) => stopped += 1,
                    Ok(Err(e)) => failures.push(format!("{v}: {e}")),
                    Err(_) => failures.push(format!("{v}: PANIC")),
                }
            }
        }
    }
    eprintln!(
        "{cases} combinations: {results} results, {refused} refused at validation, {stopped} \
         stopped with an error, {} failures",
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {cases} combinations failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // the grid is not vacuous: most cases run
    assert!(results > cases / 3, "{results} of {cases} ran");
}
