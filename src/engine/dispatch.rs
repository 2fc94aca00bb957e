//! Which kernel a deterministic scenario runs, and the lattice shape of its rule: the one place
//! of the engine that names particular rules (a rule registry is to replace both matches).

use super::error::PropagationError;
use super::observer::with_field;
use super::outcome::Outcome;
use super::step::Engine;
use crate::arch::Isa;
use crate::coarse_graining::FieldAccumulator;
use crate::lattice::Domain;
use crate::rules::{
    Kernel, LatticeShape, QModel, QModel2, QModel3, ThreeNeighbour, Trollope, TrollopeRectified,
    TwoNeighbour,
};
use crate::scenario::{Construction, LatticeSpec, NominalRule, Scenario};

impl Domain {
    /// Lay out the domain a (validated) scenario asks for: its lattice, with the lattice shape of
    /// its rule (the geometry is [`Domain::with_shape`], in `lattice/domain.rs`).
    pub fn new(sc: &Scenario) -> Domain {
        Domain::with_shape(&sc.lattice, shape_of(&sc.rule.nominal_rule()))
    }
}

fn shape_of(rule: &NominalRule) -> LatticeShape {
    match rule {
        NominalRule::Symmetric { theta } => TwoNeighbour::new(*theta, *theta).shape(),
        NominalRule::Asymmetric { theta_l, theta_r } => {
            TwoNeighbour::new(*theta_l, *theta_r).shape()
        }
        NominalRule::ThreeNeighbour { theta, alpha } => ThreeNeighbour::new(*theta, *alpha).shape(),
        NominalRule::Trollope { theta, k } => Trollope::new(*theta, *k).shape(),
        NominalRule::TrollopeRectified { theta, k } => TrollopeRectified::new(*theta, *k).shape(),
        NominalRule::QModel { q } => QModel::new(q).shape(),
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
    match sc.rule.nominal_rule() {
        NominalRule::Symmetric { theta } => {
            let k = TwoNeighbour::new(theta, theta);
            run(domain, sc, [k, k], isa)
        }
        NominalRule::Asymmetric { theta_l, theta_r } => {
            let k = TwoNeighbour::new(theta_l, theta_r);
            let left = if sieved { k.mirrored() } else { k };
            run(domain, sc, [k, left], isa)
        }
        NominalRule::ThreeNeighbour { theta, alpha } => {
            let k = ThreeNeighbour::new(theta, alpha);
            run(domain, sc, [k, k], isa)
        }
        NominalRule::Trollope { theta, k } => {
            let k = Trollope::new(theta, k);
            run(domain, sc, [k, k], isa)
        }
        NominalRule::TrollopeRectified { theta, k } => {
            let k = TrollopeRectified::new(theta, k);
            run(domain, sc, [k, k], isa)
        }
        NominalRule::QModel { q } => {
            let q = QModel::new(&q);
            let left = if sieved { q.mirrored() } else { q };
            if q.neighbours() == 2 {
                run(domain, sc, [QModel2(q), QModel2(left)], isa)
            } else {
                run(domain, sc, [QModel3(q), QModel3(left)], isa)
            }
        }
    }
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
