//! Continuum limit of the two-neighbour rules: the OSL model of bonds at `θL`, `θR`.

use crate::continuum::OslModel;

impl OslModel {
    /// Symmetric two-neighbour rule (BCC) with bonds at `±theta` from the vertical:
    /// `η = tan²θ`, `μ = 0`, characteristics `x = ±z tanθ`.
    pub fn symmetric(theta: f64) -> Self {
        let t = theta.tan();
        OslModel {
            eta: t * t,
            mu: 0.0,
        }
    }

    /// Asymmetric two-neighbour rule, left bond at `theta_l`, right bond at `theta_r`:
    /// `η = tanθL tanθR`, `μ = tanθR − tanθL`, characteristics `x = +z tanθR`, `x = −z tanθL`.
    pub fn asymmetric(theta_l: f64, theta_r: f64) -> Self {
        let (tl, tr) = (theta_l.tan(), theta_r.tan());
        OslModel {
            eta: tl * tr,
            mu: tr - tl,
        }
    }
}
