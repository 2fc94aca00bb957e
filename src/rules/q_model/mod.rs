//! Scalar q-model (Liu et al. 1995; Coppersmith et al. 1996): the parabolic limit.
//!
//! Scenario spec [`QModelSpec`] and its [`Rule`] impl; kernels [`QModel2`], [`QModel3`] and the
//! noisy [`NoisyQModel`]; the mean-field load law [`load_density`].

mod kernel;
mod noisy;

pub use kernel::{QModel, QModel2, QModel3};
pub use noisy::NoisyQModel;

use super::rule::{
    check_params, invalid, Continuum, KernelVisitor, LoadDensity, MeanResponse, ParamInfo,
    PointRay, PointRayError, PointRays, RayQuery, Rule, RuleError, RuleInfo, Scene,
};
use super::{LatticeShape, LinearCoefs};
use crate::noise::{FractionSampler, Param, QParam, ValidRange};
use serde::{Deserialize, Serialize};

/// Scalar q-model.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct QModelSpec {
    /// Number of lower neighbours (2 or 3).
    pub neighbours: usize,
    /// Fractions passed to each neighbour.
    pub q: QParam,
}

/// Scalar q-model: a point load's single peak drifts and diffuses (exact for fixed fractions;
/// result.json `theory.q_model`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct QModelTheory {
    /// Fractions, leftmost neighbour first (means for random q).
    pub q: Vec<f64>,
    /// Mean horizontal drift per layer, `Σ q_j Δx_j`.
    pub drift_per_layer: f64,
    /// Variance growth per layer, `Σ q_j Δx_j² − drift²`.
    pub variance_per_layer: f64,
}

/// Prepared noisy q-model: the fraction sampler, the number of neighbours, and whether the left
/// part mirrors it (sieved wedge).
#[derive(Clone, Debug)]
pub struct QPlan(FractionSampler, usize, bool);

/// The q-model's mean-field load distribution for fractions uniform on the simplex:
/// `P(v) = N^N v^(N−1) e^(−Nv) / (N−1)!`.
pub fn load_density(n: usize, v: f64) -> f64 {
    if v < 0.0 {
        return 0.0;
    }
    let nf = n as f64;
    let fact: f64 = (1..n).map(|k| k as f64).product();
    nf.powi(n as i32) * v.powi(n as i32 - 1) * (-nf * v).exp() / fact
}

impl QModelSpec {
    fn fractions_error(&self, e: impl std::fmt::Display) -> RuleError {
        invalid(
            "rule.q",
            serde_json::to_string(&self.q).unwrap_or_default(),
            e.to_string(),
        )
    }

    /// The mean fractions, leftmost first (the fixed ones for a deterministic q).
    pub fn mean_fractions(&self) -> Result<Vec<f64>, RuleError> {
        self.q
            .sampler(self.neighbours)
            .map(|s| s.mean_fractions())
            .map_err(|e| self.fractions_error(e))
    }

    /// The fixed fractions, leftmost first (None for random q).
    pub fn fixed_fractions(&self) -> Option<Vec<f64>> {
        match &self.q {
            QParam::Scalar(Param::Fixed(l)) if self.neighbours == 2 => Some(vec![*l, 1.0 - *l]),
            QParam::Explicit(v) => Some(v.clone()),
            _ => None,
        }
    }

    fn drift(&self, bond_dx: &[f64; 3]) -> Result<(Vec<f64>, f64, f64), RuleError> {
        let q = self.mean_fractions()?;
        let v: f64 = q.iter().zip(bond_dx).map(|(q, x)| q * x).sum();
        let m2: f64 = q.iter().zip(bond_dx).map(|(q, x)| q * x * x).sum();
        Ok((q, v, m2))
    }
}

impl Rule for QModelSpec {
    const KIND: &'static str = "q_model";
    type NoisyPlan = QPlan;

    fn params(&self) -> Vec<(&'static str, &Param, ValidRange)> {
        vec![]
    }

    fn is_noisy(&self) -> bool {
        !self.q.is_fixed()
    }

    fn is_mirror_symmetric(&self) -> bool {
        match &self.q {
            QParam::Scalar(Param::Fixed(v)) => *v == 0.5,
            QParam::Scalar(_) => false,
            QParam::Explicit(v) => v.iter().zip(v.iter().rev()).all(|(a, b)| a == b),
            QParam::UniformSimplex | QParam::Singular | QParam::Dirichlet(_) => true,
        }
    }

    fn validate_params(&self, scene: &Scene) -> Result<(), RuleError> {
        check_params(&self.params())?;
        let n = self.neighbours;
        if n != 2 && n != 3 {
            return Err(invalid("rule.neighbours", n, "must be 2 or 3"));
        }
        self.q.validate(n).map_err(|e| self.fractions_error(e))?;
        for (i, p) in scene.loads.iter().enumerate() {
            if p.fx != 0.0 {
                return Err(invalid(
                    &format!("load.point_loads[{i}].fx"),
                    p.fx,
                    "the scalar q-model carries vertical forces only: fx must be 0",
                ));
            }
        }
        Ok(())
    }

    fn condition_number(&self) -> f64 {
        1.0
    }

    fn check_conditioning(&self) -> Result<f64, RuleError> {
        Ok(1.0)
    }

    fn shape(&self) -> Result<LatticeShape, RuleError> {
        Ok(QModel::new(&self.mean_fractions()?).shape())
    }

    fn max_bond_reach(&self) -> Result<f64, RuleError> {
        Ok(if self.neighbours == 2 { 0.5 } else { 1.0 })
    }

    fn bonds(&self) -> usize {
        self.neighbours
    }

    fn is_scalar(&self) -> bool {
        true
    }

    fn with_kernel<V: KernelVisitor>(&self, sieved: bool, v: V) -> Result<V::Output, RuleError> {
        let q = QModel::new(&self.mean_fractions()?);
        let left = if sieved { q.mirrored() } else { q };
        Ok(if q.neighbours() == 2 {
            v.visit([QModel2(q), QModel2(left)])
        } else {
            v.visit([QModel3(q), QModel3(left)])
        })
    }

    fn noisy_plan(&self, sieved: bool) -> Result<QPlan, RuleError> {
        let f = self
            .q
            .sampler(self.neighbours)
            .map_err(|e| self.fractions_error(e))?;
        Ok(QPlan(f, self.neighbours, sieved))
    }

    fn with_noisy_kernel<V: KernelVisitor>(plan: &QPlan, v: V) -> V::Output {
        let QPlan(q, n, sieved) = plan.clone();
        if n == 2 {
            v.visit([
                NoisyQModel::<2>::new(q.clone(), false),
                NoisyQModel::<2>::new(q, sieved),
            ])
        } else {
            v.visit([
                NoisyQModel::<3>::new(q.clone(), false),
                NoisyQModel::<3>::new(q, sieved),
            ])
        }
    }

    fn continuum(&self) -> Result<Continuum, RuleError> {
        Ok(Continuum::NoWedge {
            field: "a q-model wedge",
            profile: "a q-model wedge (parabolic limit; no wedge solution wired)",
        })
    }

    fn point_rays(&self, q: &RayQuery) -> Result<PointRays, PointRayError> {
        let (_, v, m2) = self.drift(&q.bond_dx)?;
        let var = m2 - v * v;
        Ok(PointRays {
            rays: vec![PointRay {
                x_offset: v * q.depth,
                slope: v,
                fz: q.fz,
                fx: 0.0,
                width: (var.max(0.0) * q.depth).sqrt(),
                label: "mean drift: dx/dz = {slope}".to_string(),
            }],
            row: None,
        })
    }

    fn theory(
        &self,
        bond_dx: &[f64; 3],
    ) -> Result<Option<(&'static str, serde_json::Value)>, RuleError> {
        let (q, v, m2) = self.drift(bond_dx)?;
        let th = QModelTheory {
            q,
            drift_per_layer: v,
            variance_per_layer: m2 - v * v,
        };
        Ok(serde_json::to_value(th).ok().map(|v| (Self::KIND, v)))
    }

    fn mean_response(&self, sieved: bool) -> Result<MeanResponse, RuleError> {
        let m = QModel::new(&self.mean_fractions()?);
        let l = if sieved { m.mirrored() } else { m };
        let coefs = if self.neighbours == 2 {
            [LinearCoefs::of(&QModel2(m)), LinearCoefs::of(&QModel2(l))]
        } else {
            [LinearCoefs::of(&QModel3(m)), LinearCoefs::of(&QModel3(l))]
        };
        Ok(MeanResponse {
            coefs,
            bonds: self.neighbours,
            row: false,
            scalar: true,
        })
    }

    fn load_density(&self) -> Option<LoadDensity> {
        let n = self.neighbours;
        (self.q == QParam::UniformSimplex).then(|| {
            (
                format!("q-model mean field, q uniform on the simplex: P(v) = N^N v^(N-1) e^(-Nv)/(N-1)!, N = {n}"),
                Box::new(move |v| load_density(n, v)) as Box<dyn Fn(f64) -> f64>,
            )
        })
    }

    fn catalogue() -> RuleInfo {
        RuleInfo {
            kind: Self::KIND,
            summary: "scalar: each grain passes fractions q_j (Σ q_j = 1) of its load + weight to its N lower neighbours",
            params: vec![
                ParamInfo {
                    key: "neighbours",
                    meaning: "number N of lower neighbours",
                    range: "2 or 3".into(),
                },
                ParamInfo {
                    key: "q",
                    meaning: "fractions passed to the neighbours, leftmost first",
                    range: "a number in [0, 1] (N = 2: the share of the left neighbour; or a law for it), a list of N fractions in [0, 1] summing to 1, \"uniform_simplex\", \"singular\" (all to one neighbour chosen at random) or {\"dirichlet\": a}".into(),
                },
            ],
            continuum: "diffusion (parabolic): one peak drifting by Σ q_j dx_j per layer and widening as √depth; for q uniform on the simplex the single-grain load distribution tends to P(v) = N^N v^(N−1) e^(−Nv)/(N−1)!",
            notes: "vertical forces only (point loads need fx = 0)",
            example: r#"{"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}"#,
        }
    }
}
