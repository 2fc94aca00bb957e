//! Speed against error: run one scenario over a grid of resolutions or sample counts.
//!
//! `forcelattice sweep SCENARIO.json --param lattice.layers=100,200,400,800` runs the scenario once
//! per grid point (the cartesian product of every `--param PATH=V1,V2,...`), timing each run, and
//! writes `sweep.json`, `sweep.csv` and `sweep.svg` (error against wall time, log-log). A
//! deterministic run is timed as the best of three repetitions, an ensemble once.
//!
//! **Error of a run**, first that applies:
//! 1. `continuum_l1`: the run's result.json has a `comparison` section (the continuum comparison)
//!    holding an L1 error: its first numeric field whose name contains `l1`, searched depth first
//!    (`comparison.l1`, `comparison.base.l1_error`, ...).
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

use crate::engine::{propagate, Profile};
use crate::ensemble::{self, EnsembleOptions};
use crate::plot::{line_plot, Axis, LinePlot, Series};
use crate::report::{write_atomic, ResultDoc};
use crate::scenario::Scenario;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    pub fn parse(spec: &str) -> anyhow::Result<Axis1> {
        let (path, vals) = spec
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--param {spec}: expected PATH=V1,V2,..."))?;
        let values: Vec<String> = vals
            .split(',')
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
            .collect();
        if path.trim().is_empty() || values.is_empty() {
            anyhow::bail!("--param {spec}: expected PATH=V1,V2,... with at least one value");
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
    pub error_kind: String,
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

/// The first numeric field whose key contains `l1`, depth first.
fn find_l1(v: &serde_json::Value) -> Option<f64> {
    // the base profile's σzz against the continuum, when the comparison has it
    if let Some(l1) = v.pointer("/base/sigma_zz/l1_rel").and_then(|x| x.as_f64()) {
        return Some(l1);
    }
    let map = v.as_object()?;
    for (k, x) in map {
        if k.to_ascii_lowercase().contains("l1") {
            if let Some(f) = x.as_f64() {
                return Some(f);
            }
        }
    }
    map.values().find_map(find_l1)
}

struct RunOut {
    seconds: f64,
    updates: u64,
    samples: u64,
    doc: serde_json::Value,
    base: Profile,
    fz_total: f64,
    noisy: bool,
}

fn run_one(sc: &Scenario, threads: usize) -> anyhow::Result<RunOut> {
    sc.validate()?;
    if sc.rule.is_noisy() {
        let opts = EnsembleOptions {
            threads,
            ..Default::default()
        };
        let t0 = Instant::now();
        let partial = ensemble::run(sc, &opts, None)?;
        let seconds = t0.elapsed().as_secs_f64();
        let e = ensemble::finish(sc, &partial)?;
        let doc = ResultDoc::from_ensemble(sc, &e, (partial.start, partial.end), seconds, threads);
        Ok(RunOut {
            seconds,
            updates: partial.sums.grain_updates,
            samples: e.samples,
            doc: serde_json::to_value(&doc)?,
            fz_total: e.outcome.total_load.fz,
            base: e.outcome.base,
            noisy: true,
        })
    } else {
        // deterministic runs are quick: the best of a few repetitions (the first also warms up)
        let mut seconds = f64::INFINITY;
        let mut out = None;
        for _ in 0..DETERMINISTIC_REPEATS {
            let t0 = Instant::now();
            let o = propagate(sc)?;
            seconds = seconds.min(t0.elapsed().as_secs_f64());
            out = Some(o);
        }
        let o = out.expect("at least one repetition");
        let doc = ResultDoc::new(sc, &o, seconds, 1);
        Ok(RunOut {
            seconds,
            updates: o.grain_updates,
            samples: 1,
            doc: serde_json::to_value(&doc)?,
            fz_total: o.total_load.fz,
            base: o.base,
            noisy: false,
        })
    }
}

/// Run the sweep: every grid point of `axes` on the scenario file `path` (with `overrides`
/// applied first). Prints one line per run to stderr when `verbose`.
pub fn sweep(
    path: &Path,
    overrides: &[String],
    axes: &[Axis1],
    threads: usize,
    verbose: bool,
) -> anyhow::Result<SweepDoc> {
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
    let mut runs = Vec::new();
    let mut name = String::new();
    for p in &points {
        let mut sets = overrides.to_vec();
        sets.extend(p.iter().map(|(k, v)| format!("{k}={v}")));
        let sc = Scenario::load(path, &sets)?;
        name = sc.name.clone();
        let r = run_one(&sc, threads)?;
        if verbose {
            let what: Vec<String> = p.iter().map(|(k, v)| format!("{k}={v}")).collect();
            eprintln!(
                "{}: {:.4} s, {:.3e} grain updates",
                what.join(" "),
                r.seconds,
                r.updates as f64
            );
        }
        runs.push((sc.lattice.layers(), r));
    }
    let reference = (0..runs.len())
        .max_by_key(|&i| (runs[i].1.updates, i))
        .unwrap_or(0);
    let (rx, ry) = scaled(&runs[reference].1.base, runs[reference].1.fz_total);
    let mut rows = Vec::new();
    for (i, (layers, r)) in runs.iter().enumerate() {
        let (error, kind) = if let Some(l1) = r.doc.get("comparison").and_then(find_l1) {
            (Some(l1), "continuum_l1")
        } else if r.noisy {
            let xmax = r
                .base
                .x
                .iter()
                .fold(0.0f64, |m, x| m.max(x.abs()))
                .max(1e-300);
            let se = r.base.sigma_zz_stderr.as_deref().unwrap_or(&[]);
            let mean = se.iter().sum::<f64>() / se.len().max(1) as f64;
            (
                Some(mean * xmax / r.fz_total.abs().max(1e-300)),
                "mean_stderr",
            )
        } else if i == reference {
            (None, "vs_most_resolved")
        } else {
            let (x, y) = scaled(&r.base, r.fz_total);
            (Some(profile_l1((&x, &y), (&rx, &ry))), "vs_most_resolved")
        };
        rows.push(SweepRow {
            params: points[i].clone(),
            seconds: r.seconds,
            grain_updates: r.updates,
            samples: r.samples,
            layers: *layers,
            error,
            error_kind: kind.to_string(),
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

/// Write `sweep.json`, `sweep.csv` and `sweep.svg` into `dir`.
pub fn write(dir: &Path, doc: &SweepDoc) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let json = dir.join("sweep.json");
    write_atomic(&json, &serde_json::to_vec_pretty(doc)?)?;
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
    let csvp = dir.join("sweep.csv");
    write_atomic(&csvp, csv.as_bytes())?;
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
        let kind = &doc.rows[0].error_kind;
        let ylabel = match kind.as_str() {
            "mean_stderr" => "mean standard error of base σzz (units F/X)",
            "continuum_l1" => "L1 error against the continuum",
            _ => "relative L1 error of the base profile vs the most resolved run",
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
        .with_series(Series::line(kind.clone(), &t, &e))
        .with_series(Series::points(format!("{kind} (runs)"), &t, &e));
        if kind == "mean_stderr" {
            plot = plot.with_series(Series::line("∝ time^(−1/2)", &t, &guide).dashed());
        }
        let svg = dir.join("sweep.svg");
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
    fn finds_an_l1_field_anywhere_in_comparison() {
        let v = serde_json::json!({"base": {"linf": 2.0, "l1_error": 0.25}});
        assert_eq!(find_l1(&v), Some(0.25));
        assert_eq!(find_l1(&serde_json::json!({"x": 1})), None);
    }
}
