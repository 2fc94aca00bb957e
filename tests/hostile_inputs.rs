//! Hostile inputs (issue 13): every one ends in a result or one clean error, never a panic, an
//! abort, a hang or memory past the estimate. Four classes:
//!
//! - **size and memory**: the one estimate is an upper bound of the measured peak RSS over a
//!   spread of scenarios and output options; sweep, theory, validate and run refuse absurd sizes
//!   up front; a forced absurd run fails cleanly;
//! - **validate == run**: validate's verdict and message are run's, for every bundled scenario
//!   and a list of bad and edge scenarios;
//! - **input caps**: scenario files are read with a size cap (`/dev/zero`, a sparse 10 GB file,
//!   an endless FIFO);
//! - **JSON strictness**: duplicate keys at any depth (also inside `--set` values) and
//!   non-object scenarios are refused, naming the key; and a corpus of hostile inputs replayed
//!   through the fuzz target's pipeline ([`forcelattice::app::probe::probe`]).

mod common;
use common::*;
use forcelattice::app::probe::{probe, Probe};
use forcelattice::app::{self, ScenarioSource};
use forcelattice::limits::{estimate, read_capped, MAX_SCENARIO_BYTES};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

const BASE: &str = r#"{
  "name": "hostile",
  "lattice": {"kind": "slab", "width": 21, "layers": 30, "sides": "walls"},
  "rule": {"kind": "symmetric", "theta_deg": 30},
  "output": {"profiles": []}
}"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn cli(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap()
}

/// One clean failure: exit code 1, one line, no panic; the message contains every needle.
fn clean_failure(o: &Output, needles: &[&str], what: &str) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{what}: exit status\n{err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{what}: {err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{what}: one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{what}: `{err}` lacks `{n}`");
    }
    err
}

// ---------------------------------------------------------------------------------------------
// size and memory

/// The child side of [`estimate_bounds_the_measured_peak_memory`]: run the scenario named by
/// `HOSTILE_MEM_CHILD` (pictures included) and print the peak RSS.
#[test]
fn memory_child() {
    let Ok(file) = std::env::var("HOSTILE_MEM_CHILD") else {
        return;
    };
    let out = PathBuf::from(std::env::var("HOSTILE_MEM_OUT").unwrap());
    let opts = app::RunOptions {
        scenario: PathBuf::from(file),
        overrides: Vec::new(),
        out: Some(out),
        overwrite: true,
        plots: true,
        threads: 0,
        shard: None,
        checkpoint_every: Duration::from_secs(3600),
        force: false,
    };
    app::run(&opts, &()).unwrap();
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let hwm = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .unwrap()
        .to_string();
    println!("PEAK {hwm}");
}

#[test]
fn estimate_bounds_the_measured_peak_memory() {
    if !Path::new("/proc/self/status").exists() {
        eprintln!("no /proc: peak RSS cannot be measured here");
        return;
    }
    let dir = tempdir("hostile-memory");
    let lattice = |w: usize, l: usize| {
        format!(r#"{{"kind": "slab", "width": {w}, "layers": {l}, "sides": "walls"}}"#)
    };
    let sym = r#"{"kind": "symmetric", "theta_deg": 30}"#;
    let cases: Vec<(&str, String)> = vec![
        ("tiny slab", format!(r#"{{"lattice": {}, "rule": {sym}}}"#, lattice(10, 10))),
        ("square slab", format!(r#"{{"lattice": {}, "rule": {sym}}}"#, lattice(2000, 2000))),
        ("wide slab", format!(r#"{{"lattice": {}, "rule": {sym}}}"#, lattice(1_000_000, 4))),
        (
            "wide slab, profiles",
            format!(r#"{{"lattice": {}, "rule": {sym}, "output": {{"profiles": [1, 2, 3]}}}}"#, lattice(300_000, 4)),
        ),
        (
            "wedge, profiles",
            format!(r#"{{"lattice": {{"kind": "wedge", "layers": 3000, "surface_slope": 1.5}}, "rule": {sym}, "output": {{"profiles": [1000, 2000]}}}}"#),
        ),
        (
            "box field, fine bins",
            format!(r#"{{"lattice": {}, "rule": {sym}, "output": {{"field": {{"bin_layers": 1, "bin_columns": 1}}}}}}"#, lattice(1000, 1000)),
        ),
        (
            "gaussian field, wide kernel",
            format!(r#"{{"lattice": {}, "rule": {sym}, "output": {{"field": {{"bin_layers": 20, "bin_columns": 2, "kernel": "gaussian", "sigma_columns": 100}}}}}}"#, lattice(400, 400)),
        ),
        (
            "gaussian field, huge bins",
            format!(r#"{{"lattice": {}, "rule": {sym}, "output": {{"field": {{"bin_layers": 1, "bin_columns": 100000, "kernel": "gaussian"}}}}}}"#, lattice(200, 20)),
        ),
        (
            "trollope row forces",
            format!(r#"{{"lattice": {}, "rule": {{"kind": "trollope", "theta_deg": 30, "k": 0.3}}, "output": {{"row_forces": [1, 2, 3, 100]}}}}"#, lattice(200_000, 200)),
        ),
        (
            "point response, heat map",
            format!(r#"{{"lattice": {}, "rule": {sym}, "load": {{"grain_weight": 0, "point_loads": [{{"x": 0, "layer": 0, "fz": 1}}]}}}}"#, lattice(20_000, 400)),
        ),
        (
            "noisy ensemble, wide, profiles",
            format!(r#"{{"lattice": {}, "rule": {{"kind": "symmetric", "theta_deg": {{"uniform": [20, 40]}}}}, "samples": 4, "output": {{"profiles": [1, 2, 3]}}}}"#, lattice(100_000, 4)),
        ),
        (
            "gaussian field, periodic slab",
            r#"{"lattice": {"kind": "slab", "width": 300, "layers": 300}, "rule": {"kind": "symmetric", "theta_deg": 30}, "output": {"field": {"bin_layers": 3, "bin_columns": 1, "kernel": "gaussian", "sigma_columns": 40}}}"#.to_string(),
        ),
        (
            "noisy ensemble, histogram",
            format!(r#"{{"lattice": {}, "rule": {{"kind": "symmetric", "theta_deg": {{"uniform": [20, 40]}}}}, "samples": 8, "output": {{"profiles": [100], "force_histogram": {{"layer": 200, "bins": 100000, "max": 4}}}}}}"#, lattice(20_000, 200)),
        ),
    ];
    let mut report = Vec::new();
    for (k, (what, text)) in cases.iter().enumerate() {
        let file = write(&dir, &format!("m{k}.json"), text);
        let sc = app::load_scenario(ScenarioSource::file(&file, &[]))
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let e = estimate(&sc);
        let o = Command::new(std::env::current_exe().unwrap())
            .args(["memory_child", "--exact", "--nocapture", "--test-threads=1"])
            .env("HOSTILE_MEM_CHILD", &file)
            .env("HOSTILE_MEM_OUT", dir.join(format!("out{k}")))
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{what}: {text}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let kb: f64 = text
            .lines()
            .find_map(|l| l.split_once("PEAK VmHWM:").map(|(_, kb)| kb))
            .and_then(|l| l.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or_else(|| panic!("{what}: no peak in {text}"));
        let peak = kb * 1024.0;
        report.push(format!(
            "{what}: peak {:.1} MiB, estimate {:.1} MiB",
            peak / 1048576.0,
            e.memory_bytes / 1048576.0
        ));
        assert!(
            peak <= e.memory_bytes,
            "{what}: peak RSS {peak:.3e} B above the estimate {:.3e} B",
            e.memory_bytes
        );
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn absurd_sizes_are_refused_up_front_by_every_command() {
    let dir = tempdir("hostile-size");
    let base = write(&dir, "base.json", BASE);
    let b = base.to_str().unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    // sweep: a grid value of 1e12 layers, or a 1e12-wide slab, refused before any point runs
    for param in [
        "lattice.layers=10,1000000000000",
        "lattice.width=10,1000000000000",
    ] {
        let r = cli(&["sweep", b, "--param", param, "--out", o]);
        clean_failure(&r, &["run refused"], param);
        assert!(!out.exists(), "{param}: the sweep wrote something");
    }
    // a grid too large to hold: refused before it is built
    let values: Vec<String> = (2..402).map(|v| v.to_string()).collect();
    let (pl, pw) = (
        format!("lattice.layers={}", values.join(",")),
        format!("lattice.width={}", values.join(",")),
    );
    let r = cli(&["sweep", b, "--param", &pl, "--param", &pw, "--out", o]);
    clean_failure(&r, &["100000 points", "400 values"], "160000-point grid");
    assert!(!out.exists());
    // theory on a huge slab: its own allocations are estimated
    let r = cli(&["theory", b, "--set", "lattice.width=1000000000000"]);
    clean_failure(&r, &["theory refused", "lattice.width"], "theory 1e12");
    // a Gaussian kernel wider than the lattice: the field's bins include its reach
    let wide = r#"output.field={"bin_layers": 1, "bin_columns": 1, "kernel": "gaussian", "sigma_columns": 1e9}"#;
    let v = cli(&["validate", b, "--set", wide]);
    let m = clean_failure(
        &v,
        &["output.field", "sigma_columns"],
        "validate wide kernel",
    );
    let r = cli(&["run", b, "--set", wide, "--out", o]);
    assert_eq!(clean_failure(&r, &[], "run wide kernel"), m);
    assert!(!out.exists());
    // huge bin_columns make a huge weight table
    let r = cli(&[
        "run",
        b,
        "--set",
        r#"output.field={"bin_layers": 1, "bin_columns": 1000000000000, "kernel": "gaussian"}"#,
        "--out",
        o,
    ]);
    clean_failure(&r, &["output.field"], "run huge bin_columns");
    // a forced absurd run: refused for the machine's memory, even with --force
    let r = cli(&[
        "run",
        b,
        "--set",
        "lattice.width=100000000000",
        "--set",
        "lattice.layers=2",
        "--force",
        "--no-plots",
        "--out",
        o,
    ]);
    clean_failure(&r, &["even with --force", "available"], "forced 1e11-wide");
    assert!(!out.exists());
}

#[test]
fn a_forced_run_past_the_machine_fails_cleanly_even_when_the_memory_check_is_fooled() {
    // FORCELATTICE_MEMORY_AVAILABLE claims an exabyte: the estimate passes, the first big
    // buffer cannot be had, and the allocation failure is an error (exit 1), not SIGABRT.
    let dir = tempdir("hostile-oom");
    let base = write(&dir, "base.json", BASE);
    let out = dir.join("out");
    let o = Command::new(bin())
        .arg("run")
        .arg(&base)
        .args([
            "--set",
            "lattice.width=1000000000000000",
            "--set",
            "lattice.layers=2",
            "--force",
            "--no-plots",
            "--out",
        ])
        .arg(&out)
        .env("FORCELATTICE_MEMORY_AVAILABLE", "1e18")
        .output()
        .unwrap();
    clean_failure(&o, &["out of memory"], "fooled forced run");
}

// ---------------------------------------------------------------------------------------------
// validate == run

/// `validate`'s verdict: `Err(message)` when it fails, the note naming run's refusal when run
/// would refuse it without --force, `Ok` otherwise.
fn validate_verdict(file: &Path, sets: &[String]) -> Result<(), String> {
    match app::validate(ScenarioSource::file(file, sets)) {
        Err(e) => Err(format!("{e}")),
        Ok(v) => match v.refusal {
            Some(r) => Err(r.to_string()),
            None => Ok(()),
        },
    }
}

fn run_verdict(file: &Path, sets: &[String], out: &Path) -> Result<(), String> {
    let opts = app::RunOptions {
        scenario: file.to_path_buf(),
        overrides: sets.to_vec(),
        out: Some(out.to_path_buf()),
        overwrite: true,
        plots: false,
        threads: 0,
        shard: None,
        checkpoint_every: Duration::from_secs(3600),
        force: false,
    };
    app::run(&opts, &()).map(|_| ()).map_err(|e| format!("{e}"))
}

#[test]
fn validate_gives_runs_verdict_on_bundled_and_bad_scenarios() {
    let dir = tempdir("hostile-verdict");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cases: Vec<(PathBuf, Vec<String>)> = Vec::new();
    let mut bundled: Vec<PathBuf> = std::fs::read_dir(root.join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    bundled.sort();
    assert!(bundled.len() >= 10);
    for p in &bundled {
        cases.push((p.clone(), Vec::new()));
    }
    let base = write(&dir, "base.json", BASE);
    let sets: &[&[&str]] = &[
        &[],
        // point loads off the lattice (walls), far outside
        &[r#"load.point_loads=[{"x": 1000, "layer": 3, "fz": 1}]"#],
        &[r#"load.point_loads=[{"x": -11, "layer": 0, "fz": 1}]"#],
        // the field's size limit
        &[
            r#"output.field={"bin_layers": 1, "bin_columns": 1}"#,
            "lattice.width=100000",
            "lattice.layers=200",
        ],
        &[
            r#"output.field={"bin_layers": 1, "bin_columns": 1, "kernel": "gaussian", "sigma_columns": 1e7}"#,
        ],
        // the cost limits: time, memory, output
        &["lattice.width=2", "lattice.layers=100000000000"],
        &["lattice.width=1000000", "lattice.layers=1000000"],
        &[
            "lattice.width=100000000",
            "lattice.layers=2",
            "output.profiles=[1]",
        ],
        // a bad value: both say the same
        &["lattice.layers=0"],
        &["rule.theta_deg=95"],
        // both the cost and a hard refusal: the hard one wins in both
        &[
            "lattice.width=2",
            "lattice.layers=100000000000",
            r#"load.point_loads=[{"x": 50, "layer": 0, "fz": 1}]"#,
        ],
        // valid edge cases
        &["lattice.width=2", "lattice.layers=1"],
        &[
            r#"output.field={"bin_layers": 30, "bin_columns": 1000, "kernel": "gaussian", "sigma_columns": 0.01}"#,
        ],
    ];
    for s in sets {
        cases.push((base.clone(), s.iter().map(|x| x.to_string()).collect()));
    }
    let mut refused = 0;
    for (k, (file, sets)) in cases.iter().enumerate() {
        let v = validate_verdict(file, sets);
        let r = run_verdict(file, sets, &dir.join(format!("out{k}")));
        assert_eq!(
            v,
            r,
            "{} {sets:?}: validate and run disagree",
            file.display()
        );
        refused += usize::from(v.is_err());
    }
    assert!(
        refused >= 9,
        "only {refused} refusals: the bad cases no longer fail"
    );
}

// ---------------------------------------------------------------------------------------------
// input caps

#[test]
fn scenario_files_are_read_with_a_size_cap() {
    let dir = tempdir("hostile-caps");
    let cap = forcelattice::limits::bytes(MAX_SCENARIO_BYTES as f64);
    // /dev/zero: endless, not a regular file
    if Path::new("/dev/zero").exists() {
        for cmd in ["validate", "run", "theory"] {
            let o = cli(&[cmd, "/dev/zero"]);
            clean_failure(&o, &["/dev/zero", &cap], cmd);
        }
    }
    // a sparse 10 GB file: refused from its length, without reading it
    let big = dir.join("big.json");
    let f = std::fs::File::create(&big).unwrap();
    if f.set_len(10 << 30).is_ok() {
        let o = cli(&["validate", big.to_str().unwrap()]);
        clean_failure(&o, &["big.json", "10737418240 bytes", &cap], "10 GB file");
    }
    drop(f);
    let _ = std::fs::remove_file(&big);
    // a FIFO fed without end
    let fifo = dir.join("fifo.json");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let w = fifo.clone();
        let writer = std::thread::spawn(move || {
            use std::io::Write;
            if let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&w) {
                let chunk = vec![b' '; 1 << 16];
                while f.write_all(&chunk).is_ok() {}
            }
        });
        let o = cli(&["validate", fifo.to_str().unwrap()]);
        clean_failure(&o, &["fifo.json", &cap], "endless FIFO");
        writer.join().unwrap();
    }
    // the capped reader as a library function (checkpoint.json, partial.json use it too)
    let small = write(&dir, "s.json", "0123456789");
    assert_eq!(read_capped(&small, 10).unwrap(), "0123456789");
    let e = read_capped(&small, 9).unwrap_err().to_string();
    assert!(e.contains("s.json") && e.contains("9.0 B"), "{e}");
    assert!(read_capped(&dir, 100).is_err());
    let bin = dir.join("bin.json");
    std::fs::write(&bin, [0xff, 0xfe, 0x00]).unwrap();
    assert!(read_capped(&bin, 100)
        .unwrap_err()
        .to_string()
        .contains("UTF-8"));
}

// ---------------------------------------------------------------------------------------------
// JSON strictness

#[test]
fn duplicate_keys_and_non_objects_are_refused_naming_the_key() {
    let dir = tempdir("hostile-json");
    let files: &[(&str, &str, &[&str])] = &[
        (
            "dup_top.json",
            r#"{"name": "a", "name": "b", "lattice": {"kind": "slab", "width": 4, "layers": 2}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#,
            &["duplicate key `name`"],
        ),
        (
            "dup_nested.json",
            r#"{"lattice": {"kind": "slab", "width": 4, "layers": 2, "width": 40}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#,
            &["duplicate key `lattice.width`"],
        ),
        (
            "dup_list.json",
            r#"{"lattice": {"kind": "slab", "width": 4, "layers": 2}, "rule": {"kind": "symmetric", "theta_deg": 30}, "load": {"point_loads": [{"x": 0, "layer": 0, "fz": 1, "fz": 2}]}}"#,
            &["duplicate key `load.point_loads.0.fz`"],
        ),
        (
            "dup_kind.json",
            r#"{"lattice": {"kind": "slab", "kind": "wedge", "width": 4, "layers": 2}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#,
            &["duplicate key `lattice.kind`"],
        ),
        ("array.json", "[1, 2, 3]", &["JSON object", "an array"]),
        ("number.json", "42", &["JSON object", "a number"]),
        ("string.json", "\"scenario\"", &["JSON object", "a string"]),
        ("null.json", "null", &["JSON object", "null"]),
        (
            "deep.json",
            &format!("{}{}", "[".repeat(100_000), "]".repeat(100_000)),
            &["recursion"],
        ),
    ];
    for (name, text, needles) in files {
        let f = write(&dir, name, text);
        for cmd in ["validate", "run", "theory"] {
            clean_failure(
                &cli(&[cmd, f.to_str().unwrap()]),
                needles,
                &format!("{cmd} {name}"),
            );
        }
    }
    // duplicates inside a --set value
    let base = write(&dir, "base.json", BASE);
    let o = cli(&[
        "validate",
        base.to_str().unwrap(),
        "--set",
        r#"output.field={"bin_layers": 2, "bin_layers": 3, "bin_columns": 2}"#,
    ]);
    clean_failure(
        &o,
        &["duplicate key `bin_layers`", "output.field"],
        "--set duplicate",
    );
    // a --set value that replaces the whole scenario is still an object check
    let o = cli(&["validate", base.to_str().unwrap(), "--set", "lattice=[1]"]);
    clean_failure(&o, &["lattice"], "--set lattice=[1]");
}

// ---------------------------------------------------------------------------------------------
// the fuzz target's pipeline on a corpus of hostile inputs

/// Hostile inputs for [`probe`] (the fuzz target's pipeline). Each must come back as a value.
fn corpus() -> Vec<String> {
    let slab = |extra: &str| {
        format!(
            r#"{{"lattice": {{"kind": "slab", "width": 8, "layers": 6, "sides": "walls"}}, "rule": {{"kind": "symmetric", "theta_deg": 30}}{extra}}}"#
        )
    };
    let mut c: Vec<String> = vec![
        String::new(),
        "\u{0}".into(),
        "{".into(),
        "[]".into(),
        "1e400".into(),
        "{}".into(),
        slab(""),
        slab(r#", "samples": 0"#),
        slab(r#", "seed": 18446744073709551615"#),
        slab(r#", "load": {"grain_weight": 1e308}"#),
        slab(r#", "load": {"grain_weight": 0, "overload": -1e308}"#),
        slab(r#", "load": {"point_loads": [{"x": 1e300, "layer": 0, "fz": 1}]}"#),
        slab(r#", "load": {"point_loads": [{"x": 0, "layer": 5, "fz": 1e308, "fx": -1e308}]}"#),
        slab(r#", "output": {"profiles": [1, 1, 1, 6]}"#),
        slab(r#", "output": {"force_histogram": {"layer": 6, "bins": 1000000, "max": 1e-300}}"#),
        slab(r#", "output": {"field": {"bin_layers": 1, "bin_columns": 1, "kernel": "gaussian", "sigma_columns": 1e300}}"#),
        slab(r#", "output": {"field": {"bin_layers": 1, "bin_columns": 18446744073709551615, "kernel": "gaussian"}}"#),
        slab(r#", "output": {"field": {"bin_layers": 6, "bin_columns": 3, "kernel": "gaussian", "sigma_columns": 1e-300}}"#),
        slab(r#", "output": {"row_forces": [0]}"#),
        slab(r#", "tension": "forbid", "load": {"point_loads": [{"x": 0, "layer": 0, "fz": -1}]}"#),
        "lattice.width=1000000000000\n".to_string() + &slab(""),
        "lattice.layers=18446744073709551615\n".to_string() + &slab(""),
        "lattice.width=2\n".to_string() + &slab(""),
        "rule={\"kind\": \"trollope\", \"theta_deg\": 30, \"k\": 0.3}\n".to_string() + &slab(r#", "output": {"row_forces": [0, 5]}"#),
        "rule={\"kind\": \"trollope\", \"theta_deg\": 30, \"k\": {\"uniform\": [0.1, 0.5]}}\n".to_string()
            + &slab(r#", "samples": 2, "output": {"row_forces": [0, 5]}"#),
        "rule={\"kind\": \"symmetric\", \"theta_deg\": {\"normal\": {\"mean\": 30, \"std\": 1e300}}}\n".to_string()
            + &slab(r#", "samples": 2"#),
        "rule.theta_deg=NaN\n".to_string() + &slab(""),
        "lattice={\"kind\": \"wedge\", \"layers\": 5, \"surface_slope\": 1e308}\n".to_string() + &slab(""),
        "lattice={\"kind\": \"wedge\", \"layers\": 5, \"surface_slope\": 5e-324}\n".to_string() + &slab(""),
        "lattice={\"kind\": \"wedge\", \"layers\": 5, \"surface_slope\": 2, \"symmetry\": \"half\"}\n"
            .to_string()
            + &slab(""),
        "output.field={\"bin_layers\": 1, \"bin_columns\": 1, \"bin_layers\": 2}\n".to_string() + &slab(""),
        r#"{"lattice": {"kind": "slab", "width": 8, "layers": 6, "width": 9}, "rule": {"kind": "symmetric", "theta_deg": 30}}"#.into(),
        format!("{}{}", "{\"a\":".repeat(10_000), "}".repeat(10_000)),
    ];
    for rule in all_rules() {
        c.push(format!(
            r#"{{"lattice": {{"kind": "slab", "width": 6, "layers": 5}}, "rule": {rule}, "samples": 2, "output": {{"profiles": [2], "field": {{"bin_layers": 2, "bin_columns": 2, "kernel": "gaussian"}}}}}}"#
        ));
    }
    c
}

#[test]
fn hostile_corpus_through_the_fuzz_pipeline_ends_in_a_result_or_a_clean_error() {
    let corpus = corpus();
    let (mut ran, mut refused, mut large) = (0, 0, 0);
    for input in &corpus {
        match probe(input.as_bytes()) {
            Probe::Ran(_) => ran += 1,
            Probe::Refused(m) => {
                assert!(!m.is_empty(), "{input}: empty message");
                refused += 1
            }
            Probe::TooLarge => large += 1,
        }
    }
    eprintln!(
        "{} inputs: {ran} ran, {refused} refused, {large} too large for a probe",
        corpus.len()
    );
    assert!(ran >= 5 && refused >= 15, "{ran} ran, {refused} refused");
    // the estimate's heat-map rows are the pictures' (the constant is not imported there)
    assert_eq!(
        forcelattice::limits::HEATMAP_ROWS,
        forcelattice::pictures::HEATMAP_LAYERS as f64
    );
}
