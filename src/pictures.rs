//! Pictures written next to result.json: SVG plots of what a run found, each beside the theory
//! it should be compared with.
//!
//! | file | when | what |
//! |---|---|---|
//! | `base.svg` | always | base profile σzz(x); for a loaded wedge σzz/(ρg h) against x/(χh): the raw sites, the lattice averaged over [`BASE_BINS`] equal bins, and the continuum solution; for an ensemble the mean ± 1 standard error as a band |
//! | `profiles.svg` | profiles requested | every recorded profile; wedges in radial scaling (σzz/(ρg z) against x/(χz): the curves collapse when the stress field is radial); ensembles with bands; noisy responses with the exact mean recursion |
//! | `response.svg` | point-load response | depth × x heat map of σzz with the predicted characteristic rays |
//! | `response_sigma_zz.csv`, `.npy` | point-load response | the heat map's data (written with result.json's tables, [`crate::report::tables`]) |
//! | `force_histogram.svg` | `output.force_histogram` | P(v) with the theory curve where one exists |
//! | `coulomb.svg` | wedges (every wedge has a field) | the mobilised friction angle per bin, its break at `material.friction_deg`, the outer sectors ([`coulomb`]) |
//!
//! A *point-load response* is a scenario with weightless grains (`grain_weight = 0`), no
//! overload and exactly one point load. Its heat map needs σzz at many depths: the run records up
//! to [`HEATMAP_LAYERS`] extra, evenly spaced profiles ([`recording_scenario`]) which are taken
//! out of the outcome again before result.json is written ([`take_field`]). A noisy response
//! (an ensemble) is mapped from the exact ensemble-mean recursion
//! ([`crate::mean_response::exact_mean`], one deterministic run), with the mean rays of the
//! averaged layer operator ([`crate::mean_response::mean_rays`]); the Monte Carlo mean is shown,
//! with its error band, against the same recursion in `base.svg` and `profiles.svg`.
//!
//! Predicted rays ([`predicted_rays`], [`predicted`]) are drawn over the heat map and, as
//! dotted marks with each ray's share of the load, on the base and profile plots of a
//! point-load response, with the Gaussian a ray of finite width spreads into ([`profiles`]).
//! Theory curves are drawn on top of the lattice. Every title names the run's `--set`
//! overrides on a second line ([`subtitle`]), so pictures of two runs can be told apart.
//! Colour scales paint an exact zero white and state their range ([`svgplot::ColorScale`]).

use crate::arrays::row_major;
use crate::continuum::{self, Construction as CConstruction};
use crate::engine::Outcome;
use crate::report::HistogramDoc;
use crate::rules::rule::Continuum;
use crate::scenario::{Construction, LatticeSpec, Scenario, Valid};
use crate::theory;
use std::path::{Path, PathBuf};
use svgplot::{histogram_plot, Axis, Histogram, PlotError, Series};

mod coulomb;
pub mod predicted;
mod profiles;
mod response;

pub use predicted::predicted_rays;
pub use response::{mean_field, take_field, ResponseField};
mod silo;
pub use silo::{silo_fills_svg, silo_theory};
mod strata;
pub use strata::{core_bases_svg, CoreBase};

/// Most depths recorded for the response heat map.
pub const HEATMAP_LAYERS: usize = 200;

/// Continuum base profile σzz(x) (ρg = 1) for a wedge, where a continuum model applies
/// (see [`theory::base_szz_unit_rho_g`]).
pub fn continuum_wedge_base(sc: &Valid, xs: &[f64]) -> Option<Vec<f64>> {
    if !matches!(sc.lattice, LatticeSpec::Wedge { .. }) {
        return None;
    }
    theory::base_szz_unit_rho_g(sc, xs)
}

/// Continuum σzz(x) (ρg = 1) at depth `h` below the apex of a wedge, where a closed model
/// exists: the OSL solution along the characteristics for the two-ray rules and the rectified
/// Trollope rule, the rule's own closed form for a rule with its own wedge solution; `None` for a rule without one or a
/// slab.
pub fn continuum_wedge_szz(sc: &Scenario, xs: &[f64], h: f64) -> Option<Vec<f64>> {
    if !sc.strata.is_empty() {
        return None; // not predicted for strata (docs/strata.md)
    }
    let LatticeSpec::Wedge {
        surface_slope,
        construction,
        ..
    } = &sc.lattice
    else {
        return None;
    };
    if h <= 0.0 {
        return None;
    }
    let chi = *surface_slope;
    let c = match construction {
        Construction::Sieved => CConstruction::Sieved,
        Construction::Poured => CConstruction::Poured,
    };
    let model = match sc.rule.continuum().ok()? {
        Continuum::Osl(m) => m,
        Continuum::Wedge(m) => {
            return xs
                .iter()
                .map(|&x| m.closed_szz(chi, 1.0, x, h).ok())
                .collect();
        }
        Continuum::NoWedge { .. } => return None,
    };
    continuum::wedge_base_profile(&model, c, chi, 1.0, h, xs)
        .ok()
        .map(|v| v.iter().map(|s| s.szz).collect())
}

/// True for a point-load response: weightless grains, no overload, exactly one point load.
pub fn is_point_response(sc: &Scenario) -> bool {
    sc.load.is_point_response()
}

/// Profile layers recorded for the response heat map: up to [`HEATMAP_LAYERS`] evenly spaced
/// layers below the load, ending at the base. Empty unless [`is_point_response`].
pub fn heatmap_layers(sc: &Scenario) -> Vec<usize> {
    if !is_point_response(sc) {
        return Vec::new();
    }
    let layers = sc.lattice.layers();
    let first = sc.load.point_loads[0].layer + 1;
    if first > layers {
        return Vec::new();
    }
    let n = layers - first + 1;
    let m = n.min(HEATMAP_LAYERS);
    let mut v: Vec<usize> = (0..m)
        .map(|i| {
            if m == 1 {
                layers
            } else {
                first + (i * (n - 1) + (m - 1) / 2) / (m - 1)
            }
        })
        .collect();
    v.dedup();
    v
}

/// A copy of `sc` that also records the heat-map layers ([`heatmap_layers`]), for pictures
/// only: run it instead of `sc`, then call [`take_field`] before writing results.
pub fn recording_scenario(sc: &Valid) -> Valid {
    sc.with_profiles(heatmap_layers(sc))
}

/// What an ensemble run adds to the pictures.
#[derive(Clone, Copy, Debug, Default)]
pub struct EnsembleInfo<'a> {
    /// Realisations behind the means (0 for a deterministic run).
    pub samples: u64,
    /// The pooled force histogram, when requested.
    pub histogram: Option<&'a HistogramDoc>,
}

/// Write every picture of a run into `dir` (see the module docs); returns the files written.
///
/// `field` is the heat-map field of a point-load response ([`take_field`] for a deterministic
/// run, [`mean_field`] for an ensemble).
pub fn write_pictures(
    dir: &Path,
    sc: &Valid,
    out: &Outcome,
    field: Option<&ResponseField>,
    ens: EnsembleInfo<'_>,
) -> Result<Vec<PathBuf>, PlotError> {
    write_pictures_with(dir, sc, out, field, ens, &[])
}

/// [`write_pictures`] for a run with `--set` `overrides` (as given on the command line,
/// `PATH=VALUE`): every title names them on a second line ([`subtitle`]).
pub fn write_pictures_with(
    dir: &Path,
    sc: &Valid,
    out: &Outcome,
    field: Option<&ResponseField>,
    ens: EnsembleInfo<'_>,
    overrides: &[String],
) -> Result<Vec<PathBuf>, PlotError> {
    let sub = subtitle(overrides);
    let mut files = vec![profiles::base_plot_with(dir, sc, out, ens.samples, &sub)?];
    if !out.profiles.is_empty() {
        files.push(profiles::profiles_plot(dir, sc, out, ens.samples, &sub)?);
    }
    if let Some(f) = field {
        files.push(response::response_plot(dir, sc, f, &sub)?);
    }
    if let Some(h) = ens.histogram {
        files.push(force_histogram_plot(dir, sc, h, &sub)?);
    }
    if let Some(f) = out.field.as_ref().filter(|f| !f.is_sampled()) {
        files.extend(coulomb::coulomb_plot(dir, sc, f, &sub)?);
    }
    Ok(files)
}

/// Longest override value shown in a title; longer ones are cut with `…`.
const OVERRIDE_CHARS: usize = 40;

/// The second title line naming a run's `--set` overrides: `"\n--set a=1, b=2"`, empty
/// without overrides. Values longer than [`OVERRIDE_CHARS`] are cut with `…` (the full text
/// is in result.json's scenario); the figures wrap a long line.
pub fn subtitle(overrides: &[String]) -> String {
    if overrides.is_empty() {
        return String::new();
    }
    let shown: Vec<String> = overrides
        .iter()
        .map(|o| {
            let o = o.trim();
            if o.chars().count() > OVERRIDE_CHARS {
                o.chars().take(OVERRIDE_CHARS - 1).collect::<String>() + "…"
            } else {
                o.to_string()
            }
        })
        .collect();
    format!("\n--set {}", shown.join(", "))
}

/// Plot the base profile (σzz / ρg) with the continuum prediction overlaid, as `dir/base.svg`.
///
/// Kept for callers of the first version; [`write_pictures`] draws the same figure with ensemble
/// bands.
pub fn base_plot(dir: &Path, sc: &Valid, out: &Outcome) -> Result<(), PlotError> {
    profiles::base_plot_with(dir, sc, out, 0, "").map(|_| ())
}

/// Bins of the binned lattice curve of a wedge's base picture.
pub const BASE_BINS: usize = 50;

/// The mean of `y` over [`BASE_BINS`] equal bins across `x` (each site's value spread over its
/// cell `c`, as in `comparison`'s binned L1): bin centres and means, empty bins left out.
pub fn binned_curve(x: &[f64], y: &[f64], c: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let cmax = c.iter().cloned().fold(0.0f64, f64::max);
    let e = x.iter().fold(0.0f64, |m, v| m.max(v.abs())) + 0.5 * cmax;
    if e <= 0.0 || x.len() != y.len() || x.len() != c.len() {
        return (Vec::new(), Vec::new());
    }
    let w = 2.0 * e / BASE_BINS as f64;
    let (mut sum, mut wt) = (vec![0.0; BASE_BINS], vec![0.0; BASE_BINS]);
    for i in 0..x.len() {
        let (lo, hi) = (x[i] - 0.5 * c[i], x[i] + 0.5 * c[i]);
        for j in 0..BASE_BINS {
            let b0 = -e + j as f64 * w;
            let ov = hi.min(b0 + w) - lo.max(b0);
            if ov > 0.0 {
                sum[j] += y[i] * ov;
                wt[j] += ov;
            }
        }
    }
    (0..BASE_BINS)
        .filter(|&j| wt[j] > 0.5 * w)
        .map(|j| (-e + (j as f64 + 0.5) * w, sum[j] / wt[j]))
        .unzip()
}

fn force_histogram_plot(
    dir: &Path,
    sc: &Scenario,
    h: &HistogramDoc,
    subtitle: &str,
) -> Result<PathBuf, PlotError> {
    let title = format!(
        "{}: single-grain loads at layer {} ({} values, {} above v = {}, {} negative){subtitle}",
        sc.name,
        h.layer,
        h.total,
        h.overflow,
        h.edges.last().copied().unwrap_or(0.0),
        h.negative
    );
    let (edges, density) = (row_major(&h.edges), row_major(&h.density));
    let mut hist = Histogram {
        x_axis: Axis::new("v = load / mean load"),
        y_axis: Axis::new("P(v)"),
        ..Histogram::new(title, "lattice (pooled)", &edges, &density)
    };
    hist.width = 960;
    // The theory on a fine grid (the q-model's mean-field law), else at the bin centres.
    let vmax = h.edges.last().copied().unwrap_or(1.0);
    let fine: Vec<f64> = (0..=400).map(|i| vmax * i as f64 / 400.0).collect();
    let smooth: Option<Vec<f64>> = sc
        .rule
        .load_density()
        .map(|(_, density)| fine.iter().map(|&v| density(v)).collect());
    let theory_name = h
        .theory_name
        .as_deref()
        .map(|n| n.rsplit(": ").next().unwrap_or(n).to_string());
    let centres = row_major(&h.v);
    let at_centres = h.theory.as_ref().map(row_major);
    if let Some(n) = &theory_name {
        match (&smooth, &at_centres) {
            (Some(t), _) => hist = hist.with_theory(theory_line(n, &fine, t)),
            (None, Some(t)) => hist = hist.with_theory(theory_line(n, &centres, t)),
            _ => {}
        }
    }
    let path = dir.join("force_histogram.svg");
    // the theory over the bars: black, so it reads against them
    histogram_plot(&path, &hist)?;
    Ok(path)
}

/// A histogram's theory curve: black over the bars.
fn theory_line<'a>(name: &str, x: &'a [f64], y: &'a [f64]) -> Series<'a> {
    Series::line(name.to_string(), x, y).with_color(svgplot::Rgb(0, 0, 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The binned curve is the cell-weighted mean: a constant stays constant, an alternating
    /// ripple on a line averages out, and nothing is binned from nothing.
    #[test]
    fn binned_curve_averages_the_sites_over_their_cells() {
        let x: Vec<f64> = (0..1000).map(|i| -1.0 + (i as f64 + 0.5) * 0.002).collect();
        let c = vec![0.002; 1000];
        let (bx, by) = binned_curve(&x, &vec![3.0; 1000], &c);
        assert_eq!(bx.len(), BASE_BINS);
        assert!(by.iter().all(|v| (v - 3.0).abs() < 1e-12));
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, x)| 1.0 + x + if i % 2 == 0 { 0.2 } else { -0.2 })
            .collect();
        let (bx, by) = binned_curve(&x, &y, &c);
        for (x, y) in bx.iter().zip(&by) {
            assert!((y - 1.0 - x).abs() < 1e-9, "{x}: {y}");
        }
        assert!(binned_curve(&[], &[], &[]).0.is_empty());
    }

    #[test]
    fn heatmap_layers_are_evenly_spaced_and_end_at_the_base() {
        let sc = crate::scenario::Scenario::from_json_str(
            r#"{"lattice": {"kind": "slab", "width": 11, "layers": 1000}, "rule": {"kind": "symmetric", "theta_deg": 30},
                "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}}"#,
        )
        .unwrap()
        .validate()
        .unwrap();
        let l = heatmap_layers(&sc);
        assert_eq!(l.len(), HEATMAP_LAYERS);
        assert_eq!((l[0], *l.last().unwrap()), (1, 1000));
        assert!(l.windows(2).all(|w| w[1] > w[0]));
        let rec = recording_scenario(&sc);
        assert_eq!(rec.output.profiles.len(), HEATMAP_LAYERS - 1);
    }
}
