//! `base.svg` and `profiles.svg`: σzz profiles of a run against what theory says about them.
//!
//! What is drawn, back to front: the lattice (ensemble bands, the raw sites of a loaded wedge
//! as small markers, lines), then every theory curve on top of all of them (black, dashed, so
//! the lattice shows through the gaps and no theory line hides under a lattice one), then the
//! predicted rays of a point-load response as dotted vertical marks labelled with each ray's
//! share of the load ([`super::predicted::profile_prediction`]); rays with a width (the
//! q-model's diffusing peak, the three-neighbour rule's spreading rays) also get the Gaussian
//! they spread into as a theory curve.

use super::predicted::{profile_prediction, ProfilePrediction};
use super::{binned_curve, continuum_wedge_szz, is_point_response, BASE_BINS};
use crate::engine::{Outcome, Profile};
use crate::rules::rule::Continuum;
use crate::scenario::{Centreline, Construction, LatticeSpec, Scenario, Valid};
use std::path::{Path, PathBuf};
use svgplot::{line_plot, Axis, LinePlot, Mark, PlotError, Rgb, Series, PALETTE};

/// Colour of every theory curve (drawn dashed, on top).
const THEORY: Rgb = Rgb(0, 0, 0);
/// Colour of the predicted-ray marks.
const MARKS: Rgb = Rgb(0x55, 0x55, 0x55);
/// Legend text of the predicted-ray marks.
const MARK_NAME: &str = "predicted rays (label: share of the load)";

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

/// The prediction on profile `p` in the plotted units (σzz times the profile's factor); only
/// without radial scaling (a point-load response has none).
fn prediction(sc: &Valid, s: &Scaling, p: &Profile) -> Option<ProfilePrediction> {
    if s.radial.is_some() {
        return None;
    }
    let mut pr = profile_prediction(sc, p.layer, &p.x)?;
    let f = s.factor(p);
    if let Some(sp) = pr.spread.as_mut() {
        sp.iter_mut().for_each(|v| *v *= f);
    }
    Some(pr)
}

/// The marks of a prediction: one dotted line per ray, labelled with its share.
fn ray_marks(sc: &Valid, pr: &ProfilePrediction) -> Vec<Mark> {
    let name = if sc.rule.is_noisy() {
        "predicted mean rays"
    } else {
        MARK_NAME
    };
    pr.rays
        .iter()
        .map(|&(x, share, _)| {
            let label = share.map(|f| format!("{f:.2}")).unwrap_or_default();
            Mark::new(name, x, label, MARKS)
        })
        .collect()
}

/// Legend text of a prediction's Gaussian spread.
fn spread_name(pr: &ProfilePrediction) -> String {
    let widths: Vec<String> = pr
        .rays
        .iter()
        .filter(|r| r.2 > 0.0)
        .map(|r| format!("{:.3}", r.2))
        .collect();
    match widths.len() {
        1 => format!("predicted Gaussian (σ = {})", widths[0]),
        _ => "predicted Gaussian rays".to_string(),
    }
}

/// Legend text of a loaded wedge's raw sites: a poured wedge's names its centreline junction
/// (the notch and the ripple at x = 0 are the linear junction's; docs/continuum.md).
fn sites_name(sc: &Scenario) -> String {
    match sc.lattice {
        LatticeSpec::Wedge {
            construction: Construction::Poured,
            centreline,
            ..
        } => match centreline {
            Centreline::Linear => "lattice sites (linear centreline junction)".to_string(),
            Centreline::CentreGrain => "lattice sites (centre-grain junction)".to_string(),
        },
        _ => "lattice sites".to_string(),
    }
}

/// Plot the base profile with the theory on top, as `dir/base.svg`; `subtitle`
/// ([`super::subtitle`]) is appended to the title.
pub(super) fn base_plot_with(
    dir: &Path,
    sc: &Valid,
    out: &Outcome,
    samples: u64,
    subtitle: &str,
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
    let pred = prediction(sc, &s, b);
    let title = match &sc.lattice {
        LatticeSpec::Wedge { .. } if s.radial.is_some() => {
            format!("{}: base pressure at depth h = {}{subtitle}", sc.name, b.z)
        }
        _ => format!("{}: base at depth {}{subtitle}", sc.name, b.z),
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
        (Some((lo, hi)), _) => plot
            .with_series(Series::band(band_name(samples), &x, &y, lo, hi).with_color(PALETTE[0])),
        (None, Some((bx, by))) => plot
            .with_series(
                Series::points(sites_name(sc), &x, &y)
                    .with_color(Rgb(150, 170, 200))
                    .with_width(1),
            )
            .with_series(
                Series::line(format!("lattice, mean over {BASE_BINS} equal bins"), bx, by)
                    .with_color(PALETTE[0]),
            ),
        // wide and light, so the theory's black dashes on top leave it visible on both sides
        (None, None) => plot.with_series(
            Series::line(plain_name(samples), &x, &y)
                .with_color(Rgb(0x5b, 0xa3, 0xe0))
                .with_width(4),
        ),
    };
    if let Some((n, t)) = &theory {
        plot = plot.with_series(Series::line(n.clone(), &x, t).with_color(THEORY).dashed());
    }
    if let Some(pr) = &pred {
        if let Some(sp) = &pr.spread {
            let name = spread_name(pr);
            plot = plot.with_series(Series::line(name, &x, sp).with_color(THEORY).dashed());
        }
        for m in ray_marks(sc, pr) {
            plot = plot.with_mark(m);
        }
    }
    let path = dir.join("base.svg");
    line_plot(&path, &plot)?;
    Ok(path)
}

/// Plot every recorded profile with the theory on top, as `dir/profiles.svg`; `subtitle`
/// ([`super::subtitle`]) is appended to the title.
pub(super) fn profiles_plot(
    dir: &Path,
    sc: &Valid,
    out: &Outcome,
    samples: u64,
    subtitle: &str,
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
    let preds: Vec<Option<ProfilePrediction>> = all.iter().map(|p| prediction(sc, &s, p)).collect();
    let title = if s.radial.is_some() {
        format!(
            "{}: profiles in radial scaling (they collapse if σ = ρg z s(x/χz)){subtitle}",
            sc.name
        )
    } else {
        format!("{}: profiles at every recorded depth{subtitle}", sc.name)
    };
    let xa = match response_x_range(sc, &curves.iter().map(|c| &c.0).collect::<Vec<_>>()) {
        Some((a, b)) => xa.with_range(a, b),
        None => xa,
    };
    let mut plot = LinePlot::new(title, xa, ya);
    plot.width = 960;
    // The lattice first, every depth; then the theory on top of all of it. Radial scaling:
    // one continuum curve serves every depth (draw the deepest).
    let one_theory = s.radial.is_some();
    let mut theory: Vec<Series<'_>> = Vec::new();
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
                theory.push(Series::line(n.clone(), x, t).with_color(THEORY).dashed());
            } else if i + 1 == all.len() {
                theory.push(
                    Series::line(format!("{n} (any depth)"), x, t)
                        .with_color(THEORY)
                        .dashed(),
                );
            }
        }
        if let Some(pr) = &preds[i] {
            if let Some(sp) = &pr.spread {
                let name = if pr.rays.iter().filter(|r| r.2 > 0.0).count() == 1 {
                    "predicted Gaussian (σ ∝ √depth)".to_string()
                } else {
                    "predicted Gaussian rays".to_string()
                };
                theory.push(Series::line(name, x, sp).with_color(THEORY).dashed());
            }
        }
    }
    for t in theory {
        plot = plot.with_series(t);
    }
    for pr in preds.iter().flatten() {
        for m in ray_marks(sc, pr) {
            plot = plot.with_mark(m);
        }
    }
    let path = dir.join("profiles.svg");
    line_plot(&path, &plot)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
