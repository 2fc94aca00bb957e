//! The Coulomb verdict: how much friction the coarse-grained stress field mobilises, and
//! whether a cohesionless material of friction angle φ could carry it.
//!
//! # The mobilised friction angle
//! In each bin, from the coarse-grained stress (compression positive), with the mean stress
//! `p = (σxx + σzz)/2` and the Mohr-circle radius `R = √(((σxx − σzz)/2)² + σxz²)`:
//!
//! - `sin φ_mob = R / p` for a **compressive** state (`p > 0` and both principal stresses
//!   `p ± R ≥ 0`, i.e. `R < p`): the friction angle a Mohr–Coulomb material needs to carry the
//!   state without yielding;
//! - `φ_mob = 90°` for a **tensile** or uniaxial state (`p ≤ 0`, or the minor principal stress
//!   `p − R ≤ 0`): no cohesionless material carries a pull, so such a bin always fails (it is
//!   counted as failing for every φ < 90°);
//! - `NaN` (`null` in result.json, an empty field in field.csv) for a bin without stress (`p = R = 0`:
//!   no contact force was booked in it).
//!
//! # The verdict
//! [`coulomb_verdict`] takes the bins that are **counted**: covered by grains to at least
//! [`MIN_FILL`] (half) of their area, and carrying a stress (`max(|p|, R)`) above
//! [`STRESS_FLOOR`] times the largest in the field. Bins cut by the free surface hold a few
//! grains with one or two loaded bonds each, whose angle is a property of the discrete surface,
//! not of the material (it reaches 90° on the outermost grains, which have a single loaded
//! bond); bins outside a point load's light cone hold nothing or rounding noise. A pile is
//! **admissible** when every counted bin mobilises at most `φ + TOLERANCE_DEG`: the tolerance
//! [`TOLERANCE_DEG`] absorbs the lattice's discreteness where the continuum is exactly at
//! incipient failure (the outer sector of a pile at repose). The fraction above φ is by area:
//! the grain-covered area (`fill × bin area`) of the counted bins above `φ + TOLERANCE_DEG` over
//! that of all counted bins.

use super::StressField;
use crate::scenario::MaterialSpec;
use serde::Serialize;

/// Smallest fill (fraction of a bin's area covered by grain cells) of a counted bin.
pub const MIN_FILL: f64 = 0.5;

/// Bins whose stress magnitude `max(|p|, R)` is at most this fraction of the field's largest are
/// not counted (no load, or rounding noise).
pub const STRESS_FLOOR: f64 = 1e-9;

/// A counted bin fails when it mobilises more than `friction_deg + TOLERANCE_DEG`.
pub const TOLERANCE_DEG: f64 = 0.25;

/// The mobilised friction angle in degrees of the stress `(σxx, σzz, σxz)` (see the module
/// docs): `asin(R/p)` for compressive states, 90 for tensile or uniaxial ones, NaN without
/// stress.
pub fn mobilised_deg(sxx: f64, szz: f64, sxz: f64) -> f64 {
    let p = 0.5 * (sxx + szz);
    let r = (0.25 * (sxx - szz) * (sxx - szz) + sxz * sxz).sqrt();
    if p == 0.0 && r == 0.0 {
        f64::NAN
    } else if p > 0.0 && r < p {
        (r / p).asin().to_degrees()
    } else if p.is_nan() || r.is_nan() {
        f64::NAN
    } else {
        90.0
    }
}

/// The continuum's mobilised angle in degrees in the **outer sector** of an OSL wedge (the
/// sector between the free surface `x = χz` and the characteristic through the apex whose
/// upward trace leaves it, where both characteristics come from the free surface): there the
/// stress is `ρg (χz − x) (χη, χ − μ, η)/((χ − λ+)(χ − λ−))` for `(σxx, σzz, σxz)`, so
/// `sin φ_mob = √((χη − χ + μ)² + 4η²)/(χη + χ − μ)` (derivation in docs/physics.md, "Coulomb
/// verdict"). Sieved and poured piles share it (the centreline does not reach the outer
/// sector). FPA at repose φ (`η = 1`, `μ = −2 tan φ`, `χ = cot φ`) gives exactly φ.
pub fn outer_sector_mobilised_deg(eta: f64, mu: f64, chi: f64) -> f64 {
    let (xx, zz, xz) = (chi * eta, chi - mu, eta);
    mobilised_deg(xx, zz, xz)
}

/// The Coulomb verdict on a coarse-grained stress field (result.json's `coulomb`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoulombVerdict {
    /// Largest mobilised friction angle over the counted bins, degrees.
    pub max_mobilised_deg: f64,
    /// Centre x of the bin where it is reached (layer spacings).
    pub x: f64,
    /// Centre depth z of that bin (layer spacings).
    pub z: f64,
    /// `material.friction_deg`, or `null` when the scenario names no material.
    pub friction_deg: Option<f64>,
    /// Whether every counted bin mobilises at most `friction_deg + tolerance_deg` (`null`
    /// without a material).
    pub admissible: Option<bool>,
    /// Grain-covered area of the counted bins above `friction_deg + tolerance_deg` over that of
    /// all counted bins (`null` without a material).
    pub fraction_above: Option<f64>,
    /// How `fraction_above` is measured: `"area"` (fill × bin area).
    pub fraction_by: &'static str,
    /// [`TOLERANCE_DEG`].
    pub tolerance_deg: f64,
    /// [`MIN_FILL`]: bins covered less are not counted.
    pub min_fill: f64,
    /// Number of counted bins.
    pub counted_bins: usize,
    /// Number of bins of the field.
    pub bins: usize,
    /// Where the bins come from ([`StressField::source`]).
    pub field_source: &'static str,
    /// The summary's warning when the pile is not admissible (see [`CoulombVerdict::warning`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warning: Option<String>,
}

impl CoulombVerdict {
    /// The warning when the pile could not stand (`admissible == Some(false)`).
    fn make_warning(&self) -> Option<String> {
        let phi = self.friction_deg?;
        if self.admissible != Some(false) {
            return None;
        }
        Some(format!(
            "Coulomb: the pile mobilises up to {:.2} deg of friction (at x = {:.1}, z = {:.1}) against material.friction_deg = {phi}: {:.1} % of it (by area) is above {phi} + {} deg; a material of that friction angle could not stand in this state",
            self.max_mobilised_deg,
            self.x,
            self.z,
            100.0 * self.fraction_above.unwrap_or(0.0),
            self.tolerance_deg,
        ))
    }
}

/// Whether bin `i` of `field` is counted by the verdict, given the field's largest stress
/// magnitude `smax`.
fn counted(field: &StressField, i: usize, smax: f64) -> bool {
    let fill = field.fill()[i];
    let m = magnitude(field, i);
    fill >= MIN_FILL && m > STRESS_FLOOR * smax && field.mobilised_deg()[i].is_finite()
}

/// `max(|p|, R)` of bin `i`.
fn magnitude(field: &StressField, i: usize) -> f64 {
    let (xx, zz, xz) = (
        field.sigma_xx()[i],
        field.sigma_zz()[i],
        field.sigma_xz()[i],
    );
    let p = 0.5 * (xx + zz);
    let r = (0.25 * (xx - zz) * (xx - zz) + xz * xz).sqrt();
    p.abs().max(r)
}

/// Which bins of `field` the verdict counts (see the module docs).
pub fn counted_bins(field: &StressField) -> Vec<bool> {
    let smax = (0..field.len())
        .map(|i| magnitude(field, i))
        .filter(|m| m.is_finite())
        .fold(0.0, f64::max);
    (0..field.len()).map(|i| counted(field, i, smax)).collect()
}

/// The verdict on `field` for `material` (see the module docs); `None` when no bin is counted.
pub fn coulomb_verdict(
    field: &StressField,
    material: Option<&MaterialSpec>,
) -> Option<CoulombVerdict> {
    let mask = counted_bins(field);
    let phi = field.mobilised_deg();
    let (x, z, fill) = (field.x(), field.z(), field.fill());
    let mut best: Option<usize> = None;
    for (i, _) in mask.iter().enumerate().filter(|(_, &c)| c) {
        if best.is_none_or(|b| phi[i] > phi[b]) {
            best = Some(i);
        }
    }
    let b = best?;
    let limit = material.map(|m| m.friction_deg + TOLERANCE_DEG);
    let fraction = limit.map(|lim| {
        let (mut above, mut all) = (0.0, 0.0);
        for (i, _) in mask.iter().enumerate().filter(|(_, &c)| c) {
            let a = fill[i] * field.bin_area(i);
            all += a;
            if phi[i] > lim {
                above += a;
            }
        }
        if all > 0.0 {
            above / all
        } else {
            0.0
        }
    });
    let mut v = CoulombVerdict {
        max_mobilised_deg: phi[b],
        x: x[b],
        z: z[b],
        friction_deg: material.map(|m| m.friction_deg),
        admissible: limit.map(|lim| phi[b] <= lim),
        fraction_above: fraction,
        fraction_by: "area",
        tolerance_deg: TOLERANCE_DEG,
        min_fill: MIN_FILL,
        counted_bins: mask.iter().filter(|&&c| c).count(),
        bins: field.len(),
        field_source: field.source(),
        warning: None,
    };
    v.warning = v.make_warning();
    Some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mobilised_angle_of_simple_states() {
        // isotropic: no friction needed
        assert_eq!(mobilised_deg(2.0, 2.0, 0.0), 0.0);
        // principal stresses 3 and 1: sin φ = 1/2
        assert!((mobilised_deg(3.0, 1.0, 0.0) - 30.0).abs() < 1e-12);
        // rotated by 45°: σxx = σzz = 2, σxz = 1
        assert!((mobilised_deg(2.0, 2.0, 1.0) - 30.0).abs() < 1e-12);
        // uniaxial and tensile states: 90
        assert_eq!(mobilised_deg(0.0, 1.0, 0.0), 90.0);
        assert_eq!(mobilised_deg(-1.0, 2.0, 0.0), 90.0);
        assert_eq!(mobilised_deg(-1.0, -1.0, 0.0), 90.0);
        assert_eq!(mobilised_deg(1.0, 1.0, 2.0), 90.0);
        // no stress: undefined
        assert!(mobilised_deg(0.0, 0.0, 0.0).is_nan());
    }

    /// FPA at repose: the outer sector is exactly at incipient failure, for any φ.
    #[test]
    fn fpa_outer_sector_is_at_repose() {
        for phi in [5.0f64, 15.0, 25.0, 30.0, 35.0, 40.0] {
            let t = phi.to_radians().tan();
            let got = outer_sector_mobilised_deg(1.0, -2.0 * t, 1.0 / t);
            assert!((got - phi).abs() < 1e-9, "{phi}: {got}");
        }
    }
}
