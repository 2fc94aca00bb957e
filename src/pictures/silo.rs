//! The base profiles of two silo fills side by side (docs/silo_fills.svg): σzz across the base
//! in units of Janssen's saturation, against x/W, for a fill poured from a point and one filled
//! by sieving. Each panel shows the lattice's sites, the lattice averaged over 8 equal bins (10 sites each for the bundled fills: several periods of the poured fill's site ripple),
//! the deep OSL state of its fill (`(P − μ ρg s x)/η`, `s = sign x` when poured) and, for a
//! sieved fill, the OSL model's characteristics reflected at the walls at the base's depth (for a
//! poured fill reflected at the wall and on the axis).
//! Drawn by [`silo_fills_svg`]; `cargo run --release --example silo_fills` writes it.

use crate::engine::Outcome;
use crate::theory::{self, Theory};
use std::path::Path;
use svgplot::{Axis, LinePlot, PlotError, Rgb, Series};

/// Bins of the averaged lattice curve.
const BINS: usize = 8;

/// One panel's curves, in units `σ/σ∞` against `x/W`.
struct Panel {
    title: String,
    x: Vec<f64>,
    sites: Vec<f64>,
    bx: Vec<f64>,
    binned: Vec<f64>,
    deep: Vec<f64>,
    reflected: Option<Vec<f64>>,
    /// The legend of `reflected`.
    reflected_label: &'static str,
}

fn panel(name: &str, out: &Outcome, th: &Theory) -> Option<Panel> {
    let j = th.janssen.as_ref()?;
    let (w, sat) = (j.width, j.saturation);
    let b = &out.base;
    let x: Vec<f64> = b.x.iter().map(|v| v / w).collect();
    let sites: Vec<f64> = b.sigma_zz.iter().map(|v| v / sat).collect();
    // cell-weighted bin means
    let (mut s, mut c) = (vec![0.0; BINS], vec![0.0; BINS]);
    for (i, &u) in x.iter().enumerate() {
        let k = (((u + 0.5) * BINS as f64).floor().max(0.0) as usize).min(BINS - 1);
        let cw = b.cell_width.get(i).copied().unwrap_or(0.0);
        s[k] += cw * b.sigma_zz[i];
        c[k] += cw;
    }
    let (mut bx, mut binned) = (Vec::new(), Vec::new());
    for k in 0..BINS {
        if c[k] > 0.0 {
            bx.push(-0.5 + (k as f64 + 0.5) / BINS as f64);
            binned.push(s[k] / c[k] / sat);
        }
    }
    let poured = j.construction == "poured";
    let p = j.deep.sigma_xx;
    let deep =
        b.x.iter()
            .map(|&xv| {
                let xs = if poured { xv.abs() } else { xv };
                (p - j.mu * j.rho_g * xs) / j.k / sat
            })
            .collect();
    let reflected = th
        .base_profile
        .as_ref()
        .map(|bp| bp.sigma_zz.iter().map(|v| v / sat).collect());
    Some(Panel {
        title: format!(
            "{name} ({}): centre/edge {:.3}",
            j.construction,
            band_ratio(&x, &sites)
        ),
        x,
        sites,
        bx,
        binned,
        deep,
        reflected,
        reflected_label: if poured {
            "OSL, characteristics reflected at the wall and on the axis"
        } else {
            "OSL, characteristics reflected at the walls"
        },
    })
}

/// Mean of |x/W| ≤ 0.1 over the mean of |x/W| ≥ 0.4 (unweighted sites).
fn band_ratio(x: &[f64], v: &[f64]) -> f64 {
    let mean = |f: &dyn Fn(f64) -> bool| {
        let (mut s, mut n) = (0.0, 0.0);
        for (u, y) in x.iter().zip(v) {
            if f(u.abs()) {
                s += y;
                n += 1.0;
            }
        }
        s / n
    };
    mean(&|u| u <= 0.1) / mean(&|u| u >= 0.4)
}

fn panel_svg(p: &Panel, y_max: f64) -> Result<String, PlotError> {
    let mut plot = LinePlot::new(
        p.title.clone(),
        Axis::new("x / W").with_range(-0.5, 0.5),
        Axis::new("base σzz / Janssen saturation ρgW/(2Kμw)").with_range(0.0, y_max),
    )
    .with_series(
        Series::points("lattice (sites)", &p.x, &p.sites).with_color(Rgb(0x99, 0x99, 0x99)),
    )
    .with_series(
        Series::line("lattice, 8 bins", &p.bx, &p.binned).with_color(Rgb(0x1f, 0x4e, 0x9a)),
    );
    if let Some(r) = &p.reflected {
        plot = plot.with_series(
            Series::line(p.reflected_label, &p.x, r).with_color(Rgb(0x2e, 0x8b, 0x57)),
        );
    }
    // dashed on top of the solid characteristics line (deep down the two coincide)
    plot = plot.with_series(
        Series::line("deep OSL state", &p.x, &p.deep)
            .with_color(Rgb(0xc0, 0x39, 0x2b))
            .dashed(),
    );
    plot.width = 820;
    plot.height = 520;
    plot.to_svg()
}

/// Strip an XML declaration so the document can be nested.
fn body(svg: &str) -> &str {
    match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    }
}

/// The height a nested panel's document declares (its legend may have grown it below the
/// plot), or the plot's nominal 520.
fn svg_height(svg: &str) -> u32 {
    let head = body(svg);
    let head = &head[..head.find('>').unwrap_or(head.len())];
    head.split_once("height=\"")
        .and_then(|(_, rest)| rest.split('"').next())
        .and_then(|h| h.parse::<f64>().ok())
        .map_or(520, |h| h.ceil() as u32)
}

/// Write the two fills' base profiles side by side to `path`: `(name, outcome, theory)` of the
/// poured and of the sieved fill (silos with frictional walls; an error names a missing
/// `theory.janssen`).
pub fn silo_fills_svg(
    path: &Path,
    poured: (&str, &Outcome, &Theory),
    sieved: (&str, &Outcome, &Theory),
) -> Result<(), PlotError> {
    let missing = |name: &str| {
        PlotError::InvalidParameter(format!(
            "{name}: no theory.janssen (not a silo with frictional walls)"
        ))
    };
    let a = panel(poured.0, poured.1, poured.2).ok_or_else(|| missing(poured.0))?;
    let b = panel(sieved.0, sieved.1, sieved.2).ok_or_else(|| missing(sieved.0))?;
    let top = a
        .sites
        .iter()
        .chain(&b.sites)
        .chain(&a.deep)
        .fold(0.0f64, |m, v| m.max(*v));
    let y_max = (1.15 * top).max(1.2);
    let (sa, sb) = (panel_svg(&a, y_max)?, panel_svg(&b, y_max)?);
    let h = svg_height(&sa).max(svg_height(&sb));
    let doc = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1640\" height=\"{h}\" viewBox=\"0 0 1640 {h}\">\n<svg x=\"0\" y=\"0\" width=\"820\" height=\"{h}\">{}</svg>\n<svg x=\"820\" y=\"0\" width=\"820\" height=\"{h}\">{}</svg>\n</svg>\n",
        body(&sa),
        body(&sb)
    );
    std::fs::write(path, doc).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The theory of a silo run (convenience for callers that hold only the scenario and outcome).
pub fn silo_theory(sc: &crate::scenario::Valid, out: &Outcome) -> Option<Theory> {
    theory::predict(sc, &out.base.x).ok()
}
