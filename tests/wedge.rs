//! Wedges: the sieved pile against its closed form, the poured pile's dip, and symmetry.

mod common;
use common::*;
use serde_json::json;

/// docs/physics.md closed form for the symmetric rule (ρg = 1): σzz(x, h).
fn sieved_closed_form(chi: f64, c0: f64, h: f64, x: f64) -> f64 {
    let ax = x.abs();
    if ax <= c0 * h {
        chi * h / (chi + c0)
    } else if ax <= chi * h {
        chi * (chi * h - ax) / (chi * chi - c0 * c0)
    } else {
        0.0
    }
}

struct Errors {
    l1: f64,
    max_away_from_kinks: f64,
}

fn sieved_errors(layers: usize, theta: f64, chi: f64) -> Errors {
    let o = run(
        json!({"kind": "wedge", "layers": layers, "surface_slope": chi, "construction": "sieved"}),
        json!({"kind": "symmetric", "theta_deg": theta}),
        json!({"grain_weight": 1.0}),
    );
    let c0 = theta.to_radians().tan();
    let rho_g = 1.0 / o.column_spacing; // weight per unit area
    let h = layers as f64;
    let b = &o.base;
    let (mut num, mut den, mut max_rel) = (0.0, 0.0, 0.0f64);
    for i in 0..b.x.len() {
        let x = b.x[i];
        let lattice = b.sigma_zz[i] / rho_g;
        let theory = sieved_closed_form(chi, c0, h, x);
        num += (lattice - theory).abs();
        den += theory.abs();
        let away = (x.abs() - c0 * h).abs() > 0.05 * h && x.abs() < 0.9 * chi * h;
        if away {
            max_rel = max_rel.max((lattice - theory).abs() / theory);
        }
    }
    Errors {
        l1: num / den,
        max_away_from_kinks: max_rel,
    }
}

#[test]
fn sieved_wedge_converges_to_the_closed_form() {
    let chi = 3f64.sqrt();
    let mut prev = f64::INFINITY;
    let mut errs = Vec::new();
    for layers in [50, 100, 200, 400] {
        let e = sieved_errors(layers, 30.0, chi);
        errs.push((layers, e.l1));
        assert!(e.l1 < prev, "L1 error must fall with depth: {errs:?}");
        prev = e.l1;
        if layers >= 400 {
            assert!(
                e.max_away_from_kinks < 0.01,
                "{layers} layers: {:.4} relative error away from the kinks",
                e.max_away_from_kinks
            );
        }
    }
    // rate: error ~ depth^-p with p close to 1 (discreteness of the surface and rays)
    let p = (errs[0].1 / errs[3].1).ln() / (8f64).ln();
    assert!(p > 0.7, "convergence rate {p:.3} from {errs:?}");
    println!("sieved wedge L1 errors {errs:?}, rate {p:.3}");
}

fn centre_and_max(o: &forcelattice::engine::Outcome) -> (f64, f64) {
    let b = &o.base;
    let h = o.layers as f64;
    // average σzz over |x| < 0.03 h (centre) vs the maximum of a smoothed profile
    let mean_in = |lo: f64, hi: f64| {
        let v: Vec<f64> = (0..b.x.len())
            .filter(|&i| b.x[i].abs() >= lo && b.x[i].abs() < hi)
            .map(|i| b.sigma_zz[i])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let centre = mean_in(0.0, 0.03 * h);
    let mut best: f64 = 0.0;
    for k in 0..40 {
        let lo = k as f64 * 0.03 * h;
        best = best.max(mean_in(lo, lo + 0.03 * h));
    }
    (centre, best)
}

#[test]
fn poured_wedge_has_a_central_dip_and_sieved_does_not() {
    let chi = 3f64.sqrt();
    let rule = json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15});
    let poured = run(
        json!({"kind": "wedge", "layers": 300, "surface_slope": chi, "construction": "poured"}),
        rule.clone(),
        json!({}),
    );
    let (c, m) = centre_and_max(&poured);
    assert!(c < 0.85 * m, "poured: centre {c} vs max {m}: no dip");
    let sieved = run(
        json!({"kind": "wedge", "layers": 300, "surface_slope": chi, "construction": "sieved"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({}),
    );
    let (c, m) = centre_and_max(&sieved);
    assert!(
        c > 0.99 * m,
        "sieved: centre {c} vs max {m}: unexpected dip"
    );
    // the sieved asymmetric wedge is tilted, not dipped: its maximum is off-centre but it has
    // no minimum at the centre flanked by two maxima
    let tilted = run(
        json!({"kind": "wedge", "layers": 300, "surface_slope": chi, "construction": "sieved"}),
        rule,
        json!({}),
    );
    let b = &tilted.base;
    let left: f64 = (0..b.x.len())
        .filter(|&i| b.x[i] < 0.0)
        .map(|i| b.force_z[i])
        .sum();
    let right: f64 = (0..b.x.len())
        .filter(|&i| b.x[i] > 0.0)
        .map(|i| b.force_z[i])
        .sum();
    assert!(
        (left - right).abs() > 0.01 * (left + right),
        "sieved asymmetric pile should be lopsided"
    );
}

#[test]
fn poured_centreline_footprint_shrinks_with_depth() {
    // Away from |x| < spacing the poured profile is smooth; the centre artefact's share of the base
    // load is bounded by a fixed number of sites, so it shrinks as 1/depth.
    let chi = 3f64.sqrt();
    let mut shares = Vec::new();
    for layers in [100, 200, 400] {
        let o = run(
            json!({"kind": "wedge", "layers": layers, "surface_slope": chi, "construction": "poured"}),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
            json!({}),
        );
        let b = &o.base;
        let band = 2.0 * o.column_spacing;
        let inside: f64 = (0..b.x.len())
            .filter(|&i| b.x[i].abs() < band)
            .map(|i| b.force_z[i])
            .sum();
        shares.push(inside / o.total_load.fz);
    }
    // the band is a fixed number of sites wide: its share of the load falls like 1/depth
    assert!(
        shares[1] < 0.7 * shares[0] && shares[2] < 0.7 * shares[1],
        "{shares:?}"
    );
    assert!(shares[2] < 0.006, "{shares:?}");
}

fn assert_close(a: &[f64], b: &[f64], rel: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = a
        .iter()
        .chain(b)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        // The loads here are O(1): a profile below 1e-30 is rounding noise (e.g. a point load whose
        // rays all ended on the walls), whose digits need not agree.
        .max(1e-30);
    for i in 0..a.len() {
        assert!(
            (a[i] - b[i]).abs() <= rel * scale,
            "{what}[{i}]: {} vs {} (rel {rel:e})",
            a[i],
            b[i]
        );
    }
}

#[test]
fn half_domain_equals_full_domain() {
    let cases = vec![
        (
            json!({"kind": "wedge", "layers": 150, "surface_slope": 2.0, "construction": "poured"}),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        ),
        (
            json!({"kind": "wedge", "layers": 150, "surface_slope": 2.0, "construction": "poured"}),
            json!({"kind": "asymmetric", "theta_left_deg": 20, "theta_right_deg": 35}),
        ),
        (
            json!({"kind": "wedge", "layers": 151, "surface_slope": 2.0, "construction": "sieved"}),
            json!({"kind": "symmetric", "theta_deg": 30}),
        ),
        (
            json!({"kind": "wedge", "layers": 120, "surface_slope": 2.0, "construction": "sieved"}),
            json!({"kind": "three_neighbour", "theta_deg": 40, "alpha": 0.5}),
        ),
        (
            json!({"kind": "wedge", "layers": 120, "surface_slope": 2.0, "construction": "poured"}),
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.3}),
        ),
        (
            json!({"kind": "wedge", "layers": 120, "surface_slope": 2.0, "construction": "sieved"}),
            json!({"kind": "q_model", "neighbours": 3, "q": [0.25, 0.5, 0.25]}),
        ),
        (
            json!({"kind": "slab", "width": 41, "layers": 200, "sides": "walls"}),
            json!({"kind": "symmetric", "theta_deg": 50}),
        ),
        (
            json!({"kind": "slab", "width": 40, "layers": 200, "sides": "walls"}),
            json!({"kind": "trollope", "theta_deg": 30, "k": 1.0}),
        ),
    ];
    for (lattice, rule) in cases {
        for load in [
            json!({"grain_weight": 1.0, "overload": 0.5}),
            json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 3, "fz": 1.0}]}),
        ] {
            let full = run(lattice.clone(), rule.clone(), load.clone());
            let mut half_lattice = lattice.clone();
            half_lattice["symmetry"] = json!("half");
            let half = run(half_lattice, rule.clone(), load.clone());
            let what = format!("{rule} {lattice} {load}");
            assert_close(&full.base.x, &half.base.x, 1e-12, &format!("x {what}"));
            assert_close(
                &full.base.sigma_zz,
                &half.base.sigma_zz,
                1e-12,
                &format!("szz {what}"),
            );
            assert_close(
                &full.base.sigma_xz,
                &half.base.sigma_xz,
                1e-12,
                &format!("sxz {what}"),
            );
            assert!((full.total_load.fz - half.total_load.fz).abs() < 1e-12 * full.total_load.fz);
            if let (Some(a), Some(b)) = (full.walls, half.walls) {
                assert!((a.right.fx - b.right.fx).abs() < 1e-12 * full.total_load.fz);
                assert!((a.right.fz - b.right.fz).abs() < 1e-12 * full.total_load.fz);
            }
            // the half domain visits about half the grains
            assert!(
                half.grain_updates < full.grain_updates * 6 / 10 + 50,
                "{what}"
            );
        }
    }
}

#[test]
fn mirror_symmetric_scenes_give_mirror_symmetric_profiles() {
    let cases = vec![
        (
            json!({"kind": "wedge", "layers": 200, "surface_slope": 2.0, "construction": "poured"}),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        ),
        (
            json!({"kind": "wedge", "layers": 200, "surface_slope": 2.0, "construction": "sieved"}),
            json!({"kind": "symmetric", "theta_deg": 30}),
        ),
        (
            json!({"kind": "wedge", "layers": 200, "surface_slope": 2.0, "construction": "poured"}),
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.5}),
        ),
        (
            json!({"kind": "slab", "width": 51, "layers": 300, "sides": "walls"}),
            json!({"kind": "three_neighbour", "theta_deg": 30, "alpha": 1.0}),
        ),
    ];
    for (lattice, rule) in cases {
        let o = run(lattice.clone(), rule.clone(), json!({"overload": 1.0}));
        let b = &o.base;
        let m = b.x.len();
        let scale = b.sigma_zz.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..m {
            let j = m - 1 - i;
            assert!((b.x[i] + b.x[j]).abs() < 1e-9, "{rule}: x not mirrored");
            assert!(
                (b.sigma_zz[i] - b.sigma_zz[j]).abs() < 1e-12 * scale,
                "{rule} {lattice}: szz[{i}]"
            );
            assert!(
                (b.sigma_xz[i] + b.sigma_xz[j]).abs() < 1e-12 * scale,
                "{rule} {lattice}: sxz[{i}]"
            );
        }
    }
}
