//! The `forcelattice` command line: clap argument types and calls into [`forcelattice::app`].

use anyhow::Result;
use clap::Parser;
use forcelattice::app::{self, AppError, ResumeOptions, RunOptions, ScenarioSource};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Discrete force-transfer lattice models of granular matter: stress propagation in sand piles.
///
/// A scenario file (JSON) names a lattice, a rule and the loads; `run` propagates the forces
/// layer by layer and writes result.json, CSV tables and SVG pictures with the theory overlaid.
#[derive(Parser)]
#[command(name = "forcelattice", version, about, verbatim_doc_comment, after_help = include_str!("cli/after_help.txt"))]
enum Command {
    /// Run a scenario and write DIR/result.json plus CSV tables and SVG plots.
    #[command(verbatim_doc_comment, long_about = include_str!("cli/run.txt"))]
    Run(Run),
    /// Print what the continuum predicts for a scenario (a short summary; --json for the full document), without running the lattice.
    ///
    /// Example: forcelattice theory scenarios/poured_wedge.json --set lattice.layers=800
    Theory {
        /// Scenario file (JSON).
        scenario: PathBuf,
        /// Override a scenario value by dotted path (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Print the full prediction document (JSON: the predicted base profile, rays at every depth, ...) instead of the summary.
        #[arg(long)]
        json: bool,
    },
    /// Check a scenario file without running it.
    ///
    /// Example: forcelattice validate scenarios/poured_wedge.json --set rule.theta_left_deg=40
    Validate {
        /// Scenario file (JSON). Example: scenarios/poured_wedge.json
        scenario: PathBuf,
        /// Override a scenario value by dotted path, JSON syntax (repeatable). Example: --set lattice.layers=800
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// List the rules: their parameters, valid ranges and continuum limits.
    ///
    /// Example: forcelattice rules
    Rules,
    /// Run a scenario over a grid of resolutions or sample counts: speed against error.
    #[command(verbatim_doc_comment, long_about = include_str!("cli/sweep.txt"))]
    Sweep(app::SweepOptions),
    /// Combine the partial results of shards (DIR/partial.json each) into one result.
    ///
    /// Example: forcelattice merge out/s0 out/s1 out/s2 out/s3 --out out/all
    Merge(app::MergeOptions),
}

/// The flags of `forcelattice run`.
#[derive(clap::Args)]
struct Run {
    /// Scenario file (JSON); not needed with --resume. Example: scenarios/sieved_wedge.json
    scenario: Option<PathBuf>,
    /// Output directory (default: out/<scenario name>, or out/<scenario name>-<hash of the --set overrides>). Example: --out out/deep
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
    /// Worker threads for ensembles (0 = all cores). Results do not depend on it. Example: --threads 2
    #[arg(long, default_value_t = 0, value_name = "N")]
    threads: usize,
    /// Run only shard K of N (K = 0 .. N-1): a disjoint range of realisations, written as a partial result for `forcelattice merge`. Example: --shard 3/8
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Continue the interrupted ensemble run whose checkpoint is in DIR (give no scenario, --set or --shard with it). Example: --resume out/long_ensemble
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// Seconds between checkpoints (DIR/checkpoint.json) of an ensemble run, from 0 to 1e9. Example: --checkpoint-every 300
    #[arg(long, default_value = "30", value_name = "SECONDS", value_parser = parse_seconds)]
    checkpoint_every: Duration,
    /// Off a terminal (stderr to a file, e.g. a Slurm log): seconds between plain progress lines of an ensemble run, from 0 to 1e9 (0: every batch). On a terminal a bar is drawn instead. Example: --progress-every 60
    #[arg(long, default_value = "30", value_name = "SECONDS", value_parser = parse_seconds)]
    progress_every: Duration,
    /// Run even if the estimated time, memory or output size is above the limits. Example: --force
    #[arg(long)]
    force: bool,
}

/// `--checkpoint-every`, `--progress-every`: a finite number of seconds in `0..=1e9` (clap reports anything else).
fn parse_seconds(s: &str) -> Result<Duration, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if !(0.0..=1e9).contains(&v) {
        return Err(format!("{s} seconds is not in 0 ..= 1e9"));
    }
    Duration::try_from_secs_f64(v).map_err(|e| e.to_string())
}

fn run(a: Run) -> Result<String> {
    let every = a.checkpoint_every;
    let progress = app::TerminalBar::with_plain_every(a.progress_every);
    if let Some(dir) = a.resume {
        if a.scenario.is_some() || !a.set.is_empty() || a.shard.is_some() || a.out.is_some() {
            return Err(AppError::ResumeConflict(dir).into());
        }
        let opts = ResumeOptions {
            dir,
            threads: a.threads,
            plots: !a.no_plots,
            checkpoint_every: every,
        };
        return Ok(app::resume(&opts, &progress)?.message);
    }
    let scenario = a.scenario.ok_or(AppError::NoScenario)?;
    if let Some(sc) = app::run3d::load_three_d(&scenario, &a.set)? {
        if a.shard.is_some() {
            return Err(AppError::from(forcelattice::three_d::Run3dError::NoShards).into());
        }
        let out = app::run3d::run3d(&sc, Some(&scenario), a.out, a.overwrite, !a.no_plots)?;
        return Ok(out.message);
    }
    let shard = a.shard.as_deref().map(app::parse_shard).transpose()?;
    let (overrides, plots) = (a.set, !a.no_plots);
    let o = RunOptions {
        scenario,
        overrides,
        out: a.out,
        overwrite: a.overwrite,
        plots,
        threads: a.threads,
        shard,
        checkpoint_every: every,
        force: a.force,
    };
    Ok(app::run(&o, &progress)?.message)
}

fn dispatch(command: Command) -> Result<String> {
    Ok(match command {
        Command::Run(a) => run(a)?,
        Command::Theory {
            scenario,
            set,
            json,
        } => {
            let theory = app::theory(ScenarioSource::file(&scenario, &set))?;
            if json {
                format!("{}\n", serde_json::to_string_pretty(&theory)?)
            } else {
                app::theory_summary(&theory)?
            }
        }
        Command::Validate { scenario, set } => {
            if let Some(sc) = app::run3d::load_three_d(&scenario, &set)? {
                return Ok(app::run3d::validate3d(&sc));
            }
            app::validate(ScenarioSource::file(&scenario, &set))?.message
        }
        Command::Rules => app::rules(),
        Command::Sweep(o) => app::sweep(&o, &mut |line| eprintln!("{line}"))?.message,
        Command::Merge(o) => app::merge(&o)?.message,
    })
}

/// An error and its causes, `: `-joined, each said once: a cause whose text its error's
/// message already holds (`cannot read FILE: {source}`) is not repeated.
fn error_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let t = c.to_string();
        if !t.is_empty() && !text.contains(&t) {
            text = format!("{text}: {t}");
        }
        cause = c.source();
    }
    text
}

fn main() -> ExitCode {
    match dispatch(Command::parse()) {
        Ok(text) => {
            // a closed pipe (`forcelattice run ... | head -1`) is not an error worth a panic
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {}", error_text(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}
