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
//!
//! **Quantities.** `--quantity PATH` (repeatable, or comma-separated) records, for every run, the
//! number at a dotted path of its result.json (`base_summary.dip`, `timing.seconds`,
//! `comparison.base.sigma_zz.l1_rel`, `scenario.rule.theta_deg`, ...): checked before any point
//! runs ([`quantity`]), written to sweep.json (`rows[].quantities`) and sweep.csv (one column per
//! path, [`quantity::plain_column`]), and plotted against the first axis (`sweep_COLUMN.svg`,
//! [`plot`]).
//!
//! **Each point's result** (result.json and its CSV tables, no pictures) is kept in a directory
//! of the sweep's output named by its parameter values, `PATH=VALUE` joined by `+`
//! (`lattice.layers=100+rule.theta_deg=30`; characters other than `[A-Za-z0-9._=+-]` as `_`);
//! `rows[].dir` and the `dir` column of sweep.csv name it.

pub mod plot;
pub mod quantity;

use super::run::{compute, ComputeOptions};
use super::{default_dir_for, load_scenario, AppError, ScenarioSource};
use crate::engine::Profile;
use crate::ensemble::EnsembleOptions;
use crate::io::{create_dir, write_file, Intent, OutputClaim, WriteError, SWEEP_CSV, SWEEP_JSON};
use crate::report::{write_result_files, ResultDoc};
use crate::scenario::{ScenarioError, Valid};
use crate::units::Kind;
use quantity::{QKind, Quantity, QuantityError};
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;
use std::path::{Path, PathBuf};
use svgplot::PlotError;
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
    /// A `--quantity` path is not a number of result.json.
    #[error(transparent)]
    Quantity(#[from] QuantityError),
    /// A grid point's results could not be written into its directory.
    #[error("writing the results of grid point {point}: {source}")]
    Point {
        /// The point's directory name.
        point: String,
        /// What failed.
        source: WriteError,
    },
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
    /// The directory, inside the sweep's, holding this point's result.json and CSV tables.
    pub dir: String,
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
    /// The `--quantity` values, by path (`null`: not in this point's result.json).
    pub quantities: Values,
}

/// `--quantity` values by path, written as a JSON object in the order asked, each number as
/// result.json writes it (a count stays an integer).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Values(pub Vec<(String, Option<serde_json::Number>)>);

impl Values {
    /// The value of quantity `i`, as a float (`None`: not in that point's result.json).
    pub fn get(&self, i: usize) -> Option<f64> {
        self.0.get(i)?.1.as_ref()?.as_f64()
    }
}

impl Serialize for Values {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// A recorded quantity, as sweep.json describes it.
#[derive(Clone, Debug, Serialize)]
pub struct QuantityDoc {
    /// The dotted path into result.json.
    pub path: String,
    /// Its column in sweep.csv.
    pub column: String,
    /// Its human name.
    pub name: String,
    /// Its kind (a key of sweep.json's `units`).
    pub kind: &'static str,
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
    /// The `--quantity` paths recorded, in order.
    pub quantities: Vec<QuantityDoc>,
    /// Runs, in grid order.
    pub rows: Vec<SweepRow>,
    /// Index of the most resolved run (the reference of `vs_most_resolved` errors).
    pub reference: usize,
    /// Threads used for ensembles (0: all cores).
    pub threads: usize,
    /// How the error is defined (the module documentation, in short).
    pub error_definition: String,
    /// The unit of each kind and the kind of each column of sweep.csv ([`SweepUnits`]).
    pub units: SweepUnits,
    /// Points whose result.json lacked a `--quantity` number (recorded as `null`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

/// sweep.json's `units` block, laid out like result.json's ([`crate::units`]): each kind's unit,
/// then `tables["sweep.csv"]`, each column's kind, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepUnits {
    /// The columns of sweep.csv and their kinds.
    pub columns: Vec<(String, QKind)>,
}

impl Serialize for SweepUnits {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        struct Cols<'a>(&'a [(String, QKind)]);
        impl Serialize for Cols<'_> {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let mut m = s.serialize_map(Some(self.0.len()))?;
                for (c, k) in self.0 {
                    m.serialize_entry(c, k.name())?;
                }
                m.end()
            }
        }
        struct Tables<'a>(&'a [(String, QKind)]);
        impl Serialize for Tables<'_> {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry(SWEEP_CSV, &Cols(self.0))?;
                m.end()
            }
        }
        let mut m = s.serialize_map(None)?;
        for k in Kind::ALL {
            m.serialize_entry(k.name(), k.unit())?;
        }
        m.serialize_entry("rate", "1 / second")?;
        m.serialize_entry(
            "scenario",
            "the unit the scenario gives the value in (docs/scenario-format.md)",
        )?;
        m.serialize_entry("text", "not a number")?;
        m.serialize_entry("tables", &Tables(&self.columns))?;
        m.end()
    }
}

/// The fixed columns of sweep.csv after the axes, and their kinds.
const FIXED_COLUMNS: [(&str, QKind); 7] = [
    ("layers", QKind::Unit(Kind::Count)),
    ("samples", QKind::Unit(Kind::Count)),
    ("seconds", QKind::Unit(Kind::Time)),
    ("grain_updates", QKind::Unit(Kind::Count)),
    ("updates_per_second", QKind::Rate),
    ("error", QKind::Unit(Kind::Dimensionless)),
    ("error_kind", QKind::Text),
];

/// One column of sweep.csv: its header, kind, and how a row fills it.
enum Col {
    /// Grid axis `i`.
    Axis(usize),
    /// A fixed column (its name).
    Fixed(&'static str),
    /// `--quantity` `i`.
    Quantity(usize),
    /// The point's directory.
    Dir,
}

/// The columns of sweep.csv: the axes (plain names, [`quantity::plain_column`]), the fixed
/// columns (one an axis already names is left out: a `samples` axis is the `samples` column),
/// the quantities (prefixed `result_` when an axis or fixed column has that name), `dir`.
fn columns(
    axes: &[(String, Vec<String>)],
    quantities: &[QuantityDoc],
) -> Vec<(String, QKind, Col)> {
    let mut cols: Vec<(String, QKind, Col)> = Vec::new();
    for (i, (path, _)) in axes.iter().enumerate() {
        let name = quantity::plain_column(path);
        let kind = if path == "samples" || path == "lattice.layers" {
            QKind::Unit(Kind::Count)
        } else if path.ends_with("_deg") {
            QKind::Unit(Kind::Angle)
        } else {
            QKind::Scenario
        };
        if !cols.iter().any(|c| c.0 == name) {
            cols.push((name, kind, Col::Axis(i)));
        }
    }
    for (name, kind) in FIXED_COLUMNS {
        if !cols.iter().any(|c| c.0 == name) {
            cols.push((name.to_string(), kind, Col::Fixed(name)));
        }
    }
    for (i, q) in quantities.iter().enumerate() {
        let name = if cols.iter().any(|c| c.0 == q.column) || q.column == "dir" {
            format!("result_{}", q.column)
        } else {
            q.column.clone()
        };
        let kind = quantity_kind(q);
        cols.push((name, kind, Col::Quantity(i)));
    }
    cols.push(("dir".to_string(), QKind::Text, Col::Dir));
    cols
}

/// The kind of a quantity from its `kind` name.
fn quantity_kind(q: &QuantityDoc) -> QKind {
    Kind::ALL
        .iter()
        .find(|k| k.name() == q.kind)
        .map(|k| QKind::Unit(*k))
        .unwrap_or(match q.kind {
            "rate" => QKind::Rate,
            "text" => QKind::Text,
            _ => QKind::Scenario,
        })
}

/// The directory name of a grid point: `PATH=VALUE` per axis, joined by `+`, characters other
/// than `[A-Za-z0-9._=+-]` as `_`, at most 120 characters (a longer name is cut and ends in its
/// grid index).
pub fn point_dir_name(params: &[(String, String)], index: usize) -> String {
    let raw: Vec<String> = params.iter().map(|(k, v)| format!("{k}={v}")).collect();
    let mut name: String = raw
        .join("+")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if name.is_empty() || name.starts_with('.') {
        name = format!("point{name}");
    }
    if name.chars().count() > 120 {
        name = name.chars().take(100).collect::<String>() + &format!("~{index}");
    }
    name
}

/// Unique directory names for the grid points, in order (a name taken twice, after the
/// replacement of characters, gets `~INDEX`).
fn point_dir_names(points: &[Vec<(String, String)>]) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    let mut names: Vec<String> = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let mut n = point_dir_name(p, i);
        if !seen.insert(n.clone()) {
            n = format!("{n}~{i}");
            seen.insert(n.clone());
        }
        names.push(n);
    }
    names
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

/// What [`run_grid`] runs: the scenario file, its overrides, the axes and the quantities.
#[derive(Clone, Copy, Debug)]
pub struct Grid<'a> {
    /// The scenario file.
    pub path: &'a Path,
    /// `--set` overrides applied to every point before its axis values.
    pub overrides: &'a [String],
    /// The axes (the grid is their cartesian product, first axis slowest).
    pub axes: &'a [Axis1],
    /// `--quantity` paths to record.
    pub quantities: &'a [String],
    /// Worker threads for ensembles (0: all cores).
    pub threads: usize,
}

/// Run the grid: every grid point of `grid.axes` on the scenario file (with the overrides
/// applied first). Every point's scenario and every quantity path are checked before the first
/// point runs. With `points`, each point's result.json and CSV tables are written into its own
/// directory there ([`point_dir_name`]) as it finishes. Tells `log` one line per run.
pub fn run_grid(
    grid: &Grid<'_>,
    points_dir: Option<&Path>,
    log: &mut dyn FnMut(&str),
) -> Result<SweepDoc, SweepError> {
    let Grid {
        path,
        overrides,
        axes,
        threads,
        ..
    } = *grid;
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
    // ... and every quantity path, against the first point's scenario and the catalogue
    let qs = check_quantities(grid.quantities, scenarios.first())?;
    let dirs = point_dir_names(&points);
    let mut runs = Vec::new();
    let mut values = Vec::with_capacity(points.len());
    let mut notes = Vec::new();
    let mut name = String::new();
    for (i, (p, sc)) in points.iter().zip(&scenarios).enumerate() {
        name = sc.name.clone();
        let doc = run_one(sc, threads)?;
        let what: Vec<String> = p.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let what = what.join(" ");
        let v = if qs.is_empty() {
            Vec::new()
        } else {
            let json = serde_json::to_value(&doc).map_err(WriteError::from)?;
            let v: Vec<(String, Option<serde_json::Number>)> = qs
                .iter()
                .map(|q| (q.path.clone(), quantity::number_in(&json, q)))
                .collect();
            for (q, (_, x)) in qs.iter().zip(&v) {
                match x {
                    None if i == 0 => {
                        return Err(quantity::missing_at_first_point(q, &json, &what).into())
                    }
                    None => notes.push(format!(
                        "{what}: result.json holds no number at {} (recorded as null)",
                        q.path
                    )),
                    Some(_) => {}
                }
            }
            v
        };
        if let Some(dir) = points_dir {
            let d = dir.join(&dirs[i]);
            let point = |source| SweepError::Point {
                point: dirs[i].clone(),
                source,
            };
            create_dir(&d).map_err(point)?;
            write_result_files(&d, &doc).map_err(point)?;
        }
        let shown: Vec<String> = v
            .iter()
            .map(|(k, x)| format!("{k} = {}", shown(x.as_ref())))
            .collect();
        log(&format!(
            "{what}: {:.4} s, {:.3e} grain updates{}{}",
            doc.timing.seconds,
            doc.timing.grain_updates as f64,
            if shown.is_empty() { "" } else { "; " },
            shown.join(", ")
        ));
        values.push(Values(v));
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
            dir: dirs[i].clone(),
            quantities: values.get(i).cloned().unwrap_or_default(),
            seconds: r.timing.seconds,
            grain_updates: r.timing.grain_updates,
            samples: r.samples,
            layers: *layers,
            error,
            error_kind: kind,
        });
    }
    let axes: Vec<(String, Vec<String>)> = axes
        .iter()
        .map(|a| (a.path.clone(), a.values.clone()))
        .collect();
    let quantities: Vec<QuantityDoc> = qs
        .iter()
        .map(|q| QuantityDoc {
            path: q.path.clone(),
            column: q.column.clone(),
            name: q.name.clone(),
            kind: q.kind.name(),
        })
        .collect();
    let units = SweepUnits {
        columns: columns(&axes, &quantities)
            .into_iter()
            .map(|(n, k, _)| (n, k))
            .collect(),
    };
    Ok(SweepDoc {
        forcelattice_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario_file: path.display().to_string(),
        name,
        axes,
        quantities,
        units,
        notes,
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

/// The `--quantity` paths (each may be a comma-separated list), checked and without repeats.
fn check_quantities(paths: &[String], first: Option<&Valid>) -> Result<Vec<Quantity>, SweepError> {
    let Some(sc) = first else {
        return Ok(Vec::new());
    };
    let scv = sc.to_value();
    let resv = serde_json::to_value(sc.resolved()).map_err(WriteError::from)?;
    let mut out: Vec<Quantity> = Vec::new();
    for p in paths.iter().flat_map(|p| p.split(',')).map(str::trim) {
        if p.is_empty() || out.iter().any(|q| q.path == p) {
            continue;
        }
        out.push(quantity::check(p, &scv, &resv)?);
    }
    Ok(out)
}

/// What `forcelattice sweep` does (its flags, as clap parses them).
#[derive(Clone, Debug, clap::Args)]
pub struct SweepOptions {
    /// Scenario file (JSON). Example: scenarios/poured_wedge.json
    pub scenario: PathBuf,
    /// A grid axis: dotted path and comma-separated values (repeatable: the grid is the cartesian product). Example: --param lattice.layers=100,200,400
    #[arg(long = "param", value_name = "PATH=V1,V2,...", required = true)]
    pub params: Vec<String>,
    /// A number of result.json to record for every run, by dotted path (repeatable, or comma-separated). Example: --quantity base_summary.dip
    #[arg(long = "quantity", value_name = "PATH")]
    pub quantities: Vec<String>,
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
    /// The files written: sweep.json, sweep.csv, the plots (with two or more drawable points),
    /// then each grid point's directory.
    pub files: Vec<PathBuf>,
    /// One line per run and the files written, for a terminal.
    pub message: String,
}

/// `forcelattice sweep`: run the grid, keeping each point's results in its own directory, and
/// write sweep.json, sweep.csv and the plots. Tells `log` one line per run as it finishes.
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
    // the points' results go into the staging directory as they finish
    let stage = claim.stage()?;
    let grid = Grid {
        path: &opts.scenario,
        overrides: &opts.overrides,
        axes: &axes,
        quantities: &opts.quantities,
        threads: opts.threads,
    };
    let doc = run_grid(&grid, Some(stage.path()), log)?;
    let mut message = String::new();
    for r in &doc.rows {
        let p: Vec<String> = r.params.iter().map(|(k, v)| format!("{k}={v}")).collect();
        message += &format!(
            "{:40} {:>10.3e} s {:>11.3e} updates  error {}",
            p.join(" "),
            r.seconds,
            r.grain_updates as f64,
            r.error
                .map(|e| format!("{e:.3e} ({})", r.error_kind))
                .unwrap_or_else(|| "(reference)".into())
        );
        for (k, v) in &r.quantities.0 {
            message += &format!("  {k} {}", shown(v.as_ref()));
        }
        message.push('\n');
    }
    for n in &doc.notes {
        message += &format!("warning: {n}\n");
    }
    let mut files: Vec<PathBuf> = write(stage.path(), &doc)?
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| dir.join(n))
        .collect();
    stage.commit()?;
    for f in &files {
        message += &format!("wrote {}\n", f.display());
    }
    message += &format!(
        "wrote {} point directories ({}/{}, ...), each with its result.json\n",
        doc.rows.len(),
        dir.display(),
        doc.rows.first().map_or("", |r| r.dir.as_str())
    );
    files.extend(doc.rows.iter().map(|r| dir.join(&r.dir)));
    Ok(SweepOutput {
        doc,
        files,
        message,
    })
}

/// A recorded number for a terminal: an integer as it is, a float to seven digits, `none`.
fn shown(v: Option<&serde_json::Number>) -> String {
    match v {
        None => "none".into(),
        Some(n) if n.is_f64() => n.as_f64().map_or(n.to_string(), |x| format!("{x:.6e}")),
        Some(n) => n.to_string(),
    }
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
fn csv_field(v: &str) -> String {
    if v.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", v.replace('"', "\"\""))
    } else {
        v.to_string()
    }
}

/// sweep.csv: a plain header row (no units: sweep.json's `units.tables["sweep.csv"]` names each
/// column's kind), then one row per run.
pub fn csv(doc: &SweepDoc) -> String {
    use crate::units::csv_number;
    let cols = columns(&doc.axes, &doc.quantities);
    let mut out = cols
        .iter()
        .map(|c| c.0.as_str())
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for r in &doc.rows {
        let fields: Vec<String> = cols
            .iter()
            .map(|(_, _, c)| match c {
                Col::Axis(i) => r.params.get(*i).map_or(String::new(), |p| csv_field(&p.1)),
                Col::Fixed(name) => match *name {
                    "layers" => r.layers.to_string(),
                    "samples" => r.samples.to_string(),
                    "seconds" => csv_number(r.seconds).to_string(),
                    "grain_updates" => r.grain_updates.to_string(),
                    "updates_per_second" => {
                        csv_number(r.grain_updates as f64 / r.seconds.max(1e-12)).to_string()
                    }
                    "error" => r.error.map_or(String::new(), |e| csv_number(e).to_string()),
                    _ => r.error_kind.to_string(),
                },
                Col::Quantity(i) => r
                    .quantities
                    .0
                    .get(*i)
                    .and_then(|(_, v)| v.as_ref())
                    .map_or(String::new(), |v| v.to_string()),
                Col::Dir => csv_field(&r.dir),
            })
            .collect();
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

/// Write `sweep.json`, `sweep.csv` and the plots ([`plot::write_plots`]) into the (staging)
/// directory `dir`; `sweep` then moves them into place as one transaction.
pub fn write(dir: &Path, doc: &SweepDoc) -> Result<Vec<PathBuf>, SweepError> {
    let json = dir.join(SWEEP_JSON);
    write_file(
        &json,
        &serde_json::to_vec_pretty(doc).map_err(WriteError::from)?,
    )?;
    let csvp = dir.join(SWEEP_CSV);
    write_file(&csvp, csv(doc).as_bytes())?;
    let mut out = vec![json, csvp];
    out.extend(plot::write_plots(dir, doc)?);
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
