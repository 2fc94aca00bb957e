//! The noisy kernels of a scenario ([`NoisyPlan`], built by the rule registry once per run) and
//! one realisation propagated with them.

use crate::engine::{propagate_without_field, Outcome, PropagationError};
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
}

impl KernelVisitor for Realise<'_> {
    type Output = Result<Outcome, PropagationError>;
    fn visit<K: Kernel>(self, k: [K; 2]) -> Self::Output {
        // the ensemble averages profiles: no realisation needs a stress field
        propagate_without_field(self.domain, self.sc, k, Some(self.rng))
    }
}

/// Realisation `index` of `sc` (its generator seeded from `(sc.seed, index)`).
pub(super) fn realisation(
    sc: &Valid,
    domain: &Domain,
    plan: &NoisyPlan,
    index: u64,
) -> Result<Outcome, PropagationError> {
    let mut rng = block_stream(sc.seed, index);
    plan.with_kernel(Realise {
        domain,
        sc,
        rng: &mut rng,
    })
}
