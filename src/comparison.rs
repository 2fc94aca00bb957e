//! How close the lattice came to the continuum: the `comparison` section of result.json.
//!
//! Everything measured here is read off the run's computed profiles and coarse-grained field,
//! never from the rule's formulas, so a comparison can fail.
//!
//! # Profile deviations
//! For a predicted profile `p_i` and the lattice's `l_i` on the same sites `x_i`, with cell
//! widths `c_i` (half the distance between the neighbouring sites; the spacing at the ends) and
//! scale `S = max_i |p_i|`:
//! - `max_rel = max_i |l_i − p_i| / S` (and `max_at_x`, where it occurs);
//! - `rms_rel = √(Σ c_i (l_i − p_i)² / Σ c_i) / S`;
//! - `l1_rel = Σ c_i |l_i − p_i| / Σ c_i |p_i|` (the relative L1 error of the profile);
//! - `l1_rel_binned`: the same after averaging both over 100 equal bins across the profile
//!   (x = 0 a bin edge; each site's value spread over its cell), i.e. the L1 error of the
//!   coarse-grained profile. Site-scale lattice patterns of zero mean (the three-neighbour
//!   rule's alternating mode, the modulated fan a poured pile's centreline feeds) drop out.
//!
//! σxz uses its own scale (σzz's when the predicted σxz vanishes identically, e.g. a slab).
//! `max_rel` is dominated by the sites next to kinks of the continuum profile (the rays through
//! the apex, a poured pile's centreline), where a lattice of spacing `s` differs by O(1) over a
//! width O(s); `l1_rel` measures the overall convergence (∝ 1/depth when only such bands err).
//!
//! # OSL fit
//! η and μ are fitted by least squares, `σxx = η σzz + μ s σxz` over the bins of the field
//! (`s = sign(x)` of the bin centre in a poured pile, else 1). Bins are used when they lie fully
//! inside the pile (`fill ≥ 0.999`) and, for an OSL rule with a row force (rectified Trollope),
//! do not touch the end of a row (the centreline of a wedge, a wall of a slab), whose contact is a boundary contact (shorter
//! than a row bond); with a Gaussian kernel in a poured pile, also not within
//! 5σ of the centreline, where the kernel mixes contacts of the two mirrored halves (box bins
//! hold one half each, see `coarse_graining`). If the shear data do not determine μ (e.g. a
//! uniform slab, σxz ≡ 0) only η is fitted; if every bin sees one stress direction (a point
//! response whose rays all have the same |slope|, e.g. in a poured wedge once the inward ray has
//! been refracted at the centreline) neither is, and `note` says so.
//!
//! # Rays of a point-load response
//! A profile is split into rays without knowing where they should be: the force profile `f_z` is
//! smoothed with the weights (¼, ½, ¼) (which removes the three-neighbour lattice's alternating
//! `k = π` pattern), sites with `|smoothed| > 10⁻³ max` form clusters (gaps of up to two sites
//! are bridged), the sites between two clusters are split at the midpoint in x (a site on it
//! counts half to each side, so a mirror-symmetric profile gives mirror-symmetric rays), and each
//! ray's
//! moments (`Σ f_z`, mean, variance of x weighted by `f_z`) are computed on the raw forces,
//! iteratively restricted to mean ± 8 standard deviations (+2 spacings) so that the small
//! residue between rays does not bias the variance through its lever arm. Measured rays are
//! matched to predicted ones in order of x when the counts agree, else each predicted ray to
//! the nearest unmatched measured one. `rates` compares, between the two deepest recorded depths,
//! the measured speed `Δx/Δd` and variance growth `Δ(width²)/Δd` of each ray with the predicted
//! ones.

pub mod centreline;
pub mod checks;
pub mod janssen;
pub mod strata;

use crate::coarse_graining::StressField;
use crate::continuum;
use crate::engine::{Outcome, Profile};
use crate::scenario::{Construction, FieldKernel, LatticeSpec, Valid};
use crate::theory::{self, PredictedRay, Theory};
use serde::Serialize;

/// Deviation of a lattice profile from a prediction (see the module docs for definitions).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Deviation {
    /// `max |l − p| / S`.
    pub max_rel: f64,
    /// Cell-weighted RMS of `l − p`, over `S`.
    pub rms_rel: f64,
    /// `Σ c |l − p| / Σ c |p|`.
    pub l1_rel: f64,
    /// The same L1 error after averaging both profiles over [`BINS`] equal bins spanning the
    /// profile (x = 0 a bin edge): `Σ_bins |∫(l − p)| / ∫|p|`.
    pub l1_rel_binned: f64,
    /// Where the largest deviation is.
    pub max_at_x: f64,
    /// `S = max |p|`.
    pub scale: f64,
}

/// Lattice and continuum at the site nearest the centreline.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Centre {
    /// Site position.
    pub x: f64,
    /// Lattice σzz.
    pub lattice: f64,
    /// Continuum σzz.
    pub theory: f64,
}

/// One profile against its prediction.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProfileComparison {
    /// Profile layer (the base is `layers`).
    pub layer: usize,
    /// σzz deviation.
    pub sigma_zz: Deviation,
    /// σxz deviation.
    pub sigma_xz: Deviation,
    /// Centreline values (wedges).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centre: Option<Centre>,
}

/// η and μ fitted from the coarse-grained field, next to the predicted ones.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OslFit {
    /// `output.field`, `default` (a wedge's default bins) or `sampled` (the internal sample of
    /// single layers).
    pub source: &'static str,
    /// Bins used.
    pub bins_used: usize,
    /// Bins left out (cut by the free surface, at the centreline of a poured pile, or holding the
    /// end of a row).
    pub bins_excluded: usize,
    /// Fitted η (None if the bins do not determine it, see `note`).
    pub eta: Option<f64>,
    /// Fitted μ (None if the bins do not determine it).
    pub mu: Option<f64>,
    /// Predicted η (OSL rules).
    pub eta_predicted: Option<f64>,
    /// Predicted μ (OSL rules).
    pub mu_predicted: Option<f64>,
    /// `√(Σ residual²) / √(Σ σxx²)` over the bins used.
    pub residual_rel: f64,
    /// The closure fitted.
    pub closure: &'static str,
    /// Why η or μ is undetermined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<&'static str>,
}

/// One ray found in a profile.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct MeasuredRay {
    /// Mean position (weighted by f_z).
    pub x: f64,
    /// Standard deviation of the position.
    pub width: f64,
    /// Σ f_z over the ray.
    pub fz: f64,
    /// Σ f_x over the ray.
    pub fx: f64,
    /// Position of the site with the largest |f_z|.
    pub peak_x: f64,
    /// Sites in the final window.
    pub sites: usize,
}

/// A predicted ray and the measured ray matched to it.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct RayMatch {
    /// Index into `predicted`.
    pub predicted: usize,
    /// Index into `measured`.
    pub measured: usize,
    /// Measured − predicted position.
    pub dx: f64,
    /// Measured − predicted width.
    pub dwidth: f64,
    /// (measured − predicted) f_z over |predicted f_z|.
    pub fz_rel: f64,
}

/// Rays at one depth.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RayDepth {
    /// Profile layer.
    pub layer: usize,
    /// Depth below the load.
    pub depth_below: f64,
    /// Rays found in the profile.
    pub measured: Vec<MeasuredRay>,
    /// Rays predicted.
    pub predicted: Vec<PredictedRay>,
    /// Matches.
    pub matches: Vec<RayMatch>,
}

/// Speed and spreading of one ray between two depths.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct RayRate {
    /// Predicted `Δx/Δd`.
    pub predicted_speed: f64,
    /// Measured `Δx/Δd`.
    pub measured_speed: f64,
    /// Predicted `Δ(width²)/Δd`.
    pub predicted_variance_rate: f64,
    /// Measured `Δ(width²)/Δd`.
    pub measured_variance_rate: f64,
}

/// Ray rates between two depths.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RayRates {
    /// Shallower profile layer.
    pub from_layer: usize,
    /// Deeper profile layer.
    pub to_layer: usize,
    /// One entry per predicted ray, ascending in x.
    pub rays: Vec<RayRate>,
}

/// The point-load response against its prediction.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RayComparison {
    /// Each recorded depth below the load (profiles, then the base).
    pub depths: Vec<RayDepth>,
    /// Speeds and spreading between the two deepest depths.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rates: Option<RayRates>,
    /// Largest |dx| over all matches.
    pub max_abs_dx: f64,
    /// Largest |fz_rel| over all matches.
    pub max_abs_fz_rel: f64,
    /// Whether every depth found as many rays as predicted.
    pub counts_agree: bool,
}

/// L1 deviation of one component of the coarse-grained field from the continuum field.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct FieldDeviation {
    /// `Σ_bins |σ_lattice − σ_continuum| / Σ_bins |σ_continuum|`.
    pub l1_rel: f64,
    /// `max_bins |σ_lattice − σ_continuum| / max_bins |σ_continuum|`.
    pub max_rel: f64,
}

/// The coarse-grained field against the continuum stress averaged over the same bins.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FieldComparison {
    /// `output.field`, `default` or `sampled`.
    pub source: &'static str,
    /// Bins compared (those fully inside the pile).
    pub bins: usize,
    /// σzz.
    pub sigma_zz: FieldDeviation,
    /// σxx (including the row forces of a rule that has them).
    pub sigma_xx: FieldDeviation,
    /// σxz.
    pub sigma_xz: FieldDeviation,
}

/// Compare a field's full box bins with the continuum stress averaged over the same bins
/// (wedges under their own weight). A bin of layers `kL … kL + L_k − 1` holds the bonds leaving
/// those layers, i.e. the depths `kL … kL + L_k`; the continuum is averaged over that rectangle
/// by the midpoint rule on `m × m` points (`m ≤ 16`, fewer for very large fields; the continuum
/// field is piecewise linear, so only cells cut by a ray through the apex err). Gaussian fields
/// are not compared (their x smoothing would have to be applied to the continuum too).
pub fn compare_field(sc: &Valid, field: &StressField) -> Option<FieldComparison> {
    if field.kernel == FieldKernel::Gaussian {
        return None;
    }
    let (z, fill) = (field.z(), field.fill());
    let idx: Vec<usize> = (0..field.len()).filter(|&i| fill[i] >= 0.999).collect();
    if idx.is_empty() {
        return None;
    }
    let m = ((5e6 / idx.len() as f64).sqrt().floor() as usize).clamp(1, 16);
    let lb = field.bin_layers as f64;
    let layers = sc.lattice.layers() as f64;
    let mut pred = Vec::with_capacity(idx.len());
    for &i in &idx {
        let (x0, x1) = field.x_range(i);
        // the bin's layers: z = kL + L_k/2 is its centre, L_k = min(L, layers − kL)
        let z_top = ((z[i] / lb).floor() * lb).min(layers);
        let lk = 2.0 * (z[i] - z_top);
        let pts: Vec<(f64, f64)> = (0..m * m)
            .map(|q| {
                let (a, b) = ((q % m) as f64 + 0.5, (q / m) as f64 + 0.5);
                (x0 + (x1 - x0) * a / m as f64, z_top + lk * b / m as f64)
            })
            .collect();
        let st = theory::stress_field(sc, &pts).ok()?;
        let n = st.len() as f64;
        pred.push(continuum::Stress {
            szz: st.iter().map(|s| s.szz).sum::<f64>() / n,
            sxz: st.iter().map(|s| s.sxz).sum::<f64>() / n,
            sxx: st.iter().map(|s| s.sxx).sum::<f64>() / n,
        });
    }
    let dev = |lat: &dyn Fn(usize) -> f64, th: &dyn Fn(&continuum::Stress) -> f64| {
        let (mut num, mut den, mut max, mut scale) = (0.0, 0.0, 0.0f64, 0.0f64);
        for (k, &i) in idx.iter().enumerate() {
            let e = (lat(i) - th(&pred[k])).abs();
            num += e;
            den += th(&pred[k]).abs();
            max = max.max(e);
            scale = scale.max(th(&pred[k]).abs());
        }
        FieldDeviation {
            l1_rel: if den > 0.0 { num / den } else { num },
            max_rel: if scale > 0.0 { max / scale } else { max },
        }
    };
    let (zz, xx, xz) = (field.sigma_zz(), field.sigma_xx(), field.sigma_xz());
    Some(FieldComparison {
        source: field.source(),
        bins: idx.len(),
        sigma_zz: dev(&|i| zz[i], &|s| s.szz),
        sigma_xx: dev(&|i| xx[i], &|s| s.sxx),
        sigma_xz: dev(&|i| xz[i], &|s| s.sxz),
    })
}

/// The `comparison` section of result.json.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Comparison {
    /// Base profile against the prediction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<ProfileComparison>,
    /// Each recorded profile against the continuum pile of its depth.
    pub profiles: Vec<ProfileComparison>,
    /// Fitted η, μ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub osl_fit: Option<OslFit>,
    /// The coarse-grained field against the continuum field averaged over the same bins (box
    /// fields of wedges under their own weight).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldComparison>,
    /// Point-load rays.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rays: Option<RayComparison>,
    /// Every fitted or measured constant against its prediction ([`checks`]).
    pub checks: Vec<checks::ConstantCheck>,
    /// Silos with frictional walls: the lattice against Janssen and the OSL model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub janssen: Option<janssen::JanssenComparison>,
    /// Wedges under their own weight: the base's band near x = 0, site by site and binned
    /// ([`centreline`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centreline: Option<centreline::CentrelineComparison>,
    /// A failing check or an unstable mean response, one sentence each (also printed in the
    /// summary as `warning:` lines).
    pub warnings: Vec<String>,
    /// Why something is missing.
    pub notes: Vec<String>,
}

/// Number of equal bins across a profile for [`Deviation::l1_rel_binned`].
pub const BINS: usize = 100;

/// `Σ_bins |∫_bin d| / norm` for the site values `d` spread uniformly over their cells `c`, with
/// [`BINS`] equal bins over `[−E, E]`, `E = max |x| + max c/2`.
fn binned_l1(x: &[f64], c: &[f64], d: &[f64], norm: f64) -> f64 {
    let cmax = c.iter().cloned().fold(0.0f64, f64::max);
    let e = x.iter().fold(0.0f64, |m, v| m.max(v.abs())) + 0.5 * cmax;
    if e <= 0.0 || norm <= 0.0 {
        return 0.0;
    }
    let w = 2.0 * e / BINS as f64;
    let mut bins = vec![0.0; BINS];
    for i in 0..x.len() {
        let (lo, hi) = (x[i] - 0.5 * c[i], x[i] + 0.5 * c[i]);
        if hi <= lo {
            continue;
        }
        let j0 = (((lo + e) / w).floor().max(0.0) as usize).min(BINS - 1);
        let j1 = (((hi + e) / w).floor().max(0.0) as usize).min(BINS - 1);
        for (j, bin) in bins.iter_mut().enumerate().take(j1 + 1).skip(j0) {
            let b0 = -e + j as f64 * w;
            let ov = hi.min(b0 + w) - lo.max(b0);
            if ov > 0.0 {
                *bin += d[i] * ov;
            }
        }
    }
    bins.iter().map(|b| b.abs()).sum::<f64>() / norm
}

/// Cell widths of a sorted grid: half the distance between neighbours, the gap at the ends.
fn cells(x: &[f64], spacing: f64) -> Vec<f64> {
    let m = x.len();
    (0..m)
        .map(|i| {
            if m < 2 {
                spacing
            } else if i == 0 {
                x[1] - x[0]
            } else if i + 1 == m {
                x[m - 1] - x[m - 2]
            } else {
                0.5 * (x[i + 1] - x[i - 1])
            }
        })
        .collect()
}

/// Deviation of `lattice` from `pred` on grid `x` with cell widths `c`; `fallback` supplies the
/// scale and L1 norm when the prediction vanishes identically.
pub fn deviation(
    x: &[f64],
    c: &[f64],
    lattice: &[f64],
    pred: &[f64],
    fallback: Option<(f64, f64)>,
) -> Deviation {
    let mut scale = pred.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut norm1: f64 = c.iter().zip(pred).map(|(c, p)| c * p.abs()).sum();
    if scale == 0.0 {
        if let Some((s, n)) = fallback {
            scale = s;
            norm1 = n;
        }
    }
    let (mut max, mut at, mut sq, mut l1, mut cw) = (0.0f64, 0.0, 0.0, 0.0, 0.0);
    for i in 0..x.len() {
        let e = (lattice[i] - pred[i]).abs();
        if e > max {
            max = e;
            at = x[i];
        }
        // in units of the scale: no overflow of e² for huge forces, no underflow for tiny ones
        let es = if scale > 0.0 { e / scale } else { e };
        sq += c[i] * es * es;
        l1 += c[i] * e;
        cw += c[i];
    }
    let div = |a: f64, b: f64| if b > 0.0 { a / b } else { a };
    let diff: Vec<f64> = lattice.iter().zip(pred).map(|(l, p)| l - p).collect();
    let binned = if norm1 > 0.0 {
        binned_l1(x, c, &diff, norm1)
    } else {
        binned_l1(x, c, &diff, 1.0)
    };
    Deviation {
        max_rel: div(max, scale),
        rms_rel: (sq / cw.max(f64::MIN_POSITIVE)).sqrt(),
        l1_rel: div(l1, norm1),
        l1_rel_binned: binned,
        max_at_x: at,
        scale,
    }
}

/// Compare one lattice profile with a predicted one on the same grid.
pub fn compare_profile(
    p: &Profile,
    pred_zz: &[f64],
    pred_xz: &[f64],
    spacing: f64,
    wedge: bool,
) -> ProfileComparison {
    let c = cells(&p.x, spacing);
    let zz = deviation(&p.x, &c, &p.sigma_zz, pred_zz, None);
    let n1: f64 = c.iter().zip(pred_zz).map(|(c, v)| c * v.abs()).sum();
    let xz = deviation(&p.x, &c, &p.sigma_xz, pred_xz, Some((zz.scale, n1)));
    let nearest = (0..p.x.len()).min_by(|&a, &b| p.x[a].abs().total_cmp(&p.x[b].abs()));
    let centre = if let (true, Some(i)) = (wedge, nearest) {
        Some(Centre {
            x: p.x[i],
            lattice: p.sigma_zz[i],
            theory: pred_zz[i],
        })
    } else {
        None
    };
    ProfileComparison {
        layer: p.layer,
        sigma_zz: zz,
        sigma_xz: xz,
        centre,
    }
}

/// Where the rows of a rule with a row force end (the centreline of a wedge, the walls of a
/// walled slab): the contact there is a boundary contact (shorter than a row bond, or a wall's),
/// so the bins holding it do not obey the bulk OSL relation, which holds grain by grain
/// elsewhere (`rules/trollope/rectified.rs`). Empty for rules without a row force or without an
/// OSL model (Trollope's own rule: its fit measures how far from OSL the whole field is).
///
/// Frictional walls (silos) likewise: a wall grain's contact at the wall friction angle is a
/// boundary contact, so the bins at the walls are left out for every rule.
fn row_ends(sc: &Valid) -> Vec<f64> {
    let d = crate::lattice::Domain::new(sc);
    if d.wall_tan.is_some() {
        return vec![-0.5 * wall_width(&d), 0.5 * wall_width(&d)];
    }
    if sc.rule.row_force_k().is_none() || !matches!(sc.rule.osl_model(), Ok(Some(_))) {
        return Vec::new();
    }
    let mut ends = Vec::new();
    for p in &d.parts {
        match p.extent {
            crate::lattice::Extent::Box { xmin, xmax, .. } => ends.extend([xmin, xmax]),
            crate::lattice::Extent::Wedge { .. } => ends.push(0.0),
            crate::lattice::Extent::Periodic { .. } => {}
        }
    }
    if d.aliased {
        let mirrored: Vec<f64> = ends.iter().map(|e| -e).collect();
        ends.extend(mirrored);
    }
    ends
}

/// Distance between the walls of a walled domain (0 for other domains).
fn wall_width(d: &crate::lattice::Domain) -> f64 {
    match d.parts.first().map(|p| p.extent) {
        Some(crate::lattice::Extent::Box { xmin, xmax, .. }) => xmax - xmin,
        _ => 0.0,
    }
}

/// Least-squares fit of `σxx = η σzz + μ s σxz` over the usable bins of a field.
///
/// Solved by modified Gram–Schmidt on the columns `(σzz, s σxz)` (stable when they are nearly
/// parallel). When every bin used sees the same stress direction (`s σxz = λ σzz` in all of
/// them, e.g. a point response whose rays all have slope ±λ) only `η + λμ` is determined and
/// both are reported as undetermined; when σxz vanishes (a uniform slab) only η is fitted.
pub fn fit_osl(sc: &Valid, field: &StressField) -> Option<OslFit> {
    let ends = row_ends(sc);
    let tol = sc.shape().spacing;
    let poured = match &sc.lattice {
        LatticeSpec::Wedge { construction, .. } => *construction == Construction::Poured,
        LatticeSpec::Slab { silo, .. } => silo.construction() == Construction::Poured,
    };
    let band = match field.kernel {
        FieldKernel::Gaussian => 5.0 * field.sigma.unwrap_or(0.0),
        FieldKernel::Box => 0.0,
    };
    let mut excluded = 0usize;
    let mut rows: Vec<[f64; 3]> = Vec::new();
    for (i, bin) in field.bins().rows().into_iter().enumerate() {
        let (lo, hi) = field.x_range(i);
        let zz = bin[StressField::SIGMA_ZZ];
        let xz = bin[StressField::SIGMA_XZ];
        let xx = bin[StressField::SIGMA_XX];
        if zz == 0.0 && xz == 0.0 && xx == 0.0 {
            continue;
        }
        let at_row_end = ends.iter().any(|&e| lo <= e + tol && hi >= e - tol);
        if bin[StressField::FILL] < 0.999
            || (poured && band > 0.0 && hi > -band && lo < band)
            || at_row_end
        {
            excluded += 1;
            continue;
        }
        let s = if poured {
            bin[StressField::X].signum()
        } else {
            1.0
        };
        rows.push([zz, s * xz, xx]);
    }
    let dot = |a: &dyn Fn(&[f64; 3]) -> f64, b: &dyn Fn(&[f64; 3]) -> f64| -> f64 {
        rows.iter().map(|r| a(r) * b(r)).sum()
    };
    let r11 = dot(&|r| r[0], &|r| r[0]).sqrt();
    if rows.is_empty() || r11 == 0.0 {
        return None;
    }
    let norm2 = dot(&|r| r[1], &|r| r[1]).sqrt();
    let r12 = dot(&|r| r[0] / r11, &|r| r[1]);
    // second column orthogonalised against the first
    let q2 = |r: &[f64; 3]| r[1] - r12 * r[0] / r11;
    let r22 = dot(&q2, &q2).sqrt();
    let c1 = dot(&|r| r[0] / r11, &|r| r[2]);
    let xx2 = dot(&|r| r[2], &|r| r[2]);
    let (eta, mu, note) = if norm2 <= 1e-12 * r11 {
        (
            Some(c1 / r11),
            None,
            Some("sigma_xz vanishes in every bin: mu is undetermined"),
        )
    } else if r22 <= 1e-9 * norm2 {
        (
            None,
            None,
            Some("every bin sees one stress direction (s sigma_xz = lambda sigma_zz): only eta + lambda mu is determined"),
        )
    } else {
        let c2 = dot(&|r| q2(r) / r22, &|r| r[2] - c1 * r[0] / r11);
        let mu = c2 / r22;
        (Some((c1 - r12 * mu) / r11), Some(mu), None)
    };
    let res2: f64 = match eta {
        Some(e) => rows
            .iter()
            .map(|r| {
                let d = r[2] - e * r[0] - mu.unwrap_or(0.0) * r[1];
                d * d
            })
            .sum(),
        None => rows
            .iter()
            .map(|r| {
                // the determined combination: σxx = (η + λμ) σzz
                let d = r[2] - (c1 / r11) * r[0];
                d * d
            })
            .sum(),
    };
    let model = sc.rule.osl_model().ok().flatten();
    Some(OslFit {
        source: field.source(),
        bins_used: rows.len(),
        bins_excluded: excluded,
        eta,
        mu,
        eta_predicted: model.map(|m| m.eta),
        mu_predicted: model.map(|m| m.mu),
        residual_rel: if xx2 > 0.0 {
            (res2 / xx2).sqrt()
        } else {
            res2.sqrt()
        },
        closure: if poured {
            "sigma_xx = eta sigma_zz + mu sign(x) sigma_xz"
        } else {
            "sigma_xx = eta sigma_zz + mu sigma_xz"
        },
        note,
    })
}

/// Split a force profile into rays and measure each (see the module docs). `x` ascending.
pub fn measure_rays(x: &[f64], fz: &[f64], fx: &[f64]) -> Vec<MeasuredRay> {
    if x.is_empty() {
        return Vec::new();
    }
    let smooth = smoothed(&fz[..x.len()]);
    let top = smooth.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if top == 0.0 {
        return Vec::new();
    }
    let clusters = clusters_above(&smooth, 1e-3 * top);
    let spacing = mean_spacing(x);
    let bounds = domain_bounds(x, &clusters);
    let profile = ForceProfile { x, fz, fx };
    clusters
        .iter()
        .enumerate()
        .filter_map(|(k, &(ca, _))| profile.measure_ray(x[ca], (bounds[k], bounds[k + 1]), spacing))
        .collect()
}

/// `fz` smoothed by the (¼, ½, ¼) filter, zero beyond the ends.
fn smoothed(fz: &[f64]) -> Vec<f64> {
    let m = fz.len();
    (0..m)
        .map(|i| {
            let l = if i > 0 { fz[i - 1] } else { 0.0 };
            let r = if i + 1 < m { fz[i + 1] } else { 0.0 };
            0.25 * l + 0.5 * fz[i] + 0.25 * r
        })
        .collect()
}

/// Clusters `[a, b]` of the sites where `|v| > thr`, bridging gaps of up to two sites.
fn clusters_above(v: &[f64], thr: f64) -> Vec<(usize, usize)> {
    let mut clusters: Vec<(usize, usize)> = Vec::new();
    for (i, v) in v.iter().enumerate() {
        if v.abs() > thr {
            match clusters.last_mut() {
                Some(c) if i <= c.1 + 3 => c.1 = i,
                _ => clusters.push((i, i)),
            }
        }
    }
    clusters
}

/// The mean site spacing of `x` (1 for a single site).
fn mean_spacing(x: &[f64]) -> f64 {
    let m = x.len();
    if m > 1 {
        (x[m - 1] - x[0]) / (m - 1) as f64
    } else {
        1.0
    }
}

/// Domain boundaries, one more than clusters: midway between consecutive clusters, infinite at
/// the ends; a site on a boundary is shared.
fn domain_bounds(x: &[f64], clusters: &[(usize, usize)]) -> Vec<f64> {
    let mut bounds = vec![f64::NEG_INFINITY];
    for w in clusters.windows(2) {
        bounds.push(0.5 * (x[w[0].1] + x[w[1].0]));
    }
    bounds.push(f64::INFINITY);
    bounds
}

/// A force profile: sites `x` (ascending) and the forces on them.
struct ForceProfile<'a> {
    x: &'a [f64],
    fz: &'a [f64],
    fx: &'a [f64],
}

impl ForceProfile<'_> {
    /// The ray of the domain `(xl, xr)` whose cluster peaks at `peak_x`: its moments over a
    /// window (first the domain) recentred on the ray's mean, 8 widths + 2 spacings on each
    /// side, until it stops moving (at most 8 times). `None` when no site was counted.
    fn measure_ray(&self, peak_x: f64, domain: (f64, f64), spacing: f64) -> Option<MeasuredRay> {
        let x = self.x;
        let (xl, xr) = domain;
        let tol = 1e-9 * spacing;
        let sites = x.partition_point(|&v| v < xl - tol)..x.partition_point(|&v| v <= xr + tol);
        let (mut wl, mut wr) = (xl, xr);
        let mut ray = MeasuredRay {
            x: 0.0,
            width: 0.0,
            fz: 0.0,
            fx: 0.0,
            peak_x,
            sites: 0,
        };
        for _ in 0..8 {
            let weight = |i: usize| site_weight(x[i], (wl, wr), domain, tol);
            let Some(moments) = self.moments(sites.clone(), &weight, peak_x) else {
                break;
            };
            ray = moments;
            let half = 8.0 * ray.width + 2.0 * spacing;
            let (nl, nr) = (ray.x - half, ray.x + half);
            if (nl - wl).abs() <= tol && (nr - wr).abs() <= tol {
                break;
            }
            (wl, wr) = (nl, nr);
        }
        (ray.sites > 0).then_some(ray)
    }

    /// The weighted moments of the profile over `sites`: Σ w f_z, its mean position and spread,
    /// Σ w f_x, the peak |f_z| (from `peak_x` when none is above 0) and the sites of non-zero
    /// weight. `None` when Σ w f_z = 0.
    fn moments(
        &self,
        sites: std::ops::Range<usize>,
        weight: &dyn Fn(usize) -> f64,
        peak_x: f64,
    ) -> Option<MeasuredRay> {
        let (x, fz, fx) = (self.x, self.fz, self.fx);
        let (mut m0, mut m1, mut f1, mut count) = (0.0, 0.0, 0.0, 0);
        let mut peak = (0.0f64, peak_x);
        for i in sites.clone() {
            let w = weight(i);
            if w == 0.0 {
                continue;
            }
            count += 1;
            m0 += w * fz[i];
            m1 += w * fz[i] * x[i];
            f1 += w * fx[i];
            if fz[i].abs() > peak.0 {
                peak = (fz[i].abs(), x[i]);
            }
        }
        if m0 == 0.0 {
            return None;
        }
        let mean = m1 / m0;
        let var: f64 = sites
            .map(|i| weight(i) * fz[i] * (x[i] - mean) * (x[i] - mean))
            .sum::<f64>()
            / m0;
        Some(MeasuredRay {
            x: mean,
            width: var.max(0.0).sqrt(),
            fz: m0,
            fx: f1,
            peak_x: peak.1,
            sites: count,
        })
    }
}

/// A site's weight in a ray: 0 outside the window `(wl, wr)` cut to the domain `(xl, xr)`
/// (within `tol`), ½ on a domain boundary (shared with the neighbouring ray), else 1.
fn site_weight(v: f64, (wl, wr): (f64, f64), (xl, xr): (f64, f64), tol: f64) -> f64 {
    let lo = wl.max(xl);
    let hi = wr.min(xr);
    if v < lo - tol || v > hi + tol {
        0.0
    } else if (v - xl).abs() <= tol || (v - xr).abs() <= tol {
        0.5
    } else {
        1.0
    }
}

/// Match measured rays to predicted ones (both ascending in x).
pub fn match_rays(measured: &[MeasuredRay], predicted: &[PredictedRay]) -> Vec<RayMatch> {
    let mk = |p: usize, m: usize| {
        let (pr, me) = (&predicted[p], &measured[m]);
        RayMatch {
            predicted: p,
            measured: m,
            dx: me.x - pr.x,
            dwidth: me.width - pr.width,
            fz_rel: if pr.fz != 0.0 {
                (me.fz - pr.fz) / pr.fz.abs()
            } else {
                me.fz
            },
        }
    };
    if measured.len() == predicted.len() {
        return (0..predicted.len()).map(|i| mk(i, i)).collect();
    }
    let mut order: Vec<usize> = (0..predicted.len()).collect();
    order.sort_by(|&a, &b| predicted[b].fz.abs().total_cmp(&predicted[a].fz.abs()));
    let mut taken = vec![false; measured.len()];
    let mut out = Vec::new();
    for p in order {
        let best = (0..measured.len()).filter(|&m| !taken[m]).min_by(|&a, &b| {
            (measured[a].x - predicted[p].x)
                .abs()
                .total_cmp(&(measured[b].x - predicted[p].x).abs())
        });
        if let Some(m) = best {
            taken[m] = true;
            out.push(mk(p, m));
        }
    }
    out.sort_by_key(|m| m.predicted);
    out
}

fn compare_rays(out: &Outcome, th: &Theory) -> Option<RayComparison> {
    let pr = th.point_response.as_ref()?;
    let mut depths = Vec::new();
    for set in &pr.depths {
        let prof = if set.layer == out.layers {
            &out.base
        } else {
            out.profiles.iter().find(|p| p.layer == set.layer)?
        };
        let measured = measure_rays(&prof.x, &prof.force_z, &prof.force_x);
        let matches = match_rays(&measured, &set.rays);
        depths.push(RayDepth {
            layer: set.layer,
            depth_below: set.depth_below,
            measured,
            predicted: set.rays.clone(),
            matches,
        });
    }
    let counts_agree = depths.iter().all(|d| d.measured.len() == d.predicted.len());
    let all = depths.iter().flat_map(|d| d.matches.iter());
    let max_abs_dx = all.clone().fold(0.0f64, |m, r| m.max(r.dx.abs()));
    let max_abs_fz_rel = all.fold(0.0f64, |m, r| m.max(r.fz_rel.abs()));
    let good: Vec<&RayDepth> = depths
        .iter()
        .filter(|d| d.measured.len() == d.predicted.len() && !d.predicted.is_empty())
        .collect();
    let rates = if good.len() >= 2 {
        let (a, b) = (good[good.len() - 2], good[good.len() - 1]);
        if a.predicted.len() == b.predicted.len() {
            let dd = b.depth_below - a.depth_below;
            Some(RayRates {
                from_layer: a.layer,
                to_layer: b.layer,
                rays: (0..b.predicted.len())
                    .map(|i| RayRate {
                        predicted_speed: (b.predicted[i].x - a.predicted[i].x) / dd,
                        measured_speed: (b.measured[i].x - a.measured[i].x) / dd,
                        predicted_variance_rate: (b.predicted[i].width.powi(2)
                            - a.predicted[i].width.powi(2))
                            / dd,
                        measured_variance_rate: (b.measured[i].width.powi(2)
                            - a.measured[i].width.powi(2))
                            / dd,
                    })
                    .collect(),
            })
        } else {
            None
        }
    } else {
        None
    };
    Some(RayComparison {
        depths,
        rates,
        max_abs_dx,
        max_abs_fz_rel,
        counts_agree,
    })
}

/// The full comparison of a run with the theory of its scenario.
pub fn compare(sc: &Valid, out: &Outcome, th: &Theory) -> Comparison {
    let mut notes = Vec::new();
    let wedge = matches!(sc.lattice, LatticeSpec::Wedge { .. });
    let spacing = out.column_spacing;
    let base = th
        .base_profile
        .as_ref()
        .map(|p| compare_profile(&out.base, &p.sigma_zz, &p.sigma_xz, spacing, wedge));
    if base.is_none() {
        notes.push("base: no continuum profile for this scenario (see theory.notes)".into());
    }
    let mut profiles = Vec::new();
    if th.base_profile.is_some() {
        for p in &out.profiles {
            match theory::stress_profile(sc, p.layer as f64, &p.x) {
                Ok(t) => {
                    profiles.push(compare_profile(p, &t.sigma_zz, &t.sigma_xz, spacing, wedge))
                }
                Err(e) => notes.push(format!("profile {}: {e}", p.layer)),
            }
        }
    }
    // strata: one closure per stratum, fitted in `strata` (comparison/strata.rs)
    let osl_fit = if sc.strata.is_empty() {
        out.field.as_ref().and_then(|f| fit_osl(sc, f))
    } else {
        None
    };
    if osl_fit.is_none() {
        notes.push(if sc.strata.is_empty() {
            "osl_fit: no usable field bins".into()
        } else {
            "osl_fit: strata have one closure each: fitted per stratum in result.json strata".into()
        });
    }
    let field = if th.base_profile.is_some() {
        out.field.as_ref().and_then(|f| compare_field(sc, f))
    } else {
        None
    };
    let rays = compare_rays(out, th);
    let checks = checks::all_checks(osl_fit.as_ref(), out, th, sc.rule.is_noisy());
    let mut warnings = checks::warnings(&checks, th);
    let janssen = th.janssen.as_ref().map(|j| {
        let (c, w) = janssen::compare_janssen(out, j);
        warnings.extend(w);
        c
    });
    let centreline = th
        .base_profile
        .as_ref()
        .and_then(|p| centreline::compare_centreline(sc, &out.base, &p.sigma_zz));
    Comparison {
        janssen,
        centreline,
        base,
        profiles,
        osl_fit,
        field,
        rays,
        checks,
        warnings,
        notes,
    }
}
