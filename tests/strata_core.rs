//! A core inside a stratum (`lattice.strata[k].core`, the plastic cone): a sieved, locally
//! symmetric core inside a poured mantle, each region with its own rule and lattice, the bonds
//! crossing the core's edge moved by the linear split. docs/strata.md, "A core inside a stratum".

mod common;

use forcelattice::engine::{propagate, Outcome, Profile};
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};

fn parse(v: Value) -> Result<Valid, String> {
    Scenario::from_value(v, "test")
        .and_then(|s| s.validate())
        .map_err(|e| e.to_string())
}

fn fpa() -> Value {
    json!({"kind": "fpa", "repose_deg": 30})
}

fn bcc() -> Value {
    json!({"kind": "bcc", "repose_deg": 30})
}

const CHI: f64 = 1.7320508075688772;

/// A wedge of `layers` layers at χ = cot 30°: one stratum, poured FPA, with `core` (if any).
fn cone(layers: usize, core: Option<Value>, profiles: Value) -> Valid {
    let mut st = json!({"layers": layers, "rule": fpa(), "construction": "poured"});
    if let Some(c) = core {
        st["core"] = c;
    }
    parse(json!({
        "name": "t",
        "lattice": {"kind": "wedge", "layers": layers, "surface_slope": CHI, "strata": [st]},
        "load": {"grain_weight": 1},
        "output": {"profiles": profiles}
    }))
    .expect("valid cored scenario")
}

/// The numbers of result.json without what differs by construction between a stratified and a
/// plain run (scenario, timing, theory and comparison, the strata block, the arrays' listing).
fn numbers(d: &ResultDoc, drop: &[&str]) -> Value {
    let mut v = serde_json::to_value(d).expect("serialises");
    if let Some(m) = v.as_object_mut() {
        for k in [
            "scenario",
            "timing",
            "theory",
            "comparison",
            "strata",
            "arrays",
            "units",
        ]
        .iter()
        .chain(drop)
        {
            m.remove(*k);
        }
    }
    v
}

fn doc(sc: &Valid) -> (Outcome, ResultDoc) {
    let out = propagate(sc).expect("propagates");
    let d = ResultDoc::new(sc, &out, 0.0, 1);
    (out, d)
}

/// A core of half-width 0 is the plain poured mantle, bit for bit; a core that holds the whole
/// pile (fraction 1, or a half-width beyond the base) is the plain sieved core rule, bit for bit
/// but for the coarse-grained field, whose bins a stratified run lays out on the stratum's
/// (the mantle's) lattice.
#[test]
fn an_empty_core_or_a_whole_core_is_the_plain_rule_bit_for_bit() {
    let layers = 120;
    let profiles = json!([30, 61, 90]);
    let plain = |rule: Value, construction: &str| {
        parse(json!({
            "name": "t",
            "lattice": {"kind": "wedge", "layers": layers, "surface_slope": CHI, "construction": construction},
            "rule": rule,
            "load": {"grain_weight": 1},
            "output": {"profiles": profiles}
        }))
        .expect("valid")
    };
    let (_, poured) = doc(&plain(fpa(), "poured"));
    let (_, sieved) = doc(&plain(bcc(), "sieved"));
    let empty = cone(
        layers,
        Some(json!({"half_width": 0, "fraction": 0, "rule": bcc()})),
        profiles.clone(),
    );
    let (_, d) = doc(&empty);
    assert_eq!(numbers(&d, &[]), numbers(&poured, &[]), "empty core");
    for whole in [
        json!({"fraction": 1, "rule": bcc(), "construction": "sieved"}),
        json!({"half_width": 1000, "rule": bcc()}),
    ] {
        let (_, d) = doc(&cone(layers, Some(whole.clone()), profiles.clone()));
        let (a, b) = (
            numbers(&d, &["field", "coulomb", "resolved"]),
            numbers(&sieved, &["field", "coulomb", "resolved"]),
        );
        for (k, v) in a.as_object().unwrap() {
            if let (Some(o), Some(p)) = (v.as_object(), b[k].as_object()) {
                for (kk, vv) in o {
                    if let (Some(x), Some(y)) = (vv.as_array(), p[kk].as_array()) {
                        for (i, (u, w)) in x.iter().zip(y).enumerate() {
                            assert_eq!(u, w, "{whole}: {k}.{kk}[{i}] of {}", x.len());
                        }
                    }
                    assert_eq!(Some(vv), p.get(kk), "{whole}: {k}.{kk}");
                }
            }
            assert_eq!(Some(v), b.get(k), "{whole}: {k}");
        }
        assert_eq!(a, b, "{whole}");
        let c = &d.strata.as_ref().expect("strata block").cores[0];
        assert_eq!(c.crossings, 0, "nothing crosses a core that is the pile");
    }
}

/// Load at every depth: the forces crossing each layer carry the weight of every layer above
/// (to 1e-12), with no horizontal resultant and no moment (the pile is mirror symmetric); each
/// layer's transfer across the core's edge conserves force and moment to 1e-12.
#[test]
fn a_cored_pile_conserves_force_and_moment_at_every_depth() {
    let layers = 150;
    for core in [
        json!({"fraction": 0.25, "rule": bcc()}),
        json!({"fraction": 0.5, "rule": bcc()}),
        json!({"half_width": 40, "rule": bcc()}),
        json!({"half_width": 3, "fraction": 0.2, "rule": {"kind": "symmetric", "theta_deg": 25}}),
        json!({"fraction": 0.4, "rule": {"kind": "three_neighbour", "theta_deg": 30, "alpha": 0.5}}),
    ] {
        let sc = cone(
            layers,
            Some(core.clone()),
            json!((1..=layers).collect::<Vec<_>>()),
        );
        let (out, d) = doc(&sc);
        let (ex, ez) = common::conservation_error(&out);
        assert!(ex < 1e-12 && ez < 1e-12, "{core}: {ex:e} {ez:e}");
        let mut above = 1.0; // the apex grain
        let by_layer =
            |n: usize| -> &Profile { out.profiles.iter().find(|p| p.layer == n).expect("profile") };
        for n in 1..=layers {
            let p = by_layer(n);
            let f = p.total();
            let m: f64 = p.x.iter().zip(&p.force_z).map(|(x, f)| x * f).sum();
            let reach = p.x.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            assert!(
                (f[1] - above).abs() <= 1e-12 * above,
                "{core} layer {n}: {} vs {above}",
                f[1]
            );
            assert!(f[0].abs() <= 1e-12 * above, "{core} layer {n}: fx {}", f[0]);
            assert!(
                m.abs() <= 1e-12 * above * reach,
                "{core} layer {n}: moment {m}"
            );
            above += p.x.len() as f64;
        }
        let c = &d.strata.as_ref().expect("strata block").cores[0];
        assert!(
            c.crossings > 0 && c.layers_crossed > layers / 2,
            "{core}: {c:?}"
        );
        assert!(c.max_force_relative_error < 1e-12, "{core}: {c:?}");
        assert!(c.max_moment_relative_error < 1e-12, "{core}: {c:?}");
    }
}

/// The coarse-grained field inside the core obeys the core rule's closure (bcc: η = 0.6,
/// μ = 0), the field in the mantle the mantle's (poured FPA: η = 1, μ = −2 tan 30° mirrored),
/// each fitted on the bins wholly inside its region.
#[test]
fn each_region_keeps_its_own_closure() {
    let sc = parse(
        serde_json::from_str(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/scenarios/plastic_cone.json"
            ))
            .unwrap(),
        )
        .unwrap(),
    )
    .expect("valid");
    let (_, d) = doc(&sc);
    let s = d.strata.as_ref().expect("strata block");
    let regions: Vec<&str> = s.strata.iter().map(|k| k.theory.region).collect();
    assert_eq!(regions, vec!["mantle", "core"]);
    for k in &s.strata {
        let (eta, mu) = (k.theory.eta.unwrap(), k.theory.mu.unwrap());
        assert!(k.bins >= 20, "{k:?}");
        assert!((k.fitted_eta.unwrap() - eta).abs() < 1e-9, "{k:?}");
        assert!((k.fitted_mu.unwrap_or(0.0) - mu).abs() < 1e-9, "{k:?}");
    }
    assert!((s.strata[0].theory.eta.unwrap() - 1.0).abs() < 1e-12);
    assert!((s.strata[0].theory.mu.unwrap() + 2.0 * 30f64.to_radians().tan()).abs() < 1e-12);
    assert!((s.strata[1].theory.eta.unwrap() - 0.6).abs() < 1e-9);
    assert!(d
        .summary()
        .contains("stratum 0 core (layers 0..360, sieved bcc)"));
    assert!(d.summary().contains("core of stratum 0"));
}

/// The base centre over the base maximum (sites with |x| ≤ 0.05 χ z against all).
fn centre_over_max(base: &Profile, z: f64) -> f64 {
    let max = base.sigma_zz.iter().fold(0.0f64, |a, v| a.max(*v));
    let (s, n) = base
        .x
        .iter()
        .zip(&base.sigma_zz)
        .filter(|(x, _)| x.abs() <= 0.05 * CHI * z)
        .fold((0.0, 0), |(s, n), (_, v)| (s + v, n + 1));
    s / n as f64 / max
}

/// The poured pile's central dip, with a sieved plastic cone inside: the base centre (sites with
/// |x| ≤ 0.05 χz) rises from 0.62 of the base maximum (poured FPA alone) to 0.88 with a bcc core
/// of a quarter of the pile's half-width, and with a core of half the half-width the centre is
/// higher still (docs/strata.md gives the numbers).
#[test]
fn a_sieved_core_fills_the_poured_piles_dip() {
    let layers = 360;
    let z = layers as f64;
    let run = |fraction: f64| {
        let core = (fraction > 0.0).then(|| json!({"fraction": fraction, "rule": bcc()}));
        propagate(&cone(layers, core, json!([]))).expect("propagates")
    };
    let centre = |b: &Profile| {
        let (s, n) =
            b.x.iter()
                .zip(&b.sigma_zz)
                .filter(|(x, _)| x.abs() <= 0.05 * CHI * z)
                .fold((0.0, 0.0), |(s, n), (_, v)| (s + v, n + 1.0));
        s / n
    };
    let (plain, quarter, half) = (run(0.0), run(0.25), run(0.5));
    let (r0, r1) = (
        centre_over_max(&plain.base, z),
        centre_over_max(&quarter.base, z),
    );
    let (c0, c1, c2) = (
        centre(&plain.base),
        centre(&quarter.base),
        centre(&half.base),
    );
    eprintln!("centre/max: poured {r0:.3}, quarter core {r1:.3}; centre {c0:.2}, {c1:.2}, {c2:.2}");
    assert!(r0 < 0.65, "the poured pile has its dip: {r0}");
    assert!(r1 > 0.85, "a quarter core fills it: {r1}");
    assert!(c1 > 1.5 * c0 && c2 > c1, "centres {c0} {c1} {c2}");
}

/// What a core refuses, with messages that name what to do (and issue 17 where it is not
/// implemented).
#[test]
fn cores_refuse_what_they_cannot_run() {
    let bad = |lattice: Value, load: Value| {
        parse(json!({"name": "t", "lattice": lattice, "load": load})).expect_err("refused")
    };
    let st = json!([{"layers": 20, "rule": fpa(), "construction": "poured",
        "core": {"fraction": 0.5, "rule": bcc()}}]);
    let e = bad(
        json!({"kind": "slab", "width": 20, "layers": 20, "sides": "walls", "strata": st}),
        json!({"grain_weight": 1}),
    );
    assert!(e.contains("wedges only") && e.contains("issue 17"), "{e}");
    let wedge = json!({"kind": "wedge", "layers": 20, "surface_slope": CHI, "strata": st});
    let e = bad(
        wedge.clone(),
        json!({"grain_weight": 1, "point_loads": [{"x": 0, "layer": 3, "fz": 1}]}),
    );
    assert!(e.contains("issue 17"), "{e}");
    let e = bad(wedge.clone(), json!({"grain_weight": 0, "overload": 1}));
    assert!(e.contains("issue 17"), "{e}");
    let neg = json!({"kind": "wedge", "layers": 20, "surface_slope": CHI, "strata": [
        {"layers": 20, "rule": fpa(), "construction": "poured", "core": {"fraction": -0.5, "rule": bcc()}}]});
    let e = bad(neg, json!({"grain_weight": 1}));
    assert!(e.contains("lattice.strata[0].core.fraction"), "{e}");
    let q = json!({"kind": "wedge", "layers": 20, "surface_slope": CHI, "strata": [
        {"layers": 20, "rule": fpa(), "construction": "poured",
         "core": {"fraction": 0.5, "rule": {"kind": "q_model", "neighbours": 2, "q": 0.5}}}]});
    let e = bad(q, json!({"grain_weight": 1}));
    assert!(e.contains("lattice.strata[0].core.rule"), "{e}");
    let angle = json!({"kind": "wedge", "layers": 20, "surface_slope": CHI, "strata": [
        {"layers": 20, "rule": fpa(), "construction": "poured",
         "core": {"fraction": 0.5, "rule": {"kind": "symmetric", "theta_deg": 95}}}]});
    let e = bad(angle, json!({"grain_weight": 1}));
    assert!(e.contains("lattice.strata[0].core.rule"), "{e}");
}
