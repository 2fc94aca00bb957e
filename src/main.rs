//! The `forcelattice` command line: builds options and calls the library.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use forcelattice::engine::{check_point_loads, propagate};
use forcelattice::ensemble::{self, EnsembleOptions, Partial, CHECKPOINT, PARTIAL};
use forcelattice::limits::{bytes, check_cost, estimate};
use forcelattice::pictures;
use forcelattice::report::{write_atomic, write_result, ResultDoc};
use forcelattice::scenario::Scenario;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Discrete force-transfer lattice models of granular matter: stress propagation in sand piles.
///
/// A scenario file (JSON) names a lattice, a rule and the loads; `run` propagates the forces
/// layer by layer and writes result.json, CSV tables and SVG pictures with the theory overlaid.
#[derive(Parser)]
#[command(
    name = "forcelattice",
    version,
    about,
    verbatim_doc_comment,
    after_help = "Examples:
  forcelattice run scenarios/poured_wedge.json            # the pressure dip: out/poured_wedge/base.svg
  forcelattice run scenarios/response_trollope.json       # three rays: out/response_trollope/response.svg
  forcelattice rules                                      # every rule, its parameters and continuum limit
  forcelattice validate scenarios/sieved_wedge.json --set lattice.layers=800

Run `forcelattice help <command>` for each command's flags."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write DIR/result.json plus CSV tables and SVG plots.
    ///
    /// Writes result.json, base.csv, profile_NNNNNN.csv per requested profile, and the pictures
    /// base.svg (base profile with the continuum solution), profiles.svg, response.svg and
    /// response_sigma_zz.csv (point-load responses: heat map with the predicted rays) and
    /// force_histogram.svg/.csv (when requested).
    ///
    /// Noisy rules (a parameter given as a distribution) run `samples` realisations in parallel
    /// and report means with standard errors; a progress bar is shown on a terminal.
    ///
    /// Examples:
    ///   forcelattice run scenarios/sieved_wedge.json --set lattice.layers=800 --out out/deep
    ///   forcelattice run scenarios/noisy_three_neighbour.json --threads 2 --shard 0/4 --out out/s0
    ///   forcelattice run --resume out/long_ensemble
    #[command(verbatim_doc_comment)]
    Run {
        /// Scenario file (JSON); not needed with --resume. Example: scenarios/sieved_wedge.json
        scenario: Option<PathBuf>,
        /// Output directory (default: out/<scenario name>). Example: --out out/deep
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Override a scenario value by dotted path, JSON syntax: --set rule.k=0.3 (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Replace an existing result.json (and its CSV and SVG files) in the output directory.
        #[arg(long)]
        overwrite: bool,
        /// Do not write SVG plots (result.json and the CSV tables are still written).
        #[arg(long)]
        no_plots: bool,
        /// Worker threads for ensembles (0 = all cores). Results do not depend on it.
        /// Example: --threads 2
        #[arg(long, default_value_t = 0, value_name = "N")]
        threads: usize,
        /// Run only shard K of N (K = 0 .. N-1): a disjoint range of realisations, written as a
        /// partial result for `forcelattice merge`. Example: --shard 3/8
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Continue the interrupted ensemble run whose checkpoint is in DIR (give no scenario,
        /// --set or --shard with it). Example: --resume out/long_ensemble
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
        /// Seconds between checkpoints (DIR/checkpoint.json) of an ensemble run.
        /// Example: --checkpoint-every 300
        #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
        checkpoint_every: f64,
        /// Run even if the estimated time, memory or output size is above the limits.
        /// Example: --force
        #[arg(long)]
        force: bool,
    },
    /// Print the continuum predictions for a scenario (JSON), without running the lattice.
    ///
    /// Example: forcelattice theory scenarios/poured_wedge.json --set lattice.layers=800
    Theory {
        /// Scenario file (JSON).
        scenario: PathBuf,
        /// Override a scenario value by dotted path (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Check a scenario file without running it.
    ///
    /// Example: forcelattice validate scenarios/poured_wedge.json --set rule.theta_left_deg=40
    Validate {
        /// Scenario file (JSON). Example: scenarios/poured_wedge.json
        scenario: PathBuf,
        /// Override a scenario value by dotted path, JSON syntax (repeatable).
        /// Example: --set lattice.layers=800
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// List the rules: their parameters, valid ranges and continuum limits.
    ///
    /// Example: forcelattice rules
    Rules,
    /// Run a scenario over a grid of resolutions or sample counts: speed against error.
    ///
    /// Writes DIR/sweep.json, sweep.csv and sweep.svg (error against wall time, log-log). The
    /// error is the continuum L1 error when result.json has a `comparison` section, the mean
    /// standard error of the base profile for noisy rules, else the L1 distance of the scaled base
    /// profile to the most resolved run (see the module docs of forcelattice::sweep).
    ///
    /// Examples:
    ///   forcelattice sweep scenarios/poured_wedge.json --param lattice.layers=50,100,200,400,800
    ///   forcelattice sweep scenarios/noisy_three_neighbour.json --param samples=50,100,200,400
    #[command(verbatim_doc_comment)]
    Sweep {
        /// Scenario file (JSON). Example: scenarios/poured_wedge.json
        scenario: PathBuf,
        /// A grid axis: dotted path and comma-separated values (repeatable: the grid is the
        /// cartesian product). Example: --param lattice.layers=100,200,400
        #[arg(long = "param", value_name = "PATH=V1,V2,...", required = true)]
        param: Vec<String>,
        /// Override a scenario value for every run (repeatable). Example: --set output.profiles=[]
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Output directory (default: out/<scenario name>_sweep). Example: --out out/sweep
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads for ensembles (default: all cores). Example: --threads 2
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Combine the partial results of shards (DIR/partial.json each) into one result.
    ///
    /// Example: forcelattice merge out/s0 out/s1 out/s2 out/s3 --out out/all
    Merge {
        /// Shard output directories, each holding a partial.json. Example: out/s0 out/s1
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory of the merged result. Example: --out out/all
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Replace an existing result.json in the output directory.
        #[arg(long)]
        overwrite: bool,
        /// Do not write SVG plots (result.json and the CSV tables are still written).
        #[arg(long)]
        no_plots: bool,
    },
}

fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let (k, n) = s
        .split_once('/')
        .with_context(|| format!("--shard {s}: expected K/N, e.g. 0/4"))?;
    let k: u64 = k
        .trim()
        .parse()
        .with_context(|| format!("--shard {s}: K is not a number"))?;
    let n: u64 = n
        .trim()
        .parse()
        .with_context(|| format!("--shard {s}: N is not a number"))?;
    if n == 0 || k >= n {
        bail!("--shard {s}: need 0 <= K < N (shards are numbered 0 .. N-1)");
    }
    Ok((k, n))
}

fn default_dir(sc: &Scenario, path: Option<&Path>) -> PathBuf {
    let name = if sc.name.is_empty() {
        path.and_then(|p| p.file_stem())
            .and_then(|s| s.to_str())
            .unwrap_or("run")
            .to_string()
    } else {
        sc.name.clone()
    };
    PathBuf::from("out").join(name)
}

fn finish_ensemble(
    sc: &Scenario,
    dir: &Path,
    partial: &Partial,
    seconds: f64,
    threads: usize,
    overwrite: bool,
    no_plots: bool,
) -> Result<()> {
    let e = ensemble::finish(sc, partial)?;
    let doc = ResultDoc::from_ensemble(sc, &e, (partial.start, partial.end), seconds, threads);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(&dir.join(PARTIAL), &serde_json::to_vec(partial)?)?;
    write_result(dir, &doc, overwrite)
        .with_context(|| format!("writing results to {}", dir.display()))?;
    if !no_plots {
        let info = pictures::EnsembleInfo {
            samples: e.samples,
            histogram: doc.force_histogram.as_ref(),
        };
        let field = pictures::mean_field(sc);
        pictures::write_pictures(dir, sc, &e.outcome, field.as_ref(), info)
            .with_context(|| format!("plotting into {}", dir.display()))?;
    }
    let _ = std::fs::remove_file(dir.join(CHECKPOINT));
    say(&format!(
        "{}wrote {}\n",
        doc.summary(),
        dir.join("result.json").display()
    ));
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn run_command(
    scenario: Option<PathBuf>,
    out: Option<PathBuf>,
    set: Vec<String>,
    overwrite: bool,
    no_plots: bool,
    threads: usize,
    shard: Option<String>,
    resume: Option<PathBuf>,
    checkpoint_every: f64,
    force: bool,
) -> Result<()> {
    let every = Duration::from_secs_f64(checkpoint_every.max(0.0));
    if let Some(dir) = resume {
        if scenario.is_some() || !set.is_empty() || shard.is_some() {
            bail!("--resume continues the run recorded in {}/{CHECKPOINT}: give no scenario, --set or --shard with it", dir.display());
        }
        let cp = dir.join(CHECKPOINT);
        if !cp.exists() {
            bail!(
                "{} not found: nothing to resume (a finished run removes its checkpoint)",
                cp.display()
            );
        }
        let partial = ensemble::read_partial(&cp)?;
        let sc = Scenario::from_value(partial.scenario.clone(), &cp.display().to_string())?;
        let t0 = Instant::now();
        let opts = EnsembleOptions {
            threads,
            shard: None,
            checkpoint: Some((dir.clone(), every)),
            progress: std::io::stderr().is_terminal(),
        };
        let partial = ensemble::run(&sc, &opts, Some(partial))?;
        return finish_ensemble(
            &sc,
            &dir,
            &partial,
            t0.elapsed().as_secs_f64(),
            threads,
            true,
            no_plots,
        );
    }
    let Some(path) = scenario else {
        bail!("run needs a scenario file (or --resume DIR)");
    };
    let sc = Scenario::load(&path, &set)?;
    sc.validate()?;
    if !force {
        check_cost(&sc)?;
    }
    check_point_loads(&sc)?;
    let dir = out.unwrap_or_else(|| default_dir(&sc, Some(&path)));
    if dir.join("result.json").exists() && !overwrite {
        bail!(
            "output directory {} already holds a result.json; pass --overwrite to replace it or choose another --out",
            dir.display()
        );
    }
    let shard = shard.as_deref().map(parse_shard).transpose()?;
    if sc.rule.is_noisy() {
        let t0 = Instant::now();
        let opts = EnsembleOptions {
            threads,
            shard,
            checkpoint: Some((dir.clone(), every)),
            progress: std::io::stderr().is_terminal(),
        };
        let partial = ensemble::run(&sc, &opts, None)?;
        return finish_ensemble(
            &sc,
            &dir,
            &partial,
            t0.elapsed().as_secs_f64(),
            threads,
            overwrite,
            no_plots,
        );
    }
    if shard.is_some() {
        bail!("--shard splits the realisations of a noisy rule; this scenario's rule is deterministic");
    }
    // With plots, a point-load response also records the heat map's layers (pictures only:
    // take_field removes them again before result.json is written).
    let run_sc = if no_plots {
        sc.clone()
    } else {
        pictures::recording_scenario(&sc)
    };
    let t0 = Instant::now();
    let mut outcome = propagate(&run_sc)?;
    let secs = t0.elapsed().as_secs_f64();
    let field = pictures::take_field(&sc, &mut outcome);
    let doc = ResultDoc::new(&sc, &outcome, secs, 1);
    write_result(&dir, &doc, overwrite)
        .with_context(|| format!("writing results to {}", dir.display()))?;
    if !no_plots {
        pictures::write_pictures(&dir, &sc, &outcome, field.as_ref(), Default::default())
            .with_context(|| format!("plotting into {}", dir.display()))?;
    }
    say(&format!(
        "{}wrote {}\n",
        doc.summary(),
        dir.join("result.json").display()
    ));
    Ok(())
}

fn run() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            scenario,
            out,
            set,
            overwrite,
            no_plots,
            threads,
            shard,
            resume,
            checkpoint_every,
            force,
        } => run_command(
            scenario,
            out,
            set,
            overwrite,
            no_plots,
            threads,
            shard,
            resume,
            checkpoint_every,
            force,
        ),
        Command::Theory { scenario, set } => {
            let sc = Scenario::load(&scenario, &set)?;
            sc.validate()?;
            let xs = forcelattice::theory::lattice_sites(&sc, sc.lattice.layers());
            let th = forcelattice::theory::predict(&sc, &xs)?;
            println!("{}", serde_json::to_string_pretty(&th)?);
            Ok(())
        }
        Command::Rules => {
            print!("{}", forcelattice::catalog::rules_text());
            Ok(())
        }
        Command::Sweep {
            scenario,
            param,
            set,
            out,
            threads,
        } => {
            let axes = param
                .iter()
                .map(|p| forcelattice::sweep::Axis1::parse(p))
                .collect::<Result<Vec<_>>>()?;
            let sc = Scenario::load(&scenario, &set)?;
            sc.validate()?;
            let dir = out.unwrap_or_else(|| {
                let d = default_dir(&sc, Some(&scenario));
                let name = d.file_name().and_then(|n| n.to_str()).unwrap_or("run");
                d.with_file_name(format!("{name}_sweep"))
            });
            let doc = forcelattice::sweep::sweep(&scenario, &set, &axes, threads, true)?;
            let mut text = String::new();
            for r in &doc.rows {
                let p: Vec<String> = r.params.iter().map(|(k, v)| format!("{k}={v}")).collect();
                text += &format!(
                    "{:40} {:>10.3e} s {:>11.3e} updates  error {}\n",
                    p.join(" "),
                    r.seconds,
                    r.grain_updates as f64,
                    r.error
                        .map(|e| format!("{e:.3e} ({})", r.error_kind))
                        .unwrap_or_else(|| "(reference)".into())
                );
            }
            for f in forcelattice::sweep::write(&dir, &doc)? {
                text += &format!("wrote {}\n", f.display());
            }
            say(&text);
            Ok(())
        }
        Command::Validate { scenario, set } => {
            let sc = Scenario::load(&scenario, &set)?;
            sc.validate()?;
            let cost = check_cost(&sc);
            if cost.is_ok() {
                check_point_loads(&sc)?;
            }
            let e = estimate(&sc);
            say(&format!(
                "{}: valid ({} layers, rule {}{}); estimated {:.3e} grains, {:.3e} grain updates (~{:.1} s), peak memory {}, output {}\n",
                scenario.display(),
                sc.lattice.layers(),
                serde_json::to_string(&sc.rule)?,
                if sc.rule.is_noisy() {
                    format!(", {} realisations", sc.samples)
                } else {
                    String::new()
                },
                e.grains,
                e.grain_updates,
                e.seconds,
                bytes(e.memory_bytes),
                bytes(e.output_bytes)
            ));
            if let Err(e) = cost {
                say(&format!(
                    "note: `run` would refuse it without --force: {e}\n"
                ));
            }
            Ok(())
        }
        Command::Merge {
            dirs,
            out,
            overwrite,
            no_plots,
        } => {
            let parts = dirs
                .iter()
                .map(|d| ensemble::read_partial(&d.join(PARTIAL)))
                .collect::<Result<Vec<_>, _>>()?;
            let merged = ensemble::merge(&parts)?;
            let sc = Scenario::from_value(merged.scenario.clone(), "merged partial results")?;
            if out.join("result.json").exists() && !overwrite {
                bail!(
                    "output directory {} already holds a result.json; pass --overwrite to replace it",
                    out.display()
                );
            }
            finish_ensemble(&sc, &out, &merged, 0.0, 0, overwrite, no_plots)
        }
    }
}

/// Print to stdout; a closed pipe (`forcelattice run ... | head -1`) is not an error worth a panic.
fn say(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
