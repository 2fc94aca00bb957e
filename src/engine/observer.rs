//! The layer observer interface: after stepping each layer, the engine hands the forces that
//! arrived on it to an observer (the stress-field accumulator of [`crate::coarse_graining`]),
//! before they are overwritten. The engine is generic over the observer, so this costs no
//! dispatch; the hot loop does not see it.

use super::step::Engine;
use crate::coarse_graining::{FieldAccumulator, LayerState};
use crate::lattice::{Domain, PlacedLoad, Row};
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

impl<K: Kernel, O: LayerObserver> Engine<'_, K, O> {
    /// Hand the incident forces of layer `n` to the observer, if it wants that layer.
    pub(super) fn observe_layer(&mut self, n: usize, rows: &[Row], loads: &[PlacedLoad]) {
        let Some(mut field) = self.observer.take() else {
            return;
        };
        if field.wants(n) {
            let last = self.cur.len() - 1;
            let window = |p: usize| {
                let len = rows[p].len();
                let (a, b) = if self.light_cone {
                    self.cur[p].dirty
                } else {
                    (0, len)
                };
                (a.min(len), b.min(len))
            };
            let st = LayerState {
                n,
                rows,
                fx: [&self.cur[0].fx, &self.cur[last].fx],
                fz: [&self.cur[0].fz, &self.cur[last].fz],
                windows: [window(0), window(last)],
                weight: self.weight,
                loads,
            };
            field.observe(self.d, &self.kernels, &st);
        }
        self.observer = Some(field);
    }
}
