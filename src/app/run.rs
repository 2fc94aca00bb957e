//! `run` and `resume`: a scenario through the lattice (one propagation, or an ensemble of noisy
//! realisations), then result.json, the CSV tables and the pictures into an output directory.

use super::{default_dir_for, load_scenario, AppError, ScenarioSource};
use crate::engine::{propagate, Outcome};
use crate::ensemble::{self, EnsembleOptions, Partial, Progress};
use crate::io::{write_file, Intent, OutputClaim, CHECKPOINT, RESULT};
use crate::pictures::{self, ResponseField};
use crate::report::{write_run_files, ResponseTable, ResultDoc};
use crate::scenario::Valid;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What `forcelattice run SCENARIO` does.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Scenario file (JSON).
    pub scenario: PathBuf,
    /// `--set PATH=VALUE` overrides, applied in order.
    pub overrides: Vec<String>,
    /// Output directory (default: `out/<scenario name>`, `out/<scenario name>-<hash>` with
    /// overrides: [`super::default_dir_for`]).
    pub out: Option<PathBuf>,
    /// Replace an existing result.json.
    pub overwrite: bool,
    /// Draw the SVG pictures.
    pub plots: bool,
    /// Worker threads for ensembles (0: all cores).
    pub threads: usize,
    /// Run only shard `K` of `N` of an ensemble (see [`super::parse_shard`]).
    pub shard: Option<(u64, u64)>,
    /// Time between checkpoints of an ensemble run.
    pub checkpoint_every: Duration,
    /// Run even when the estimated cost is above the limits.
    pub force: bool,
}

/// What `forcelattice run --resume DIR` does.
#[derive(Clone, Debug)]
pub struct ResumeOptions {
    /// The output directory holding checkpoint.json.
    pub dir: PathBuf,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Draw the SVG pictures.
    pub plots: bool,
    /// Time between checkpoints.
    pub checkpoint_every: Duration,
}

/// A finished run (or merge) and what it wrote.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// The result document (result.json).
    pub doc: ResultDoc,
    /// The output directory.
    pub dir: PathBuf,
    /// The files written (CSV tables, result.json, pictures, partial.json).
    pub files: Vec<PathBuf>,
    /// The summary for a terminal, ending with the `wrote DIR/result.json` line.
    pub message: String,
}

/// A scenario run in memory: nothing written yet.
#[derive(Clone, Debug)]
pub struct Computed {
    /// The result document.
    pub doc: ResultDoc,
    /// The outcome (for an ensemble: the mean profiles with standard errors).
    pub outcome: Outcome,
    /// The response heat map of a point-load response, when pictures are drawn.
    pub field: Option<ResponseField>,
    /// The ensemble's sums (noisy rules).
    pub partial: Option<Partial>,
    /// The `--set` overrides the scenario was run with, for the pictures' titles (empty
    /// unless the caller sets them).
    pub overrides: Vec<String>,
}

/// How [`compute`] runs a scenario.
#[derive(Clone, Debug, Default)]
pub struct ComputeOptions {
    /// Ensemble settings (threads, shard, checkpoints).
    pub ensemble: EnsembleOptions,
    /// Record what the pictures need (the heat map's layers of a point-load response).
    pub pictures: bool,
    /// Time a deterministic propagation as the best of this many repetitions (at least one).
    pub repeats: usize,
}

/// Run a validated scenario: one propagation, or the ensemble of a noisy rule (continuing
/// `resume` when given). Nothing is written but checkpoints.
pub fn compute(
    sc: &Valid,
    opts: &ComputeOptions,
    resume: Option<Partial>,
    progress: &dyn Progress,
) -> Result<Computed, AppError> {
    if sc.rule.is_noisy() {
        let t0 = Instant::now();
        let partial = ensemble::run_with_progress(sc, &opts.ensemble, resume, progress)?;
        let seconds = t0.elapsed().as_secs_f64();
        // The finished sums are saved before anything that follows them (theory, pictures) can
        // fail: `run --resume DIR` finishes from them.
        let Some((dir, _)) = &opts.ensemble.checkpoint else {
            return finish(sc, partial, seconds, opts.ensemble.threads);
        };
        ensemble::write_checkpoint(dir, &partial)?;
        return finish(sc, partial, seconds, opts.ensemble.threads).map_err(|e| saved(dir, e));
    }
    // With pictures, a point-load response also records the heat map's layers (pictures only:
    // take_field removes them again before result.json is assembled).
    let run_sc = if opts.pictures {
        pictures::recording_scenario(sc)
    } else {
        sc.clone()
    };
    let t0 = Instant::now();
    let mut outcome = propagate(&run_sc)?;
    let mut seconds = t0.elapsed().as_secs_f64();
    for _ in 1..opts.repeats {
        let t0 = Instant::now();
        outcome = propagate(&run_sc)?;
        seconds = seconds.min(t0.elapsed().as_secs_f64());
    }
    let field = pictures::take_field(sc, &mut outcome);
    let doc = ResultDoc::new(sc, &outcome, seconds, 1);
    Ok(Computed {
        doc,
        outcome,
        field,
        partial: None,
        overrides: Vec::new(),
    })
}

/// Means and standard errors of an ensemble's sums, and their result document.
pub fn finish(
    sc: &Valid,
    partial: Partial,
    seconds: f64,
    threads: usize,
) -> Result<Computed, AppError> {
    let e = ensemble::finish(sc, &partial)?;
    let doc = ResultDoc::from_ensemble(sc, &e, (partial.start, partial.end), seconds, threads);
    Ok(Computed {
        doc,
        outcome: e.outcome,
        field: None,
        partial: Some(partial),
        overrides: Vec::new(),
    })
}

/// A failure after an ensemble's sums were saved in `dir/checkpoint.json`: say how to finish.
fn saved(dir: &Path, e: AppError) -> AppError {
    match e {
        e @ AppError::SumsSaved { .. } => e,
        e => AppError::SumsSaved {
            dir: dir.to_path_buf(),
            source: Box::new(e),
        },
    }
}

/// Write a computed run into `dir`, claiming it first (see [`write_claimed`]).
pub fn write(
    sc: &Valid,
    dir: &Path,
    c: Computed,
    overwrite: bool,
    plots: bool,
) -> Result<RunOutput, AppError> {
    let claim = OutputClaim::acquire(dir, Intent::Run { overwrite })?;
    write_claimed(sc, &claim, c, plots)
}

/// Write a computed run into the claimed directory as one transaction: partial.json
/// (ensembles), the CSV tables, result.json and (with `plots`) the pictures go into a staging
/// directory beside it, which then replaces the directory's contents (the old set, a
/// checkpoint) in one step. On any error (a full disk, a picture that cannot be drawn) the
/// staging directory is removed and the directory is left as it was.
pub fn write_claimed(
    sc: &Valid,
    claim: &OutputClaim,
    c: Computed,
    plots: bool,
) -> Result<RunOutput, AppError> {
    let dir = claim.dir();
    let stage = claim.stage()?;
    let mut names = Vec::new();
    if let Some(partial) = &c.partial {
        let path = stage.path().join(ensemble::PARTIAL);
        write_file(&path, &partial.to_json()?)?;
        names.push(path);
    }
    let samples = if c.partial.is_some() && plots {
        c.doc.samples
    } else {
        0
    };
    // the document as written_doc makes it, without copying it (a wide run's arrays)
    let field = written_field(sc, &c, plots);
    let response = field.as_ref().and_then(response_table);
    let mut c = c;
    if let Some(r) = &response {
        c.doc = c.doc.with_response(r);
    }
    names.extend(
        write_run_files(stage.path(), &c.doc, response.as_ref()).map_err(|source| {
            AppError::WriteResults {
                dir: dir.to_path_buf(),
                source,
            }
        })?,
    );
    if plots {
        let info = pictures::EnsembleInfo {
            samples,
            histogram: c.doc.force_histogram.as_ref(),
        };
        let (outcome, field) = (&c.outcome, field.as_ref());
        let drawn =
            pictures::write_pictures_with(stage.path(), sc, outcome, field, info, &c.overrides)
                .map_err(|source| AppError::Plot {
                    dir: dir.to_path_buf(),
                    source,
                })?;
        names.extend(drawn);
    }
    stage.commit()?;
    let files: Vec<PathBuf> = names
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| dir.join(n))
        .collect();
    let message = format!(
        "{}{}wrote {}\n",
        c.doc.summary(),
        files_line(&files),
        dir.join(RESULT).display()
    );
    Ok(RunOutput {
        doc: c.doc,
        dir: dir.to_path_buf(),
        files,
        message,
    })
}

/// The summary's list of the files written (names in the output directory), runs of
/// numbered files (profile_000050.csv, ...) counted rather than listed past the first three.
fn files_line(files: &[PathBuf]) -> String {
    let names: Vec<String> = files
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    // numbered files (one per recorded layer): the first three of each kind are listed
    let kind = |n: &str| -> Option<&'static str> {
        [
            ("profile_", ".csv", "profile CSVs"),
            ("profile_", ".npy", "profile .npy files"),
            ("row_forces_", ".npy", "row-force .npy files"),
        ]
        .into_iter()
        .find(|(p, e, _)| n.starts_with(p) && n.ends_with(e))
        .map(|(_, _, k)| k)
    };
    let mut shown: Vec<String> = Vec::new();
    let mut listed: Vec<(&str, usize)> = Vec::new();
    for n in &names {
        if let Some(k) = kind(n) {
            let count = names.iter().filter(|m| kind(m) == Some(k)).count();
            let seen = match listed.iter_mut().find(|(l, _)| *l == k) {
                Some((_, s)) => {
                    *s += 1;
                    *s
                }
                None => {
                    listed.push((k, 1));
                    1
                }
            };
            if seen > 3 {
                if seen == 4 {
                    shown.push(format!("... ({count} {k})"));
                }
                continue;
            }
        }
        shown.push(n.clone());
    }
    format!("files ({}): {}\n", names.len(), shown.join(", "))
}

/// `--shard K/N` for this scenario: refused for a deterministic rule, and when shard K holds no
/// realisations.
pub fn check_shard_request(sc: &Valid, k: u64, n: u64) -> Result<(), AppError> {
    if !sc.rule.is_noisy() {
        return Err(AppError::ShardDeterministic);
    }
    let (lo, hi) = ensemble::shard_range(sc.samples, k, n);
    if lo == hi {
        return Err(AppError::EmptyShard {
            k,
            n,
            samples: sc.samples,
        });
    }
    Ok(())
}

/// `forcelattice run SCENARIO`: load and check the scenario, run it, write the results.
pub fn run(opts: &RunOptions, progress: &dyn Progress) -> Result<RunOutput, AppError> {
    let sc = load_scenario(ScenarioSource::File {
        path: &opts.scenario,
        overrides: &opts.overrides,
    })?;
    super::preflight(&sc)?.admit(opts.force)?;
    let dir = opts
        .out
        .clone()
        .unwrap_or_else(|| default_dir_for(&sc, Some(&opts.scenario), &opts.overrides));
    if let Some((k, n)) = opts.shard {
        check_shard_request(&sc, k, n)?;
    }
    let claim = OutputClaim::acquire(
        &dir,
        Intent::Run {
            overwrite: opts.overwrite,
        },
    )?;
    let copts = ComputeOptions {
        ensemble: EnsembleOptions {
            threads: opts.threads,
            shard: opts.shard,
            checkpoint: Some((dir.clone(), opts.checkpoint_every)),
        },
        pictures: opts.plots,
        repeats: 1,
    };
    let mut c = compute(&sc, &copts, None, progress)?;
    c.overrides = opts.overrides.clone();
    let noisy = c.partial.is_some();
    write_claimed(&sc, &claim, c, opts.plots).map_err(|e| if noisy { saved(&dir, e) } else { e })
}

/// `forcelattice run --resume DIR`: continue the ensemble recorded in `DIR/checkpoint.json`.
pub fn resume(opts: &ResumeOptions, progress: &dyn Progress) -> Result<RunOutput, AppError> {
    let cp = opts.dir.join(CHECKPOINT);
    if !cp.exists() {
        return Err(AppError::NoCheckpoint(cp));
    }
    let claim = OutputClaim::acquire(&opts.dir, Intent::Resume)?;
    if !cp.exists() {
        // finished by the run that held the lock just before
        return Err(AppError::NoCheckpoint(cp));
    }
    let partial = ensemble::read_partial(&cp)?;
    let origin = cp.display().to_string();
    let sc = load_scenario(ScenarioSource::Recorded {
        value: &partial.scenario,
        origin: &origin,
    })?;
    super::require_noisy(&sc, &origin)?;
    partial.verify(&origin)?;
    // run's checks; the cost was admitted when the run started, the machine's memory is checked
    super::preflight(&sc)?.admit(true)?;
    let copts = ComputeOptions {
        ensemble: EnsembleOptions {
            threads: opts.threads,
            shard: None,
            checkpoint: Some((opts.dir.clone(), opts.checkpoint_every)),
        },
        pictures: opts.plots,
        repeats: 1,
    };
    let c = compute(&sc, &copts, Some(partial), progress)?;
    write_claimed(&sc, &claim, c, opts.plots).map_err(|e| saved(&opts.dir, e))
}

/// The heat map of a point response as a result table (its grid in row-major order).
fn response_table(f: &ResponseField) -> Option<ResponseTable<'_>> {
    Some(ResponseTable {
        z: &f.z,
        x: &f.x,
        sigma_zz: f.sigma_zz.as_slice()?,
    })
}

/// The result document as `run` writes it, and the heat map it draws: with `plots`, a point
/// response's heat map (an ensemble's from the exact mean recursion) is a table of the result,
/// listed in result.json and written with the other tables. A front end's `to_json()` calls
/// this, so its bytes are the CLI's result.json.
pub fn written_doc(sc: &Valid, c: &Computed, plots: bool) -> (ResultDoc, Option<ResponseField>) {
    let field = written_field(sc, c, plots);
    let doc = match field.as_ref().and_then(response_table) {
        Some(r) => c.doc.clone().with_response(&r),
        None => c.doc.clone(),
    };
    (doc, field)
}

/// The response heat map that goes with the written document (see [`written_doc`]).
fn written_field(sc: &Valid, c: &Computed, plots: bool) -> Option<ResponseField> {
    match (&c.partial, plots) {
        (_, false) => None,
        (Some(_), true) => pictures::mean_field(sc),
        (None, true) => c.field.clone(),
    }
}
