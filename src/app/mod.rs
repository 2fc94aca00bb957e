//! The application layer: what `forcelattice run`, `resume`, `merge`, `sweep`, `theory`,
//! `validate` and `rules` do, as library functions taking typed options and returning typed
//! results, so every front end (the command line, a Python module) runs the same pipeline.
//!
//! The pipeline prints nothing: messages come back in the results, and progress goes to the
//! caller's [`Progress`] (a log, a callback, or the [`TerminalBar`] the command line passes in).
//! Every scenario read from a file goes through [`load_scenario`]. [`SweepOptions`] and
//! [`MergeOptions`] are also the command line's flags (they derive `clap::Args`).

mod inspect;
mod merge;
mod preflight;
pub mod probe;
pub mod progress;
mod run;
pub mod run3d;
pub mod sweep;

pub use crate::ensemble::Progress;
pub use inspect::{rules, theory, theory_summary, validate, ValidateOutput};
pub use merge::{check_shard, merge, merge_partials, MergeOptions, Merged};
pub use preflight::{preflight, Preflight};
pub use progress::TerminalBar;
pub use run::{
    check_shard_request, compute, finish, resume, run, write, write_claimed, written_doc,
};
pub use run::{ComputeOptions, Computed};
pub use run::{ResumeOptions, RunOptions, RunOutput};
pub use sweep::{sweep, SweepError, SweepOptions, SweepOutput};

use crate::engine::PropagationError;
use crate::ensemble::EnsembleError;
use crate::io::WriteError;
use crate::limits::LimitsError;
use crate::scenario::{Scenario, ScenarioError, Valid};
use crate::theory::TheoryError;
use std::path::{Path, PathBuf};
use svgplot::PlotError;
use thiserror::Error;

/// Why a command failed. The messages are the command line's.
#[derive(Debug, Error)]
pub enum AppError {
    /// The scenario does not parse or is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The run is larger than the limits (and was not forced).
    #[error(transparent)]
    Limits(#[from] LimitsError),
    /// A deterministic propagation failed.
    #[error(transparent)]
    Propagation(#[from] PropagationError),
    /// An ensemble run, merge or checkpoint failed.
    #[error(transparent)]
    Ensemble(#[from] EnsembleError),
    /// The continuum prediction failed.
    #[error(transparent)]
    Theory(#[from] TheoryError),
    /// A file could not be written (or the output directory is taken).
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The output directory could not be created.
    #[error("creating {}", dir.display())]
    CreateDir {
        /// The output directory.
        dir: PathBuf,
        /// What went wrong.
        #[source]
        source: std::io::Error,
    },
    /// result.json or the CSV tables could not be written into `dir`.
    #[error("writing results to {}", dir.display())]
    WriteResults {
        /// The output directory.
        dir: PathBuf,
        /// What went wrong.
        #[source]
        source: WriteError,
    },
    /// The pictures could not be drawn into `dir`.
    #[error("plotting into {}", dir.display())]
    Plot {
        /// The output directory.
        dir: PathBuf,
        /// What went wrong.
        #[source]
        source: PlotError,
    },
    /// `--shard` is not `K/N` with `0 <= K < N`.
    #[error("--shard {spec}: {why}")]
    Shard {
        /// The argument as given.
        spec: String,
        /// What is wrong with it.
        why: &'static str,
        /// The number that did not parse.
        #[source]
        source: Option<std::num::ParseIntError>,
    },
    /// A document could not be turned into JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// `--shard` given for a deterministic rule.
    #[error(
        "--shard splits the realisations of a noisy rule; this scenario's rule is deterministic"
    )]
    ShardDeterministic,
    /// Nothing to resume in the directory.
    #[error("{} not found: nothing to resume (a finished run removes its checkpoint)", .0.display())]
    NoCheckpoint(PathBuf),
    /// `--resume` given together with a scenario, `--set` or `--shard`.
    #[error("--resume continues the run recorded in {}/{} and writes its results there: give no scenario, --set, --shard or --out with it", .0.display(), crate::io::CHECKPOINT)]
    ResumeConflict(PathBuf),
    /// `--shard K/N` names no realisation (K past the samples).
    #[error("--shard {k}/{n}: shard {k} of {n} holds no realisations of the scenario's {samples} samples; use at most {samples} shards")]
    EmptyShard {
        /// K.
        k: u64,
        /// N.
        n: u64,
        /// The scenario's samples.
        samples: u64,
    },
    /// A failure after a finished ensemble's sums were saved: they are not lost.
    #[error("{source}\nthe ensemble's sums are saved in {}/{}: `forcelattice run --resume {}` finishes from them (with --no-plots if the pictures fail)", dir.display(), crate::io::CHECKPOINT, dir.display())]
    SumsSaved {
        /// The output directory holding checkpoint.json.
        dir: PathBuf,
        /// What failed.
        source: Box<AppError>,
    },
    /// `merge --out` names one of the shards being merged.
    #[error("merge --out {}: that is one of the shard directories being merged; choose another --out", .0.display())]
    MergeIntoInput(PathBuf),
    /// A merge whose shards do not cover every realisation, without `--partial`.
    #[error("cannot merge: the shards cover realisations {covered} of 0..{samples}, missing {missing}; merge the missing shards too, or pass --partial to merge these (the result is marked partial)")]
    Incomplete {
        /// The ranges covered.
        covered: String,
        /// The ranges missing.
        missing: String,
        /// The scenario's samples.
        samples: u64,
    },
    /// A 3D run failed.
    #[error(transparent)]
    Run3d(#[from] crate::three_d::Run3dError),
    /// `run` without a scenario file or `--resume`.
    #[error("run needs a scenario file (or --resume DIR)")]
    NoScenario,
}

/// Where a scenario comes from.
#[derive(Clone, Copy, Debug)]
pub enum ScenarioSource<'a> {
    /// A scenario file (JSON), with `--set PATH=VALUE` overrides applied in order.
    File {
        /// The file.
        path: &'a Path,
        /// The overrides.
        overrides: &'a [String],
    },
    /// The normalised scenario recorded in a partial result or checkpoint.
    Recorded {
        /// The recorded JSON.
        value: &'a serde_json::Value,
        /// Where it was read (for messages).
        origin: &'a str,
    },
}

impl<'a> ScenarioSource<'a> {
    /// A scenario file with `--set` overrides.
    pub fn file(path: &'a Path, overrides: &'a [String]) -> ScenarioSource<'a> {
        ScenarioSource::File { path, overrides }
    }
}

/// Read a scenario and validate it: the one way every entry point (run, resume, merge, sweep,
/// theory, validate) obtains a scenario from a file. Validation runs here, once per run: what
/// comes back is a [`Valid`] scenario, which is what the engine, the ensembles and the theory
/// take.
pub fn load_scenario(source: ScenarioSource<'_>) -> Result<Valid, ScenarioError> {
    let sc = match source {
        ScenarioSource::File { path, overrides } => Scenario::load(path, overrides)?,
        ScenarioSource::Recorded { value, origin } => Scenario::from_value(value.clone(), origin)?,
    };
    sc.validate()
}

/// A partial result or checkpoint is only ever written for a noisy rule: refuse one whose
/// (edited) scenario is deterministic.
fn require_noisy(sc: &Scenario, origin: &str) -> Result<(), EnsembleError> {
    if sc.rule.is_noisy() {
        return Ok(());
    }
    Err(EnsembleError::Inconsistent(format!(
        "{origin}: the recorded scenario's rule is deterministic; partial results belong to noisy rules"
    )))
}

/// Parse `--shard K/N` (`0 <= K < N`).
pub fn parse_shard(spec: &str) -> Result<(u64, u64), AppError> {
    let bad = |why, source| AppError::Shard {
        spec: spec.to_string(),
        why,
        source,
    };
    let (k, n) = spec
        .split_once('/')
        .ok_or_else(|| bad("expected K/N, e.g. 0/4", None))?;
    let k: u64 = k
        .trim()
        .parse()
        .map_err(|e| bad("K is not a number", Some(e)))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|e| bad("N is not a number", Some(e)))?;
    if n == 0 || k >= n {
        return Err(bad("need 0 <= K < N (shards are numbered 0 .. N-1)", None));
    }
    Ok((k, n))
}

/// A scenario name made safe to name one directory: letters, digits, `-`, `_` and `.` are
/// kept, every other character (a path separator, a control character, a space) becomes `_`,
/// leading dots are dropped (no `..`, no hidden directory) and the result is cut to 100
/// characters; `None` when nothing is left.
pub fn sanitise_name(name: &str) -> Option<String> {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let s: String = s.trim_start_matches('.').chars().take(100).collect();
    (!s.is_empty() && s.chars().any(|c| c != '_')).then_some(s)
}

/// The default output directory of a scenario run with `--set` overrides: [`default_dir`]
/// without overrides, else `out/<name>-<hash>` with the first 8 hex digits of the SHA-256 of the
/// overrides (in order), so a run with other overrides never collides with the plain run and
/// the same overrides find their directory again.
pub fn default_dir_for(sc: &Scenario, path: Option<&Path>, overrides: &[String]) -> PathBuf {
    let dir = default_dir(sc, path);
    if overrides.is_empty() {
        return dir;
    }
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for o in overrides {
        h.update(o.as_bytes());
        h.update([0u8]);
    }
    let hash: String = h.finalize()[..4]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let name = dir.file_name().and_then(|n| n.to_str()).unwrap_or("run");
    dir.with_file_name(format!("{name}-{hash}"))
}

/// The default output directory of a scenario: `out/<name>`, the file's stem when unnamed,
/// both passed through [`sanitise_name`] so the directory always lies directly under `out/`.
pub fn default_dir(sc: &Scenario, path: Option<&Path>) -> PathBuf {
    let stem = || {
        path.and_then(|p| p.file_stem())
            .and_then(|s| s.to_str())
            .and_then(sanitise_name)
    };
    let name = sanitise_name(&sc.name)
        .or_else(stem)
        .unwrap_or_else(|| "run".to_string());
    PathBuf::from("out").join(name)
}
