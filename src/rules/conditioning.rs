//! Conditioning of a rule's decomposition: how much it can amplify a grain's force into its bond
//! forces (rounding errors grow by the same factor). Each rule computes its condition number
//! from these helpers; a rule above [`CONDITION_MAX`] is refused with the admissible interval.
//!
//! | rule | condition number κ | singular when |
//! |---|---|---|
//! | symmetric (θL = θR = θ), asymmetric | 1 / sin(θL + θR) | bonds nearly parallel: θL + θR → 0° or 180° |
//! | three_neighbour | max(1 / sin θ, 1 / (cos θ + α)) | θ → 0° (diagonals vertical, Fx cannot be carried); θ → 90° with α = 0 |
//! | trollope | max(1 / sin θ, 1 / cos θ) | θ → 0° or θ → 90° |
//! | q_model | 1 | never (fractions in [0, 1]) |
//!
//!
//! Distributed parameters are judged at the worst value they can take ([`span`]).

use super::rule::{invalid, RuleError, ANGLE_RANGE};
use crate::noise::Param;

/// Largest accepted condition number of a rule's decomposition.
///
/// Measured (docs/hard-cases.md, "Conditioning"): on a walled slab with a horizontal point load the conservation
/// error reaches 1.3e-12 at κ ≈ 950 (θ = 89.94°) but stays below 6e-13 for κ ≤ 500.
pub const CONDITION_MAX: f64 = 500.0;

/// The worst-case interval of a parameter: the ends of a uniform or beta support, mean ± 5 std
/// for a normal.
pub fn span(p: &Param) -> (f64, f64) {
    match *p {
        Param::Fixed(v) => (v, v),
        Param::Uniform { lo, hi } | Param::Beta { lo, hi, .. } => (lo, hi),
        Param::Normal { mean, std } => (mean - 5.0 * std, mean + 5.0 * std),
    }
}

/// An angle's worst-case interval in degrees, clipped to (0°, 90°).
pub fn angle_span(p: &Param) -> (f64, f64) {
    let (a, b) = span(p);
    (a.max(ANGLE_RANGE.lo()), b.min(ANGLE_RANGE.hi()))
}

/// `1/x`, or +∞ for `x ≤ 0`.
pub fn inv(x: f64) -> f64 {
    if x > 0.0 {
        1.0 / x
    } else {
        f64::INFINITY
    }
}

/// The larger of `1/sin a` and `1/sin b` (degrees).
pub fn inv_sin_worst(a: f64, b: f64) -> f64 {
    inv(a.to_radians().sin()).max(inv(b.to_radians().sin()))
}

/// The angle (degrees) at which `1/sin` reaches [`CONDITION_MAX`].
pub fn min_angle() -> f64 {
    (1.0 / CONDITION_MAX).asin().to_degrees()
}

/// The first words of a conditioning error: κ and the limit.
pub fn too_large(kappa: f64) -> String {
    format!(
        "the decomposition's condition number is {kappa:.3e}, above the limit {CONDITION_MAX:e} (bond forces, and their rounding errors, would be amplified that much)"
    )
}

/// `kappa` if at most [`CONDITION_MAX`], else the error for the rule parameter `key` (at
/// `value`): [`too_large`], then `advice` (κ's formula and the admissible interval), which is
/// given the [`min_angle`].
pub fn within_limit(
    kappa: f64,
    key: &str,
    value: impl std::fmt::Display,
    advice: impl FnOnce(f64) -> String,
) -> Result<f64, RuleError> {
    if kappa <= CONDITION_MAX {
        return Ok(kappa);
    }
    let a_min = min_angle();
    Err(invalid(
        key,
        value,
        format!("{}: {}", too_large(kappa), advice(a_min)),
    ))
}
