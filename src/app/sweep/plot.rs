//! The sweep's pictures: `sweep.svg`, the error of each run against its wall time (log-log), and
//! `sweep_COLUMN.svg` for each `--quantity`, the quantity against the first axis.
//!
//! A grid of two or more axes is drawn as one series per value of the other axes (`theta_deg =
//! 30`, ...), each through one axis's values in order, so no line zigzags between rows of the
//! grid. `sweep.svg` runs its series along the cost axis ([`cost_axis`]: the first axis along
//! which every series' grain updates grow, `lattice.layers` or `samples`, else the first axis)
//! and labels each point by its value there; the title says which parameter that is. A quantity plot puts the first axis on x when all its values are
//! numbers (logarithmic when they are positive and span a factor of 16 or more), else the runs in
//! grid order, labelled by their value. Axes carry the quantity's human name and unit.

use super::quantity::QKind;
use super::{ErrorKind, SweepDoc, SweepError};
use crate::io::SWEEP_SVG;
use std::path::{Path, PathBuf};
use svgplot::{line_plot, Axis, LinePlot, Series};

/// The last segment of a dotted path (`rule.theta_deg` → `theta_deg`).
fn short(path: &str) -> &str {
    path.rsplit('.').next().unwrap_or(path)
}

/// The rows of `doc` grouped by the values of every axis but axis `run`, in the order the groups
/// first appear; each group's rows in grid order (so in the order of axis `run`). The name of a
/// group is `NAME = VALUE, ...` (`None` for a one-axis grid).
pub fn groups(doc: &SweepDoc, run: usize) -> Vec<(Option<String>, Vec<usize>)> {
    let mut out: Vec<(Params, Vec<usize>)> = Vec::new();
    for (i, r) in doc.rows.iter().enumerate() {
        let key: Params = r
            .params
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != run)
            .map(|(_, p)| p.clone())
            .collect();
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, rows)) => rows.push(i),
            None => out.push((key, vec![i])),
        }
    }
    out.into_iter()
        .map(|(k, rows)| {
            let name = (!k.is_empty()).then(|| {
                k.iter()
                    .map(|(p, v)| format!("{} = {v}", short(p)))
                    .collect::<Vec<_>>()
                    .join(", ")
            });
            (name, rows)
        })
        .collect()
}

/// A grid point's `(path, value)` pairs.
type Params = Vec<(String, String)>;

/// One series' data: x, y and the point labels.
type Data = (Vec<f64>, Vec<f64>, Vec<String>);

/// Draw `sweep.svg` and one `sweep_COLUMN.svg` per quantity into `dir`; a picture with fewer
/// than two drawable points is left out.
pub fn write_plots(dir: &Path, doc: &SweepDoc) -> Result<Vec<PathBuf>, SweepError> {
    let mut out = Vec::new();
    if let Some(p) = error_plot(dir, doc)? {
        out.push(p);
    }
    for i in 0..doc.quantities.len() {
        if let Some(p) = quantity_plot(dir, doc, i)? {
            out.push(p);
        }
    }
    Ok(out)
}

/// Axis `k`'s value of row `i`, as its label.
fn axis_value(doc: &SweepDoc, i: usize, k: usize) -> String {
    doc.rows
        .get(i)
        .and_then(|r| r.params.get(k))
        .map_or(String::new(), |p| p.1.clone())
}

/// The first axis's value of row `i`, as its label.
fn first_value(doc: &SweepDoc, i: usize) -> String {
    axis_value(doc, i, 0)
}

/// The axis `sweep.svg` runs its series along: the first along which the grain updates grow in
/// every series (the resolution or sample count: the cost axis), else the first axis.
pub fn cost_axis(doc: &SweepDoc) -> usize {
    (0..doc.axes.len())
        .find(|&k| {
            groups(doc, k).iter().all(|(_, rows)| {
                rows.windows(2)
                    .all(|w| doc.rows[w[0]].grain_updates < doc.rows[w[1]].grain_updates)
            })
        })
        .unwrap_or(0)
}

/// `sweep.svg`: error against wall time.
fn error_plot(dir: &Path, doc: &SweepDoc) -> Result<Option<PathBuf>, SweepError> {
    let drawable = |i: usize| {
        let r = &doc.rows[i];
        r.error
            .filter(|e| *e > 0.0 && e.is_finite() && r.seconds > 0.0)
            .map(|e| (r.seconds, e))
    };
    let run = cost_axis(doc);
    let groups = groups(doc, run);
    let data: Vec<(Option<String>, Data)> = groups
        .iter()
        .map(|(name, rows)| {
            let pts: Vec<(usize, (f64, f64))> = rows
                .iter()
                .filter_map(|&i| drawable(i).map(|p| (i, p)))
                .collect();
            let d: Data = (
                pts.iter().map(|p| p.1 .0).collect(),
                pts.iter().map(|p| p.1 .1).collect(),
                pts.iter().map(|p| axis_value(doc, p.0, run)).collect(),
            );
            (name.clone(), d)
        })
        .filter(|(_, d)| !d.0.is_empty())
        .collect();
    let all: Vec<(f64, f64)> = data
        .iter()
        .flat_map(|(_, d)| d.0.iter().copied().zip(d.1.iter().copied()))
        .collect();
    if all.len() < 2 {
        return Ok(None);
    }
    let kind = doc.rows[0].error_kind;
    let ylabel = match kind {
        ErrorKind::MeanStderr => "mean standard error of base σzz (units F/X)",
        ErrorKind::ContinuumL1 => "relative L1 error of base σzz against the continuum",
        ErrorKind::VsMostResolved => {
            "relative L1 error of the base profile vs the most resolved run"
        }
    };
    let labels = doc.axes.get(run).map_or("", |a| a.0.as_str());
    let mut plot = LinePlot::new(
        format!("{}: error against wall time (points: {labels})", doc.name),
        Axis::new("wall time").with_unit("s").logarithmic(),
        Axis::new(ylabel).logarithmic(),
    );
    let single = match kind {
        ErrorKind::MeanStderr => "standard error of the mean",
        ErrorKind::ContinuumL1 => "L1 error against the continuum",
        ErrorKind::VsMostResolved => "L1 distance to the most resolved run",
    };
    for (name, d) in &data {
        let name = name.clone().unwrap_or_else(|| single.to_string());
        plot = plot.with_series(
            Series::line(name, &d.0, &d.1)
                .with_markers()
                .with_labels(&d.2),
        );
    }
    // the Monte Carlo law: error ∝ 1/√samples ∝ 1/√time, through the longest run
    let (t, e): (Vec<f64>, Vec<f64>) = {
        let mut pts = all.clone();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts.dedup_by(|a, b| a.0 == b.0);
        pts.into_iter().unzip()
    };
    let last = t.len() - 1;
    let guide: Vec<f64> = t.iter().map(|ti| e[last] * (t[last] / ti).sqrt()).collect();
    if kind == ErrorKind::MeanStderr && t.len() >= 2 {
        plot = plot.with_series(Series::line("∝ time^(−1/2)", &t, &guide).dashed());
    }
    let svg = dir.join(SWEEP_SVG);
    line_plot(&svg, &plot)?;
    Ok(Some(svg))
}

/// The file name of quantity `column`'s plot.
pub fn quantity_svg(column: &str) -> String {
    format!("sweep_{column}.svg")
}

/// `sweep_COLUMN.svg`: quantity `qi` against the first axis.
fn quantity_plot(dir: &Path, doc: &SweepDoc, qi: usize) -> Result<Option<PathBuf>, SweepError> {
    let Some(q) = doc.quantities.get(qi) else {
        return Ok(None);
    };
    let first = doc.axes.first().map_or("", |a| a.0.as_str());
    let xs: Vec<Option<f64>> = (0..doc.rows.len())
        .map(|i| {
            first_value(doc, i)
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
        })
        .collect();
    let numeric = xs.iter().all(Option::is_some);
    let value = |i: usize| doc.rows[i].quantities.get(qi);
    let data: Vec<(Option<String>, Data)> = groups(doc, 0)
        .into_iter()
        .map(|(name, rows)| {
            let mut d: Data = (Vec::new(), Vec::new(), Vec::new());
            for (k, &i) in rows.iter().enumerate() {
                let Some(y) = value(i) else { continue };
                let x = if numeric { xs[i] } else { Some(k as f64) };
                if let Some(x) = x {
                    d.0.push(x);
                    d.1.push(y);
                    d.2.push(first_value(doc, i));
                }
            }
            (name, d)
        })
        .filter(|(_, d)| !d.0.is_empty())
        .collect();
    let n: usize = data.iter().map(|(_, d)| d.0.len()).sum();
    if n < 2 {
        return Ok(None);
    }
    let span = |v: &mut dyn Iterator<Item = f64>| {
        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
    };
    let (xlo, xhi) = span(&mut data.iter().flat_map(|(_, d)| d.0.iter().copied()));
    let (ylo, yhi) = span(&mut data.iter().flat_map(|(_, d)| d.1.iter().copied()));
    let mut x_axis = if numeric {
        Axis::new(first)
    } else {
        Axis::new(format!("run, in the order of {first}"))
    };
    if let Some(u) = axis_unit(first) {
        if numeric {
            x_axis = x_axis.with_unit(u);
        }
    }
    if numeric && xlo > 0.0 && xhi / xlo >= 16.0 {
        x_axis = x_axis.logarithmic();
    }
    let mut y_axis = Axis::new(q.name.clone());
    if let Some(u) = super::quantity_kind(q).unit() {
        y_axis = y_axis.with_unit(u);
    }
    if ylo > 0.0 && yhi / ylo >= 100.0 {
        y_axis = y_axis.logarithmic();
    }
    let title = format!("{}: {} against {first}", doc.name, q.path);
    let mut plot = LinePlot::new(title, x_axis, y_axis);
    for (name, d) in &data {
        let name = name.clone().unwrap_or_else(|| short(&q.path).to_string());
        let mut s = Series::line(name, &d.0, &d.1).with_markers();
        if !numeric {
            s = s.with_labels(&d.2);
        }
        plot = plot.with_series(s);
    }
    let svg = dir.join(quantity_svg(&q.column));
    line_plot(&svg, &plot)?;
    Ok(Some(svg))
}

/// The unit of a grid axis (a scenario path) for an axis title.
fn axis_unit(path: &str) -> Option<&'static str> {
    if path.ends_with("_deg") {
        QKind::Unit(crate::units::Kind::Angle).unit()
    } else {
        None
    }
}
