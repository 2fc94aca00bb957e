//! The centreline of a poured wedge, measured (docs/continuum.md, "The centreline of a poured
//! wedge"): the linear junction's notch does not shrink with depth and the tool says so
//! (`comparison.centreline`), while its binned error near x = 0 falls; the centre-grain junction
//! (`lattice.centreline = "centre_grain"`) conserves the load to rounding and its site-wise error
//! near x = 0 falls with depth. `cargo test --release --test centreline -- --nocapture` prints
//! the table of docs/continuum.md.

mod common;
use common::*;
use forcelattice::app::{self, ComputeOptions};
use forcelattice::scenario::{Scenario, ScenarioError};
use serde_json::{json, Value};

/// The centreline block, the comparison's whole-profile site-wise L1 and the conservation
/// residual of a wedge (`rule`, `lattice` keys) run to `layers` layers.
struct Run {
    centre: Value,
    l1: f64,
    conservation: f64,
    summary: String,
}

fn run_wedge(lattice: Value, rule: Value, layers: usize, profiles: &[usize]) -> Run {
    let scenario = |n: usize, profiles: &[usize]| {
        let mut lat = lattice.clone();
        lat["kind"] = json!("wedge");
        lat["layers"] = json!(n);
        Scenario::from_value(
            json!({"name": "centreline", "lattice": lat, "rule": rule,
                   "output": {"profiles": profiles}}),
            "test",
        )
        .unwrap()
        .validate()
        .unwrap()
    };
    let sc = scenario(layers, profiles);
    let c = app::compute(&sc, &ComputeOptions::default(), None, &()).unwrap();
    let (ex, ez) = conservation_error(&c.outcome);
    // every recorded profile carries the whole load above it (forces the centre grain holds
    // for lines not started yet are booked on the innermost grain)
    for p in &c.outcome.profiles {
        let t = p.total();
        let grains = forcelattice::lattice::Domain::new(&scenario(p.layer, &[])).grains();
        assert!(
            (t[1] - grains).abs() <= 1e-12 * grains && t[0].abs() <= 1e-12 * grains,
            "profile {}: {t:?} against {grains} grains",
            p.layer
        );
    }
    let d: Value = serde_json::to_value(&c.doc).unwrap();
    Run {
        centre: d["comparison"]["centreline"].clone(),
        l1: d["comparison"]["base"]["sigma_zz"]["l1_rel"]
            .as_f64()
            .unwrap(),
        conservation: ex.max(ez),
        summary: c.doc.summary(),
    }
}

fn fpa(phi: f64) -> (Value, Value) {
    (
        json!({"surface_slope": "repose", "construction": "poured"}),
        json!({"kind": "fpa", "repose_deg": phi}),
    )
}

fn with_junction(mut lattice: Value, junction: &str) -> Value {
    lattice["centreline"] = json!(junction);
    lattice
}

/// (sites, max_rel, l1_rel, innermost_rel) per bin size.
fn bins(c: &Value) -> Vec<(u64, f64, f64, f64)> {
    c["bins"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            (
                b["sites"].as_u64().unwrap(),
                b["max_rel"].as_f64().unwrap(),
                b["l1_rel"].as_f64().unwrap(),
                b["innermost_rel"].as_f64().unwrap(),
            )
        })
        .collect()
}

fn row(label: &str, h: usize, r: &Run) -> String {
    let b = bins(&r.centre);
    let cells: Vec<String> = b
        .iter()
        .map(|(m, max, l1, _)| format!("{m}: {:.2} / {:.2}", 100.0 * max, 100.0 * l1))
        .collect();
    let rip = &r.centre["ripple_rel"];
    format!(
        "| {label} | {h} | {:+.1} | {} | {:+.1}/{:+.1} | {:.2} |",
        100.0 * b[0].3,
        cells.join(" | "),
        100.0 * rip[0].as_f64().unwrap(),
        100.0 * rip[1].as_f64().unwrap(),
        100.0 * r.l1
    )
}

const DEPTHS: [usize; 4] = [100, 200, 400, 800];

#[test]
fn centre_grain_site_error_falls_with_depth_and_conserves_the_load() {
    let mut table = Vec::new();
    for phi in [25.0, 30.0, 35.0] {
        let (lat, rule) = fpa(phi);
        let runs: Vec<Run> = DEPTHS
            .iter()
            .map(|&h| {
                run_wedge(
                    with_junction(lat.clone(), "centre_grain"),
                    rule.clone(),
                    h,
                    &[h / 2 + 1],
                )
            })
            .collect();
        for (h, r) in DEPTHS.iter().zip(&runs) {
            assert!(
                r.conservation < 1e-12,
                "φ = {phi}, H = {h}: {}",
                r.conservation
            );
            assert_eq!(r.centre["junction"], "centre_grain");
            table.push(row(&format!("FPA {phi}°, centre_grain"), *h, r));
        }
        for w in runs.windows(2) {
            let (a, b) = (bins(&w[0].centre), bins(&w[1].centre));
            // raw sites (bins of 1): the largest error near x = 0 and its L1 both fall
            assert!(b[0].1 < 0.75 * a[0].1, "φ = {phi}: site max {a:?} -> {b:?}");
            assert!(b[0].2 < 0.75 * a[0].2, "φ = {phi}: site L1 {a:?} -> {b:?}");
            assert!(w[1].l1 < 0.75 * w[0].l1, "φ = {phi}: whole-profile L1");
            let amp = |r: &Run| {
                let v = &r.centre["ripple_rel"];
                v[0].as_f64()
                    .unwrap()
                    .abs()
                    .max(v[1].as_f64().unwrap().abs())
            };
            assert!(amp(&w[1]) < 0.8 * amp(&w[0]), "φ = {phi}: ripple");
        }
        let deep = bins(&runs[2].centre);
        assert!(
            deep[0].1 < 0.01,
            "φ = {phi}: site max at 400 layers {deep:?}"
        );
        assert_eq!(runs[2].centre["site_error_large"], false);
    }
    println!(
        "junction | H | innermost site % | per bin size m: max % / L1 % | whole-profile site L1 %"
    );
    println!("{}", table.join("\n"));
}

#[test]
fn linear_junction_notch_stays_and_is_reported_while_its_binned_error_falls() {
    let mut table = Vec::new();
    for phi in [25.0, 30.0, 35.0] {
        let (lat, rule) = fpa(phi);
        let runs: Vec<Run> = DEPTHS
            .iter()
            .map(|&h| run_wedge(lat.clone(), rule.clone(), h, &[]))
            .collect();
        for (h, r) in DEPTHS.iter().zip(&runs) {
            let b = bins(&r.centre);
            table.push(row(&format!("FPA {phi}°, linear"), *h, r));
            // the notch: the site nearest x = 0 is 25-56 % low at every depth
            assert!(b[0].3 < -0.2, "φ = {phi}, H = {h}: {b:?}");
            assert_eq!(r.centre["junction"], "linear");
            assert_eq!(r.centre["site_error_large"], true);
            let note = r.centre["note"].as_str().unwrap();
            assert!(note.contains("do not shrink") && note.contains("centre_grain"));
            assert!(r
                .summary
                .contains("centreline: single base sites near x = 0"));
        }
        for w in runs.windows(2) {
            let (a, b) = (bins(&w[0].centre), bins(&w[1].centre));
            // binned by 8 sites, the L1 error near x = 0 falls with depth
            assert!(
                b[3].2 < 0.75 * a[3].2,
                "φ = {phi}: 8-site L1 {a:?} -> {b:?}"
            );
        }
        // the notch does not shrink: raw-site max at 800 layers is as large as at 100
        let (first, last) = (bins(&runs[0].centre), bins(&runs[3].centre));
        assert!(
            last[0].1 > 0.5 * first[0].1,
            "φ = {phi}: {first:?} {last:?}"
        );
    }
    println!("{}", table.join("\n"));
}

#[test]
fn sieved_wedge_has_no_centreline_error_of_its_own() {
    let mut table = Vec::new();
    let runs: Vec<Run> = DEPTHS
        .iter()
        .map(|&h| {
            run_wedge(
                json!({"surface_slope": 3f64.sqrt(), "construction": "sieved"}),
                json!({"kind": "symmetric", "theta_deg": 30}),
                h,
                &[],
            )
        })
        .collect();
    for (h, r) in DEPTHS.iter().zip(&runs) {
        table.push(row("sieved 30°", *h, r));
        assert_eq!(r.centre["construction"], "sieved");
    }
    for w in runs.windows(2) {
        let (a, b) = (bins(&w[0].centre), bins(&w[1].centre));
        assert!(b[0].1 < 0.75 * a[0].1, "{a:?} -> {b:?}");
    }
    println!("{}", table.join("\n"));
}

#[test]
fn half_domain_equals_full_domain_with_the_centre_grain() {
    let (lat, rule) = fpa(35.0);
    let lat = with_junction(lat, "centre_grain");
    let full = app::compute(
        &Scenario::from_value(json!({"lattice": {"kind": "wedge", "layers": 150, "surface_slope": lat["surface_slope"], "construction": "poured", "centreline": "centre_grain"}, "rule": rule}), "t")
            .unwrap()
            .validate()
            .unwrap(),
        &ComputeOptions::default(),
        None,
        &(),
    )
    .unwrap();
    let half = app::compute(
        &Scenario::from_value(json!({"lattice": {"kind": "wedge", "layers": 150, "surface_slope": lat["surface_slope"], "construction": "poured", "centreline": "centre_grain", "symmetry": "half"}, "rule": rule}), "t")
            .unwrap()
            .validate()
            .unwrap(),
        &ComputeOptions::default(),
        None,
        &(),
    )
    .unwrap();
    let (fb, hb) = (&full.outcome.base, &half.outcome.base);
    assert_eq!(fb.x.len(), hb.x.len());
    let scale = fb.force_z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..fb.x.len() {
        assert!((fb.x[i] - hb.x[i]).abs() < 1e-9);
        assert!(
            (fb.force_z[i] - hb.force_z[i]).abs() <= 1e-12 * scale,
            "site {i} at x = {}: {} against {}",
            fb.x[i],
            fb.force_z[i],
            hb.force_z[i]
        );
    }
}

#[test]
fn point_load_in_a_poured_wedge_is_conserved_by_the_centre_grain() {
    let sc = valid(
        json!({"kind": "wedge", "layers": 120, "surface_slope": 1.2, "construction": "poured", "centreline": "centre_grain"}),
        json!({"kind": "asymmetric", "theta_left_deg": 50, "theta_right_deg": 25}),
        json!({"grain_weight": 0, "point_loads": [{"layer": 10, "x": 4.0, "fx": 0.3, "fz": 1.0}]}),
    );
    let o = forcelattice::engine::propagate(&sc).unwrap();
    let (ex, ez) = conservation_error(&o);
    assert!(ex < 1e-12 && ez < 1e-12, "{ex:e} {ez:e}");
}

fn refusal(lattice: Value, rule: Value) -> String {
    match Scenario::from_value(json!({"lattice": lattice, "rule": rule}), "test")
        .and_then(|s| s.validate())
    {
        Ok(_) => "accepted".into(),
        Err(ScenarioError::Invalid { key, allowed, .. }) => format!("{key}: {allowed}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn centre_grain_is_refused_where_it_does_not_apply_and_written_back_only_when_chosen() {
    let sieved = refusal(
        json!({"kind": "wedge", "layers": 10, "surface_slope": 2, "centreline": "centre_grain"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
    );
    assert!(
        sieved.starts_with("lattice.centreline") && sieved.contains("poured"),
        "{sieved}"
    );
    for rule in [
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
        json!({"kind": "q_model", "neighbours": 2, "q": 0.3}),
    ] {
        let r = refusal(
            json!({"kind": "wedge", "layers": 10, "surface_slope": 2, "construction": "poured", "centreline": "centre_grain"}),
            rule.clone(),
        );
        assert!(
            r.starts_with("lattice.centreline") && r.contains("two-neighbour"),
            "{rule}: {r}"
        );
    }
    let bad = refusal(
        json!({"kind": "wedge", "layers": 10, "surface_slope": 2, "construction": "poured", "centreline": "middle"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
    );
    assert!(bad.contains("centreline"), "{bad}");
    // the default is not written back (every existing result.json keeps its bytes)
    let (lat, rule) = fpa(30.0);
    let mut l = lat.clone();
    l["kind"] = json!("wedge");
    l["layers"] = json!(10);
    let s = Scenario::from_value(json!({"lattice": l, "rule": rule}), "t").unwrap();
    assert!(s.to_value()["lattice"].get("centreline").is_none());
    let mut l2 = l.clone();
    l2["centreline"] = json!("centre_grain");
    let s2 = Scenario::from_value(json!({"lattice": l2, "rule": rule}), "t").unwrap();
    assert_eq!(s2.to_value()["lattice"]["centreline"], "centre_grain");
    let back = Scenario::from_value(s2.to_value(), "t").unwrap();
    assert_eq!(back, s2);
}
