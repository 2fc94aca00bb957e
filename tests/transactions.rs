//! Output directories and ensemble bookkeeping as a hostile user meets them (issue 13, items 3,
//! 4 and 5): locks, `--overwrite`, foreign files, sweep, merge into a shard, `--out` with
//! `--resume`, hashes of partial results, shard coverage, empty shards and scenario names.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn forcelattice(args: &[&str], cwd: &Path) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// A clean failure (exit status 1, no panic) whose message contains every needle.
fn refused(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "accepted or crashed: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{err}` does not say {n}");
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

fn det<'a>(profiles: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "run",
        "SCEN",
        "--set",
        "lattice.layers=20",
        "--set",
        profiles,
        "--no-plots",
        "--out",
        out,
    ]
}

fn with_scenario<'a>(mut a: Vec<&'a str>, sc: &'a str) -> Vec<&'a str> {
    for x in a.iter_mut() {
        if *x == "SCEN" {
            *x = sc;
        }
    }
    a
}

fn noisy_shard(dir: &Path, samples: u64, shard: &str, out: &str) -> Output {
    let sc = scenario_path("noisy_three_neighbour.json");
    let samples = format!("samples={samples}");
    let mut a = vec![
        "run",
        sc.to_str().unwrap(),
        "--set",
        "lattice.layers=20",
        "--set",
        "output.profiles=[]",
        "--set",
        &samples,
        "--no-plots",
        "--out",
        out,
    ];
    if !shard.is_empty() {
        a.extend(["--shard", shard]);
    }
    forcelattice(&a, dir)
}

#[test]
fn overwrite_replaces_the_whole_set_and_leaves_no_stale_file() {
    let dir = tempdir("tx-overwrite");
    let sc = scenario_path("sieved_wedge.json");
    let sc = sc.to_str().unwrap();
    ok(&forcelattice(
        &with_scenario(det("output.profiles=[5,10]", "out"), sc),
        &dir,
    ));
    assert!(names(&dir.join("out")).contains(&"profile_000010.csv".to_string()));
    let mut again = with_scenario(det("output.profiles=[5]", "out"), sc);
    again.push("--overwrite");
    ok(&forcelattice(&again, &dir));
    assert_eq!(
        names(&dir.join("out")),
        // a wedge always writes its coarse-grained field (the Coulomb verdict's input); every
        // table is also a .npy file
        [
            "base.csv",
            "base.npy",
            "field.csv",
            "field.npy",
            "field.vti",
            "profile_000005.csv",
            "profile_000005.npy",
            "result.json",
            "theory_base_profile.npy"
        ]
    );
    // nothing beside it either: no lock, no staging directory
    assert_eq!(names(&dir), ["out"]);
}

#[test]
fn a_live_lock_refuses_and_a_stale_lock_is_taken_over() {
    let dir = tempdir("tx-lock");
    let sc = scenario_path("sieved_wedge.json");
    let sc = sc.to_str().unwrap();
    let args = with_scenario(det("output.profiles=[5]", "out"), sc);
    // a lock held by a live process (this test)
    std::fs::write(dir.join(".out.lock"), format!("{}\n", std::process::id())).unwrap();
    let o = forcelattice(&args, &dir);
    refused(&o, &["in use by another forcelattice process", ".out.lock"]);
    assert!(!dir.join("out").exists(), "nothing written");
    assert!(dir.join(".out.lock").exists(), "the live lock is kept");
    // a lock left by a dead process
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    std::fs::write(dir.join(".out.lock"), format!("{dead}\n")).unwrap();
    ok(&forcelattice(&args, &dir));
    assert_eq!(names(&dir), ["out"], "the stale lock was cleared");
    // a lock that names no process: refused with how to clear it
    std::fs::write(dir.join(".out.lock"), "garbage").unwrap();
    let mut over = args.clone();
    over.push("--overwrite");
    refused(&forcelattice(&over, &dir), &["remove", ".out.lock"]);
}

#[test]
fn a_directory_with_foreign_files_is_never_replaced() {
    let dir = tempdir("tx-foreign");
    let sc = scenario_path("sieved_wedge.json");
    let sc = sc.to_str().unwrap();
    for (what, make) in [("notes.txt", true), ("sub (not a plain file)", false)] {
        let out = dir.join("out");
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        if make {
            std::fs::write(out.join("notes.txt"), "mine").unwrap();
        } else {
            std::fs::create_dir_all(out.join("sub")).unwrap();
        }
        let mut args = with_scenario(det("output.profiles=[5]", "out"), sc);
        args.push("--overwrite");
        refused(&forcelattice(&args, &dir), &["did not write", what]);
        assert_eq!(names(&out).len(), 1, "untouched");
    }
    // `--out .` (the working directory, full of other files) is refused too
    std::fs::write(dir.join("keep.txt"), "mine").unwrap();
    let mut args = with_scenario(det("output.profiles=[5]", "."), sc);
    args.push("--overwrite");
    refused(&forcelattice(&args, &dir), &["did not write"]);
    assert!(dir.join("keep.txt").exists());
}

#[test]
fn sweep_does_not_overwrite_without_overwrite() {
    let dir = tempdir("tx-sweep");
    let sc = scenario_path("sieved_wedge.json");
    let args = [
        "sweep",
        sc.to_str().unwrap(),
        "--param",
        "lattice.layers=10,20",
        "--set",
        "output.profiles=[]",
        "--out",
        "sw",
    ];
    ok(&forcelattice(&args, &dir));
    let before = std::fs::read(dir.join("sw/sweep.json")).unwrap();
    refused(&forcelattice(&args, &dir), &["sweep.json", "--overwrite"]);
    assert_eq!(std::fs::read(dir.join("sw/sweep.json")).unwrap(), before);
    let mut over = args.to_vec();
    over.push("--overwrite");
    ok(&forcelattice(&over, &dir));
}

#[test]
fn merge_refuses_an_out_that_is_one_of_its_shards() {
    let dir = tempdir("tx-merge-into");
    ok(&noisy_shard(&dir, 8, "0/2", "s0"));
    ok(&noisy_shard(&dir, 8, "1/2", "s1"));
    let before = std::fs::read(dir.join("s0/partial.json")).unwrap();
    for out in ["s0", "./s0", "s1/../s0"] {
        let o = forcelattice(&["merge", "s0", "s1", "--overwrite", "--out", out], &dir);
        refused(&o, &["one of the shard directories"]);
        assert_eq!(std::fs::read(dir.join("s0/partial.json")).unwrap(), before);
    }
    // an --out that contains a shard is not ours to replace
    let o = forcelattice(&["merge", "s0", "s1", "--overwrite", "--out", "."], &dir);
    refused(&o, &["did not write"]);
    ok(&forcelattice(&["merge", "s0", "s1", "--out", "all"], &dir));
}

#[test]
fn out_with_resume_is_refused() {
    let dir = tempdir("tx-resume-out");
    let o = forcelattice(&["run", "--resume", "a", "--out", "b"], &dir);
    refused(&o, &["--resume", "--out"]);
}

#[test]
fn merge_needs_shards_that_cover_every_realisation_exactly() {
    let dir = tempdir("tx-cover");
    for k in 0..4 {
        ok(&noisy_shard(&dir, 8, &format!("{k}/4"), &format!("s{k}")));
    }
    ok(&noisy_shard(&dir, 8, "", "whole"));
    for (set, missing) in [
        (&["s1", "s2", "s3"][..], "missing 0..2"),
        (&["s0", "s1", "s2"][..], "missing 6..8"),
        (&["s0", "s1", "s3"][..], "missing 4..6"),
    ] {
        let mut a = vec!["merge"];
        a.extend(set);
        a.extend(["--out", "m"]);
        refused(&forcelattice(&a, &dir), &[missing, "--partial"]);
        assert!(!dir.join("m").exists());
    }
    // overlaps (a shard twice, or a shard and the whole run) are refused even with --partial
    for set in [&["s0", "s0", "s1", "s2", "s3"][..], &["whole", "s2"][..]] {
        let mut a = vec!["merge"];
        a.extend(set);
        a.extend(["--partial", "--out", "m"]);
        refused(&forcelattice(&a, &dir), &["overlap"]);
    }
    // --partial merges a set with a gap and says so, in result.json and the summary
    let o = forcelattice(
        &[
            "merge",
            "s0",
            "s1",
            "s3",
            "--partial",
            "--no-plots",
            "--out",
            "p",
        ],
        &dir,
    );
    let msg = ok(&o);
    assert!(msg.contains("PARTIAL: 6 of 8"), "{msg}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("p/result.json")).unwrap()).unwrap();
    assert_eq!(
        v["ensemble"]["partial_ranges"],
        serde_json::json!([[0, 4], [6, 8]])
    );
    assert_eq!(v["samples"], 6);
    // the complete set merges to the unsharded run
    ok(&forcelattice(
        &[
            "merge",
            "s3",
            "s1",
            "s0",
            "s2",
            "--no-plots",
            "--out",
            "all",
        ],
        &dir,
    ));
    let read = |d: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(dir.join(d).join("result.json")).unwrap()).unwrap()
    };
    assert_eq!(read("all")["base"], read("whole")["base"]);
    assert!(read("all")["ensemble"].get("partial_ranges").is_none());
}

#[test]
fn an_empty_shard_is_refused_instead_of_writing_nan() {
    let dir = tempdir("tx-empty-shard");
    // 3 samples in 4 shards: shard 0 holds none
    let o = noisy_shard(&dir, 3, "0/4", "e");
    refused(&o, &["no realisations", "at most 3 shards"]);
    assert!(!dir.join("e").exists());
    // the library's empty partial result is refused by merge and by finish (no NaN means)
    use forcelattice::ensemble::{self, EnsembleOptions};
    let sc = forcelattice::app::load_scenario(forcelattice::app::ScenarioSource::file(
        &scenario_path("noisy_three_neighbour.json"),
        &[
            "lattice.layers=20".into(),
            "output.profiles=[]".into(),
            "samples=3".into(),
        ],
    ))
    .unwrap();
    let opts = EnsembleOptions {
        threads: 1,
        shard: Some((0, 4)),
        checkpoint: None,
    };
    let empty = ensemble::run(&sc, &opts, None).unwrap();
    assert_eq!(empty.sums.count, 0);
    let e = ensemble::merge(std::slice::from_ref(&empty))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no realisations"), "{e}");
    let e = ensemble::finish(&sc, &empty).unwrap_err().to_string();
    assert!(e.contains("no realisations"), "{e}");
}

#[test]
fn edited_bookkeeping_is_refused_by_its_hashes() {
    let dir = tempdir("tx-hash");
    ok(&noisy_shard(&dir, 8, "", "s"));
    let p = dir.join("s/partial.json");
    let original: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    assert_eq!(original["scenario_sha256"].as_str().unwrap().len(), 64);
    type Edit = fn(&mut serde_json::Value);
    let edits: [(Edit, &str); 5] = [
        // another valid scenario (a different seed): the sums do not belong to it
        (|v| v["scenario"]["seed"] = 7.into(), "scenario differs"),
        // another valid load
        (
            |v| v["scenario"]["load"]["point_loads"][0]["fz"] = 2.0.into(),
            "scenario differs",
        ),
        // one site's sum changed, still a valid number
        (
            |v| {
                let s = v["sums"]["profiles"][0]["fz"][3]
                    .as_str()
                    .unwrap()
                    .to_string();
                let n: i128 = s.parse().unwrap();
                v["sums"]["profiles"][0]["fz"][3] = (n + 1).to_string().into();
            },
            "range or sums differ",
        ),
        (
            |v| v["sums"]["max_residual"] = 0.5.into(),
            "range or sums differ",
        ),
        // no hashes at all
        (
            |v| {
                v.as_object_mut().unwrap().remove("sums_sha256");
            },
            "carries no",
        ),
    ];
    for (k, (edit, needle)) in edits.iter().enumerate() {
        let mut v = original.clone();
        edit(&mut v);
        std::fs::write(&p, v.to_string()).unwrap();
        let out = format!("m{k}");
        refused(
            &forcelattice(&["merge", "s", "--out", &out], &dir),
            &["recorded hashes", needle],
        );
        // the same file as an interrupted run's checkpoint
        let r = dir.join(format!("r{k}"));
        std::fs::create_dir_all(&r).unwrap();
        std::fs::write(r.join("checkpoint.json"), v.to_string()).unwrap();
        let r = format!("r{k}");
        refused(
            &forcelattice(&["run", "--no-plots", "--resume", &r], &dir),
            &["recorded hashes", needle],
        );
        assert!(!dir.join(&r).join("result.json").exists());
    }
    // the genuine file, re-serialised by another JSON writer, still verifies
    std::fs::write(&p, serde_json::to_string_pretty(&original).unwrap()).unwrap();
    ok(&forcelattice(&["merge", "s", "--out", "fine"], &dir));
}

#[test]
fn a_run_into_an_unfinished_checkpoint_is_refused_without_overwrite() {
    let dir = tempdir("tx-unfinished");
    ok(&noisy_shard(&dir, 8, "", "s"));
    std::fs::create_dir_all(dir.join("c")).unwrap();
    std::fs::copy(dir.join("s/partial.json"), dir.join("c/checkpoint.json")).unwrap();
    let o = noisy_shard(&dir, 8, "", "c");
    refused(&o, &["unfinished", "--resume c"]);
    // and resume finishes it (a checkpoint with every realisation done finishes at once)
    ok(&forcelattice(&["run", "--no-plots", "--resume", "c"], &dir));
    assert!(!dir.join("c/checkpoint.json").exists());
}

#[test]
fn scenario_names_cannot_steer_the_default_directory_out_of_out() {
    let dir = tempdir("tx-names");
    let base: serde_json::Value =
        serde_json::from_slice(&std::fs::read(scenario_path("response_symmetric.json")).unwrap())
            .unwrap();
    let hostile = [
        "../x",
        "../../etc",
        "/tmp/abs",
        "a/b",
        "a\\b",
        "",
        "..",
        ".",
        "\u{1}\u{7}",
        "name with spaces",
        ".hidden",
        "C:\\win",
        "ünïcødé",
    ];
    for (k, name) in hostile.iter().enumerate() {
        let mut v = base.clone();
        v["name"] = (*name).into();
        v["lattice"]["layers"] = 5.into();
        v["output"]["profiles"] = serde_json::json!([]);
        let work = dir.join(format!("w{k}"));
        std::fs::create_dir_all(&work).unwrap();
        let file = work.join("sc.json");
        std::fs::write(&file, v.to_string()).unwrap();
        let o = forcelattice(&["run", file.to_str().unwrap(), "--no-plots"], &work);
        let msg = ok(&o);
        let line = msg.lines().last().unwrap();
        let written = line.strip_prefix("wrote ").unwrap();
        let p = Path::new(written);
        let comps: Vec<_> = p.components().collect();
        assert_eq!(comps.len(), 3, "{name:?} -> {written}");
        assert_eq!(comps[0].as_os_str(), "out", "{name:?} -> {written}");
        let sub = comps[1].as_os_str().to_str().unwrap();
        assert!(
            !sub.starts_with('.') && !sub.is_empty(),
            "{name:?} -> {sub}"
        );
        assert!(work.join(written).exists());
        // nothing was written outside out/ (besides the scenario file)
        assert_eq!(names(&work), ["out", "sc.json"], "{name:?}");
    }
    assert_eq!(
        names(&dir).len(),
        hostile.len(),
        "nothing escaped the work directories"
    );
}

#[test]
fn the_readme_workflow_is_not_blocked_by_the_default_directory() {
    // README: a first run, then the same scenario with an override, both into the default
    // directory: the override gets a directory of its own (name + hash of the overrides)
    let dir = tempdir("tx-readme");
    let sc = scenario_path("poured_wedge.json");
    let sc = sc.to_str().unwrap();
    let first = ok(&forcelattice(&["run", sc], &dir));
    assert!(
        first.ends_with("wrote out/poured_wedge/result.json\n"),
        "{first}"
    );
    let second = ok(&forcelattice(
        &["run", sc, "--set", "lattice.layers=2000"],
        &dir,
    ));
    let line = second.lines().last().unwrap();
    let sub = line
        .strip_prefix("wrote out/poured_wedge-")
        .and_then(|r| r.strip_suffix("/result.json"))
        .unwrap_or_else(|| panic!("{second}"));
    assert_eq!(sub.len(), 8);
    assert!(sub.chars().all(|c| c.is_ascii_hexdigit()));
    // other overrides, another directory; the same overrides, the same one (kept without
    // --overwrite)
    let third = ok(&forcelattice(
        &["run", sc, "--set", "lattice.layers=1000", "--no-plots"],
        &dir,
    ));
    assert!(!third.contains(sub), "{third}");
    refused(
        &forcelattice(&["run", sc, "--set", "lattice.layers=2000"], &dir),
        &["--overwrite"],
    );
    assert_eq!(names(&dir.join("out")).len(), 3);
}
