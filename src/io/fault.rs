//! The fault-injection hook of the test suite: `FORCELATTICE_FAULT_AFTER=N` in the environment
//! makes the process abort (`std::process::abort`, as a kill would stop it) when it is about to
//! perform its N-th file operation (N counts from 1).
//!
//! Every file operation of [`crate::io`] (creating a directory or file, writing, syncing,
//! renaming, removing) first calls [`op`]. The hook is compiled in always, so the one test
//! command `cargo test --release` exercises the binary users run; without the variable it costs
//! one atomic increment per file operation. `tests/faults.rs` sweeps N over every operation of a
//! run, an `--overwrite` run, a merge and a resume and checks that every crash leaves a complete
//! old or new set of results. It is a test hook, not a feature: do not set it in production.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// The environment variable that arms the hook.
pub const FAULT_AFTER: &str = "FORCELATTICE_FAULT_AFTER";
/// The environment variable (any value) that makes a commit take the two-rename fallback
/// instead of the atomic exchange, so the tests cover the fallback's window and its recovery.
pub const NO_EXCHANGE: &str = "FORCELATTICE_FAULT_NO_EXCHANGE";

/// Is the atomic directory exchange switched off for a test?
pub fn no_exchange() -> bool {
    static OFF: OnceLock<bool> = OnceLock::new();
    *OFF.get_or_init(|| std::env::var_os(NO_EXCHANGE).is_some())
}

static COUNT: AtomicU64 = AtomicU64::new(0);

fn limit() -> Option<u64> {
    static LIMIT: OnceLock<Option<u64>> = OnceLock::new();
    *LIMIT.get_or_init(|| {
        std::env::var(FAULT_AFTER)
            .ok()
            .and_then(|v| v.trim().parse().ok())
    })
}

/// Count one file operation; abort the process when it is the N-th and the hook is armed.
pub fn op() {
    let n = COUNT.fetch_add(1, Ordering::SeqCst) + 1;
    if limit() == Some(n) {
        std::process::abort();
    }
}
