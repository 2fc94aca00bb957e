//! Noise and Monte Carlo ensembles: reproducibility, statistics against theory.
#![allow(clippy::needless_range_loop)]

mod common;
use common::*;
use forcelattice::engine::Profile;
use forcelattice::ensemble::{self, EnsembleOptions, Partial};
use forcelattice::mean_response;
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use serde_json::json;
use std::process::Command;

fn noisy_response(samples: u64, layers: usize) -> Valid {
    Scenario::from_value(
        json!({
            "name": "noisy3",
            "lattice": {"kind": "slab", "width": 2 * layers + 41, "layers": layers, "sides": "periodic"},
            "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": {"uniform": [0.0, 2.0]}},
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"profiles": [layers / 3, 2 * layers / 3]},
            "seed": 99,
            "samples": samples
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap()
}

fn run_doc(sc: &Valid, opts: &EnsembleOptions) -> serde_json::Value {
    let p = ensemble::run(sc, opts, None).unwrap();
    doc_of(sc, &p)
}

fn doc_of(sc: &Valid, p: &Partial) -> serde_json::Value {
    let e = ensemble::finish(sc, p).unwrap();
    let mut d =
        serde_json::to_value(ResultDoc::from_ensemble(sc, &e, (p.start, p.end), 0.0, 0)).unwrap();
    d.as_object_mut().unwrap().remove("timing");
    d
}

#[test]
fn same_seed_same_numbers_and_thread_count_does_not_matter() {
    let sc = noisy_response(48, 60);
    let one = run_doc(
        &sc,
        &EnsembleOptions {
            threads: 1,
            ..Default::default()
        },
    );
    let two = run_doc(
        &sc,
        &EnsembleOptions {
            threads: 2,
            ..Default::default()
        },
    );
    let again = run_doc(
        &sc,
        &EnsembleOptions {
            threads: 2,
            ..Default::default()
        },
    );
    assert_eq!(one, two, "1 vs 2 threads differ");
    assert_eq!(two, again, "same seed, different numbers");
    // a different seed gives different numbers
    let other = sc.edited(|s| s.seed = 100).unwrap();
    let three = run_doc(
        &other,
        &EnsembleOptions {
            threads: 2,
            ..Default::default()
        },
    );
    assert_ne!(one["base"]["sigma_zz"], three["base"]["sigma_zz"]);
    assert_eq!(one["samples"], 48);
    assert!(one["base"]["sigma_zz_stderr"].is_array());
}

#[test]
fn four_shards_merged_equal_one_run() {
    let sc = noisy_response(50, 50);
    let whole = run_doc(
        &sc,
        &EnsembleOptions {
            threads: 2,
            ..Default::default()
        },
    );
    let parts: Vec<Partial> = (0..4)
        .map(|k| {
            ensemble::run(
                &sc,
                &EnsembleOptions {
                    threads: 1 + (k as usize % 2),
                    shard: Some((k, 4)),
                    ..Default::default()
                },
                None,
            )
            .unwrap()
        })
        .collect();
    // shards are disjoint and cover everything
    assert_eq!(parts.iter().map(|p| p.end - p.start).sum::<u64>(), 50);
    // merge in a scrambled order
    let scrambled = vec![
        parts[2].clone(),
        parts[0].clone(),
        parts[3].clone(),
        parts[1].clone(),
    ];
    let merged = ensemble::merge(&scrambled).unwrap();
    assert_eq!(
        doc_of(&sc, &merged),
        whole,
        "merged shards differ from one run"
    );
    // a gap is refused
    assert!(ensemble::merge(&[parts[0].clone(), parts[2].clone()]).is_err());
}

#[test]
fn killed_run_resumes_to_identical_result() {
    let dir = tempdir("resume");
    let scen = dir.join("long.json");
    // long enough to be killed mid-way: a few seconds of work
    let mut v = serde_json::to_value(noisy_response(6000, 120)).unwrap();
    v["name"] = json!("long");
    std::fs::write(&scen, serde_json::to_string(&v).unwrap()).unwrap();
    let out_a = dir.join("a");
    let out_b = dir.join("b");
    let mut child = Command::new(bin())
        .arg("run")
        .arg(&scen)
        .args([
            "--threads",
            "2",
            "--checkpoint-every",
            "0.05",
            "--no-plots",
            "--out",
        ])
        .arg(&out_a)
        .spawn()
        .unwrap();
    let cp = out_a.join("checkpoint.json");
    let t0 = std::time::Instant::now();
    while !cp.exists() {
        assert!(t0.elapsed().as_secs() < 120, "no checkpoint appeared");
        if let Some(st) = child.try_wait().unwrap() {
            panic!("run finished ({st}) before it could be interrupted; make it longer");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(150));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !out_a.join("result.json").exists(),
        "the run finished before the kill"
    );
    let cpv: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cp).unwrap()).unwrap();
    let done = cpv["done"].as_u64().unwrap();
    assert!(done > 0 && done < 6000, "checkpoint at {done}");
    let st = Command::new(bin())
        .arg("run")
        .args(["--resume"])
        .arg(&out_a)
        .args(["--threads", "1", "--no-plots"])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(!cp.exists(), "checkpoint removed after completion");
    let st = Command::new(bin())
        .arg("run")
        .arg(&scen)
        .args(["--threads", "2", "--no-plots", "--out"])
        .arg(&out_b)
        .output()
        .unwrap();
    assert!(st.status.success());
    let read = |d: &std::path::Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("result.json")).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("timing");
        v
    };
    assert_eq!(
        read(&out_a),
        read(&out_b),
        "resumed run differs from an uninterrupted one"
    );
}

#[test]
fn cli_shards_merge_to_the_unsharded_result() {
    let dir = tempdir("shards");
    let scen = dir.join("s.json");
    std::fs::write(
        &scen,
        serde_json::to_string(&noisy_response(40, 40)).unwrap(),
    )
    .unwrap();
    let mut dirs = Vec::new();
    for k in 0..4 {
        let d = dir.join(format!("s{k}"));
        let st = Command::new(bin())
            .arg("run")
            .arg(&scen)
            .args(["--shard", &format!("{k}/4"), "--no-plots", "--out"])
            .arg(&d)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        dirs.push(d);
    }
    let merged = dir.join("merged");
    let st = Command::new(bin())
        .arg("merge")
        .args(&dirs)
        .arg("--out")
        .arg(&merged)
        .arg("--no-plots")
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let whole = dir.join("whole");
    let st = Command::new(bin())
        .arg("run")
        .arg(&scen)
        .args(["--no-plots", "--out"])
        .arg(&whole)
        .output()
        .unwrap();
    assert!(st.status.success());
    let read = |d: &std::path::Path| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("result.json")).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("timing");
        v
    };
    assert_eq!(read(&merged), read(&whole));
}

/// Regularised lower incomplete gamma P(N, y) for integer N: 1 − e^{−y} Σ_{k<N} y^k/k!.
fn gamma_cdf(n: usize, v: f64) -> f64 {
    let y = n as f64 * v;
    let mut term = 1.0;
    let mut sum = 0.0;
    for k in 0..n {
        if k > 0 {
            term *= y / k as f64;
        }
        sum += term;
    }
    1.0 - (-y).exp() * sum
}

/// Chi-square statistic of the pooled histogram against P(v) = Gamma(N, 1/N), over bins with at
/// least 20 expected counts; returns (chi2, degrees of freedom).
fn q_model_chi2(neighbours: usize, layers: usize) -> (f64, usize) {
    let bins = 30;
    let max = 3.0;
    let sc = Scenario::from_value(
        json!({
            "name": "q",
            "lattice": {"kind": "slab", "width": 200, "layers": layers, "sides": "periodic"},
            "rule": {"kind": "q_model", "neighbours": neighbours, "q": "uniform_simplex"},
            "load": {"grain_weight": 0, "overload": 1},
            "output": {"force_histogram": {"layer": layers, "bins": bins, "max": max}},
            "seed": 5,
            "samples": 100
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap();
    let p = ensemble::run(
        &sc,
        &EnsembleOptions {
            threads: 2,
            ..Default::default()
        },
        None,
    )
    .unwrap();
    let h = p.sums.histogram.clone().unwrap();
    let total = (h.counts.iter().sum::<u64>() + h.overflow + h.negative) as f64;
    let w = max / bins as f64;
    let (mut chi2, mut df) = (0.0, 0usize);
    for (j, &c) in h.counts.iter().enumerate() {
        let e = total
            * (gamma_cdf(neighbours, (j + 1) as f64 * w) - gamma_cdf(neighbours, j as f64 * w));
        if e >= 20.0 {
            chi2 += (c as f64 - e).powi(2) / e;
            df += 1;
        }
    }
    (chi2, df - 1)
}

#[test]
fn q_model_load_distribution_is_the_gamma_law() {
    // Statistical test: Pearson chi-square of 20000 pooled single-grain loads (200 grains × 100
    // realisations) at depth 300 under a uniform overload (no weight injected), against the
    // mean-field law P(v) = N^N v^(N-1) e^(-Nv)/(N-1)!, integrated exactly over each bin. Neighbouring
    // grains are nearly independent for q uniform on the simplex (mean field is exact), so the
    // statistic is close to chi-square(df); we accept chi2 < df + 5 sqrt(2 df).
    for n in [2, 3] {
        let (chi2, df) = q_model_chi2(n, 300);
        let limit = df as f64 + 5.0 * (2.0 * df as f64).sqrt();
        assert!(
            chi2 < limit,
            "N = {n}: chi2 = {chi2:.1} with {df} dof (limit {limit:.1})"
        );
    }
    // the test can fail: a shallow pile (depth 3) is still far from the Gamma law
    let (chi2, df) = q_model_chi2(3, 3);
    assert!(
        chi2 > 10.0 * df as f64,
        "depth 3 should fail the test: chi2 = {chi2}"
    );
}

fn base_of(sc: &Valid, threads: usize) -> (Profile, Vec<mean_response::DepthStats>) {
    let p = ensemble::run(
        sc,
        &EnsembleOptions {
            threads,
            ..Default::default()
        },
        None,
    )
    .unwrap();
    let e = ensemble::finish(sc, &p).unwrap();
    (e.outcome.base, e.rays.unwrap())
}

#[test]
fn random_alpha_mean_response_matches_the_exact_mean_recursion() {
    let sc = noisy_response(1500, 90);
    let (mc, _) = base_of(&sc, 2);
    let exact = mean_response::exact_mean(&sc).unwrap().base;
    let err = mc.sigma_zz_stderr.as_ref().unwrap();
    let mut worst: f64 = 0.0;
    for j in 0..mc.x.len() {
        if err[j] > 0.0 {
            worst = worst.max((mc.sigma_zz[j] - exact.sigma_zz[j]).abs() / err[j]);
        } else {
            assert!((mc.sigma_zz[j] - exact.sigma_zz[j]).abs() < 1e-12);
        }
    }
    assert!(
        worst < 5.0,
        "MC mean departs from the exact mean recursion by {worst:.2} standard errors"
    );
    // ... and it differs measurably from the deterministic rule at the mean alpha (alpha = 1)
    let mut det = sc.as_scenario().clone();
    det.rule =
        serde_json::from_value(json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 1.0}))
            .unwrap();
    let d = forcelattice::engine::propagate(&det.validate().unwrap())
        .unwrap()
        .base;
    let mut big = 0;
    for j in 0..mc.x.len() {
        if err[j] > 0.0 && (mc.sigma_zz[j] - d.sigma_zz[j]).abs() > 6.0 * err[j] {
            big += 1;
        }
    }
    assert!(
        big > 10,
        "only {big} sites differ from the deterministic rule at <alpha>"
    );
}

#[test]
fn random_angle_rays_shift_and_spread_as_the_mean_recursion_predicts() {
    // Symmetric two-neighbour rule with a random contact angle per grain. Its mean rays move at the
    // speed v and their variance changes linearly with depth at the rate 2D given by the symbol of
    // the averaged layer operator; for this model D < 0 (the mean rays sharpen, with tensile
    // oscillations at the front: see docs/physics.md "Random contact angles"), unlike random alpha where D > 0.
    let layers = 120;
    let sc = Scenario::from_value(
        json!({
            "name": "angle",
            "lattice": {"kind": "slab", "width": 2 * layers + 41, "layers": layers, "sides": "periodic"},
            "rule": {"kind": "symmetric", "theta_deg": {"uniform": [24, 36]}},
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"profiles": [30, 60, 90]},
            "seed": 3,
            "samples": 1500
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap();
    let (_, measured) = base_of(&sc, 2);
    let theory = mean_response::mean_rays(&sc);
    let exact =
        mean_response::exact_depth_stats(&mean_response::exact_mean(&sc).unwrap(), 0.0, 0, false);
    assert_eq!(theory.len(), 2);
    // the exact mean recursion: centroid = v·depth, variance linear in depth with slope 2D
    let last = exact.last().unwrap();
    let first = &exact[0];
    for (lobe, ray) in [(0, theory[0]), (1, theory[1])] {
        let l = &last.lobes[lobe];
        let speed = (l.centroid - first.lobes[lobe].centroid) / (last.depth - first.depth);
        assert!(
            (speed - ray.speed).abs() < 1e-3 * ray.speed.abs(),
            "speed {speed} vs v {}",
            ray.speed
        );
        let slope = (l.variance - first.lobes[lobe].variance) / (last.depth - first.depth);
        assert!(
            (slope - 2.0 * ray.diffusion).abs() < 0.05 * (2.0 * ray.diffusion).abs(),
            "variance slope {slope} vs 2D {}",
            2.0 * ray.diffusion
        );
        // linear in depth: the middle depths lie on the line through the ends
        for mid in &exact[1..exact.len() - 1] {
            let pred = first.lobes[lobe].variance + slope * (mid.depth - first.depth);
            assert!(
                (mid.lobes[lobe].variance - pred).abs()
                    < 0.05 * (slope * (mid.depth - first.depth)).abs(),
                "variance not linear in depth"
            );
        }
    }
    // noise shifts the rays: the nominal 30° rule moves tan 30° per layer
    let nominal = 30f64.to_radians().tan();
    assert!(
        (theory[1].speed - nominal).abs() > 1e-3,
        "no shift: {} vs {nominal}",
        theory[1].speed
    );
    assert!(theory[1].diffusion.abs() > 1e-4, "no spreading term");
    // Monte Carlo mean against the exact recursion, within error bars, at every recorded depth
    for (m, x) in measured.iter().zip(&exact) {
        assert_eq!(m.layer, x.layer);
        for (lm, lx) in m.lobes.iter().zip(&x.lobes) {
            assert!(
                (lm.centroid - lx.centroid).abs() < 4.0 * lm.centroid_stderr + 1e-9,
                "depth {}: centroid {} ± {} vs {}",
                m.depth,
                lm.centroid,
                lm.centroid_stderr,
                lx.centroid
            );
            assert!(
                (lm.variance - lx.variance).abs() < 4.0 * lm.variance_stderr + 1e-9,
                "depth {}: variance {} ± {} vs {}",
                m.depth,
                lm.variance,
                lm.variance_stderr,
                lx.variance
            );
        }
    }
}
