//! Running the lattice off the GIL, interruptibly.
//!
//! The work runs on a thread of its own (inside a local rayon pool of `threads` threads when
//! asked), with a stop flag ([`forcelattice::interrupt`]) that the engine polls every 32 layers and
//! an ensemble after every batch. The calling thread waits for it with the GIL released, waking
//! every 50 ms to take the GIL briefly: it checks for signals (`PyErr_CheckSignals`: Ctrl-C
//! raises `KeyboardInterrupt` there) and passes the ensemble's progress to the Python callback. On
//! an exception it sets the flag, waits for the worker to stop (within a batch of realisations
//! or 32 layers) and raises it.

use forcelattice::app::{AppError, Progress};
use forcelattice::ensemble::EnsembleError;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;

/// How often the waiting thread takes the GIL to check for signals and report progress.
const POLL: Duration = Duration::from_millis(50);

/// An ensemble's progress, written by the worker, read by the waiting thread.
#[derive(Default)]
pub struct Shared {
    done: AtomicU64,
    total: AtomicU64,
    started: AtomicBool,
}

impl Progress for Shared {
    fn start(&self, len: u64, done: u64) {
        self.total.store(len, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
        self.started.store(true, Ordering::Relaxed);
    }

    fn advance(&self, done: u64) {
        self.done.store(done, Ordering::Relaxed);
    }
}

/// Run `work` on a worker thread (in a pool of `threads` threads, `0`: rayon's default pool) while
/// this thread waits without the GIL, checking for Ctrl-C and calling `progress(done, total)`
/// (from this thread, with the GIL) whenever an ensemble has advanced.
pub fn run<T, F>(
    py: Python<'_>,
    threads: usize,
    progress: Option<&Bound<'_, PyAny>>,
    work: F,
) -> PyResult<Result<T, AppError>>
where
    T: Send + 'static,
    F: FnOnce(&Shared) -> Result<T, AppError> + Send + 'static,
{
    let flag = Arc::new(AtomicBool::new(false));
    let shared = Arc::new(Shared::default());
    let (tx, rx) = mpsc::channel();
    let (f2, s2) = (flag.clone(), shared.clone());
    let handle = std::thread::Builder::new()
        .name("forcelattice".into())
        .spawn(move || {
            let job = || forcelattice::interrupt::stoppable(f2, || work(&s2));
            let result = if threads > 0 {
                match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
                    Ok(pool) => pool.install(job),
                    Err(_) => Err(AppError::Ensemble(EnsembleError::Threads(threads))),
                }
            } else {
                job()
            };
            // the receiver is gone only if the waiting thread panicked
            let _ = tx.send(result);
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    let mut rx: Receiver<Result<T, AppError>> = rx;
    let mut reported = None;
    let outcome = loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(POLL);
            (rx, got)
        });
        rx = back;
        match got {
            Ok(result) => break Ok(result),
            Err(RecvTimeoutError::Disconnected) => {
                break Err(PyRuntimeError::new_err(
                    "the forcelattice worker thread stopped without a result (a panic: please report it)",
                ))
            }
            Err(RecvTimeoutError::Timeout) => {}
        }
        let mut stop = py.check_signals().err();
        if stop.is_none() {
            if let Some(cb) = progress {
                stop = report(cb, &shared, &mut reported).err();
            }
        }
        if let Some(e) = stop {
            flag.store(true, Ordering::Relaxed);
            // the worker stops within a batch of realisations or 32 layers
            let _ = py.detach(move || rx.recv());
            break Err(e);
        }
    };
    let _ = py.detach(move || handle.join());
    let result = outcome?;
    if result.is_ok() {
        if let Some(cb) = progress {
            if shared.started.load(Ordering::Relaxed) {
                let total = shared.total.load(Ordering::Relaxed);
                shared.done.store(total, Ordering::Relaxed);
                report(cb, &shared, &mut reported)?;
            }
        }
    }
    Ok(result)
}

/// Call `cb(done, total)` if the ensemble has started and moved since the last call.
fn report(cb: &Bound<'_, PyAny>, shared: &Shared, reported: &mut Option<u64>) -> PyResult<()> {
    if !shared.started.load(Ordering::Relaxed) {
        return Ok(());
    }
    let done = shared.done.load(Ordering::Relaxed);
    if *reported == Some(done) {
        return Ok(());
    }
    *reported = Some(done);
    cb.call1((done, shared.total.load(Ordering::Relaxed)))?;
    Ok(())
}
