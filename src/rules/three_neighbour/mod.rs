//! Three-neighbour rule (Claudin et al. 1998): bonds below-left, directly below, below-right.
//!
//! Scenario spec [`ThreeNeighbourSpec`] and its [`Rule`] impl; the kernel [`ThreeNeighbour`], the
//! noisy kernels, and the continuum limit ([`ThreeNeighbourLattice`]).

mod continuum;
mod kernel;
mod noisy;

pub use continuum::ThreeNeighbourLattice;
pub use kernel::ThreeNeighbour;
pub use noisy::{NoisyAlphaThreeNeighbour, NoisyThreeNeighbour};

use super::conditioning::{angle_span, inv, span, within_limit};
use super::rule::{
    angle_param, nominal, osl_rays, sampler, Continuum, KernelVisitor, MeanResponse, ParamInfo,
    PointRayError, PointRays, RayQuery, Rule, RuleError, RuleInfo, ANGLE_RANGE, NUMBER_OR_LAW,
};
use super::{expect2, LatticeShape, LinearCoefs};
use crate::continuum::OslModel;
use crate::noise::{Param, Sampler, ValidRange};
use serde::{Deserialize, Serialize};

/// Valid range of the three-neighbour rule's vertical share α.
pub const ALPHA_RANGE: ValidRange = ValidRange::at_least(0.0);

/// Three-neighbour rule: diagonals at ±θ and a vertical bond with f2 = α (f1 + f3).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ThreeNeighbourSpec {
    /// Diagonal angle from the vertical, degrees.
    pub theta_deg: Param,
    /// Vertical share α ≥ 0.
    pub alpha: Param,
}

/// Three-neighbour rule: continuum speed and the lattice's ray spreading (result.json
/// `theory.three_neighbour`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ThreeNeighbourTheory {
    /// `a = α/(cos θ + α)`.
    pub a: f64,
    /// `c0 = tan θ √(1 − a)` (`η = c0²`).
    pub c0: f64,
    /// Ray speed, columns per layer: `√(1 − a)`.
    pub ray_speed_columns: f64,
    /// Ray variance growth, columns² per layer: `a/2`.
    pub variance_rate_columns2: f64,
    /// Ray speed in x per layer (`c0`).
    pub ray_speed: f64,
    /// Ray variance growth in x² per layer (`a/2 · tan²θ`).
    pub variance_rate: f64,
}

/// Prepared samplers of the noisy three-neighbour rule: angle, vertical share.
#[derive(Clone, Copy, Debug)]
pub struct ThreePlan(Sampler, Sampler);

impl ThreeNeighbourSpec {
    fn nominal(&self) -> Result<ThreeNeighbourLattice, RuleError> {
        Ok(ThreeNeighbourLattice {
            theta: nominal("theta_deg", &self.theta_deg, ANGLE_RANGE)?.to_radians(),
            alpha: nominal("alpha", &self.alpha, ALPHA_RANGE)?,
        })
    }
}

impl Rule for ThreeNeighbourSpec {
    const KIND: &'static str = "three_neighbour";
    type NoisyPlan = ThreePlan;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        vec![
            ("theta_deg", &self.theta_deg, ANGLE_RANGE),
            ("alpha", &self.alpha, ALPHA_RANGE),
        ]
    }

    fn is_mirror_symmetric(&self) -> bool {
        true
    }

    fn condition_number(&self) -> f64 {
        let (a, b) = angle_span(&self.theta_deg);
        let (alpha_lo, _) = span(&self.alpha);
        inv(a.to_radians().sin()).max(inv(b.to_radians().cos() + alpha_lo.max(0.0)))
    }

    fn check_conditioning(&self) -> Result<f64, RuleError> {
        within_limit(
            self.condition_number(),
            "rule.theta_deg",
            format!("{} (alpha = {})", self.theta_deg, self.alpha),
            |a_min| {
                format!(
                    "κ = max(1/sin θ, 1/(cos θ + α)). Keep θ ≥ {a_min:.6}° (and, with α near 0, θ ≤ {:.6}°)",
                    90.0 - a_min
                )
            },
        )
    }

    fn shape(&self) -> Result<LatticeShape, RuleError> {
        let n = self.nominal()?;
        Ok(ThreeNeighbour::new(n.theta, n.alpha).shape())
    }

    fn max_bond_reach(&self) -> Result<f64, RuleError> {
        Ok(self.nominal()?.theta.tan())
    }

    fn bonds(&self) -> usize {
        3
    }

    fn with_kernel<V: KernelVisitor>(&self, _sieved: bool, v: V) -> Result<V::Output, RuleError> {
        let n = self.nominal()?;
        let k = ThreeNeighbour::new(n.theta, n.alpha);
        Ok(v.visit([k, k]))
    }

    fn noisy_plan(&self, _sieved: bool) -> Result<ThreePlan, RuleError> {
        Ok(ThreePlan(
            sampler("theta_deg", &self.theta_deg, ANGLE_RANGE)?,
            sampler("alpha", &self.alpha, ALPHA_RANGE)?,
        ))
    }

    fn with_noisy_kernel<V: KernelVisitor>(plan: &ThreePlan, v: V) -> V::Output {
        let ThreePlan(t, a) = *plan;
        match NoisyAlphaThreeNeighbour::new(t, a) {
            // a fixed angle: the down-left bond has a fixed direction
            Some(k) => v.visit([k.clone(), k]),
            None => v.visit([
                NoisyThreeNeighbour::new(t, a),
                NoisyThreeNeighbour::new(t, a),
            ]),
        }
    }

    fn continuum(&self) -> Result<Continuum, RuleError> {
        let n = self.nominal()?;
        Ok(Continuum::Osl(OslModel::three_neighbour(n.theta, n.alpha)))
    }

    fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
        let lat = self.nominal()?;
        let t = lat.theta.tan();
        let width = (lat.ray_variance_columns2(q.depth)).max(0.0).sqrt() * t;
        Ok(PointRays {
            rays: osl_rays(
                &lat.continuum(),
                q,
                false,
                ["ray +c0", "ray −c0"],
                &|_| width,
            )?,
            row: None,
        })
    }

    fn theory(
        &self,
        _bond_dx: &[f64; 3],
    ) -> Result<Option<(&'static str, serde_json::Value)>, RuleError> {
        let lat = self.nominal()?;
        let t = lat.theta.tan();
        let th = ThreeNeighbourTheory {
            a: lat.a(),
            c0: lat.c0(),
            ray_speed_columns: lat.ray_speed_columns(),
            variance_rate_columns2: lat.variance_rate_columns2(),
            ray_speed: lat.ray_speed_columns() * t,
            variance_rate: lat.variance_rate_columns2() * t * t,
        };
        Ok(serde_json::to_value(th).ok().map(|v| (Self::KIND, v)))
    }

    fn mean_response(&self, _sieved: bool) -> Result<MeanResponse, RuleError> {
        let t = sampler("theta_deg", &self.theta_deg, ANGLE_RANGE)?;
        let a = sampler("alpha", &self.alpha, ALPHA_RANGE)?;
        let c = expect2(&t, &a, &|x, y| {
            LinearCoefs::of(&ThreeNeighbour::new(x.to_radians(), y))
        })?;
        Ok(MeanResponse {
            coefs: [c, c],
            bonds: 3,
            row: false,
            scalar: false,
        })
    }

    fn catalogue() -> RuleInfo {
        RuleInfo {
            kind: Self::KIND,
            summary: "diagonals at ±θ and a vertical bond with f2 = α (f1 + f3)",
            params: vec![
                angle_param("theta_deg", "diagonal angle from the vertical"),
                ParamInfo {
                    key: "alpha",
                    meaning: "vertical share α (dimensionless)",
                    range: format!("{ALPHA_RANGE}; {NUMBER_OR_LAW}"),
                },
            ],
            continuum: "BCC with c0² = tan²θ cos θ/(cos θ + α): rays x = ±c0 z; with a = α/(cos θ + α) each ray moves √(1−a) columns per layer and its variance grows by a/2 columns² per layer",
            notes: "any lattice; a small alternating pattern between the rays (the k = π mode) is a lattice artefact",
            example: r#"{"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5}"#,
        }
    }
}
