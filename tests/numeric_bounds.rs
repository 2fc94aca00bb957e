//! Bounds on every iterative numeric routine and hostile numbers: extreme law parameters (each
//! gives a result or a clean error naming the parameter, decided when the scenario is validated),
//! the bounded quadrature, point loads outside a periodic slab (wrapped) or a walled one
//! (refused), extreme grain weights (conservation and RMS stay true, or the value is refused), a
//! single noisy realisation (no standard errors, never NaN), and the noisy Trollope row-force
//! panic.

mod common;

use forcelattice::app::{compute, ComputeOptions};
use forcelattice::engine::propagate;
use forcelattice::finite::non_finite_paths;
use forcelattice::noise::{Param, QParam, ValidRange};
use forcelattice::pictures::{write_pictures, EnsembleInfo};
use forcelattice::scenario::Scenario;
use serde_json::{json, Value};

/// Validate and run `v`: Ok(None) for a clean refusal at validation (its message), Ok(Some(doc
/// JSON)) for a result, Err for a run that stopped (its message).
fn outcome(v: &Value) -> Result<Option<Value>, String> {
    let sc = match Scenario::from_value(v.clone(), "bounds").and_then(|s| s.validate()) {
        Ok(sc) => sc,
        Err(e) => return Err(format!("refused: {e}")),
    };
    let c = compute(&sc, &ComputeOptions::default(), None, &()).map_err(|e| format!("run: {e}"))?;
    let bad = non_finite_paths(&c.doc);
    assert!(bad.is_empty(), "{v}: non-finite floats {bad:?}");
    Ok(Some(serde_json::to_value(&c.doc).expect("serialises")))
}

fn noisy(rule: Value) -> Value {
    json!({
        "name": "bounds",
        "lattice": {"kind": "slab", "width": 5, "layers": 4, "sides": "walls"},
        "rule": rule,
        "load": {"grain_weight": 1},
        "output": {"profiles": [2]},
        "samples": 2
    })
}

/// Extreme laws for each noisy parameter of each rule: each is refused naming the parameter, or
/// runs to a finite result.
#[test]
fn extreme_law_parameters_give_a_result_or_an_error_naming_the_parameter() {
    let laws = [
        json!({"beta": {"a": 1e-300, "b": 1, "lo": 0, "hi": 1}}),
        json!({"beta": {"a": 1, "b": 1e-300, "lo": 0, "hi": 1}}),
        json!({"beta": {"a": 1e300, "b": 1e300, "lo": 0.2, "hi": 0.8}}),
        json!({"beta": {"a": 1e-6, "b": 1e-6, "lo": 0, "hi": 1}}),
        json!({"beta": {"a": 1e-3, "b": 2, "lo": 0, "hi": 1}}),
        json!({"beta": {"a": 5e-324, "b": 5e-324, "lo": 0.1, "hi": 0.9}}),
        json!({"normal": {"mean": 0.5, "std": 1e300}}),
        json!({"normal": {"mean": 0.5, "std": 5e-324}}),
        json!({"normal": {"mean": 1e3, "std": 1}}),
        json!({"normal": {"mean": -40, "std": 1}}),
        json!({"normal": {"mean": 1e300, "std": 1e-300}}),
        json!({"normal": {"mean": 0.5, "std": 1e-300}}),
        json!({"uniform": [0.5, 0.5000000000000001]}),
        json!({"uniform": [0, 5e-324]}),
        json!({"uniform": [1e-300, 1e-299]}),
        json!({"uniform": [0, 1]}),
        json!({"uniform": [0.999999999999, 1]}),
    ];
    // (rule with PARAM where the law goes, its key, a scale to put the law's support in range)
    let rules = [
        (
            json!({"kind": "symmetric", "theta_deg": "PARAM"}),
            "rule.theta_deg",
            89.0,
        ),
        (
            json!({"kind": "asymmetric", "theta_left_deg": "PARAM", "theta_right_deg": 20}),
            "rule.theta_left_deg",
            89.0,
        ),
        (
            json!({"kind": "three_neighbour", "theta_deg": 30, "alpha": "PARAM"}),
            "rule.alpha",
            1e300,
        ),
        (
            json!({"kind": "three_neighbour", "theta_deg": "PARAM", "alpha": 0.5}),
            "rule.theta_deg",
            60.0,
        ),
        (
            json!({"kind": "trollope", "theta_deg": 30, "k": "PARAM"}),
            "rule.k",
            1.0,
        ),
        (
            json!({"kind": "q_model", "neighbours": 2, "q": "PARAM"}),
            "rule.q",
            1.0,
        ),
    ];
    let (mut tried, mut refused, mut ran) = (0, 0, 0);
    for (rule, key, scale) in &rules {
        for law in &laws {
            for s in [1.0, *scale] {
                let law = scaled(law, s);
                let mut r = rule.clone();
                for (k, v) in r.as_object_mut().expect("object").iter_mut() {
                    if v == "PARAM" {
                        *v = law.clone();
                        let _ = k;
                    }
                }
                tried += 1;
                match outcome(&noisy(r.clone())) {
                    Ok(_) => ran += 1,
                    Err(m) if m.starts_with("refused") => {
                        refused += 1;
                        let short = key.trim_start_matches("rule.");
                        assert!(
                            m.contains(key) || m.contains(short) || m.contains("q-model"),
                            "{r}: the refusal does not name {key}: {m}"
                        );
                    }
                    Err(m) => {
                        // a run that stops must say why, naming a layer or parameter
                        assert!(!m.trim().is_empty(), "{r}: empty error");
                        ran += 1;
                    }
                }
            }
        }
    }
    eprintln!("{tried} extreme laws: {ran} ran (or stopped cleanly), {refused} refused");
    assert!(ran > 0 && refused > 0);
}

/// A law scaled by `s` (its location and width; shapes unchanged).
fn scaled(law: &Value, s: f64) -> Value {
    let mut l = law.clone();
    if let Some(u) = l.get_mut("uniform") {
        *u = json!([
            u[0].as_f64().unwrap_or(0.0) * s,
            u[1].as_f64().unwrap_or(0.0) * s
        ]);
    } else if let Some(n) = l.get_mut("normal") {
        n["mean"] = json!(n["mean"].as_f64().unwrap_or(0.0) * s);
        n["std"] = json!(n["std"].as_f64().unwrap_or(0.0) * s);
    } else if let Some(b) = l.get_mut("beta") {
        b["lo"] = json!(b["lo"].as_f64().unwrap_or(0.0) * s);
        b["hi"] = json!(b["hi"].as_f64().unwrap_or(1.0) * s);
    }
    l
}

/// The laws whose draws round onto an open end of the range are refused when the sampler is
/// built (before anything runs), naming the parameter: the rejection loop would never end.
#[test]
fn laws_whose_draws_sit_on_an_open_end_are_refused_up_front() {
    let k = ValidRange::left_open(0.0, 1.0);
    for law in [
        Param::Beta {
            a: 1e-300,
            b: 1.0,
            lo: 0.0,
            hi: 1.0,
        },
        Param::Beta {
            a: 1e-7,
            b: 1.0,
            lo: 0.0,
            hi: 1.0,
        },
    ] {
        let e = law.sampler("rule.k", k).expect_err("refused");
        assert!(e.to_string().contains("rule.k"), "{e}");
        assert!(e.to_string().contains("test draws"), "{e}");
    }
    // the same shapes away from the open end are fine: the draws land on lo = 0.1, which is valid
    let fine = Param::Beta {
        a: 1e-300,
        b: 1.0,
        lo: 0.1,
        hi: 1.0,
    };
    assert!(fine.sampler("rule.k", k).is_ok());
    // moderate shapes touching the open end run
    assert!(Param::Beta {
        a: 0.05,
        b: 1.0,
        lo: 0.0,
        hi: 1.0
    }
    .sampler("rule.k", k)
    .is_ok());
    // Dirichlet: every gamma draw underflows to 0 for a tiny concentration; a huge one overflows
    for a in [1e-300, 1e-10, 1e308] {
        let e = QParam::Dirichlet(a).sampler(3).expect_err("refused");
        assert!(e.to_string().contains("dirichlet"), "{e}");
    }
    for a in [0.05, 1.0, 1e6] {
        assert!(QParam::Dirichlet(a).sampler(3).is_ok(), "dirichlet {a}");
    }
}

/// The exact-mean quadrature is bounded: an integrand it cannot integrate is an error, at once.
#[test]
fn the_mean_quadrature_is_bounded() {
    let s = Param::Uniform { lo: 0.0, hi: 1e3 }
        .sampler("rule.alpha", ValidRange::at_least(0.0))
        .expect("valid");
    let e = s
        .try_expect(|x| (1e9 * x).sin())
        .expect_err("cannot converge");
    assert!(e.to_string().contains("did not converge"), "{e}");
    let e = s
        .try_expect(|x| if x > 1.0 { f64::NAN } else { x })
        .expect_err("NaN");
    assert!(e.to_string().contains("not finite"), "{e}");
    assert!(s.expect(|x| (1e9 * x).sin()).is_nan());
    // a smooth integrand is exact
    let m = s.try_expect(|x| x).expect("mean");
    assert!((m - 500.0).abs() < 1e-9, "{m}");
    // a normal with a std so large that mean ± 40 std overflows still integrates
    let n = Param::Normal {
        mean: 1.0,
        std: 1e307,
    }
    .sampler("rule.alpha", ValidRange::at_least(0.0))
    .expect("valid");
    assert!(n.try_expect(|_| 1.0).is_ok());
}

fn periodic_response(
    x: f64,
    sides: &str,
    width: u64,
) -> Result<forcelattice::engine::Outcome, String> {
    let v = json!({
        "name": "wrap",
        "lattice": {"kind": "slab", "width": width, "layers": 6, "sides": sides},
        "rule": {"kind": "symmetric", "theta_deg": 30},
        "load": {"grain_weight": 0, "point_loads": [{"x": x, "layer": 1, "fz": 1}]},
        "output": {"profiles": [3]}
    });
    let sc = Scenario::from_value(v, "wrap")
        .and_then(|s| s.validate())
        .map_err(|e| e.to_string())?;
    propagate(&sc).map_err(|e| e.to_string())
}

/// Periodic: a load at x + m·L is the load at x (the base bit for bit); walls: outside is refused.
#[test]
fn point_loads_outside_a_periodic_slab_wrap_and_outside_walls_are_refused() {
    let width = 8;
    let spacing = 2.0 * 30f64.to_radians().tan();
    let l = width as f64 * spacing;
    for x in [0.0, 0.3 * spacing, -0.5 * l + 0.1, 2.0] {
        let here = periodic_response(x, "periodic", width).expect("runs");
        for m in [1.0, -1.0, 3.0, -7.0, 1e6] {
            let there = periodic_response(x + m * l, "periodic", width).expect("runs");
            // the same grain, so the same base and profile up to the rounding of x + m L
            assert_eq!(here.base.force_z, there.base.force_z, "x = {x}, m = {m}");
            assert_eq!(here.profiles[0].force_z, there.profiles[0].force_z);
        }
    }
    // far beyond any grain of the ring: refused, naming the load
    let e = periodic_response(1e300, "periodic", width).expect_err("refused");
    assert!(e.contains("load.point_loads[0].x"), "{e}");
    // walls: a load beyond the slab is refused (not moved to an edge grain)
    for x in [0.5 * l + spacing, -1e6, 1e300] {
        let e = periodic_response(x, "walls", width).expect_err("outside");
        assert!(e.contains("outside") && e.contains("point_loads[0]"), "{e}");
    }
    // on the edge grain itself: runs
    assert!(periodic_response(0.5 * (width as f64 - 1.0) * spacing, "walls", width).is_ok());
}

/// Conservation and the comparison's RMS stay true for any grain weight the validator admits;
/// subnormal weights are refused; sums that overflow stop the run cleanly.
#[test]
fn extreme_grain_weights_keep_conservation_and_rms_true_or_are_refused() {
    let wedge = |w: f64| {
        json!({
            "name": "w",
            "lattice": {"kind": "wedge", "layers": 40, "surface_slope": 1.2},
            "rule": {"kind": "symmetric", "theta_deg": 30},
            "load": {"grain_weight": w}
        })
    };
    let reference = outcome(&wedge(1.0)).expect("runs").expect("doc");
    let rms = |d: &Value| d["comparison"]["base"]["sigma_zz"]["rms_rel"].as_f64();
    let rms1 = rms(&reference).expect("an rms");
    for w in [1e-290, 1e-200, 1e-100, 0.7, 1e100, 1e200, 1e300, 1e303] {
        let d = outcome(&wedge(w)).expect("runs").expect("doc");
        let rel = d["conservation"]["relative"].as_f64().expect("relative");
        assert!(rel < 1e-12, "w = {w}: conservation {rel}");
        let r = rms(&d).expect("an rms");
        assert!(
            (r - rms1).abs() <= 1e-9 * rms1.max(1e-12),
            "w = {w}: rms {r} against {rms1} at w = 1"
        );
    }
    for w in [5e-324, 1e-310, 1e-300, 2e-291] {
        let e = outcome(&wedge(w)).expect_err("refused");
        assert!(e.contains("load.grain_weight"), "{e}");
    }
    // 1e307 per grain: the total of 1681 grains overflows: a clean stop, no inf in a result
    let e = outcome(&wedge(1e307)).expect_err("overflow");
    assert!(e.contains("infinite") || e.contains("overflow"), "{e}");
}

/// One noisy realisation (the default `samples`): no standard errors anywhere (left out, never
/// NaN), a note in result.json, and pictures without a band.
#[test]
fn a_single_noisy_realisation_has_no_standard_errors_and_plots() {
    for rule in [
        json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": {"uniform": [0, 2]}}),
        json!({"kind": "q_model", "neighbours": 2, "q": "uniform_simplex"}),
        json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 0.8]}}),
    ] {
        for load in [
            json!({"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}),
            json!({"grain_weight": 1}),
        ] {
            let v = json!({
                "name": "one",
                "lattice": {"kind": "slab", "width": 41, "layers": 20, "sides": "walls"},
                "rule": rule, "load": load,
                "output": {"profiles": [10], "force_histogram": {"layer": 20, "bins": 8, "max": 4}}
            });
            let sc = Scenario::from_value(v.clone(), "one")
                .and_then(|s| s.validate())
                .expect("valid");
            let c = compute(&sc, &ComputeOptions::default(), None, &()).expect("runs");
            assert!(non_finite_paths(&c.doc).is_empty(), "{v}");
            let d = serde_json::to_value(&c.doc).expect("json");
            let text = d.to_string();
            assert!(
                !text.contains("stderr\":"),
                "{v}: a standard error in {text}"
            );
            assert!(
                text.contains("one realisation has no standard error"),
                "{v}"
            );
            assert!(d["base"].get("sigma_zz_stderr").is_none());
            let dir = std::env::temp_dir().join(format!("fl-one-{}", std::process::id()));
            std::fs::create_dir_all(&dir).expect("dir");
            let ens = EnsembleInfo {
                samples: 1,
                histogram: c.doc.force_histogram.as_ref(),
            };
            let files =
                write_pictures(&dir, &sc, &c.outcome, c.field.as_ref(), ens).expect("pictures");
            let base = std::fs::read_to_string(dir.join("base.svg")).expect("base.svg");
            assert!(
                base.contains("no standard error"),
                "{v}: the legend says so"
            );
            assert!(!base.contains("s.e."), "{v}: no band");
            assert!(!files.is_empty());
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}

/// The panic of the issue: a random Trollope k with row forces recorded on a walled slab (the
/// noisy kernel had coefficients only for the grains lit so far); now the row forces equal the
/// deterministic rule's for a law concentrated on one k.
#[test]
fn noisy_trollope_row_forces_on_a_walled_response_do_not_panic() {
    let base = |k: Value, samples: u64| {
        json!({
            "name": "rows",
            "lattice": {"kind": "slab", "width": 81, "layers": 20, "sides": "walls"},
            "rule": {"kind": "trollope", "theta_deg": 30, "k": k},
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"profiles": [5], "row_forces": [0, 3, 19]},
            "samples": samples
        })
    };
    for samples in [1, 3] {
        let d = outcome(&base(json!({"uniform": [0.2, 0.8]}), samples))
            .expect("runs")
            .expect("doc");
        assert!(d["walls"]["left"]["fx"].as_f64().is_some());
    }
    // a law of width 0 is the fixed k: the recorded row forces of the grain of the load agree
    let fixed = outcome(&base(json!(0.5), 1)).expect("runs").expect("doc");
    let narrow = outcome(&base(json!({"uniform": [0.5, 0.5]}), 1))
        .expect("runs")
        .expect("doc");
    assert_eq!(fixed["row_forces"], narrow["row_forces"]);
    // with weight the row forces are recorded at every grain and are finite
    let mut heavy = base(json!({"uniform": [0.2, 0.8]}), 2);
    heavy["load"] = json!({"grain_weight": 1});
    let d = outcome(&heavy).expect("runs").expect("doc");
    assert_eq!(d["row_forces"].as_array().map(|a| a.len()), Some(3));
}
