//! Theory wired into every run: the closed forms through `theory::predict`, ray measurement
//! from profiles, the `theory`/`comparison` blocks of every run's result.json, and oversized
//! fields refused before running. (Split from tests/continuum_limit.rs.)

mod common;
use common::osl::*;
use common::*;
use forcelattice::comparison::{self};
use forcelattice::continuum::{self};
use forcelattice::engine::propagate;
use forcelattice::rules::{self as rule_kit, TrollopeModel};
use forcelattice::theory::{self};
use serde_json::{json, Value};

#[test]
fn wired_theory_reproduces_the_closed_forms() {
    let sqrt3 = 3f64.sqrt();
    let cases: Vec<(Value, Value)> = vec![
        (
            wedge(40, sqrt3, "sieved"),
            json!({"kind": "symmetric", "theta_deg": 30}),
        ),
        (
            wedge(40, 1.2, "poured"),
            json!({"kind": "symmetric", "theta_deg": 40}),
        ),
        (
            wedge(40, 1.5, "sieved"),
            json!({"kind": "three_neighbour", "theta_deg": 40, "alpha": 0.6}),
        ),
        (
            wedge(40, sqrt3, "poured"),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        ),
        (
            wedge(40, 1.5, "poured"),
            json!({"kind": "asymmetric", "theta_left_deg": 20, "theta_right_deg": 35}),
        ),
        (wedge(40, fpa_chi(), "poured"), fpa_rule()),
        (
            wedge(40, 2.0, "poured"),
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.3}),
        ),
        (
            wedge(40, 0.9, "poured"),
            json!({"kind": "trollope", "theta_deg": 35, "k": 0.8}),
        ),
        (
            wedge(40, 1.1, "poured"),
            json!({"kind": "trollope", "theta_deg": 30, "k": 1.0}),
        ),
    ];
    for (lattice, rule) in cases {
        let sc = scenario_with(
            lattice.clone(),
            rule.clone(),
            json!({"grain_weight": 1.7}),
            json!({}),
        );
        let chi = lattice["surface_slope"].as_f64().unwrap();
        let rho_g = theory::rho_g(&sc);
        for h in [1.0, 7.5, 40.0, 1234.0] {
            let xs: Vec<f64> = (0..=601)
                .map(|k| chi * h * (-1.1 + 2.2 * k as f64 / 601.0))
                .collect();
            let p = theory::stress_profile(&sc, h, &xs).unwrap();
            assert_eq!(p.method, "characteristics");
            // independent closed forms, called directly
            let closed: Vec<f64> = match &sc.rule {
                forcelattice::scenario::RuleSpec::Trollope(r) => {
                    use forcelattice::noise::Param;
                    let (Param::Fixed(t), Param::Fixed(k)) = (&r.theta_deg, &r.k) else {
                        panic!("a fixed Trollope rule")
                    };
                    let (theta, k) = (t.to_radians(), *k);
                    xs.iter()
                        .map(|&x| {
                            rule_kit::trollope_wedge_szz(
                                &TrollopeModel { theta, k },
                                chi,
                                rho_g,
                                x,
                                h,
                            )
                            .unwrap()
                        })
                        .collect()
                }
                r => {
                    let m = r.osl_model().unwrap().unwrap();
                    xs.iter()
                        .map(|&x| {
                            if m.mu == 0.0 {
                                continuum::symmetric_wedge_szz(m.eta.sqrt(), chi, rho_g, x, h)
                                    .unwrap()
                            } else {
                                continuum::poured_osl_wedge_szz(&m, chi, rho_g, x, h).unwrap()
                            }
                        })
                        .collect()
                }
            };
            let scale = rho_g * chi * h; // σ ~ ρg χ h
            let worst = p
                .sigma_zz
                .iter()
                .zip(&closed)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f64, f64::max);
            assert!(worst <= 1e-9 * scale.max(1.0), "{rule} h = {h}: {worst:e}");
            assert!(p.closed_form_max_abs_diff.unwrap() <= 1e-9 * scale.max(1.0));
            // total vertical force = weight of the continuum pile, ρg χ h²
            let dx = xs[1] - xs[0];
            let total: f64 = p
                .sigma_zz
                .windows(2)
                .map(|w| 0.5 * (w[0] + w[1]) * dx)
                .sum();
            assert!(
                (total - rho_g * chi * h * h).abs() < 2e-4 * rho_g * chi * h * h,
                "{rule}: {total}"
            );
        }
        // the picture overlay uses the same path (ρg = 1)
        let xs = [-3.0, 0.0, 0.5, 11.0];
        let pic = forcelattice::pictures::continuum_wedge_base(&sc, &xs).unwrap();
        let p = theory::stress_profile(&sc, 40.0, &xs).unwrap();
        for (a, b) in pic.iter().zip(&p.sigma_zz) {
            assert!((a * rho_g - b).abs() < 1e-12 * b.abs().max(1.0));
        }
    }
    // the sieved asymmetric wedge has no closed form; its characteristics solution conserves load
    let sc = scenario_with(
        wedge(40, 1.5, "sieved"),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        json!({}),
        json!({}),
    );
    let p = theory::stress_profile(&sc, 10.0, &[0.0]).unwrap();
    assert!(p.closed_form.is_none());
}

#[test]
fn ray_measurement_reads_profiles_not_formulas() {
    // synthetic profile: two Gaussian rays plus an alternating k = π residue between them
    let xs: Vec<f64> = (-300..=300).map(|i| i as f64 * 0.5).collect();
    let g = |x: f64, m: f64, s: f64, w: f64| w * (-(x - m).powi(2) / (2.0 * s * s)).exp();
    let fz: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            g(x, -60.0, 4.0, 0.3)
                + g(x, 35.0, 2.5, 1.0)
                + if x.abs() < 20.0 {
                    1e-6 * if i % 2 == 0 { 1.0 } else { -1.0 }
                } else {
                    0.0
                }
        })
        .collect();
    let fx = vec![0.0; xs.len()];
    let rays = comparison::measure_rays(&xs, &fz, &fx);
    assert_eq!(rays.len(), 2, "{rays:?}");
    assert!(
        (rays[0].x + 60.0).abs() < 1e-6 && (rays[0].width - 4.0).abs() < 1e-3,
        "{rays:?}"
    );
    assert!(
        (rays[1].x - 35.0).abs() < 1e-6 && (rays[1].width - 2.5).abs() < 1e-3,
        "{rays:?}"
    );
    // a run compared with the wrong theory fails: the rays are not where the theory says
    let lattice = json!({"kind": "slab", "width": 801, "layers": 100});
    let load = json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]});
    let r = run_full(
        lattice.clone(),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        load.clone(),
        json!({}),
    );
    assert!(r.cmp.rays.as_ref().unwrap().max_abs_dx < 1e-9);
    let wrong = scenario_with(
        lattice,
        json!({"kind": "asymmetric", "theta_left_deg": 20, "theta_right_deg": 40}),
        load,
        json!({}),
    );
    let th = theory::predict(&wrong, &r.out.base.x).unwrap();
    let cmp = comparison::compare(&r.sc, &r.out, &th);
    let dx = cmp.rays.unwrap().max_abs_dx;
    assert!(dx > 10.0, "a wrong prediction must show: {dx}");
}

#[test]
fn every_run_reports_theory_and_comparison() {
    let out = tempdir("continuum-run");
    let scen = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let st = std::process::Command::new(bin())
        .arg("run")
        .arg(scen.join("poured_wedge.json"))
        .args([
            "--set",
            "lattice.layers=120",
            "--set",
            "output.profiles=[60]",
            "--set",
        ])
        .arg(r#"output.field={"bin_layers":10,"bin_columns":6}"#)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    for key in [
        "eta",
        "mu",
        "slopes_x_positive",
        "slopes_x_negative",
        "closure",
    ] {
        assert!(r["theory"]["osl"].get(key).is_some(), "theory.osl.{key}");
    }
    let n = r["base"]["x"].as_array().unwrap().len();
    assert_eq!(r["theory"]["base_profile"]["x"], r["base"]["x"]);
    assert_eq!(
        r["theory"]["base_profile"]["sigma_zz"]
            .as_array()
            .unwrap()
            .len(),
        n
    );
    for key in ["max_rel", "rms_rel", "l1_rel", "max_at_x", "scale"] {
        assert!(
            r["comparison"]["base"]["sigma_zz"].get(key).is_some(),
            "{key}"
        );
    }
    assert_eq!(r["comparison"]["profiles"][0]["layer"], 60);
    assert_eq!(r["comparison"]["osl_fit"]["source"], "output.field");
    for key in [
        "bin_layers",
        "bin_columns",
        "bin_width",
        "x",
        "z",
        "sigma_zz",
        "sigma_xx",
        "sigma_xz",
        "fill",
    ] {
        assert!(r["field"].get(key).is_some(), "field.{key}");
    }
    let csv = std::fs::read_to_string(out.join("field.csv")).unwrap();
    // the original columns in their order, then the mobilised friction angle (issue 14)
    assert!(csv
        .lines()
        .any(|l| l == "x,z,sigma_zz,sigma_xx,sigma_xz,fill,mobilised_deg"));
    // without output.field: no field section, but the fit from the internal sample
    let out2 = tempdir("continuum-run2");
    let st = std::process::Command::new(bin())
        .arg("run")
        .arg(scen.join("response_three_neighbour.json"))
        .args([
            "--set",
            "lattice.layers=80",
            "--set",
            "output.profiles=[40]",
            "--no-plots",
            "--out",
        ])
        .arg(&out2)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("result.json")).unwrap()).unwrap();
    assert!(r.get("field").is_none());
    assert_eq!(r["comparison"]["osl_fit"]["source"], "sampled");
    assert_eq!(
        r["comparison"]["rays"]["depths"].as_array().unwrap().len(),
        2
    );
    assert!(r["theory"]["three_neighbour"]["c0"].as_f64().unwrap() > 0.0);
    // the theory command prints the predictions without running (of the 45°/15° poured wedge,
    // the bundled poured_wedge.json before it became the FPA pile at repose)
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/poured_wedge_45_15.json");
    let st = std::process::Command::new(bin())
        .arg("theory")
        .arg("--json")
        .arg(&fixture)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let t: Value = serde_json::from_slice(&st.stdout).expect("theory prints JSON");
    let eta = t["osl"]["eta"].as_f64().unwrap();
    assert!((eta - (45.0 * DEG).tan() * (15.0 * DEG).tan()).abs() < 1e-12);
    assert!(
        t["base_profile"]["closed_form_max_abs_diff"]
            .as_f64()
            .unwrap()
            < 1e-9
    );
    // bad field specs are rejected by name
    for (set, needle) in [
        (
            r#"output.field={"bin_layers":0,"bin_columns":3}"#,
            "bin_layers",
        ),
        (
            r#"output.field={"bin_layers":2,"bin_columns":3,"sigma_columns":1}"#,
            "sigma_columns",
        ),
        (
            r#"output.field={"bin_layers":2,"bin_colums":3}"#,
            "bin_colums",
        ),
    ] {
        let st = std::process::Command::new(bin())
            .arg("validate")
            .arg(scen.join("poured_wedge.json"))
            .args(["--set", set])
            .output()
            .unwrap();
        assert!(!st.status.success(), "{set} accepted");
        assert!(
            String::from_utf8_lossy(&st.stderr).contains(needle),
            "{set}"
        );
    }
}

#[test]
fn oversized_fields_are_refused_before_running() {
    let sc = scenario_with(
        wedge(20000, 3f64.sqrt(), "poured"),
        json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        json!({}),
        json!({"field": {"bin_layers": 1, "bin_columns": 1}}),
    );
    let t0 = std::time::Instant::now();
    let e = propagate(&sc).unwrap_err();
    assert!(e.to_string().contains("bin_layers"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 1.0);
}
