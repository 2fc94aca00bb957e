//! Speed against error: run one scenario over a grid of resolutions or sample counts.
//!
//! `forcelattice sweep SCENARIO.json --param lattice.layers=100,200,400,800` runs the scenario once
//! per grid point (the cartesian product of every `--param PATH=V1,V2,...`), timing each run, and
//! writes `sweep.json`, `sweep.csv` and `sweep.svg` (error against wall time, log-log). A
//! deterministic run is timed as the best of three repetitions, an ensemble once.
//!
//! **Error of a run**, first that applies:
//! 1. `continuum_l1`: the run's result compares the base profile with the continuum: the
//!    relative L1 error of its σzz, `comparison.base.sigma_zz.l1_rel` in result.json.
//! 2. `mean_stderr`: a noisy rule (an ensemble): the mean, over the base sites, of the standard
//!    error of the mean base σzz, in the scaled units below. It falls as 1/√samples: the error bar
//!    of the answer.
//! 3. `vs_most_resolved`: the relative L1 distance of the scaled base profile to that of the most
//!    resolved run (the one with the most grain updates), both linearly interpolated onto a common
//!    grid of 401 points of x̃: `Σ|σ̃ − σ̃_ref| / Σ|σ̃_ref|`. The reference run's own error is 0
//!    and is left out of the plot.
//!
//! **Scaled base profile**: `x̃ = x / X` with `X` the largest |x| of a base site (the half-width
//! χh of a wedge), and `σ̃ = σzz · X / F`, with `F` the total vertical load. For a wedge of unit
//! ρg (`F = χh²`) this is `σzz / (ρ g h)`, the weak radial stress-field scaling, so profiles of
//! piles of different heights are compared on one grid.

use super::run::{compute, ComputeOptions};
use super::{default_dir_for, load_scenario, AppError, ScenarioSource};
use crate::engine::Profile;
use crate::ensemble::EnsembleOptions;
use crate::io::{write_file, Intent, OutputClaim, WriteError, SWEEP_CSV, SWEEP_JSON, SWEEP_SVG};
use crate::report::ResultDoc;
use crate::scenario::{ScenarioError, Valid};
use serde::Serialize;
use std::path::{Path, PathBuf};
use svgplot::{line_plot, Axis, LinePlot, PlotError, Series};
use thiserror::Error;

/// Why a sweep failed.
#[derive(Debug, Error)]
pub enum SweepError {
    /// A `--param` axis is not `PATH=V1,V2,...`.
    #[error("--param {spec}: {why}")]
    Param {
        /// The argument as given.
        spec: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// A grid point's scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A run of the grid failed.
    #[error(transparent)]
    Run(#[from] AppError),
    /// A sweep file could not be written.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The sweep's plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Which error a sweep row reports (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// The relative L1 error of the base σzz against the continuum.
    ContinuumL1,
    /// The mean standard error of an ensemble's base σzz, in units of F/X.
    MeanStderr,
    /// The relative L1 distance of the scaled base profile to the most resolved run's.
    VsMostResolved,
}

impl ErrorKind {
    /// The name used in sweep.json and sweep.csv.
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::ContinuumL1 => "continuum_l1",
            ErrorKind::MeanStderr => "mean_stderr",
            ErrorKind::VsMostResolved => "vs_most_resolved",
        }
    }
}

impl std::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One `--param PATH=V1,V2,...` axis of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis1 {
    /// Dotted scenario path, e.g. `lattice.layers`.
    pub path: String,
    /// Values, as JSON text.
    pub values: Vec<String>,
}

impl Axis1 {
    /// Parse `PATH=V1,V2,...`.
    pub fn parse(spec: &str) -> Result<Axis1, SweepError> {
        let bad = |why| SweepError::Param {
            spec: spec.to_string(),
            why,
        };
        let (path, vals) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected PATH=V1,V2,..."))?;
        let values: Vec<String> = vals
            .split(',')
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
            .collect();
        if path.trim().is_empty() || values.is_empty() {
            return Err(bad("expected PATH=V1,V2,... with at least one value"));
        }
        Ok(Axis1 {
            path: path.trim().to_string(),
            values,
        })
    }
}

/// One run of the sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// The grid point: `(path, value)` per axis.
    pub params: Vec<(String, String)>,
    /// Wall time of the propagation (best of [`DETERMINISTIC_REPEATS`]) or of the ensemble, seconds.
    pub seconds: f64,
    /// Grain updates performed.
    pub grain_updates: u64,
    /// Realisations (1 for a deterministic rule).
    pub samples: u64,
    /// Layers of the lattice.
    pub layers: usize,
    /// The error (see the module documentation); `None` for the reference run itself.
    pub error: Option<f64>,
    /// Which error: `continuum_l1`, `mean_stderr` or `vs_most_resolved`.
    pub error_kind: ErrorKind,
}

/// The sweep table.
#[derive(Clone, Debug, Serialize)]
pub struct SweepDoc {
    /// forcelattice version.
    pub forcelattice_version: String,
    /// Scenario file.
    pub scenario_file: String,
    /// Scenario name.
    pub name: String,
    /// Grid axes: `(path, values)`.
    pub axes: Vec<(String, Vec<String>)>,
    /// Runs, in grid order.
    pub rows: Vec<SweepRow>,
    /// Index of the most resolved run (the reference of `vs_most_resolved` errors).
    pub reference: usize,
    /// Threads used for ensembles (0: all cores).
    pub threads: usize,
    /// How the error is defined (the module documentation, in short).
    pub error_definition: String,
}

const GRID: usize = 401;
/// Deterministic runs are timed as the best of this many repetitions.
pub const DETERMINISTIC_REPEATS: usize = 3;

/// The scaled base profile `(x̃, σ̃)`.
fn scaled(base: &Profile, fz_total: f64) -> (Vec<f64>, Vec<f64>) {
    let xmax = base.x.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let xmax = if xmax > 0.0 { xmax } else { 1.0 };
    let f = if fz_total.abs() > 0.0 {
        fz_total.abs()
    } else {
        1.0
    };
    (
        base.x.iter().map(|x| x / xmax).collect(),
        base.sigma_zz.iter().map(|s| s * xmax / f).collect(),
    )
}

/// Linear interpolation of `(xs, ys)` (xs ascending) at `x`, clamped at the ends.
fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[xs.len() - 1] {
        return ys[ys.len() - 1];
    }
    let j = xs.partition_point(|&v| v <= x);
    let (x0, x1) = (xs[j - 1], xs[j]);
    let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
    ys[j - 1] + t * (ys[j] - ys[j - 1])
}

/// Relative L1 distance of two scaled profiles on a common grid over their common x̃ range.
pub fn profile_l1(a: (&[f64], &[f64]), reference: (&[f64], &[f64])) -> f64 {
    if a.0.is_empty() || reference.0.is_empty() {
        return f64::NAN;
    }
    let lo = a.0[0].max(reference.0[0]);
    let hi = a.0[a.0.len() - 1].min(reference.0[reference.0.len() - 1]);
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..GRID {
        let x = lo + (hi - lo) * k as f64 / (GRID - 1) as f64;
        let r = interp(reference.0, reference.1, x);
        num += (interp(a.0, a.1, x) - r).abs();
        den += r.abs();
    }
    if den > 0.0 {
        num / den
    } else {
        num
    }
}

/// The continuum L1 error of a run: the relative L1 error of the base σzz against the
/// continuum (`comparison.base.sigma_zz.l1_rel`), when the run has one.
fn continuum_l1(doc: &ResultDoc) -> Option<f64> {
    let base = doc.comparison.as_ref()?.base.as_ref()?;
    Some(base.sigma_zz.l1_rel).filter(|v| v.is_finite())
}

/// Largest number of grid points a sweep runs (each is loaded and checked before the first runs).
pub const MAX_GRID_POINTS: usize = 100_000;

/// One timed run of the grid: a deterministic run as the best of [`DETERMINISTIC_REPEATS`], an
/// ensemble once.
fn run_one(sc: &Valid, threads: usize) -> Result<ResultDoc, AppError> {
    let opts = ComputeOptions {
        ensemble: EnsembleOptions {
            threads,
            ..Default::default()
        },
        pictures: false,
        repeats: DETERMINISTIC_REPEATS,
    };
    Ok(compute(sc, &opts, None, &())?.doc)
}

/// Run the grid: every grid point of `axes` on the scenario file `path` (with `overrides`
/// applied first). Tells `log` one line per run.
pub fn run_grid(
    path: &Path,
    overrides: &[String],
    axes: &[Axis1],
    threads: usize,
    log: &mut dyn FnMut(&str),
) -> Result<SweepDoc, SweepError> {
    // a grid too large to hold is refused before it is built (the axes come from the command
    // line: two axes of 10⁵ values would be 10¹⁰ points)
    let size = axes
        .iter()
        .fold(1usize, |n, a| n.saturating_mul(a.values.len()));
    if size > MAX_GRID_POINTS {
        return Err(SweepError::Param {
            spec: axes
                .iter()
                .map(|a| format!("{} ({} values)", a.path, a.values.len()))
                .collect::<Vec<_>>()
                .join(" × "),
            why: "the grid has more than 100000 points (MAX_GRID_POINTS); sweep fewer values",
        });
    }
    // the cartesian product, first axis slowest
    let mut points: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for a in axes {
        let mut next = Vec::new();
        for p in &points {
            for v in &a.values {
                let mut q = p.clone();
                q.push((a.path.clone(), v.clone()));
                next.push(q);
            }
        }
        points = next;
    }
    // Every grid point is loaded and passes run's checks (cost included) before any runs.
    let mut scenarios = Vec::with_capacity(points.len());
    for p in &points {
        let mut sets = overrides.to_vec();
        sets.extend(p.iter().map(|(k, v)| format!("{k}={v}")));
        let sc = load_scenario(ScenarioSource::File {
            path,
            overrides: &sets,
        })?;
        super::preflight(&sc)
            .map_err(AppError::from)
            .and_then(|pf| pf.admit(false))?;
        scenarios.push(sc);
    }
    let mut runs = Vec::new();
    let mut name = String::new();
    for (p, sc) in points.iter().zip(&scenarios) {
        name = sc.name.clone();
        let doc = run_one(sc, threads)?;
        let what: Vec<String> = p.iter().map(|(k, v)| format!("{k}={v}")).collect();
        log(&format!(
            "{}: {:.4} s, {:.3e} grain updates",
            what.join(" "),
            doc.timing.seconds,
            doc.timing.grain_updates as f64
        ));
        runs.push((sc.lattice.layers(), sc.rule.is_noisy(), doc));
    }
    let updates = |i: usize| runs[i].2.timing.grain_updates;
    let reference = (0..runs.len())
        .max_by_key(|&i| (updates(i), i))
        .unwrap_or(0);
    let (rx, ry) = match runs.get(reference) {
        Some((_, _, r)) => scaled(&r.base, r.total_load.fz),
        None => (Vec::new(), Vec::new()),
    };
    let mut rows = Vec::new();
    for (i, (layers, noisy, r)) in runs.iter().enumerate() {
        let fz_total = r.total_load.fz;
        let (error, kind) = if let Some(l1) = continuum_l1(r) {
            (Some(l1), ErrorKind::ContinuumL1)
        } else if *noisy {
            let xmax = r
                .base
                .x
                .iter()
                .fold(0.0f64, |m, x| m.max(x.abs()))
                .max(1e-300);
            let se = r.base.sigma_zz_stderr.as_deref().unwrap_or(&[]);
            let mean = se.iter().sum::<f64>() / se.len().max(1) as f64;
            (
                Some(mean * xmax / fz_total.abs().max(1e-300)),
                ErrorKind::MeanStderr,
            )
        } else if i == reference {
            (None, ErrorKind::VsMostResolved)
        } else {
            let (x, y) = scaled(&r.base, fz_total);
            (
                Some(profile_l1((&x, &y), (&rx, &ry))),
                ErrorKind::VsMostResolved,
            )
        };
        rows.push(SweepRow {
            params: points[i].clone(),
            seconds: r.timing.seconds,
            grain_updates: r.timing.grain_updates,
            samples: r.samples,
            layers: *layers,
            error,
            error_kind: kind,
        });
    }
    Ok(SweepDoc {
        forcelattice_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario_file: path.display().to_string(),
        name,
        axes: axes
            .iter()
            .map(|a| (a.path.clone(), a.values.clone()))
            .collect(),
        rows,
        reference,
        threads,
        error_definition: "continuum_l1: result.comparison's L1 error; mean_stderr (ensembles): \
            mean standard error of the base sigma_zz in units of F/X; vs_most_resolved: relative \
            L1 distance of the base profile sigma_zz*X/F against x/X to the run with the most \
            grain updates (X = largest |x| of the base, F = total vertical load)"
            .to_string(),
    })
}

/// What `forcelattice sweep` does (its flags, as clap parses them).
#[derive(Clone, Debug, clap::Args)]
pub struct SweepOptions {
    /// Scenario file (JSON). Example: scenarios/poured_wedge.json
    pub scenario: PathBuf,
    /// A grid axis: dotted path and comma-separated values (repeatable: the grid is the cartesian product). Example: --param lattice.layers=100,200,400
    #[arg(long = "param", value_name = "PATH=V1,V2,...", required = true)]
    pub params: Vec<String>,
    /// Override a scenario value for every run (repeatable). Example: --set output.profiles=[]
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub overrides: Vec<String>,
    /// Output directory (default: `out/<scenario name>_sweep`).
    #[arg(
        long,
        help = "Output directory (default: out/<scenario name>_sweep). Example: --out out/sweep"
    )]
    pub out: Option<PathBuf>,
    /// Worker threads for ensembles (default: all cores). Example: --threads 2
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Replace an existing sweep.json (and its CSV and SVG files) in the output directory.
    #[arg(long)]
    pub overwrite: bool,
}

/// A finished sweep and what it wrote.
#[derive(Clone, Debug)]
pub struct SweepOutput {
    /// The sweep table.
    pub doc: SweepDoc,
    /// The files written (sweep.json, sweep.csv and, with two or more errors, sweep.svg).
    pub files: Vec<PathBuf>,
    /// One line per run and the files written, for a terminal.
    pub message: String,
}

/// `forcelattice sweep`: run the grid, write sweep.json, sweep.csv and sweep.svg. Tells `log`
/// one line per run as it finishes.
pub fn sweep(opts: &SweepOptions, log: &mut dyn FnMut(&str)) -> Result<SweepOutput, SweepError> {
    let axes = opts
        .params
        .iter()
        .map(|p| Axis1::parse(p))
        .collect::<Result<Vec<_>, _>>()?;
    let sc = load_scenario(ScenarioSource::File {
        path: &opts.scenario,
        overrides: &opts.overrides,
    })?;
    let dir = opts.out.clone().unwrap_or_else(|| {
        let d = default_dir_for(&sc, Some(&opts.scenario), &opts.overrides);
        let name = d.file_name().and_then(|n| n.to_str()).unwrap_or("run");
        d.with_file_name(format!("{name}_sweep"))
    });
    // claimed before the grid runs: a taken or occupied directory fails at once
    let claim = OutputClaim::acquire(
        &dir,
        Intent::Sweep {
            overwrite: opts.overwrite,
        },
    )?;
    let doc = run_grid(&opts.scenario, &opts.overrides, &axes, opts.threads, log)?;
    let mut message = String::new();
    for r in &doc.rows {
        let p: Vec<String> = r.params.iter().map(|(k, v)| format!("{k}={v}")).collect();
        message += &format!(
            "{:40} {:>10.3e} s {:>11.3e} updates  error {}\n",
            p.join(" "),
            r.seconds,
            r.grain_updates as f64,
            r.error
                .map(|e| format!("{e:.3e} ({})", r.error_kind))
                .unwrap_or_else(|| "(reference)".into())
        );
    }
    let stage = claim.stage()?;
    let files: Vec<PathBuf> = write(stage.path(), &doc)?
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| dir.join(n))
        .collect();
    stage.commit()?;
    for f in &files {
        message += &format!("wrote {}\n", f.display());
    }
    Ok(SweepOutput {
        doc,
        files,
        message,
    })
}

/// Write `sweep.json`, `sweep.csv` and `sweep.svg` into the (staging) directory `dir`; `sweep`
/// then moves them into place as one transaction.
pub fn write(dir: &Path, doc: &SweepDoc) -> Result<Vec<PathBuf>, SweepError> {
    let json = dir.join(SWEEP_JSON);
    write_file(
        &json,
        &serde_json::to_vec_pretty(doc).map_err(WriteError::from)?,
    )?;
    let mut csv = String::new();
    for (k, _) in &doc.axes {
        csv.push_str(k);
        csv.push(',');
    }
    csv.push_str("layers,samples,seconds,grain_updates,updates_per_second,error,error_kind\n");
    for r in &doc.rows {
        for (_, v) in &r.params {
            csv.push_str(&v.replace(',', ";"));
            csv.push(',');
        }
        let e = r.error.map(|e| format!("{e:e}")).unwrap_or_default();
        csv.push_str(&format!(
            "{},{},{:.6},{},{:.4e},{},{}\n",
            r.layers,
            r.samples,
            r.seconds,
            r.grain_updates,
            r.grain_updates as f64 / r.seconds.max(1e-12),
            e,
            r.error_kind
        ));
    }
    let csvp = dir.join(SWEEP_CSV);
    write_file(&csvp, csv.as_bytes())?;
    let mut out = vec![json, csvp];
    let pts: Vec<(f64, f64)> = doc
        .rows
        .iter()
        .filter_map(|r| r.error.map(|e| (r.seconds, e)))
        .filter(|(t, e)| *t > 0.0 && *e > 0.0 && e.is_finite())
        .collect();
    if pts.len() >= 2 {
        let t: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let e: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let kind = doc.rows[0].error_kind;
        let ylabel = match kind {
            ErrorKind::MeanStderr => "mean standard error of base σzz (units F/X)",
            ErrorKind::ContinuumL1 => "L1 error against the continuum",
            ErrorKind::VsMostResolved => {
                "relative L1 error of the base profile vs the most resolved run"
            }
        };
        let axes: Vec<&str> = doc.axes.iter().map(|a| a.0.as_str()).collect();
        // the Monte Carlo law: error ∝ 1/√samples ∝ 1/√time, through the longest run
        let last = pts.len() - 1;
        let guide: Vec<f64> = t.iter().map(|ti| e[last] * (t[last] / ti).sqrt()).collect();
        let mut plot = LinePlot::new(
            format!("{}: error against time ({})", doc.name, axes.join(", ")),
            Axis::new("wall time").with_unit("s").logarithmic(),
            Axis::new(ylabel).logarithmic(),
        )
        .with_series(Series::line(kind.name(), &t, &e))
        .with_series(Series::points(format!("{kind} (runs)"), &t, &e));
        if kind == ErrorKind::MeanStderr {
            plot = plot.with_series(Series::line("∝ time^(−1/2)", &t, &guide).dashed());
        }
        let svg = dir.join(SWEEP_SVG);
        line_plot(&svg, &plot)?;
        out.push(svg);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_param_axes() {
        let a = Axis1::parse("lattice.layers=100, 200,400").unwrap();
        assert_eq!(a.path, "lattice.layers");
        assert_eq!(a.values, ["100", "200", "400"]);
        assert!(Axis1::parse("lattice.layers").is_err());
        assert!(Axis1::parse("=1,2").is_err());
    }

    #[test]
    fn l1_of_identical_profiles_is_zero_and_scales() {
        let x = [-1.0, 0.0, 1.0];
        let y = [0.0, 1.0, 0.0];
        assert_eq!(profile_l1((&x, &y), (&x, &y)), 0.0);
        let y2 = [0.0, 1.1, 0.0];
        let e = profile_l1((&x, &y2), (&x, &y));
        assert!((e - 0.1).abs() < 1e-12, "{e}");
    }

    #[test]
    fn error_kinds_keep_their_names() {
        for k in [
            ErrorKind::ContinuumL1,
            ErrorKind::MeanStderr,
            ErrorKind::VsMostResolved,
        ] {
            assert_eq!(serde_json::to_value(k).unwrap(), k.name());
        }
    }
}
