//! Monte Carlo ensembles of noisy packings: reproducible, parallel, mergeable, resumable.
//!
//! Realisation `i` of a run with seed `s` draws every random rule parameter from the generator
//! [`crate::rng::block_stream`]`(s, i)`, in a fixed order (layer by layer, the right part before the left,
//! grain by grain), so a realisation is a pure function of `(scenario, i)`.
//!
//! **Exact, order-independent statistics.** Per-site sums of forces and squared forces are kept
//! as 128-bit fixed-point integers (each value rounded once to a multiple of `2^-shift`, the shift
//! chosen from the scenario's total load and sample count so nothing can overflow). Integer addition
//! is associative, so the sums, and hence the means and standard errors, are bit-identical for any
//! thread count, any split into shards (`--shard K/N` + `merge`) and any interruption (`--resume`).
//! The rounding is below 1e-20 of the total load for every realistic run.
//!
//! Files: [`exact`] (fixed-point quantisation), [`sums`] (the accumulated sums), `recorder` (one
//! realisation recorded into a worker's sums), [`checkpoint`] (partial results on disk, shards, merging),
//! [`outcome`] (means and standard errors), `plan` (the noisy kernels and one realisation); this
//! file holds the options, the errors and the run loop.

pub mod checkpoint;
pub mod exact;
mod exact_json;
pub mod outcome;
mod plan;
mod recorder;
pub mod sums;

pub use checkpoint::{
    merge, merge_ranges, read_partial, shard_range, write_checkpoint, Partial, CHECKPOINT, PARTIAL,
};
pub use exact::{Exact, MomentScales, Scales};
pub use outcome::{finish, mean_force, EnsembleOutcome};
pub use sums::{EnsembleSums, HistogramCounts, ProfileSums};

use crate::engine::{EnginePool, Outcome, PropagationError};
use crate::io::WriteError;
use crate::lattice::Domain;
use crate::rules::NoisyPlan;
use crate::scenario::{Scenario, ScenarioError, Valid};
use plan::{noisy_plan, realisation};
use recorder::{recording_scenario, Recorder};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use sums::recorded_layers;
use thiserror::Error;

/// Errors of ensemble runs.
#[derive(Debug, Error)]
pub enum EnsembleError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A realisation failed.
    #[error("realisation {index}: {source}")]
    Realisation {
        /// Realisation index.
        index: u64,
        /// What went wrong.
        source: PropagationError,
    },
    /// A force exceeded the range of the exact accumulator (a sign of runaway tension).
    #[error("realisation {index}: a site force {value:e} exceeds the exact accumulator's range ±{bound:e} (64 × total load); the packing is wildly tensile")]
    Range {
        /// Realisation index.
        index: u64,
        /// The value.
        value: f64,
        /// The bound.
        bound: f64,
    },
    /// Partial results cannot be combined.
    #[error("cannot merge: {0}")]
    Merge(String),
    /// A checkpoint or partial file is unreadable.
    #[error("cannot read {path}: {reason}")]
    Read {
        /// File.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A partial result or checkpoint does not fit its scenario (an edited or foreign file).
    #[error("{0}")]
    Inconsistent(String),
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The thread pool could not be built.
    #[error("cannot start {0} threads")]
    Threads(usize),
    /// The front end asked the run to stop ([`crate::interrupt`]: Ctrl-C in Python).
    #[error(
        "interrupted after {done} of {total} realisations: the run was stopped before it finished"
    )]
    Interrupted {
        /// Realisations accumulated when it stopped.
        done: u64,
        /// Realisations of the run.
        total: u64,
    },
}

/// How to run an ensemble.
#[derive(Clone, Debug, Default)]
pub struct EnsembleOptions {
    /// Worker threads (0: rayon's default).
    pub threads: usize,
    /// Run only the K-th (0-based) of N disjoint realisation ranges.
    pub shard: Option<(u64, u64)>,
    /// Write `checkpoint.json` into this directory at least this often.
    pub checkpoint: Option<(PathBuf, Duration)>,
}

/// Told how far an ensemble run has come (a terminal progress bar, a log line, a Python
/// callback). Called from the thread that called [`run_with_progress`], once per batch.
pub trait Progress {
    /// The run covers `len` realisations, `done` of which are already accumulated (a resume).
    fn start(&self, len: u64, done: u64) {
        let _ = (len, done);
    }
    /// `done` of the run's realisations are accumulated.
    fn advance(&self, done: u64) {
        let _ = done;
    }
    /// The run has finished every realisation (not called when it stops at an error).
    fn finish(&self) {}
}

/// No progress reports.
impl Progress for () {}

/// What every realisation of a scenario shares: the scenario actually propagated, its domain and
/// the prepared noisy kernels.
struct Prepared {
    rec_sc: Valid,
    domain: Domain,
    plan: NoisyPlan,
}

/// What the sums need from realisation 0 (the site grids and the total load are the same in
/// every realisation): the empty sums of that layout and the recorder.
struct Setup {
    probe: Outcome,
    empty: EnsembleSums,
    recorder: Recorder,
}

/// Prepare the realisations of `sc`.
fn prepare(sc: &Valid) -> Result<Prepared, EnsembleError> {
    let rec_sc = recording_scenario(sc);
    let domain = Domain::new(&rec_sc);
    let plan = noisy_plan(sc)?;
    Ok(Prepared {
        rec_sc,
        domain,
        plan,
    })
}

/// Realisation 0 of `sc` (run by [`run`], and kept for [`finish`] in the same process: a pure
/// function of the scenario, so the memo changes nothing but the time).
fn probe(sc: &Valid, p: &Prepared, pool: &mut EnginePool) -> Result<Outcome, EnsembleError> {
    let key = sc.to_value().to_string();
    if let Some((k, o)) = PROBE.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
        if *k == key {
            return Ok(o.clone());
        }
    }
    let o = realisation(&p.rec_sc, &p.domain, &p.plan, 0, pool).map_err(|e| {
        EnsembleError::Realisation {
            index: 0,
            source: e,
        }
    })?;
    remember_probe(sc, o.clone());
    Ok(o)
}

/// The last probe: the scenario (as JSON text) and its realisation 0.
static PROBE: std::sync::Mutex<Option<(String, Outcome)>> = std::sync::Mutex::new(None);

fn remember_probe(sc: &Valid, o: Outcome) {
    *PROBE.lock().unwrap_or_else(|e| e.into_inner()) = Some((sc.to_value().to_string(), o));
}

/// The layout of the sums, from realisation 0.
fn setup(sc: &Valid, probe: Outcome) -> Result<Setup, EnsembleError> {
    let total = probe.total_load.fx.hypot(probe.total_load.fz);
    let scales = Scales::new(total, sc.samples);
    let layers = recorded_layers(sc);
    let sites = layers
        .iter()
        .map(|&l| {
            recorder::profile_at(&probe, l)
                .map(|p| p.x.len())
                .ok_or_else(|| {
                    EnsembleError::Inconsistent(format!(
                        "realisation 0 records no profile at layer {l}"
                    ))
                })
        })
        .collect::<Result<Vec<usize>, _>>()?;
    let moment_scales = response_centre(sc).map(|centre| {
        let xmax = std::iter::once(&probe.base)
            .chain(&probe.profiles)
            .flat_map(|p| p.x.iter())
            .fold(0.0f64, |m, x| m.max((x - centre).abs()));
        MomentScales::new(
            total,
            xmax,
            sc.samples,
            centre,
            crate::mean_response::is_scalar(sc),
        )
    });
    let recorder = Recorder {
        layers,
        hist: sc.output.force_histogram.clone(),
        scales,
        moments: moment_scales,
    };
    Ok(Setup {
        empty: EnsembleSums::empty(sc, scales, &sites, moment_scales),
        probe,
        recorder,
    })
}

/// Realisation 0 and the layout of the sums (for [`finish`] and [`merge`]).
fn setup_of(sc: &Valid) -> Result<Setup, EnsembleError> {
    let p = prepare(sc)?;
    let o = probe(sc, &p, &mut EnginePool::default())?;
    setup(sc, o)
}

/// `f` over `ix`, in order (on `pool`'s threads with the `parallel` feature).
#[cfg(feature = "parallel")]
fn map_indices<T: Send>(
    pool: &rayon::ThreadPool,
    ix: &[u64],
    f: &(dyn Fn(u64) -> T + Sync),
) -> Vec<T> {
    use rayon::prelude::*;
    pool.install(|| ix.par_iter().map(|&i| f(i)).collect())
}

/// Run realisations `start..end` (all of them unless sharded), continuing `resume` if given.
pub fn run(
    sc: &Valid,
    opts: &EnsembleOptions,
    resume: Option<Partial>,
) -> Result<Partial, EnsembleError> {
    run_with_progress(sc, opts, resume, &())
}

/// [`run`], telling `progress` how far it has come.
///
/// Each worker thread keeps its row buffers and kernels from one realisation to the next
/// ([`EnginePool`]); realisation `i` still draws from `(seed, i)` alone, and the sums are exact
/// integers added in index order, so the result is bit-identical for any thread count.
/// Realisation 0 (the probe, which fixes the layout of the sums) runs alongside the first
/// realisations of the run, one per thread.
pub fn run_with_progress(
    sc: &Valid,
    opts: &EnsembleOptions,
    resume: Option<Partial>,
    progress: &dyn Progress,
) -> Result<Partial, EnsembleError> {
    let prepared = prepare(sc)?;
    let (start, end) = match opts.shard {
        Some((k, n)) => shard_range(sc.samples, k, n),
        None => (0, sc.samples),
    };
    let threads = if opts.threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    } else {
        opts.threads
    };
    #[cfg(feature = "parallel")]
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|_| EnsembleError::Threads(threads))?;
    // the row buffers and kernels of finished realisations, for the next (one set per
    // realisation under way: none is locked while it runs, so a worker that takes up another
    // realisation while it waits inside a wide layer takes a set of its own)
    let pools: std::sync::Mutex<Vec<EnginePool>> = std::sync::Mutex::new(Vec::new());
    let realise = |i: u64| -> Result<Outcome, EnsembleError> {
        let taken = pools.lock().unwrap_or_else(|e| e.into_inner()).pop();
        let mut p = taken.unwrap_or_default();
        let Prepared {
            rec_sc,
            domain,
            plan,
        } = &prepared;
        let r = realisation(rec_sc, domain, plan, i, &mut p);
        pools.lock().unwrap_or_else(|e| e.into_inner()).push(p);
        r.map_err(|e| EnsembleError::Realisation {
            index: i,
            source: e,
        })
    };
    // the first wave: the probe (realisation 0) and the first realisations of the run, one per
    // thread
    let first_todo = resume.as_ref().map_or(start, |p| p.done);
    let wave: Vec<u64> = std::iter::once(0)
        .chain((first_todo..end).filter(|&i| i != 0))
        .take(threads.max(1))
        .collect();
    #[cfg(feature = "parallel")]
    let mut outs = map_indices(&pool, &wave, &realise).into_iter();
    #[cfg(not(feature = "parallel"))]
    let mut outs = wave
        .iter()
        .map(|&i| realise(i))
        .collect::<Vec<_>>()
        .into_iter();
    let probe = match outs.next() {
        Some(o) => o?,
        None => realise(0)?,
    };
    // realisations of the first wave waiting for their batch (a failed one runs again there,
    // so its error comes in index order)
    let mut ready: Vec<(u64, Outcome)> = wave
        .iter()
        .copied()
        .skip(1)
        .zip(outs)
        .filter_map(|(i, o)| o.ok().map(|o| (i, o)))
        .collect();
    let Setup {
        empty,
        recorder,
        probe,
    } = setup(sc, probe)?;
    let template = empty.zeros_like();
    let mut partial = match resume {
        Some(p) => {
            p.check_fits(&empty, sc.samples)?;
            p
        }
        None => Partial {
            forcelattice_version: env!("CARGO_PKG_VERSION").to_string(),
            scenario: sc.to_value(),
            start,
            end,
            done: start,
            sums: empty,
            ranges: None,
            scenario_sha256: String::new(),
            sums_sha256: String::new(),
        },
    };
    progress.start(partial.end - partial.start, partial.done - partial.start);
    let mut last_checkpoint = Instant::now();
    let batch = (8 * threads).max(8) as u64;
    // each worker records its realisations straight into sums of its own (kept from batch to
    // batch), merged into the run's after each batch: integer sums, so the order of the
    // additions changes no bit
    let worker_sums: std::sync::Mutex<Vec<EnsembleSums>> = std::sync::Mutex::new(Vec::new());
    while partial.done < partial.end {
        let lo = partial.done;
        let hi = (lo + batch).min(partial.end);
        let one = |i: u64| -> Result<(), EnsembleError> {
            let fresh;
            let o = if i == 0 {
                &probe
            } else if let Some((_, o)) = ready.iter().find(|(j, _)| *j == i) {
                o
            } else {
                fresh = realise(i)?;
                &fresh
            };
            // a worker's sums (several when a worker steals a realisation while it waits)
            let taken = worker_sums.lock().unwrap_or_else(|e| e.into_inner()).pop();
            let mut sums = taken.unwrap_or_else(|| template.zeros_like());
            let r = recorder.record(i, o, &mut sums);
            worker_sums
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(sums);
            r
        };
        let ix: Vec<u64> = (lo..hi).collect();
        #[cfg(feature = "parallel")]
        let recorded = map_indices(&pool, &ix, &one);
        #[cfg(not(feature = "parallel"))]
        let recorded: Vec<Result<(), EnsembleError>> = ix.iter().map(|&i| one(i)).collect();
        // the first error in index order
        recorded.into_iter().collect::<Result<Vec<()>, _>>()?;
        for s in worker_sums
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter_mut()
        {
            if s.count > 0 {
                partial.sums.merge(s)?;
                s.clear();
            }
        }
        ready.retain(|(j, _)| *j >= hi);
        partial.done = hi;
        progress.advance(hi - partial.start);
        if partial.done < partial.end && crate::interrupt::requested() {
            return Err(EnsembleError::Interrupted {
                done: partial.done - partial.start,
                total: partial.end - partial.start,
            });
        }
        if let Some((dir, every)) = &opts.checkpoint {
            if partial.done < partial.end && last_checkpoint.elapsed() >= *every {
                write_checkpoint(dir, &partial)?;
                last_checkpoint = Instant::now();
            }
        }
    }
    progress.finish();
    remember_probe(sc, probe);
    Ok(partial)
}

/// For a point-load response (weightless grains, no overload, one point load): the load's x.
pub fn response_centre(sc: &Scenario) -> Option<f64> {
    sc.load
        .is_point_response()
        .then(|| sc.load.point_loads[0].x)
}
