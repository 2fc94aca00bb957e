//! From a scenario to a monomorphised engine: the rule registry builds the rule's kernels and
//! hands them to [`Run`], so the engine never names a particular rule.

use super::error::PropagationError;
use super::observer::with_field;
use super::outcome::Outcome;
use super::step::Engine;
use crate::arch::Isa;
use crate::coarse_graining::FieldAccumulator;
use crate::lattice::Domain;
use crate::rules::{Kernel, KernelVisitor};
use crate::scenario::{Construction, LatticeSpec, ScenarioError, Valid};

/// Runs a deterministic scenario with the kernels the registry builds.
struct Run<'a> {
    domain: &'a Domain,
    sc: &'a Valid,
    isa: Isa,
}

impl KernelVisitor for Run<'_> {
    type Output = Result<Outcome, PropagationError>;
    fn visit<K: Kernel>(self, kernels: [K; 2]) -> Self::Output {
        run(self.domain, self.sc, kernels, self.isa)
    }
}

/// Run a valid deterministic scenario on `domain` with the kernel of its rule (the bulk loop at
/// level `isa`), with the stress-field observer.
pub(super) fn propagate_nominal(
    domain: &Domain,
    sc: &Valid,
    isa: Isa,
) -> Result<Outcome, PropagationError> {
    let sieved = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Sieved,
            ..
        }
    );
    sc.rule
        .with_kernel(sieved, Run { domain, sc, isa })
        .map_err(|e| PropagationError::from(ScenarioError::from(e)))?
}

/// One deterministic run with `kernels` at level `isa`, observed by the stress-field accumulator.
fn run<K: Kernel>(
    domain: &Domain,
    sc: &Valid,
    kernels: [K; 2],
    isa: Isa,
) -> Result<Outcome, PropagationError> {
    let engine = Engine::new(domain, sc, kernels)?
        .observed_by(FieldAccumulator::for_scenario(sc, domain)?)
        .on(isa);
    with_field(engine.run(None)?)
}
