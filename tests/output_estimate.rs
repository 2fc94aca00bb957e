//! The output size `validate` and `run` print (`limits::estimate(..).output_bytes`) is the size
//! of what a default `run` writes, within a factor of two either way, for the shapes of output
//! that differ most: a small slab (CSV twins, inline lists), a wide slab (only `.npy` files), a
//! wide and a small ensemble (partial.json, error columns), a wedge (field, theory profile,
//! Coulomb picture), a fine field (field.npy and field.vti, no CSV) and a point response (its
//! heat map's table).

mod common;
use common::*;
use forcelattice::app::{self, ScenarioSource};
use forcelattice::limits::estimate;
use std::process::Command;

/// Bytes of every file under `dir`.
fn bytes_under(dir: &std::path::Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum()
}

#[test]
fn the_printed_output_size_is_what_a_run_writes_within_a_factor_of_two() {
    let root = tempdir("output-estimate");
    let sym = r#"{"kind": "symmetric", "theta_deg": 30}"#;
    let noisy = r#"{"kind": "symmetric", "theta_deg": {"uniform": [20, 40]}}"#;
    let slab = |w: usize, l: usize| {
        format!(r#"{{"kind": "slab", "width": {w}, "layers": {l}, "sides": "walls"}}"#)
    };
    let cases: Vec<(&str, String)> = vec![
        (
            "small slab",
            format!(r#"{{"lattice": {}, "rule": {sym}}}"#, slab(1000, 100)),
        ),
        (
            "wide slab, a profile",
            format!(
                r#"{{"lattice": {}, "rule": {sym}, "output": {{"profiles": [2]}}}}"#,
                slab(300_000, 4)
            ),
        ),
        (
            "wide ensemble",
            format!(
                r#"{{"lattice": {}, "rule": {noisy}, "samples": 4}}"#,
                slab(100_000, 4)
            ),
        ),
        (
            "small ensemble",
            format!(
                r#"{{"lattice": {}, "rule": {noisy}, "samples": 4}}"#,
                slab(2000, 40)
            ),
        ),
        (
            "wedge",
            format!(
                r#"{{"lattice": {{"kind": "wedge", "layers": 1000, "surface_slope": 1.5}}, "rule": {sym}}}"#
            ),
        ),
        (
            "fine field",
            format!(
                r#"{{"lattice": {}, "rule": {sym}, "output": {{"field": {{"bin_layers": 1, "bin_columns": 1}}}}}}"#,
                slab(1000, 1000)
            ),
        ),
        (
            "point response",
            format!(
                r#"{{"lattice": {}, "rule": {sym}, "load": {{"grain_weight": 0, "point_loads": [{{"x": 0, "layer": 0, "fz": 1}}]}}}}"#,
                slab(4000, 400)
            ),
        ),
    ];
    let mut report = Vec::new();
    for (k, (what, body)) in cases.iter().enumerate() {
        let file = root.join(format!("c{k}.json"));
        std::fs::write(&file, format!(r#"{{"name": "c{k}", {}"#, &body[1..])).unwrap();
        let sc = app::load_scenario(ScenarioSource::file(&file, &[])).unwrap();
        let predicted = estimate(&sc).output_bytes;
        let out = root.join(format!("out{k}"));
        let o = Command::new(bin())
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{what}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let written = bytes_under(&out) as f64;
        let ratio = predicted / written;
        report.push(format!(
            "{what}: estimate {predicted:.3e} B, written {written:.3e} B, ratio {ratio:.2}"
        ));
        assert!(
            (0.5..=2.0).contains(&ratio),
            "{what}: estimated {predicted:.3e} B, the run wrote {written:.3e} B"
        );
    }
    eprintln!("{}", report.join("\n"));
}
