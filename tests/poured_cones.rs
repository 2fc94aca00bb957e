//! Poured cones (issue 18 item 2): the asymmetric / FPA rule oriented by each grain's azimuth,
//! its bonds shared by barycentric weights where they land between grains. Conservation, the
//! lattice's symmetry, the numerical spreading of the sharing against the resolution, the dip
//! under the apex (none under a sieved cone), self-similarity, and the base against the OSL
//! poured cone with the rule's own closure (docs/cones.md, "Poured cones").

use forcelattice::scenario::three_d::{Scenario3d, Stacking, Valid3d};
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

const CHI: f64 = 1.7320508075688772;

fn poured(layers: usize) -> Value {
    json!({
        "name": "poured",
        "lattice": {"kind": "cone", "layers": layers, "surface_slope": CHI,
                    "construction": "poured", "stacking": "triangular"},
        "rule": {"kind": "fpa", "repose_deg": 30},
        "load": {"grain_weight": 1}
    })
}

fn sieved(layers: usize) -> Value {
    json!({
        "lattice": {"kind": "cone", "layers": layers, "surface_slope": CHI, "stacking": "triangular"},
        "rule": {"kind": "symmetric", "theta_deg": 30},
        "load": {"grain_weight": 1}
    })
}

fn osl(r: &Run3d) -> &forcelattice::three_d::osl::OslComparison {
    r.doc
        .comparison
        .as_ref()
        .and_then(|c| c.osl.as_ref())
        .expect("comparison.osl")
}

fn sample(r: &Run3d, u: f64) -> (f64, f64) {
    let s = osl(r)
        .samples
        .iter()
        .find(|s| (s.r_over_h - u).abs() < 1e-12)
        .expect("sample");
    (s.lattice, s.theory)
}

/// Weight and loads in equal force out (floor plus the rim's escapes) to 1e-12, for the FPA
/// preset and an explicit asymmetric rule, with weight and with an inclined point load.
#[test]
fn a_poured_cone_conserves_force_to_1e_12() {
    let cases = [
        poured(50),
        json!({"lattice": {"kind": "cone", "layers": 40, "surface_slope": 2.0, "construction": "poured"},
               "rule": {"kind": "asymmetric", "theta_left_deg": 50, "theta_right_deg": 20},
               "load": {"grain_weight": 1, "point_loads": [{"layer": 10, "x": 3, "y": -4, "fx": 0.3, "fy": 0.2, "fz": 2}]}}),
        json!({"lattice": {"kind": "cone", "layers": 40, "surface_slope": CHI, "construction": "poured"},
               "rule": {"kind": "fpa", "repose_deg": 30},
               "load": {"grain_weight": 0, "point_loads": [{"layer": 0, "x": 0, "y": 0, "fz": 1}]}}),
    ];
    for (k, v) in cases.iter().enumerate() {
        let r = run(v.clone());
        assert!(
            r.doc.conservation_error < 1e-12,
            "{v}: {}",
            r.doc.conservation_error
        );
        let p = r.doc.poured.as_ref().expect("poured block");
        let lost = r.doc.lost[2].abs() / r.doc.applied[2];
        if k < 2 {
            // under weight the rim's sharing moves a negligible force, and none escapes
            assert!(p.rim_fz_fraction < 1e-5, "{v}: {p:?}");
            assert!(lost < 1e-12, "{v}: lost {lost}");
        } else {
            // a load on the apex: its inward bonds reach 2.65 out, past layer 1's disc (radius
            // 2.6): two of its three sites off the disc for each, a twelfth of it moved
            assert!((p.rim_fz_fraction - 1.0 / 12.0).abs() < 1e-9, "{p:?}");
        }
    }
}

/// The lattice, the cone and the rule are invariant under a rotation by 120° about the axis
/// and the mirror x → −x (the rule turns with the azimuth; a grain on the axis takes the mean
/// of the three frames along the stacking's bonds): the base of a cone under its weight has
/// both symmetries, grain by grain, to rounding.
#[test]
fn the_poured_base_has_the_lattice_symmetry() {
    let r = run(poured(36));
    let b = &r.outcome.base;
    let key = |x: f64, y: f64| ((x * 1e6).round() as i64, (y * 1e6).round() as i64);
    let map: std::collections::HashMap<(i64, i64), f64> = (0..b.x.len())
        .map(|i| (key(b.x[i], b.y[i]), b.fz[i]))
        .collect();
    let (c, s) = (
        (2.0 * std::f64::consts::PI / 3.0).cos(),
        (2.0 * std::f64::consts::PI / 3.0).sin(),
    );
    let scale = b.fz.iter().copied().fold(0.0, f64::max);
    let mut checked = 0;
    for i in 0..b.x.len() {
        let (x, y) = (b.x[i], b.y[i]);
        for (u, v) in [(c * x - s * y, s * x + c * y), (-x, y)] {
            let Some(other) = map.get(&key(u, v)) else {
                continue;
            };
            assert!(
                (other - b.fz[i]).abs() < 1e-10 * scale,
                "({x}, {y}) -> ({u}, {v}): {} vs {other}",
                b.fz[i]
            );
            checked += 1;
        }
    }
    assert!(checked > b.x.len(), "{checked} of {}", b.x.len());
}

/// A force along a grain's outward bond travels down the outward ray: its vertical force's
/// centroid on the base is exactly where the ray lands (the sharing conserves both first
/// moments), and its width — the spreading the barycentric sharing adds, the exact continuum
/// having none — grows like the square root of the depth, so the width relative to the
/// ray's run falls with the resolution (about 1/√2 per doubling).
#[test]
fn the_sharing_spreads_a_ray_by_a_width_that_falls_with_resolution() {
    let g = Geometry::new(Stacking::Triangular, 1.0 / 3f64.sqrt());
    let tr = 30f64.to_radians().tan();
    let mut rel = Vec::new();
    for layers in [40usize, 80, 160] {
        let n0 = layers / 8;
        // a grain of layer n0 at about half the layer's radius, its exact azimuth
        let (i, j) = g.nearest(n0, 0.5 * CHI * n0 as f64, 0.2 * n0 as f64);
        let p = g.position(n0, i, j);
        let rad = p[0].hypot(p[1]);
        let e = [p[0] / rad, p[1] / rad];
        let r = run(json!({
            "lattice": {"kind": "cone", "layers": layers, "surface_slope": CHI, "construction": "poured"},
            "rule": {"kind": "fpa", "repose_deg": 30},
            "load": {"grain_weight": 0, "point_loads": [{"layer": n0, "x": p[0], "y": p[1],
                     "fx": tr * e[0], "fy": tr * e[1], "fz": 1}]}
        }));
        let b = &r.outcome.base;
        let depth = (layers - 1 - n0) as f64;
        let total: f64 = b.fz.iter().sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        let cx: f64 = b.fz.iter().zip(&b.x).map(|(f, x)| f * x).sum();
        let cy: f64 = b.fz.iter().zip(&b.y).map(|(f, y)| f * y).sum();
        let want = [p[0] + depth * tr * e[0], p[1] + depth * tr * e[1]];
        assert!(
            (cx - want[0]).abs() < 1e-9 && (cy - want[1]).abs() < 1e-9,
            "centroid ({cx}, {cy}) vs {want:?}"
        );
        let var: f64 = (0..b.x.len())
            .map(|k| b.fz[k] * ((b.x[k] - cx).powi(2) + (b.y[k] - cy).powi(2)))
            .sum();
        let width = var.sqrt();
        eprintln!(
            "layers {layers}: depth {depth}, width {width:.4} spacings, width/run {:.4}, width/sqrt(depth) {:.4}",
            width / (depth * tr),
            width / depth.sqrt()
        );
        rel.push(width / (depth * tr));
    }
    // measured: width / run 0.126, 0.103, 0.073; width / √depth 0.42, 0.49, 0.50
    assert!(
        rel[1] < 0.9 * rel[0] && rel[2] < 0.8 * rel[1] && rel[2] < 0.65 * rel[0],
        "width / run: {rel:?}"
    );
}

/// The poured cone has a dip under the apex and the sieved one none: the poured lattice's
/// central ring is below a tenth of its peak ring, and at r/h = 0.1 it is still 15 % below
/// it; the sieved lattice's centre is within 1 % of its maximum. The OSL poured cone of the
/// rule's closure has its dip as well (centre/peak 0.854 at φ = 30°), the sieved OSL cone none.
#[test]
fn a_poured_cone_has_a_dip_where_a_sieved_one_has_none() {
    let p = run(poured(80));
    let o = osl(&p);
    assert!(o.lattice_centre_over_peak < 0.1, "{o:?}");
    let (at_01, _) = sample(&p, 0.1);
    let peak = p
        .doc
        .base_radial
        .sigma_zz
        .iter()
        .copied()
        .fold(0.0, f64::max)
        / (p.doc.theory.as_ref().expect("theory").rho_g * 80.0);
    assert!(at_01 < 0.85 * peak, "{at_01} vs peak {peak}");
    let t = p
        .doc
        .theory
        .as_ref()
        .and_then(|t| t.osl.as_ref())
        .expect("osl");
    assert!(
        t.dip && !t.tensile && (t.centre_over_peak - 0.854).abs() < 0.005,
        "{t:?}"
    );
    assert!(o.lattice_peak_r_over_h > 0.4 && o.lattice_peak_r_over_h < 0.8);
    let s = run(sieved(80));
    let so = osl(&s);
    assert!(so.lattice_centre_over_peak > 0.99, "{so:?}");
    assert!(
        !s.doc
            .theory
            .as_ref()
            .and_then(|t| t.osl.as_ref())
            .expect("osl")
            .dip
    );
}

/// σ/(ρgh) against r/h is the same at every height outside the axis's core, and converges to
/// the OSL poured cone of the rule's own closure: the L1 deviation halves with each doubling
/// of the height (measured 1.85e-2, 9.9e-3, 5.4e-3 at 50, 100, 200 layers), the peak ring
/// approaches the theory's. The documented discrepancy is the axis: no bond lands within
/// s = 2 spacings of it (a force along an inward bond circles it on a helix of radius
/// tL + tR/2), so the central ring carries about one grain column's weight at every height,
/// and the core that the sharing smooths narrows in r/h only as the square root of the
/// height: the lattice at r/h = 0.1 approaches the theory from below.
#[test]
fn the_poured_cone_is_self_similar_and_converges_to_the_osl_cone_but_on_its_axis() {
    let runs: Vec<Run3d> = [40usize, 80, 160]
        .into_iter()
        .map(|l| run(poured(l)))
        .collect();
    let l1: Vec<f64> = runs.iter().map(|r| osl(r).base_l1_relative).collect();
    assert!(
        l1[1] < 0.7 * l1[0] && l1[2] < 0.7 * l1[1] && l1[2] < 0.01,
        "{l1:?}"
    );
    let peak: Vec<f64> = runs
        .iter()
        .map(|r| (osl(r).peak_ratio - 1.0).abs())
        .collect();
    assert!(
        peak[2] < peak[1] && peak[1] < peak[0] && peak[2] < 0.01,
        "{peak:?}"
    );
    for u in [0.3, 0.5, 0.7, 1.0] {
        let v: Vec<(f64, f64)> = runs.iter().map(|r| sample(r, u)).collect();
        assert!((v[2].0 - v[1].0).abs() < 0.01, "r/h = {u}: {v:?}");
        assert!((v[2].0 - v[2].1).abs() < 0.01, "r/h = {u}: {v:?}");
    }
    let core: Vec<f64> = runs
        .iter()
        .map(|r| {
            let (l, t) = sample(r, 0.1);
            l / t
        })
        .collect();
    assert!(
        core[0] < core[1] && core[1] < core[2] && core[2] < 1.0,
        "{core:?}"
    );
    for (r, layers) in runs.iter().zip([40.0, 80.0, 160.0]) {
        // the central ring: about one grain column (ρg × a few layers), not ρgh × 0.5
        let c = osl(r).samples[0].lattice * layers;
        assert!(c > 0.5 && c < 3.0, "{layers}: centre {c} ρg");
        assert!(osl(r).centre_ratio < 0.1);
    }
}

/// The axis's core sends part of what it reflects down three radial streaks, along the
/// meridians of the three sites nearest the axis (azimuths −90°, 30°, 150°, the stacking's bond
/// azimuths): an outward bond keeps its meridian exactly, so a core site's output stays on its
/// meridian, widened only by the sharing. The streaks are a lattice-scale feature: about 20 %
/// above their surroundings, a few spacings wide at every height, so their share of the force
/// falls as 1/L (measured 1.76 %, 1.28 %, 0.72 % of the annulus 0.2 h < r < 0.6 h at 40, 80,
/// 160 layers; contrast 1.18 and 1.20 at 80 and 160).
#[test]
fn the_axis_streaks_hold_a_share_that_falls_with_the_height() {
    let share = |layers: usize| {
        let r = run(poured(layers));
        let b = &r.outcome.base;
        let l = layers as f64;
        let us: Vec<[f64; 2]> = [-90f64, 30.0, 150.0]
            .iter()
            .map(|a| [a.to_radians().cos(), a.to_radians().sin()])
            .collect();
        let (mut near, mut far, mut annulus) = (Vec::new(), Vec::new(), 0.0);
        for k in 0..b.x.len() {
            let (x, y) = (b.x[k], b.y[k]);
            let rad = x.hypot(y);
            if !(rad > 0.2 * l && rad < 0.6 * l) {
                continue;
            }
            annulus += b.fz[k];
            let dist = us
                .iter()
                .filter(|u| x * u[0] + y * u[1] > 0.0)
                .map(|u| (y * u[0] - x * u[1]).abs())
                .fold(f64::INFINITY, f64::min);
            if dist < 2.5 {
                near.push(b.fz[k]);
            } else if dist > 6.0 && dist < 20.0 {
                far.push(b.fz[k]);
            }
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (mn, mf) = (mean(&near), mean(&far));
        (mn / mf, (mn - mf) * near.len() as f64 / annulus)
    };
    let (c80, s80) = share(80);
    let (c160, s160) = share(160);
    assert!(c80 > 1.1 && c160 > 1.1, "contrast {c80} {c160}");
    assert!(s160 < 0.7 * s80 && s160 < 0.01, "shares {s80} {s160}");
}
