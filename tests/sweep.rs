//! `forcelattice sweep`: a grid of runs, a table with errors, a log-log plot.

mod common;
use common::*;
use std::process::Command;

fn sweep(scenario: &str, args: &[&str], tag: &str) -> serde_json::Value {
    let dir = tempdir(tag);
    let out = Command::new(bin())
        .args(["sweep", scenario, "--out"])
        .arg(&dir)
        .args(args)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "sweep failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["sweep.json", "sweep.csv", "sweep.svg"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert!(csv.starts_with("lattice_layers,") || csv.starts_with("samples,"));
    serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap()
}

#[test]
fn resolution_sweep_errors_against_the_continuum_shrink() {
    // the poured wedge has a continuum prediction: the error is result.comparison's L1 error
    let doc = sweep(
        "scenarios/poured_wedge.json",
        &[
            "--set",
            "output.profiles=[]",
            "--param",
            "lattice.layers=25,50,100,200",
        ],
        "sweep-wedge",
    );
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r["error_kind"] == "continuum_l1"));
    let e: Vec<f64> = rows.iter().map(|r| r["error"].as_f64().unwrap()).collect();
    assert!(
        e[0] > e[1] && e[1] > e[2] && e[2] > e[3] && e[3] > 0.0,
        "errors {e:?}"
    );
}

#[test]
fn resolution_sweep_errors_shrink_toward_the_most_resolved_run() {
    let doc = sweep(
        "scenarios/poured_wedge.json",
        &[
            "--set",
            "output.profiles=[]",
            "--set",
            "rule={\"kind\": \"q_model\", \"neighbours\": 3, \"q\": [0.25, 0.5, 0.25]}",
            "--param",
            "lattice.layers=25,50,100,200",
        ],
        "sweep-q",
    );
    // a q-model wedge has no continuum prediction: errors are against the most resolved run
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    assert_eq!(doc["reference"], 3);
    assert!(rows[3]["error"].is_null());
    let e: Vec<f64> = rows[..3]
        .iter()
        .map(|r| r["error"].as_f64().unwrap())
        .collect();
    assert!(e[0] > e[1] && e[1] > e[2] && e[2] > 0.0, "errors {e:?}");
    assert!(rows.iter().all(|r| r["error_kind"] == "vs_most_resolved"));
}

#[test]
fn sample_sweep_reports_the_error_bar_of_the_mean() {
    let doc = sweep(
        "scenarios/noisy_three_neighbour.json",
        &[
            "--set",
            "lattice.layers=30",
            "--set",
            "output.profiles=[]",
            "--param",
            "samples=16,64",
            "--threads",
            "2",
        ],
        "sweep-noisy",
    );
    let rows = doc["rows"].as_array().unwrap();
    let e: Vec<f64> = rows.iter().map(|r| r["error"].as_f64().unwrap()).collect();
    assert!(rows.iter().all(|r| r["error_kind"] == "mean_stderr"));
    // four times the samples: half the error bar (loosely)
    let ratio = e[0] / e[1];
    assert!(ratio > 1.5 && ratio < 2.7, "stderr ratio {ratio} ({e:?})");
}

#[test]
fn the_continuum_error_is_the_base_sigma_zz_l1_error_of_the_run() {
    let doc = sweep(
        "scenarios/poured_wedge.json",
        &[
            "--set",
            "output.profiles=[]",
            "--param",
            "lattice.layers=40,60",
        ],
        "sweep-l1-field",
    );
    let dir = tempdir("sweep-l1-run");
    let st = Command::new(bin())
        .args(["run", "scenarios/poured_wedge.json", "--no-plots"])
        .args([
            "--set",
            "output.profiles=[]",
            "--set",
            "lattice.layers=40",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(st.status.success());
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    assert_eq!(doc["rows"][0]["error_kind"], "continuum_l1");
    assert_eq!(
        doc["rows"][0]["error"],
        r["comparison"]["base"]["sigma_zz"]["l1_rel"]
    );
}
