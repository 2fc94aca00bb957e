//! The OSL (oriented stress linearity) model given η and μ: its characteristics and checks.
//! Rule-specific constructors (`OslModel::symmetric`, ...) live with their rules.

use super::{finite, positive, Construction, ContinuumError, ContinuumResult};
use serde::{Deserialize, Serialize};

/// OSL (oriented stress linearity) continuum model: `σxx = η σzz + μ [sign(x)] σxz`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OslModel {
    /// η: ratio of horizontal to vertical normal stress on the vertical (σxz = 0).
    pub eta: f64,
    /// μ: coefficient of the shear stress in the closure.
    pub mu: f64,
}

impl OslModel {
    /// Model from its two coefficients.
    pub fn new(eta: f64, mu: f64) -> Self {
        OslModel { eta, mu }
    }

    /// Fixed principal axes (FPA) for angle of repose `phi`: `η = 1`, `μ = −2 tanφ`.
    /// The matching pile at repose has `chi = 1/tan φ`.
    pub fn fpa(phi: f64) -> Self {
        OslModel {
            eta: 1.0,
            mu: -2.0 * phi.tan(),
        }
    }

    /// `μ² + 4η`, positive for a hyperbolic model.
    pub fn discriminant(&self) -> f64 {
        self.mu * self.mu + 4.0 * self.eta
    }

    /// True if the model has two distinct real characteristics (`μ² + 4η > 0`).
    pub fn is_hyperbolic(&self) -> bool {
        self.eta.is_finite() && self.mu.is_finite() && self.discriminant() > 0.0
    }

    /// Characteristic slopes `(λ+, λ−)`, `λ = dx/dz`, roots of `λ² − μλ − η = 0` for
    /// `x > 0` (`λ+ > λ−`; `λ+ > 0 > λ−` when `η > 0`). Computed without cancellation.
    /// NaN if the model is not hyperbolic.
    pub fn slopes(&self) -> (f64, f64) {
        let d = self.discriminant();
        if !self.is_hyperbolic() {
            return (f64::NAN, f64::NAN);
        }
        let s = d.sqrt();
        if self.mu >= 0.0 {
            let lp = 0.5 * (self.mu + s);
            (lp, -self.eta / lp)
        } else {
            let lm = 0.5 * (self.mu - s);
            (-self.eta / lm, lm)
        }
    }

    /// Checks that the model is hyperbolic with `η > 0` (the Riemann variables then
    /// determine the stress and `λ+ > 0 > λ−`).
    pub fn check(&self) -> ContinuumResult<()> {
        finite("eta", self.eta)?;
        finite("mu", self.mu)?;
        if !self.is_hyperbolic() {
            return Err(ContinuumError::NotHyperbolic {
                discriminant: self.discriminant(),
            });
        }
        if self.eta <= 0.0 {
            return Err(ContinuumError::NonPositiveEta { eta: self.eta });
        }
        Ok(())
    }

    /// Checks that a wedge of surface slope `chi` can be solved by characteristics:
    /// [`OslModel::check`] plus, for [`Construction::Sieved`], `|λ±| < χ`, and for
    /// [`Construction::Poured`], `λ+ < χ` (the inward ray reaches the centreline first, see
    /// the module documentation).
    pub fn check_wedge(&self, construction: Construction, chi: f64) -> ContinuumResult<()> {
        self.check()?;
        positive("chi", chi)?;
        let (lp, lm) = self.slopes();
        if lp >= chi {
            return Err(ContinuumError::RayOutsidePile { slope: lp, chi });
        }
        if construction == Construction::Sieved && lm <= -chi {
            return Err(ContinuumError::RayOutsidePile { slope: lm, chi });
        }
        Ok(())
    }

    /// The closure: `σxx = η σzz + μ s(x) σxz` (see [`Construction::closure_sign`]).
    pub fn closure_sxx(&self, construction: Construction, x: f64, szz: f64, sxz: f64) -> f64 {
        self.eta * szz + self.mu * construction.closure_sign(x) * sxz
    }

    /// Vertical force components `(f+, f−)` that a force `(fx, fz)` puts on the rays of
    /// slope `λ+` and `λ−` (each ray carries a force along itself, `(λ f, f)`):
    /// `f+ + f− = fz`, `λ+ f+ + λ− f− = fx`. Requires a hyperbolic model.
    pub fn ray_forces(&self, fx: f64, fz: f64) -> (f64, f64) {
        let (lp, lm) = self.slopes();
        let d = lp - lm;
        ((fx - lm * fz) / d, (lp * fz - fx) / d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::test_util::*;
    use crate::continuum::*;
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    #[test]
    fn continuum_slopes_solve_characteristic_equation() {
        for m in [
            OslModel::new(0.7, -3.0),
            OslModel::new(0.7, 3.0),
            OslModel::new(1e-6, -50.0),
            OslModel::fpa(35.0 * DEG),
            OslModel::symmetric(30.0 * DEG),
        ] {
            let (lp, lm) = m.slopes();
            assert!(lp > 0.0 && lm < 0.0);
            for l in [lp, lm] {
                assert_abs_diff_eq!(
                    l * l - m.mu * l - m.eta,
                    0.0,
                    epsilon = 1e-12 * (1.0 + l * l)
                );
            }
            assert_relative_eq!(lp + lm, m.mu, epsilon = 1e-12, max_relative = 1e-12);
            assert_relative_eq!(lp * lm, -m.eta, max_relative = 1e-12);
        }
        // Asymmetric lattice: rays x = +z tanθR and x = −z tanθL.
        let (tl, tr) = (32.0 * DEG, 18.0 * DEG);
        let (lp, lm) = OslModel::asymmetric(tl, tr).slopes();
        assert_relative_eq!(lp, tr.tan(), max_relative = 1e-14);
        assert_relative_eq!(lm, -tl.tan(), max_relative = 1e-14);
        // Not hyperbolic.
        let bad = OslModel::new(-1.0, 1.0);
        assert!(!bad.is_hyperbolic());
        assert!(bad.slopes().0.is_nan());
        assert!(matches!(
            bad.check(),
            Err(ContinuumError::NotHyperbolic { .. })
        ));
        assert!(matches!(
            OslModel::new(-0.1, 1.0).check(),
            Err(ContinuumError::NonPositiveEta { .. })
        ));
    }

    #[test]
    fn continuum_wedge_validity() {
        // Sieved: both rays inside the pile.
        let m = OslModel::symmetric(40.0 * DEG); // c0 = 0.839
        assert!(m.check_wedge(Construction::Sieved, 0.9).is_ok());
        assert!(matches!(
            m.check_wedge(Construction::Sieved, 0.8),
            Err(ContinuumError::RayOutsidePile { .. })
        ));
        // FPA at repose, φ = 35°: |λ−| > χ = cot φ, fine when poured, not when sieved.
        let phi = 35.0 * DEG;
        let f = OslModel::fpa(phi);
        let chi = 1.0 / phi.tan();
        let (lp, lm) = f.slopes();
        assert!(lp < chi && -lm > chi);
        assert!(f.check_wedge(Construction::Poured, chi).is_ok());
        assert!(f.check_wedge(Construction::Sieved, chi).is_err());
        let bf = wedge_base_forces(&f, Construction::Poured, chi, 1.0, 2.0).unwrap();
        assert_relative_eq!(bf.vertical, chi * 4.0, max_relative = 1e-12);
        assert!(wedge_stress(&m, Construction::Sieved, -1.0, 1.0, 0.0, 1.0).is_err());
        assert!(wedge_stress(&m, Construction::Sieved, 0.9, f64::NAN, 0.0, 1.0).is_err());
    }
}
