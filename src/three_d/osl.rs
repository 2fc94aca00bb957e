//! The OSL theory of a cone run: the rule's own closure, the cone's base profile by
//! characteristics ([`crate::theory::cone::cone_base_profile`]), evaluated on the base grains,
//! and the lattice's rings against it (docs/cones.md, docs/cone-theory.md).
//!
//! - A sieved cone of the symmetric rule (triangular stacking) takes
//!   [`triangular_symmetric_closure`]`(θ)`: the azimuthal average `η = tan²θ/2`, `μ = 0` of the
//!   three-bond closure, with `σφφ = σrr` (both hoop closures coincide when `μ = 0`). It is an
//!   approximation of that lattice, whose exact continuum is three rays (`rays.rs`).
//! - A poured cone of the asymmetric / FPA rule takes the rule's own closure: meridional
//!   `OslModel::asymmetric(θL, θR)` (= [`fpa_closure`]`(φ)` for the preset), hoop
//!   `σφφ = η σzz − tL σrz` (`poured.rs` derives both from the bond geometry).

use crate::continuum::cone::Hoop;
use crate::continuum::{Construction, OslModel};
use crate::theory::cone::{
    cone_base_profile, fpa_closure, triangular_symmetric_closure, ConeTheoryError,
};
use serde::Serialize;

/// Points of the table the base grains are interpolated from.
const TABLE: usize = 4097;

/// The closure a cone run's OSL theory uses, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct ConeClosure {
    /// The meridional closure `σrr = η σzz + μ σrz`.
    pub model: OslModel,
    /// The hoop closure.
    pub hoop: Hoop,
    /// Sieved or poured.
    pub construction: Construction,
    /// Where the closure comes from, in words.
    pub source: String,
}

impl ConeClosure {
    /// The sieved three-bond symmetric rule at `theta` (radians).
    pub fn triangular_symmetric(theta: f64) -> ConeClosure {
        ConeClosure {
            model: triangular_symmetric_closure(theta),
            hoop: Hoop::EqualsRadial,
            construction: Construction::Sieved,
            source: format!(
                "triangular_symmetric_closure({:.6} deg): the azimuthal average eta = tan^2(theta)/2, \
                 mu = 0 of the three-bond closure (its three-fold part +-(tan theta/2) cos 3psi \
                 sigma_rz dropped); hoop closure sigma_phiphi = sigma_rr (with mu = 0 it is also \
                 sigma_phiphi = eta sigma_zz)",
                theta.to_degrees()
            ),
        }
    }

    /// The poured cone's azimuth-oriented rule with bonds at `theta_l` (inward) and `theta_r`
    /// (outward), radians; `fpa` names the FPA preset's repose angle (degrees) if it is one.
    pub fn poured(theta_l: f64, theta_r: f64, fpa: Option<f64>) -> ConeClosure {
        let tl = theta_l.tan();
        let (model, name) = match fpa {
            Some(phi) => (
                fpa_closure(phi.to_radians()),
                format!("fpa_closure({phi} deg) (eta = 1, mu = -2 tan phi)"),
            ),
            None => (
                OslModel::asymmetric(theta_l, theta_r),
                format!(
                    "OslModel::asymmetric({:.6} deg, {:.6} deg) (eta = tan(theta_l) tan(theta_r), \
                     mu = tan(theta_r) - tan(theta_l))",
                    theta_l.to_degrees(),
                    theta_r.to_degrees()
                ),
            ),
        };
        ConeClosure {
            model,
            hoop: Hoop::Linear(-tl),
            construction: Construction::Poured,
            source: format!(
                "the poured rule's own continuum: meridional {name}, exactly the bonds' closure; \
                 hoop sigma_phiphi = eta sigma_zz - tan(theta_l) sigma_rz (nu = {:.6}), the \
                 lattice's own hoop closure (inward bonds spread sideways by s = \
                 sqrt(tan(theta_l) (tan(theta_l) + tan(theta_r))), which makes sigma_phiphi = \
                 sigma_rr on the axis)",
                -tl
            ),
        }
    }
}

/// The OSL base profile of a run, as result.json reports it (`theory.osl`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OslTheoryDoc {
    /// `"osl_cone"`.
    pub kind: &'static str,
    /// `"sieved"` or `"poured"`.
    pub construction: &'static str,
    /// Where the closure comes from.
    pub closure: String,
    /// η.
    pub eta: f64,
    /// μ.
    pub mu: f64,
    /// ν of the hoop closure `σφφ = η σzz + ν σrz`.
    pub nu: f64,
    /// Characteristic slopes `[λ+, λ−]`.
    pub slopes: [f64; 2],
    /// `σzz/(ρg h)` on the axis.
    pub centre: f64,
    /// The largest `σzz/(ρg h)`.
    pub peak: f64,
    /// Where it lies, `r/h`.
    pub peak_r_over_h: f64,
    /// `centre / peak`.
    pub centre_over_peak: f64,
    /// A central dip.
    pub dip: bool,
    /// The solution pulls somewhere.
    pub tensile: bool,
    /// The solver's assumptions in words.
    pub note: String,
}

/// A cone's OSL base profile, ready to be evaluated at any base point.
#[derive(Clone, Debug)]
pub struct OslCone {
    /// What result.json says about it.
    pub doc: OslTheoryDoc,
    chi: f64,
    szz: Vec<f64>,
}

impl OslCone {
    /// Solve the cone of surface slope `chi` with `closure`.
    pub fn solve(closure: &ConeClosure, chi: f64) -> Result<OslCone, ConeTheoryError> {
        let us: Vec<f64> = (0..TABLE)
            .map(|i| chi * i as f64 / (TABLE - 1) as f64)
            .collect();
        let p = cone_base_profile(&closure.model, closure.hoop, chi, closure.construction, &us)?;
        Ok(OslCone {
            doc: OslTheoryDoc {
                kind: "osl_cone",
                construction: p.construction,
                closure: closure.source.clone(),
                eta: p.eta,
                mu: p.mu,
                nu: p.nu,
                slopes: p.slopes,
                centre: p.centre,
                peak: p.peak,
                peak_r_over_h: p.peak_r_over_h,
                centre_over_peak: p.centre_over_peak,
                dip: p.dip,
                tensile: p.tensile,
                note: p.note,
            },
            chi,
            szz: p.sigma_zz,
        })
    }

    /// `σzz/(ρg h)` at `r/h = u` (linear interpolation in a table of 4097 points; 0 outside).
    pub fn at(&self, u: f64) -> f64 {
        let u = u.abs();
        if u.is_nan() || u >= self.chi {
            return 0.0;
        }
        let x = u / self.chi * (TABLE - 1) as f64;
        let k = (x as usize).min(TABLE - 2);
        let f = x - k as f64;
        self.szz[k] * (1.0 - f) + self.szz[k + 1] * f
    }
}

/// The lattice's rings against the OSL profile (`comparison.osl`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OslComparison {
    /// `Σ|σ_lattice − σ_OSL| / Σ σ_OSL` over the base grains.
    pub base_l1_relative: f64,
    /// The lattice's central ring over the OSL profile's (same grains).
    pub centre_ratio: f64,
    /// The lattice's largest ring over the OSL profile's largest ring.
    pub peak_ratio: f64,
    /// The lattice's central ring over its largest ring.
    pub lattice_centre_over_peak: f64,
    /// The same for the OSL profile (on the same rings).
    pub theory_centre_over_peak: f64,
    /// `r/h` of the lattice's largest ring.
    pub lattice_peak_r_over_h: f64,
    /// `r/h` of the OSL profile's largest ring.
    pub theory_peak_r_over_h: f64,
    /// The rings at a few `r/h` (linear interpolation between ring centres; `r/h = 0`: the
    /// central ring), lattice and OSL, in units of `ρg h`.
    pub samples: Vec<OslSample>,
}

/// The lattice's rings and the OSL profile at one `r/h`, in units of `ρg h`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OslSample {
    /// `r/h`.
    pub r_over_h: f64,
    /// The lattice.
    pub lattice: f64,
    /// The OSL profile (averaged over the same rings).
    pub theory: f64,
}

/// Where `comparison.osl.samples` are taken.
pub const SAMPLE_R_OVER_H: [f64; 8] = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0];

/// `v` over the rings `r/h = x` at `u` (the first ring below the second ring's centre).
fn ring_at(x: &[f64], v: &[f64], u: f64) -> f64 {
    match x.iter().position(|a| *a >= u) {
        None => f64::NAN,
        Some(0) => v[0],
        Some(k) => {
            let f = (u - x[k - 1]) / (x[k] - x[k - 1]);
            v[k - 1] * (1.0 - f) + v[k] * f
        }
    }
}

/// Compare the base (`szz` per grain, `osl` per grain) and its rings (`r`, `lattice`, `theory`)
/// at height `h`; `scale` is `ρg h` (the samples' unit).
pub fn compare(
    szz: &[f64],
    osl: &[f64],
    r: &[f64],
    lattice: &[f64],
    theory: &[f64],
    h: f64,
    scale: f64,
) -> OslComparison {
    let x: Vec<f64> = r.iter().map(|v| v / h).collect();
    let samples = SAMPLE_R_OVER_H
        .iter()
        .map(|&u| OslSample {
            r_over_h: u,
            lattice: ring_at(&x, lattice, u) / scale,
            theory: ring_at(&x, theory, u) / scale,
        })
        .filter(|s| s.lattice.is_finite() && s.theory.is_finite())
        .collect();
    let num: f64 = szz.iter().zip(osl).map(|(a, b)| (a - b).abs()).sum();
    let den: f64 = osl.iter().sum();
    let peak = |v: &[f64]| {
        v.iter()
            .enumerate()
            .fold((0usize, f64::NEG_INFINITY), |m, (i, x)| {
                if *x > m.1 {
                    (i, *x)
                } else {
                    m
                }
            })
    };
    let (il, pl) = peak(lattice);
    let (it, pt) = peak(theory);
    let first = |v: &[f64]| v.first().copied().unwrap_or(f64::NAN);
    let at = |i: usize| r.get(i).map_or(f64::NAN, |v| v / h);
    OslComparison {
        base_l1_relative: if den > 0.0 { num / den } else { f64::NAN },
        centre_ratio: first(lattice) / first(theory),
        peak_ratio: pl / pt,
        lattice_centre_over_peak: first(lattice) / pl,
        theory_centre_over_peak: first(theory) / pt,
        lattice_peak_r_over_h: at(il),
        theory_peak_r_over_h: at(it),
        samples,
    }
}
