//! `forcelattice sweep --quantity PATH`: any number of result.json recorded per grid point, each
//! point's results kept in its own directory, bad paths refused before any point runs, and the
//! plots of a two-axis grid drawn as one series per value of the second axis.

mod common;
use common::*;
use forcelattice::app::sweep::quantity::{numeric_leaves, CATALOGUE, RATES};
use forcelattice::app::{compute, load_scenario, ComputeOptions, ScenarioSource};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sweep_cmd(dir: &Path, args: &[&str]) -> Output {
    Command::new(bin())
        .args([
            "sweep",
            "scenarios/poured_wedge.json",
            "--set",
            "output.profiles=[]",
        ])
        .args(args)
        .arg("--out")
        .arg(dir)
        .output()
        .expect("runs")
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn lookup<'a>(v: &'a Value, path: &str) -> &'a Value {
    path.split('.').fold(v, |v, k| &v[k])
}

#[test]
fn quantities_are_the_points_own_result_values_and_each_point_is_kept() {
    let root = tempdir("sweepq-any");
    let dir = root.join("sw");
    let paths = [
        "comparison.base.sigma_zz.l1_rel",
        "base_summary.dip_mean",
        "timing.grain_updates",
        "coulomb.max_mobilised_deg",
        "scenario.lattice.layers",
    ];
    let out = sweep_cmd(
        &dir,
        &[
            "--param",
            "lattice.layers=20,40",
            "--quantity",
            &paths[..2].join(","),
            "--quantity",
            paths[2],
            "--quantity",
            paths[3],
            "--quantity",
            paths[4],
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc = read_json(&dir.join("sweep.json"));
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(
        header.iter().all(|h| !h.contains('.') && !h.contains(' ')),
        "{header:?}"
    );
    let units = &doc["units"]["tables"]["sweep.csv"];
    for h in &header {
        let kind = units[*h]
            .as_str()
            .unwrap_or_else(|| panic!("no unit for {h}"));
        assert!(doc["units"][kind].is_string(), "kind {kind} of {h}");
    }
    assert_eq!(units["coulomb_max_mobilised_deg"], "angle");
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (r, line) in rows.iter().zip(lines) {
        let point = dir.join(r["dir"].as_str().unwrap());
        assert!(point.is_dir(), "{}", point.display());
        assert!(point.join("base.csv").exists());
        let result = read_json(&point.join("result.json"));
        let fields: Vec<&str> = line.split(',').collect();
        for p in paths {
            let own = lookup(&result, p);
            assert!(own.is_number(), "{p} in {}", point.display());
            assert_eq!(&r["quantities"][p], own, "{p}");
            let col = header
                .iter()
                .position(|h| *h == p.replace('.', "_"))
                .unwrap_or_else(|| panic!("no column for {p}: {header:?}"));
            let v: f64 = fields[col].parse().unwrap();
            assert_eq!(v, own.as_f64().unwrap(), "{p} in sweep.csv");
        }
        assert_eq!(
            result["scenario"]["lattice"]["layers"].to_string(),
            r["params"][0][1].as_str().unwrap()
        );
        let d = header.iter().position(|h| *h == "dir").unwrap();
        assert_eq!(fields[d], r["dir"].as_str().unwrap());
    }
    assert!(dir.join("lattice.layers=20/result.json").exists());
    for p in paths {
        let svg = dir.join(format!("sweep_{}.svg", p.replace('.', "_")));
        assert!(svg.exists(), "{}", svg.display());
    }
    // the dip is a number between 0 and 1 for a pile with a dip under its apex
    let dip = rows[1]["quantities"]["base_summary.dip_mean"]
        .as_f64()
        .unwrap();
    assert!(dip > 0.0 && dip < 1.0, "{dip}");
    // a second sweep replaces the point directories only with --overwrite
    let again = sweep_cmd(&dir, &["--param", "lattice.layers=20"]);
    assert!(!again.status.success());
    let again = sweep_cmd(&dir, &["--param", "lattice.layers=20", "--overwrite"]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    assert!(!dir.join("lattice.layers=40").exists());
}

#[test]
fn bad_paths_are_refused_before_any_point_runs() {
    let cases: [(&str, &[&str]); 5] = [
        (
            "comparison.base.l1",
            &["comparison.base.sigma_zz.l1_rel", "holds no number"],
        ),
        ("timing.secs", &["timing.seconds"]),
        ("base.sigma_zz", &["is a list", "base_summary"]),
        (
            "comparison.base",
            &["not a number", "comparison.base.sigma_zz.l1_rel"],
        ),
        ("scenario.name", &["is a text"]),
    ];
    for (k, (path, expect)) in cases.iter().enumerate() {
        let root = tempdir(&format!("sweepq-bad{k}"));
        let dir = root.join("sw");
        let out = sweep_cmd(
            &dir,
            &["--param", "lattice.layers=20,40", "--quantity", path],
        );
        assert!(!out.status.success(), "{path} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!("--quantity {path}:")),
            "{path}: {err}"
        );
        for e in *expect {
            assert!(err.contains(e), "{path}: expected {e:?} in {err}");
        }
        // nothing ran (a run logs its grain updates) and nothing was written
        assert!(!err.contains("grain updates"), "{err}");
        assert!(!dir.exists(), "{path}: the sweep wrote {}", dir.display());
    }
    // a part of result.json this scenario does not write stops the sweep at its first point
    let root = tempdir("sweepq-bad-walls");
    let dir = root.join("sw");
    let out = sweep_cmd(
        &dir,
        &[
            "--param",
            "lattice.layers=20,40",
            "--quantity",
            "walls.left.fx",
        ],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("first grid point (lattice.layers=20)"),
        "{err}"
    );
    assert!(!err.contains("lattice.layers=40:"), "{err}");
    assert!(!dir.exists());
}

#[test]
fn a_two_axis_grid_is_one_series_per_second_axis_value() {
    let root = tempdir("sweepq-grid");
    let dir = root.join("sw");
    let out = sweep_cmd(
        &dir,
        &[
            "--param",
            "rule.theta_left_deg=55,57.5,60",
            "--param",
            "lattice.layers=20,40",
            "--quantity",
            "base_summary.dip_mean",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc = read_json(&dir.join("sweep.json"));
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    let dirs: Vec<&str> = rows.iter().map(|r| r["dir"].as_str().unwrap()).collect();
    assert_eq!(dirs[1], "rule.theta_left_deg=55+lattice.layers=40");
    for d in &dirs {
        assert!(dir.join(d).join("result.json").exists(), "{d}");
    }
    // the quantity against the first axis: one series per value of the second, three points each
    let dip = std::fs::read_to_string(dir.join("sweep_base_summary_dip_mean.svg")).unwrap();
    assert_eq!(
        svgplot::svg_series_names(&dip),
        ["layers = 20", "layers = 40"]
    );
    for n in ["20", "40"] {
        assert_eq!(
            series(&dip, &format!("layers = {n}"))
                .matches("<circle")
                .count(),
            3
        );
    }
    // error against time runs along the cost axis (the layers: θ does not change the cost), one
    // series per θ, each point labelled by its layers, in order
    let error_plot = std::fs::read_to_string(dir.join("sweep.svg")).unwrap();
    assert_eq!(
        svgplot::svg_series_names(&error_plot),
        [
            "theta_left_deg = 55",
            "theta_left_deg = 57.5",
            "theta_left_deg = 60"
        ]
    );
    assert!(error_plot.contains("(points: lattice.layers)"));
    for t in ["55", "57.5", "60"] {
        let g = series(&error_plot, &format!("theta_left_deg = {t}"));
        assert_eq!(g.matches("<circle").count(), 2, "{g}");
        let at = |l: &str| g.find(&format!("\n{l}\n</text>"));
        assert!(at("20").is_some() && at("20") < at("40"), "labels in {g}");
    }
    assert!(dip.contains("pressure dip under the apex"), "human name");
    assert!(!dip.contains("continuum_l1") && !error_plot.contains("continuum_l1"));
}

/// The SVG group of the series named `name`.
fn series<'a>(svg: &'a str, name: &str) -> &'a str {
    let start = svg
        .find(&format!("data-name=\"{name}\">"))
        .unwrap_or_else(|| panic!("no series {name}"));
    let group = &svg[start..];
    &group[..group.find("</g>").unwrap()]
}

/// The paths of the `null` leaves of `v` (lists left out).
fn nulls(v: &Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                nulls(x, &p, out);
            }
        }
        Value::Null => out.push(prefix.to_string()),
        _ => {}
    }
}

/// The scenarios whose result documents the catalogue is checked against.
fn shipped() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("scenarios")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.push(PathBuf::from("tests/fixtures/poured_wedge_45_15.json"));
    v.sort();
    v
}

#[test]
fn the_catalogue_is_the_numbers_of_the_shipped_scenarios_results() {
    let mut seen: Vec<String> = Vec::new();
    for path in shipped() {
        let sc = load_scenario(ScenarioSource::File {
            path: &path,
            overrides: &[],
        })
        .unwrap();
        let opts = ComputeOptions {
            repeats: 1,
            ..Default::default()
        };
        let doc = compute(&sc, &opts, None, &()).unwrap().doc;
        let v = serde_json::to_value(&doc).unwrap();
        let mut leaves = Vec::new();
        numeric_leaves(&v, "", &mut leaves);
        // a number a run may leave null (row_balance.first_layer of a balanced run) counts as seen
        nulls(&v, "", &mut seen);
        for l in leaves {
            if ["scenario.", "resolved.", "units."]
                .iter()
                .any(|p| l.starts_with(p))
            {
                continue;
            }
            assert!(
                CATALOGUE.iter().any(|(p, _)| *p == l) || RATES.contains(&l.as_str()),
                "{}: result.json holds the number {l}, missing from \
                 src/app/sweep/quantity.rs CATALOGUE (sweep would refuse it)",
                path.display()
            );
            seen.push(l);
        }
    }
    for (p, _) in CATALOGUE {
        assert!(
            seen.iter().any(|s| s == p),
            "CATALOGUE lists {p}, which no shipped scenario's result.json holds"
        );
    }
}
