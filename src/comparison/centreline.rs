//! The centreline of a wedge, measured site by site: `comparison.centreline` of result.json.
//!
//! A poured wedge's two halves are separate lattices that meet at x = 0; the junction that hands
//! a crossing bond to the other half leaves a notch (the sites nearest x = 0) and, with the linear
//! split, a ripple in the fan those sites feed (docs/continuum.md, "The centreline of a poured
//! wedge"). `comparison.base` measures the whole profile, where a band of a few sites weighs
//! 1/depth; this block measures the band itself, so a large site-wise error at the centre is
//! reported, not averaged away.
//!
//! Over the sites with `|x| < W`, `W = layers · min(r, χ)` (`r` the rule's largest outward bond
//! reach per layer: `tan θR` for a two-neighbour rule, the fan the centreline feeds), each half is
//! cut into bins of `m` consecutive sites from x = 0 outward (a site on x = 0 counts to the right
//! half; only full bins). A bin's lattice value is `Σ σzz c / Σ c` over its sites (`c` the cell
//! widths of the profile), its continuum value the same average of the predicted σzz at the
//! sites. Per `m` ∈ {1, 2, 4, 8}: `max_rel = max |l − p|/p` over the bins (and where), `l1_rel =
//! Σ |l − p| C / Σ p C` (`C` the bin's width), and `innermost_rel`, the signed `(l − p)/p` of the
//! innermost bin of larger error of the two halves (the notch). The ripple is measured on the
//! single sites of the fan `2 spacings ≤ |x| < W`: the largest and smallest `(l − p)/p`.

use crate::engine::Profile;
use crate::scenario::{Centreline, Construction, LatticeSpec, Valid};
use serde::Serialize;

/// Bin sizes, in sites, of [`CentrelineComparison::bins`].
pub const SITES: [usize; 4] = [1, 2, 4, 8];

/// Site-wise relative error above which the summary says that the sites at the centreline are not
/// the continuum's ([`CentrelineComparison::site_error_large`]).
pub const LARGE: f64 = 0.05;

/// The band near x = 0 at one bin size.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct CentreBins {
    /// Sites per bin (1: the raw sites).
    pub sites: usize,
    /// Largest `|l − p|/p` over the bins.
    pub max_rel: f64,
    /// Centre of the bin where it occurs.
    pub max_at_x: f64,
    /// `Σ |l − p| C / Σ p C` over the bins.
    pub l1_rel: f64,
    /// Signed `(l − p)/p` of the innermost bin (the half where it is larger in magnitude).
    pub innermost_rel: f64,
}

/// The centreline band of a wedge's base against the continuum.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct CentrelineComparison {
    /// The junction used (`lattice.centreline`).
    pub junction: Centreline,
    /// How the wedge was built.
    pub construction: Construction,
    /// `W`: the band is `|x| < W`.
    pub half_width: f64,
    /// One entry per bin size of [`SITES`] (bin sizes with no full bin are left out).
    pub bins: Vec<CentreBins>,
    /// The ripple: the largest and the smallest `(l − p)/p` of single sites in the fan
    /// `2 spacings ≤ |x| < W` (the notch's sites left out); `[0, 0]` if it holds no site.
    pub ripple_rel: [f64; 2],
    /// The raw sites' `max_rel` (`bins[0]`), for `sweep --quantity`.
    pub site_max_rel: f64,
    /// Whether the raw sites' `max_rel` exceeds [`LARGE`]: then single sites near x = 0 are
    /// not the continuum's, and `note` says so.
    pub site_error_large: bool,
    /// What a large site-wise error means, for the summary.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The centreline band of `base` against the predicted σzz on the same sites (`pred_zz`), for a
/// wedge under its own weight; `None` otherwise.
pub fn compare_centreline(
    sc: &Valid,
    base: &Profile,
    pred_zz: &[f64],
) -> Option<CentrelineComparison> {
    let LatticeSpec::Wedge {
        surface_slope,
        construction,
        centreline,
        ..
    } = sc.lattice
    else {
        return None;
    };
    if sc.is_point_response() || pred_zz.len() != base.x.len() {
        return None;
    }
    let reach = sc.shape().bond_dx.iter().fold(0.0f64, |m, v| m.max(*v));
    let w = sc.lattice.layers() as f64 * reach.min(surface_slope);
    let eps = 1e-9 * sc.shape().spacing;
    let idx = |right: bool| -> Vec<usize> {
        let mut v: Vec<usize> = (0..base.x.len())
            .filter(|&i| {
                let x = base.x[i];
                if right {
                    x > -eps && x < w
                } else {
                    x <= -eps && x > -w
                }
            })
            .collect();
        if !right {
            v.reverse();
        }
        v
    };
    let halves = [idx(true), idx(false)];
    let bins: Vec<CentreBins> = SITES
        .iter()
        .filter_map(|&m| band(base, pred_zz, &halves, m))
        .collect();
    let spacing = sc.shape().spacing;
    let fan: Vec<f64> = (0..base.x.len())
        .filter(|&i| {
            let a = base.x[i].abs();
            a >= 2.0 * spacing - eps && a < w && pred_zz[i] > 0.0
        })
        .map(|i| (base.sigma_zz[i] - pred_zz[i]) / pred_zz[i])
        .collect();
    let ripple_rel = if fan.is_empty() {
        [0.0, 0.0]
    } else {
        [
            fan.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)),
            fan.iter().fold(f64::INFINITY, |m, v| m.min(*v)),
        ]
    };
    let raw = *bins.first().filter(|b| b.sites == 1)?;
    let site_error_large = raw.max_rel > LARGE;
    let note = site_error_large.then(|| note(construction, centreline, &raw, &bins));
    Some(CentrelineComparison {
        junction: centreline,
        construction,
        half_width: w,
        bins,
        ripple_rel,
        site_max_rel: raw.max_rel,
        site_error_large,
        note,
    })
}

/// The band cut into bins of `m` sites.
fn band(base: &Profile, pred: &[f64], halves: &[Vec<usize>; 2], m: usize) -> Option<CentreBins> {
    let (mut max, mut at, mut num, mut den) = (0.0f64, 0.0, 0.0, 0.0);
    let mut inner: Option<f64> = None;
    let mut any = false;
    for half in halves {
        for (b, chunk) in half.chunks_exact(m).enumerate() {
            let c: f64 = chunk.iter().map(|&i| base.cell_width[i]).sum();
            if c <= 0.0 {
                continue;
            }
            let l = chunk
                .iter()
                .map(|&i| base.sigma_zz[i] * base.cell_width[i])
                .sum::<f64>()
                / c;
            let p = chunk
                .iter()
                .map(|&i| pred[i] * base.cell_width[i])
                .sum::<f64>()
                / c;
            if p.is_nan() || p <= 0.0 {
                continue;
            }
            any = true;
            let rel = (l - p) / p;
            if rel.abs() > max {
                max = rel.abs();
                at = chunk.iter().map(|&i| base.x[i]).sum::<f64>() / m as f64;
            }
            num += (l - p).abs() * c;
            den += p * c;
            if b == 0 && inner.is_none_or(|e| rel.abs() > e.abs()) {
                inner = Some(rel);
            }
        }
    }
    any.then(|| CentreBins {
        sites: m,
        max_rel: max,
        max_at_x: at,
        l1_rel: if den > 0.0 { num / den } else { 0.0 },
        innermost_rel: inner.unwrap_or(0.0),
    })
}

/// The summary's sentence on a large site-wise error at the centreline.
fn note(
    construction: Construction,
    junction: Centreline,
    raw: &CentreBins,
    bins: &[CentreBins],
) -> String {
    let binned: Vec<String> = bins
        .iter()
        .skip(1)
        .map(|b| format!("{} sites {:.1}%", b.sites, 100.0 * b.max_rel))
        .collect();
    let why = match (construction, junction) {
        (Construction::Sieved, _) => {
            "a sieved wedge's halves share one lattice (no junction error): this is the \
             lattice's own resolution of the continuum's kinks there; it falls with depth"
        }
        (_, Centreline::Linear) => {
            "the linear centreline junction leaves a notch and a ripple that do not shrink with depth; \
             read the base there binned, or use lattice.centreline = \"centre_grain\", whose \
             site-wise error shrinks with depth (docs/continuum.md)"
        }
        (_, Centreline::CentreGrain) => {
            "with the centre-grain junction this error falls about as 1/depth: the pile is too \
             shallow for single sites to match (docs/continuum.md)"
        }
    };
    format!(
        "single base sites near x = 0 are not the continuum's: up to {:.1}% off at x = {:.3} \
         (innermost {:+.1}%; averaged over {}); {why}",
        100.0 * raw.max_rel,
        raw.max_at_x,
        100.0 * raw.innermost_rel,
        binned.join(", ")
    )
}
