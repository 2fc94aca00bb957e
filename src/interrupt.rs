//! Stopping a long run from outside: a front end (the Python module, on Ctrl-C) hands a flag to
//! [`stoppable`]; the engine's layer loop and the ensemble's batch loop poll it on the thread that
//! runs them ([`requested`]) and stop with an `Interrupted` error. The command line sets no flag
//! (its Ctrl-C ends the process; an ensemble's checkpoint keeps the work). Imports nothing.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

thread_local! {
    /// The flag of the run on this thread, if a front end set one.
    static FLAG: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Puts the previous flag back when [`stoppable`]'s closure returns (or panics).
struct Restore(Option<Arc<AtomicBool>>);

impl Drop for Restore {
    fn drop(&mut self) {
        let prev = self.0.take();
        FLAG.with(|f| *f.borrow_mut() = prev);
    }
}

/// Run `f` on this thread with `flag` as its stop flag: once the flag is set, a propagation
/// stops at its next polled layer and an ensemble after its current batch of realisations.
pub fn stoppable<R>(flag: Arc<AtomicBool>, f: impl FnOnce() -> R) -> R {
    let prev = FLAG.with(|slot| slot.borrow_mut().replace(flag));
    let _restore = Restore(prev);
    f()
}

/// Has the front end asked the run on this thread to stop?
pub fn requested() -> bool {
    FLAG.with(|f| {
        f.borrow()
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flag_is_seen_inside_only_and_restored() {
        assert!(!requested());
        let flag = Arc::new(AtomicBool::new(false));
        stoppable(flag.clone(), || {
            assert!(!requested());
            flag.store(true, Ordering::Relaxed);
            assert!(requested());
            // another thread has no flag
            assert!(!std::thread::spawn(requested).join().unwrap());
        });
        assert!(!requested());
    }

    fn scenario(text: &str) -> crate::scenario::Valid {
        crate::scenario::Scenario::from_json_str(text)
            .unwrap()
            .validate()
            .unwrap()
    }

    #[test]
    fn a_set_flag_stops_a_propagation_which_runs_again_without_it() {
        let sc = scenario(
            r#"{"lattice": {"kind": "slab", "width": 31, "layers": 100},
                "rule": {"kind": "symmetric", "theta_deg": 30}}"#,
        );
        let flag = Arc::new(AtomicBool::new(true));
        let e = stoppable(flag, || crate::engine::propagate(&sc)).unwrap_err();
        assert!(
            matches!(e, crate::engine::PropagationError::Interrupted { layer: 0 }),
            "{e}"
        );
        assert!(crate::engine::propagate(&sc).is_ok());
    }

    /// Sets the flag when the ensemble reports its first batch.
    struct StopAfterFirstBatch(Arc<AtomicBool>);

    impl crate::ensemble::Progress for StopAfterFirstBatch {
        fn advance(&self, _done: u64) {
            self.0.store(true, Ordering::Relaxed);
        }
    }

    #[test]
    fn an_ensemble_stops_after_the_batch_in_which_the_flag_was_set() {
        let sc = scenario(
            r#"{"lattice": {"kind": "slab", "width": 21, "layers": 10},
                "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": {"uniform": [0, 2]}},
                "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
                "seed": 3, "samples": 100}"#,
        );
        let opts = crate::ensemble::EnsembleOptions {
            threads: 1,
            shard: None,
            checkpoint: None,
        };
        let flag = Arc::new(AtomicBool::new(false));
        let progress = StopAfterFirstBatch(flag.clone());
        let e = stoppable(flag, || {
            crate::ensemble::run_with_progress(&sc, &opts, None, &progress)
        })
        .unwrap_err();
        // one thread: batches of 8 realisations
        assert!(
            matches!(
                e,
                crate::ensemble::EnsembleError::Interrupted {
                    done: 8,
                    total: 100
                }
            ),
            "{e}"
        );
    }
}
