//! The continuum prediction a cone run compares with: the base profile `σ/(ρg h)` against
//! `r/h` of a cone of repose in the OSL model ([`crate::continuum::cone`]), for a closure, a
//! surface slope and a construction, with the assumptions spelled out (docs/cone-theory.md).
//!
//! A cone run calls [`cone_base_profile`] with its rule's meridional closure (for the rules of
//! the wedge, the rule's own `OslModel`; [`fpa_closure`], [`triangular_symmetric_closure`]), its
//! hoop closure and its base's `r/h` points.

use crate::continuum::cone::{solve_cone, ConeError, ConeSolution, ConeStress, Geometry, Hoop};
use crate::continuum::{Construction, OslModel};
use serde::Serialize;
use thiserror::Error;

/// Why there is no cone prediction.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ConeTheoryError {
    /// The cone cannot be solved with this closure and slope.
    #[error(transparent)]
    Cone(#[from] ConeError),
    /// A sieved cone with `μ ≠ 0`: a texture of one fixed orientation is not axisymmetric, so
    /// the axisymmetric theory does not apply.
    #[error("a sieved cone needs a closure with mu = 0 (mirror-symmetric about every vertical plane); mu = {mu}: use the rule's symmetric form, or construction \"poured\" for a texture oriented by the azimuth")]
    NotAxisymmetric {
        /// The closure's μ.
        mu: f64,
    },
}

/// The base of a cone by the OSL theory: stresses in units of `ρg h` on the caller's `r/h`
/// points, the centre, the peak, the force balance and the assumptions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConeBaseProfile {
    /// `"sieved"` or `"poured"`.
    pub construction: &'static str,
    /// η of the meridional closure `σrr = η σzz + μ σrz`.
    pub eta: f64,
    /// μ of the meridional closure.
    pub mu: f64,
    /// ν of the hoop closure `σφφ = η σzz + ν σrz`.
    pub nu: f64,
    /// Surface slope χ: the base's radius over the height (`cot φ` at repose).
    pub surface_slope: f64,
    /// Characteristic slopes `[λ+, λ−]` (`dr/dz`) in the meridional plane.
    pub slopes: [f64; 2],
    /// The caller's points `r/h` (negative values mirror: the profile is even).
    pub r_over_h: Vec<f64>,
    /// `σzz/(ρg h)` at each point.
    pub sigma_zz: Vec<f64>,
    /// `σrz/(ρg h)` at each point (odd in `r`: the sign of `r/h`).
    pub sigma_rz: Vec<f64>,
    /// `σrr/(ρg h)` at each point.
    pub sigma_rr: Vec<f64>,
    /// `σφφ/(ρg h)` at each point.
    pub sigma_phiphi: Vec<f64>,
    /// `σzz/(ρg h)` on the axis.
    pub centre: f64,
    /// The largest `σzz/(ρg h)` on the base.
    pub peak: f64,
    /// Where it lies, `r/h` (0 if the axis is the maximum).
    pub peak_r_over_h: f64,
    /// `centre / peak`: below 1 for a central dip.
    pub centre_over_peak: f64,
    /// Whether the axis is a local minimum with a higher ring around it (a dip).
    pub dip: bool,
    /// The least principal stress over `ρg h` on the base (meridional principal stresses and
    /// `σφφ`; the solution is self-similar, so the base holds every value of the pile).
    pub least_principal: f64,
    /// Where it lies, `r/h`.
    pub least_principal_r_over_h: f64,
    /// `least_principal < 0`: the solution needs tension somewhere, which a cohesionless pile
    /// cannot carry (the note says so).
    pub tensile: bool,
    /// The weight over `ρg h³`: `π χ²/3`.
    pub weight: f64,
    /// `2π ∫ σzz r dr / (ρg h³)` from the solution: equals `weight` (global equilibrium).
    pub base_force: f64,
    /// The assumptions behind the numbers, in words.
    pub note: String,
}

/// The FPA closure of a pile at repose `phi` (radians): `η = 1`, `μ = −2 tan φ` (principal
/// axes fixed at the free surface's orientation, Wittmer, Claudin, Cates & Bouchaud 1996).
pub fn fpa_closure(phi: f64) -> OslModel {
    OslModel::fpa(phi)
}

/// The azimuthal average of the three-bond symmetric rule's closure (bonds at `theta` from the
/// vertical, 120° apart): `σrr = σφφ = (tan²θ/2) σzz`, `μ = 0` (docs/cone-theory.md; the
/// three-fold part `±(tanθ/2) cos 3ψ σrz` averages out). An approximation: the lattice's own
/// continuum has three rays, not a cone of characteristics.
pub fn triangular_symmetric_closure(theta: f64) -> OslModel {
    let t = theta.tan();
    OslModel::new(0.5 * t * t, 0.0)
}

fn hoop_words(h: Hoop) -> String {
    match h {
        Hoop::EqualsRadial => "sigma_phiphi = sigma_rr".into(),
        Hoop::NoShear => "sigma_phiphi = eta sigma_zz".into(),
        Hoop::Linear(nu) => format!("sigma_phiphi = eta sigma_zz + {nu} sigma_rz"),
    }
}

/// The base profile of a cone of surface slope `surface_slope` (χ) built by `construction`
/// with the meridional closure `closure` and the hoop closure `hoop`, at the points `r_over_h`.
/// Sieved cones need `μ = 0` ([`ConeTheoryError::NotAxisymmetric`] otherwise); a poured cone's
/// closure holds with `r` outward on every meridian.
pub fn cone_base_profile(
    closure: &OslModel,
    hoop: Hoop,
    surface_slope: f64,
    construction: Construction,
    r_over_h: &[f64],
) -> Result<ConeBaseProfile, ConeTheoryError> {
    if construction == Construction::Sieved && closure.mu != 0.0 {
        return Err(ConeTheoryError::NotAxisymmetric { mu: closure.mu });
    }
    let sol = solve_cone(closure, hoop, surface_slope, Geometry::Axisymmetric)?;
    let shape = sol.shape(r_over_h)?;
    let (peak_r, peak) = sol.peak()?;
    let centre = sol.centre();
    let col = |f: fn(&ConeStress) -> f64| shape.iter().map(f).collect::<Vec<f64>>();
    let sign = |r: f64| if r < 0.0 { -1.0 } else { 1.0 };
    let sigma_rz = shape
        .iter()
        .zip(r_over_h)
        .map(|(s, &r)| sign(r) * s.srz)
        .collect();
    let dip = peak_r > 0.0 && peak > centre * (1.0 + 1e-9);
    let (least_r, least) = sol.least_principal()?;
    let tensile = least < -1e-12;
    Ok(ConeBaseProfile {
        construction: match construction {
            Construction::Sieved => "sieved",
            Construction::Poured => "poured",
        },
        eta: sol.eta,
        mu: sol.mu,
        nu: sol.nu,
        surface_slope,
        slopes: [sol.slopes.0, sol.slopes.1],
        r_over_h: r_over_h.to_vec(),
        sigma_zz: col(|s| s.szz),
        sigma_rz,
        sigma_rr: col(|s| s.srr),
        sigma_phiphi: col(|s| s.sphiphi),
        centre,
        peak,
        peak_r_over_h: peak_r,
        centre_over_peak: centre / peak,
        dip,
        least_principal: least,
        least_principal_r_over_h: least_r,
        tensile,
        weight: sol.weight(),
        base_force: sol.base_force,
        note: note(
            &sol,
            hoop,
            construction,
            tensile.then_some((least, least_r)),
        ),
    })
}

fn note(sol: &ConeSolution, hoop: Hoop, c: Construction, tension: Option<(f64, f64)>) -> String {
    let texture = match c {
        Construction::Poured => "the texture oriented by the azimuth (r outward on every meridian, the wedge's mirrored halves turned about the axis)",
        Construction::Sieved => "mu = 0, mirror-symmetric about every vertical plane",
    };
    let warning = match tension {
        Some((v, r)) => format!(
            "WARNING: this solution needs tension (least principal stress {v:.4} rho g h at \
             r/h = {r:.4}), which a cohesionless pile cannot carry: the closure pair is not \
             admissible for this cone (try the hoop closure sigma_phiphi = sigma_rr). "
        ),
        None => String::new(),
    };
    format!(
        "{warning}OSL continuum of an axisymmetric cone (docs/cone-theory.md): radial self-similarity \
         sigma = rho g h s(r/h); meridional closure sigma_rr = {:.6} sigma_zz + {:.6} sigma_rz, {texture}; \
         hoop closure {}; traction-free surface r = {:.6} z; sigma_rz = 0 and no 1/r mode on the axis; \
         stress continuous across the apex characteristic r = {:.6} z; the pile is not checked \
         against Coulomb failure; a continuum limit, blind to the lattice's discreteness and its \
         three-fold (or four-fold) anisotropy",
        sol.eta,
        sol.mu,
        hoop_words(hoop),
        sol.chi,
        sol.slopes.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    #[test]
    fn sieved_cones_need_an_axisymmetric_closure() {
        let m = OslModel::new(1.0, -0.5);
        let r = cone_base_profile(&m, Hoop::EqualsRadial, 1.5, Construction::Sieved, &[0.0]);
        assert!(matches!(r, Err(ConeTheoryError::NotAxisymmetric { .. })));
        assert!(r.unwrap_err().to_string().contains("poured"));
    }

    #[test]
    fn profile_is_even_and_zero_beyond_the_surface() {
        let phi = 32.0 * DEG;
        let chi = 1.0 / phi.tan();
        let pts = [-0.7, 0.7, chi, 1.2 * chi, 0.0];
        let p = cone_base_profile(
            &fpa_closure(phi),
            Hoop::EqualsRadial,
            chi,
            Construction::Poured,
            &pts,
        )
        .unwrap();
        assert_eq!(p.sigma_zz[0], p.sigma_zz[1]);
        assert_eq!(p.sigma_rz[0], -p.sigma_rz[1]);
        assert_eq!((p.sigma_zz[2], p.sigma_zz[3]), (0.0, 0.0));
        assert!((p.sigma_zz[4] - p.centre).abs() < 1e-14);
        assert!(p.note.contains("hoop closure sigma_phiphi = sigma_rr"));
        let json = serde_json::to_string(&p).unwrap();
        assert!(json.contains("\"construction\":\"poured\""));
    }

    #[test]
    fn triangular_closure_is_half_the_planar_eta() {
        let m = triangular_symmetric_closure(30.0 * DEG);
        assert!((m.eta - 1.0 / 6.0).abs() < 1e-15 && m.mu == 0.0);
    }
}
