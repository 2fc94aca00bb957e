//! Trollope's rules: force balance on every grain and of the whole wedge, unbalanced rows
//! reported, the rectified rule's mirror symmetry, and scenario validation. (Split from
//! tests/trollope.rs.)

mod common;
use common::trollope::*;
use common::*;
use forcelattice::engine::{propagate, Outcome};
use forcelattice::report::ResultDoc;
use serde_json::{json, Value};

// ---------------------------------------------------------------------------------------------
// Force balance on every grain, and unbalanced rows

/// Worst force imbalance over every grain of a wedge run with profiles at every layer and row
/// forces at every layer, rebuilt from those outputs alone (a test-only check, nothing in the
/// engine): the diagonal forces a grain receives are its site's profile entry, those it sends are
/// the diagonal parts of the entries at x ± t one layer down, the row forces come from
/// `row_forces`. Returns max over grains of |residual| / (largest force on that grain).
fn worst_grain_imbalance(
    o: &Outcome,
    theta: f64,
    weight: f64,
    loads: &[(usize, f64, [f64; 2])],
) -> f64 {
    let (s, c, t) = (theta.sin(), theta.cos(), theta.tan());
    let mut worst: f64 = 0.0;
    let mut grains = 0usize;
    for n in 0..o.layers {
        let rf = rows_at(o, n);
        let below = profile_at(o, n + 1);
        let r_at = |x: f64| site(&rf.x, x).map(|i| rf.r[i]).unwrap_or(0.0);
        for (j, &x) in rf.x.iter().enumerate() {
            let f_in = if n == 0 {
                [0.0, 0.0]
            } else {
                let p = profile_at(o, n);
                let i = site(&p.x, x).expect("profile site for every grain");
                [p.force_x[i], p.force_z[i]]
            };
            let mut ext = [0.0, weight];
            for &(l, lx, f) in loads {
                if l == n && (lx - x).abs() < 1e-6 {
                    ext = [ext[0] + f[0], ext[1] + f[1]];
                }
            }
            let ir = site(&below.x, x + t).expect("down-right neighbour");
            let il = site(&below.x, x - t).expect("down-left neighbour");
            let (d, _) = diagonals([below.force_x[ir], below.force_z[ir]], theta);
            let (_, l) = diagonals([below.force_x[il], below.force_z[il]], theta);
            let dx = 2.0 * t;
            let row = if x.abs() < 1e-6 {
                r_at(-dx) - r_at(dx) // pushed from both sides, passes nothing on
            } else if x > 0.0 {
                rf.r[j] - r_at(x + dx) // reaction of its push inward, push from outside
            } else {
                r_at(x - dx) - rf.r[j]
            };
            let res = [
                f_in[0] + ext[0] + row - d * s + l * s,
                f_in[1] + ext[1] - d * c - l * c,
            ];
            let scale = [
                f_in[0].hypot(f_in[1]),
                ext[1].abs(),
                d.abs(),
                l.abs(),
                rf.r[j].abs(),
            ]
            .into_iter()
            .fold(1e-300, f64::max);
            worst = worst.max(res[0].hypot(res[1]) / scale);
            grains += 1;
        }
    }
    assert!(
        grains as f64 >= o.grains - 0.5,
        "checked {grains} of {} grains",
        o.grains
    );
    worst
}

fn balance_run(rule: Value, layers: usize, load: Value) -> Outcome {
    run_out(
        wedge(layers, 1.6),
        rule,
        load,
        &all_layers(1, layers - 1),
        &all_layers(0, layers - 1),
    )
}

#[test]
fn every_grain_and_the_whole_wedge_balance() {
    let layers = 120;
    for kind in ["trollope", "trollope_rectified"] {
        for (theta_deg, k) in [(30.0, 0.4), (45.0, 0.7)] {
            let theta = theta_deg * DEG;
            let rule = trollope(kind, theta_deg, k);
            // weight only: symmetric, every row balances at the centreline
            let o = balance_run(rule.clone(), layers, json!({}));
            let worst = worst_grain_imbalance(&o, theta, 1.0, &[]);
            let (ex, ez) = conservation_error(&o);
            println!("{kind} θ={theta_deg} k={k}: worst grain imbalance {worst:.1e}, global ({ex:.1e}, {ez:.1e})");
            assert!(
                worst < 1e-12,
                "{kind}: a grain is out of balance by {worst:e}"
            );
            assert!(ex < 1e-12 && ez < 1e-12);
            let rb = o.row_balance.expect("row balance reported");
            assert_eq!(rb.unbalanced_rows, 0, "{rb:?}");
            // the row force starts at the free surface (the outermost grain receives none and
            // passes on its own push) and grows toward the centreline, mirror-symmetrically
            let rf = rows_at(&o, layers - 1);
            let m = rf.r.len();
            let beta = (1.0 - k) * theta.tan() / (1.0 + k);
            assert!(
                rf.r[0] > 0.0 && rf.r[0] < 2.0 * beta,
                "outermost row force {}",
                rf.r[0]
            );
            if kind == "trollope" {
                assert!(
                    (rf.r[m - 1] - beta).abs() < 1e-12,
                    "Trollope: outermost push is βw"
                );
            }
            for i in m / 2..m - 1 {
                assert!(
                    rf.r[i] >= rf.r[i + 1],
                    "{kind}: row force grows toward the centre"
                );
                assert!((rf.r[i] - rf.r[m - 1 - i]).abs() < 1e-12 * rf.r[m / 2]);
            }
            assert!(rf.r[m / 2] > 10.0 * rf.r[m - 1]);
            // an off-centre extra weight (and one through the contacts): per-grain balance holds
            let l0 = 30;
            let x = 8.0 * theta.tan(); // even multiple of t: a grain of an even layer
            let load = json!({"grain_weight": 1.0, "point_loads": [
                {"x": x, "layer": l0, "fz": 3.0, "fx": 0.5},
                {"x": -x, "layer": l0 + 2, "fz": 1.0, "via": "contacts"}]});
            let o = balance_run(rule, layers, load);
            let loads = [(l0, x, [0.5, 3.0]), (l0 + 2, -x, [0.0, 1.0])];
            let worst = worst_grain_imbalance(&o, theta, 1.0, &loads);
            let (ex, ez) = conservation_error(&o);
            assert!(worst < 1e-12, "{kind} asymmetric load: imbalance {worst:e}");
            assert!(ex < 1e-12 && ez < 1e-12);
            assert!(o.row_balance.unwrap().unbalanced_rows > 0);
        }
    }
}

#[test]
fn an_unbalanced_row_is_reported_never_absorbed_silently() {
    let (theta_deg, k) = (30.0, 0.4);
    let theta = theta_deg * DEG;
    let t = theta.tan();
    let beta = (1.0 - k) * t / (1.0 + k);
    let (l0, dw) = (40, 2.0);
    let x = 6.0 * t; // layer l0 is even: its grains sit at even multiples of t
    for via in ["weight", "contacts"] {
        let load = json!({"point_loads": [{"x": x, "layer": l0, "fz": dw, "via": via}]});
        let v = json!({"name": "unbalanced", "lattice": wedge(100, 1.6),
                       "rule": trollope("trollope", theta_deg, k), "load": load});
        let sc = forcelattice::scenario::Scenario::from_value(v, "test")
            .unwrap()
            .validate()
            .unwrap();
        let o = propagate(&sc).unwrap();
        let rb = o.row_balance.expect("reported");
        let summary = ResultDoc::new(&sc, &o, 0.0, 1).summary();
        let json = serde_json::to_value(ResultDoc::new(&sc, &o, 0.0, 1)).unwrap();
        if via == "weight" {
            // Trollope's row pushes depend on the grain's own load only: exactly the loaded row
            // is unbalanced, by the extra weight's row share β δw
            assert_eq!(rb.unbalanced_rows, 1, "{rb:?}");
            assert_eq!(rb.first_layer, Some(l0));
            assert!((rb.max_mismatch - beta * dw).abs() < 1e-12, "{rb:?}");
            assert!(
                summary.contains("warning: 1 rows with unbalanced horizontal forces"),
                "{summary}"
            );
            assert_eq!(json["row_balance"]["unbalanced_rows"], 1);
        } else {
            // pushes through the contacts are carried straight on: no row force, nothing unbalanced
            assert_eq!(rb.unbalanced_rows, 0, "{rb:?}");
            assert!(!summary.contains("warning"), "{summary}");
        }
        let (ex, ez) = conservation_error(&o);
        assert!(ex < 1e-12 && ez < 1e-12);
    }
    // the rectified rule's row forces depend on the incident forces: the rows in which the
    // asymmetric response crosses the centreline (its inward ray, slope −t/k) are unbalanced
    let o = run(
        wedge(100, 1.6),
        trollope("trollope_rectified", theta_deg, k),
        json!({"point_loads": [{"x": x, "layer": l0, "fz": dw}]}),
    );
    let rb = o.row_balance.unwrap();
    println!("rectified, off-centre extra weight: {rb:?}");
    assert!(
        rb.unbalanced_rows >= 2 && rb.first_layer == Some(l0),
        "{rb:?}"
    );
    assert!(rb.max_mismatch > 0.1 * beta * dw, "{rb:?}");
}

#[test]
fn rectified_rule_half_domain_mirror_symmetry_conservation_and_k_1() {
    let rule = trollope("trollope_rectified", 30.0, 0.35);
    for lattice in [wedge(121, 1.4), wedge(80, 2.5)] {
        for load in [
            json!({"grain_weight": 1.0, "overload": 0.5}),
            json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 3, "fz": 1.0}]}),
        ] {
            let full = run(lattice.clone(), rule.clone(), load.clone());
            let mut hl = lattice.clone();
            hl["symmetry"] = json!("half");
            let half = run(hl, rule.clone(), load.clone());
            let b = &full.base;
            let scale = b.sigma_zz.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let m = b.x.len();
            assert_eq!(m, half.base.x.len());
            for i in 0..m {
                let j = m - 1 - i;
                assert!((b.sigma_zz[i] - half.base.sigma_zz[i]).abs() < 1e-12 * scale);
                assert!((b.sigma_xz[i] - half.base.sigma_xz[i]).abs() < 1e-12 * scale);
                assert!(
                    (b.sigma_zz[i] - b.sigma_zz[j]).abs() < 1e-12 * scale,
                    "mirror"
                );
                assert!(
                    (b.sigma_xz[i] + b.sigma_xz[j]).abs() < 1e-12 * scale,
                    "mirror"
                );
            }
            assert_eq!(full.row_balance.unwrap().unbalanced_rows, 0);
        }
    }
    // conservation with horizontal loads, on walled slabs and wedges
    for lattice in [
        json!({"kind": "slab", "width": 64, "layers": 300, "sides": "walls"}),
        wedge(200, 2.5),
    ] {
        for load in [
            json!({"grain_weight": 1.0}),
            json!({"grain_weight": 0.7, "overload": 2.5, "point_loads": [{"x": 3.0, "layer": 5, "fz": 40.0, "fx": -7.0}]}),
        ] {
            let o = run(lattice.clone(), rule.clone(), load.clone());
            let (ex, ez) = conservation_error(&o);
            assert!(
                ex < 1e-12 && ez < 1e-12,
                "{lattice} {load}: ({ex:e}, {ez:e})"
            );
        }
    }
    // k = 1 is the symmetric rule
    for lattice in [
        wedge(90, 1.5),
        json!({"kind": "slab", "width": 51, "layers": 80, "sides": "walls"}),
    ] {
        let load = json!({"grain_weight": 1.0, "point_loads": [{"x": 2.0, "layer": 4, "fz": 3.0, "fx": 1.0}]});
        let a = response(
            trollope("trollope_rectified", 35.0, 1.0),
            lattice.clone(),
            load.clone(),
        );
        let b = response(
            json!({"kind": "symmetric", "theta_deg": 35}),
            lattice.clone(),
            load,
        );
        assert!(max_diff(&a, &b) < 1e-12 * a.total_load.fz, "{lattice}");
    }
}

#[test]
fn trollope_scenarios_validate_and_bad_ones_are_refused() {
    use forcelattice::scenario::Scenario;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for f in [
        "trollope_wedge.json",
        "trollope_rectified_wedge.json",
        "response_trollope.json",
        "response_trollope_rectified.json",
        "response_trollope_contacts.json",
    ] {
        Scenario::load(&dir.join(f), &[])
            .unwrap()
            .validate()
            .unwrap_or_else(|e| panic!("{f}: {e}"));
    }
    let bad = |lattice: Value, rule: Value, output: Value| {
        let v = json!({"lattice": lattice, "rule": rule, "output": output});
        Scenario::from_value(v, "t")
            .unwrap()
            .validate()
            .unwrap_err()
            .to_string()
    };
    let r = trollope("trollope_rectified", 30.0, 0.5);
    let e = bad(
        json!({"kind": "wedge", "layers": 9, "surface_slope": 2.0}),
        r.clone(),
        json!({}),
    );
    assert!(e.contains("poured"), "{e}");
    let e = bad(
        json!({"kind": "slab", "width": 9, "layers": 9}),
        r.clone(),
        json!({}),
    );
    assert!(e.contains("walls"), "{e}");
    let e = bad(
        json!({"kind": "slab", "width": 9, "layers": 9, "sides": "walls"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"row_forces": [0]}),
    );
    assert!(e.contains("row forces exist only"), "{e}");
    let e = bad(
        json!({"kind": "slab", "width": 9, "layers": 9, "sides": "walls"}),
        r,
        json!({"row_forces": [9]}),
    );
    assert!(e.contains("output.row_forces"), "{e}");
    let v = json!({"lattice": {"kind": "slab", "width": 9, "layers": 9, "sides": "walls"},
                   "rule": {"kind": "trollope", "theta_deg": 30, "k": 0.5},
                   "load": {"point_loads": [{"x": 0, "layer": 1, "fz": 1, "via": "pushes"}]}});
    let e = Scenario::from_value(v, "t").unwrap_err().to_string();
    assert!(e.contains("via"), "{e}");
}
