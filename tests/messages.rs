//! What the command line tells its user: progress lines in a batch log, the files a run wrote,
//! `theory`'s summary, each error said once, and the timings of a merge.

mod common;
use common::*;
use std::process::{Command, Output};

fn scenario(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn cli(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().unwrap()
}

fn ok(o: &Output) -> (String, String) {
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    assert!(o.status.success(), "{err}");
    (out, err)
}

/// `progress: P% (D/T realisations), elapsed E, ETA A, R realisations/s`, parsed.
fn parse_progress(line: &str) -> Option<(f64, u64, u64, String, String)> {
    let rest = line.strip_prefix("progress: ")?;
    let (pct, rest) = rest.split_once("% (")?;
    let (counts, rest) = rest.split_once(" realisations), elapsed ")?;
    let (done, total) = counts.split_once('/')?;
    let (elapsed, rest) = rest.split_once(", ETA ")?;
    let (eta, rate) = rest.split_once(", ")?;
    rate.strip_suffix(" realisations/s")?;
    Some((
        pct.parse().ok()?,
        done.parse().ok()?,
        total.parse().ok()?,
        elapsed.to_string(),
        eta.to_string(),
    ))
}

/// A duration as the progress lines write it (`12s`, `3m05s`, `2h07m`, `3d04h`).
fn is_duration(s: &str) -> bool {
    let units = ["s", "m", "h", "d"];
    !s.is_empty()
        && s.split_inclusive(|c: char| c.is_ascii_alphabetic())
            .all(|p| {
                p.len() >= 2
                    && units.iter().any(|u| p.ends_with(u))
                    && p[..p.len() - 1].chars().all(|c| c.is_ascii_digit())
            })
}

#[test]
fn a_batch_log_gets_plain_progress_lines_with_percent_and_eta() {
    let dir = tempdir("messages-progress");
    let out = dir.join("run");
    // stderr is a pipe here, not a terminal: plain lines, one per batch with --progress-every 0
    let o = cli(&[
        "run",
        scenario("noisy_three_neighbour.json").to_str().unwrap(),
        "--set",
        "samples=40",
        "--set",
        "lattice.layers=30",
        "--set",
        "output.profiles=[10]",
        "--threads",
        "1",
        "--no-plots",
        "--progress-every",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, err) = ok(&o);
    let lines: Vec<_> = err.lines().filter(|l| l.starts_with("progress:")).collect();
    // batches of 8 realisations on one thread: 5 lines, the last at 100 %
    assert_eq!(lines.len(), 5, "{err}");
    let mut last = 0;
    for l in &lines {
        let (pct, done, total, elapsed, eta) = parse_progress(l).unwrap_or_else(|| panic!("{l}"));
        assert_eq!(total, 40, "{l}");
        assert!(done > last, "{l}: progress goes forward");
        last = done;
        assert!((pct - 100.0 * done as f64 / 40.0).abs() < 0.051, "{l}");
        assert!(is_duration(&elapsed), "{l}: elapsed {elapsed}");
        assert!(is_duration(&eta), "{l}: ETA {eta}");
    }
    assert!(
        lines[lines.len() - 1].starts_with("progress: 100.0% (40/40"),
        "{err}"
    );
    // no bar, no carriage returns in a log
    assert!(!err.contains('\r'), "{err:?}");
    // the default (30 s) prints only the final line of so short a run
    let o = cli(&[
        "run",
        scenario("noisy_three_neighbour.json").to_str().unwrap(),
        "--set",
        "samples=40",
        "--set",
        "lattice.layers=30",
        "--set",
        "output.profiles=[10]",
        "--no-plots",
        "--out",
        dir.join("default").to_str().unwrap(),
    ]);
    let (_, err) = ok(&o);
    let n = err.lines().filter(|l| l.starts_with("progress:")).count();
    assert_eq!(n, 1, "{err}");
}

#[test]
fn progress_every_is_validated_like_checkpoint_every() {
    for bad in ["nan", "inf", "-1", "1e10", "soon"] {
        let o = cli(&[
            "run",
            scenario("noisy_three_neighbour.json").to_str().unwrap(),
            &format!("--progress-every={bad}"),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--progress-every"), "{bad}: {err}");
    }
}

#[test]
fn the_summary_lists_the_files_written() {
    let dir = tempdir("messages-files");
    let out = dir.join("run");
    let o = cli(&[
        "run",
        scenario("poured_wedge.json").to_str().unwrap(),
        "--set",
        "lattice.layers=60",
        "--set",
        "output.profiles=[10,20,30,40,50]",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (text, _) = ok(&o);
    let line = text
        .lines()
        .find(|l| l.starts_with("files ("))
        .unwrap_or_else(|| panic!("{text}"));
    let written: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        line.starts_with(&format!("files ({}): ", written.len())),
        "{line} vs {written:?}"
    );
    // every file but the profiles beyond the third is named, relative to the output directory
    for f in &written {
        let later_profile = f.starts_with("profile_")
            && !["000010", "000020", "000030"]
                .iter()
                .any(|l| f.starts_with(&format!("profile_{l}.")));
        assert_eq!(line.contains(f.as_str()), !later_profile, "{f} in {line}");
    }
    // the first three of each kind of numbered file are listed, the rest counted
    assert!(line.contains("(5 profile CSVs)"), "{line}");
    assert!(line.contains("(5 profile .npy files)"), "{line}");
    assert!(!line.contains(out.to_str().unwrap()), "{line}");
    // the last line still says where result.json is
    assert!(text.trim_end().ends_with("result.json"), "{text}");
}

#[test]
fn theory_prints_a_summary_and_json_on_request() {
    let s = scenario("noisy_three_neighbour.json");
    let (text, _) = ok(&cli(&["theory", s.to_str().unwrap()]));
    assert!(text.lines().count() <= 12, "{text}");
    assert!(text.len() < 2000, "{text}");
    for needle in [
        "rule three_neighbour",
        "OSL: eta = 0.414214",
        "c0 = 0.643594",
        "2 ray(s)",
        "mean response: growth per layer 1 (stable)",
    ] {
        assert!(text.contains(needle), "{needle} missing: {text}");
    }
    let (json, _) = ok(&cli(&["theory", s.to_str().unwrap(), "--json"]));
    let v: serde_json::Value = serde_json::from_str(&json).expect("--json prints JSON");
    assert_eq!(v["rule"], "three_neighbour");
    let eta = v["osl"]["eta"].as_f64().unwrap();
    assert!(text.contains(&format!("eta = {eta:.6}")), "{text}");
    // a Trollope response: the rays and their shares
    let (text, _) = ok(&cli(&[
        "theory",
        scenario("response_trollope.json").to_str().unwrap(),
    ]));
    assert!(
        text.contains("fz 0.333333") && text.contains("fz 0.666667"),
        "{text}"
    );
}

#[test]
fn each_error_is_said_once() {
    let dir = tempdir("messages-errors");
    let missing = dir.join("nonexistent.json");
    for cmd in ["run", "theory", "validate"] {
        let o = cli(&[cmd, missing.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert_eq!(
            err.matches("No such file or directory").count(),
            1,
            "{cmd}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{cmd}: {err}");
        assert!(err.contains("nonexistent.json"), "{err}");
    }
}

#[test]
fn merge_reports_the_shards_time_and_its_own() {
    let dir = tempdir("messages-merge");
    let s = scenario("noisy_three_neighbour.json");
    let mut shard_seconds = 0.0;
    let mut dirs = Vec::new();
    for k in 0..2 {
        let d = dir.join(format!("s{k}"));
        ok(&cli(&[
            "run",
            s.to_str().unwrap(),
            "--set",
            "samples=20",
            "--set",
            "lattice.layers=30",
            "--set",
            "output.profiles=[10]",
            "--no-plots",
            "--shard",
            &format!("{k}/2"),
            "--out",
            d.to_str().unwrap(),
        ]));
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("result.json")).unwrap()).unwrap();
        shard_seconds += r["timing"]["seconds"].as_f64().unwrap();
        dirs.push(d);
    }
    let out = dir.join("all");
    let mut args = vec!["merge"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    args.extend(["--no-plots", "--out", out.to_str().unwrap()]);
    let (text, _) = ok(&cli(&args));
    let line = text
        .lines()
        .find(|l| l.starts_with("merged 2 shards in "))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        line.contains(&format!("took {shard_seconds:.3} s summed")),
        "{line}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    // serde_json's default float parser may be one ulp off the written value, so the sum of the
    // parsed shard times and the parsed merged time agree to rounding, not bit for bit
    let merged = r["timing"]["seconds"].as_f64().unwrap();
    assert!(
        (merged - shard_seconds).abs() <= 1e-12 * shard_seconds,
        "{merged} vs {shard_seconds}"
    );
    assert!(shard_seconds > 0.0);
}
