//! Valid by construction: the engine, the ensembles and the theory take a `scenario::Valid`, so
//! an invalid scenario cannot reach them (a type error). What is left to test is the loaders:
//! every entry point of the library's `app` layer refuses an invalid scenario file, and a
//! partial result or checkpoint whose recorded scenario was edited, with a typed error naming
//! the key.

mod common;
use common::*;
use forcelattice::app::{self, AppError, ScenarioSource};
use forcelattice::scenario::ScenarioError;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A valid small scenario, and edits that make it invalid (with the key the error must name).
fn base() -> Value {
    json!({
        "name": "entry",
        "lattice": {"kind": "slab", "width": 21, "layers": 12, "sides": "walls"},
        "rule": {"kind": "symmetric", "theta_deg": 30},
        "load": {"grain_weight": 1},
        "output": {"profiles": []}
    })
}

type Edit = fn(&mut Value);

fn invalid_edits() -> Vec<(Edit, &'static str)> {
    vec![
        (|v| v["lattice"]["layers"] = json!(0), "lattice.layers"),
        (|v| v["lattice"]["width"] = json!(1), "lattice.width"),
        (|v| v["rule"]["theta_deg"] = json!(95), "rule.theta_deg"),
        (
            |v| v["load"]["grain_weight"] = json!(-1),
            "load.grain_weight",
        ),
        (
            |v| v["load"]["point_loads"] = json!([{"x": 0, "layer": 12, "fz": 1}]),
            "load.point_loads[0].layer",
        ),
        (|v| v["output"]["profiles"] = json!([13]), "output.profiles"),
        (|v| v["samples"] = json!(0), "samples"),
    ]
}

fn write_json(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    p
}

/// The key of an `Invalid` scenario error, or a description of what came back instead.
fn invalid_key(e: &ScenarioError) -> String {
    match e {
        ScenarioError::Invalid { key, .. } => key.clone(),
        other => format!("not an Invalid error: {other}"),
    }
}

fn app_key<T>(r: Result<T, AppError>) -> String {
    match r {
        Ok(_) => "accepted".into(),
        Err(AppError::Scenario(e)) => invalid_key(&e),
        Err(other) => format!("not a scenario error: {other}"),
    }
}

#[test]
fn every_file_entry_point_refuses_an_invalid_scenario_with_a_typed_error() {
    let dir = tempdir("entry-points");
    for (k, (edit, key)) in invalid_edits().into_iter().enumerate() {
        let mut v = base();
        edit(&mut v);
        let file = write_json(&dir, &format!("bad{k}.json"), &v);
        let source = ScenarioSource::file(&file, &[]);
        assert_eq!(invalid_key(&app::load_scenario(source).unwrap_err()), key);
        assert_eq!(app_key(app::validate(source)), key, "validate");
        assert_eq!(app_key(app::theory(source)), key, "theory");
        let out = dir.join(format!("out{k}"));
        let run = app::RunOptions {
            scenario: file.clone(),
            overrides: Vec::new(),
            out: Some(out.clone()),
            overwrite: false,
            plots: false,
            threads: 1,
            shard: None,
            checkpoint_every: Duration::from_secs(30),
            force: false,
        };
        assert_eq!(app_key(app::run(&run, &())), key, "run");
        assert!(!out.exists(), "run wrote {}", out.display());
        let sweep = app::SweepOptions {
            scenario: file.clone(),
            params: vec!["seed=1,2".into()],
            quantities: Vec::new(),
            overrides: Vec::new(),
            out: Some(dir.join(format!("sweep{k}"))),
            threads: 1,
            overwrite: false,
        };
        match app::sweep(&sweep, &mut |_| {}) {
            Err(app::SweepError::Scenario(e)) => assert_eq!(invalid_key(&e), key, "sweep"),
            Err(other) => panic!("sweep: not a scenario error: {other}"),
            Ok(_) => panic!("sweep accepted {key}"),
        }
    }
    // the same through `--set` on a valid file
    let good = write_json(&dir, "good.json", &base());
    assert!(app::load_scenario(ScenarioSource::file(&good, &[])).is_ok());
    for key in ["samples", "lattice.layers"] {
        let set = [format!("{key}=0")];
        let r = app::load_scenario(ScenarioSource::file(&good, &set));
        assert_eq!(invalid_key(&r.unwrap_err()), key, "--set {key}=0");
    }
}

/// A small noisy ensemble's output directory (partial.json kept) and the partial's JSON.
fn noisy_partial(dir: &Path) -> (PathBuf, Value) {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join("noisy_three_neighbour.json");
    let shard = dir.join("shard");
    let opts = app::RunOptions {
        scenario,
        overrides: vec![
            "lattice.layers=20".into(),
            "output.profiles=[]".into(),
            "samples=8".into(),
        ],
        out: Some(shard.clone()),
        overwrite: false,
        plots: false,
        threads: 1,
        shard: None,
        checkpoint_every: Duration::from_secs(30),
        force: false,
    };
    app::run(&opts, &()).unwrap();
    let text = std::fs::read_to_string(shard.join("partial.json")).unwrap();
    (shard, serde_json::from_str(&text).unwrap())
}

#[test]
fn merge_and_resume_refuse_an_edited_recorded_scenario_with_a_typed_error() {
    let dir = tempdir("entry-partial");
    let (shard, original) = noisy_partial(&dir);
    let edits: Vec<(Edit, &str)> = vec![
        (
            |v| v["scenario"]["rule"]["alpha"] = json!({"uniform": [-5, 9]}),
            "rule.alpha",
        ),
        (
            |v| v["scenario"]["lattice"]["layers"] = json!(0),
            "lattice.layers",
        ),
        (|v| v["scenario"]["samples"] = json!(0), "samples"),
        (
            |v| v["scenario"]["lattice"]["symmetry"] = json!("half"),
            "lattice.symmetry",
        ),
    ];
    for (k, (edit, key)) in edits.into_iter().enumerate() {
        let mut v = original.clone();
        edit(&mut v);
        write_json(&shard, "partial.json", &v);
        let merge = app::MergeOptions {
            dirs: vec![shard.clone()],
            out: dir.join(format!("merged{k}")),
            overwrite: false,
            no_plots: true,
            partial: false,
        };
        assert_eq!(app_key(app::merge(&merge)), key, "merge");
        // the same file as the checkpoint of an unfinished run
        let resume_dir = dir.join(format!("resume{k}"));
        std::fs::create_dir_all(&resume_dir).unwrap();
        write_json(&resume_dir, "checkpoint.json", &v);
        let resume = app::ResumeOptions {
            dir: resume_dir.clone(),
            threads: 1,
            plots: false,
            checkpoint_every: Duration::from_secs(30),
        };
        assert_eq!(app_key(app::resume(&resume, &())), key, "resume");
        assert!(!resume_dir.join("result.json").exists());
    }
}
