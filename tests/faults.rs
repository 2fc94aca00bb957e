//! Fault injection: crash a run at every one of its file operations and check that nothing is
//! lost or mixed (issue 13, items 3, 4 and 6).
//!
//! The binary's test hook `FORCELATTICE_FAULT_AFTER=N` (src/io/fault.rs) aborts the process at
//! its N-th file operation, as a kill would. For a fresh run, an `--overwrite` run, a noisy run,
//! a `merge` and a `--resume`, N is swept from 1 until the command completes; after every crash
//! the output directory must hold the complete old set or the complete new set (compared with
//! reference outputs file by file), the next ordinary command must succeed and produce the new
//! set, and then no temporary is left. Also: two processes into one directory, and a full disk
//! (a small tmpfs, when the test runs as root; skipped with a printed reason otherwise).

mod common;
use common::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// The files of a result set: name -> contents, result.json without its timing, the checkpoint
/// (bookkeeping of an unfinished run, not part of a set) left out. `None`: no directory.
type Set = Option<BTreeMap<String, Vec<u8>>>;

fn snapshot(dir: &Path) -> Set {
    let entries = std::fs::read_dir(dir).ok()?;
    let mut m = BTreeMap::new();
    for e in entries {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().to_string();
        if name == "checkpoint.json" || name.starts_with('.') {
            // a checkpoint is bookkeeping; hidden temporaries of a crash are checked as litter
            continue;
        }
        if e.file_type().unwrap().is_dir() {
            for (k, v) in snapshot(&e.path()).unwrap() {
                m.insert(format!("{name}/{k}"), v);
            }
            continue;
        }
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "result.json" || name == "sweep.json" {
            let mut v: serde_json::Value =
                serde_json::from_slice(&bytes).expect("result.json is complete JSON");
            if let Some(o) = v.as_object_mut() {
                o.remove("timing");
            }
            if let Some(rows) = v.get_mut("rows").and_then(|r| r.as_array_mut()) {
                for r in rows {
                    r.as_object_mut().unwrap().remove("seconds");
                }
            }
            bytes = v.to_string().into_bytes();
        }
        if name.ends_with(".svg") || name == "sweep.csv" {
            // pictures and the sweep table carry wall times; their presence is compared
            bytes = Vec::new();
        }
        m.insert(name, bytes);
    }
    Some(m)
}

/// An empty set counts as no set.
fn norm(s: Set) -> Set {
    s.filter(|m| !m.is_empty())
}

fn run_cmd(args: &[String], fault: Option<u64>, cwd: &Path) -> Output {
    let mut c = Command::new(bin());
    c.args(args).current_dir(cwd);
    if cwd.to_string_lossy().contains("fallback") {
        // the two-rename commit instead of the atomic exchange (src/io/fault.rs)
        c.env("FORCELATTICE_FAULT_NO_EXCHANGE", "1");
    }
    if let Some(n) = fault {
        c.env("FORCELATTICE_FAULT_AFTER", n.to_string());
    }
    c.output().unwrap()
}

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Copy a flat directory tree (the directories of a prepared state).
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// Hidden entries (temporaries, locks, staging directories) anywhere under `root`.
fn litter(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(root).unwrap() {
        let e = e.unwrap();
        if e.file_name().to_string_lossy().starts_with('.') {
            out.push(e.path());
        }
        if e.file_type().unwrap().is_dir() {
            out.extend(litter(&e.path()));
        }
    }
    out
}

/// One crash sweep. `prepare` lays the initial state into a fresh work directory; `cmd` is the
/// command under test (run in that directory), `out` its output directory (relative), `old` and
/// `new` the sets before and after; `recover` is the ordinary command a user runs next, given
/// the crashed state. Returns the number of file operations the command performs.
fn sweep_faults(
    tag: &str,
    prepare: &dyn Fn(&Path),
    cmd: &[String],
    out: &str,
    old: &Set,
    new: &Set,
    recover: &dyn Fn(&Path) -> Vec<String>,
) -> u64 {
    let root = tempdir(tag);
    let (old, new) = (norm(old.clone()), norm(new.clone()));
    assert_ne!(old, new, "{tag}: the old and new sets must differ");
    for n in 1.. {
        let work = root.join(format!("n{n}"));
        std::fs::create_dir_all(&work).unwrap();
        prepare(&work);
        let inputs_before = snapshot(&work.join("in"));
        let o = run_cmd(cmd, Some(n), &work);
        let now = norm(snapshot(&work.join(out)));
        if o.status.success() {
            assert_eq!(now, new, "{tag}: completed run differs from the reference");
            assert!(litter(&work).is_empty(), "{tag}: {:?}", litter(&work));
            std::fs::remove_dir_all(&root).ok();
            println!("{tag}: crashed at each of {} file operations", n - 1);
            return n - 1;
        }
        // aborted (a signal), not an error exit
        assert_eq!(
            o.status.code(),
            None,
            "{tag} N={n}: failed instead of crashing: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // only in the fallback's window between two renames is NAME missing: then the complete
        // old set is .NAME.old.PID, where the next claim finds and restores it
        let aside = || {
            std::fs::read_dir(&work)
                .unwrap()
                .map(|e| e.unwrap())
                .find(|e| {
                    e.file_name()
                        .to_string_lossy()
                        .starts_with(&format!(".{out}.old."))
                })
                .and_then(|e| norm(snapshot(&e.path())))
        };
        let now = if now.is_none() && old.is_some() {
            aside()
        } else {
            now
        };
        assert!(
            now == old || now == new,
            "{tag} N={n}: the directory holds a mixed set: {:?}",
            now.as_ref().map(|m| m.keys().cloned().collect::<Vec<_>>())
        );
        assert_eq!(
            snapshot(&work.join("in")),
            inputs_before,
            "{tag} N={n}: inputs changed"
        );
        let mut next = recover(&work);
        if now == new {
            // the crash came after the commit; a user re-running replaces the set
            if !next.iter().any(|a| a == "--overwrite" || a == "--resume") {
                next.push("--overwrite".into());
            }
        }
        let o = run_cmd(&next, None, &work);
        ok(&o, &format!("{tag} N={n}: the next command {next:?}"));
        assert_eq!(
            norm(snapshot(&work.join(out))),
            new,
            "{tag} N={n}: the next command's set differs"
        );
        assert!(
            litter(&work).is_empty(),
            "{tag} N={n}: left behind {:?}",
            litter(&work)
        );
        std::fs::remove_dir_all(&work).ok();
    }
    unreachable!()
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn det_args(profiles: &str, extra: &[&str]) -> Vec<String> {
    let mut a = vec![
        "run".to_string(),
        scenario_path("sieved_wedge.json").display().to_string(),
    ];
    a.extend(s(&[
        "--set",
        "lattice.layers=20",
        "--set",
        &format!("output.profiles={profiles}"),
        "--out",
        "out",
    ]));
    a.extend(s(extra));
    a
}

fn noisy_args(samples: u64, extra: &[&str]) -> Vec<String> {
    let mut a = vec![
        "run".to_string(),
        scenario_path("noisy_three_neighbour.json")
            .display()
            .to_string(),
    ];
    a.extend(s(&[
        "--set",
        "lattice.layers=20",
        "--set",
        "output.profiles=[10]",
        "--set",
        &format!("samples={samples}"),
        "--threads",
        "1",
        "--checkpoint-every",
        "0",
    ]));
    a.extend(s(extra));
    a
}

/// The set a command writes into `out` from an empty work directory.
fn reference(tag: &str, cmd: &[String], prepare: &dyn Fn(&Path)) -> Set {
    let work = tempdir(tag);
    prepare(&work);
    ok(&run_cmd(cmd, None, &work), tag);
    let set = snapshot(&work.join("out"));
    std::fs::remove_dir_all(&work).ok();
    set
}

#[test]
fn a_crash_at_any_file_operation_of_a_run_leaves_the_old_or_the_new_set() {
    let none = |_: &Path| {};
    // a fresh deterministic run, with pictures (they are part of the transaction)
    let a_cmd = det_args("[5,10]", &[]);
    let a = reference("ref-a", &a_cmd, &none);
    let ops = sweep_faults("fault-fresh", &none, &a_cmd, "out", &None, &a, &|_| {
        a_cmd.clone()
    });
    assert!(ops > 10, "a run performs {ops} file operations");
    // --overwrite of that set by another one: no stale profile_000010.csv, never a mix
    let b_cmd = det_args("[5]", &["--overwrite"]);
    let b = reference("ref-b", &b_cmd, &none);
    assert!(b.as_ref().unwrap().get("profile_000010.csv").is_none());
    let a_dir = tempdir("a-state");
    ok(&run_cmd(&a_cmd, None, &a_dir), "a state");
    let prep_a = |w: &Path| copy_dir(&a_dir.join("out"), &w.join("out"));
    sweep_faults("fault-overwrite", &prep_a, &b_cmd, "out", &a, &b, &|_| {
        b_cmd.clone()
    });
    // the same where the file system cannot exchange two directories: a crash between the two
    // renames leaves NAME missing and .NAME.old.PID complete; the next claim restores it
    sweep_faults(
        "fault-fallback-overwrite",
        &prep_a,
        &b_cmd,
        "out",
        &a,
        &b,
        &|_| b_cmd.clone(),
    );
}

#[test]
fn a_crash_at_any_file_operation_of_an_ensemble_merge_or_resume_loses_nothing() {
    let none = |_: &Path| {};
    // a noisy run checkpointing after every batch; after a crash the user resumes when a
    // checkpoint is there, else runs again
    let n_cmd = noisy_args(24, &["--no-plots", "--out", "out"]);
    let n = reference("ref-n", &n_cmd, &none);
    let resume = s(&["run", "--no-plots", "--resume", "out"]);
    let next = |w: &Path| {
        if w.join("out/checkpoint.json").exists() {
            resume.clone()
        } else {
            n_cmd.clone()
        }
    };
    sweep_faults("fault-noisy", &none, &n_cmd, "out", &None, &n, &next);
    // resume from a checkpoint: the checkpoint state is made by crashing the run just after its
    // first checkpoint; the resumed set equals the uninterrupted run's
    let cp_state = tempdir("cp-state");
    for k in 1.. {
        let _ = std::fs::remove_dir_all(cp_state.join("out"));
        let o = run_cmd(&n_cmd, Some(k), &cp_state);
        assert!(!o.status.success(), "no checkpoint state found");
        if cp_state.join("out/checkpoint.json").exists() {
            break;
        }
    }
    for l in litter(&cp_state) {
        let _ = std::fs::remove_file(&l);
    }
    let prep_cp = |w: &Path| copy_dir(&cp_state.join("out"), &w.join("out"));
    sweep_faults("fault-resume", &prep_cp, &resume, "out", &None, &n, &next);
    // merge of two shards into a new directory; the shards are never touched
    let shards = tempdir("shards");
    for k in 0..2 {
        let shard = format!("in/s{k}");
        let cmd = noisy_args(
            24,
            &["--no-plots", "--shard", &format!("{k}/2"), "--out", &shard],
        );
        ok(&run_cmd(&cmd, None, &shards), "shard");
    }
    let prep_shards = |w: &Path| copy_dir(&shards.join("in"), &w.join("in"));
    let m_cmd = s(&["merge", "in/s0", "in/s1", "--no-plots", "--out", "out"]);
    let m = reference("ref-m", &m_cmd, &prep_shards);
    // the merged means equal the unsharded run's
    let strip = |set: &Set| {
        let v: serde_json::Value =
            serde_json::from_slice(&set.as_ref().unwrap()["result.json"]).unwrap();
        (v["base"].clone(), v["profiles"].clone())
    };
    assert_eq!(strip(&m), strip(&n));
    let m_again = m_cmd.clone();
    sweep_faults(
        "fault-merge",
        &prep_shards,
        &m_cmd,
        "out",
        &None,
        &m,
        &|_| m_again.clone(),
    );
}

#[test]
fn two_runs_into_one_directory_never_mix_their_files() {
    let dir = tempdir("two-at-once");
    // two different runs, long enough to overlap, both told to overwrite
    let args = |layers: u32| -> Vec<String> {
        let mut a = vec![
            "run".to_string(),
            scenario_path("sieved_wedge.json").display().to_string(),
        ];
        a.extend(s(&[
            "--set",
            &format!("lattice.layers={layers}"),
            "--set",
            "output.profiles=[100]",
            "--no-plots",
            "--overwrite",
            "--out",
            "out",
        ]));
        a
    };
    let mut busy = 0;
    for round in 0..6 {
        let spawn = |layers| {
            Command::new(bin())
                .args(args(layers))
                .current_dir(&dir)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (p, q) = (spawn(3000), spawn(3001));
        let (p, q) = (p.wait_with_output().unwrap(), q.wait_with_output().unwrap());
        assert!(
            p.status.success() || q.status.success(),
            "round {round}: neither run succeeded"
        );
        for o in [&p, &q] {
            if !o.status.success() {
                let err = String::from_utf8_lossy(&o.stderr);
                assert!(
                    err.contains("in use by another forcelattice process"),
                    "{err}"
                );
                assert!(!err.contains("panicked"), "{err}");
                busy += 1;
            }
        }
        // one complete set: result.json and the CSV tables of one and the same run
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("out/result.json")).unwrap()).unwrap();
        let layers = v["lattice"]["layers"].as_u64().unwrap();
        assert!(layers == 3000 || layers == 3001);
        let base = std::fs::read_to_string(dir.join("out/base.csv")).unwrap();
        let rows = base.lines().count() - 1;
        // (a 3000-layer wedge's tables are not inline: the arrays block gives the shape)
        assert_eq!(
            rows as u64,
            v["arrays"]["base"]["shape"][0].as_u64().unwrap()
        );
        assert!(litter(&dir).is_empty(), "{:?}", litter(&dir));
    }
    println!("{busy} of 12 runs found the directory taken");
}

/// Mount a tmpfs of `size` on `dir`; `None` (and a printed reason) where that is not possible.
fn tmpfs(dir: &Path, size: &str) -> Option<()> {
    std::fs::create_dir_all(dir).unwrap();
    let o = Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(dir)
        .output();
    match o {
        Ok(o) if o.status.success() => Some(()),
        Ok(o) => {
            println!(
                "skipped: cannot mount a tmpfs (needs root): {}",
                String::from_utf8_lossy(&o.stderr).trim()
            );
            None
        }
        Err(e) => {
            println!("skipped: no mount command: {e}");
            None
        }
    }
}

struct Unmount(PathBuf);
impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_a_clean_error_that_leaves_the_old_results_and_no_temporaries() {
    let dir = tempdir("enospc");
    let mnt = dir.join("mnt");
    if tmpfs(&mnt, "1m").is_none() {
        return;
    }
    let _guard = Unmount(mnt.clone());
    let slab = |width: u32, profiles: &str, extra: &[&str]| {
        let mut a = vec![
            "run".to_string(),
            scenario_path("response_symmetric.json")
                .display()
                .to_string(),
        ];
        a.extend(s(&["--set", "lattice.layers=20", "--set"]));
        a.push(format!("lattice.width={width}"));
        a.extend(s(&[
            "--set",
            &format!("output.profiles={profiles}"),
            "--out",
            "out",
        ]));
        a.extend(s(extra));
        a
    };
    // a small run fits
    let small = slab(201, "[5]", &["--no-plots"]);
    ok(&run_cmd(&small, None, &mnt), "small run");
    let old = snapshot(&mnt.join("out"));
    // a large one does not: a clean error, the old set intact, nothing left behind
    let big = slab(20001, "[1,2,3,4,5,6,7,8]", &["--no-plots", "--overwrite"]);
    let o = run_cmd(&big, None, &mnt);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("No space left") || err.contains("os error 28"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(snapshot(&mnt.join("out")), old, "old results intact");
    assert!(litter(&mnt).is_empty(), "{:?}", litter(&mnt));
    // a finished ensemble whose results do not fit: its sums are kept and a resume, once
    // there is room, finishes from them
    let noisy = noisy_args(16, &["--no-plots", "--out", "ens"]);
    let mut noisy = noisy;
    noisy.extend(s(&[
        "--set",
        "lattice.width=4001",
        "--set",
        "output.profiles=[2,4,6,8]",
    ]));
    let o = run_cmd(&noisy, None, &mnt);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(1),
        "the ensemble's results must not fit: {err}"
    );
    assert!(err.contains("sums are saved"), "{err}");
    assert!(mnt.join("ens/checkpoint.json").exists());
    assert!(litter(&mnt).is_empty(), "{:?}", litter(&mnt));
    let grow = Command::new("mount")
        .args(["-o", "remount,size=64m"])
        .arg(&mnt)
        .status()
        .unwrap();
    assert!(grow.success());
    ok(
        &run_cmd(&s(&["run", "--no-plots", "--resume", "ens"]), None, &mnt),
        "resume after the disk grew",
    );
    assert!(mnt.join("ens/result.json").exists());
    assert!(!mnt.join("ens/checkpoint.json").exists());
}
