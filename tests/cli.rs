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

/// Run the bundled noisy scenario, small, as an ensemble into `out` (its partial.json is kept).
fn small_ensemble(out: &std::path::Path) {
    let st = Command::new(bin())
        .arg("run")
        .arg(scenario_path("noisy_three_neighbour.json"))
        .args(["--set", "lattice.layers=20", "--set", "output.profiles=[]"])
        .args(["--set", "samples=8", "--no-plots", "--out"])
        .arg(out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
}

#[test]
fn edited_partial_results_give_a_clean_error_not_a_panic() {
    let dir = tempdir("edited-partial");
    let shard = dir.join("s");
    small_ensemble(&shard);
    let original = std::fs::read_to_string(shard.join("partial.json")).unwrap();
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
        f(&mut v);
        std::fs::write(shard.join("partial.json"), v.to_string()).unwrap();
    };
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        // an invalid rule parameter: the scenario is validated like any scenario file
        (
            Box::new(|v| v["scenario"]["rule"]["alpha"] = serde_json::json!({"uniform": [-5, 9]})),
            "rule.alpha",
        ),
        // sums that do not fit the scenario's sites
        (
            Box::new(|v| {
                let fz = v["sums"]["profiles"][0]["fz"].as_array_mut().unwrap();
                fz.truncate(3);
            }),
            "does not fit",
        ),
        // a count that does not match the realisation range
        (Box::new(|v| v["sums"]["count"] = 5.into()), "does not fit"),
        // a range beyond the scenario's realisations
        (
            Box::new(|v| v["scenario"]["samples"] = 4.into()),
            "does not fit",
        ),
        // an invalid lattice
        (
            Box::new(|v| v["scenario"]["lattice"]["layers"] = 0.into()),
            "lattice.layers",
        ),
        // a deterministic rule: partial results belong to noisy rules
        (
            Box::new(|v| v["scenario"]["rule"]["alpha"] = 0.5.into()),
            "deterministic",
        ),
    ];
    for (k, (f, needle)) in cases.iter().enumerate() {
        edit(f.as_ref());
        let st = Command::new(bin())
            .arg("merge")
            .arg(&shard)
            .arg("--out")
            .arg(dir.join(format!("m{k}")))
            .arg("--no-plots")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(!st.status.success(), "case {k} accepted");
        assert!(
            err.contains(needle),
            "case {k}: `{err}` does not name {needle}"
        );
        assert!(!err.contains("panicked"), "case {k}: {err}");
        // the same file as the checkpoint of an interrupted run: `run --resume` refuses it too
        let resume = dir.join(format!("r{k}"));
        std::fs::create_dir_all(&resume).unwrap();
        std::fs::copy(shard.join("partial.json"), resume.join("checkpoint.json")).unwrap();
        let st = Command::new(bin())
            .args(["run", "--no-plots", "--resume"])
            .arg(&resume)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(!st.status.success(), "resume case {k} accepted");
        assert!(
            err.contains(needle),
            "resume case {k}: `{err}` does not name {needle}"
        );
        assert!(!err.contains("panicked"), "resume case {k}: {err}");
        assert!(!resume.join("result.json").exists(), "resume case {k}");
    }
}

#[test]
fn the_library_run_writes_what_the_command_line_writes() {
    use forcelattice::app;
    let dir = tempdir("app-run");
    let opts = app::RunOptions {
        scenario: scenario_path("sieved_wedge.json"),
        overrides: vec!["lattice.layers=20".into(), "output.profiles=[10]".into()],
        out: Some(dir.join("lib")),
        overwrite: false,
        plots: false,
        threads: 1,
        shard: None,
        checkpoint_every: std::time::Duration::from_secs(30),
        force: false,
    };
    let out = app::run(&opts, &()).unwrap();
    assert!(out.message.ends_with(&format!(
        "wrote {}\n",
        dir.join("lib").join("result.json").display()
    )));
    for f in ["result.json", "base.csv", "profile_000010.csv"] {
        assert!(
            out.files.contains(&dir.join("lib").join(f)),
            "{f} not listed"
        );
    }
    let st = Command::new(bin())
        .arg("run")
        .arg(scenario_path("sieved_wedge.json"))
        .args([
            "--set",
            "lattice.layers=20",
            "--set",
            "output.profiles=[10]",
        ])
        .args(["--no-plots", "--out"])
        .arg(dir.join("cli"))
        .output()
        .unwrap();
    assert!(st.status.success());
    let mut a = read_result(&dir.join("lib"));
    let mut b = read_result(&dir.join("cli"));
    a.as_object_mut().unwrap().remove("timing");
    b.as_object_mut().unwrap().remove("timing");
    assert_eq!(a, b);
    // a second run into the same directory is refused, as on the command line
    assert!(matches!(
        app::run(&opts, &()),
        Err(app::AppError::Write(forcelattice::io::WriteError::Exists(
            _
        )))
    ));
}

#[test]
fn a_checkpoint_interval_that_is_not_a_duration_is_refused_not_a_panic() {
    // a usage error, reported by clap (exit status 2) before anything runs
    for every in ["inf", "NaN", "1e300", "-1", "-inf", "1e10", "abc", ""] {
        let out = tempdir("checkpoint_every");
        let st = Command::new(bin())
            .arg("run")
            .arg(scenario_path("noisy_angle.json"))
            .arg("--no-plots")
            .arg(format!("--checkpoint-every={every}"))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert_eq!(st.status.code(), Some(2), "{every}: {err}");
        assert!(err.contains("--checkpoint-every"), "{every}: {err}");
        assert!(!err.contains("panicked"), "{every}: {err}");
        assert!(
            !out.join("result.json").exists(),
            "{every}: nothing is written"
        );
    }
}
