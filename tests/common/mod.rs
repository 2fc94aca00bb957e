//! Shared helpers for the integration tests.
#![allow(dead_code)]

pub mod osl;
pub mod trollope;

use forcelattice::engine::{propagate, Outcome};
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};

/// Build a scenario from JSON parts.
pub fn scenario(lattice: Value, rule: Value, load: Value) -> Scenario {
    let v = json!({"name": "test", "lattice": lattice, "rule": rule, "load": load});
    Scenario::from_value(v, "test").expect("valid scenario json")
}

/// Build a valid scenario from JSON parts.
pub fn valid(lattice: Value, rule: Value, load: Value) -> Valid {
    scenario(lattice, rule, load)
        .validate()
        .expect("valid scenario")
}

/// Run a scenario built from JSON.
pub fn run(lattice: Value, rule: Value, load: Value) -> Outcome {
    let sc = scenario(lattice, rule, load)
        .validate()
        .expect("valid scenario");
    propagate(&sc).expect("propagates")
}

/// Every rule with typical parameters.
pub fn all_rules() -> Vec<Value> {
    vec![
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
        json!({"kind": "q_model", "neighbours": 2, "q": 0.3}),
        json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
    ]
}

/// Conservation residual of an outcome: |base + walls − total| / |total|.
pub fn conservation_error(o: &Outcome) -> (f64, f64) {
    let b = o.base.total();
    let (mut fx, mut fz) = (b[0], b[1]);
    if let Some(w) = &o.walls {
        fx += w.left.fx + w.right.fx;
        fz += w.left.fz + w.right.fz;
    }
    let scale = o.total_load.fx.hypot(o.total_load.fz).max(1e-300);
    (
        (fx - o.total_load.fx).abs() / scale,
        (fz - o.total_load.fz).abs() / scale,
    )
}

/// The forcelattice binary built by cargo for the integration tests.
pub fn bin() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_BIN_EXE_forcelattice"))
}

/// A fresh temporary directory for one test, removed when dropped.
///
/// It lives under cargo's `CARGO_TARGET_TMPDIR` (inside `target/`), so even a
/// test killed before its drop leaves nothing outside the build directory, and
/// the guard deletes it on every normal or panicking exit: some tests write a
/// gigabyte, and leaking that on every run once filled the CI machine's disk.
/// Dereferences to the directory's `Path`.
pub fn tempdir(tag: &str) -> TempDir {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "forcelattice-test-{tag}-{}-{}",
        std::process::id(),
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos()
    ));
    std::fs::create_dir_all(&path).unwrap();
    TempDir { path }
}

/// A test's temporary directory; deleted with everything in it on drop.
pub struct TempDir {
    path: std::path::PathBuf,
}

impl std::ops::Deref for TempDir {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.path
    }
}

impl AsRef<std::path::Path> for TempDir {
    fn as_ref(&self) -> &std::path::Path {
        &self.path
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.path.as_os_str()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        // Best effort: a directory a test already removed is not an error.
        let _ = std::fs::remove_dir_all(&self.path);
    }
}
