//! The library's errors as Python exceptions (classes defined in `forcelattice/_errors.py`):
//! `ScenarioError` (a `ValueError`: a bad scenario, override, shard or merge; the message names
//! the key, as the command line's does), `FileError` (an `OSError`: a file that cannot be read or
//! written, an output directory that is taken) and `RunError` (a `RuntimeError`: a propagation
//! that failed, such as a tensile contact under `tension = "forbid"`). An interrupted run raises
//! `KeyboardInterrupt`.

use forcelattice::app::AppError;
use forcelattice::engine::PropagationError;
use forcelattice::ensemble::EnsembleError;
use forcelattice::scenario::ScenarioError;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyType;

/// Which Python exception class an error maps to.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Scenario,
    File,
    Run,
    Interrupted,
}

fn scenario_kind(e: &ScenarioError) -> Kind {
    match e {
        ScenarioError::Io { .. } | ScenarioError::Read { .. } => Kind::File,
        _ => Kind::Scenario,
    }
}

fn propagation_kind(e: &PropagationError) -> Kind {
    match e {
        PropagationError::Scenario(s) => scenario_kind(s),
        PropagationError::Field(_) => Kind::Scenario,
        PropagationError::Interrupted { .. } => Kind::Interrupted,
        _ => Kind::Run,
    }
}

fn ensemble_kind(e: &EnsembleError) -> Kind {
    match e {
        EnsembleError::Scenario(s) => scenario_kind(s),
        EnsembleError::Realisation { source, .. } => propagation_kind(source),
        EnsembleError::Merge(_) | EnsembleError::Inconsistent(_) => Kind::Scenario,
        EnsembleError::Read { .. } | EnsembleError::Write(_) => Kind::File,
        EnsembleError::Interrupted { .. } => Kind::Interrupted,
        _ => Kind::Run,
    }
}

fn kind(e: &AppError) -> Kind {
    match e {
        AppError::Scenario(s) => scenario_kind(s),
        AppError::Propagation(p) => propagation_kind(p),
        AppError::Ensemble(x) => ensemble_kind(x),
        AppError::Write(_)
        | AppError::CreateDir { .. }
        | AppError::WriteResults { .. }
        | AppError::Plot { .. }
        | AppError::NoCheckpoint(_) => Kind::File,
        AppError::SumsSaved { source, .. } => kind(source),
        AppError::Json(_) => Kind::Run,
        _ => Kind::Scenario,
    }
}

/// An error and its causes, `: `-joined, each said once (the command line's `error: ...` text).
pub fn error_text(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let t = c.to_string();
        if !t.is_empty() && !text.contains(&t) {
            text = format!("{text}: {t}");
        }
        cause = c.source();
    }
    text
}

/// The exception class `name` of `forcelattice._errors`.
fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyType>> {
    let c = py.import("forcelattice._errors")?.getattr(name)?;
    Ok(c.cast_into::<PyType>()?)
}

/// An exception of class `name` (`ScenarioError`, `FileError`, `RunError`) with `message`.
pub fn raise(py: Python<'_>, name: &str, message: String) -> PyErr {
    match class(py, name) {
        Ok(c) => PyErr::from_type(c, (message,)),
        Err(e) => e,
    }
}

/// The Python exception for a library error.
pub fn to_py(py: Python<'_>, e: &AppError) -> PyErr {
    let message = error_text(e);
    match kind(e) {
        Kind::Scenario => raise(py, "ScenarioError", message),
        Kind::File => raise(py, "FileError", message),
        Kind::Run => raise(py, "RunError", message),
        Kind::Interrupted => PyKeyboardInterrupt::new_err(message),
    }
}
