//! The layer observer interface: after stepping each layer, the engine hands the forces that
//! arrived on it to an observer (the stress-field accumulator of [`crate::coarse_graining`]),
//! before they are overwritten. The engine is generic over the observer, so this costs no
//! dispatch; the hot loop does not see it.

use super::error::PropagationError;
use super::outcome::Outcome;
use crate::coarse_graining::{FieldAccumulator, LayerState};
use crate::lattice::Domain;
use crate::rules::Kernel;

/// Something that watches a run layer by layer (the engine calls it once per layer).
pub(crate) trait LayerObserver {
    /// Whether layer `n` is to be observed (others are skipped without building a state).
    fn wants(&self, n: usize) -> bool;
    /// Observe layer `st.n` of domain `d`, whose grains run `kernels` (right part, left part).
    fn observe<K: Kernel>(&mut self, d: &Domain, kernels: &[K; 2], st: &LayerState);
}

/// The coarse-grained stress field, accumulated layer by layer.
impl LayerObserver for FieldAccumulator {
    fn wants(&self, n: usize) -> bool {
        FieldAccumulator::wants(self, n)
    }
    fn observe<K: Kernel>(&mut self, d: &Domain, kernels: &[K; 2], st: &LayerState) {
        FieldAccumulator::observe(self, d, kernels, st)
    }
}

/// The outcome of a run with its stress field, finished from the observer.
pub(super) fn with_field(
    (outcome, field): (Outcome, Option<FieldAccumulator>),
) -> Result<Outcome, PropagationError> {
    Ok(Outcome {
        field: field.map(FieldAccumulator::finish),
        ..outcome
    })
}
