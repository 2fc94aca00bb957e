//! Rule presets from the material (`fpa`, `bcc` with `repose_deg`) and
//! `lattice.surface_slope = "repose"`: a preset gives the same bits as the explicit rule it
//! stands for (every number of result.json, every CSV and SVG byte), result.json records both,
//! the bcc preset's sieved wedge is at incipient failure in its outer sectors, and misuse is
//! refused with the key to change.

mod common;
use common::*;
use forcelattice::app::{self, ComputeOptions};
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};
use std::path::Path;

fn valid_of(v: Value) -> Valid {
    Scenario::from_value(v, "test")
        .expect("parses")
        .validate()
        .expect("valid")
}

/// Run `sc` through the app (result document, CSV tables, pictures) into `dir`.
fn run_into(sc: &Valid, dir: &Path) -> Value {
    let c = app::compute(sc, &ComputeOptions::default(), None, &()).expect("runs");
    let out = app::write(sc, dir, c, true, true).expect("writes");
    serde_json::to_value(&out.doc).unwrap()
}

/// Every number of `a` and `b` (same structure), bit for bit; strings equal except at `skip`.
fn same_numbers(a: &Value, b: &Value, path: &str, n: &mut usize) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert_eq!(x.to_bits(), y.to_bits(), "{path}: {x} against {y}");
            *n += 1;
        }
        (Value::Object(x), Value::Object(y)) => {
            let kx: Vec<_> = x.keys().collect();
            let ky: Vec<_> = y.keys().collect();
            assert_eq!(kx, ky, "{path}: keys");
            for (k, v) in x {
                same_numbers(v, &y[k], &format!("{path}.{k}"), n);
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: lengths");
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                same_numbers(u, v, &format!("{path}[{i}]"), n);
            }
        }
        (Value::String(x), Value::String(y)) if path == ".theory.rule" => {
            assert_ne!(x, y, "the theory names the preset's kind");
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

/// Run the preset scenario and its explicit counterpart (the rule from the preset's
/// result.json `resolved.rule`, the surface slope from `resolved.surface_slope`); compare every
/// output. Returns the preset's result document.
fn preset_matches_explicit(preset: Value, tag: &str) -> Value {
    let sc = valid_of(preset.clone());
    let dir_p = tempdir(&format!("preset-{tag}"));
    let doc_p = run_into(&sc, &dir_p);
    let resolved = &doc_p["resolved"];
    let mut explicit = preset.clone();
    explicit["rule"] = resolved["rule"].clone();
    if let Some(chi) = resolved.get("surface_slope") {
        explicit["lattice"]["surface_slope"] = chi.clone();
    }
    let dir_e = tempdir(&format!("explicit-{tag}"));
    let doc_e = run_into(&valid_of(explicit), &dir_e);
    // The recorded scenarios differ (the preset as given), everything else is the same.
    assert_eq!(doc_p["scenario"]["rule"], preset["rule"]);
    assert!(doc_e.get("resolved").is_none());
    let strip = |d: &Value| {
        let mut d = d.clone();
        for k in ["scenario", "resolved", "timing"] {
            d.as_object_mut().unwrap().remove(k);
        }
        d
    };
    let mut n = 0;
    same_numbers(&strip(&doc_p), &strip(&doc_e), "", &mut n);
    assert!(n > 1000, "{tag}: only {n} numbers compared");
    // Every other file (CSV tables, pictures) byte for byte.
    let mut files = 0;
    for entry in std::fs::read_dir(&dir_p).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_owned();
        if name == "result.json" {
            continue;
        }
        let other = dir_e.join(&name);
        assert_eq!(
            std::fs::read(&p).unwrap(),
            std::fs::read(&other).unwrap(),
            "{tag}: {name:?} differs"
        );
        files += 1;
    }
    assert!(files >= 3, "{tag}: {files} files compared");
    doc_p
}

#[test]
fn fpa_preset_is_bit_identical_to_its_asymmetric_rule() {
    for phi in [30.0f64, 33.0] {
        let doc = preset_matches_explicit(
            json!({
                "name": "fpa",
                "lattice": {"kind": "wedge", "layers": 120, "surface_slope": "repose", "construction": "poured"},
                "rule": {"kind": "fpa", "repose_deg": phi},
                "output": {"profiles": [40, 80], "field": {"bin_layers": 10, "bin_columns": 8}}
            }),
            &format!("fpa{phi}"),
        );
        let r = &doc["resolved"];
        assert_eq!(r["rule"]["kind"], "asymmetric");
        assert_eq!(r["rule"]["theta_left_deg"], json!(45.0 + phi / 2.0));
        assert_eq!(r["rule"]["theta_right_deg"], json!(45.0 - phi / 2.0));
        assert_eq!(r["repose_deg"], json!(phi));
        let chi = r["surface_slope"].as_f64().unwrap();
        assert!(
            (chi * phi.to_radians().tan() - 1.0).abs() < 1e-15,
            "χ = cot φ"
        );
        // The scenario is recorded as given: the preset and the word "repose".
        assert_eq!(doc["scenario"]["lattice"]["surface_slope"], "repose");
    }
}

#[test]
fn bcc_preset_is_bit_identical_to_its_symmetric_rule() {
    for (phi, construction) in [(30.0, "sieved"), (35.0, "poured")] {
        let doc = preset_matches_explicit(
            json!({
                "name": "bcc",
                "lattice": {"kind": "wedge", "layers": 100, "surface_slope": "repose", "construction": construction},
                "rule": {"kind": "bcc", "repose_deg": phi},
                "output": {"profiles": [50], "field": {"bin_layers": 10, "bin_columns": 8}}
            }),
            &format!("bcc{phi}"),
        );
        let p: f64 = f64::to_radians(phi);
        let c0 = p.cos() / (1.0 + p.sin() * p.sin()).sqrt();
        let theta = doc["resolved"]["rule"]["theta_deg"].as_f64().unwrap();
        assert!(
            (theta.to_radians().tan() - c0).abs() < 1e-14,
            "tan θ = {c0}"
        );
    }
}

#[test]
fn presets_on_slabs_and_point_loads_are_bit_identical_too() {
    preset_matches_explicit(
        json!({
            "name": "fpa-slab",
            "lattice": {"kind": "slab", "width": 60, "layers": 50, "sides": "walls"},
            "rule": {"kind": "fpa", "repose_deg": 35.0},
            "load": {"grain_weight": 0, "point_loads": [{"x": 3.0, "layer": 2, "fx": 0.3, "fz": 1}]},
            "output": {"profiles": [10, 30]}
        }),
        "fpa-slab",
    );
}

/// The bcc preset's sieved wedge at χ = cot φ, coarse-grained on the lattice: in the outer
/// sectors the mobilised friction angle of every full bin is φ (the continuum's outer state
/// is exactly at failure), nowhere above it; a symmetric rule 2° off the preset mobilises
/// more than φ there.
#[test]
fn bcc_preset_wedge_is_at_incipient_failure_in_its_outer_sectors() {
    let phi = 30.0f64;
    let mobilised = |v: &Value| -> Vec<(f64, f64, f64)> {
        let f = &v["field"];
        let col = |k: &str| -> Vec<f64> {
            f[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let (x, z, zz, xx, xz, fill) = (
            col("x"),
            col("z"),
            col("sigma_zz"),
            col("sigma_xx"),
            col("sigma_xz"),
            col("fill"),
        );
        (0..x.len())
            .filter(|&i| fill[i] > 0.999)
            .map(|i| {
                let r = (0.25 * (xx[i] - zz[i]).powi(2) + xz[i] * xz[i]).sqrt();
                (
                    x[i],
                    z[i],
                    (r / (0.5 * (xx[i] + zz[i]))).asin().to_degrees(),
                )
            })
            .collect()
    };
    let run_with = |rule: Value| {
        let sc = valid_of(json!({
            "name": "bcc-failure",
            "lattice": {"kind": "wedge", "layers": 400, "surface_slope": 1.0 / phi.to_radians().tan(), "construction": "sieved"},
            "rule": rule,
            "output": {"field": {"bin_layers": 20, "bin_columns": 10}}
        }));
        let c = app::compute(&sc, &ComputeOptions::default(), None, &()).unwrap();
        serde_json::to_value(&c.doc).unwrap()
    };
    let doc = run_with(json!({"kind": "bcc", "repose_deg": phi}));
    let theta = doc["resolved"]["rule"]["theta_deg"].as_f64().unwrap();
    let chi = 1.0 / phi.to_radians().tan();
    // Outer sector of a symmetric rule with c0 = tan θ: full bins with c0 + 0.05 χ ≤ |x|/z ≤ 0.85 χ.
    let outer = |bins: &[(f64, f64, f64)], c0: f64, z0: f64, z1: f64| -> Vec<f64> {
        bins.iter()
            .filter(|(x, z, _)| {
                let u = x.abs() / z;
                u >= c0 + 0.05 * chi && u <= 0.85 * chi && *z >= z0 && *z < z1
            })
            .map(|b| b.2)
            .collect()
    };
    let bins = mobilised(&doc);
    let c0 = theta.to_radians().tan();
    let dev = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max((x - phi).abs()));
    let (mid, deep) = (
        outer(&bins, c0, 100.0, 200.0),
        outer(&bins, c0, 300.0, 400.0),
    );
    assert!(
        mid.len() > 20 && deep.len() > 40,
        "{} {} bins",
        mid.len(),
        deep.len()
    );
    // At φ to 0.5° at 100–200 layers, 0.25° at 300–400 (measured 0.42°, 0.18°: the lattice's
    // finite-size correction falls as 1/depth).
    assert!(
        dev(&mid) < 0.5 && dev(&deep) < 0.25 && dev(&deep) < 0.6 * dev(&mid),
        "{} {}",
        dev(&mid),
        dev(&deep)
    );
    let max = bins.iter().fold(0.0f64, |m, b| m.max(b.2));
    assert!(max <= phi + 1e-6, "max mobilised {max}° > φ");
    // Another symmetric rule on the same pile mobilises more than φ in its outer sector
    // (φ is the minimum over c0; 0.4° above it at θ ± 2° in the continuum, at least 0.18° on this lattice).
    for off in [-2.0, 2.0] {
        let other = run_with(json!({"kind": "symmetric", "theta_deg": theta + off}));
        let c = (theta + off).to_radians().tan();
        let o = outer(&mobilised(&other), c, 300.0, 400.0);
        let min = o.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        assert!(min > phi + 0.1, "θ {off:+}°: outer sector at {min}°");
    }
}

#[test]
fn repose_follows_the_preset_and_survives_a_round_trip() {
    let v = json!({
        "lattice": {"kind": "wedge", "layers": 30, "surface_slope": "repose", "construction": "poured"},
        "rule": {"kind": "fpa", "repose_deg": 30}
    });
    let sc = valid_of(v);
    let back = sc.to_value();
    assert_eq!(back["lattice"]["surface_slope"], "repose");
    assert_eq!(back["rule"], json!({"kind": "fpa", "repose_deg": 30.0}));
    let again = valid_of(back);
    assert_eq!(again.as_scenario(), sc.as_scenario());
    // An edited repose angle moves the surface with it.
    let steeper = sc
        .edited(|s| {
            if let forcelattice::scenario::RuleSpec::Fpa(p) = &mut s.rule {
                p.repose_deg = forcelattice::noise::Param::Fixed(40.0);
            }
        })
        .unwrap();
    let forcelattice::scenario::LatticeSpec::Wedge { surface_slope, .. } = steeper.lattice else {
        panic!("a wedge")
    };
    assert_eq!(surface_slope, 1.0 / 40f64.to_radians().tan());
}

#[test]
fn preset_misuse_is_refused_with_the_key_to_change() {
    let key = |v: Value| -> String {
        match Scenario::from_value(v, "test").and_then(|s| s.validate()) {
            Ok(_) => panic!("accepted"),
            Err(forcelattice::scenario::ScenarioError::Invalid { key, .. }) => key,
            Err(e) => format!("parse: {e}"),
        }
    };
    let wedge = |slope: Value, c: &str| json!({"kind": "wedge", "layers": 20, "surface_slope": slope, "construction": c});
    // FPA is a poured pile.
    assert_eq!(
        key(
            json!({"lattice": wedge(json!("repose"), "sieved"), "rule": {"kind": "fpa", "repose_deg": 30}})
        ),
        "lattice.construction"
    );
    // "repose" needs a repose angle.
    assert_eq!(
        key(
            json!({"lattice": wedge(json!("repose"), "poured"), "rule": {"kind": "asymmetric", "theta_left_deg": 60, "theta_right_deg": 30}})
        ),
        "lattice.surface_slope"
    );
    // A preset takes one number.
    for phi in [json!({"uniform": [25, 35]}), json!(0), json!(90), json!(-5)] {
        assert_eq!(
            key(
                json!({"lattice": wedge(json!(2.0), "poured"), "rule": {"kind": "fpa", "repose_deg": phi}})
            ),
            "rule.repose_deg"
        );
        assert_eq!(
            key(
                json!({"lattice": wedge(json!(2.0), "sieved"), "rule": {"kind": "bcc", "repose_deg": phi}})
            ),
            "rule.repose_deg"
        );
    }
    // Any other word is a parse error that names both forms.
    let e = key(
        json!({"lattice": wedge(json!("steep"), "poured"), "rule": {"kind": "fpa", "repose_deg": 30}}),
    );
    assert!(
        e.contains("surface_slope") && e.contains("\"repose\""),
        "{e}"
    );
}
