//! A cone of repose (axisymmetric pile) in the OSL continuum, solved exactly in its radial
//! self-similar form, and the same solver in planar geometry (the wedge) as its check.
//!
//! # Equations
//! Cylindrical coordinates `(r, φ, z)`, `z` down from the apex, the pile `r ≤ χ z` (`χ` the
//! surface slope, `cot φ` at repose), compression positive, axisymmetric with `σrφ = σφz = 0`:
//! `∂r σrr + ∂z σrz + g (σrr − σφφ)/r = 0`, `∂r σrz + ∂z σzz + g σrz/r = ρg`, with `g = 1`
//! ([`Geometry::Axisymmetric`]) or `g = 0` ([`Geometry::Planar`]: the wedge, `r → |x|`).
//!
//! **Closures.** In the meridional plane the OSL closure `σrr = η σzz + μ σrz` (`r` is the
//! outward coordinate everywhere, so the texture of a poured pile — mirrored at its axis in a
//! wedge — is oriented by the azimuth); for the hoop stress `σφφ = η σzz + ν σrz`
//! ([`Hoop`]). Regularity on the axis, where `σrz = 0` and `σrr = σφφ`, fixes the coefficient
//! of `σzz` in the hoop closure to `η`; `ν` is free: `ν = μ` is `σφφ = σrr`
//! ([`Hoop::EqualsRadial`]), `ν = 0` is `σφφ = η σzz` ([`Hoop::NoShear`]).
//!
//! **Characteristics.** With `λ±` the roots of `λ² − μλ − η = 0` (as in the wedge), the
//! Riemann variables `R± = η σzz + λ± σrz` obey along `dr/dz = λ±`
//! `dR±/dz = η ρg − g k± σrz / r`, `k± = η + λ± (μ − ν)`.
//!
//! **Self-similarity.** `σ(r, z) = ρg z S(u)`, `u = r/z` (so the base profile at depth `h` is
//! `σ(r, h)/(ρg h) = S(r/h)`): `(λ± − u) R±'(u) = η − R± − g k± S_rz / u`.
//! The free surface `u = χ` is traction-free, so `S = 0` there (unless it is a characteristic).
//! The outward characteristic through the apex, `u = λ+` (`0 < λ+ < χ` required), splits the
//! pile: outside it (`λ+ < u < χ`) both characteristics come from the surface; inside it the
//! outward one comes from the axis, where `σrz = 0` (`R+ = R−`).
//!
//! **Singular points.** `u = λ+` is a singular point of the `R+` equation: every solution takes
//! the same value there, `R+ = η − g k+ S_rz/λ+`, and differs by a multiple of
//! `|u − λ+|^β`, `β = 1 + g k+/(λ+ (λ+ − λ−))` (> 1 for the cone, so σ is C¹ across the apex
//! characteristic, the wedge's kink rounded off); `u = 0` is a regular singular point with
//! exponents 0 and −1 (for any `ν`), the axis condition removes the `1/u` mode. The variables
//! `u = λ+/(1 + e^{−s})` inside and `u = λ+ + (χ − λ+) e^{−t}` outside turn both into smooth
//! ODEs on `s, t ∈ [−40, 40]`, `[0, 40]` (the ends within `e^{−40}` of the singular points),
//! integrated by [`crate::numerics::ode`]: outside from the surface (`R± = 0`) to `u = λ+`;
//! inside from the axis (`R± = P`, the one free constant) to `u = λ+`, where continuity of
//! `R−` fixes `P` (the problem is linear: two integrations). Continuity of `R+` is then a
//! check ([`ConeSolution::matching_residual`]). The base force `∫ σzz dA` is integrated
//! alongside.

use super::{positive, ContinuumError, OslModel};
use crate::numerics::ode::{integrate, integrate_through, OdeError, Tolerance};
use serde::Serialize;
use std::f64::consts::PI;
use thiserror::Error;

/// Half-length of the `s` and `t` intervals: the ends lie `e^{−40} ≈ 4e-18` (relative) from
/// the singular points.
const SPAN: f64 = 40.0;

/// Tolerance of the ODE integrations.
const TOL: f64 = 1e-13;

/// Points sampled on `[0, χ]` before the peak of `σzz` is refined by golden sections.
const PEAK_SAMPLES: usize = 801;

/// Geometry of the pile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Geometry {
    /// A cone: the hoop terms `1/r` are present.
    Axisymmetric,
    /// A wedge (its right half, mirrored): the same equations without the `1/r` terms.
    Planar,
}

/// The secondary (hoop) closure `σφφ = η σzz + ν σrz`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Hoop {
    /// `σφφ = σrr` (`ν = μ`): the hoop term of the radial balance vanishes.
    EqualsRadial,
    /// `σφφ = η σzz` (`ν = 0`): the hoop stress does not feel the shear.
    NoShear,
    /// `σφφ = η σzz + ν σrz` with the given `ν`.
    Linear(f64),
}

impl Hoop {
    /// `ν` of the closure for a meridional closure with shear coefficient `mu`.
    pub fn nu(self, mu: f64) -> f64 {
        match self {
            Hoop::EqualsRadial => mu,
            Hoop::NoShear => 0.0,
            Hoop::Linear(nu) => nu,
        }
    }
}

/// Why a cone could not be solved.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ConeError {
    /// The closure or the slope is invalid (not hyperbolic, `η ≤ 0`, NaN, ...).
    #[error(transparent)]
    Continuum(#[from] ContinuumError),
    /// The outward characteristic through the apex does not lie inside the pile.
    #[error("the outward characteristic slope lambda+ = {slope} is not inside the pile (surface slope chi = {chi}): make the pile flatter (larger chi) or the closure's outward ray steeper")]
    OutwardRayOutside {
        /// `λ+`.
        slope: f64,
        /// `χ`.
        chi: f64,
    },
    /// `β = 1 + k+/(λ+(λ+ − λ−)) ≤ 0`: the hoop closure's `ν` is so large that the apex
    /// characteristic is no longer a regular point of the self-similar solution.
    #[error("hoop closure nu = {nu} makes the apex characteristic irregular (exponent {beta} <= 0): choose |nu| smaller")]
    IrregularHoop {
        /// The hoop closure's `ν`.
        nu: f64,
        /// The exponent `β`.
        beta: f64,
    },
    /// The integration failed.
    #[error("cone ODE: {0}")]
    Ode(#[from] OdeError),
    /// The axis constant is not determined by the matching (a degenerate closure).
    #[error("the cone's axis constant is not determined (degenerate closure)")]
    Degenerate,
}

/// Stress of the self-similar solution in units of `ρg z` (at the base, `ρg h`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ConeStress {
    /// `σzz`.
    pub szz: f64,
    /// `σrz` (the shear on a vertical plane; `σxz` of the wedge).
    pub srz: f64,
    /// `σrr` (`σxx` of the wedge).
    pub srr: f64,
    /// `σφφ` from the hoop closure (in planar geometry the closure's value, not used).
    pub sphiphi: f64,
}

/// A solved cone (or wedge): the constants of its self-similar solution, evaluated at any
/// `u = r/z` by [`ConeSolution::shape`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConeSolution {
    /// η of the meridional closure.
    pub eta: f64,
    /// μ of the meridional closure.
    pub mu: f64,
    /// ν of the hoop closure.
    pub nu: f64,
    /// Surface slope χ.
    pub chi: f64,
    /// Characteristic slopes `(λ+, λ−)`.
    pub slopes: (f64, f64),
    /// Geometry.
    pub geometry: Geometry,
    /// `R+ = R− = η S_zz` on the axis.
    pub axis_value: f64,
    /// `|R+(λ+ from inside) − R+(λ+ from outside)|`: continuity of the stress across the apex
    /// characteristic, not imposed, so a check of the solution.
    pub matching_residual: f64,
    /// `∫ σzz dA / (ρg h³)` over the base (axisymmetric: `2π ∫ S_zz u du`; planar: `∫ S_zz du`
    /// over the whole base, per unit length, `/(ρg h²)`), from the integration.
    pub base_force: f64,
}

struct Setup {
    eta: f64,
    mu: f64,
    nu: f64,
    chi: f64,
    lp: f64,
    lm: f64,
    g: f64,
    kp: f64,
    km: f64,
    planar: bool,
}

impl Setup {
    fn delta(&self) -> f64 {
        self.lp - self.lm
    }

    fn szz(&self, rp: f64, rm: f64) -> f64 {
        (self.lp * rm - self.lm * rp) / (self.eta * self.delta())
    }

    /// Weight of `σzz` in the base force per `du`.
    fn area(&self, u: f64) -> f64 {
        if self.planar {
            2.0
        } else {
            2.0 * PI * u
        }
    }

    /// Inside `u < λ+`, in `s`: `u = λ+/(1 + e^{−s})`.
    fn inner(&self, s: f64, y: &[f64; 3]) -> [f64; 3] {
        let u = self.lp / (1.0 + (-s).exp());
        let v = self.lp / (1.0 + s.exp());
        let srz = (y[0] - y[1]) / self.delta();
        let dp = (u * (self.eta - y[0]) - self.g * self.kp * srz) / self.lp;
        let dm = (u * (self.eta - y[1]) - self.g * self.km * srz) * v / (self.lp * (self.lm - u));
        let di = self.area(u) * self.szz(y[0], y[1]) * u * v / self.lp;
        [dp, dm, di]
    }

    /// Outside `u > λ+`, in `t`: `u = λ+ + (χ − λ+) e^{−t}`.
    fn outer(&self, t: f64, y: &[f64; 3]) -> [f64; 3] {
        let w = (self.chi - self.lp) * (-t).exp();
        let u = self.lp + w;
        let srz = (y[0] - y[1]) / self.delta();
        let dp = self.eta - y[0] - self.g * self.kp * srz / u;
        let dm = -w * (self.eta - y[1] - self.g * self.km * srz / u) / (self.lm - u);
        let di = self.area(u) * self.szz(y[0], y[1]) * w;
        [dp, dm, di]
    }

    fn s_of(&self, u: f64) -> f64 {
        (u / (self.lp - u)).ln().clamp(-SPAN, SPAN)
    }

    fn t_of(&self, u: f64) -> f64 {
        ((self.chi - self.lp) / (u - self.lp)).ln().clamp(0.0, SPAN)
    }

    fn stress(&self, y: &[f64; 3]) -> ConeStress {
        let szz = self.szz(y[0], y[1]);
        let srz = (y[0] - y[1]) / self.delta();
        ConeStress {
            szz,
            srz,
            srr: self.eta * szz + self.mu * srz,
            sphiphi: self.eta * szz + self.nu * srz,
        }
    }
}

fn tol() -> Tolerance {
    Tolerance::new(TOL)
}

/// Solves the self-similar cone (or, in [`Geometry::Planar`], wedge) of surface slope `chi`
/// with the meridional closure `model` and the hoop closure `hoop`.
pub fn solve_cone(
    model: &OslModel,
    hoop: Hoop,
    chi: f64,
    geometry: Geometry,
) -> Result<ConeSolution, ConeError> {
    let setup = setup(model, hoop, chi, geometry)?;
    let (outer, _) = integrate(|t, y| setup.outer(t, y), 0.0, [0.0; 3], SPAN, tol())?;
    let run = |p: f64| integrate(|s, y| setup.inner(s, y), -SPAN, [p, p, 0.0], SPAN, tol());
    let (a, _) = run(0.0)?;
    let (b, _) = run(1.0)?;
    let den = b[1] - a[1];
    if den.is_nan() || den.abs() <= 1e-12 {
        return Err(ConeError::Degenerate);
    }
    let p = (outer[1] - a[1]) / den;
    let at = |i: usize| a[i] + p * (b[i] - a[i]);
    Ok(ConeSolution {
        eta: setup.eta,
        mu: setup.mu,
        nu: setup.nu,
        chi,
        slopes: (setup.lp, setup.lm),
        geometry,
        axis_value: p,
        matching_residual: (at(0) - outer[0]).abs(),
        base_force: at(2) + outer[2],
    })
}

fn setup(model: &OslModel, hoop: Hoop, chi: f64, geometry: Geometry) -> Result<Setup, ConeError> {
    model.check()?;
    let chi = positive("chi", chi)?;
    let nu = super::finite("nu", hoop.nu(model.mu))?;
    let (lp, lm) = model.slopes();
    if lp >= chi {
        return Err(ConeError::OutwardRayOutside { slope: lp, chi });
    }
    let planar = geometry == Geometry::Planar;
    let g = if planar { 0.0 } else { 1.0 };
    let kp = model.eta + lp * (model.mu - nu);
    let km = model.eta + lm * (model.mu - nu);
    let beta = 1.0 + g * kp / (lp * (lp - lm));
    if beta.is_nan() || beta <= 0.0 {
        return Err(ConeError::IrregularHoop { nu, beta });
    }
    Ok(Setup {
        eta: model.eta,
        mu: model.mu,
        nu,
        chi,
        lp,
        lm,
        g,
        kp,
        km,
        planar,
    })
}

impl ConeSolution {
    fn setup(&self) -> Setup {
        let g = if self.geometry == Geometry::Planar {
            0.0
        } else {
            1.0
        };
        let (lp, lm) = self.slopes;
        Setup {
            eta: self.eta,
            mu: self.mu,
            nu: self.nu,
            chi: self.chi,
            lp,
            lm,
            g,
            kp: self.eta + lp * (self.mu - self.nu),
            km: self.eta + lm * (self.mu - self.nu),
            planar: self.geometry == Geometry::Planar,
        }
    }

    /// `S(u)` (the stress over `ρg z` at `r = |u| z`) at each `u` of `us`, in their order; zero
    /// for `|u| ≥ χ`. One integration inside and one outside the apex characteristic, stopping
    /// at each point. An error if a `u` is not finite.
    pub fn shape(&self, us: &[f64]) -> Result<Vec<ConeStress>, ConeError> {
        let st = self.setup();
        let mut out = vec![ConeStress::default(); us.len()];
        let (mut inner, mut outer) = (Vec::new(), Vec::new());
        for (i, &u) in us.iter().enumerate() {
            let u = super::finite("r/z", u)?.abs();
            if u >= st.chi {
                continue;
            } else if u < st.lp {
                inner.push((st.s_of(u), i));
            } else {
                outer.push((st.t_of(u), i));
            }
        }
        inner.sort_by(|a, b| a.0.total_cmp(&b.0));
        outer.sort_by(|a, b| a.0.total_cmp(&b.0));
        let p = self.axis_value;
        let ts: Vec<f64> = inner.iter().map(|x| x.0).collect();
        let (ys, _) = integrate_through(|s, y| st.inner(s, y), -SPAN, [p, p, 0.0], &ts, tol())?;
        for (&(_, i), y) in inner.iter().zip(&ys) {
            out[i] = st.stress(y);
        }
        let ts: Vec<f64> = outer.iter().map(|x| x.0).collect();
        let (ys, _) = integrate_through(|t, y| st.outer(t, y), 0.0, [0.0; 3], &ts, tol())?;
        for (&(_, i), y) in outer.iter().zip(&ys) {
            out[i] = st.stress(y);
        }
        Ok(out)
    }

    /// `S_zz` on the axis (`σzz(0)/(ρg h)` at the base): `P/η`.
    pub fn centre(&self) -> f64 {
        self.axis_value / self.eta
    }

    /// The weight of the pile over `ρg h³` (per unit length over `ρg h²` when planar): `πχ²/3`
    /// for the cone, `χ` for the wedge. [`ConeSolution::base_force`] must equal it.
    pub fn weight(&self) -> f64 {
        match self.geometry {
            Geometry::Axisymmetric => PI * self.chi * self.chi / 3.0,
            Geometry::Planar => self.chi,
        }
    }

    /// The maximum of `S_zz` over `0 ≤ u ≤ χ` and where it lies: `(u_peak, S_zz(u_peak))`,
    /// sampled at 801 points and refined by golden sections to 1e-10 in `u` (`u_peak = 0` when
    /// the axis is the maximum).
    pub fn peak(&self) -> Result<(f64, f64), ConeError> {
        let n = PEAK_SAMPLES;
        let us: Vec<f64> = (0..n)
            .map(|i| self.chi * i as f64 / (n - 1) as f64)
            .collect();
        let prof = self.shape(&us)?;
        let mut best = 0;
        for (i, s) in prof.iter().enumerate() {
            if s.szz > prof[best].szz {
                best = i;
            }
        }
        if best == 0 {
            return Ok((0.0, self.centre()));
        }
        let f = |u: f64| -> Result<f64, ConeError> {
            Ok(self.shape(&[u])?.first().map_or(0.0, |s| s.szz))
        };
        let (mut a, mut b) = (us[best - 1], us[(best + 1).min(n - 1)]);
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
        let (mut fc, mut fd) = (f(c)?, f(d)?);
        while b - a > 1e-10 {
            if fc >= fd {
                b = d;
                (d, fd) = (c, fc);
                c = b - r * (b - a);
                fc = f(c)?;
            } else {
                a = c;
                (c, fc) = (d, fd);
                d = a + r * (b - a);
                fd = f(d)?;
            }
        }
        let u = 0.5 * (a + b);
        let best_sampled = prof[best].szz;
        let refined = f(u)?;
        let (u, top) = if refined >= best_sampled {
            (u, refined)
        } else {
            (us[best], best_sampled)
        };
        // A flat top (the sieved cone's, exactly flat for u < λ+) peaks on the axis.
        Ok(if top <= prof[0].szz + 1e-10 * top.abs() {
            (0.0, self.centre())
        } else {
            (u, top)
        })
    }

    /// The least principal stress (over `ρg z`) anywhere in the pile, with the `u` where it
    /// lies: the smaller of the meridional principal stresses and `σφφ`, sampled at 801 points of
    /// `[0, χ)`. Negative: the solution pulls somewhere, which a cohesionless pile cannot.
    pub fn least_principal(&self) -> Result<(f64, f64), ConeError> {
        let n = PEAK_SAMPLES;
        let us: Vec<f64> = (0..n - 1)
            .map(|i| self.chi * i as f64 / (n - 1) as f64)
            .collect();
        let mut worst = (0.0, f64::INFINITY);
        for (&u, s) in us.iter().zip(self.shape(&us)?) {
            let v = least_principal(&s);
            if v < worst.1 {
                worst = (u, v);
            }
        }
        Ok(worst)
    }
}

/// The least of the meridional principal stresses and `σφφ` of `s`.
pub fn least_principal(s: &ConeStress) -> f64 {
    let mean = 0.5 * (s.srr + s.szz);
    let radius = (0.25 * (s.srr - s.szz).powi(2) + s.srz * s.srz).sqrt();
    (mean - radius).min(s.sphiphi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::test_util::*;
    use crate::continuum::{poured_osl_wedge_szz, wedge_stress, Construction};

    fn fpa(phi_deg: f64) -> (OslModel, f64) {
        (OslModel::fpa(phi_deg * DEG), 1.0 / (phi_deg * DEG).tan())
    }

    #[test]
    fn planar_solver_reproduces_the_poured_wedge() {
        for (m, chi) in [
            fpa(30.0),
            fpa(35.0),
            (OslModel::asymmetric(30.0 * DEG, 15.0 * DEG), 1.1),
        ] {
            let sol = solve_cone(&m, Hoop::EqualsRadial, chi, Geometry::Planar).unwrap();
            assert!(sol.matching_residual < 1e-11, "{}", sol.matching_residual);
            assert!((sol.base_force - chi).abs() < 1e-11 * chi);
            let us = linspace(0.0, 1.02 * chi, 157);
            for (u, s) in us.iter().zip(sol.shape(&us).unwrap()) {
                let want = poured_osl_wedge_szz(&m, chi, 1.0, *u, 1.0).unwrap();
                assert!((s.szz - want).abs() < 1e-10, "u {u}: {} vs {want}", s.szz);
                let w = wedge_stress(&m, Construction::Poured, chi, 1.0, *u, 1.0).unwrap();
                assert!((s.srz - w.sxz).abs() < 1e-10 && (s.srr - w.sxx).abs() < 1e-10);
            }
        }
    }

    #[test]
    fn cone_carries_its_weight_and_is_continuous_across_the_apex_ray() {
        for hoop in [Hoop::EqualsRadial, Hoop::NoShear, Hoop::Linear(0.3)] {
            for (m, chi) in [fpa(30.0), fpa(33.0), (OslModel::symmetric(30.0 * DEG), 1.2)] {
                let sol = solve_cone(&m, hoop, chi, Geometry::Axisymmetric).unwrap();
                assert!(
                    sol.matching_residual < 1e-10,
                    "{hoop:?}: {}",
                    sol.matching_residual
                );
                let rel = (sol.base_force - sol.weight()).abs() / sol.weight();
                assert!(rel < 1e-11, "{hoop:?} {m:?}: {rel:e}");
            }
        }
    }

    #[test]
    fn sieved_cone_is_flat_inside_the_apex_rays() {
        // μ = 0, σφφ = σrr: S_zz = A, S_rz = B u with A + 2B = 1 solves the inner equations
        // exactly (docs/cone-theory.md), so the top is flat for r < c0 h.
        let (c0, chi) = (0.8, 1.4);
        let m = OslModel::new(c0 * c0, 0.0);
        let sol = solve_cone(&m, Hoop::EqualsRadial, chi, Geometry::Axisymmetric).unwrap();
        let us = linspace(0.0, 0.999 * c0, 41);
        let a = sol.centre();
        for (u, s) in us.iter().zip(sol.shape(&us).unwrap()) {
            assert!((s.szz - a).abs() < 1e-10, "u {u}: {} vs {a}", s.szz);
            assert!((s.srz - 0.5 * (1.0 - a) * u).abs() < 1e-10);
        }
        assert_eq!(sol.peak().unwrap(), (0.0, a));
        let outside = sol.shape(&[1.05 * c0]).unwrap()[0].szz;
        assert!(outside < a - 1e-3);
        assert!(sol.least_principal().unwrap().1 >= 0.0);
    }

    #[test]
    fn the_outward_ray_must_lie_inside() {
        let m = OslModel::symmetric(40.0 * DEG);
        assert!(matches!(
            solve_cone(&m, Hoop::EqualsRadial, 0.8, Geometry::Axisymmetric),
            Err(ConeError::OutwardRayOutside { .. })
        ));
        assert!(solve_cone(&m, Hoop::EqualsRadial, f64::NAN, Geometry::Axisymmetric).is_err());
        let s = solve_cone(&m, Hoop::EqualsRadial, 1.0, Geometry::Axisymmetric).unwrap();
        assert!(s.shape(&[f64::NAN]).is_err());
        assert!(matches!(
            solve_cone(
                &OslModel::fpa(0.5),
                Hoop::Linear(1e3),
                2.0,
                Geometry::Axisymmetric
            ),
            Err(ConeError::IrregularHoop { .. })
        ));
    }
}
