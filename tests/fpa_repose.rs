//! The FPA model at real repose angles: poured wedges at φ = 25°–40° on their own surface
//! χ = cot φ (where the inward bond reaches further per layer than the surface, tan θL ≥ χ
//! from φ = 30° on) run, conserve the load and converge to the characteristics solution; the
//! refusal of a wedge follows its construction (poured: the outward reach only; sieved: both).

mod common;
use common::*;
use forcelattice::app::{self, ComputeOptions};
use forcelattice::scenario::{Scenario, ScenarioError};
use serde_json::{json, Value};

/// Site-wise and binned L1 error of the base against the continuum, and the conservation
/// residual, of the FPA preset's poured wedge at repose `phi` with `layers` layers.
fn fpa_wedge(phi: f64, layers: usize) -> (f64, f64, f64) {
    let sc = Scenario::from_value(
        json!({
            "name": "fpa",
            "lattice": {"kind": "wedge", "layers": layers, "surface_slope": "repose", "construction": "poured"},
            "rule": {"kind": "fpa", "repose_deg": phi}
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap();
    let c = app::compute(&sc, &ComputeOptions::default(), None, &()).unwrap();
    let (ex, ez) = conservation_error(&c.outcome);
    let d: Value = serde_json::to_value(&c.doc).unwrap();
    let base = &d["comparison"]["base"]["sigma_zz"];
    (
        base["l1_rel"].as_f64().unwrap(),
        base["l1_rel_binned"].as_f64().unwrap(),
        ex.max(ez),
    )
}

#[test]
fn fpa_wedges_at_real_repose_angles_converge_to_the_characteristics_solution() {
    let mut table = Vec::new();
    for phi in [25.0, 30.0, 33.0, 35.0, 40.0] {
        let errs: Vec<(f64, f64, f64)> =
            [100, 200, 400].iter().map(|&h| fpa_wedge(phi, h)).collect();
        table.push((phi, errs.clone()));
        for (h, (l1, binned, cons)) in [100, 200, 400].iter().zip(&errs) {
            assert!(*cons < 1e-14, "φ = {phi}, H = {h}: conservation {cons:e}");
            assert!(binned <= l1, "φ = {phi}, H = {h}");
        }
        for w in errs.windows(2) {
            assert!(
                w[1].0 < 0.7 * w[0].0,
                "φ = {phi}: site-wise L1 must fall with depth: {errs:?}"
            );
            assert!(
                w[1].1 < 0.7 * w[0].1,
                "φ = {phi}: binned L1 must fall with depth: {errs:?}"
            );
        }
        assert!(
            errs[2].0 <= 0.01,
            "φ = {phi}: L1 {} at 400 layers",
            errs[2].0
        );
    }
    println!("φ, (site-wise L1, binned L1, conservation) at H = 100, 200, 400: {table:#?}");
}

fn refusal(lattice: Value, rule: Value) -> Option<String> {
    match Scenario::from_value(json!({"lattice": lattice, "rule": rule}), "test")
        .and_then(|s| s.validate())
    {
        Ok(_) => None,
        Err(ScenarioError::Invalid { key, allowed, .. }) => Some(format!("{key}: {allowed}")),
        Err(e) => Some(e.to_string()),
    }
}

#[test]
fn wedge_refusals_follow_the_construction() {
    let (tl, tr) = (60f64.to_radians().tan(), 30f64.to_radians().tan());
    let rule = json!({"kind": "asymmetric", "theta_left_deg": 60, "theta_right_deg": 30});
    let wedge = |chi: f64, c: &str| json!({"kind": "wedge", "layers": 60, "surface_slope": chi, "construction": c});
    // Poured: only the outward bond must stay inside, χ ≥ tan θR (equality: the surface is a
    // bond line), whatever the inward reach.
    for chi in [tr, 0.9, tl, 3.0] {
        assert_eq!(
            refusal(wedge(chi, "poured"), rule.clone()),
            None,
            "poured χ = {chi}"
        );
    }
    let e = refusal(wedge(0.999 * tr, "poured"), rule.clone()).unwrap();
    assert!(
        e.starts_with("lattice.surface_slope") && e.contains("outward"),
        "{e}"
    );
    // Sieved: each bond is the outward bond of one half, χ ≥ max(tan θL, tan θR).
    assert_eq!(refusal(wedge(tl, "sieved"), rule.clone()), None);
    let e = refusal(wedge(0.999 * tl, "sieved"), rule.clone()).unwrap();
    assert!(
        e.starts_with("lattice.surface_slope") && e.contains("steepest"),
        "{e}"
    );
    // The same for the half domain of a poured wedge.
    let half = json!({"kind": "wedge", "layers": 60, "surface_slope": 0.9, "construction": "poured", "symmetry": "half"});
    assert_eq!(refusal(half, rule.clone()), None);
}

/// A poured wedge whose surface is exactly the outward bond line, and one whose inward bond
/// reaches four times the surface per layer: both run to the base, conserve the load, and are
/// mirror-symmetric; the half domain gives the same base.
#[test]
fn extreme_poured_wedges_run_and_conserve() {
    for (tl_deg, tr_deg, chi) in [
        (45.0, 15.0, 15f64.to_radians().tan()),
        (75.0, 10.0, 0.25 * 75f64.to_radians().tan()),
    ] {
        let rule =
            json!({"kind": "asymmetric", "theta_left_deg": tl_deg, "theta_right_deg": tr_deg});
        let o = run(
            json!({"kind": "wedge", "layers": 300, "surface_slope": chi, "construction": "poured"}),
            rule.clone(),
            json!({"grain_weight": 1.0}),
        );
        let (ex, ez) = conservation_error(&o);
        assert!(ex.max(ez) < 1e-14, "θL = {tl_deg}: {ex:e} {ez:e}");
        let b = &o.base;
        let n = b.x.len();
        for i in 0..n {
            assert!((b.x[i] + b.x[n - 1 - i]).abs() < 1e-9);
            let s = b.sigma_zz[i].abs().max(1.0);
            assert!((b.sigma_zz[i] - b.sigma_zz[n - 1 - i]).abs() < 1e-12 * s);
        }
        let h = run(
            json!({"kind": "wedge", "layers": 300, "surface_slope": chi, "construction": "poured", "symmetry": "half"}),
            rule,
            json!({"grain_weight": 1.0}),
        );
        let right: Vec<f64> = (0..n)
            .filter(|&i| b.x[i] >= 0.0)
            .map(|i| b.sigma_zz[i])
            .collect();
        let hr: Vec<f64> = (0..h.base.x.len())
            .filter(|&i| h.base.x[i] >= 0.0)
            .map(|i| h.base.sigma_zz[i])
            .collect();
        assert_eq!(right.len(), hr.len());
        for (a, c) in right.iter().zip(&hr) {
            assert!(
                (a - c).abs() < 1e-9 * a.abs().max(1.0),
                "half domain {a} vs {c}"
            );
        }
    }
}
