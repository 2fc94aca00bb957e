//! Continuum theory of stress propagation in a granular wedge (sandpile).
//!
//! This module is standalone: it only uses plain `f64`, slices and small `Serialize` structs,
//! so its results can be compared with the discrete lattice simulators and dumped to JSON.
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
//! The wedge closed forms of `PHYSICS.md` ([`symmetric_wedge_szz`], [`trollope_wedge_szz`])
//! are *derived* claims; the unit tests of this module confirm them (to 1e-9) against
//! independent integrations along the characteristics. [`poured_osl_wedge_szz`] is a
//! closed form derived in this module (not in `PHYSICS.md`), also tested against the solver.
//!
//! # Validity of a wedge
//! The system is hyperbolic if `μ² + 4η > 0`; the Riemann inversion needs `η > 0` (then
//! `λ+ > 0 > λ−`). Sieved: both rays must lie inside the pile, `|λ±| < χ`. Poured: in the
//! right half only the outward ray `λ+` runs from the surface into the pile without reaching
//! the centreline first, so `λ+ < χ` is required, but the inward ray `λ−` always reaches the
//! centreline before the opposite surface and `|λ−| < χ` is **not** needed (FPA at φ > 30°
//! has `|λ−| > χ = cot φ` and is a valid poured wedge).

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

/// Depth at which the straight line of slope `slope` through `(x, z)`, traced upward, meets
/// the free surface `x = ±chi z'` of the wedge. The line is `x' = b + slope z'` with
/// `b = x − slope z`; it meets the right surface if `b ≥ 0`, the left one otherwise.
/// Requires `chi − slope > 0` (if `b > 0`) or `chi + slope > 0` (if `b < 0`).
pub fn surface_entry_depth(x: f64, z: f64, slope: f64, chi: f64) -> f64 {
    let b = x - slope * z;
    if b >= 0.0 {
        b / (chi - slope)
    } else {
        -b / (chi + slope)
    }
}

/// Outgoing Riemann variables at the centreline of a poured OSL medium.
///
/// `a` is the incoming `R− = η σzz + λ− σxz` arriving at `x = 0+` and `b` the incoming
/// `η σzz − λ− σxz` arriving at `x = 0−`. Continuity of `σxz` and `σxx` across `x = 0`
/// gives `σxz(0) = (b − a)/(2λ+)`; returns `(R+(0+), R'(0−), σxz(0))` where
/// `R+ = η σzz + λ+ σxz` leaves to the right and `R' = η σzz − λ+ σxz` to the left.
pub fn centreline_matching(model: &OslModel, a: f64, b: f64) -> (f64, f64, f64) {
    let (lp, lm) = model.slopes();
    let sxz0 = (b - a) / (2.0 * lp);
    (a + (lp - lm) * sxz0, b - (lp - lm) * sxz0, sxz0)
}

/// `(σzz, σxz)` from the Riemann variables `R± = η σzz + λ± σxz`.
fn from_riemann(eta: f64, lp: f64, lm: f64, rp: f64, rm: f64) -> (f64, f64) {
    let d = lp - lm;
    ((lp * rm - lm * rp) / (eta * d), (rp - rm) / d)
}

fn wedge_stress_unchecked(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    x: f64,
    z: f64,
) -> Stress {
    if z <= 0.0 || x.abs() > chi * z {
        return Stress::default();
    }
    let eta = model.eta;
    let (lp, lm) = model.slopes();
    let src = eta * rho_g;
    match construction {
        Construction::Sieved => {
            let rp = src * (z - surface_entry_depth(x, z, lp, chi));
            let rm = src * (z - surface_entry_depth(x, z, lm, chi));
            let (szz, sxz) = from_riemann(eta, lp, lm, rp, rm);
            Stress {
                szz,
                sxz,
                sxx: model.closure_sxx(construction, x, szz, sxz),
            }
        }
        Construction::Poured => {
            // Solve in the right half (mirror image for x < 0: σzz, σxx even, σxz odd).
            let xa = x.abs();
            // Inward ray λ− < 0: traced upward it moves right, to the right surface.
            let rm = src * (z - surface_entry_depth(xa, z, lm, chi));
            // Outward ray λ+ > 0: traced upward it moves left, to the surface or to x = 0.
            let b = xa - lp * z;
            let rp = if b >= 0.0 {
                src * (z - surface_entry_depth(xa, z, lp, chi))
            } else {
                let z0 = -b / lp;
                // Incoming at 0+: inward ray of the right half (slope λ−).
                let a_in = src * (z0 - surface_entry_depth(0.0, z0, lm, chi));
                // Incoming at 0−: inward ray of the left half (slope −λ−).
                let b_in = src * (z0 - surface_entry_depth(0.0, z0, -lm, chi));
                let (out_right, _, _) = centreline_matching(model, a_in, b_in);
                out_right + src * (z - z0)
            };
            let (szz, sxz_right) = from_riemann(eta, lp, lm, rp, rm);
            let sxz = if x < 0.0 { -sxz_right } else { sxz_right };
            Stress {
                szz,
                sxz,
                sxx: model.closure_sxx(construction, x, szz, sxz),
            }
        }
    }
}

/// Stress at `(x, z)` in an OSL wedge of surface slope `chi` under body force `rho_g`,
/// obtained by integrating the Riemann variables along the straight characteristics from the
/// traction-free surface (and, for a poured pile, through the centreline matching).
/// Zero outside the pile (`|x| > chi z`) and at the apex.
pub fn wedge_stress(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    x: f64,
    z: f64,
) -> ContinuumResult<Stress> {
    model.check_wedge(construction, chi)?;
    finite("rho_g", rho_g)?;
    finite("x", x)?;
    finite("z", z)?;
    Ok(wedge_stress_unchecked(
        model,
        construction,
        chi,
        rho_g,
        x,
        z,
    ))
}

/// Base stress profile of a wedge of height `height`: [`wedge_stress`] at each `x` of `xs`
/// and depth `height`.
pub fn wedge_base_profile(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    height: f64,
    xs: &[f64],
) -> ContinuumResult<Vec<Stress>> {
    model.check_wedge(construction, chi)?;
    finite("rho_g", rho_g)?;
    positive("height", height)?;
    xs.iter()
        .map(|&x| {
            finite("x", x)?;
            Ok(wedge_stress_unchecked(
                model,
                construction,
                chi,
                rho_g,
                x,
                height,
            ))
        })
        .collect()
}

/// Weak radial stress-field scaling: `σ(x, h) = ρg h s(x/(χh))`. Returns `s(u)` for
/// `u ∈ [−1, 1]` (zero outside), i.e. the stress of the wedge with `ρg = 1`, `h = 1` at
/// `x = χu`.
pub fn radial_shape(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    u: f64,
) -> ContinuumResult<Stress> {
    wedge_stress(model, construction, chi, 1.0, chi * u, 1.0)
}

/// Integrated tractions on a horizontal cut through a wedge at depth `h`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BaseForces {
    /// `∫ σzz dx`: must equal the weight `ρg χ h²` above the cut.
    pub vertical: f64,
    /// `∫ σxz dx`: must vanish (no horizontal body force, traction-free surface).
    pub horizontal: f64,
    /// `∫ x σzz dx`: must vanish by moment balance about the apex (the weight's centroid is
    /// on the axis and `∫ σxz dx = 0`).
    pub moment: f64,
}

/// [`BaseForces`] of an OSL wedge at depth `h`, integrated exactly: the base stresses are
/// piecewise linear in `x` with kinks only where characteristics through the apex meet the
/// base, so Simpson's rule between those points is exact.
pub fn wedge_base_forces(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    h: f64,
) -> ContinuumResult<BaseForces> {
    model.check_wedge(construction, chi)?;
    finite("rho_g", rho_g)?;
    positive("h", h)?;
    let (lp, lm) = model.slopes();
    let mut pts = vec![-chi * h, chi * h, 0.0];
    for l in [lp, lm, -lp, -lm] {
        if l.abs() < chi {
            pts.push(l * h);
        }
    }
    pts.sort_by(|a, b| a.total_cmp(b));
    pts.dedup();
    let mut out = BaseForces {
        vertical: 0.0,
        horizontal: 0.0,
        moment: 0.0,
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let m = 0.5 * (a + b);
        let s = |x: f64| wedge_stress_unchecked(model, construction, chi, rho_g, x, h);
        let (sa, sm, sb) = (s(a), s(m), s(b));
        let simpson = |fa: f64, fm: f64, fb: f64| (b - a) * (fa + 4.0 * fm + fb) / 6.0;
        out.vertical += simpson(sa.szz, sm.szz, sb.szz);
        out.horizontal += simpson(sa.sxz, sm.sxz, sb.sxz);
        out.moment += simpson(a * sa.szz, m * sm.szz, b * sb.szz);
    }
    Ok(out)
}

/// Closed form (derived in this module) of `σzz` at the base of a **poured** OSL wedge:
/// `ρg (χh − μ|x|/λ+)/(χ − λ−)` for `|x| ≤ λ+ h` (a V-shaped dip if `μ < 0`, a hump if
/// `μ > 0`) and `ρg (χh − |x|)[λ+/(χ − λ−) − λ−/(χ − λ+)]/(λ+ − λ−)` for
/// `λ+ h ≤ |x| ≤ χh`; zero outside. Reduces to [`symmetric_wedge_szz`] for `μ = 0`.
pub fn poured_osl_wedge_szz(
    model: &OslModel,
    chi: f64,
    rho_g: f64,
    x: f64,
    h: f64,
) -> ContinuumResult<f64> {
    model.check_wedge(Construction::Poured, chi)?;
    finite("rho_g", rho_g)?;
    positive("h", h)?;
    let (lp, lm) = model.slopes();
    let xa = finite("x", x)?.abs();
    Ok(if xa > chi * h {
        0.0
    } else if xa <= lp * h {
        rho_g * (chi * h - model.mu * xa / lp) / (chi - lm)
    } else {
        rho_g * (chi * h - xa) * (lp / (chi - lm) - lm / (chi - lp)) / (lp - lm)
    })
}

/// Closed form of `PHYSICS.md` (*derived* there, confirmed by this module's tests) for `σzz`
/// at depth `h` in a wedge with the symmetric rule (OSL with `μ = 0`, `η = c0²`, `c0 < χ`):
/// `ρg χh/(χ + c0)` for `|x| ≤ c0 h`, `ρg χ(χh − |x|)/(χ² − c0²)` for `c0 h ≤ |x| ≤ χh`,
/// zero outside. (Sieved and poured coincide since `μ = 0`.)
pub fn symmetric_wedge_szz(c0: f64, chi: f64, rho_g: f64, x: f64, h: f64) -> ContinuumResult<f64> {
    positive("c0", c0)?;
    positive("chi", chi)?;
    if c0 >= chi {
        return Err(ContinuumError::RayOutsidePile { slope: c0, chi });
    }
    finite("rho_g", rho_g)?;
    positive("h", h)?;
    let xa = finite("x", x)?.abs();
    Ok(if xa > chi * h {
        0.0
    } else if xa <= c0 * h {
        rho_g * chi * h / (chi + c0)
    } else {
        rho_g * chi * (chi * h - xa) / (chi * chi - c0 * c0)
    })
}

/// Continuum point-load (Green) response of an OSL medium: one of the rays.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ray {
    /// Slope `dx/dz` of the ray at the depth considered.
    pub slope: f64,
    /// Horizontal position of the ray relative to the load point, at the depth considered.
    pub x_offset: f64,
    /// Horizontal component of the force carried (`= slope · fz`).
    pub fx: f64,
    /// Vertical component of the force carried (negative: tensile ray).
    pub fz: f64,
}

/// Response to a point force `(fx, fz)` in a **sieved** (unmirrored) OSL medium, or in a
/// poured one for a load whose rays do not reach the centreline (else use
/// [`point_response_poured`]): the force is resolved along the two downward characteristics
/// through the load point, `[λ+ ray, λ− ray]`, each carrying a force along itself, at
/// `depth_below` (≥ 0) below the load. The stress field is `σ = Σ f (λ², λ; λ, 1) δ(x − x_ray)`.
pub fn point_response(
    model: &OslModel,
    fx: f64,
    fz: f64,
    depth_below: f64,
) -> ContinuumResult<[Ray; 2]> {
    model.check()?;
    finite("fx", fx)?;
    finite("fz", fz)?;
    let d = finite("depth_below", depth_below)?;
    if d < 0.0 {
        return Err(ContinuumError::InvalidParameter {
            name: "depth_below",
            value: d,
        });
    }
    let (lp, lm) = model.slopes();
    let (fp, fm) = model.ray_forces(fx, fz);
    let ray = |l: f64, f: f64| Ray {
        slope: l,
        x_offset: l * d,
        fx: l * f,
        fz: f,
    };
    Ok([ray(lp, fp), ray(lm, fm)])
}

/// Response to a point force `(fx, fz)` applied at horizontal position `x0` (relative to the
/// centreline) in a **poured** OSL medium, at `depth_below` below the load. For `x0 > 0` the
/// rays have slopes `λ+` (outward) and `λ−` (inward); the inward ray meets the centreline at
/// depth `x0/|λ−|` below the load and there splits, by force balance at the junction, into an
/// outward ray on each side: `f (1 + λ−/λ+)/2` on slope `λ+` and `f (1 − λ−/λ+)/2` on slope
/// `−λ+` (vertical components). Mirror image for `x0 < 0`; a load exactly on the centreline
/// goes directly onto the two outward rays `±λ+`. Returns 2 rays, or 3 after a split (the
/// two refracted rays last: right then left); `x_offset` is relative to `x0`.
pub fn point_response_poured(
    model: &OslModel,
    x0: f64,
    fx: f64,
    fz: f64,
    depth_below: f64,
) -> ContinuumResult<Vec<Ray>> {
    model.check()?;
    let x0 = finite("x0", x0)?;
    finite("fx", fx)?;
    finite("fz", fz)?;
    let d = finite("depth_below", depth_below)?;
    if d < 0.0 {
        return Err(ContinuumError::InvalidParameter {
            name: "depth_below",
            value: d,
        });
    }
    if x0 < 0.0 {
        let rays = point_response_poured(model, -x0, -fx, fz, d)?;
        return Ok(rays
            .into_iter()
            .map(|r| Ray {
                slope: -r.slope,
                x_offset: -r.x_offset,
                fx: -r.fx,
                fz: r.fz,
            })
            .collect());
    }
    let (lp, lm) = model.slopes();
    // Force (fx, fz) delivered at the centreline, `since` above the depth considered, at
    // horizontal offset `at` from the load: onto the outward rays ±λ+ by force balance,
    // fa + fb = fz, λ+ (fa − fb) = fx.
    let on_centreline = |fx: f64, fz: f64, since: f64, at: f64| {
        let fa = 0.5 * (fz + fx / lp);
        let fb = 0.5 * (fz - fx / lp);
        [
            Ray {
                slope: lp,
                x_offset: at + lp * since,
                fx: lp * fa,
                fz: fa,
            },
            Ray {
                slope: -lp,
                x_offset: at - lp * since,
                fx: -lp * fb,
                fz: fb,
            },
        ]
    };
    if x0 == 0.0 {
        return Ok(on_centreline(fx, fz, d, 0.0).to_vec());
    }
    let (fp, fm) = model.ray_forces(fx, fz);
    let outward = Ray {
        slope: lp,
        x_offset: lp * d,
        fx: lp * fp,
        fz: fp,
    };
    let d_cross = x0 / (-lm);
    if d <= d_cross {
        Ok(vec![
            outward,
            Ray {
                slope: lm,
                x_offset: lm * d,
                fx: lm * fm,
                fz: fm,
            },
        ])
    } else {
        let [r, l] = on_centreline(lm * fm, fm, d - d_cross, -x0);
        Ok(vec![outward, r, l])
    }
}

/// Exact integral, upward along the line of slope `slope` through `(x, z)` to the free
/// surface, of a source per unit depth equal to `src_right` for `x' > 0` and `src_left`
/// for `x' < 0` (the line crosses `x' = 0` at most once).
pub fn integrate_upward(x: f64, z: f64, slope: f64, chi: f64, src_left: f64, src_right: f64) -> f64 {
    let z_entry = surface_entry_depth(x, z, slope, chi);
    let b = x - slope * z;
    let mut cuts = vec![z_entry, z];
    if slope != 0.0 {
        let z_cross = -b / slope;
        if z_cross > z_entry && z_cross < z {
            cuts.insert(1, z_cross);
        }
    }
    cuts.windows(2)
        .map(|w| {
            let xm = b + slope * 0.5 * (w[0] + w[1]);
            let src = if xm > 0.0 { src_right } else { src_left };
            src * (w[1] - w[0])
        })
        .sum()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// Wedge/model combinations used throughout: (model, chi).
    fn cases() -> Vec<(OslModel, f64)> {
        vec![
            (OslModel::symmetric(25.0 * DEG), 1.2),
            (OslModel::symmetric(40.0 * DEG), 0.9),
            (OslModel::asymmetric(30.0 * DEG, 15.0 * DEG), 1.1), // μ < 0
            (OslModel::asymmetric(15.0 * DEG, 30.0 * DEG), 1.1), // μ > 0
            (OslModel::three_neighbour(35.0 * DEG, 0.4), 1.0),
            (OslModel::fpa(25.0 * DEG), 1.0 / (25.0 * DEG).tan()),
        ]
    }

    pub(crate) fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect()
    }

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

    /// Checks force balance, the closure and the free-surface conditions of a stress field by
    /// central differences away from the kinks (the field is piecewise linear, so the
    /// differences are exact up to rounding).
    pub(crate) fn check_pde<F: Fn(f64, f64) -> Stress>(
        field: F,
        closure: impl Fn(f64, f64, Stress) -> f64,
        chi: f64,
        rho_g: f64,
        kinks: &[f64],
    ) {
        let h = 1e-5;
        let mut checked = 0;
        for iz in 1..=7 {
            let z = 0.37 * iz as f64;
            for ix in 0..41 {
                let x = chi * z * (-0.98 + 1.96 * ix as f64 / 40.0);
                let near_kink = kinks
                    .iter()
                    .chain([0.0].iter())
                    .any(|&l| (x - l * z).abs() < 10.0 * h * (1.0 + l.abs()));
                if near_kink {
                    continue;
                }
                let dx = |f: &dyn Fn(Stress) -> f64| {
                    (f(field(x + h, z)) - f(field(x - h, z))) / (2.0 * h)
                };
                let dz = |f: &dyn Fn(Stress) -> f64| {
                    (f(field(x, z + h)) - f(field(x, z - h))) / (2.0 * h)
                };
                let fx = dx(&|s| s.sxx) + dz(&|s| s.sxz);
                let fz = dx(&|s| s.sxz) + dz(&|s| s.szz);
                assert_abs_diff_eq!(fx, 0.0, epsilon = 1e-6 * rho_g);
                assert_abs_diff_eq!(fz, rho_g, epsilon = 1e-6 * rho_g);
                let s = field(x, z);
                assert_abs_diff_eq!(s.sxx, closure(x, z, s), epsilon = 1e-12 * rho_g * z);
                checked += 1;
            }
            // Traction-free surfaces x = ±χz: σ·n = 0 (here all components vanish).
            for side in [-1.0, 1.0] {
                let s = field(side * chi * z, z);
                for c in [s.szz, s.sxz, s.sxx] {
                    assert_abs_diff_eq!(c, 0.0, epsilon = 1e-12 * rho_g * z);
                }
            }
        }
        assert!(checked > 200);
    }

    #[test]
    fn continuum_wedge_satisfies_force_balance_closure_and_surface() {
        let rho_g = 1.7;
        for (m, chi) in cases() {
            let (lp, lm) = m.slopes();
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                check_pde(
                    |x, z| wedge_stress(&m, c, chi, rho_g, x, z).unwrap(),
                    |x, _, s| m.closure_sxx(c, x, s.szz, s.sxz),
                    chi,
                    rho_g,
                    &[lp, lm, -lp, -lm],
                );
            }
        }
    }

    #[test]
    fn continuum_riemann_variables_grow_by_eta_rho_g_along_characteristics() {
        let rho_g = 1.3;
        for (m, chi) in cases() {
            let (lp, lm) = m.slopes();
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                // Follow each characteristic inside the right half (x > 0 avoids the
                // centreline, where poured rays invert).
                for l in [lp, lm] {
                    let (x0, z0) = (0.5 * chi, 1.5);
                    let dz = 0.2;
                    let (x1, z1) = (x0 + l * dz, z0 + dz);
                    assert!(x1 > 0.0 && x1 < chi * z1);
                    let r = |x: f64, z: f64| {
                        let s = wedge_stress(&m, c, chi, rho_g, x, z).unwrap();
                        m.eta * s.szz + l * s.sxz
                    };
                    assert_relative_eq!(
                        r(x1, z1) - r(x0, z0),
                        m.eta * rho_g * dz,
                        max_relative = 1e-10
                    );
                }
            }
        }
    }

    #[test]
    fn continuum_characteristics_reproduce_symmetric_closed_form() {
        for (theta, chi) in [(20.0, 1.0), (30.0, 0.8), (40.0, 1.5), (10.0, 0.2)] {
            let c0 = (theta * DEG).tan();
            let m = OslModel::new(c0 * c0, 0.0);
            for c in [Construction::Sieved, Construction::Poured] {
                for h in [0.5, 1.0, 3.0] {
                    let rho_g = 2.0;
                    let xs = linspace(-1.05 * chi * h, 1.05 * chi * h, 211);
                    let prof = wedge_base_profile(&m, c, chi, rho_g, h, &xs).unwrap();
                    for (x, s) in xs.iter().zip(&prof) {
                        let exact = symmetric_wedge_szz(c0, chi, rho_g, *x, h).unwrap();
                        assert_abs_diff_eq!(s.szz, exact, epsilon = 1e-9);
                    }
                }
            }
        }
        // The three-neighbour continuum is the symmetric rule with c0 = tanθ √(1 − a).
        let lat = crate::rules::ThreeNeighbourLattice {
            theta: 35.0 * DEG,
            alpha: 0.4,
        };
        let m = lat.continuum();
        for x in linspace(-1.0, 1.0, 101) {
            let s = wedge_stress(&m, Construction::Sieved, 1.0, 1.0, x, 1.0).unwrap();
            let exact = symmetric_wedge_szz(lat.c0(), 1.0, 1.0, x, 1.0).unwrap();
            assert_abs_diff_eq!(s.szz, exact, epsilon = 1e-9);
        }
    }

    #[test]
    fn continuum_characteristics_reproduce_poured_closed_form() {
        for (m, chi) in cases() {
            for h in [0.7, 2.0] {
                for x in linspace(-1.02 * chi * h, 1.02 * chi * h, 203) {
                    let s = wedge_stress(&m, Construction::Poured, chi, 1.4, x, h).unwrap();
                    let exact = poured_osl_wedge_szz(&m, chi, 1.4, x, h).unwrap();
                    assert_abs_diff_eq!(s.szz, exact, epsilon = 1e-9);
                }
            }
        }
    }

    #[test]
    fn continuum_total_forces_at_base() {
        for (m, chi) in cases() {
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                for (rho_g, h) in [(1.0, 1.0), (2.5, 0.4), (0.8, 6.0)] {
                    let w = rho_g * chi * h * h;
                    let bf = wedge_base_forces(&m, c, chi, rho_g, h).unwrap();
                    assert_relative_eq!(bf.vertical, w, max_relative = 1e-12);
                    assert_abs_diff_eq!(bf.horizontal, 0.0, epsilon = 1e-12 * w);
                    assert_abs_diff_eq!(bf.moment, 0.0, epsilon = 1e-12 * w * chi * h);
                    // Independent check: trapezoid on a fine uniform grid (no knowledge of
                    // the kinks); error O(Δx²) at the kinks.
                    let n = 20001;
                    let xs = linspace(-chi * h, chi * h, n);
                    let prof = wedge_base_profile(&m, c, chi, rho_g, h, &xs).unwrap();
                    let dx = 2.0 * chi * h / (n - 1) as f64;
                    let total: f64 = prof
                        .windows(2)
                        .map(|p| 0.5 * (p[0].szz + p[1].szz) * dx)
                        .sum();
                    assert_relative_eq!(total, w, max_relative = 1e-6);
                }
            }
        }
    }

    #[test]
    fn continuum_weak_radial_scaling() {
        for (m, chi) in cases() {
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                let rho_g = 2.5;
                for h in [0.3, 1.0, 2.5, 7.0] {
                    for u in linspace(-1.1, 1.1, 45) {
                        let s = wedge_stress(&m, c, chi, rho_g, u * chi * h, h).unwrap();
                        let r = radial_shape(&m, c, chi, u).unwrap();
                        let scale = rho_g * h;
                        assert_abs_diff_eq!(s.szz, scale * r.szz, epsilon = 1e-12 * scale);
                        assert_abs_diff_eq!(s.sxz, scale * r.sxz, epsilon = 1e-12 * scale);
                        assert_abs_diff_eq!(s.sxx, scale * r.sxx, epsilon = 1e-12 * scale);
                    }
                }
            }
        }
    }

    fn max_szz(m: &OslModel, c: Construction, chi: f64) -> (f64, f64) {
        let xs = linspace(-chi, chi, 4001);
        let p = wedge_base_profile(m, c, chi, 1.0, 1.0, &xs).unwrap();
        let (i, s) = p
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.szz.total_cmp(&b.1.szz))
            .unwrap();
        (xs[i], s.szz)
    }

    #[test]
    fn continuum_poured_dip_hump_and_flat_top() {
        let poured = Construction::Poured;
        // μ < 0: central dip (FPA and a mirrored asymmetric lattice).
        for (m, chi) in [
            (OslModel::fpa(30.0 * DEG), 1.0 / (30.0 * DEG).tan()),
            (OslModel::fpa(35.0 * DEG), 1.0 / (35.0 * DEG).tan()),
            (OslModel::asymmetric(30.0 * DEG, 15.0 * DEG), 1.1),
        ] {
            assert!(m.mu < 0.0);
            let centre = wedge_stress(&m, poured, chi, 1.0, 0.0, 1.0).unwrap().szz;
            let (xmax, smax) = max_szz(&m, poured, chi);
            assert!(centre < smax - 1e-3, "no dip: {centre} vs {smax}");
            // The maximum sits where the outward characteristic from the apex meets the base.
            assert_abs_diff_eq!(xmax.abs(), m.slopes().0, epsilon = 1e-3);
        }
        // μ > 0: central hump (strict maximum at x = 0).
        let (m, chi) = (OslModel::asymmetric(15.0 * DEG, 30.0 * DEG), 1.1);
        let centre = wedge_stress(&m, poured, chi, 1.0, 0.0, 1.0).unwrap().szz;
        let (xmax, smax) = max_szz(&m, poured, chi);
        assert_abs_diff_eq!(xmax, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(centre, smax, epsilon = 1e-14);
        for x in [0.01, 0.1, 0.3] {
            let s = wedge_stress(&m, poured, chi, 1.0, x, 1.0).unwrap().szz;
            assert!(s < centre - 1e-4 * x);
        }
        // μ = 0: flat top of width 2 c0 h, neither dip nor hump.
        let (m, chi) = (OslModel::symmetric(25.0 * DEG), 1.2);
        let c0 = m.slopes().0;
        let centre = wedge_stress(&m, poured, chi, 1.0, 0.0, 1.0).unwrap().szz;
        let (_, smax) = max_szz(&m, poured, chi);
        assert_abs_diff_eq!(centre, smax, epsilon = 1e-12);
        for x in linspace(-c0, c0, 51) {
            let s = wedge_stress(&m, poured, chi, 1.0, x, 1.0).unwrap().szz;
            assert_abs_diff_eq!(s, centre, epsilon = 1e-12);
        }
    }

    #[test]
    fn continuum_poured_centreline_matching() {
        let (m, chi) = (OslModel::fpa(33.0 * DEG), 1.0 / (33.0 * DEG).tan());
        let c = Construction::Poured;
        let e = 1e-9;
        for z in [0.5, 1.0, 4.0] {
            let l = wedge_stress(&m, c, chi, 1.0, -e, z).unwrap();
            let r = wedge_stress(&m, c, chi, 1.0, e, z).unwrap();
            let o = wedge_stress(&m, c, chi, 1.0, 0.0, z).unwrap();
            assert_abs_diff_eq!(o.sxz, 0.0, epsilon = 1e-12 * z);
            assert_abs_diff_eq!(l.sxz, r.sxz, epsilon = 1e-8 * z);
            assert_abs_diff_eq!(l.sxx, r.sxx, epsilon = 1e-8 * z);
            assert_abs_diff_eq!(l.szz, r.szz, epsilon = 1e-8 * z);
            // Mirror symmetry.
            let a = wedge_stress(&m, c, chi, 1.0, 0.3 * z, z).unwrap();
            let b = wedge_stress(&m, c, chi, 1.0, -0.3 * z, z).unwrap();
            assert_abs_diff_eq!(a.szz, b.szz, epsilon = 1e-14 * z);
            assert_abs_diff_eq!(a.sxx, b.sxx, epsilon = 1e-14 * z);
            assert_abs_diff_eq!(a.sxz, -b.sxz, epsilon = 1e-14 * z);
        }
        // General matching conserves traction: with the returned σxz(0) and ησzz(0±) from the
        // incoming variables, σxx(0+) = σxx(0−) and σzz jumps by −2μσxz/η.
        let (lp, lm) = m.slopes();
        let (a, b) = (0.8, 0.3);
        let (rp, rl, sxz0) = centreline_matching(&m, a, b);
        let eszz_r = a - lm * sxz0;
        let eszz_l = b + lm * sxz0;
        assert_abs_diff_eq!(rp, eszz_r + lp * sxz0, epsilon = 1e-14);
        assert_abs_diff_eq!(rl, eszz_l - lp * sxz0, epsilon = 1e-14);
        let sxx_r = eszz_r + m.mu * sxz0;
        let sxx_l = eszz_l - m.mu * sxz0;
        assert_abs_diff_eq!(sxx_r, sxx_l, epsilon = 1e-14);
        assert_abs_diff_eq!(eszz_r - eszz_l, -2.0 * m.mu * sxz0, epsilon = 1e-14);
    }

    #[test]
    fn continuum_point_response_two_rays() {
        let (tl, tr) = (32.0 * DEG, 18.0 * DEG);
        let m = OslModel::asymmetric(tl, tr);
        for (fx, fz) in [(0.0, 1.0), (0.3, 1.0), (-0.7, 0.4), (2.0, 0.1)] {
            let d = 2.5;
            let [p, q] = point_response(&m, fx, fz, d).unwrap();
            // Force conservation and forces along the rays.
            assert_abs_diff_eq!(p.fx + q.fx, fx, epsilon = 1e-14);
            assert_abs_diff_eq!(p.fz + q.fz, fz, epsilon = 1e-14);
            for r in [p, q] {
                assert_abs_diff_eq!(r.fx, r.slope * r.fz, epsilon = 1e-15);
                assert_abs_diff_eq!(r.x_offset, r.slope * d, epsilon = 1e-15);
            }
            // Asymmetric two-neighbour lattice rule of PHYSICS.md: bond forces f_L, f_R along
            // (−sinθL, cosθL) and (sinθR, cosθR).
            let s = (tl + tr).sin();
            let f_l = (fz * tr.sin() - fx * tr.cos()) / s;
            let f_r = (fz * tl.sin() + fx * tl.cos()) / s;
            assert_relative_eq!(p.slope, tr.tan(), max_relative = 1e-14);
            assert_relative_eq!(q.slope, -tl.tan(), max_relative = 1e-14);
            assert_abs_diff_eq!(p.fz, f_r * tr.cos(), epsilon = 1e-14);
            assert_abs_diff_eq!(p.fx, f_r * tr.sin(), epsilon = 1e-14);
            assert_abs_diff_eq!(q.fz, f_l * tl.cos(), epsilon = 1e-14);
            assert_abs_diff_eq!(q.fx, -f_l * tl.sin(), epsilon = 1e-14);
        }
        // A large sideways push makes one ray tensile.
        let [_, q] = point_response(&m, 2.0, 0.1, 1.0).unwrap();
        assert!(q.fz < 0.0);
    }

    #[test]
    fn continuum_point_response_poured_crossing() {
        let m = OslModel::fpa(33.0 * DEG);
        let (lp, lm) = m.slopes();
        let (x0, fx, fz) = (0.6, 0.2, 1.0);
        let d_cross = x0 / -lm;
        let before = point_response_poured(&m, x0, fx, fz, 0.5 * d_cross).unwrap();
        assert_eq!(before.len(), 2);
        assert_eq!(
            before,
            point_response(&m, fx, fz, 0.5 * d_cross).unwrap().to_vec()
        );
        for d in [1.2 * d_cross, 5.0] {
            let rays = point_response_poured(&m, x0, fx, fz, d).unwrap();
            assert_eq!(rays.len(), 3);
            let sx: f64 = rays.iter().map(|r| r.fx).sum();
            let sz: f64 = rays.iter().map(|r| r.fz).sum();
            assert_abs_diff_eq!(sx, fx, epsilon = 1e-14);
            assert_abs_diff_eq!(sz, fz, epsilon = 1e-14);
            // Refracted rays leave the centreline at depth d_cross below the load.
            assert_abs_diff_eq!(rays[1].x_offset, -x0 + lp * (d - d_cross), epsilon = 1e-14);
            assert_abs_diff_eq!(rays[2].x_offset, -x0 - lp * (d - d_cross), epsilon = 1e-14);
            for r in &rays {
                assert_abs_diff_eq!(r.fx, r.slope * r.fz, epsilon = 1e-15);
            }
        }
        // Consistency with the field-level centreline matching: a δ-ray of vertical force f
        // on the inward family has R− = f(λ+ − λ−) per unit depth on x = 0; the outgoing
        // Riemann variables must equal the split forces times (λ+ − λ−).
        let rays = point_response_poured(&m, x0, fx, fz, 5.0).unwrap();
        let f_in = m.ray_forces(fx, fz).1;
        let (out_r, out_l, _) = centreline_matching(&m, f_in * (lp - lm), 0.0);
        assert_relative_eq!(out_r, rays[1].fz * (lp - lm), max_relative = 1e-12);
        assert_relative_eq!(out_l, rays[2].fz * (lp - lm), max_relative = 1e-12);
        // μ = 0: no refraction, the inward ray simply continues.
        let s = OslModel::symmetric(30.0 * DEG);
        let rays = point_response_poured(&s, x0, fx, fz, 5.0).unwrap();
        assert_abs_diff_eq!(rays[1].fz, 0.0, epsilon = 1e-15);
        let straight = point_response(&s, fx, fz, 5.0).unwrap()[1];
        assert_abs_diff_eq!(rays[2].fz, straight.fz, epsilon = 1e-14);
        assert_abs_diff_eq!(rays[2].x_offset, straight.x_offset, epsilon = 1e-13);
        // Mirror image and a load on the centreline.
        let l = point_response_poured(&m, -x0, -fx, fz, 5.0).unwrap();
        let r = point_response_poured(&m, x0, fx, fz, 5.0).unwrap();
        for (a, b) in l.iter().zip(&r) {
            assert_abs_diff_eq!(a.x_offset, -b.x_offset, epsilon = 1e-14);
            assert_abs_diff_eq!(a.fz, b.fz, epsilon = 1e-14);
        }
        let c = point_response_poured(&m, 0.0, fx, fz, 1.0).unwrap();
        assert_eq!(c.len(), 2);
        assert_abs_diff_eq!(c[0].fx + c[1].fx, fx, epsilon = 1e-14);
        assert_abs_diff_eq!(c[0].fz + c[1].fz, fz, epsilon = 1e-14);
    }

    /// Superposing the point responses of all weight elements of the wedge reproduces the
    /// characteristic solution of the base profile (bin averages). The discretisation is a
    /// midpoint rule in depth with each element spread uniformly over its width, so the
    /// error is O(δ²) away from kinks and O(δ/Δ) relative in the bins containing kinks.
    /// (In a symmetric wedge only the sum of the two split shares at the centreline matters;
    /// the split itself is tested by force balance in `continuum_point_response_poured_crossing`.)
    #[test]
    fn continuum_green_superposition_reproduces_wedge() {
        let (h, nz, nbins) = (1.0, 600usize, 40usize);
        let dz = h / nz as f64;
        for (m, chi, c) in [
            (
                OslModel::fpa(33.0 * DEG),
                1.0 / (33.0 * DEG).tan(),
                Construction::Poured,
            ),
            (
                OslModel::asymmetric(15.0 * DEG, 30.0 * DEG),
                1.1,
                Construction::Poured,
            ),
            (
                OslModel::asymmetric(30.0 * DEG, 15.0 * DEG),
                1.1,
                Construction::Sieved,
            ),
        ] {
            let width = 2.0 * chi * h;
            let bw = width / nbins as f64;
            let mut bins = vec![0.0; nbins];
            let mut deposit = |xa: f64, xb: f64, f: f64| {
                // Spread force f uniformly over [xa, xb] at the base.
                let (lo, hi) = if xa < xb { (xa, xb) } else { (xb, xa) };
                for (i, bin) in bins.iter_mut().enumerate() {
                    let b0 = -chi * h + i as f64 * bw;
                    let ov = (hi.min(b0 + bw) - lo.max(b0)).max(0.0);
                    if hi > lo {
                        *bin += f * ov / (hi - lo);
                    }
                }
            };
            for iz in 0..nz {
                let z = (iz as f64 + 0.5) * dz;
                let half = chi * z;
                let nx = 2 * ((half / dz).ceil() as usize).max(1);
                let wx = 2.0 * half / nx as f64;
                for ix in 0..nx {
                    let (xa, xb) = (-half + ix as f64 * wx, -half + (ix + 1) as f64 * wx);
                    let w = wx * dz; // ρg = 1
                                     // Sub-sample each element so that split rays are resolved.
                    let ns = 4;
                    for s in 0..ns {
                        let sa = xa + (xb - xa) * s as f64 / ns as f64;
                        let sb = xa + (xb - xa) * (s + 1) as f64 / ns as f64;
                        let xm = 0.5 * (sa + sb);
                        let rays = match c {
                            Construction::Poured => {
                                point_response_poured(&m, xm, 0.0, w / ns as f64, h - z).unwrap()
                            }
                            Construction::Sieved => point_response(&m, 0.0, w / ns as f64, h - z)
                                .unwrap()
                                .to_vec(),
                        };
                        for r in rays {
                            let x = xm + r.x_offset;
                            let half_w = 0.5 * (sb - sa);
                            deposit(x - half_w, x + half_w, r.fz);
                        }
                    }
                }
            }
            let total: f64 = bins.iter().sum();
            assert_relative_eq!(total, chi * h * h, max_relative = 1e-9);
            let mut max_err: f64 = 0.0;
            for (i, b) in bins.iter().enumerate() {
                let b0 = -chi * h + i as f64 * bw;
                let xs = linspace(b0, b0 + bw, 201);
                let p = wedge_base_profile(&m, c, chi, 1.0, h, &xs).unwrap();
                let avg: f64 = p
                    .windows(2)
                    .map(|q| 0.5 * (q[0].szz + q[1].szz))
                    .sum::<f64>()
                    / 200.0;
                max_err = max_err.max((b / bw - avg).abs());
            }
            // σzz ~ 1 here; measured max error 4e-6 to 1.4e-5 (nz = 600), tolerance 1e-4.
            assert!(max_err < 1e-4, "{m:?} {c:?}: max bin error {max_err}");
        }
    }

    #[test]
    fn continuum_serializes() {
        use crate::rules::{trollope_wedge_stress, ThreeNeighbourLattice, TrollopeModel};
        let m = OslModel::fpa(30.0 * DEG);
        let s = wedge_stress(&m, Construction::Poured, 1.7, 1.0, 0.2, 1.0).unwrap();
        let rays = point_response_poured(&m, 0.3, 0.0, 1.0, 2.0).unwrap();
        let v = serde_json::json!({
            "model": m,
            "construction": Construction::Poured,
            "stress": s,
            "rays": rays,
            "forces": wedge_base_forces(&m, Construction::Poured, 1.7, 1.0, 1.0).unwrap(),
            "lattice": ThreeNeighbourLattice { theta: 0.5, alpha: 0.3 },
            "trollope": trollope_wedge_stress(&TrollopeModel { theta: 0.5, k: 0.5 }, 1.0, 1.0, 0.1, 1.0).unwrap(),
        });
        let text = serde_json::to_string(&v).unwrap();
        assert!(text.contains("\"eta\":1.0") && text.contains("\"Poured\""));
        let back: OslModel = serde_json::from_value(v["model"].clone()).unwrap();
        assert_eq!(back, m);
        let st: Stress = serde_json::from_value(v["stress"].clone()).unwrap();
        assert_eq!(st, s);
    }
}
