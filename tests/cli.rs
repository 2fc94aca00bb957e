//! End-to-end tests of the `forcelattice` binary.

mod common;
use common::*;
use std::process::Command;

fn scenario_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn read_result(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("result.json")).expect("result.json written");
    serde_json::from_str(&text).expect("result.json is JSON")
}

#[test]
fn run_writes_result_json_with_the_documented_fields() {
    let out = tempdir("run");
    let st = Command::new(bin())
        .args(["run"])
        .arg(scenario_path("poured_wedge.json"))
        .args([
            "--set",
            "lattice.layers=120",
            "--set",
            "output.profiles=[30,60]",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let stdout = String::from_utf8_lossy(&st.stdout);
    assert!(
        stdout.contains("poured_wedge") && stdout.contains("conserve"),
        "{stdout}"
    );
    let r = read_result(&out);
    for key in [
        "forcelattice_version",
        "scenario",
        "lattice",
        "total_load",
        "base",
        "profiles",
        "timing",
    ] {
        assert!(r.get(key).is_some(), "missing {key}");
    }
    for key in ["column_spacing", "layer_spacing", "layers", "grains"] {
        assert!(r["lattice"].get(key).is_some(), "missing lattice.{key}");
    }
    for key in ["seconds", "grain_updates", "updates_per_second", "threads"] {
        assert!(r["timing"].get(key).is_some(), "missing timing.{key}");
    }
    // the override is applied and recorded in the normalised scenario
    assert_eq!(r["scenario"]["lattice"]["layers"], 120);
    assert_eq!(r["lattice"]["layers"], 120);
    assert_eq!(r["base"]["layer"], 120);
    let profiles = r["profiles"].as_array().unwrap();
    assert_eq!(profiles.len(), 2);
    assert_eq!(profiles[0]["layer"], 30);
    let n = r["base"]["x"].as_array().unwrap().len();
    assert_eq!(r["base"]["sigma_zz"].as_array().unwrap().len(), n);
    assert_eq!(r["base"]["sigma_xz"].as_array().unwrap().len(), n);
    // base total equals the total load
    let fz: f64 = r["base"]["force_z"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum();
    let total = r["total_load"]["fz"].as_f64().unwrap();
    assert!((fz - total).abs() < 1e-9 * total);
    // CSVs with a header row
    let csv = std::fs::read_to_string(out.join("base.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some(forcelattice::report::PROFILE_CSV_HEADER)
    );
    assert!(out.join("profile_000030.csv").exists());
}

#[test]
fn walled_slab_reports_its_walls() {
    let out = tempdir("walls");
    let st = Command::new(bin())
        .arg("run")
        .arg(scenario_path("response_trollope.json"))
        .args([
            "--set",
            "lattice.layers=60",
            "--set",
            "output.profiles=[]",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let r = read_result(&out);
    let w = &r["walls"];
    assert!(
        w["left"]["fx"].as_f64().unwrap() < 0.0,
        "Trollope row force pushes the left wall: {w}"
    );
    assert!(w["right"].get("fz").is_some());
}

#[test]
fn set_overrides_change_the_physics() {
    let out_a = tempdir("set-a");
    let out_b = tempdir("set-b");
    for (dir, k) in [(&out_a, "0.3"), (&out_b, "1.0")] {
        let st = Command::new(bin())
            .arg("run")
            .arg(scenario_path("response_trollope.json"))
            .args([
                "--set",
                &format!("rule.k={k}"),
                "--set",
                "lattice.layers=40",
                "--set",
                "output.profiles=[]",
            ])
            .arg("--out")
            .arg(dir)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
    }
    let a = read_result(&out_a);
    let b = read_result(&out_b);
    assert_eq!(a["scenario"]["rule"]["k"], 0.3);
    assert_ne!(a["base"]["sigma_zz"], b["base"]["sigma_zz"]);
}

#[test]
fn validate_accepts_every_bundled_scenario() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let st = Command::new(bin())
                .arg("validate")
                .arg(&path)
                .output()
                .unwrap();
            assert!(
                st.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&st.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 7);
}

#[test]
fn bad_input_gives_one_clear_message_and_a_failure_code() {
    let cases: &[(&[&str], &str)] = &[
        (&["--set", "rule.theta_deg=95"], "rule.theta_deg"),
        (&["--set", "rule.thta_deg=30"], "thta_deg"),
        (&["--set", "lattice.layers=-3"], "layers"),
        (&["--set", "nothing.here=1"], "nothing"),
        (&["--set", "lattice.surface_slope=0.2"], "surface_slope"),
        (&["--set", "noequals"], "PATH=VALUE"),
    ];
    for (args, needle) in cases {
        let st = Command::new(bin())
            .arg("validate")
            .arg(scenario_path("sieved_wedge.json"))
            .args(*args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(!st.status.success(), "{args:?} accepted");
        assert!(
            err.contains(needle),
            "{args:?}: message `{err}` does not name {needle}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
            "{err}"
        );
    }
}

#[test]
fn existing_results_are_not_clobbered_without_overwrite() {
    let out = tempdir("clobber");
    let args = ["--set", "lattice.layers=20", "--set", "output.profiles=[]"];
    let first = Command::new(bin())
        .arg("run")
        .arg(scenario_path("sieved_wedge.json"))
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(first.status.success());
    let second = Command::new(bin())
        .arg("run")
        .arg(scenario_path("sieved_wedge.json"))
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!second.status.success());
    assert!(String::from_utf8_lossy(&second.stderr).contains("--overwrite"));
    let third = Command::new(bin())
        .arg("run")
        .arg(scenario_path("sieved_wedge.json"))
        .args(args)
        .arg("--overwrite")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(third.status.success());
}
