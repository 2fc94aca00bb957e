//! Continuum theory of stress propagation in a granular wedge (sandpile), independent of any
//! rule: the OSL model given η and μ (`osl.rs`), wedges solved along its characteristics
//! (`wedge.rs`) and point-load responses (`point.rs`).
//!
//! It only uses plain `f64`, slices and small `Serialize` structs, so its results can be compared
//! with the discrete lattice simulators and dumped to JSON; each rule's constructor of its
//! continuum model lives with the rule (`src/rules/<rule>/continuum.rs`).
//!
//! # Conventions
//! `z` points down (depth), `x` is horizontal, angles are measured from the vertical and
//! compression is positive. `rho_g` is the body force per unit area (ρg). The wedge has its
//! apex at `x = 0, z = 0` and half-width `chi * h` at depth `h` (`chi` is the "surface slope",
//! `chi = cot φ` for a pile at its angle of repose φ).
//!
//! Force balance in 2D:
//! `∂x σxx + ∂z σxz = 0`, `∂x σxz + ∂z σzz = ρg`.
//!
//! # OSL models and their characteristics
//! The OSL closure is `σxx = η σzz + μ s(x) σxz` with `s(x) = sign(x)` for a **poured** pile
//! (the rule is mirrored at the centreline) and `s(x) = 1` for a **sieved** pile (the same
//! constitutive law everywhere). Eliminating `σxx`, for `s = 1`:
//! `∂z σzz + ∂x σxz = ρg` and `∂z σxz + μ ∂x σxz + η ∂x σzz = 0`. For `R = η σzz + λ σxz`,
//! `(∂z + λ∂x) R = η ρg + (λ² − μλ − η) ∂x σxz`, so along the straight characteristics
//! `dx/dz = λ±` (the roots of `λ² − μλ − η = 0`, with `λ+ + λ− = μ`, `λ+ λ− = −η`) the
//! Riemann variables obey `(∂z + λ± ∂x) R± = η ρg`. For `x < 0` in a poured pile the closure
//! has `−μ`, the slopes are `−λ∓` and the Riemann variables `η σzz − λ∓ σxz`.
//!
//! **Free surface.** On `x = ±χz` the outward normal is `∝ (±1, −χ)`; zero traction gives
//! `σxz = ±χ σzz`, `σxx = χ² σzz`, and with the closure `(χ² ∓ μχ − η) σzz = 0`. Unless the
//! surface is itself a characteristic, all stresses vanish there, so `R± = 0` on the surface
//! and `R± = η ρg (z − z_entry)` where `z_entry` is the depth at which the characteristic
//! through `(x, z)`, traced upward, leaves the pile through its surface.
//!
//! **Centreline matching (poured).** Force balance across the vertical line `x = 0` requires
//! continuity of the traction on it, i.e. of `σxz` and of `σxx`. With `sign(x)` in the
//! closure, continuity of `σxx` gives `η [σzz] = −2 μ σxz(0)`: `σzz` itself is continuous
//! only where `σxz(0) = 0` (as in the symmetric wedge, by symmetry), *not* in general. With
//! the incoming Riemann variables `A = η σzz + λ− σxz` (at `0+`) and `B = η σzz − λ− σxz`
//! (at `0−`) this gives `σxz(0) = (B − A)/(2λ+)` and the outgoing variables
//! `R+(0+) = A + (λ+ − λ−) σxz(0)`, `R−'(0−) = B − (λ+ − λ−) σxz(0)`
//! (see [`centreline_matching`]). For a single force ray hitting the centreline this is
//! exactly vector force balance at the junction used by [`point_response_poured`] (the unit
//! tests check the two against each other). On the free surface the conditions above assume
//! the surface is not itself a characteristic, which the validity conditions below ensure.
//!
//! # Closed forms
//! The wedge closed forms of docs/physics.md ([`symmetric_wedge_szz`]; a rule with a wedge solution
//! of its own keeps its closed form in its folder under `src/rules/`) are *derived* claims; the unit tests of this module confirm them (to 1e-9) against
//! independent integrations along the characteristics. [`poured_osl_wedge_szz`] is a
//! closed form derived in this module (docs/physics.md, "Poured OSL wedge: the dip"), also tested against the solver.
//!
//! # Validity of a wedge
//! The system is hyperbolic if `μ² + 4η > 0`; the Riemann inversion needs `η > 0` (then
//! `λ+ > 0 > λ−`). Sieved: both rays must lie inside the pile, `|λ±| < χ`. Poured: in the
//! right half only the outward ray `λ+` runs from the surface into the pile without reaching
//! the centreline first, so `λ+ < χ` is required, but the inward ray `λ−` always reaches the
//! centreline before the opposite surface and `|λ−| < χ` is **not** needed (FPA at φ > 30°
//! has `|λ−| > χ = cot φ` and is a valid poured wedge).

pub mod cone;
pub mod janssen;
mod osl;
mod point;
#[cfg(test)]
pub(crate) mod test_util;
mod wedge;

pub use osl::OslModel;
pub use point::{point_response, point_response_poured, Ray};
pub use wedge::{
    centreline_matching, integrate_upward, poured_osl_wedge_szz, radial_shape, surface_entry_depth,
    symmetric_wedge_szz, wedge_base_forces, wedge_base_profile, wedge_stress, BaseForces,
};

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors for invalid parameters of the continuum models.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ContinuumError {
    /// A parameter is NaN or infinite, or outside its allowed range.
    #[error("invalid parameter {name} = {value}")]
    InvalidParameter {
        /// Name of the parameter.
        name: &'static str,
        /// Value supplied.
        value: f64,
    },
    /// `μ² + 4η ≤ 0`: the equations are not hyperbolic (no real characteristics).
    #[error("not hyperbolic: mu^2 + 4 eta = {discriminant} <= 0")]
    NotHyperbolic {
        /// `μ² + 4η`.
        discriminant: f64,
    },
    /// `η ≤ 0`: the characteristics do not straddle the vertical and the Riemann variables
    /// do not determine the stress.
    #[error("eta = {eta} must be positive for the wedge solution")]
    NonPositiveEta {
        /// The model's `η`.
        eta: f64,
    },
    /// A characteristic ray would run out of the pile through its free surface.
    #[error("characteristic slope {slope} is not inside the pile (surface slope chi = {chi})")]
    RayOutsidePile {
        /// The offending slope `dx/dz`.
        slope: f64,
        /// The wedge surface slope χ.
        chi: f64,
    },
}

/// Result type of this module.
pub type ContinuumResult<T> = std::result::Result<T, ContinuumError>;

/// `value` if finite, else an [`ContinuumError::InvalidParameter`] naming it.
pub fn finite(name: &'static str, value: f64) -> ContinuumResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ContinuumError::InvalidParameter { name, value })
    }
}

/// `value` if positive and finite, else an error naming it.
pub fn positive(name: &'static str, value: f64) -> ContinuumResult<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ContinuumError::InvalidParameter { name, value })
    }
}

/// `value` if finite and not negative, else an error naming it.
pub fn non_negative(name: &'static str, value: f64) -> ContinuumResult<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ContinuumError::InvalidParameter { name, value })
    }
}

/// How the pile was built, which decides whether the OSL closure is mirrored at `x = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Construction {
    /// Same constitutive law everywhere: `σxx = η σzz + μ σxz`.
    Sieved,
    /// Poured from a point source: `σxx = η σzz + μ sign(x) σxz` (characteristics invert
    /// at the centreline).
    Poured,
}

impl Construction {
    /// The factor multiplying `μ σxz` in the closure at horizontal position `x`: 1 for
    /// [`Construction::Sieved`]; `sign(x)` for [`Construction::Poured`], with the value 0
    /// on the centreline itself (where `σxz = 0` in a symmetric wedge, so either choice
    /// gives the same `σxx`).
    pub fn closure_sign(self, x: f64) -> f64 {
        match self {
            Construction::Sieved => 1.0,
            Construction::Poured => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// A 2D stress tensor (compression positive).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Stress {
    /// Vertical normal stress σzz.
    pub szz: f64,
    /// Shear stress σxz.
    pub sxz: f64,
    /// Horizontal normal stress σxx.
    pub sxx: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::test_util::*;

    #[test]
    fn continuum_serializes() {
        let m = OslModel::fpa(30.0 * DEG);
        let s = wedge_stress(&m, Construction::Poured, 1.7, 1.0, 0.2, 1.0).unwrap();
        let rays = point_response_poured(&m, 0.3, 0.0, 1.0, 2.0).unwrap();
        let v = serde_json::json!({
            "model": m,
            "construction": Construction::Poured,
            "stress": s,
            "rays": rays,
            "forces": wedge_base_forces(&m, Construction::Poured, 1.7, 1.0, 1.0).unwrap(),
        });
        let text = serde_json::to_string(&v).unwrap();
        assert!(text.contains("\"eta\":1.0") && text.contains("\"Poured\""));
        let back: OslModel = serde_json::from_value(v["model"].clone()).unwrap();
        assert_eq!(back, m);
        let st: Stress = serde_json::from_value(v["stress"].clone()).unwrap();
        assert_eq!(st, s);
    }
}
