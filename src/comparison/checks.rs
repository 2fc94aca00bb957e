//! Fitted and measured constants against their predictions, for every rule: one list
//! (`comparison.checks` in result.json) and a loud warning for each that disagrees beyond its
//! tolerance (`comparison.warnings`, and a `warning:` line in the terminal summary).
//!
//! What is checked, where the scenario has both a measurement and a prediction:
//! - `osl_fit.eta`, `osl_fit.mu`: the η and μ fitted from the coarse-grained field against the
//!   rule's OSL model (tolerance [`FIT_TOLERANCE`] × max(1, |predicted|)). For the two- and
//!   three-neighbour rules the OSL relation holds contact by contact, so the fit is exact to
//!   rounding; for rectified Trollope it holds wherever the row force is locally uniform.
//! - `walls.left.fx`, `walls.left.fz`, `walls.right.fx`, `walls.right.fz`: the side-wall forces of
//!   a walled slab's point response (Trollope's row force ends on the left wall) against
//!   `theory.point_response.walls` (tolerance [`WALL_TOLERANCE`] × max(|f|, 1) of the load).
//! - `mean_response.growth_per_layer`: a noisy rule whose exactly averaged layer operator grows
//!   (`theory.mean_response.stable = false`) is not a fit, but it is reported here as a warning
//!   too: its mean response and single realisations grow without bound.
//!
//! Noisy rules are predicted at their nominal parameters, which is not their mean, so their
//! measured constants are not checked against those predictions.

use super::OslFit;
use crate::engine::Outcome;
use crate::theory::Theory;
use serde::Serialize;

/// Relative tolerance of a fitted OSL constant.
pub const FIT_TOLERANCE: f64 = 1e-6;

/// Relative tolerance of a predicted wall force (exact linear bookkeeping: rounding only).
pub const WALL_TOLERANCE: f64 = 1e-9;

/// One measured constant against its prediction.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ConstantCheck {
    /// What is compared (`osl_fit.eta`, `walls.left.fx`, ...).
    pub quantity: &'static str,
    /// The value the lattice gave.
    pub measured: f64,
    /// The value the theory predicts.
    pub predicted: f64,
    /// `|measured − predicted|`.
    pub abs_diff: f64,
    /// The largest `abs_diff` that counts as agreement.
    pub tolerance: f64,
    /// `abs_diff ≤ tolerance` (false for a non-finite value).
    pub agrees: bool,
}

impl ConstantCheck {
    /// A check with tolerance `tolerance`.
    pub fn new(quantity: &'static str, measured: f64, predicted: f64, tolerance: f64) -> Self {
        let abs_diff = (measured - predicted).abs();
        ConstantCheck {
            quantity,
            measured,
            predicted,
            abs_diff,
            tolerance,
            agrees: abs_diff <= tolerance,
        }
    }

    /// The warning line for a check that fails (None if it agrees).
    pub fn warning(&self) -> Option<String> {
        (!self.agrees).then(|| {
            format!(
                "{}: measured {:.9} but the theory predicts {:.9} (difference {:.3e}, tolerance {:.1e}): the lattice contradicts its continuum model here",
                self.quantity, self.measured, self.predicted, self.abs_diff, self.tolerance
            )
        })
    }
}

/// The fitted η and μ against the predicted ones.
pub fn osl_checks(fit: &OslFit) -> Vec<ConstantCheck> {
    let mut out = Vec::new();
    let tol = |p: f64| FIT_TOLERANCE * p.abs().max(1.0);
    if let (Some(m), Some(p)) = (fit.eta, fit.eta_predicted) {
        out.push(ConstantCheck::new("osl_fit.eta", m, p, tol(p)));
    }
    if let (Some(m), Some(p)) = (fit.mu, fit.mu_predicted) {
        out.push(ConstantCheck::new("osl_fit.mu", m, p, tol(p)));
    }
    out
}

/// The side-wall forces of a point response against the prediction.
pub fn wall_checks(out: &Outcome, th: &Theory) -> Vec<ConstantCheck> {
    let (Some(w), Some(pr)) = (&out.walls, &th.point_response) else {
        return Vec::new();
    };
    let Some(p) = pr.walls else {
        return Vec::new();
    };
    let tol = WALL_TOLERANCE * pr.fx.hypot(pr.fz).max(f64::MIN_POSITIVE);
    vec![
        ConstantCheck::new("walls.left.fx", w.left.fx, p.left[0], tol),
        ConstantCheck::new("walls.left.fz", w.left.fz, p.left[1], tol),
        ConstantCheck::new("walls.right.fx", w.right.fx, p.right[0], tol),
        ConstantCheck::new("walls.right.fz", w.right.fz, p.right[1], tol),
    ]
}

/// Every check of a run (`noisy`: the rule draws its parameters, so nominal predictions are not
/// checked).
pub fn all_checks(
    fit: Option<&OslFit>,
    out: &Outcome,
    th: &Theory,
    noisy: bool,
) -> Vec<ConstantCheck> {
    if noisy {
        return Vec::new();
    }
    let mut v = fit.map(osl_checks).unwrap_or_default();
    v.extend(wall_checks(out, th));
    v
}

/// The warnings: every failing check, and an unstable mean response.
pub fn warnings(checks: &[ConstantCheck], th: &Theory) -> Vec<String> {
    let mut w: Vec<String> = checks.iter().filter_map(ConstantCheck::warning).collect();
    if let Some(st) = th.mean_response.filter(|s| !s.stable) {
        w.push(format!(
            "noise instability: the exactly averaged layer operator grows by {:.9} per layer (at k·spacing = {:.4}), so the mean response grows without bound and single realisations blow up; its rays and D are not a result (docs/ensembles.md, \"Noise stability\")",
            st.growth_per_layer, st.wavenumber_times_spacing
        ));
    }
    w
}
