//! The noisy kernels of a scenario ([`NoisyPlan`], built by the rule registry once per run) and
//! one realisation propagated with them.

use crate::engine::{propagate_pooled, EnginePool, Outcome, PropagationError};
use crate::lattice::Domain;
use crate::rng::block_stream;
use crate::rules::{Kernel, KernelVisitor, NoisyPlan};
use crate::scenario::{Construction, LatticeSpec, Scenario, ScenarioError, Valid};

/// The noisy kernels of a scenario, prepared once per run.
pub(super) fn noisy_plan(sc: &Scenario) -> Result<NoisyPlan, ScenarioError> {
    let sieved = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Sieved,
            ..
        }
    );
    Ok(sc.rule.noisy_plan(sieved)?)
}

/// Runs one realisation with the kernels a [`NoisyPlan`] builds.
struct Realise<'a> {
    domain: &'a Domain,
    sc: &'a Valid,
    rng: &'a mut crate::rng::BlockRng,
    pool: &'a mut EnginePool,
}

impl KernelVisitor for Realise<'_> {
    type Output = Result<Outcome, PropagationError>;
    fn visit<K: Kernel>(self, k: [K; 2]) -> Self::Output {
        // the ensemble averages profiles: no realisation needs a stress field
        propagate_pooled(self.domain, self.sc, k, Some(self.rng), self.pool)
    }
}

/// Realisation `index` of `sc` (its generator seeded from `(sc.seed, index)`), in the buffers
/// and kernels `pool` kept from the worker's previous realisation (same bits as fresh ones).
pub(super) fn realisation(
    sc: &Valid,
    domain: &Domain,
    plan: &NoisyPlan,
    index: u64,
    pool: &mut EnginePool,
) -> Result<Outcome, PropagationError> {
    let mut rng = block_stream(sc.seed, index);
    plan.with_kernel(Realise {
        domain,
        sc,
        rng: &mut rng,
        pool,
    })
}

#[cfg(test)]
mod tests {
    //! Realisations through a worker's pool of buffers and kernels are the fresh ones, bit for
    //! bit, whatever ran in the pool before (other realisations, other widths).
    use super::*;
    use serde_json::json;

    fn scenario(rule: &serde_json::Value, width: usize, walls: bool, weight: f64) -> Valid {
        let load = if weight > 0.0 {
            json!({"grain_weight": weight})
        } else {
            json!({"grain_weight": 0, "point_loads": [{"x": 0, "layer": 3, "fz": 1}]})
        };
        Scenario::from_value(
            json!({
                "name": "pooled",
                "lattice": {"kind": "slab", "width": width, "layers": 40,
                            "sides": if walls { "walls" } else { "periodic" }},
                "rule": rule,
                "load": load,
                "output": {"profiles": [7, 20]},
                "samples": 8,
                "seed": 5
            }),
            "pooled",
        )
        .and_then(Scenario::validate)
        .expect("valid scenario")
    }

    #[test]
    fn pooled_realisations_are_fresh_ones() {
        let rules = [
            (
                json!({"kind": "q_model", "neighbours": 2, "q": {"uniform": [0, 1]}}),
                false,
            ),
            (
                json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": {"uniform": [0, 1.4]}}),
                false,
            ),
            (
                json!({"kind": "three_neighbour", "theta_deg": {"uniform": [30, 40]}, "alpha": 0.7}),
                false,
            ),
            (
                json!({"kind": "symmetric", "theta_deg": {"normal": {"mean": 30, "std": 3}}}),
                false,
            ),
            (
                json!({"kind": "asymmetric", "theta_left_deg": {"uniform": [35, 45]}, "theta_right_deg": {"uniform": [15, 25]}}),
                true,
            ),
            (
                json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 0.8]}}),
                true,
            ),
            (
                json!({"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}),
                false,
            ),
        ];
        for (rule, walls) in &rules {
            let mut pool = EnginePool::default();
            // one pool through realisations of several widths, weighted and weightless
            for (i, width, weight) in [
                (0, 120, 1.0),
                (1, 120, 1.0),
                (2, 61, 1.0),
                (3, 200, 0.7),
                (4, 120, 0.0),
                (5, 200, 1.0),
            ] {
                let sc = scenario(rule, width, *walls, weight);
                let d = Domain::new(&sc);
                let plan = noisy_plan(&sc).expect("plan");
                let pooled = realisation(&sc, &d, &plan, i, &mut pool);
                let fresh = realisation(&sc, &d, &plan, i, &mut EnginePool::default());
                assert!(fresh.is_ok(), "{rule}: {fresh:?}");
                assert_eq!(
                    format!("{pooled:?}"),
                    format!("{fresh:?}"),
                    "{rule}, realisation {i}, width {width}"
                );
            }
        }
    }
}
