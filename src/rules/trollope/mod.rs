//! Trollope's rule (1968) and its rectified variant: diagonals at ±θ, a share `k`, and a
//! horizontal row force (see `kernel.rs` for the grain, `rectified.rs` for the vector-sum variant).
//!
//! Scenario specs [`TrollopeSpec`], [`TrollopeRectifiedSpec`] and their [`Rule`] impls; kernels
//! [`Trollope`], [`TrollopeRectified`], [`NoisyTrollope`]; continuum limits in `continuum.rs`.

mod continuum;
mod kernel;
mod noisy;
mod rectified;

pub use continuum::{
    trollope_wedge_base_profile, trollope_wedge_stress, trollope_wedge_szz, TrollopeModel,
    TrollopeStress,
};
pub use kernel::Trollope;
pub use noisy::NoisyTrollope;
pub use rectified::TrollopeRectified;

use super::conditioning::{angle_span, inv, within_limit};
use super::rule::{
    invalid, nominal, osl_rays, sampler, Continuum, KernelVisitor, MeanResponse, ParamInfo,
    PointRayError, PointRays, RayQuery, Rule, RuleError, RuleInfo, Scene, SceneKind, WedgeModel,
    ANGLE_RANGE, NUMBER_OR_LAW,
};
use super::{expect2, LatticeShape, LinearCoefs};
use crate::continuum::{ContinuumError, OslModel, Stress};
use crate::noise::{Param, Sampler, ValidRange};
use serde::{Deserialize, Serialize};

/// Valid range of Trollope's share k.
pub const K_RANGE: ValidRange = ValidRange::left_open(0.0, 1.0);

/// Trollope's rule.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrollopeSpec {
    /// Diagonal angle from the vertical, degrees.
    pub theta_deg: Param,
    /// Share k in (0, 1].
    pub k: Param,
}

/// Rectified Trollope rule: the vector sum of every force on the grain is split by Trollope's
/// shares (an OSL model, see [`TrollopeRectified`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrollopeRectifiedSpec {
    /// Diagonal angle from the vertical, degrees.
    pub theta_deg: Param,
    /// Share k in (0, 1].
    pub k: Param,
}

/// Trollope's rule: its three characteristic directions and how a weight is shared (result.json
/// `theory.trollope`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TrollopeTheory {
    /// `T = tan θ`.
    pub tan_theta: f64,
    /// `k`.
    pub k: f64,
    /// The two diagonal directions `dx/dz`: `[+T, −T]`; the third direction is the row (dz = 0).
    pub diagonal_slopes: [f64; 2],
    /// Vertical share of a weight sent down the outward diagonal, `1/(1+k)`.
    pub outward_share: f64,
    /// Vertical share sent down the inward diagonal, `k/(1+k)`.
    pub inward_share: f64,
    /// Horizontal force per unit weight passed along the row, `(1−k)T/(1+k)`.
    pub row_share: f64,
}

/// Prepared noisy Trollope rule: the (fixed) angle in radians and the sampler of `k`.
#[derive(Clone, Copy, Debug)]
pub struct TrollopePlan(f64, Sampler);

fn nominal_pair(theta_deg: &Param, k: &Param) -> Result<(f64, f64), RuleError> {
    Ok((
        nominal("theta_deg", theta_deg, ANGLE_RANGE)?.to_radians(),
        nominal("k", k, K_RANGE)?,
    ))
}

fn condition(theta_deg: &Param) -> f64 {
    let (a, b) = angle_span(theta_deg);
    inv(a.to_radians().sin()).max(inv(b.to_radians().cos()))
}

fn check_conditioning(theta_deg: &Param) -> Result<f64, RuleError> {
    within_limit(condition(theta_deg), "rule.theta_deg", theta_deg, |a_min| {
        format!(
            "κ = max(1/sin θ, 1/cos θ). Keep θ within [{a_min:.6}°, {:.6}°]",
            90.0 - a_min
        )
    })
}

/// The lattice checks of a rule with a row force; `horizontal`: horizontal point loads given as
/// weight enter the row too.
fn check_row_lattice(k: &Param, scene: &Scene, horizontal: bool) -> Result<(), RuleError> {
    match scene.kind {
        SceneKind::PeriodicSlab => {
            // Trollope's rule puts a horizontal load given as weight on the row.
            let horizontal = horizontal && scene.loads.iter().any(|p| p.fx != 0.0 && p.via_weight);
            if *k != Param::Fixed(1.0) || horizontal {
                return Err(invalid(
                    "lattice.sides",
                    "\"periodic\"",
                    "Trollope's row force (k < 1, or horizontal point loads) builds up along every row and a periodic row cannot balance it; use \"walls\"",
                ));
            }
        }
        SceneKind::SievedWedge => {
            return Err(invalid(
                "lattice.construction",
                "\"sieved\"",
                "Trollope's row force must run from each free surface toward the centreline; use \"poured\"",
            ))
        }
        SceneKind::WalledSlab | SceneKind::PouredWedge => {}
    }
    Ok(())
}

fn params<'a>(theta_deg: &'a Param, k: &'a Param) -> Vec<(&'static str, &'a Param, ValidRange)> {
    vec![("theta_deg", theta_deg, ANGLE_RANGE), ("k", k, K_RANGE)]
}

fn shape(theta_deg: &Param, k: &Param) -> Result<LatticeShape, RuleError> {
    let (t, k) = nominal_pair(theta_deg, k)?;
    Ok(Trollope::new(t, k).shape())
}

impl WedgeModel for TrollopeModel {
    fn stress(&self, chi: f64, rho_g: f64, x: f64, z: f64) -> Result<Stress, ContinuumError> {
        Ok(trollope_wedge_stress(self, chi, rho_g, x, z)?.stress)
    }

    fn base_profile(
        &self,
        chi: f64,
        rho_g: f64,
        height: f64,
        xs: &[f64],
    ) -> Result<Vec<Stress>, ContinuumError> {
        let s = trollope_wedge_base_profile(self, chi, rho_g, height, xs)?;
        Ok(s.into_iter().map(|t| t.stress).collect())
    }

    fn closed_form(&self) -> &'static str {
        "trollope_wedge_szz"
    }

    fn closed_szz(&self, chi: f64, rho_g: f64, x: f64, h: f64) -> Result<f64, ContinuumError> {
        trollope_wedge_szz(self, chi, rho_g, x, h)
    }

    fn picture_name(&self) -> &'static str {
        "continuum (Trollope closed form)"
    }

    fn slab_eta(&self) -> f64 {
        self.theta.tan().powi(2)
    }
}

fn catalogue_params(k_range: &str) -> Vec<ParamInfo> {
    vec![
        ParamInfo {
            key: "theta_deg",
            meaning: "diagonal angle from the vertical",
            range: format!("{ANGLE_RANGE} degrees; a number only"),
        },
        ParamInfo {
            key: "k",
            meaning: "share of the inward diagonal (dimensionless)",
            range: format!("{K_RANGE}; {k_range}"),
        },
    ]
}

impl Rule for TrollopeSpec {
    const KIND: &'static str = "trollope";
    type NoisyPlan = TrollopePlan;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        params(&self.theta_deg, &self.k)
    }

    fn is_mirror_symmetric(&self) -> bool {
        true
    }

    fn slab_mirror_symmetric(&self) -> bool {
        // On a slab the row force runs one way (toward −x): mirror-symmetric only if k = 1.
        self.k == Param::Fixed(1.0)
    }

    fn validate_scene(&self, _scene: &Scene) -> Result<(), RuleError> {
        if !self.theta_deg.is_fixed() {
            return Err(invalid(
                "rule.theta_deg",
                self.theta_deg,
                "Trollope's rule tells its contact forces apart by the lattice diagonals, so its angle must be a number; make k random instead",
            ));
        }
        Ok(())
    }

    fn validate_lattice(&self, scene: &Scene) -> Result<(), RuleError> {
        check_row_lattice(&self.k, scene, true)
    }

    fn condition_number(&self) -> f64 {
        condition(&self.theta_deg)
    }

    fn check_conditioning(&self) -> Result<f64, RuleError> {
        check_conditioning(&self.theta_deg)
    }

    fn shape(&self) -> Result<LatticeShape, RuleError> {
        shape(&self.theta_deg, &self.k)
    }

    fn max_bond_reach(&self) -> Result<f64, RuleError> {
        Ok(nominal("theta_deg", &self.theta_deg, ANGLE_RANGE)?
            .to_radians()
            .tan())
    }

    fn bonds(&self) -> usize {
        2
    }

    fn row_force_k(&self) -> Option<&Param> {
        Some(&self.k)
    }

    fn with_kernel<V: KernelVisitor>(&self, _sieved: bool, v: V) -> Result<V::Output, RuleError> {
        let (t, k) = nominal_pair(&self.theta_deg, &self.k)?;
        let k = Trollope::new(t, k);
        Ok(v.visit([k, k]))
    }

    fn noisy_plan(&self, _sieved: bool) -> Result<TrollopePlan, RuleError> {
        Ok(TrollopePlan(
            nominal("theta_deg", &self.theta_deg, ANGLE_RANGE)?.to_radians(),
            sampler("k", &self.k, K_RANGE)?,
        ))
    }

    fn with_noisy_kernel<V: KernelVisitor>(plan: &TrollopePlan, v: V) -> V::Output {
        let TrollopePlan(t, k) = *plan;
        v.visit([NoisyTrollope::new(t, k), NoisyTrollope::new(t, k)])
    }

    fn continuum(&self) -> Result<Continuum, RuleError> {
        let (theta, k) = nominal_pair(&self.theta_deg, &self.k)?;
        Ok(Continuum::Wedge(Box::new(TrollopeModel { theta, k })))
    }

    fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
        if q.in_wedge {
            return Err(PointRayError::NoModel(
                "a point load in a Trollope wedge (its row force meets an unloaded row at the centreline: an incompatible load)",
            ));
        }
        let (theta, k) = nominal_pair(&self.theta_deg, &self.k)?;
        // The load path decides the shares (see `trollope_point_rays`).
        Ok(continuum::trollope_point_rays(
            theta,
            k,
            q.fx,
            q.fz,
            q.depth,
            q.via_weight,
        ))
    }

    fn theory(
        &self,
        _bond_dx: &[f64; 3],
    ) -> Result<Option<(&'static str, serde_json::Value)>, RuleError> {
        let (theta, k) = nominal_pair(&self.theta_deg, &self.k)?;
        let t = theta.tan();
        let th = TrollopeTheory {
            tan_theta: t,
            k,
            diagonal_slopes: [t, -t],
            outward_share: 1.0 / (1.0 + k),
            inward_share: k / (1.0 + k),
            row_share: (1.0 - k) * t / (1.0 + k),
        };
        Ok(serde_json::to_value(th).ok().map(|v| (Self::KIND, v)))
    }

    fn mean_response(&self, _sieved: bool) -> Result<MeanResponse, RuleError> {
        let t = nominal("theta_deg", &self.theta_deg, ANGLE_RANGE)?.to_radians();
        let ks = sampler("k", &self.k, K_RANGE)?;
        let c = expect2(&ks, &Sampler::fixed(0.0), &|k, _| {
            LinearCoefs::of(&Trollope::new(t, k))
        })?;
        Ok(MeanResponse {
            coefs: [c, c],
            bonds: 2,
            row: true,
            scalar: false,
        })
    }

    fn catalogue() -> RuleInfo {
        RuleInfo {
            kind: Self::KIND,
            summary: "each incoming force passed on separately: p' − p = w/[c(1+k)], q' − q = wk/[c(1+k)], r' = r + (1−k) w tan θ/(1+k)",
            params: catalogue_params(NUMBER_OR_LAW),
            continuum: "three characteristics: the diagonals x = ±z tan θ and the horizontal row; a poured wedge has a V-shaped dip, σzz = [2kχh/(χ+T) + (1−k)|x|/T]/(1+k) for |x| ≤ Th (T = tan θ); k = 1 is the symmetric rule",
            notes: "a slab needs `sides: \"walls\"` for k < 1; a wedge must be poured",
            example: r#"{"kind": "trollope", "theta_deg": 30, "k": 0.4}"#,
        }
    }
}

impl Rule for TrollopeRectifiedSpec {
    const KIND: &'static str = "trollope_rectified";
    type NoisyPlan = std::convert::Infallible;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        params(&self.theta_deg, &self.k)
    }

    fn is_mirror_symmetric(&self) -> bool {
        true
    }

    fn slab_mirror_symmetric(&self) -> bool {
        self.k == Param::Fixed(1.0)
    }

    fn validate_scene(&self, _scene: &Scene) -> Result<(), RuleError> {
        if self.is_noisy() {
            return Err(invalid(
                "rule",
                Self::KIND,
                "trollope_rectified takes numbers only (its row sweep has no noisy kernel yet); use trollope with a random k",
            ));
        }
        Ok(())
    }

    fn validate_lattice(&self, scene: &Scene) -> Result<(), RuleError> {
        check_row_lattice(&self.k, scene, false)
    }

    fn condition_number(&self) -> f64 {
        condition(&self.theta_deg)
    }

    fn check_conditioning(&self) -> Result<f64, RuleError> {
        check_conditioning(&self.theta_deg)
    }

    fn shape(&self) -> Result<LatticeShape, RuleError> {
        let (t, k) = nominal_pair(&self.theta_deg, &self.k)?;
        Ok(TrollopeRectified::new(t, k).shape())
    }

    fn max_bond_reach(&self) -> Result<f64, RuleError> {
        Ok(nominal("theta_deg", &self.theta_deg, ANGLE_RANGE)?
            .to_radians()
            .tan())
    }

    fn bonds(&self) -> usize {
        2
    }

    fn row_force_k(&self) -> Option<&Param> {
        Some(&self.k)
    }

    fn with_kernel<V: KernelVisitor>(&self, _sieved: bool, v: V) -> Result<V::Output, RuleError> {
        let (t, k) = nominal_pair(&self.theta_deg, &self.k)?;
        let k = TrollopeRectified::new(t, k);
        Ok(v.visit([k, k]))
    }

    fn noisy_plan(&self, _sieved: bool) -> Result<Self::NoisyPlan, RuleError> {
        Err(invalid(
            "rule",
            Self::KIND,
            "trollope_rectified takes numbers only (its row sweep has no noisy kernel yet)",
        ))
    }

    fn with_noisy_kernel<V: KernelVisitor>(plan: &Self::NoisyPlan, _v: V) -> V::Output {
        match *plan {}
    }

    fn continuum(&self) -> Result<Continuum, RuleError> {
        let (t, k) = nominal_pair(&self.theta_deg, &self.k)?;
        Ok(Continuum::Osl(OslModel::trollope_rectified(t, k)))
    }

    fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
        let (theta, k) = nominal_pair(&self.theta_deg, &self.k)?;
        // Outward ray sharp; the inward ray is a geometric jump law whose variance grows by
        // t²(1−k²)/k² per layer (see rectified.rs).
        let m = OslModel::trollope_rectified(theta, k);
        let t = theta.tan();
        let inward_width = (q.depth * t * t * (1.0 - k * k) / (k * k)).max(0.0).sqrt();
        let width = |slope: f64| if slope < 0.0 { inward_width } else { 0.0 };
        Ok(PointRays {
            rays: osl_rays(
                &m,
                q,
                false,
                ["outward diagonal +tan θ", "inward ray −tan θ/k"],
                &width,
            )?,
            row: None,
        })
    }

    fn mean_response(&self, _sieved: bool) -> Result<MeanResponse, RuleError> {
        let (t, k) = nominal_pair(&self.theta_deg, &self.k)?;
        let c = LinearCoefs::of(&TrollopeRectified::new(t, k));
        Ok(MeanResponse {
            coefs: [c, c],
            bonds: 2,
            row: false,
            scalar: false,
        })
    }

    fn catalogue() -> RuleInfo {
        RuleInfo {
            kind: Self::KIND,
            summary: "the vector sum of every force on a grain (row force included) split by Trollope's shares",
            params: catalogue_params("a number only"),
            continuum: "OSL with η = tan²θ/k, μ = −tan θ (1−k)/k; rays +tan θ (outward diagonal, sharp) and −tan θ/k (inward, diffusing); poured wedge: a V-shaped dip, shallower than Trollope's",
            notes: "as trollope: walls for a slab, poured for a wedge; deterministic only",
            example: r#"{"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4}"#,
        }
    }
}
