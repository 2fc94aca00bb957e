//! The `forcelattice` command line: builds options and calls the library.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use forcelattice::limits::{bytes, check_cost, estimate};
use forcelattice::propagation::{check_point_loads, propagate};
use forcelattice::report::{write_result, ResultDoc};
use forcelattice::scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Discrete force-transfer lattice models of granular matter.
///
/// Example: forcelattice run scenarios/poured_wedge.json --out out/poured
#[derive(Parser)]
#[command(name = "forcelattice", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write DIR/result.json plus a CSV per profile.
    ///
    /// Example: forcelattice run scenarios/sieved_wedge.json --set lattice.layers=800 --out out/deep
    Run {
        /// Scenario file (JSON).
        scenario: PathBuf,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scenario value by dotted path, JSON syntax: --set rule.k=0.3 (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
        /// Replace an existing result in the output directory.
        #[arg(long)]
        overwrite: bool,
        /// Do not write SVG plots.
        #[arg(long)]
        no_plots: bool,
        /// Run even if the estimated time, memory or output size is above the limits.
        #[arg(long)]
        force: bool,
    },
    /// Check a scenario file without running it.
    ///
    /// Example: forcelattice validate scenarios/poured_wedge.json --set rule.theta_left_deg=40
    Validate {
        /// Scenario file (JSON).
        scenario: PathBuf,
        /// Override a scenario value by dotted path (repeatable).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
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
            force,
        } => {
            let sc = Scenario::load(&scenario, &set)?;
            sc.validate()?;
            if !force {
                check_cost(&sc)?;
            }
            check_point_loads(&sc)?;
            let dir = out.unwrap_or_else(|| {
                let name = if sc.name.is_empty() {
                    scenario
                        .file_stem()
                        .and_then(|s| s.to_str())
                        .unwrap_or("run")
                        .to_string()
                } else {
                    sc.name.clone()
                };
                PathBuf::from("out").join(name)
            });
            if dir.join("result.json").exists() && !overwrite {
                anyhow::bail!(
                    "output directory {} already holds a result.json; pass --overwrite to replace it or choose another --out",
                    dir.display()
                );
            }
            let t0 = Instant::now();
            let outcome = propagate(&sc)?;
            let secs = t0.elapsed().as_secs_f64();
            let doc = ResultDoc::new(&sc, &outcome, secs, 1);
            write_result(&dir, &doc, overwrite)
                .with_context(|| format!("writing results to {}", dir.display()))?;
            if !no_plots {
                forcelattice::pictures::base_plot(&dir, &sc, &outcome)
                    .with_context(|| format!("plotting into {}", dir.display()))?;
            }
            say(&format!(
                "{}wrote {}\n",
                doc.summary(),
                dir.join("result.json").display()
            ));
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
                "{}: valid ({} layers, rule {}); estimated {:.3e} grains, {:.3e} grain updates (~{:.1} s), peak memory {}, output {}\n",
                scenario.display(),
                sc.lattice.layers(),
                serde_json::to_string(&sc.rule)?,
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
