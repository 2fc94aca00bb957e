//! Pictures written next to result.json: SVG plots of what a run found, each beside the theory
//! it should be compared with.
//!
//! | file | when | what |
//! |---|---|---|
//! | `base.svg` | always | base profile σzz(x); for a loaded wedge σzz/(ρg h) against x/(χh): the raw sites, the lattice averaged over [`BASE_BINS`] equal bins, and the continuum solution; for an ensemble the mean ± 1 standard error as a band |
//! | `profiles.svg` | profiles requested | every recorded profile; wedges in radial scaling (σzz/(ρg z) against x/(χz): the curves collapse when the stress field is radial); ensembles with bands; noisy responses with the exact mean recursion |
//! | `response.svg` | point-load response | depth × x heat map of σzz with the predicted characteristic rays |
//! | `response_sigma_zz.csv` | point-load response | the heat map's data |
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
//! Predicted rays ([`predicted_rays`]) for a load at `(x0, z0)`: the slopes and labels of the
//! rule's `point_rays` (the same function the theory uses; for an OSL rule `x = x0 + λ± (z − z0)`),
//! mirrored in the left half of a poured wedge, plus, for a rule with a row force, the load's own
//! row (horizontal) from the load to where its row force ends (the left wall of a slab, the
//! centreline of a wedge).

use crate::arrays::row_major;
use crate::continuum::{self, Construction as CConstruction};
use crate::engine::{Outcome, Profile};
use crate::report::HistogramDoc;
use crate::rules::rule::{Continuum, RayQuery};
use crate::scenario::{Construction, LatticeSpec, LoadVia, Scenario, Valid};
use crate::theory;
use ndarray::{s, Array2};
use std::path::{Path, PathBuf};
use svgplot::{
    heatmap, histogram_plot, line_plot, Axis, ColorScale, Heatmap, Histogram, LinePlot, PlotError,
    Ray, Series, PALETTE,
};

mod coulomb;
mod silo;
pub use silo::{silo_fills_svg, silo_theory};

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

/// σzz of a point-load response on a regular (depth × x) grid, for the heat map.
///
/// Lengths are in layer spacings, σzz in force / length.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseField {
    /// Column centres (spacing: the lattice's column spacing).
    pub x: Vec<f64>,
    /// Depths: a few rows above and at the load's layer (zero: nothing crosses above the load),
    /// then the recorded layers below it.
    pub z: Vec<f64>,
    /// σzz, layers × sites: shape `(z.len(), x.len())`, `sigma_zz[[k, i]]` at `(x[i], z[k])`
    /// (axis 0 the depth, axis 1 x; row-major, one row per depth).
    pub sigma_zz: Array2<f64>,
    /// Where the numbers come from, for titles (`"lattice"`, `"exact ensemble mean"`).
    pub source: &'static str,
}

/// Build the heat-map field from an outcome of [`recording_scenario`]`(sc)` and cut the
/// outcome's profiles back to the ones `sc` asks for. `None` unless `sc` is a point-load
/// response.
pub fn take_field(sc: &Scenario, out: &mut Outcome) -> Option<ResponseField> {
    let field = if is_point_response(sc) {
        let mut rows: Vec<&Profile> = out.profiles.iter().collect();
        rows.push(&out.base);
        rows.sort_by_key(|p| p.layer);
        rows.dedup_by_key(|p| p.layer);
        grid_field(sc, &rows, out.column_spacing, "lattice")
    } else {
        None
    };
    out.profiles
        .retain(|p| sc.output.profiles.contains(&p.layer));
    field
}

/// The heat-map field of a noisy point-load response: the exact ensemble-mean recursion at the
/// heat-map layers. `None` unless `sc` is a point-load response (or the recursion fails).
pub fn mean_field(sc: &Valid) -> Option<ResponseField> {
    if !is_point_response(sc) {
        return None;
    }
    let mut o = crate::mean_response::exact_mean(&recording_scenario(sc)).ok()?;
    let mut f = take_field(sc, &mut o)?;
    f.source = "exact ensemble mean";
    Some(f)
}

fn grid_field(
    sc: &Scenario,
    rows: &[&Profile],
    spacing: f64,
    source: &'static str,
) -> Option<ResponseField> {
    let (lo, hi) = rows
        .iter()
        .flat_map(|p| p.x.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !(lo.is_finite() && hi.is_finite() && spacing > 0.0) {
        return None;
    }
    let nx = ((hi - lo) / spacing).round() as usize + 1;
    let x: Vec<f64> = (0..nx).map(|i| lo + i as f64 * spacing).collect();
    let z0 = sc.load.point_loads[0].layer as f64 * (rows[0].z / rows[0].layer.max(1) as f64);
    // A few zero rows above the load keep it (and a horizontal ray through it) off the frame.
    let dz = rows
        .iter()
        .map(|p| p.z - z0)
        .find(|&d| d > 0.0)
        .unwrap_or(1.0);
    let pad = (rows.len() / 40).max(1);
    let below: Vec<&&Profile> = rows.iter().filter(|p| p.z > z0).collect();
    let mut z: Vec<f64> = (0..=pad).rev().map(|k| z0 - k as f64 * dz).collect();
    z.extend(below.iter().map(|p| p.z));
    if z.len() < 2 {
        return None;
    }
    // the pad rows stay zero; each recorded layer below the load fills its row
    let mut v = Array2::zeros((z.len(), nx));
    for (p, mut row) in below.iter().zip(v.rows_mut().into_iter().skip(pad + 1)) {
        let mut cnt = vec![0u32; nx];
        for (&xx, &s) in p.x.iter().zip(&p.sigma_zz) {
            let i = (((xx - lo) / spacing).round().max(0.0) as usize).min(nx - 1);
            row[i] += s;
            cnt[i] += 1;
        }
        for (r, &c) in row.iter_mut().zip(&cnt) {
            *r = if c > 0 { *r / c as f64 } else { 0.0 };
        }
    }
    Some(crop_field(ResponseField {
        x,
        z,
        sigma_zz: v,
        source,
    }))
}

/// Keep the columns where the response is not negligible (|σzz| > 1e-6 of its maximum), with a
/// margin of 5 % of the width on either side.
fn crop_field(f: ResponseField) -> ResponseField {
    let nx = f.x.len();
    let max = f.sigma_zz.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 {
        return f;
    }
    let mut first = nx;
    let mut last = 0;
    for row in f.sigma_zz.rows() {
        for (i, v) in row.iter().enumerate() {
            if v.abs() > 1e-6 * max {
                first = first.min(i);
                last = last.max(i);
            }
        }
    }
    if first > last {
        return f;
    }
    let margin = ((last - first + 1) / 20).max(2);
    let a = first.saturating_sub(margin);
    let b = (last + margin).min(nx - 1);
    // a fresh row-major array of the kept columns
    let mut sigma_zz = Array2::zeros((f.z.len(), b - a + 1));
    sigma_zz.assign(&f.sigma_zz.slice(s![.., a..=b]));
    ResponseField {
        x: f.x[a..=b].to_vec(),
        z: f.z,
        sigma_zz,
        source: f.source,
    }
}

fn fmt_slope(s: f64) -> String {
    format!("{s:+.3}")
}

/// The characteristic rays a point-load response should follow (see the module docs), from the
/// load `(x0, z0)`, with names that say what they are. Noisy rules get the mean rays of the
/// averaged layer operator. Empty unless [`is_point_response`].
pub fn predicted_rays(sc: &Valid) -> Vec<Ray> {
    if !is_point_response(sc) {
        return Vec::new();
    }
    let load = &sc.load.point_loads[0];
    let (x0, z0) = (load.x, load.layer as f64);
    // The left half of a poured wedge runs the mirror image of the rule.
    let mirrored = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Poured,
            ..
        }
    ) && x0 < 0.0;
    let m = |s: f64| if mirrored { -s } else { s };
    let row_end = match &sc.lattice {
        LatticeSpec::Wedge { .. } => Some(0.0),
        LatticeSpec::Slab { .. } => None,
    };
    let mut rays = Vec::new();
    if sc.rule.is_noisy() {
        for (i, r) in crate::mean_response::mean_rays(sc).iter().enumerate() {
            rays.push(Ray::new(
                format!(
                    "mean ray {}: dx/dz = {}, D = {:.3}",
                    i + 1,
                    fmt_slope(m(r.speed)),
                    r.diffusion
                ),
                x0,
                z0,
                m(r.speed),
            ));
        }
        if sc.rule.row_force_k().is_some() {
            rays.push(row_ray(x0, z0, row_end, sc));
        }
        return rays;
    }
    // The rays of the open medium (the picture mirrors them and ends the row itself).
    let q = RayQuery {
        x0,
        fx: load.fx,
        fz: load.fz,
        depth: 1.0,
        poured: false,
        in_wedge: false,
        via_weight: load.via == LoadVia::Weight,
        bond_dx: crate::lattice::Domain::new(sc).parts[0].shape.bond_dx,
    };
    let Ok(p) = sc.rule.point_rays(&q) else {
        return rays;
    };
    for r in &p.rays {
        let name = r.label.replace("{slope}", &fmt_slope(m(r.slope)));
        rays.push(Ray::new(name, x0, z0, m(r.slope)));
    }
    if let Some(label) = p.row.and_then(|r| r.label) {
        let mut row = row_ray(x0, z0, row_end, sc);
        row.name = format!("{}: {label}", row.name);
        rays.push(row);
    }
    rays
}

fn row_ray(x0: f64, z0: f64, row_end: Option<f64>, sc: &Valid) -> Ray {
    match row_end {
        // Wedge: the row force runs toward the centreline.
        Some(c) if x0 != c => Ray::horizontal_to("row (horizontal) to the centreline", x0, z0, c),
        Some(_) => Ray::horizontal("row (horizontal), centre grain", x0, z0),
        // Slab: toward the left wall (the leftmost grain of the row).
        None => {
            let part = &crate::lattice::Domain::new(sc).parts[0];
            let left = part.x_off + z0 * part.shape.drift;
            Ray::horizontal_to("row (horizontal) to the left wall", x0, z0, left)
        }
    }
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
    let mut files = vec![base_plot_with(dir, sc, out, ens.samples)?];
    if !out.profiles.is_empty() {
        files.push(profiles_plot(dir, sc, out, ens.samples)?);
    }
    if let Some(f) = field {
        files.push(response_plot(dir, sc, f)?);
        files.push(write_field_csv(dir, f)?);
    }
    if let Some(h) = ens.histogram {
        files.push(force_histogram_plot(dir, sc, h)?);
    }
    if let Some(f) = out.field.as_ref().filter(|f| !f.is_sampled()) {
        files.extend(coulomb::coulomb_plot(dir, sc, f)?);
    }
    Ok(files)
}

/// How a profile is scaled for plotting.
struct Scaling {
    /// Wedge with weight: x/(χz), σzz/(ρg z).
    radial: Option<(f64, f64)>,
    /// σzz divided by this (ρg when grains have weight, else 1).
    rho_g: f64,
}

impl Scaling {
    fn of(sc: &Scenario, out: &Outcome) -> Scaling {
        let rho_g = sc.load.grain_weight / (out.column_spacing * out.layer_spacing);
        let radial = match &sc.lattice {
            LatticeSpec::Wedge { surface_slope, .. } if rho_g > 0.0 => {
                Some((*surface_slope, rho_g))
            }
            _ => None,
        };
        Scaling {
            radial,
            rho_g: if rho_g > 0.0 { rho_g } else { 1.0 },
        }
    }

    fn x(&self, p: &Profile) -> Vec<f64> {
        match self.radial {
            Some((chi, _)) => p.x.iter().map(|x| x / (chi * p.z)).collect(),
            None => p.x.clone(),
        }
    }

    fn factor(&self, p: &Profile) -> f64 {
        match self.radial {
            Some((_, rg)) => 1.0 / (rg * p.z),
            None => 1.0 / self.rho_g,
        }
    }

    fn axes(&self, sc: &Scenario) -> (Axis, Axis) {
        match self.radial {
            Some(_) => (Axis::new("x / (χ z)"), Axis::new("σzz / (ρg z)")),
            None if sc.load.grain_weight > 0.0 => (
                Axis::new("x").with_unit("layer spacings"),
                Axis::new("σzz / ρg").with_unit("layer spacings"),
            ),
            None => (
                Axis::new("x").with_unit("layer spacings"),
                Axis::new("σzz").with_unit("force / length"),
            ),
        }
    }
}

/// Scaled lattice curve of a profile: (x, y, band lo, band hi) — the band only for ensembles.
type Curve = (Vec<f64>, Vec<f64>, Option<(Vec<f64>, Vec<f64>)>);

/// A named theory curve in the plotted units.
type Theory = (String, Vec<f64>);

fn curve(s: &Scaling, p: &Profile) -> Curve {
    let f = s.factor(p);
    let x = s.x(p);
    let y: Vec<f64> = p.sigma_zz.iter().map(|v| v * f).collect();
    // no band without standard errors (one realisation) or with a non-finite one
    let band = p
        .sigma_zz_stderr
        .as_ref()
        .filter(|e| e.iter().all(|v| v.is_finite()))
        .map(|e| {
            let lo = y.iter().zip(e).map(|(v, e)| v - e * f).collect();
            let hi = y.iter().zip(e).map(|(v, e)| v + e * f).collect();
            (lo, hi)
        });
    (x, y, band)
}

/// Theory to overlay on a profile, as σzz in the lattice's units: the continuum (computed for
/// ρg = 1, times `rho_g`) for a loaded wedge, the exact mean recursion for a noisy response.
fn theory_for(sc: &Scenario, p: &Profile, exact: Option<&Outcome>, rho_g: f64) -> Option<Theory> {
    let pure_weight =
        sc.load.grain_weight > 0.0 && sc.load.point_loads.is_empty() && sc.load.overload == 0.0;
    if pure_weight {
        return continuum_wedge_szz(sc, &p.x, p.z).map(|t| {
            let name = match sc.rule.continuum() {
                Ok(Continuum::Wedge(m)) => m.picture_name(),
                _ => "continuum OSL",
            };
            (name.to_string(), t.iter().map(|v| v * rho_g).collect())
        });
    }
    let e = exact?;
    let q = if e.base.layer == p.layer {
        &e.base
    } else {
        e.profiles.iter().find(|q| q.layer == p.layer)?
    };
    (q.x.len() == p.x.len()).then(|| ("exact mean recursion".to_string(), q.sigma_zz.clone()))
}

/// The exact ensemble-mean recursion of a noisy point-load response (for overlays).
fn exact_mean_of(sc: &Valid, samples: u64) -> Option<Outcome> {
    (samples > 0 && sc.rule.is_noisy() && is_point_response(sc))
        .then(|| crate::mean_response::exact_mean(sc).ok())
        .flatten()
}

/// For a point-load response: the x range where some curve exceeds 1e-3 of the largest value,
/// widened by 5 % on each side (the rest of a wide slab is empty).
fn response_x_range(sc: &Scenario, curves: &[&Curve]) -> Option<(f64, f64)> {
    if !is_point_response(sc) {
        return None;
    }
    let max = curves
        .iter()
        .flat_map(|c| c.1.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 {
        return None;
    }
    let (a, b) = curves
        .iter()
        .flat_map(|c| c.0.iter().zip(&c.1))
        .filter(|(_, y)| y.abs() > 1e-3 * max)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (&x, _)| {
            (a.min(x), b.max(x))
        });
    let pad = 0.05 * (b - a).max(1.0);
    (a < b).then_some((a - pad, b + pad))
}

fn band_name(samples: u64) -> String {
    format!("lattice mean ± 1 s.e. ({samples} samples)")
}

/// The legend of a lattice curve without a band: one realisation of an ensemble has no standard
/// error, and says so.
fn plain_name(samples: u64) -> &'static str {
    if samples == 1 {
        "lattice: 1 realisation (no standard error)"
    } else {
        "lattice"
    }
}

/// Plot the base profile (σzz / ρg) with the continuum prediction overlaid, as `dir/base.svg`.
///
/// Kept for callers of the first version; [`write_pictures`] draws the same figure with ensemble
/// bands.
pub fn base_plot(dir: &Path, sc: &Valid, out: &Outcome) -> Result<(), PlotError> {
    base_plot_with(dir, sc, out, 0).map(|_| ())
}

fn base_plot_with(
    dir: &Path,
    sc: &Valid,
    out: &Outcome,
    samples: u64,
) -> Result<PathBuf, PlotError> {
    let b = &out.base;
    let s = Scaling::of(sc, out);
    let (xa, ya) = s.axes(sc);
    let (x, y, band) = curve(&s, b);
    let exact = exact_mean_of(sc, samples);
    let theory = theory_for(sc, b, exact.as_ref(), s.rho_g).map(|(n, t)| {
        let f = s.factor(b);
        (n, t.iter().map(|v| v * f).collect::<Vec<f64>>())
    });
    let title = match &sc.lattice {
        LatticeSpec::Wedge { .. } if s.radial.is_some() => {
            format!("{}: base pressure at depth h = {}", sc.name, b.z)
        }
        _ => format!("{}: base at depth {}", sc.name, b.z),
    };
    let xa = match response_x_range(sc, &[&(x.clone(), y.clone(), None)]) {
        Some((a, b)) => xa.with_range(a, b),
        None => xa,
    };
    let mut plot = LinePlot::new(title, xa, ya);
    // A wedge under its own weight: the raw sites (the centreline notch and the fan's
    // site-to-site ripple show) and the lattice averaged over equal bins, which converges
    // to the continuum.
    let cells: Vec<f64> = match s.radial {
        Some((chi, _)) => b.cell_width.iter().map(|c| c / (chi * b.z)).collect(),
        None => Vec::new(),
    };
    let binned = (band.is_none() && s.radial.is_some()).then(|| binned_curve(&x, &y, &cells));
    plot = match (&band, &binned) {
        (Some((lo, hi)), _) => plot.with_series(Series::band(band_name(samples), &x, &y, lo, hi)),
        (None, Some((bx, by))) => plot
            .with_series(
                Series::points("lattice sites", &x, &y).with_color(svgplot::Rgb(150, 170, 200)),
            )
            .with_series(Series::line(
                format!("lattice, mean over {BASE_BINS} equal bins"),
                bx,
                by,
            )),
        (None, None) => plot.with_series(Series::line(plain_name(samples), &x, &y)),
    };
    if let Some((n, t)) = &theory {
        plot = plot.with_series(Series::line(n.clone(), &x, t).dashed());
    }
    let path = dir.join("base.svg");
    line_plot(&path, &plot)?;
    Ok(path)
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

fn profiles_plot(
    dir: &Path,
    sc: &Valid,
    out: &Outcome,
    samples: u64,
) -> Result<PathBuf, PlotError> {
    let s = Scaling::of(sc, out);
    let (xa, ya) = s.axes(sc);
    let mut all: Vec<&Profile> = out.profiles.iter().collect();
    all.push(&out.base);
    all.sort_by_key(|p| p.layer);
    all.dedup_by_key(|p| p.layer);
    let exact = exact_mean_of(sc, samples);
    let curves: Vec<(Curve, Option<Theory>)> = all
        .iter()
        .map(|p| {
            let th = theory_for(sc, p, exact.as_ref(), s.rho_g).map(|(n, t)| {
                let f = s.factor(p);
                (n, t.iter().map(|v| v * f).collect())
            });
            (curve(&s, p), th)
        })
        .collect();
    let title = if s.radial.is_some() {
        format!(
            "{}: profiles in radial scaling (they collapse if σ = ρg z s(x/χz))",
            sc.name
        )
    } else {
        format!("{}: profiles at every recorded depth", sc.name)
    };
    let xa = match response_x_range(sc, &curves.iter().map(|c| &c.0).collect::<Vec<_>>()) {
        Some((a, b)) => xa.with_range(a, b),
        None => xa,
    };
    let mut plot = LinePlot::new(title, xa, ya);
    plot.width = 960;
    // Radial scaling: one continuum curve serves every depth (draw the deepest).
    let one_theory = s.radial.is_some();
    for (i, (p, ((x, y, band), th))) in all.iter().zip(&curves).enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        let name = format!("z = {}", p.z);
        plot = match band {
            Some((lo, hi)) => plot.with_series(
                Series::band(format!("{name}: mean ± 1 s.e."), x, y, lo, hi).with_color(c),
            ),
            None => plot.with_series(
                Series::line(format!("{name}: {}", plain_name(samples)), x, y).with_color(c),
            ),
        };
        if let Some((n, t)) = th {
            if !one_theory {
                plot = plot.with_series(
                    Series::line(format!("{name}: {n}"), x, t)
                        .with_color(svgplot::Rgb(0, 0, 0))
                        .dashed(),
                );
            } else if i + 1 == all.len() {
                plot = plot.with_series(
                    Series::line(format!("{n} (any depth)"), x, t)
                        .with_color(svgplot::Rgb(0, 0, 0))
                        .dashed(),
                );
            }
        }
    }
    let path = dir.join("profiles.svg");
    line_plot(&path, &plot)?;
    Ok(path)
}

fn response_plot(dir: &Path, sc: &Valid, f: &ResponseField) -> Result<PathBuf, PlotError> {
    let load = &sc.load.point_loads[0];
    let title = format!(
        "{}: σzz below a point load at x = {}, layer {} ({})",
        sc.name, load.x, load.layer, f.source
    );
    let values = row_major(&f.sigma_zz);
    let mut map = Heatmap {
        x_axis: Axis::new("x").with_unit("layer spacings"),
        z_axis: Axis::new("depth z").with_unit("layer spacings"),
        value_label: "σzz [force / length]".into(),
        ..Heatmap::new(title, &f.x, &f.z, &values)
    };
    map.width = 1000;
    map.height = 640;
    // Sharp rays and diffusing ones differ by orders of magnitude: a logarithmic colour scale
    // over three decades shows both (signed, on a diverging map, where σzz < 0).
    map.scale = ColorScale::Log { decades: 3.0 };
    for r in predicted_rays(sc) {
        map = map.with_ray(r);
    }
    let path = dir.join("response.svg");
    heatmap(&path, &map)?;
    Ok(path)
}

fn write_field_csv(dir: &Path, f: &ResponseField) -> Result<PathBuf, PlotError> {
    use crate::units::{csv_number as n, header, RESPONSE_COLUMNS, RESPONSE_CSV};
    let mut s = header(&RESPONSE_COLUMNS) + "\n";
    for (z, row) in f.z.iter().zip(f.sigma_zz.rows()) {
        for (x, v) in f.x.iter().zip(row) {
            s += &format!("{},{},{}\n", n(*z), n(*x), n(*v));
        }
    }
    let path = dir.join(RESPONSE_CSV);
    crate::report::write_atomic(&path, s.as_bytes()).map_err(|e| PlotError::Io {
        path: path.clone(),
        source: std::io::Error::other(e.to_string()),
    })?;
    Ok(path)
}

fn force_histogram_plot(dir: &Path, sc: &Scenario, h: &HistogramDoc) -> Result<PathBuf, PlotError> {
    let title = format!(
        "{}: single-grain loads at layer {} ({} values, {} above v = {}, {} negative)",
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
            (Some(t), _) => hist = hist.with_theory(Series::line(n.clone(), &fine, t)),
            (None, Some(t)) => hist = hist.with_theory(Series::line(n.clone(), &centres, t)),
            _ => {}
        }
    }
    let path = dir.join("force_histogram.svg");
    histogram_plot(&path, &hist)?;
    Ok(path)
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

    /// The continuum overlay is in the lattice's units: scaled the same way, the two agree.
    #[test]
    fn continuum_overlay_matches_the_lattice_in_the_plotted_units() {
        for rule in [
            r#"{"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}"#,
            r#"{"kind": "trollope", "theta_deg": 30, "k": 0.4}"#,
        ] {
            let sc = crate::scenario::Scenario::from_json_str(&format!(
                r#"{{"lattice": {{"kind": "wedge", "layers": 120, "surface_slope": 1.7320508075688772, "construction": "poured"}}, "rule": {rule}}}"#
            ))
            .unwrap()
            .validate()
            .unwrap();
            let out = crate::engine::propagate(&sc).unwrap();
            let s = Scaling::of(&sc, &out);
            let (_, y, _) = curve(&s, &out.base);
            let (_, t) = theory_for(&sc, &out.base, None, s.rho_g).unwrap();
            let f = s.factor(&out.base);
            let n = y.len() as f64;
            let l1: f64 = y
                .iter()
                .zip(&t)
                .map(|(a, b)| (a - b * f).abs())
                .sum::<f64>()
                / n;
            let peak = y.iter().cloned().fold(0.0, f64::max);
            assert!(
                l1 < 0.03 * peak,
                "{rule}: mean |lattice − continuum| = {l1}, peak {peak}"
            );
        }
    }

    /// The heat map's axis order: `sigma_zz[[k, i]]` is σzz at depth `z[k]` and `x[i]`, read
    /// off the recorded profiles; `response_sigma_zz.csv` lists it row-major (z outer, x inner),
    /// as it did when the grid was a flat `Vec`.
    #[test]
    fn response_field_is_depths_by_x() {
        let sc = Scenario::from_json_str(
            r#"{"lattice": {"kind": "slab", "width": 41, "layers": 12}, "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5},
                "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 2, "fz": 1}]}}"#,
        )
        .unwrap()
        .validate()
        .unwrap();
        let mut out = crate::engine::propagate(&recording_scenario(&sc)).unwrap();
        let mut rows: Vec<Profile> = out.profiles.clone();
        rows.push(out.base.clone());
        let f = take_field(&sc, &mut out).unwrap();
        assert_eq!(f.sigma_zz.dim(), (f.z.len(), f.x.len()));
        assert!(f.sigma_zz.is_standard_layout());
        assert!(f.x.len() < 41, "cropped: {}", f.x.len());
        let mut checked = 0;
        for p in rows.iter().filter(|p| p.z > f.z[0]) {
            let k = f.z.iter().position(|&z| z == p.z).unwrap();
            for (i, &x) in f.x.iter().enumerate() {
                let j = p.x.iter().position(|&px| (px - x).abs() < 1e-9).unwrap();
                assert_eq!(f.sigma_zz[[k, i]], p.sigma_zz[j], "z = {}, x = {x}", p.z);
                checked += 1;
            }
        }
        assert!(checked > 100);
        // the rows above the load are zero
        assert!(f.sigma_zz.row(0).iter().all(|&v| v == 0.0));
        let dir = std::env::temp_dir().join(format!("fl-response-axes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = std::fs::read_to_string(write_field_csv(&dir, &f).unwrap()).unwrap();
        let flat = row_major(&f.sigma_zz);
        let nx = f.x.len();
        let mut old = String::from("z,x,sigma_zz\n");
        for (k, z) in f.z.iter().enumerate() {
            for (i, x) in f.x.iter().enumerate() {
                old += &format!("{z},{x},{}\n", flat[k * nx + i]);
            }
        }
        assert_eq!(csv, old);
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Cropping keeps the same columns of every depth as the flat-`Vec` crop did.
    #[test]
    fn crop_keeps_the_responding_columns() {
        let (nz, nx) = (3, 60);
        let x: Vec<f64> = (0..nx).map(|i| i as f64 - 30.0).collect();
        let z = vec![0.0, 1.0, 2.0];
        let flat: Vec<f64> = (0..nz * nx)
            .map(|q| {
                let (k, i) = (q / nx, q % nx);
                if (25..=27 + k).contains(&i) {
                    (q + 1) as f64
                } else {
                    0.0
                }
            })
            .collect();
        let f = ResponseField {
            x: x.clone(),
            z: z.clone(),
            sigma_zz: Array2::from_shape_vec((nz, nx), flat.clone()).unwrap(),
            source: "lattice",
        };
        let c = crop_field(f);
        // columns 25 ..= 29 respond, margin 2
        let (a, b) = (23, 31);
        assert_eq!(c.x, x[a..=b].to_vec());
        assert_eq!(c.z, z);
        let old: Vec<f64> = flat
            .chunks_exact(nx)
            .flat_map(|row| row[a..=b].iter().copied())
            .collect();
        assert_eq!(row_major(&c.sigma_zz).as_ref(), old.as_slice());
        assert_eq!(c.sigma_zz.dim(), (nz, b - a + 1));
        assert_eq!(c.sigma_zz[[2, 29 - a]], (2 * nx + 29 + 1) as f64);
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
