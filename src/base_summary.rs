//! `base_summary` in result.json: a few scalars read off the base profile σzz(x), so that a
//! `sweep` (or a script) can follow the pressure under the apex without reading the arrays.
//!
//! - `centre_x`, `centre_sigma_zz`: the base site nearest x = 0 (the apex of a wedge, the column
//!   under a central point load) and its σzz;
//! - `max_sigma_zz`, `max_x`: the largest σzz of the base and where it is. Values within a
//!   relative 10⁻⁹ of the largest count as equal (a mirror-symmetric pile has its maximum twice,
//!   at ±x, up to rounding); of those, the site nearest x = 0 is taken, x ≥ 0 before x < 0;
//! - `dip = 1 − centre_sigma_zz / max_sigma_zz`: the depth of the pressure dip under the apex as
//!   a fraction of the maximum (0 when the centre carries the maximum, as in a hump; 1 when the
//!   centre carries nothing).
//!
//! - `centre_mean_sigma_zz`: σzz averaged over the centre window |x| ≤ W, W = [`WINDOW`] × the
//!   largest |x| of a base site (at least the [`MIN_WINDOW_SITES`] sites nearest x = 0): the
//!   window's vertical force over its width, `Σ force_z / Σ cell_width`;
//! - `dip_mean = 1 − centre_mean_sigma_zz / max_sigma_zz`: the dip of the averaged centre.
//!
//! The single site at the centreline of a poured wedge is a lattice artefact: it carries half
//! the continuum's σzz (σzz = 43.30 against 86.60 at 400 layers of `fpa_repose_30`, its
//! neighbours 83 to 89), so `dip` there measures that site, not the pile (0.70 against the
//! continuum's 0.40); `dip_mean` follows the continuum (0.38; the continuum averaged over the same
//! window, 0.37). Sweep `base_summary.dip_mean` for the physics (docs/ensembles.md).
//!
//! The block is left out when the base has no site or its largest σzz is not positive (nothing
//! presses on the base, so there is no maximum to compare with).

use crate::engine::Profile;
use serde::Serialize;

/// Half-width of the centre window, as a fraction of the largest |x| of a base site.
pub const WINDOW: f64 = 0.05;
/// The centre window holds at least this many sites (those nearest x = 0).
pub const MIN_WINDOW_SITES: usize = 5;

/// Values within this relative distance of the largest σzz count as the maximum.
pub const MAX_TIE_REL: f64 = 1e-9;

/// Scalars of the base profile (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BaseSummary {
    /// x of the base site nearest x = 0.
    pub centre_x: f64,
    /// σzz at that site.
    pub centre_sigma_zz: f64,
    /// The largest σzz of the base.
    pub max_sigma_zz: f64,
    /// Where it is (of near-equal maxima, the one nearest x = 0, x ≥ 0 first).
    pub max_x: f64,
    /// `1 − centre_sigma_zz / max_sigma_zz`.
    pub dip: f64,
    /// σzz averaged over the centre window (`Σ force_z / Σ cell_width` there).
    pub centre_mean_sigma_zz: f64,
    /// `1 − centre_mean_sigma_zz / max_sigma_zz`.
    pub dip_mean: f64,
}

/// The quantities of the block and their kinds, for result.json's `units.quantities` (listed
/// in [`crate::units`], which imports nothing of the engine).
pub use crate::units::BASE_SUMMARY_QUANTITIES as QUANTITIES;

impl BaseSummary {
    /// The summary of `base`, or `None` when it has no site or no positive σzz.
    pub fn of(base: &Profile) -> Option<BaseSummary> {
        let pairs = || base.x.iter().copied().zip(base.sigma_zz.iter().copied());
        let (centre_x, centre_sigma_zz) =
            pairs()
                .filter(|(x, s)| x.is_finite() && s.is_finite())
                .min_by(|a, b| a.0.abs().total_cmp(&b.0.abs()).then(b.0.total_cmp(&a.0)))?;
        let max = pairs()
            .filter(|(x, s)| x.is_finite() && s.is_finite())
            .map(|(_, s)| s)
            .fold(f64::NEG_INFINITY, f64::max);
        if max.is_nan() || max <= 0.0 {
            return None;
        }
        let (max_x, _) = pairs()
            .filter(|(x, s)| x.is_finite() && *s >= max * (1.0 - MAX_TIE_REL))
            .min_by(|a, b| a.0.abs().total_cmp(&b.0.abs()).then(b.0.total_cmp(&a.0)))?;
        let centre_mean_sigma_zz = centre_mean(base)?;
        Some(BaseSummary {
            centre_x,
            centre_sigma_zz,
            max_sigma_zz: max,
            max_x,
            dip: 1.0 - centre_sigma_zz / max,
            centre_mean_sigma_zz,
            dip_mean: 1.0 - centre_mean_sigma_zz / max,
        })
    }
}

/// σzz averaged over the centre window (see the module documentation).
fn centre_mean(base: &Profile) -> Option<f64> {
    let xmax = base.x.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let w = WINDOW * xmax;
    let mut by_distance: Vec<usize> = (0..base.x.len()).collect();
    by_distance.sort_by(|&a, &b| base.x[a].abs().total_cmp(&base.x[b].abs()));
    let (mut force, mut width) = (0.0, 0.0);
    for (k, &i) in by_distance.iter().enumerate() {
        if k >= MIN_WINDOW_SITES && base.x[i].abs() > w {
            break;
        }
        force += base.force_z.get(i)?;
        width += base.cell_width.get(i)?;
    }
    Some(force / width).filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(x: &[f64], s: &[f64]) -> Profile {
        let n = x.len();
        Profile {
            layer: 1,
            z: 1.0,
            x: x.to_vec(),
            sigma_zz: s.to_vec(),
            sigma_xz: vec![0.0; n],
            force_z: s.to_vec(),
            force_x: vec![0.0; n],
            cell_width: vec![1.0; n],
            sigma_zz_mean: None,
            sigma_zz_stderr: None,
            sigma_xz_mean: None,
            sigma_xz_stderr: None,
        }
    }

    #[test]
    fn a_dip_between_two_maxima() {
        // a symmetric dip: the maxima at ±2 differ only by rounding
        let b = profile(
            &[-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0],
            &[0.2, 1.0, 0.9, 0.6, 0.9, 1.0 - 1e-13, 0.2],
        );
        let s = BaseSummary::of(&b).unwrap();
        assert_eq!((s.centre_x, s.centre_sigma_zz), (0.0, 0.6));
        assert_eq!((s.max_sigma_zz, s.max_x), (1.0, 2.0));
        assert!((s.dip - 0.4).abs() < 1e-15, "{}", s.dip);
        // the window (|x| <= 0.15) holds the five sites nearest the centre
        let mean = (0.9 + 0.9 + 0.6 + 1.0 + 1.0 - 1e-13) / 5.0;
        assert!((s.centre_mean_sigma_zz - mean).abs() < 1e-12);
        assert!((s.dip_mean - (1.0 - mean)).abs() < 1e-12);
    }

    #[test]
    fn a_hump_has_no_dip_and_an_empty_base_no_summary() {
        let b = profile(&[-1.0, 0.0, 1.0], &[0.5, 2.0, 0.5]);
        let s = BaseSummary::of(&b).unwrap();
        assert_eq!((s.max_x, s.dip), (0.0, 0.0));
        // no site at x = 0: the nearest, x >= 0 first
        let b = profile(&[-0.5, 0.5, 1.5], &[1.0, 3.0, 4.0]);
        let s = BaseSummary::of(&b).unwrap();
        assert_eq!((s.centre_x, s.centre_sigma_zz, s.max_x), (0.5, 3.0, 1.5));
        assert!((s.dip - 0.25).abs() < 1e-15);
        assert_eq!(BaseSummary::of(&profile(&[], &[])), None);
        assert_eq!(BaseSummary::of(&profile(&[0.0, 1.0], &[0.0, -1.0])), None);
    }
}
