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
}
