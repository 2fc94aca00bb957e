//! A silo's lattice against Janssen and the OSL model (`comparison.janssen`): the measured mean
//! vertical stress `Σ fz / W` of every recorded profile and the base against Janssen's
//! exponential and the hyperbolic model's reflected characteristics, the deep saturation, and
//! the base's centre against its edge. When the lattice saturates elsewhere than Janssen's
//! `ρgW/(2Kμw)`, a warning says so: the measurement is what the rule gives.

use crate::continuum::janssen::Silo;
use crate::engine::{Outcome, Profile};
use crate::theory::JanssenTheory;
use serde::Serialize;

/// Relative tolerance of the deep mean vertical stress against Janssen's saturation.
pub const SATURATION_TOLERANCE: f64 = 0.01;

/// Saturated: the fill below the heap is at least this many decay lengths deep.
const SATURATED_LENGTHS: f64 = 8.0;

/// Half-width of the centre band and inner edge of the edge bands, as fractions of `W`.
const CENTRE_BAND: f64 = 0.1;
const EDGE_BAND: f64 = 0.4;

/// `comparison.janssen`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct JanssenComparison {
    /// Depths (profile layers and the base).
    pub depths: Vec<f64>,
    /// The lattice's mean vertical stress `Σ fz / W` at `depths`.
    pub measured_mean: Vec<f64>,
    /// `(measured − Janssen)/saturation` at `depths`.
    pub janssen_diff: Vec<f64>,
    /// Largest `|janssen_diff|`.
    pub max_janssen_diff: f64,
    /// `(measured − hyperbolic model)/saturation` at `depths` (sieved fills).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hyperbolic_diff: Option<Vec<f64>>,
    /// Largest `|hyperbolic_diff|`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_hyperbolic_diff: Option<f64>,
    /// The decay length used for `saturated`: Janssen's `ℓ`, or the hyperbolic model's
    /// `round_trip / ln(1/|r_R r_L|)` where that is longer.
    pub decay_length: f64,
    /// The base lies at least 8 decay lengths below the fill level.
    pub saturated: bool,
    /// Base mean against Janssen's saturation, `(measured − σ∞)/σ∞`.
    pub saturation_diff: f64,
    /// Base mean against the deep OSL state's mean (differs from Janssen for poured μ ≠ 0).
    pub deep_mean_diff: f64,
    /// Janssen's K the lattice implies at the base, `ρgW/(2 μw σ̄)` (meaningful when saturated).
    pub k_measured: f64,
    /// Tolerance of `saturation_diff` and `deep_mean_diff` when saturated.
    pub tolerance: f64,
    /// Base σzz averaged over `|x| ≤ 0.1 W` (cell-weighted).
    pub centre: f64,
    /// Base σzz averaged over `|x| ≥ 0.4 W`.
    pub edge: f64,
    /// The deep OSL state averaged over the same sites.
    pub deep_centre: f64,
    /// See `deep_centre`.
    pub deep_edge: f64,
    /// `fz/|fx|` of the left and right walls' totals (`tan φw` at every contact).
    pub wall_fz_over_fx: [f64; 2],
    /// The base's σzz against the reflected characteristics (`theory.base_profile`): the L1
    /// error relative to the profile's, site by site (`sites` = 1) and over bins of 2 … 8
    /// consecutive sites from the left wall. Single sites of a poured fill carry the centreline's
    /// site ripple (docs/silos.md); a bin over the ripple's period averages it out.
    pub base_l1_in_bins: Vec<BinnedL1>,
}

/// One entry of [`JanssenComparison::base_l1_in_bins`].
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct BinnedL1 {
    /// Consecutive sites per bin.
    pub sites: usize,
    /// `Σ_bins |Σ lattice − Σ theory| / Σ theory` over the whole bins.
    pub l1_rel: f64,
}

/// Largest bin of [`JanssenComparison::base_l1_in_bins`], in sites.
const MAX_BIN_SITES: usize = 8;

/// L1 of `l` against `p` over bins of `m` consecutive entries (the whole bins only).
fn l1_in_bins(l: &[f64], p: &[f64], m: usize) -> f64 {
    let n = l.len().min(p.len()) / m * m;
    let (mut d, mut t) = (0.0, 0.0);
    for i in (0..n).step_by(m) {
        let (a, b): (f64, f64) = (l[i..i + m].iter().sum(), p[i..i + m].iter().sum());
        d += (a - b).abs();
        t += b.abs();
    }
    if t > 0.0 {
        d / t
    } else {
        f64::NAN
    }
}

/// Cell-weighted mean of `f(x)` over the sites of `p` with `|x|/W` in `[lo, hi]`.
fn band(p: &Profile, w: f64, lo: f64, hi: f64, f: &dyn Fn(usize, f64) -> f64) -> f64 {
    let (mut s, mut c) = (0.0, 0.0);
    for (i, &x) in p.x.iter().enumerate() {
        let u = x.abs() / w;
        if u >= lo && u <= hi {
            let cw = p.cell_width.get(i).copied().unwrap_or(0.0);
            s += cw * f(i, x);
            c += cw;
        }
    }
    if c > 0.0 {
        s / c
    } else {
        f64::NAN
    }
}

/// The comparison of a silo run with `theory.janssen` (`j`), and the warnings it raises.
pub fn compare_janssen(out: &Outcome, j: &JanssenTheory) -> (JanssenComparison, Vec<String>) {
    let silo = Silo {
        eta: j.k,
        mu: j.mu,
        mu_w: j.mu_w,
        width: j.width,
        rho_g: j.rho_g,
        heap_chi: (j.fill_level > 0.0).then(|| 0.5 * j.width / j.fill_level),
        poured: j.construction == "poured",
    };
    let poured = silo.poured;
    let w = j.width;
    let mean_of = |p: &Profile| p.force_z.iter().sum::<f64>() / w;
    let measured: Vec<f64> = j
        .depths
        .iter()
        .map(|&z| {
            let layer = z.round() as usize;
            if layer == out.layers {
                mean_of(&out.base)
            } else {
                out.profiles
                    .iter()
                    .find(|p| p.layer == layer)
                    .map_or(f64::NAN, mean_of)
            }
        })
        .collect();
    let sat = j.saturation;
    let diff = |pred: &[f64]| -> Vec<f64> {
        measured
            .iter()
            .zip(pred)
            .map(|(m, p)| (m - p) / sat)
            .collect()
    };
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |a, d| a.max(d.abs()));
    let janssen_diff = diff(&j.janssen_mean);
    let hyperbolic_diff = j.hyperbolic_mean.as_ref().map(|h| diff(h));
    let mut decay = j.length;
    if let (Some(r), Some(trip)) = (j.reflection, j.round_trip_depth) {
        let g = (r[0] * r[1]).abs();
        if g > 0.0 && g < 1.0 {
            decay = decay.max(trip / (1.0 / g).ln());
        }
    }
    let base_mean = mean_of(&out.base);
    let saturated = out.layers as f64 - j.fill_level >= SATURATED_LENGTHS * decay;
    let saturation_diff = (base_mean - sat) / sat;
    let deep_mean_diff = (base_mean - j.deep.mean) / j.deep.mean;
    let b = &out.base;
    let centre = band(b, w, 0.0, CENTRE_BAND, &|i, _| b.sigma_zz[i]);
    let edge = band(b, w, EDGE_BAND, 1.0, &|i, _| b.sigma_zz[i]);
    let deep = |x: f64| silo.deep_szz(x, poured);
    let deep_centre = band(b, w, 0.0, CENTRE_BAND, &|_, x| deep(x));
    let deep_edge = band(b, w, EDGE_BAND, 1.0, &|_, x| deep(x));
    let ratio = |f: crate::engine::ForceXZ| f.fz / f.fx.abs();
    let wall_fz_over_fx = out
        .walls
        .map_or([f64::NAN; 2], |wl| [ratio(wl.left), ratio(wl.right)]);
    let theory: Vec<f64> =
        b.x.iter()
            .map(|&x| silo.stress(x, out.layers as f64).0)
            .collect();
    let base_l1_in_bins = (1..=MAX_BIN_SITES.min(b.x.len()))
        .map(|m| BinnedL1 {
            sites: m,
            l1_rel: l1_in_bins(&b.sigma_zz, &theory, m),
        })
        .collect();
    let mut warnings = Vec::new();
    let k_measured = j.rho_g * w / (2.0 * j.mu_w * base_mean);
    if saturated && saturation_diff.abs() > SATURATION_TOLERANCE {
        let why = if poured && j.mu != 0.0 {
            format!(
                "a poured fill's closure mirrors mu at the centreline, so its deep OSL state has mean (P - mu rho g W/4)/eta = {:.6} ({:+.2} % from the lattice)",
                j.deep.mean,
                100.0 * deep_mean_diff
            )
        } else {
            "the wall grains form a boundary layer about one grain wide (its share falls as 1/width; docs/silos.md)".to_string()
        };
        warnings.push(format!(
            "janssen: the lattice's mean vertical stress saturates at {base_mean:.6}, {:+.2} % from Janssen's rho g W/(2 K mu_w) = {sat:.6} with K = eta = {:.6} (the lattice implies K = {k_measured:.6}): {why}; trust the lattice",
            100.0 * saturation_diff,
            j.k
        ));
    }
    (
        JanssenComparison {
            depths: j.depths.clone(),
            max_janssen_diff: max_abs(&janssen_diff),
            janssen_diff,
            max_hyperbolic_diff: hyperbolic_diff.as_ref().map(|h| max_abs(h)),
            hyperbolic_diff,
            measured_mean: measured,
            decay_length: decay,
            saturated,
            saturation_diff,
            deep_mean_diff,
            k_measured,
            tolerance: SATURATION_TOLERANCE,
            centre,
            edge,
            deep_centre,
            deep_edge,
            wall_fz_over_fx,
            base_l1_in_bins,
        },
        warnings,
    )
}

/// The summary lines of a silo run (`janssen:`).
pub fn summary(c: &JanssenComparison, j: Option<&JanssenTheory>) -> String {
    let Some(j) = j else {
        return String::new();
    };
    let base = c.measured_mean.last().copied().unwrap_or(f64::NAN);
    let mut s = format!(
        "janssen: K = {:.6}, mu_w = {:.6}, l = W/(2 K mu_w) = {:.3}; base mean sigma_zz {:.6} against saturation {:.6} ({:+.3} %{}); max |lattice - Janssen| {:.3} % of saturation",
        j.k,
        j.mu_w,
        j.length,
        base,
        j.saturation,
        100.0 * c.saturation_diff,
        if c.saturated { "" } else { ", not yet saturated" },
        100.0 * c.max_janssen_diff
    );
    if let Some(h) = c.max_hyperbolic_diff {
        s += &format!(", against the reflected characteristics {:.3} %", 100.0 * h);
    }
    if let (Some(site), Some(best)) = (
        c.base_l1_in_bins.first(),
        c.base_l1_in_bins
            .iter()
            .filter(|b| b.l1_rel.is_finite())
            .min_by(|a, b| a.l1_rel.total_cmp(&b.l1_rel)),
    ) {
        s += &format!(
            "\njanssen: base against the reflected characteristics: L1 {:.3} % site by site, {:.3} % over bins of {} sites (the smallest of 1 to {MAX_BIN_SITES})",
            100.0 * site.l1_rel,
            100.0 * best.l1_rel,
            best.sites
        );
        if site.l1_rel > 2.0 * best.l1_rel && site.l1_rel > 0.05 {
            s += if j.construction == "poured" {
                ": single sites carry the centreline's site ripple, which binning over its period averages out (docs/silos.md)"
            } else {
                ": single sites ripple about the profile, which binning averages out"
            };
        }
    }
    s += &format!(
        "\njanssen: base centre {:.6} edge {:.6} (centre/edge {:.4}); deep OSL state {:.6} and {:.6} ({:.4})\n",
        c.centre,
        c.edge,
        c.centre / c.edge,
        c.deep_centre,
        c.deep_edge,
        c.deep_centre / c.deep_edge
    );
    s
}
