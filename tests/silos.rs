//! Silos: frictional walls against Janssen's law and the OSL model's reflected characteristics,
//! silos filled from a point and by sieving (with a heap), the coarse-grained field and the
//! Coulomb verdict in silos. docs/silos.md.

mod common;

use forcelattice::comparison::janssen::JanssenComparison;
use forcelattice::engine::{propagate, Outcome};
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};

fn silo(width: usize, layers: usize, extra: Value, rule: Value) -> Valid {
    let mut lattice = json!({"kind": "slab", "width": width, "layers": layers, "sides": "walls"});
    if let (Some(l), Some(e)) = (lattice.as_object_mut(), extra.as_object()) {
        for (k, v) in e {
            l.insert(k.clone(), v.clone());
        }
    }
    common::valid(lattice, rule, json!({"grain_weight": 1}))
}

fn run(sc: &Valid) -> (Outcome, ResultDoc) {
    let out = propagate(sc).expect("propagates");
    let doc = ResultDoc::new(sc, &out, 0.0, 1);
    (out, doc)
}

fn janssen(doc: &ResultDoc) -> &JanssenComparison {
    doc.comparison
        .as_ref()
        .and_then(|c| c.janssen.as_ref())
        .expect("a silo with frictional walls gets comparison.janssen")
}

fn symmetric() -> Value {
    json!({"kind": "symmetric", "theta_deg": 30})
}

fn three_neighbour() -> Value {
    json!({"kind": "three_neighbour", "theta_deg": 30, "alpha": 0.5})
}

/// Deep in the silo (8 decay lengths and more) the mean vertical stress saturates below
/// Janssen's ρgW/(2Kμw), K = η, by a boundary layer of the wall grains whose share falls as
/// 1/width: within 0.7 % at 160 grains, and halving when the width doubles.
#[test]
fn saturation_matches_janssen_up_to_a_wall_boundary_layer() {
    for rule in [symmetric(), three_neighbour()] {
        let mut diffs = Vec::new();
        for width in [80usize, 160] {
            let sc = silo(
                width,
                70 * width,
                json!({"wall_friction_deg": 20}),
                rule.clone(),
            );
            let (_, doc) = run(&sc);
            let j = janssen(&doc);
            assert!(j.saturated, "{rule} {width}: not saturated");
            println!(
                "{} width {width}: base mean {:.6}, saturation diff {:+.4} %, K measured {:.6}",
                rule["kind"],
                j.measured_mean.last().unwrap(),
                100.0 * j.saturation_diff,
                j.k_measured
            );
            diffs.push(j.saturation_diff);
        }
        assert!(diffs[1].abs() < 0.007, "{rule}: {diffs:?}");
        assert!(diffs.iter().all(|d| *d < 0.0), "{rule}: below Janssen");
        let ratio = diffs[0] / diffs[1];
        assert!(
            (1.8..2.2).contains(&ratio),
            "{rule}: 1/width scaling, {ratio}"
        );
    }
}

/// Base + walls carry the whole weight to 1e-12 in every kind of silo, and every wall takes its
/// force at the wall friction angle: fz/|fx| = tan φw for each wall's total.
#[test]
fn silos_conserve_and_walls_carry_their_force_at_the_friction_angle() {
    let heap = json!({"surface_slope": 1.7320508075688772});
    let cases = [
        (symmetric(), json!({"wall_friction_deg": 20})),
        (three_neighbour(), json!({"wall_friction_deg": 35})),
        (
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            json!({"wall_friction_deg": 25}),
        ),
        (
            json!({"kind": "fpa", "repose_deg": 30}),
            json!({"wall_friction_deg": 20, "construction": "poured", "heap": heap}),
        ),
        (
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            json!({"wall_friction_deg": 10, "construction": "sieved", "heap": {"surface_slope": 1.2}}),
        ),
        (symmetric(), json!({"wall_friction_deg": 0})),
    ];
    for (rule, extra) in cases {
        let sc = silo(41, 500, extra.clone(), rule.clone());
        let (out, doc) = run(&sc);
        assert!(doc.conservation.relative < 1e-12, "{rule} {extra}");
        let w = out.walls.expect("walls");
        let tan = w.wall_friction_tan.expect("frictional walls");
        for f in [w.left, w.right] {
            assert!(f.fx.abs() > 0.0, "{rule} {extra}: the wall is touched");
            assert!(
                (f.fz - tan * f.fx.abs()).abs() <= 1e-12 * f.fx.abs(),
                "{rule} {extra}: {} vs {}",
                f.fz,
                tan * f.fx.abs()
            );
        }
        assert!(
            w.left.fx < 0.0 && w.right.fx > 0.0,
            "walls are pushed outward"
        );
        if extra["wall_friction_deg"] == 0 {
            // smooth walls carry no weight: the base takes it all
            assert_eq!(w.left.fz, 0.0);
            assert!((out.base.total()[1] - out.total_load.fz).abs() < 1e-12 * out.total_load.fz);
        }
    }
}

/// The approach to saturation: the lattice follows the OSL model's characteristics reflected at
/// the walls (a staircase of wall-to-wall crossings) within 1 % of saturation at every depth,
/// while Janssen's exponential misses it by more than 5 % (φw = 50°, where the reflection
/// coefficient 0.18 makes the difference large).
#[test]
fn approach_follows_the_reflected_characteristics_not_janssens_exponential() {
    let sc = Scenario::load(std::path::Path::new("scenarios/silo_janssen.json"), &[])
        .and_then(Scenario::validate)
        .expect("bundled scenario");
    let (_, doc) = run(&sc);
    let j = janssen(&doc);
    let h = j.max_hyperbolic_diff.expect("sieved: hyperbolic model");
    println!(
        "max |lattice - reflected characteristics| {:.4} %, max |lattice - Janssen| {:.4} %",
        100.0 * h,
        100.0 * j.max_janssen_diff
    );
    assert!(h < 0.01, "{h}");
    assert!(j.max_janssen_diff > 0.05, "{}", j.max_janssen_diff);
    // at shallow depths the lattice carries more than Janssen says (rays reach the walls late)
    let shallow = j.depths.iter().position(|&z| z >= 100.0).unwrap();
    assert!(j.janssen_diff[shallow] > 0.03, "{:?}", j.janssen_diff);
}

/// Without wall_friction_deg the walls are today's rigid walls: the base and the walls of a
/// slab with "construction": "sieved" spelt out are the bits of the plain slab.
#[test]
fn absent_wall_friction_keeps_rigid_walls_bit_for_bit() {
    for rule in [symmetric(), three_neighbour()] {
        let plain = silo(40, 400, json!({}), rule.clone());
        let spelt = silo(40, 400, json!({"construction": "sieved"}), rule.clone());
        let (a, b) = (propagate(&plain).unwrap(), propagate(&spelt).unwrap());
        assert_eq!(a.base.force_z, b.base.force_z);
        assert_eq!(a.base.force_x, b.base.force_x);
        assert_eq!(a.walls, b.walls);
        assert!(a.walls.unwrap().wall_friction_tan.is_none());
    }
}

/// Filled from a point, the FPA silo has less vertical stress at the centre of its base than at
/// its walls (Munch-Andersen & Nielsen's observation), close to the deep OSL state of a poured
/// fill; filled by sieving, the centre carries at least as much as the walls. Both fills get a
/// coarse-grained field whose OSL fit is exact away from the walls, and a Coulomb verdict.
#[test]
fn poured_silo_has_less_stress_at_the_centre_than_at_the_walls() {
    let load = |name: &str| {
        Scenario::load(std::path::Path::new(&format!("scenarios/{name}.json")), &[])
            .and_then(Scenario::validate)
            .expect("bundled scenario")
    };
    let (_, poured) = run(&load("silo_poured"));
    let (_, sieved) = run(&load("silo_sieved"));
    let (p, s) = (janssen(&poured), janssen(&sieved));
    println!(
        "poured centre/edge {:.4} (deep OSL {:.4}); sieved {:.4} (deep OSL {:.4})",
        p.centre / p.edge,
        p.deep_centre / p.deep_edge,
        s.centre / s.edge,
        s.deep_centre / s.deep_edge
    );
    assert!(p.centre / p.edge < 0.85);
    assert!((p.centre / p.edge - p.deep_centre / p.deep_edge).abs() < 0.05);
    assert!(p.deep_mean_diff.abs() < 0.01, "{}", p.deep_mean_diff);
    assert!(s.centre / s.edge >= 1.0);
    for doc in [&poured, &sieved] {
        let fit = doc
            .comparison
            .as_ref()
            .and_then(|c| c.osl_fit.as_ref())
            .expect("an OSL fit of the silo's field");
        assert!(fit.bins_excluded > 0, "the wall bins are left out");
        let th = doc.theory.as_ref().unwrap().osl.as_ref().unwrap();
        let (eta, mu) = (fit.eta.expect("eta"), fit.mu.expect("mu"));
        assert!((eta - th.eta).abs() < 1e-9 && (mu - th.mu).abs() < 1e-9);
        let c = doc.coulomb.as_ref().expect("a Coulomb verdict");
        assert!(c.counted_bins > 0 && c.admissible == Some(true));
    }
}

/// Scalar and row-force rules, periodic sides and too steep a wall friction are refused with a
/// message that says why.
#[test]
fn silo_keys_are_refused_where_they_mean_nothing() {
    let try_ = |lattice: Value, rule: Value| {
        common::scenario(lattice, rule, json!({"grain_weight": 1}))
            .validate()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    let walls = |extra: Value| {
        let mut l = json!({"kind": "slab", "width": 20, "layers": 50, "sides": "walls"});
        for (k, v) in extra.as_object().unwrap() {
            l[k] = v.clone();
        }
        l
    };
    let e = try_(
        walls(json!({"wall_friction_deg": 20})),
        json!({"kind": "q_model", "neighbours": 2, "q": 0.3}),
    );
    assert!(e.contains("scalar"), "{e}");
    let e = try_(
        walls(json!({"wall_friction_deg": 20})),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
    );
    assert!(e.contains("row force"), "{e}");
    let e = try_(
        json!({"kind": "slab", "width": 20, "layers": 50, "wall_friction_deg": 20}),
        symmetric(),
    );
    assert!(e.contains("sides = \"walls\""), "{e}");
    let e = try_(walls(json!({"wall_friction_deg": 61})), symmetric());
    assert!(e.contains("at most 60.0000"), "{e}");
    let e = try_(walls(json!({"heap": {"surface_slope": 0.2}})), symmetric());
    assert!(e.contains("heap"), "{e}");
}

/// A mirror-symmetric rule poured is the same silo as sieved: the two halves joined at the
/// centreline carry what the one lattice does (to rounding).
#[test]
fn poured_symmetric_silo_equals_the_sieved_one() {
    for extra in [
        json!({"wall_friction_deg": 25}),
        json!({"wall_friction_deg": 25, "heap": {"surface_slope": 1.0}}),
        json!({}),
    ] {
        let mut poured = extra.clone();
        poured["construction"] = json!("poured");
        let a = propagate(&silo(41, 300, extra.clone(), symmetric())).unwrap();
        let b = propagate(&silo(41, 300, poured, symmetric())).unwrap();
        let scale = a.base.force_z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert_eq!(a.base.x.len(), b.base.x.len(), "{extra}");
        for (u, v) in a.base.force_z.iter().zip(&b.base.force_z) {
            assert!((u - v).abs() < 1e-12 * scale, "{extra}: {u} vs {v}");
        }
        let (wa, wb) = (a.walls.unwrap(), b.walls.unwrap());
        assert!(
            (wa.left.fz - wb.left.fz).abs() < 1e-12 * scale * 300.0,
            "{extra}"
        );
        assert!(
            (wa.right.fx - wb.right.fx).abs() < 1e-12 * scale * 300.0,
            "{extra}"
        );
    }
}

/// The poured fill's profile at every depth from the reflected characteristics traced in its
/// right half (μ mirrored at the axis, reflected there with σxz = 0): the lattice, averaged over
/// its site ripple's period (3 sites for FPA at repose 30°: tan θR is a quarter of the spacing),
/// follows it at each recorded depth and at the base, also above saturation where the deep
/// state is still far off.
#[test]
fn poured_silo_follows_the_characteristics_reflected_on_the_axis() {
    use forcelattice::continuum::janssen::Silo;
    let sc = Scenario::load(std::path::Path::new("scenarios/silo_poured.json"), &[])
        .and_then(Scenario::validate)
        .expect("bundled scenario");
    let (out, doc) = run(&sc);
    let j = doc
        .theory
        .as_ref()
        .and_then(|t| t.janssen.as_ref())
        .expect("theory.janssen");
    assert_eq!(j.construction, "poured");
    let silo = Silo {
        eta: j.k,
        mu: j.mu,
        mu_w: j.mu_w,
        width: j.width,
        rho_g: j.rho_g,
        heap_chi: Some(0.5 * j.width / j.fill_level),
        poured: true,
    };
    let l1_in_bins = |l: &[f64], p: &[f64], m: usize| {
        let n = l.len() / m * m;
        let d: f64 = (0..n)
            .step_by(m)
            .map(|i| (l[i..i + m].iter().sum::<f64>() - p[i..i + m].iter().sum::<f64>()).abs())
            .sum();
        d / p[..n].iter().sum::<f64>()
    };
    let mut layers: Vec<(usize, &[f64], &[f64])> = out
        .profiles
        .iter()
        .map(|p| (p.layer, &p.x[..], &p.sigma_zz[..]))
        .collect();
    layers.push((out.layers, &out.base.x[..], &out.base.sigma_zz[..]));
    let mut last = f64::INFINITY;
    for (layer, x, l) in layers {
        let z = layer as f64;
        let theory: Vec<f64> = x.iter().map(|&x| silo.stress(x, z).0).collect();
        let deep: Vec<f64> = x.iter().map(|&x| silo.deep_szz(x, true)).collect();
        let (site, binned) = (l1_in_bins(l, &theory, 1), l1_in_bins(l, &theory, 3));
        let against_deep = l1_in_bins(l, &deep, 3);
        println!(
            "depth {layer}: L1 site-wise {:.2} %, over 3 sites {:.2} % (deep state {:.2} %)",
            100.0 * site,
            100.0 * binned,
            100.0 * against_deep
        );
        // measured 2.29, 1.67, 1.13, 0.76, 0.57 % at depths 100, 200, 400, 800, 2500
        assert!(binned < 0.025, "depth {layer}: {binned}");
        assert!(binned < last, "depth {layer}: {binned} not below {last}");
        if layer <= 800 {
            assert!(binned < 0.25 * against_deep, "depth {layer}: {binned}");
        }
        assert!(
            site > 3.0 * binned,
            "depth {layer}: the site ripple is gone?"
        );
        last = binned;
    }
    let c = janssen(&doc);
    let by = |m: usize| c.base_l1_in_bins[m - 1].l1_rel;
    assert_eq!(c.base_l1_in_bins.len(), 8);
    assert!((by(3) - l1_in_bins(&out.base.sigma_zz, &silo_base(&silo, &out), 3)).abs() < 1e-12);
    assert!(by(3) < 0.25 * by(1) && by(6) < 0.25 * by(1));
    let summary = doc.summary();
    assert!(
        summary.contains("over bins of") && summary.contains("site ripple"),
        "{summary}"
    );
}

fn silo_base(silo: &forcelattice::continuum::janssen::Silo, out: &Outcome) -> Vec<f64> {
    let z = out.layers as f64;
    out.base.x.iter().map(|&x| silo.stress(x, z).0).collect()
}
