//! 3D lattices (issue 18): the triangular symmetric rule's three exact rays, conservation, the
//! sieved cone's base against the three-ray theory (exactly on the lattice, and self-similar
//! in the continuum limit, without a dip), and the 3D q-model's load law.

mod common;

use forcelattice::scenario::three_d::{Scenario3d, Valid3d};
use forcelattice::three_d::{compute, geometry::Geometry, Run3d};
use serde_json::{json, Value};

fn valid(v: Value) -> Valid3d {
    Scenario3d::from_value(v, "test")
        .expect("parses")
        .validate()
        .expect("valid")
}

fn run(v: Value) -> Run3d {
    compute(&valid(v)).expect("runs")
}

fn cone(layers: usize) -> Value {
    json!({
        "name": "cone",
        "lattice": {"kind": "cone", "layers": layers, "surface_slope": 3f64.sqrt(), "stacking": "triangular"},
        "rule": {"kind": "symmetric", "theta_deg": 30},
        "load": {"grain_weight": 1}
    })
}

/// A unit vertical force on one grain of a weightless slab reaches the base on three grains,
/// each carrying a third (to 1e-15; less than 1e-14 in all elsewhere, rounding), at radius depth·tan θ, 120° apart in azimuth; the
/// walled slab's point response visits only its light cone.
#[test]
fn a_point_load_travels_down_three_exact_rays() {
    for sides in ["periodic", "walls"] {
        let layers = 31;
        let r = run(json!({
            "lattice": {"kind": "slab3d", "width": 81, "layers": layers, "sides": sides},
            "rule": {"kind": "symmetric", "theta_deg": 30},
            "load": {"grain_weight": 0, "point_loads": [{"layer": 0, "x": 0, "y": 0, "fz": 1}]}
        }));
        let b = &r.outcome.base;
        // off the rays only rounding remains (u_j·u_k = −1/2 to an ulp): below 1e-14 in all
        let hit: Vec<usize> = (0..b.fz.len()).filter(|&i| b.fz[i].abs() > 1e-12).collect();
        assert_eq!(hit.len(), 3, "{sides}: force on {} base grains", hit.len());
        let off: f64 = (0..b.fz.len())
            .filter(|i| !hit.contains(i))
            .map(|i| b.fz[i].abs())
            .sum();
        assert!(off < 1e-14, "{sides}: {off} off the rays");
        let t = 30f64.to_radians().tan();
        let mut az: Vec<f64> = Vec::new();
        for &i in &hit {
            assert!((b.fz[i] - 1.0 / 3.0).abs() < 1e-15, "share {}", b.fz[i]);
            let rad = (b.x[i].powi(2) + b.y[i].powi(2)).sqrt();
            assert!((rad - (layers - 1) as f64 * t).abs() < 1e-9, "radius {rad}");
            az.push(b.y[i].atan2(b.x[i]).to_degrees().rem_euclid(360.0));
        }
        az.sort_by(f64::total_cmp);
        assert!((az[1] - az[0] - 120.0).abs() < 1e-9 && (az[2] - az[1] - 120.0).abs() < 1e-9);
        assert_eq!(r.doc.point_rays.len(), 3);
        for ray in &r.doc.point_rays {
            assert!((ray.measured_share - ray.predicted_share).abs() < 1e-15);
            assert!((ray.measured_radius - ray.predicted_radius).abs() < 1e-9);
        }
        if sides == "walls" {
            // the light cone of 31 layers holds about 31³/6 of the 81²·31 grains
            assert!(
                r.outcome.visited * 20 < r.outcome.grains,
                "{}",
                r.outcome.visited
            );
        }
    }
}

/// A horizontal component changes the shares by (2/3)·F_h·u_k / tan θ and nothing else.
#[test]
fn an_inclined_point_load_splits_by_the_bond_decomposition() {
    let r = run(json!({
        "lattice": {"kind": "slab3d", "width": 41, "layers": 11, "sides": "walls"},
        "rule": {"kind": "symmetric", "theta_deg": 35},
        "load": {"grain_weight": 0, "point_loads": [{"layer": 2, "x": 0.3, "y": -0.2, "fx": 0.1, "fy": 0.05, "fz": 1}]}
    }));
    for ray in &r.doc.point_rays {
        assert!(
            (ray.measured_share - ray.predicted_share).abs() < 1e-14,
            "{ray:?}"
        );
    }
    let total: f64 = r.doc.point_rays.iter().map(|p| p.measured_share).sum();
    assert!((total - 1.0).abs() < 1e-14);
    assert!((r.doc.floor[0] - 0.1).abs() < 1e-14 && (r.doc.floor[1] - 0.05).abs() < 1e-14);
}

/// Weight and loads in equal force out: the floor plus the walls, to 1e-12, for every rule,
/// stacking and boundary.
#[test]
fn force_is_conserved_to_1e_12() {
    let cases = [
        cone(60),
        json!({"lattice": {"kind": "slab3d", "width": 30, "layers": 40, "sides": "walls"},
               "rule": {"kind": "symmetric", "theta_deg": 40},
               "load": {"grain_weight": 1, "point_loads": [{"layer": 5, "x": 3, "y": 1, "fx": 2, "fy": -1, "fz": 4}]}}),
        json!({"lattice": {"kind": "slab3d", "width": 30, "layers": 40, "sides": "periodic", "stacking": "square"},
               "rule": {"kind": "q_model", "q": "uniform_simplex"}, "seed": 3}),
        json!({"lattice": {"kind": "slab3d", "width": 30, "layers": 40, "sides": "walls", "stacking": "square"},
               "rule": {"kind": "q_model", "q": [0.1, 0.2, 0.3, 0.4]}}),
        json!({"lattice": {"kind": "cone", "layers": 50, "surface_slope": 1.0, "stacking": "square"},
               "rule": {"kind": "q_model", "q": {"dirichlet": 0.5}}, "seed": 9}),
    ];
    for v in cases {
        let r = run(v.clone());
        assert!(
            r.doc.conservation_error < 1e-12,
            "{v}: {}",
            r.doc.conservation_error
        );
        assert!(r.doc.applied[2] > 0.0);
        if v["lattice"]["kind"] == "cone" {
            assert_eq!(
                r.doc.lost, [0.0; 3],
                "{v}: force escaped through the surface"
            );
        }
    }
}

/// The lattice's base under a sieved cone is, grain by grain, the three-ray count: w/3 for
/// each layer n whose site P − (L−1−n)·tanθ·u_k lies in the cone (the discrete form of
/// σzz = (ρg/3) Σ h_k).
#[test]
fn the_sieved_cone_base_is_the_exact_ray_count() {
    let layers = 30;
    let r = run(cone(layers));
    let g = Geometry::new(
        forcelattice::scenario::three_d::Stacking::Triangular,
        30f64.to_radians().tan(),
    );
    let chi = 3f64.sqrt();
    let b = &r.outcome.base;
    for s in (0..b.x.len()).step_by(37) {
        let mut count = 0usize;
        for k in 0..3 {
            let u = g.bond_direction(k);
            for n in 0..layers {
                let d = (layers - 1 - n) as f64 * g.reach;
                let (x, y) = (b.x[s] - d * u[0], b.y[s] - d * u[1]);
                let radius = chi * (n as f64 + 0.5);
                if (x * x + y * y).sqrt() <= radius * (1.0 + 1e-12) + 1e-12 {
                    count += 1;
                }
            }
        }
        assert!(
            (b.fz[s] - count as f64 / 3.0).abs() < 1e-9,
            "grain {s}: {} vs {}",
            b.fz[s],
            count
        );
    }
}

fn profile_at(r: &Run3d, rh: f64) -> f64 {
    let t = r.doc.theory.as_ref().expect("theory");
    let p = &r.doc.base_radial;
    let x: Vec<f64> = p.r.iter().map(|v| v / t.height).collect();
    let k = x
        .iter()
        .position(|v| *v >= rh)
        .unwrap_or(x.len() - 1)
        .max(1);
    let f = (rh - x[k - 1]) / (x[k] - x[k - 1]);
    (p.sigma_zz[k - 1] * (1.0 - f) + p.sigma_zz[k] * f) / (t.rho_g * t.height)
}

/// σ/(ρgh) as a function of r/h is the same at every height (to the lattice's O(1/h)), and the
/// deviation from the continuum shrinks as the pile grows; the profile has no dip: its
/// maximum is in the central ring.
#[test]
fn the_sieved_cone_is_self_similar_converges_and_has_no_dip() {
    let runs: Vec<Run3d> = [40, 80, 160].into_iter().map(|l| run(cone(l))).collect();
    let l1: Vec<f64> = runs
        .iter()
        .map(|r| {
            r.doc
                .comparison
                .as_ref()
                .expect("comparison")
                .base_l1_relative
        })
        .collect();
    assert!(
        l1[1] < 0.75 * l1[0] && l1[2] < 0.75 * l1[1],
        "L1 deviations {l1:?}"
    );
    assert!(l1[2] < 0.03, "{l1:?}");
    for rh in [0.1, 0.4, 0.8, 1.2] {
        let v: Vec<f64> = runs.iter().map(|r| profile_at(r, rh)).collect();
        assert!((v[2] - v[1]).abs() < 0.03, "r/h = {rh}: {v:?}");
    }
    let big = &runs[2].doc;
    let p = &big.base_radial.sigma_zz;
    let max = p.iter().copied().fold(0.0, f64::max);
    assert!(p[0] >= 0.99 * max, "centre {} < max {max}: a dip", p[0]);
    let th = big.base_radial.theory_sigma_zz.as_ref().expect("theory");
    assert!(
        th.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)),
        "theory not monotone"
    );
}

/// Deep in a slab under a uniform overload, the noisy q-model's loads v = w/⟨w⟩ follow the Gamma
/// law of shape N (exact for fractions uniform on the simplex: Dirichlet splitting keeps the
/// product of Gamma(N) laws invariant): KS distance below 0.02 (16384 grains; the 0.1 % critical
/// value is 1.95/√16384 = 0.015) from Gamma(N), and farther from the neighbouring N.
#[test]
fn the_3d_q_model_loads_follow_the_gamma_law_of_their_n() {
    for (stacking, n) in [("triangular", 3usize), ("square", 4)] {
        let r = run(json!({
            "lattice": {"kind": "slab3d", "width": 128, "layers": 120, "sides": "periodic", "stacking": stacking},
            "rule": {"kind": "q_model", "q": "uniform_simplex"},
            "load": {"grain_weight": 0, "overload": 1}, "seed": 5
        }));
        let f = r.doc.force_statistics.as_ref().expect("statistics");
        assert_eq!(f.neighbours, n);
        assert!(f.ks_gamma < 0.02, "{stacking}: KS {}", f.ks_gamma);
        let mean = f.mean_force;
        let mut v: Vec<f64> = r.outcome.base.fz.iter().map(|x| x / mean).collect();
        let other = forcelattice::three_d::run::ks_gamma(&mut v, if n == 3 { 4 } else { 3 });
        assert!(
            other > 2.0 * f.ks_gamma && other > 0.03,
            "{stacking}: other N KS {other}"
        );
    }
}

/// The same seed gives the same bits; another seed other forces.
#[test]
fn noisy_runs_are_reproducible_from_their_seed() {
    let v = |seed: u64| {
        json!({"lattice": {"kind": "slab3d", "width": 20, "layers": 20},
               "rule": {"kind": "q_model", "q": "uniform_simplex"}, "seed": seed})
    };
    let (a, b, c) = (run(v(1)), run(v(1)), run(v(2)));
    assert_eq!(a.outcome.base.fz, b.outcome.base.fz);
    assert_ne!(a.outcome.base.fz, c.outcome.base.fz);
}

/// `run3d` writes result.json, the two tables (.npy of the documented shapes) and the two
/// pictures; the base table's σzz sums to the floor's force over the site area.
#[test]
fn a_3d_run_writes_its_tables_and_pictures() {
    let root = common::tempdir("cones-run");
    let dir = root.join("cone");
    let sc = valid(cone(12));
    let out = forcelattice::app::run3d::run3d(&sc, None, Some(dir.clone()), false, true)
        .expect("runs and writes");
    for f in [
        "result.json",
        "base.npy",
        "base_radial.npy",
        "base_map.svg",
        "base_radial.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    let rows = out.doc.lattice.base_grains;
    assert_eq!(doc["arrays"]["base"]["shape"], json!([rows, 5]));
    assert_eq!(
        doc["arrays"]["base"]["columns"],
        json!(["x", "y", "sigma_zz", "sigma_xz", "sigma_yz"])
    );
    let bytes = std::fs::read(dir.join("base.npy")).unwrap();
    let data = &bytes[bytes.len() - rows * 5 * 8..];
    let szz: f64 = (0..rows)
        .map(|r| f64::from_le_bytes(data[(r * 5 + 2) * 8..(r * 5 + 3) * 8].try_into().unwrap()))
        .sum();
    let area = doc["lattice"]["site_area"].as_f64().unwrap();
    let floor = doc["floor"][2].as_f64().unwrap();
    assert!(
        (szz * area - floor).abs() < 1e-9 * floor,
        "{szz} {area} {floor}"
    );
    assert!(doc["comparison"]["base_l1_relative"].as_f64().unwrap() < 0.1);
    // a second run into the same directory needs --overwrite
    assert!(forcelattice::app::run3d::run3d(&sc, None, Some(dir), false, false).is_err());
}

/// Every bundled 3D scenario (`scenarios/cones/`) validates and runs from the CLI, and its
/// result.json holds the base's comparison with the three-ray theory.
#[test]
fn bundled_cone_scenarios_validate_and_run() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/cones");
    let root = common::tempdir("cones-bundled");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let v = std::process::Command::new(common::bin())
            .arg("validate")
            .arg(&path)
            .output()
            .unwrap();
        assert!(
            v.status.success(),
            "{path:?}: {}",
            String::from_utf8_lossy(&v.stderr)
        );
        let out = root.join(format!("out{n}"));
        let r = std::process::Command::new(common::bin())
            .args(["run", path.to_str().unwrap(), "--no-plots", "--out"])
            .arg(&out)
            .args(["--set", "lattice.layers=30"])
            .output()
            .unwrap();
        assert!(
            r.status.success(),
            "{path:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
        let doc: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap())
                .unwrap();
        assert!(doc["comparison"].is_object(), "{path:?}: no comparison");
        n += 1;
    }
    assert!(n >= 1, "no bundled cone scenario in {dir:?}");
}
