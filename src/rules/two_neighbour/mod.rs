//! Two-neighbour rules: symmetric (Hong 1993; Bouchaud, Cates & Claudin 1995) and asymmetric.
//!
//! Scenario specs ([`SymmetricSpec`], [`AsymmetricSpec`]) and their [`Rule`] impls; the kernel is
//! [`TwoNeighbour`], its noisy form [`NoisyTwoNeighbour`], the OSL constructors in `continuum`,
//! the presets named by a repose angle ([`FpaSpec`], [`BccSpec`]) in `presets`.

mod continuum;
mod kernel;
mod noisy;
mod presets;

pub use kernel::TwoNeighbour;
pub use noisy::NoisyTwoNeighbour;
pub use presets::{bcc_theta_deg, cot_deg, BccSpec, FpaSpec, REPOSE_RANGE};

use super::conditioning::{angle_span, inv_sin_worst, within_limit};
use super::rule::{
    angle_param, nominal, osl_rays, sampler, Continuum, KernelVisitor, MeanResponse, PointRayError,
    PointRays, RayQuery, Rule, RuleError, RuleInfo, ANGLE_RANGE,
};
use super::{expect2, LatticeShape, LinearCoefs};
use crate::continuum::OslModel;
use crate::noise::{Param, Sampler, ValidRange};
use serde::{Deserialize, Serialize};

/// Symmetric two-neighbour rule (BCC): bonds at ±θ.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SymmetricSpec {
    /// Bond angle from the vertical, degrees (a number or a distribution).
    pub theta_deg: Param,
}

/// Asymmetric two-neighbour rule: left bond at θL, right bond at θR.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AsymmetricSpec {
    /// Left bond angle from the vertical, degrees.
    pub theta_left_deg: Param,
    /// Right bond angle from the vertical, degrees.
    pub theta_right_deg: Param,
}

/// Prepared samplers of a noisy two-neighbour rule: left, right, tied (one draw for both
/// bonds), mirrored left part (sieved wedge).
#[derive(Clone, Copy, Debug)]
pub struct TwoPlan(Sampler, Sampler, bool, bool);

fn with_two<V: KernelVisitor>(p: &TwoPlan, v: V) -> V::Output {
    let TwoPlan(l, r, tied, sieved) = *p;
    v.visit([
        NoisyTwoNeighbour::new(l, r, tied, false),
        NoisyTwoNeighbour::new(l, r, tied, sieved),
    ])
}

fn mean_two(l: &Sampler, r: &Sampler, sieved: bool) -> Result<MeanResponse, RuleError> {
    let c = expect2(l, r, &|a, b| {
        LinearCoefs::of(&TwoNeighbour::new(a.to_radians(), b.to_radians()))
    })?;
    let m = if sieved {
        expect2(l, r, &|a, b| {
            LinearCoefs::of(&TwoNeighbour::new(b.to_radians(), a.to_radians()))
        })?
    } else {
        c
    };
    Ok(MeanResponse {
        coefs: [c, m],
        bonds: 2,
        row: false,
        scalar: false,
    })
}

impl SymmetricSpec {
    fn theta(&self) -> Result<f64, RuleError> {
        Ok(nominal("theta_deg", &self.theta_deg, ANGLE_RANGE)?.to_radians())
    }
}

impl Rule for SymmetricSpec {
    const KIND: &'static str = "symmetric";
    type NoisyPlan = TwoPlan;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        vec![("theta_deg", &self.theta_deg, ANGLE_RANGE)]
    }

    fn is_mirror_symmetric(&self) -> bool {
        true
    }

    fn condition_number(&self) -> f64 {
        let (a, b) = angle_span(&self.theta_deg);
        inv_sin_worst(2.0 * a, 2.0 * b)
    }

    fn check_conditioning(&self) -> Result<f64, RuleError> {
        within_limit(
            self.condition_number(),
            "rule.theta_deg",
            self.theta_deg,
            |a_min| {
                format!(
                    "κ = 1/sin(2θ); the two bonds are nearly parallel. Keep θ within [{:.6}°, {:.6}°]",
                    a_min / 2.0,
                    90.0 - a_min / 2.0
                )
            },
        )
    }

    fn shape(&self) -> Result<LatticeShape, RuleError> {
        let t = self.theta()?;
        Ok(TwoNeighbour::new(t, t).shape())
    }

    fn max_bond_reach(&self) -> Result<f64, RuleError> {
        Ok(self.theta()?.tan())
    }

    fn bonds(&self) -> usize {
        2
    }

    fn with_kernel<V: KernelVisitor>(&self, _sieved: bool, v: V) -> Result<V::Output, RuleError> {
        let t = self.theta()?;
        let k = TwoNeighbour::new(t, t);
        Ok(v.visit([k, k]))
    }

    fn noisy_plan(&self, _sieved: bool) -> Result<TwoPlan, RuleError> {
        let s = sampler("theta_deg", &self.theta_deg, ANGLE_RANGE)?;
        Ok(TwoPlan(s, s, true, false))
    }

    fn with_noisy_kernel<V: KernelVisitor>(plan: &TwoPlan, v: V) -> V::Output {
        with_two(plan, v)
    }

    fn continuum(&self) -> Result<Continuum, RuleError> {
        Ok(Continuum::Osl(OslModel::symmetric(self.theta()?)))
    }

    fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
        let m = OslModel::symmetric(self.theta()?);
        Ok(PointRays {
            rays: osl_rays(&m, q, true, ["ray +tan θ", "ray −tan θ"], &|_| 0.0)?,
            row: None,
        })
    }

    fn mean_response(&self, _sieved: bool) -> Result<MeanResponse, RuleError> {
        let s = sampler("theta_deg", &self.theta_deg, ANGLE_RANGE)?;
        let c = expect2(&s, &Sampler::fixed(0.0), &|t, _| {
            let t = t.to_radians();
            LinearCoefs::of(&TwoNeighbour::new(t, t))
        })?;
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
            summary: "two neighbours below at ±θ (BCC): (f2 − f1) sin θ = Fx, (f1 + f2) cos θ = Fz",
            params: vec![angle_param("theta_deg", "bond angle from the vertical")],
            continuum: "wave equation; OSL with η = tan²θ, μ = 0; a point load travels on exactly two rays x = ±z tan θ",
            notes: "any lattice",
            example: r#"{"kind": "symmetric", "theta_deg": 30}"#,
        }
    }
}

impl AsymmetricSpec {
    fn thetas(&self) -> Result<(f64, f64), RuleError> {
        Ok((
            nominal("theta_left_deg", &self.theta_left_deg, ANGLE_RANGE)?.to_radians(),
            nominal("theta_right_deg", &self.theta_right_deg, ANGLE_RANGE)?.to_radians(),
        ))
    }
}

impl Rule for AsymmetricSpec {
    const KIND: &'static str = "asymmetric";
    type NoisyPlan = TwoPlan;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        vec![
            ("theta_left_deg", &self.theta_left_deg, ANGLE_RANGE),
            ("theta_right_deg", &self.theta_right_deg, ANGLE_RANGE),
        ]
    }

    fn is_mirror_symmetric(&self) -> bool {
        self.theta_left_deg == self.theta_right_deg
    }

    fn condition_number(&self) -> f64 {
        let (la, lb) = angle_span(&self.theta_left_deg);
        let (ra, rb) = angle_span(&self.theta_right_deg);
        inv_sin_worst(la + ra, lb + rb)
    }

    fn check_conditioning(&self) -> Result<f64, RuleError> {
        within_limit(
            self.condition_number(),
            "rule.theta_left_deg + rule.theta_right_deg",
            format!("{} + {}", self.theta_left_deg, self.theta_right_deg),
            |a_min| {
                format!(
                    "κ = 1/sin(θL + θR); the two bonds are nearly parallel. Keep θL + θR within [{:.6}°, {:.6}°]",
                    a_min,
                    180.0 - a_min
                )
            },
        )
    }

    fn shape(&self) -> Result<LatticeShape, RuleError> {
        let (l, r) = self.thetas()?;
        Ok(TwoNeighbour::new(l, r).shape())
    }

    fn max_bond_reach(&self) -> Result<f64, RuleError> {
        let (l, r) = self.thetas()?;
        Ok(l.tan().max(r.tan()))
    }

    fn bonds(&self) -> usize {
        2
    }

    fn with_kernel<V: KernelVisitor>(&self, sieved: bool, v: V) -> Result<V::Output, RuleError> {
        let (l, r) = self.thetas()?;
        let k = TwoNeighbour::new(l, r);
        let left = if sieved { k.mirrored() } else { k };
        Ok(v.visit([k, left]))
    }

    fn noisy_plan(&self, sieved: bool) -> Result<TwoPlan, RuleError> {
        Ok(TwoPlan(
            sampler("theta_left_deg", &self.theta_left_deg, ANGLE_RANGE)?,
            sampler("theta_right_deg", &self.theta_right_deg, ANGLE_RANGE)?,
            false,
            sieved,
        ))
    }

    fn with_noisy_kernel<V: KernelVisitor>(plan: &TwoPlan, v: V) -> V::Output {
        with_two(plan, v)
    }

    fn continuum(&self) -> Result<Continuum, RuleError> {
        let (l, r) = self.thetas()?;
        Ok(Continuum::Osl(OslModel::asymmetric(l, r)))
    }

    fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
        let (l, r) = self.thetas()?;
        let m = OslModel::asymmetric(l, r);
        Ok(PointRays {
            rays: osl_rays(&m, q, true, ["ray +tan θR", "ray −tan θL"], &|_| 0.0)?,
            row: None,
        })
    }

    fn mean_response(&self, sieved: bool) -> Result<MeanResponse, RuleError> {
        let l = sampler("theta_left_deg", &self.theta_left_deg, ANGLE_RANGE)?;
        let r = sampler("theta_right_deg", &self.theta_right_deg, ANGLE_RANGE)?;
        mean_two(&l, &r, sieved)
    }

    fn catalogue() -> RuleInfo {
        RuleInfo {
            kind: Self::KIND,
            summary: "two neighbours below, left bond at θL, right bond at θR (a sheared lattice)",
            params: vec![
                angle_param("theta_left_deg", "left bond angle from the vertical"),
                angle_param("theta_right_deg", "right bond angle from the vertical"),
            ],
            continuum: "OSL with η = tan θL tan θR, μ = tan θR − tan θL; rays x = +z tan θR and x = −z tan θL; a poured wedge (rule mirrored in the left half) has a central dip for μ < 0",
            notes: "any lattice; `construction: \"poured\"` mirrors it at the centreline of a wedge",
            example: r#"{"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}"#,
        }
    }
}
