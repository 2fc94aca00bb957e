//! Fitted constants against their predictions (`comparison.checks`, `comparison.warnings`):
//! rectified Trollope's coarse-grained field obeys its OSL closure η = tan²θ/k,
//! μ = −tan θ (1−k)/k (its row contacts are booked), every OSL rule's fit agrees with its
//! prediction, and a mismatch is a loud warning in result.json and the summary.

use forcelattice::coarse_graining::StressField;
use forcelattice::comparison::{self, checks};
use forcelattice::engine::propagate;
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use forcelattice::theory;
use serde_json::{json, Value};

fn valid(v: Value) -> Valid {
    Scenario::from_value(v, "test").unwrap().validate().unwrap()
}

fn wedge(rule: Value, layers: usize, field: Option<Value>) -> Valid {
    let theta = rule["theta_deg"].as_f64().unwrap_or(30.0);
    let chi = 1.2 * theta.to_radians().tan().max(0.3) + 0.5;
    let mut v = json!({
        "name": "fit",
        "lattice": {"kind": "wedge", "layers": layers, "surface_slope": chi, "construction": "poured"},
        "rule": rule,
        "load": {"grain_weight": 1}
    });
    if let Some(f) = field {
        v["output"] = json!({"field": f});
    }
    valid(v)
}

/// (fitted η − predicted, fitted μ − predicted, source, σxx field L1 error or NaN)
fn fit_of(sc: &Valid) -> (f64, f64, &'static str, comparison::Comparison) {
    let out = propagate(sc).unwrap();
    let th = theory::predict(sc, &out.base.x).unwrap();
    let c = comparison::compare(sc, &out, &th);
    let f = c.osl_fit.clone().unwrap();
    (
        f.eta.unwrap() - f.eta_predicted.unwrap(),
        f.mu.unwrap() - f.mu_predicted.unwrap(),
        f.source,
        c,
    )
}

#[test]
fn rectified_trollope_field_fits_its_predicted_eta_and_mu() {
    for (theta, k) in [(30.0, 0.4), (20.0, 0.7), (40.0, 0.2), (30.0, 1.0)] {
        let rule = json!({"kind": "trollope_rectified", "theta_deg": theta, "k": k});
        for field in [
            None,
            Some(json!({"bin_layers": 20, "bin_columns": 20})),
            Some(json!({"bin_layers": 10, "bin_columns": 7})),
        ] {
            let sc = wedge(rule.clone(), 200, field.clone());
            let (de, dm, source, c) = fit_of(&sc);
            println!("rectified θ = {theta}, k = {k}, {source}: η − η_pred = {de:.2e}, μ − μ_pred = {dm:.2e}, residual {:.1e}", c.osl_fit.as_ref().unwrap().residual_rel);
            assert!(
                de.abs() < 1e-9 && dm.abs() < 1e-9,
                "θ = {theta}, k = {k}, {field:?}: {de} {dm}"
            );
            assert!(c.osl_fit.as_ref().unwrap().residual_rel < 1e-12);
            assert_eq!(c.checks.len(), 2);
            assert!(c.checks.iter().all(|c| c.agrees), "{:?}", c.checks);
            assert!(c.warnings.is_empty(), "{:?}", c.warnings);
            if field.as_ref().is_some_and(|f| f["bin_layers"] == 20) {
                // the field's σxx (row force included) against the continuum's: within 1 % at
                // 200 layers (measured 0.50-0.88 %; the bins at the centreline, whose junction
                // contact is short, err most); without the row contacts it was 45 %
                let fd = c.field.as_ref().unwrap();
                println!(
                    "  field L1: zz {:.4}, xx {:.4}, xz {:.4}",
                    fd.sigma_zz.l1_rel, fd.sigma_xx.l1_rel, fd.sigma_xz.l1_rel
                );
                assert!(fd.sigma_xx.l1_rel < 0.01, "{fd:?}");
            }
        }
    }
}

/// Without the row contacts the field would fit Trollope's bonds alone, η = tan²θ, μ = 0: the
/// row contacts carry the difference, t²(1−k)/k of σzz and −t(1−k)/k of σxz.
#[test]
fn the_row_contacts_carry_the_difference_from_the_bond_stress() {
    let (theta, k) = (30f64, 0.4);
    let t = theta.to_radians().tan();
    let sc = wedge(
        json!({"kind": "trollope_rectified", "theta_deg": theta, "k": k}),
        200,
        Some(json!({"bin_layers": 20, "bin_columns": 20})),
    );
    let out = propagate(&sc).unwrap();
    let f: &StressField = out.field.as_ref().unwrap();
    let mut n = 0;
    for row in f.bins().rows() {
        let (zz, xx, xz, fill) = (
            row[StressField::SIGMA_ZZ],
            row[StressField::SIGMA_XX],
            row[StressField::SIGMA_XZ],
            row[StressField::FILL],
        );
        let x = row[StressField::X];
        if fill < 0.999 || x.abs() < 2.0 * f.bin_width || zz == 0.0 {
            continue;
        }
        let s = x.signum();
        let row_part = xx - t * t * zz;
        let want = t * t * (1.0 - k) / k * zz - s * t * (1.0 - k) / k * xz;
        assert!(
            (row_part - want).abs() < 1e-12 * zz,
            "x = {x}: {row_part} vs {want}"
        );
        n += 1;
    }
    assert!(n > 20, "{n}");
}

#[test]
fn every_osl_rule_fit_agrees_with_its_prediction() {
    let cases = [
        wedge(
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
            100,
            None,
        ),
        wedge(
            json!({"kind": "symmetric", "theta_deg": 30}),
            100,
            Some(json!({"bin_layers": 10, "bin_columns": 10})),
        ),
        valid(
            json!({"name": "s", "lattice": {"kind": "slab", "width": 201, "layers": 80, "sides": "periodic"},
                     "rule": {"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7},
                     "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}}),
        ),
        valid(
            json!({"name": "s", "lattice": {"kind": "slab", "width": 201, "layers": 80, "sides": "walls"},
                     "rule": {"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4},
                     "load": {"grain_weight": 1}, "output": {"field": {"bin_layers": 10, "bin_columns": 10}}}),
        ),
    ];
    for sc in &cases {
        let out = propagate(sc).unwrap();
        let th = theory::predict(sc, &out.base.x).unwrap();
        let c = comparison::compare(sc, &out, &th);
        assert!(!c.checks.is_empty(), "{}", sc.rule.kind());
        for ch in &c.checks {
            println!("{}: {} {:.3e}", sc.rule.kind(), ch.quantity, ch.abs_diff);
        }
        assert!(
            c.checks.iter().all(|c| c.agrees),
            "{}: {:?}",
            sc.rule.kind(),
            c.checks
        );
        assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    }
}

/// The mechanism can fail: a fit that contradicts its prediction is a warning in
/// `comparison.warnings` and a `warning:` line of the summary.
#[test]
fn a_mismatch_is_a_loud_warning() {
    let sc = wedge(
        json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4}),
        100,
        None,
    );
    let out = propagate(&sc).unwrap();
    let mut doc = ResultDoc::new(&sc, &out, 0.0, 1);
    assert!(!doc.summary().contains("warning"), "{}", doc.summary());
    let c = doc.comparison.as_mut().unwrap();
    let mut fit = c.osl_fit.clone().unwrap();
    // the bond-only fit the field gave before its row contacts were booked
    fit.eta = Some(1.0 / 3.0);
    fit.mu = Some(0.0);
    c.checks = checks::osl_checks(&fit);
    c.warnings = checks::warnings(&c.checks, doc.theory.as_ref().unwrap());
    assert_eq!(c.warnings.len(), 2, "{:?}", c.warnings);
    assert!(
        c.warnings[0].contains("osl_fit.eta") && c.warnings[0].contains("0.833333333"),
        "{}",
        c.warnings[0]
    );
    let s = doc.summary();
    assert!(
        s.contains("warning: osl_fit.eta: measured 0.333333333")
            && s.contains("warning: osl_fit.mu"),
        "{s}"
    );
    let v = serde_json::to_value(&doc).unwrap();
    assert_eq!(v["comparison"]["checks"][0]["agrees"], json!(false));
    // a tiny difference within the tolerance agrees
    let ok = checks::ConstantCheck::new("x", 1.0 + 5e-7, 1.0, checks::FIT_TOLERANCE);
    assert!(ok.agrees && ok.warning().is_none());
    assert!(!checks::ConstantCheck::new("x", f64::NAN, 1.0, 1e-6).agrees);
}

/// A load through the contacts (and every load of the rectified rule, whose split takes them in
/// its incident sum) is booked once in the field: below the load each layer carries it exactly.
#[test]
fn field_books_contact_loads_once() {
    for (rule, via) in [
        (
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.5}),
            "contacts",
        ),
        (
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.5}),
            "weight",
        ),
        (
            json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.5}),
            "weight",
        ),
        (json!({"kind": "symmetric", "theta_deg": 30}), "contacts"),
    ] {
        let sc = valid(
            json!({"name": "f", "lattice": {"kind": "slab", "width": 201, "layers": 40, "sides": "walls"},
            "rule": rule, "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 3, "fz": 1, "via": via}]},
            "output": {"field": {"bin_layers": 10, "bin_columns": 10}}}),
        );
        let out = propagate(&sc).unwrap();
        let f = out.field.as_ref().unwrap();
        let area = f.bin_width * f.bin_layers as f64;
        let mut by_z = std::collections::BTreeMap::<i64, f64>::new();
        for row in f.bins().rows() {
            *by_z
                .entry((row[StressField::Z] * 8.0).round() as i64)
                .or_default() += row[StressField::SIGMA_ZZ] * area;
        }
        let sums: Vec<f64> = by_z.values().copied().collect();
        // first bin row: layers 3..10 carry the load (7 layers), then 10 per bin row
        assert!((sums[0] - 7.0).abs() < 1e-12, "{rule} {via}: {sums:?}");
        for s in &sums[1..] {
            assert!((s - 10.0).abs() < 1e-12, "{rule} {via}: {sums:?}");
        }
    }
}
