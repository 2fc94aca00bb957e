//! Bad input through the CLI: one clear message naming the key, the value and what is allowed;
//! a failure exit code; never a panic or a backtrace; nothing half-written.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const BASE: &str = r#"{
  "name": "bad",
  "lattice": {"kind": "slab", "width": 21, "layers": 30, "sides": "walls"},
  "rule": {"kind": "symmetric", "theta_deg": 30},
  "load": {"grain_weight": 1},
  "output": {"profiles": []}
}"#;

fn cli(args: &[&str], file: &Path, out: Option<&Path>) -> Output {
    let mut c = Command::new(bin());
    c.arg(args[0]).arg(file).args(&args[1..]);
    if let Some(o) = out {
        c.arg("--out").arg(o);
    }
    c.env("RUST_BACKTRACE", "1").output().unwrap()
}

fn assert_clean_failure(o: &Output, needles: &[&str], what: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{what}: accepted\n{err}");
    assert_eq!(o.status.code(), Some(1), "{what}: exit code");
    for n in needles {
        assert!(
            err.contains(n),
            "{what}: message `{err}` does not contain `{n}`"
        );
    }
    assert!(
        !err.contains("panicked")
            && !err.contains("stack backtrace")
            && !err.contains("RUST_BACKTRACE"),
        "{what}: {err}"
    );
    assert_eq!(
        err.trim().lines().count(),
        1,
        "{what}: one message, got `{err}`"
    );
}

#[test]
fn every_kind_of_bad_file_and_value_is_named() {
    let dir = tempdir("bad-input");
    let base = write(&dir, "base.json", BASE);
    // whole files
    let files: &[(&str, &str, &[&str])] = &[
        (
            "malformed.json",
            "{\"lattice\": {\"kind\": \"slab\",",
            &["malformed.json", "line"],
        ),
        ("not_object.json", "[1, 2, 3]", &["invalid scenario"]),
        ("empty.json", "", &["empty.json"]),
        (
            "unknown_top.json",
            &BASE.replace("\"name\"", "\"colour\": 3, \"name\""),
            &["colour"],
        ),
        (
            "missing_rule.json",
            r#"{"lattice": {"kind": "slab", "width": 21, "layers": 30}}"#,
            &["rule"],
        ),
        (
            "missing_layers.json",
            &BASE.replace("\"layers\": 30, ", ""),
            &["lattice", "layers"],
        ),
        (
            "wrong_kind.json",
            &BASE.replace("\"slab\"", "\"cube\""),
            &["lattice.kind", "cube", "slab"],
        ),
    ];
    for (name, text, needles) in files {
        let f = write(&dir, name, text);
        assert_clean_failure(&cli(&["validate"], &f, None), needles, name);
    }
    let missing = dir.join("does_not_exist.json");
    assert_clean_failure(
        &cli(&["validate"], &missing, None),
        &["does_not_exist.json"],
        "missing file",
    );

    // values, by override: (override, words the message must contain)
    let cases: &[(&str, &[&str])] = &[
        ("lattice.layers=-3", &["lattice.layers", "-3"]),
        ("lattice.layers=\"many\"", &["lattice.layers", "many"]),
        ("lattice.layers=0", &["lattice.layers", "at least 1"]),
        ("lattice.width=1", &["lattice.width", "at least 2"]),
        ("lattice.width=2.5", &["lattice.width", "2.5"]),
        ("lattice.sides=\"sticky\"", &["lattice.sides", "sticky"]),
        ("lattice.colour=1", &["colour"]),
        ("rule.theta_deg=0", &["rule.theta_deg", "(0, 90)"]),
        ("rule.theta_deg=90", &["rule.theta_deg", "(0, 90)"]),
        ("rule.theta_deg=-5", &["rule.theta_deg", "-5"]),
        ("rule.theta_deg=95", &["rule.theta_deg", "95"]),
        (
            "rule.theta_deg=89.99",
            &["rule.theta_deg", "condition number", "89.942704"],
        ),
        (
            "rule.theta_deg={\"uniform\": [80, 95]}",
            &["rule.theta_deg", "support", "(0, 90)"],
        ),
        (
            "rule.theta_deg={\"uniform\": [40, 30]}",
            &["rule.theta_deg", "lo <= hi"],
        ),
        (
            "rule.theta_deg={\"normal\": {\"mean\": 30}}",
            &["rule.theta_deg", "std"],
        ),
        ("rule.theta_deg=\"steep\"", &["rule.theta_deg", "steep"]),
        (
            "rule={\"kind\": \"trollope\", \"theta_deg\": 30, \"k\": 0}",
            &["rule.k", "(0, 1]"],
        ),
        (
            "rule={\"kind\": \"trollope\", \"theta_deg\": 30, \"k\": 1.5}",
            &["rule.k", "1.5", "(0, 1]"],
        ),
        (
            "rule={\"kind\": \"trollope\", \"theta_deg\": 30, \"k\": {\"uniform\": [0.5, 1.2]}}",
            &["rule.k", "support"],
        ),
        (
            "rule={\"kind\": \"three_neighbour\", \"theta_deg\": 30, \"alpha\": -0.5}",
            &["rule.alpha", "-0.5", "[0, +inf)"],
        ),
        (
            "rule={\"kind\": \"three_neighbour\", \"theta_deg\": 30}",
            &["rule", "alpha"],
        ),
        (
            "rule={\"kind\": \"q_model\", \"neighbours\": 2, \"q\": 1.5}",
            &["rule.q", "1.5", "[0, 1]"],
        ),
        (
            "rule={\"kind\": \"q_model\", \"neighbours\": 2, \"q\": -0.1}",
            &["rule.q", "-0.1"],
        ),
        (
            "rule={\"kind\": \"q_model\", \"neighbours\": 3, \"q\": [0.5, 0.7, -0.2]}",
            &["rule.q", "[0, 1]"],
        ),
        (
            "rule={\"kind\": \"q_model\", \"neighbours\": 3, \"q\": [0.5, 0.4, 0.2]}",
            &["rule.q", "sum"],
        ),
        (
            "rule={\"kind\": \"q_model\", \"neighbours\": 4, \"q\": \"uniform_simplex\"}",
            &["rule.neighbours", "2 or 3"],
        ),
        ("rule.kind=\"magic\"", &["rule.kind", "magic"]),
        ("load.grain_weight=-1", &["load.grain_weight", "-1", "≥ 0"]),
        (
            "load.point_loads=[{\"x\": 1000, \"layer\": 3, \"fz\": 1}]",
            &["point_loads[0]", "1000", "outside"],
        ),
        (
            "load.point_loads=[{\"x\": 0, \"layer\": 30, \"fz\": 1}]",
            &["point_loads[0].layer", "0 ..= 29"],
        ),
        (
            "load.point_loads=[{\"x\": 0, \"layer\": 3, \"fy\": 1}]",
            &["fy"],
        ),
        (
            "output.profiles=[0]",
            &["output.profiles", "1 to lattice.layers"],
        ),
        ("samples=0", &["samples", "at least 1"]),
        ("tension=\"maybe\"", &["tension", "maybe"]),
        ("nothing.here=1", &["nothing", "does not exist"]),
        (
            "lattice.nothing.deep=1",
            &["lattice.nothing", "does not exist"],
        ),
        ("output.profiles.7=1", &["output.profiles", "index 7"]),
        ("rule.theta_deg.x=1", &["rule.theta_deg", "not an object"]),
        ("noequals", &["PATH=VALUE"]),
    ];
    for (set, needles) in cases {
        for cmd in ["validate", "run"] {
            let out = dir.join(format!("out-{}", set.len()));
            let o = cli(
                &[cmd, "--set", set],
                &base,
                (cmd == "run").then_some(out.as_path()),
            );
            assert_clean_failure(&o, needles, &format!("{cmd} --set {set}"));
            assert!(!out.exists(), "{set}: {} was created", out.display());
        }
    }
}

#[test]
fn absurd_runs_are_refused_up_front_unless_forced() {
    let dir = tempdir("absurd");
    let base = write(&dir, "base.json", BASE);
    let out = dir.join("out");
    let set = [
        "--set",
        "lattice.width=1000000",
        "--set",
        "lattice.layers=1000000",
    ];
    let o = cli(&["run", set[0], set[1], set[2], set[3]], &base, Some(&out));
    assert_clean_failure(
        &o,
        &["run refused", "1.000e12 grains", "--force"],
        "1e12 grains",
    );
    assert!(!out.exists());
    // validate reports the estimate and says run would refuse it
    let o = cli(&["validate", set[0], set[1], set[2], set[3]], &base, None);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("1.000e12 grains") && text.contains("--force"),
        "{text}"
    );
    // with --force the check is skipped: a deep narrow slab refused for its time starts running
    let deep = [
        "--set",
        "lattice.width=2",
        "--set",
        "lattice.layers=100000000000",
    ];
    let o = cli(
        &["run", deep[0], deep[1], deep[2], deep[3]],
        &base,
        Some(&out),
    );
    assert_clean_failure(&o, &["run refused", "run time"], "1e11 layers");
    let mut child = Command::new(bin())
        .arg("run")
        .arg(&base)
        .args(deep)
        .args(["--force", "--no-plots", "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "a forced run was not refused"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!out.join("result.json").exists());
}

#[test]
fn failed_runs_write_nothing() {
    let dir = tempdir("failed-run");
    let base = write(&dir, "base.json", BASE);
    let out = dir.join("out");
    // tension = "forbid" stops the run at the pulling grain
    let o = cli(
        &[
            "run",
            "--set",
            "tension=\"forbid\"",
            "--set",
            "load.point_loads=[{\"x\": 0, \"layer\": 4, \"fx\": 20, \"fz\": 1}]",
        ],
        &base,
        Some(&out),
    );
    assert_clean_failure(
        &o,
        &["tension", "layer 4", "x = 0.000000", "down-left"],
        "forbid",
    );
    assert!(!out.exists());
    // an overflow stops the run where it appears
    let o = cli(
        &[
            "run",
            "--set",
            "rule.theta_deg=80",
            "--set",
            "load.point_loads=[{\"x\": 0, \"layer\": 4, \"fz\": 1e308}]",
        ],
        &base,
        Some(&out),
    );
    assert_clean_failure(&o, &["layer 4", "infinite"], "overflow");
    assert!(!out.exists());
}

#[test]
fn an_existing_result_is_kept_intact_without_overwrite() {
    let dir = tempdir("keep");
    let base = write(&dir, "base.json", BASE);
    let out = dir.join("out");
    let first = cli(&["run", "--no-plots"], &base, Some(&out));
    assert!(first.status.success());
    let before: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let b = std::fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    let second = cli(
        &["run", "--no-plots", "--set", "lattice.layers=40"],
        &base,
        Some(&out),
    );
    assert_clean_failure(&second, &["--overwrite", "result.json"], "clobber");
    let after = std::fs::read_dir(&out).unwrap().count();
    assert_eq!(
        after,
        before.len(),
        "no file added (no temporary left behind)"
    );
    for (p, b) in &before {
        assert_eq!(&std::fs::read(p).unwrap(), b, "{} changed", p.display());
    }
}

#[test]
fn an_interrupted_overwrite_leaves_the_old_result_or_the_new_one() {
    // A 40000-wide run's tables (~10 MB of CSV and .npy) take a while to write; kill the run at
    // various moments and check that result.json is always complete JSON describing either the
    // old run or the new one.
    let dir = tempdir("interrupt");
    let base = write(&dir, "base.json", BASE);
    let out = dir.join("out");
    let big = |layers: &str| -> Vec<String> {
        [
            "--set",
            "lattice.width=40000",
            "--set",
            &format!("lattice.layers={layers}"),
            "--set",
            "output.profiles=[1,2,3,4]",
            "--no-plots",
            "--overwrite",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let st = Command::new(bin())
        .arg("run")
        .arg(&base)
        .args(big("5"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let layers_of = |p: &Path| -> u64 {
        let text = std::fs::read_to_string(p.join("result.json")).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&text).expect("result.json is complete JSON");
        v["lattice"]["layers"].as_u64().unwrap()
    };
    assert_eq!(layers_of(&out), 5);
    for (k, delay_ms) in [30u64, 80, 150, 250, 400, 600].iter().enumerate() {
        let layers = if k % 2 == 0 { "6" } else { "5" };
        let mut child = Command::new(bin())
            .arg("run")
            .arg(&base)
            .args(big(layers))
            .arg("--out")
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(*delay_ms));
        let _ = child.kill();
        child.wait().unwrap();
        let l = layers_of(&out);
        assert!(l == 5 || l == 6, "layers {l}");
        for f in ["base.csv", "profile_000001.csv"] {
            let text = std::fs::read_to_string(out.join(f)).unwrap();
            assert!(text.ends_with('\n'), "{f} truncated");
            // 40000 grains on even layers, 39999 on odd ones, plus one header row
            let rows = text.lines().count();
            assert!(rows == 40000 || rows == 40001, "{f}: {rows} rows");
            let cols = text.lines().next().unwrap().split(',').count();
            assert_eq!(text.lines().last().unwrap().split(',').count(), cols, "{f}");
        }
    }
}
