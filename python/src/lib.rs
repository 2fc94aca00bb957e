//! `forcelattice._forcelattice`: the native part of the `forcelattice` Python package.
//!
//! Every function calls the library's `app` layer, the same pipeline as the command line:
//! `run` is `forcelattice run` without writing (the result is computed in memory; `Result.write`
//! writes it through the library's writer), `merge` is `forcelattice merge` of partial results
//! held in memory (or read from shard directories), `theory`, `validate` and `rules` are the
//! commands of the same names. The Python wrapper (`forcelattice/__init__.py`) turns the dicts
//! built here into attribute-access records and documents the API (`__init__.pyi`).
#![deny(missing_docs)]

mod convert;
mod errors;
mod worker;

use forcelattice::app::{self, AppError, ComputeOptions, Computed, ScenarioSource};
use forcelattice::engine::Outcome;
use forcelattice::ensemble::{self, EnsembleOptions, Partial};
use forcelattice::scenario::{apply_override, ScenarioError, Valid};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Where a scenario given from Python comes from: a file, or the JSON text of a dict.
enum Given {
    File(PathBuf),
    Text(String),
}

/// How a scenario dict is named in messages.
const DICT_ORIGIN: &str = "(the scenario dict)";

impl Given {
    fn new(path: Option<PathBuf>, text: Option<String>) -> PyResult<Given> {
        match (path, text) {
            (Some(p), None) => Ok(Given::File(p)),
            (None, Some(t)) => Ok(Given::Text(t)),
            _ => Err(PyTypeError::new_err(
                "give the scenario as a path or as a dict",
            )),
        }
    }

    /// The scenario value of a dict with the overrides applied (`None` for a file).
    fn value(&self, overrides: &[String]) -> Result<Option<Value>, AppError> {
        let Given::Text(text) = self else {
            return Ok(None);
        };
        let mut v: Value = serde_json::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: DICT_ORIGIN.into(),
            message: e.to_string(),
        })?;
        for o in overrides {
            apply_override(&mut v, o)?;
        }
        Ok(Some(v))
    }

    /// Call `f` with the scenario source (the file with its overrides, or the dict's value).
    fn with_source<R>(
        &self,
        overrides: &[String],
        f: impl FnOnce(ScenarioSource<'_>) -> Result<R, AppError>,
    ) -> Result<R, AppError> {
        let value = self.value(overrides)?;
        let doc = match (self, &value) {
            (Given::File(p), _) => forcelattice::scenario::three_d::read_document(p, overrides)?,
            (_, Some(v)) => v.clone(),
            (Given::Text(_), None) => return Err(AppError::NoScenario),
        };
        if forcelattice::scenario::three_d::is_three_d(&doc) {
            let kind = doc["lattice"]["kind"]
                .as_str()
                .unwrap_or_default()
                .to_string();
            return Err(ScenarioError::Invalid {
                key: "lattice.kind".into(),
                value: format!("\"{kind}\""),
                allowed: "3D lattices (slab3d, cone) run from the command line in this version (`forcelattice run FILE`, result.json and base.npy for NumPy); the Python module runs the 2D lattices (slab, wedge)".into(),
            }
            .into());
        }
        match (self, value) {
            (Given::File(p), _) => f(ScenarioSource::file(p, overrides)),
            (_, Some(value)) => f(ScenarioSource::Recorded {
                value: &value,
                origin: DICT_ORIGIN,
            }),
            (Given::Text(_), None) => Err(AppError::NoScenario),
        }
    }

    /// The validated scenario.
    fn load(&self, overrides: &[String]) -> Result<Valid, AppError> {
        self.with_source(overrides, |s| Ok(app::load_scenario(s)?))
    }
}

/// A computed run held for Python: the document (for `to_json`) and what `write` needs.
#[pyclass(frozen, module = "forcelattice._forcelattice")]
struct NativeResult {
    scenario: Valid,
    /// The outcome without its profiles' arrays (they were moved into NumPy; `write` puts the
    /// document's copies back).
    outcome: Outcome,
    doc: forcelattice::report::ResultDoc,
    field: Option<forcelattice::pictures::ResponseField>,
    partial: Option<Partial>,
    /// `PARTIAL: ...` of a merge that misses realisations.
    note: String,
    /// The `set` overrides as `PATH=VALUE` (the pictures' titles name them, as the CLI's do).
    overrides: Vec<String>,
}

impl NativeResult {
    /// The run as the library's writer takes it (the profiles' arrays from the document's
    /// copies: the outcome's were moved into NumPy).
    fn computed(&self) -> Computed {
        Computed {
            doc: self.doc.clone(),
            outcome: Outcome {
                base: self.doc.base.clone(),
                profiles: self.doc.profiles.clone(),
                ..self.outcome.clone()
            },
            field: self.field.clone(),
            partial: self.partial.clone(),
            overrides: self.overrides.clone(),
        }
    }
}

#[pymethods]
impl NativeResult {
    /// The bytes of result.json, as the command line writes them (`forcelattice::report::result_json`).
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        // as `forcelattice run` writes it (with pictures: a response's heat-map table listed)
        let (doc, _) = app::written_doc(&self.scenario, &self.computed(), true);
        let bytes = forcelattice::report::result_json(&doc)
            .map_err(|e| errors::to_py(py, &AppError::Json(e)))?;
        String::from_utf8(bytes).map_err(|e| errors::raise(py, "RunError", e.to_string()))
    }

    /// Write the run into `dir` as `forcelattice run --out DIR` does (the library's writer:
    /// result.json, the CSV tables, partial.json of an ensemble, the pictures with `plots`);
    /// the paths written.
    #[pyo3(signature = (dir, overwrite = false, plots = true))]
    fn write(
        &self,
        py: Python<'_>,
        dir: PathBuf,
        overwrite: bool,
        plots: bool,
    ) -> PyResult<Vec<PathBuf>> {
        let c = self.computed();
        let sc = self.scenario.clone();
        let out = py.detach(move || app::write(&sc, &dir, c, overwrite, plots));
        out.map(|o| o.files).map_err(|e| errors::to_py(py, &e))
    }

    /// The command line's summary of the run.
    fn summary(&self) -> String {
        format!("{}{}", self.note, self.doc.summary())
    }

    /// Is this an ensemble's result (it can be merged)?
    fn is_ensemble(&self) -> bool {
        self.partial.is_some()
    }
}

/// What an ensemble's pictures draw from the exact ensemble-mean recursion of a noisy
/// point-load response (one deterministic run), which result.json does not hold.
#[derive(Default)]
struct Mean {
    /// The exact mean's base and profiles (the dashed curves of profiles.svg).
    exact: Option<Outcome>,
    /// The exact mean's heat map (response.svg).
    field: Option<forcelattice::pictures::ResponseField>,
}

impl Mean {
    /// The exact mean of a noisy point-load response (nothing for other scenarios, or when the
    /// recursion fails: result.json's `mean_response` then says why).
    fn of(sc: &Valid) -> Mean {
        if !(sc.rule.is_noisy() && sc.load.is_point_response()) {
            return Mean::default();
        }
        Mean {
            exact: forcelattice::mean_response::exact_mean(sc).ok(),
            field: forcelattice::pictures::mean_field(sc),
        }
    }
}

/// A computed run as (the native handle, the result tree: result.json as dicts and NumPy
/// arrays, the profiles' arrays moved out of the outcome, plus `response` for a point response).
fn result_tree<'py>(
    py: Python<'py>,
    scenario: Valid,
    c: Computed,
    note: String,
    mean: Mean,
) -> PyResult<(Bound<'py, NativeResult>, Bound<'py, PyDict>)> {
    let Computed {
        doc,
        mut outcome,
        field,
        partial,
        overrides,
    } = c;
    let json = serde_json::to_value(&doc).map_err(|e| errors::to_py(py, &e.into()))?;
    let Value::Object(map) = json else {
        return Err(errors::raise(
            py,
            "RunError",
            "result.json is not an object".into(),
        ));
    };
    // result.json's keys (sorted: serde_json's map); the profiles' arrays moved from the outcome
    let tree = PyDict::new(py);
    for (k, v) in map {
        match k.as_str() {
            "base" => tree.set_item(k, convert::profile(py, v, &mut outcome.base)?)?,
            "profiles" => {
                let list = PyList::empty(py);
                let entries = match v {
                    Value::Array(a) => a,
                    _ => Vec::new(),
                };
                for (entry, p) in entries.into_iter().zip(outcome.profiles.iter_mut()) {
                    list.append(convert::profile(py, entry, p)?)?;
                }
                tree.set_item(k, list)?;
            }
            "scenario" | "resolved" => tree.set_item(k, convert::plain(py, &v)?)?,
            _ => tree.set_item(k, convert::value(py, &v)?)?,
        }
    }
    if let Some(mut exact) = mean.exact {
        let d = PyDict::new(py);
        let base = serde_json::to_value(&exact.base).unwrap_or(Value::Null);
        d.set_item("base", convert::profile(py, base, &mut exact.base)?)?;
        let list = PyList::empty(py);
        for p in exact.profiles.iter_mut() {
            let v = serde_json::to_value(&*p).unwrap_or(Value::Null);
            list.append(convert::profile(py, v, p)?)?;
        }
        d.set_item("profiles", list)?;
        tree.set_item("exact_mean", d)?;
    }
    if let Some(f) = field.as_ref().or(mean.field.as_ref()) {
        let d = PyDict::new(py);
        d.set_item("x", numpy::PyArray1::from_slice(py, &f.x))?;
        d.set_item("z", numpy::PyArray1::from_slice(py, &f.z))?;
        d.set_item("sigma_zz", convert::matrix(py, f.sigma_zz.clone()))?;
        d.set_item("source", f.source)?;
        tree.set_item("response", d)?;
    }
    let native = NativeResult {
        scenario,
        outcome,
        doc,
        field,
        partial,
        note,
        overrides,
    };
    Ok((Bound::new(py, native)?, tree))
}

/// `forcelattice run` in memory. `path` or `text` (a scenario dict's JSON) names the scenario,
/// `overrides` are `--set PATH=VALUE` strings.
#[pyfunction]
#[pyo3(signature = (path, text, overrides, threads, shard, force, progress))]
#[allow(clippy::too_many_arguments)]
fn run<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    text: Option<String>,
    overrides: Vec<String>,
    threads: usize,
    shard: Option<(u64, u64)>,
    force: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, NativeResult>, Bound<'py, PyDict>)> {
    let given = Given::new(path, text)?;
    let sc = py
        .detach(|| -> Result<Valid, AppError> {
            let sc = given.load(&overrides)?;
            app::preflight(&sc)?.admit(force)?;
            if let Some((k, n)) = shard {
                app::check_shard_request(&sc, k, n)?;
            }
            Ok(sc)
        })
        .map_err(|e| errors::to_py(py, &e))?;
    let work_sc = sc.clone();
    let work_overrides = overrides.clone();
    let computed = worker::run(py, threads, progress.as_ref(), move |progress| {
        let opts = ComputeOptions {
            ensemble: EnsembleOptions {
                threads,
                shard,
                checkpoint: None,
            },
            // the pictures' data too (a point response's heat map), so `write` draws what
            // `forcelattice run` draws; result.json is the same either way
            pictures: true,
            repeats: 1,
        };
        let mut c = app::compute(&work_sc, &opts, None, progress)?;
        c.overrides = work_overrides;
        let mean = Mean::of(&work_sc);
        Ok((c, mean))
    })?
    .map_err(|e| errors::to_py(py, &e))?;
    let (computed, mean) = computed;
    result_tree(py, sc, computed, String::new(), mean)
}

/// `forcelattice merge` of shards: each item a result of `run(..., shard=...)` or a shard's
/// output directory (holding partial.json).
#[pyfunction]
#[pyo3(signature = (shards, allow_partial))]
fn merge<'py>(
    py: Python<'py>,
    shards: Vec<Bound<'py, PyAny>>,
    allow_partial: bool,
) -> PyResult<(Bound<'py, NativeResult>, Bound<'py, PyDict>)> {
    let mut parts = Vec::new();
    let mut seconds = 0.0;
    for s in &shards {
        if let Ok(r) = s.cast::<NativeResult>() {
            let r = r.get();
            let Some(p) = &r.partial else {
                return Err(errors::raise(
                    py,
                    "ScenarioError",
                    "cannot merge: a result of a deterministic rule is no shard (merge the results of run(..., shard=(k, n)) of a noisy rule)".into(),
                ));
            };
            seconds += r.doc.timing.seconds;
            parts.push(p.clone());
            continue;
        }
        let dir: PathBuf = s.extract().map_err(|_| {
            PyTypeError::new_err("merge takes results of run(..., shard=...) or shard directories")
        })?;
        let file = dir.join(ensemble::PARTIAL);
        let part = py
            .detach(|| -> Result<Partial, AppError> {
                let part = ensemble::read_partial(&file)?;
                app::check_shard(&part, &file.display().to_string())?;
                Ok(part)
            })
            .map_err(|e| errors::to_py(py, &e))?;
        seconds += shard_seconds(&dir);
        parts.push(part);
    }
    let (merged, mean) = py
        .detach(|| -> Result<_, AppError> {
            let merged = app::merge_partials(&parts, allow_partial, seconds)?;
            let mean = Mean::of(&merged.scenario);
            Ok((merged, mean))
        })
        .map_err(|e| errors::to_py(py, &e))?;
    result_tree(py, merged.scenario, merged.computed, merged.note, mean)
}

/// The propagation seconds a shard directory's result.json records (0 when unreadable).
fn shard_seconds(dir: &Path) -> f64 {
    std::fs::read(dir.join(forcelattice::io::RESULT))
        .ok()
        .and_then(|t| serde_json::from_slice::<Value>(&t).ok())
        .and_then(|v| v["timing"]["seconds"].as_f64())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(0.0)
}

/// `forcelattice theory --json`: the continuum predictions, as dicts of arrays.
#[pyfunction]
#[pyo3(signature = (path, text, overrides))]
fn theory<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    text: Option<String>,
    overrides: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let given = Given::new(path, text)?;
    let t = py
        .detach(|| given.with_source(&overrides, app::theory))
        .map_err(|e| errors::to_py(py, &e))?;
    let v = serde_json::to_value(&t).map_err(|e| errors::to_py(py, &e.into()))?;
    convert::value(py, &v)
}

/// `forcelattice validate`: the scenario checked as `run` checks it, with its cost estimate.
#[pyfunction]
#[pyo3(signature = (path, text, overrides))]
fn validate<'py>(
    py: Python<'py>,
    path: Option<PathBuf>,
    text: Option<String>,
    overrides: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = Given::new(path, text)?;
    let out = py
        .detach(|| given.with_source(&overrides, app::validate))
        .map_err(|e| errors::to_py(py, &e))?;
    let d = PyDict::new(py);
    d.set_item("message", &out.message)?;
    let estimate = serde_json::to_value(out.estimate).map_err(|e| errors::to_py(py, &e.into()))?;
    d.set_item("estimate", convert::value(py, &estimate)?)?;
    d.set_item("refusal", out.refusal.as_ref().map(|r| r.to_string()))?;
    d.set_item(
        "scenario",
        convert::plain(py, &out.scenario.as_scenario().to_value())?,
    )?;
    Ok(d)
}

/// `forcelattice rules`: (the catalogue's text, one dict per rule).
#[pyfunction]
fn rules(py: Python<'_>) -> PyResult<(String, Bound<'_, PyList>)> {
    let list = PyList::empty(py);
    for r in forcelattice::catalog::rules() {
        let d = PyDict::new(py);
        d.set_item("kind", r.kind)?;
        d.set_item("summary", r.summary)?;
        let params = PyList::empty(py);
        for p in &r.params {
            let pd = PyDict::new(py);
            pd.set_item("key", p.key)?;
            pd.set_item("meaning", p.meaning)?;
            pd.set_item("range", &p.range)?;
            params.append(pd)?;
        }
        d.set_item("params", params)?;
        d.set_item("continuum", r.continuum)?;
        d.set_item("notes", r.notes)?;
        let example: Value = serde_json::from_str(r.example).unwrap_or(Value::Null);
        d.set_item("example", convert::plain(py, &example)?)?;
        list.append(d)?;
    }
    Ok((app::rules(), list))
}

/// The native module.
#[pymodule]
fn _forcelattice(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeResult>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(theory, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(rules, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
