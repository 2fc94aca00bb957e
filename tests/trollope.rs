//! Trollope's rule and its rectified (vector-sum) variant: characteristics, wedges, force balance.
//!
//! Every physical claim of docs/physics.md ("Trollope's rule") and of `rules::TrollopeRectified` is checked here
//! against the computed field, with the tolerance stated at each assertion. Measured numbers are
//! printed (`cargo test --release --test trollope -- --nocapture`).

mod common;
use common::trollope::*;
use common::*;
use forcelattice::continuum::{self, Construction as CConstruction, OslModel};
use forcelattice::engine::{Outcome, Profile};
use forcelattice::rules::{self as rule_kit, TrollopeModel};
use serde_json::{json, Value};

// ---------------------------------------------------------------------------------------------
// Trollope: three characteristics

/// The response to an extra weight δw lies on exactly three rays with the amplitudes of docs/physics.md.
#[test]
fn extra_weight_response_lies_on_three_rays_with_trollopes_amplitudes() {
    let layers = 90;
    let width = 2 * layers + 41; // the diagonal rays never reach a wall
    let dw = 2.5;
    let mut checked = 0;
    for theta_deg in [30.0, 45.0] {
        let theta = theta_deg * DEG;
        let (s, c, t) = (theta.sin(), theta.cos(), theta.tan());
        for k in [0.2, 0.5, 0.9] {
            for (l0, xreq) in [(0usize, 0.3), (17, -5.3), (60, 9.3)] {
                let x0 = slab_grain(width, l0, theta, xreq);
                let o = run_out(
                    json!({"kind": "slab", "width": width, "layers": layers, "sides": "walls"}),
                    trollope("trollope", theta_deg, k),
                    json!({"grain_weight": 0.0, "point_loads": [{"x": xreq, "layer": l0, "fz": dw}]}),
                    &all_layers(1, layers - 1),
                    &all_layers(0, layers - 1),
                );
                let what = format!("θ={theta_deg} k={k} load at layer {l0}, x={x0:.4}");
                // docs/physics.md ("Trollope's rule") amplitudes (forces along the bonds, and along the row)
                let p_out = dw / (c * (1.0 + k));
                let q_in = k * dw / (c * (1.0 + k));
                let r_row = (1.0 - k) * t * dw / (1.0 + k);
                for n in 1..=layers {
                    let pr = profile_at(&o, n);
                    let d = n as f64 - l0 as f64;
                    let (xr, xl) = (x0 + d * t, x0 - d * t);
                    for i in 0..pr.x.len() {
                        let f = [pr.force_x[i], pr.force_z[i]];
                        let (want_x, want_z) = if n > l0 && (pr.x[i] - xr).abs() < 1e-6 {
                            (p_out * s, p_out * c) // outward (down-right) diagonal
                        } else if n > l0 && (pr.x[i] - xl).abs() < 1e-6 {
                            (-q_in * s, q_in * c) // inward (down-left) diagonal
                        } else {
                            (0.0, 0.0)
                        };
                        assert!(
                            (f[0] - want_x).abs() < 1e-12 * dw && (f[1] - want_z).abs() < 1e-12 * dw,
                            "{what}: profile {n} at x={:.4}: ({:e}, {:e}) instead of ({want_x:e}, {want_z:e})",
                            pr.x[i], f[0], f[1]
                        );
                    }
                }
                // the third ray: the loaded grain's own row, from the grain to the left wall
                for n in 0..layers {
                    let rf = rows_at(&o, n);
                    for i in 0..rf.x.len() {
                        let want = if n == l0 && rf.x[i] <= x0 + 1e-6 {
                            r_row
                        } else {
                            0.0
                        };
                        assert!(
                            (rf.r[i] - want).abs() < 1e-12 * dw,
                            "{what}: row force of layer {n} at x={:.4} is {:e}, want {want:e}",
                            rf.x[i],
                            rf.r[i]
                        );
                    }
                }
                let w = o.walls.expect("walled slab");
                assert!(
                    (w.left.fx + r_row).abs() < 1e-12 * dw,
                    "{what}: left wall {w:?}"
                );
                assert!(w.left.fz.abs() < 1e-12 * dw && w.right.fx.abs() < 1e-12 * dw);
                assert!(w.right.fz.abs() < 1e-12 * dw);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 18);
}

/// Loci of non-negligible force in a set of profiles: per profile, the x of each site carrying
/// more than `tol` (in |fx| + |fz|).
fn loci(o: &Outcome, layers: std::ops::RangeInclusive<usize>, tol: f64) -> Vec<(usize, Vec<f64>)> {
    layers
        .map(|n| {
            let p = profile_at(o, n);
            let xs = (0..p.x.len())
                .filter(|&i| p.force_x[i].abs() + p.force_z[i].abs() > tol)
                .map(|i| p.x[i])
                .collect();
            (n, xs)
        })
        .collect()
}

/// Least-squares slope and max residual of x(z) through points.
fn fit_line(pts: &[(f64, f64)]) -> (f64, f64, f64) {
    let m = pts.len() as f64;
    let (sz, sx) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mz, mx) = (sz / m, sx / m);
    let (mut szz, mut szx) = (0.0, 0.0);
    for &(z, x) in pts {
        szz += (z - mz) * (z - mz);
        szx += (z - mz) * (x - mx);
    }
    let slope = szx / szz;
    let icpt = mx - slope * mz;
    let res = pts
        .iter()
        .map(|&(z, x)| (x - icpt - slope * z).abs())
        .fold(0.0, f64::max);
    (slope, icpt, res)
}

/// Rays found in a response field without using the rule's formulas: in every profile below the
/// load, the sites carrying force; they must form a fixed number of sharp loci, each on a
/// straight line. Returns the fitted slopes (ascending) and the row loci (layer, x-range, value).
struct Detected {
    /// Slopes dx/dz of the downward rays, ascending.
    slopes: Vec<f64>,
    /// Largest distance of a locus from its fitted line.
    residual: f64,
    /// Largest number of force-carrying sites in one profile.
    max_sites: usize,
    /// Rows carrying a row force: (layer, leftmost x, rightmost x, min r, max r).
    rows: Vec<(usize, f64, f64, f64, f64)>,
}

fn detect_rays(o: &Outcome, l0: usize, tol: f64) -> Detected {
    let found = loci(o, (l0 + 1)..=o.layers, tol);
    let max_sites = found.iter().map(|(_, xs)| xs.len()).max().unwrap_or(0);
    let count = found[0].1.len();
    let mut slopes = Vec::new();
    let mut residual: f64 = 0.0;
    if found.iter().all(|(_, xs)| xs.len() == count) {
        for j in 0..count {
            let pts: Vec<(f64, f64)> = found.iter().map(|(n, xs)| (*n as f64, xs[j])).collect();
            let (slope, _, res) = fit_line(&pts);
            slopes.push(slope);
            residual = residual.max(res);
        }
    }
    let mut rows = Vec::new();
    for rf in &o.row_forces {
        let idx: Vec<usize> = (0..rf.x.len()).filter(|&i| rf.r[i].abs() > tol).collect();
        if let (Some(&a), Some(&b)) = (idx.first(), idx.last()) {
            let vals: Vec<f64> = idx.iter().map(|&i| rf.r[i]).collect();
            let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            rows.push((rf.layer, rf.x[a], rf.x[b], lo, hi));
        }
    }
    Detected {
        slopes,
        residual,
        max_sites,
        rows,
    }
}

/// Three characteristics found in the computed field: two straight diagonal loci at slopes
/// ±tan θ, and one horizontal locus (the loaded row) ending on the wall with the wall's thrust.
#[test]
fn three_characteristics_are_detected_in_the_computed_field() {
    let layers = 120;
    let width = 2 * layers + 31;
    for (theta_deg, k, l0) in [(30.0, 0.3, 10usize), (40.0, 0.7, 25), (20.0, 0.5, 0)] {
        let theta = theta_deg * DEG;
        let o = run_out(
            json!({"kind": "slab", "width": width, "layers": layers, "sides": "walls"}),
            trollope("trollope", theta_deg, k),
            json!({"grain_weight": 0.0, "point_loads": [{"x": 1.0, "layer": l0, "fz": 1.0}]}),
            &all_layers(l0 + 1, layers - 1),
            &all_layers(0, layers - 1),
        );
        let tol = 1e-12;
        let det = detect_rays(&o, l0, tol);
        println!(
            "Trollope θ={theta_deg} k={k}: downward loci slopes {:?} (residual {:.1e}), row loci {:?}",
            det.slopes, det.residual, det.rows
        );
        // exactly two sharp downward loci per profile, on straight lines of slope ∓tan θ
        assert_eq!(
            det.max_sites, 2,
            "θ={theta_deg} k={k}: more than two sites carry force"
        );
        assert_eq!(det.slopes.len(), 2);
        assert!(
            det.residual < 1e-9,
            "loci off their lines by {:e}",
            det.residual
        );
        assert!(
            (det.slopes[0] + theta.tan()).abs() < 1e-9,
            "{:?}",
            det.slopes
        );
        assert!(
            (det.slopes[1] - theta.tan()).abs() < 1e-9,
            "{:?}",
            det.slopes
        );
        // exactly one row carries a horizontal force: the loaded one (dz = 0, a horizontal ray)
        assert_eq!(det.rows.len(), 1, "rows carrying force: {:?}", det.rows);
        let (layer, xa, xb, lo, hi) = det.rows[0];
        assert_eq!(layer, l0);
        // it runs from the loaded grain (the downward rays' apex) to the left wall, at constant force
        let x0 = slab_grain(width, l0, theta, 1.0);
        let leftmost = rows_at(&o, l0).x[0];
        assert!(
            (xb - x0).abs() < 1e-6 && (xa - leftmost).abs() < 1e-6,
            "row spans [{xa}, {xb}]"
        );
        assert!(
            (hi - lo).abs() < 1e-12 * hi,
            "row force not constant: [{lo}, {hi}]"
        );
        // and ends on the wall, which takes exactly that thrust
        let w = o.walls.unwrap();
        assert!((w.left.fx + hi).abs() < 1e-12, "wall {w:?} vs row {hi}");
        // the three rays carry the whole load: base + wall = load
        let (ex, ez) = conservation_error(&o);
        assert!(ex < 1e-12 && ez < 1e-12);
    }
    // the detector can fail: the rectified rule's response is not three sharp rays
    let o = run_out(
        json!({"kind": "slab", "width": width, "layers": layers, "sides": "walls"}),
        trollope("trollope_rectified", 30.0, 0.3),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 1.0, "layer": 10, "fz": 1.0}]}),
        &all_layers(11, layers - 1),
        &all_layers(0, layers - 1),
    );
    let det = detect_rays(&o, 10, 1e-12);
    assert!(det.max_sites > 10, "rectified: {} sites", det.max_sites);
    assert!(
        det.rows.len() > 10,
        "rectified: row forces in {} rows",
        det.rows.len()
    );
}

// ---------------------------------------------------------------------------------------------
// Pushes through the contacts against extra weight

fn with_via(load: &Value, via: &str) -> Value {
    let mut l = load.clone();
    for p in l["point_loads"].as_array_mut().unwrap() {
        p["via"] = json!(via);
    }
    l
}

#[test]
fn pushes_through_the_contacts_differ_from_extra_weight_unless_k_is_1() {
    let theta_deg = 30.0;
    let theta = theta_deg * DEG;
    let c = theta.cos();
    let slab = json!({"kind": "slab", "width": 101, "layers": 40, "sides": "walls"});
    let load = json!({"grain_weight": 0.0, "point_loads": [{"x": 0.3, "layer": 3, "fz": 2.0}]});
    for k in [0.2, 0.6, 0.95] {
        let rule = trollope("trollope", theta_deg, k);
        let weight = response(rule.clone(), slab.clone(), with_via(&load, "weight"));
        let contacts = response(rule.clone(), slab.clone(), with_via(&load, "contacts"));
        let d = max_diff(&weight, &contacts);
        // the outward diagonal's vertical force differs by δw [1/(1+k) − 1/2] = (1−k)/(1+k) here
        let expect = (1.0 - k) / (1.0 + k);
        println!("k={k}: weight vs contacts differ by {d:.6} (outward ray, vertical: {expect:.6})");
        assert!(d > 0.999 * expect, "k={k}: responses differ by only {d:e}");
        // the pushes are carried straight on: two equal diagonals fz/(2c), no row force
        let b = &contacts.base;
        let mut nonzero = Vec::new();
        for i in 0..b.x.len() {
            if b.force_z[i].abs() > 1e-12 {
                let (p, q) = diagonals([b.force_x[i], b.force_z[i]], theta);
                nonzero.push((p, q));
            }
        }
        assert_eq!(nonzero.len(), 2, "{nonzero:?}");
        let each = 2.0 / (2.0 * c);
        assert!((nonzero[0].1 - each).abs() < 1e-12 && nonzero[0].0.abs() < 1e-12);
        assert!((nonzero[1].0 - each).abs() < 1e-12 && nonzero[1].1.abs() < 1e-12);
        let w = contacts.walls.unwrap();
        assert!(w.left.fx.abs() < 1e-15 && w.right.fx.abs() < 1e-15);
        assert!(weight.walls.unwrap().left.fx < -0.01);
    }
    // k = 1: the same response, and the same as the symmetric rule
    for lattice in [
        slab.clone(),
        json!({"kind": "wedge", "layers": 40, "surface_slope": 1.5, "construction": "poured"}),
    ] {
        let rule = trollope("trollope", theta_deg, 1.0);
        let sym = json!({"kind": "symmetric", "theta_deg": theta_deg});
        let off = json!({"grain_weight": 0.0, "point_loads": [{"x": 4.0, "layer": 3, "fz": 2.0, "fx": 0.0}]});
        let weight = response(rule.clone(), lattice.clone(), with_via(&off, "weight"));
        let contacts = response(rule.clone(), lattice.clone(), with_via(&off, "contacts"));
        let symmetric = response(sym.clone(), lattice.clone(), with_via(&off, "weight"));
        assert!(
            max_diff(&weight, &contacts) < 1e-12,
            "k = 1: weight vs contacts"
        );
        assert!(
            max_diff(&weight, &symmetric) < 1e-12,
            "k = 1 vs symmetric rule"
        );
        assert!(max_diff(&contacts, &symmetric) < 1e-12);
        // with weights and an overload too
        let heavy = json!({"grain_weight": 1.0, "overload": 0.5});
        let a = response(rule.clone(), lattice.clone(), heavy.clone());
        let b = response(sym, lattice.clone(), heavy);
        let scale = a.total_load.fz;
        assert!(
            max_diff(&a, &b) < 1e-12 * scale,
            "{lattice}: k = 1 vs symmetric, weighted"
        );
    }
}

/// For every rule that splits the vector sum (all but Trollope's), extra weight and pushes through
/// the contacts are the same load.
#[test]
fn vector_sum_rules_do_not_care_how_a_load_arrives() {
    let rules = vec![
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
        trollope("trollope_rectified", 30.0, 0.4),
        trollope("trollope_rectified", 45.0, 0.8),
    ];
    for rule in rules {
        let fx = if rule["kind"] == "q_model" { 0.0 } else { 0.7 };
        let load = json!({"grain_weight": 1.0, "point_loads": [
            {"x": 2.0, "layer": 3, "fz": 2.0, "fx": fx},
            {"x": -6.0, "layer": 11, "fz": 1.5, "fx": -fx}]});
        for lattice in [
            json!({"kind": "slab", "width": 60, "layers": 50, "sides": "walls"}),
            json!({"kind": "wedge", "layers": 50, "surface_slope": 2.5, "construction": "poured"}),
        ] {
            let a = response(rule.clone(), lattice.clone(), with_via(&load, "weight"));
            let b = response(rule.clone(), lattice.clone(), with_via(&load, "contacts"));
            let d = max_diff(&a, &b);
            assert!(
                d < 1e-12 * a.total_load.fz,
                "{rule} {lattice}: differ by {d:e}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Rectified Trollope: two characteristics, OSL

/// Ray measurement in a rectified response: the outermost force-carrying site on the outward side
/// (a sharp front) and the centroid and spread of everything else.
struct TwoRays {
    depth: f64,
    front_x: f64,
    front_fz: f64,
    rest_x: f64,
    rest_sd: f64,
    rest_fz: f64,
    /// Share of |fz| of the rest outside rest_x ± 5 sd.
    outside: f64,
}

fn two_rays(p: &Profile, z0: f64, x0: f64) -> TwoRays {
    let idx: Vec<usize> = (0..p.x.len())
        .filter(|&i| p.force_z[i].abs() + p.force_x[i].abs() > 1e-13)
        .collect();
    let f = *idx.last().expect("some force");
    let (mut m0, mut m1, mut m2, mut abs) = (0.0, 0.0, 0.0, 0.0);
    for &i in &idx {
        if i != f {
            let (x, w) = (p.x[i] - x0, p.force_z[i]);
            m0 += w;
            m1 += w * x;
            m2 += w * x * x;
            abs += w.abs();
        }
    }
    let mean = m1 / m0;
    let sd = (m2 / m0 - mean * mean).max(0.0).sqrt();
    let outside: f64 = idx
        .iter()
        .filter(|&&i| i != f && ((p.x[i] - x0) - mean).abs() > 5.0 * sd)
        .map(|&i| p.force_z[i].abs())
        .sum::<f64>()
        / abs;
    TwoRays {
        depth: p.z - z0,
        front_x: p.x[f] - x0,
        front_fz: p.force_z[f],
        rest_x: mean,
        rest_sd: sd,
        rest_fz: m0,
        outside,
    }
}

#[test]
fn rectified_response_has_two_rays_with_the_osl_slopes() {
    for (theta_deg, k) in [(30.0, 0.5), (30.0, 0.25), (40.0, 0.8), (20.0, 0.6)] {
        let theta = theta_deg * DEG;
        let t = theta.tan();
        let layers = 300;
        let width = (layers as f64 / k) as usize + 61; // the inward ray stays off the left wall
        let l0 = 5;
        // near the right wall (at x = width·t), so that the inward ray has room on the left
        let x_req = width as f64 * t - layers as f64 * t - 20.0;
        let x0 = slab_grain(width, l0, theta, x_req);
        let dw = 1.0;
        let depths: Vec<usize> = (0..=10).map(|j| l0 + 50 + 24 * j).collect();
        let o = run_out(
            json!({"kind": "slab", "width": width, "layers": layers, "sides": "walls"}),
            trollope("trollope_rectified", theta_deg, k),
            json!({"grain_weight": 0.0, "point_loads": [{"x": x_req, "layer": l0, "fz": dw}]}),
            &depths,
            &[],
        );
        let model = OslModel::trollope_rectified(theta, k);
        let (lp, lm) = model.slopes(); // roots of λ² − μλ − η = 0
        let (fp, fm) = model.ray_forces(0.0, dw); // vertical loads the OSL rays carry
        let rays: Vec<TwoRays> = depths
            .iter()
            .map(|&n| two_rays(profile_at(&o, n), l0 as f64, x0))
            .collect();
        let front: Vec<(f64, f64)> = rays.iter().map(|r| (r.depth, r.front_x)).collect();
        let rest: Vec<(f64, f64)> = rays.iter().map(|r| (r.depth, r.rest_x)).collect();
        let (s_front, _, res_front) = fit_line(&front);
        let (s_rest, _, res_rest) = fit_line(&rest);
        let first = &rays[0];
        let last = rays.last().unwrap();
        // variance growth of the inward ray per layer (exact: the layer operator's inward
        // eigenvalue 2k e^{iκ}/[(1+k) − (1−k) e^{iκ}] is a geometric jump law)
        let var_rate = (last.rest_sd.powi(2) - first.rest_sd.powi(2)) / (last.depth - first.depth);
        let want_rate = t * t * (1.0 - k * k) / (k * k);
        println!(
            "rectified θ={theta_deg} k={k}: η={:.4} μ={:.4} roots ({lp:.6}, {lm:.6}); measured slopes ({s_front:.6}, {s_rest:.6}); \
             ray loads ({:.6}, {:.6}) vs OSL ({fp:.6}, {fm:.6}); inward variance/layer {var_rate:.6} (t²(1−k²)/k² = {want_rate:.6}), \
             sd/depth {:.3} at depth {}, outside ±5sd {:.1e}",
            model.eta, model.mu, first.front_fz, last.rest_fz, last.rest_sd / last.depth, last.depth, last.outside
        );
        // slopes of the two rays = roots of λ² − μλ − η = 0 (documented η = t²/k, μ = −t(1−k)/k)
        assert!(
            (model.eta - t * t / k).abs() < 1e-12 && (model.mu + t * (1.0 - k) / k).abs() < 1e-12
        );
        assert!(
            (s_front - lp).abs() < 1e-9 && res_front < 1e-9,
            "front slope {s_front} vs {lp}"
        );
        assert!(
            (s_rest - lm).abs() < 1e-6 && res_rest < 1e-6,
            "inward slope {s_rest} vs {lm}"
        );
        // each ray carries the OSL share of the load, at every depth
        for r in &rays {
            assert!(
                (r.front_fz - fp).abs() < 1e-12,
                "front carries {}",
                r.front_fz
            );
            assert!(
                (r.rest_fz - fm).abs() < 1e-11,
                "inward ray carries {}",
                r.rest_fz
            );
        }
        // two rays only: the inward ray is a single peak whose width grows diffusively (sd ∝ √depth,
        // so relative to the rays' separation it vanishes), with nothing outside it
        assert!(
            (var_rate - want_rate).abs() < 1e-8 * want_rate,
            "variance rate {var_rate}"
        );
        assert!(
            last.rest_sd < 0.1 * last.depth * (lp - lm),
            "inward ray too wide"
        );
        for r in &rays {
            assert!(
                r.outside < 1e-4,
                "{:e} of the inward load outside ±5 sd",
                r.outside
            );
        }
    }
    // the measurement can fail: Trollope's own inward ray moves at −tan θ, not −tan θ/k
    let (theta_deg, k) = (30.0, 0.5);
    let o = run_out(
        json!({"kind": "slab", "width": 701, "layers": 200, "sides": "walls"}),
        trollope("trollope", theta_deg, k),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 100.0, "layer": 0, "fz": 1.0}]}),
        &[50, 100, 150],
        &[],
    );
    let x0 = slab_grain(701, 0, theta_deg * DEG, 100.0);
    let rest: Vec<(f64, f64)> = [50, 100, 150]
        .iter()
        .map(|&n| {
            let r = two_rays(profile_at(&o, n), 0.0, x0);
            (r.depth, r.rest_x)
        })
        .collect();
    let (slope, _, _) = fit_line(&rest);
    let (_, lm) = OslModel::trollope_rectified(theta_deg * DEG, k).slopes();
    assert!((slope + (theta_deg * DEG).tan()).abs() < 1e-9 && (slope - lm).abs() > 0.5);
}

// ---------------------------------------------------------------------------------------------
// Wedges

/// Relative L1 error of the base σzz (ρg = 1) against `theory(x, h)`.
fn l1_error(o: &Outcome, theory: &dyn Fn(f64, f64) -> f64) -> f64 {
    let rho_g = 1.0 / o.column_spacing;
    let h = o.layers as f64;
    let b = &o.base;
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..b.x.len() {
        let th = theory(b.x[i], h);
        num += (b.sigma_zz[i] / rho_g - th).abs();
        den += th.abs();
    }
    num / den
}

#[test]
fn trollope_wedge_converges_to_the_closed_form_with_a_v_shaped_dip() {
    let chi = 3f64.sqrt();
    for (theta_deg, k) in [(30.0, 0.4), (30.0, 0.8), (40.0, 0.2)] {
        let theta = theta_deg * DEG;
        let t = theta.tan();
        let m = TrollopeModel { theta, k };
        let theory = |x: f64, h: f64| rule_kit::trollope_wedge_szz(&m, chi, 1.0, x, h).unwrap();
        let mut errs = Vec::new();
        for layers in [50, 100, 200, 400, 800] {
            let o = run(
                wedge(layers, chi),
                trollope("trollope", theta_deg, k),
                json!({}),
            );
            errs.push((layers, l1_error(&o, &theory)));
            if layers == 400 {
                // V-shaped dip: σzz grows linearly from the centre to |x| = T h with slope
                // (1−k)/[T(1+k)], measured on the lattice by a fit over |x| < 0.8 T h
                let b = &o.base;
                let rho_g = 1.0 / o.column_spacing;
                let h = layers as f64;
                let pts: Vec<(f64, f64)> = (0..b.x.len())
                    .filter(|&i| b.x[i] > 0.0 && b.x[i] < 0.8 * t * h)
                    .map(|i| (b.x[i], b.sigma_zz[i] / rho_g))
                    .collect();
                let (slope, _, _) = fit_line(&pts);
                let want = (1.0 - k) / (t * (1.0 + k));
                let centre = b.sigma_zz[site(&b.x, 0.0).unwrap()] / rho_g;
                let peak = theory(t * h, h);
                println!(
                    "Trollope wedge θ={theta_deg} k={k} h={layers}: dip slope {slope:.5} (closed form {want:.5}), centre {centre:.3} vs peak {peak:.3}"
                );
                assert!(
                    (slope - want).abs() < 0.01 * want,
                    "dip slope {slope} vs {want}"
                );
                assert!(
                    centre < peak * (1.0 - 0.5 * (1.0 - k)),
                    "no dip: {centre} vs {peak}"
                );
            }
        }
        let rate = (errs[0].1 / errs[4].1).ln() / 16f64.ln();
        println!("Trollope wedge θ={theta_deg} k={k}: L1 errors {errs:?}, rate {rate:.3}");
        for w in errs.windows(2) {
            assert!(w[1].1 < w[0].1, "error must fall with depth: {errs:?}");
        }
        assert!(rate > 0.95, "rate {rate}");
        // error × depth stays bounded (≈ 1/3 at θ = 30°): O(1) grains' worth at the surface
        assert!(errs[4].1 * 800.0 < 1.2, "{errs:?}");
    }
}

#[test]
fn rectified_wedge_converges_to_its_osl_solution() {
    let chi = 3f64.sqrt();
    for (theta_deg, k) in [(30.0, 0.4), (30.0, 0.8), (40.0, 0.3)] {
        let theta = theta_deg * DEG;
        let model = OslModel::trollope_rectified(theta, k);
        let theory = |x: f64, h: f64| {
            continuum::wedge_stress(&model, CConstruction::Poured, chi, 1.0, x, h)
                .unwrap()
                .szz
        };
        let mut errs = Vec::new();
        for layers in [50, 100, 200, 400, 800] {
            let o = run(
                wedge(layers, chi),
                trollope("trollope_rectified", theta_deg, k),
                json!({}),
            );
            errs.push((layers, l1_error(&o, &theory)));
            let (ex, ez) = conservation_error(&o);
            assert!(ex < 1e-12 && ez < 1e-12);
        }
        let rate = (errs[0].1 / errs[4].1).ln() / 16f64.ln();
        println!("rectified wedge θ={theta_deg} k={k}: L1 errors {errs:?}, rate {rate:.3}");
        for w in errs.windows(2) {
            assert!(w[1].1 < w[0].1, "error must fall with depth: {errs:?}");
        }
        assert!(rate > 0.4, "rate {rate}");
    }
}
