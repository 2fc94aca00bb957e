//! The base of a poured pile with a sieved plastic cone beside the plain poured pile's
//! (docs/plastic_cone_base.svg): σzz across the base against x/(χz), each run averaged over bins
//! of 0.04 χz (the poured lattice's site ripple spans a few sites), the cores' edges marked.
//! Drawn by [`core_bases_svg`]; `cargo run --release --example plastic_cone` writes it.

use crate::engine::Outcome;
use std::path::Path;
use svgplot::{Axis, LinePlot, Mark, PlotError, Rgb, Series};

/// Bins across the base, −χz … χz.
const BINS: usize = 50;

/// One run on the picture: its legend name, its outcome, the core's half-width at the base over
/// χz (None: no core) and the pile's χ.
pub struct CoreBase<'a> {
    /// Legend name.
    pub name: String,
    /// The run.
    pub out: &'a Outcome,
    /// The core's half-width at the base over χz (None: no core).
    pub edge: Option<f64>,
    /// The wedge's surface slope χ.
    pub chi: f64,
}

/// Cell-weighted bin means of the base σzz against x/(χz): (bin centres, means).
fn binned(run: &CoreBase) -> (Vec<f64>, Vec<f64>) {
    let b = &run.out.base;
    let half = run.chi * b.z;
    let (mut s, mut c) = (vec![0.0; BINS], vec![0.0; BINS]);
    for (i, &x) in b.x.iter().enumerate() {
        let u = x / half;
        let k = (((u + 1.0) * 0.5 * BINS as f64).floor().max(0.0) as usize).min(BINS - 1);
        let cw = b.cell_width.get(i).copied().unwrap_or(0.0);
        s[k] += cw * b.sigma_zz[i];
        c[k] += cw;
    }
    let (mut bx, mut by) = (Vec::new(), Vec::new());
    for k in 0..BINS {
        if c[k] > 0.0 {
            bx.push(-1.0 + 2.0 * (k as f64 + 0.5) / BINS as f64);
            by.push(s[k] / c[k]);
        }
    }
    (bx, by)
}

/// Write the base profiles of `runs` (the first drawn as the reference) to `path`.
pub fn core_bases_svg(path: &Path, title: &str, runs: &[CoreBase]) -> Result<(), PlotError> {
    let curves: Vec<(Vec<f64>, Vec<f64>)> = runs.iter().map(binned).collect();
    let top = curves
        .iter()
        .flat_map(|c| c.1.iter())
        .fold(0.0f64, |m, v| m.max(*v));
    let colours = [
        Rgb(0x99, 0x99, 0x99),
        Rgb(0x1f, 0x4e, 0x9a),
        Rgb(0xc0, 0x39, 0x2b),
        Rgb(0x2e, 0x8b, 0x57),
        Rgb(0x8e, 0x44, 0xad),
    ];
    let mut plot = LinePlot::new(
        title,
        Axis::new("x / (χ z) at the base").with_range(-1.0, 1.0),
        Axis::new("base σzz (bins of 0.04 χz; grain weight 1)").with_range(0.0, 1.15 * top),
    );
    for (k, (run, (x, y))) in runs.iter().zip(&curves).enumerate() {
        let colour = colours[k % colours.len()];
        let mut s = Series::line(run.name.clone(), x, y).with_color(colour);
        if k == 0 {
            s = s.dashed();
        }
        plot = plot.with_series(s);
        if let Some(e) = run.edge {
            for x in [-e, e] {
                plot = plot.with_mark(Mark::new(
                    format!("core edge ({})", run.name),
                    x,
                    format!("{e:.2}"),
                    colour,
                ));
            }
        }
    }
    plot.width = 1000;
    plot.height = 620;
    svgplot::line_plot(path, &plot)
}
