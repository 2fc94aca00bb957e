//! From a scenario to a monomorphised engine: the rule registry builds the rule's kernels and
//! hands them to [`Run`], so the engine never names a particular rule.

use super::error::PropagationError;
use super::observer::with_field;
use super::outcome::Outcome;
use super::step::Engine;
use crate::arch::Isa;
use crate::coarse_graining::FieldAccumulator;
use crate::lattice::Domain;
use crate::rules::{Kernel, KernelVisitor, LatticeShape};
use crate::scenario::{Construction, LatticeSpec, Scenario, ScenarioError};

impl Domain {
    /// Lay out the domain a (validated) scenario asks for: its lattice, with the lattice shape of
    /// its nominal rule (the geometry is [`Domain::with_shape`], in `lattice/domain.rs`). A rule
    /// whose nominal values do not exist (a scenario that failed validation) gets a NaN shape;
    /// every entry point validates first.
    pub fn new(sc: &Scenario) -> Domain {
        let shape = sc.rule.shape().unwrap_or(LatticeShape {
            spacing: f64::NAN,
            drift: f64::NAN,
            bond_dx: [f64::NAN; 3],
        });
        Domain::with_shape(&sc.lattice, shape)
    }
}

/// Runs a deterministic scenario with the kernels the registry builds.
struct Run<'a> {
    domain: &'a Domain,
    sc: &'a Scenario,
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
    sc: &Scenario,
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
    sc: &Scenario,
    kernels: [K; 2],
    isa: Isa,
) -> Result<Outcome, PropagationError> {
    let engine = Engine::new(domain, sc, kernels)?
        .observed_by(FieldAccumulator::for_scenario(sc, domain)?)
        .on(isa);
    with_field(engine.run(None)?)
}
