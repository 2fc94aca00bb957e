//! Tension and non-finite forces: counted and located, or the run stops where they appear.

mod common;
use common::*;
use forcelattice::engine::{propagate, PropagationError};
use serde_json::json;

#[test]
fn weighted_piles_have_no_tensile_contacts() {
    for rule in all_rules() {
        let o = run(
            json!({"kind": "wedge", "layers": 200, "surface_slope": 2.5, "construction": "poured"}),
            rule.clone(),
            json!({"grain_weight": 1.0, "overload": 0.5}),
        );
        let d = &o.diagnostics;
        assert_eq!(d.tensile_contacts, 0, "{rule}: {d:?}");
        assert!(d.first_tensile.is_none());
        assert!(d.min_force.unwrap() > 0.0, "{rule}: {d:?}");
        assert!(d.contacts > 0);
    }
}

#[test]
fn three_neighbour_point_response_pulls_and_is_reported() {
    // A grain that receives a diagonal force cannot pass it on without tension in the opposite
    // diagonal: f3 = ½ f (cos θ/(cos θ + α) − 1) < 0 (the lattice artefact of docs/physics.md).
    let lattice = json!({"kind": "slab", "width": 201, "layers": 100, "sides": "periodic"});
    let rule = json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5});
    let load = json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]});
    let o = run(lattice.clone(), rule.clone(), load.clone());
    let d = &o.diagnostics;
    assert!(d.tensile_contacts > 0);
    let t = d.first_tensile.expect("located");
    assert_eq!(t.layer, 1, "{t:?}");
    assert!((t.x.abs() - 1.0).abs() < 1e-9, "{t:?}"); // spacing tan 45° = 1
    assert!(t.x < 0.0, "leftmost first: {t:?}");
    // f = 1/(2 cos θ + α ... ): the exact value of the pulling contact
    let (c, a) = (45f64.to_radians().cos(), 0.5);
    let f = 0.5 / (c + a); // diagonal force arriving at x = ±1
    let want = 0.5 * f * (c / (c + a) - 1.0);
    assert!((t.force - want).abs() < 1e-12, "{} vs {want}", t.force);
    assert!(d.min_force.unwrap() <= t.force);

    // tension = "forbid": the run stops at that grain
    let mut sc = scenario(lattice, rule, load);
    sc.tension = forcelattice::scenario::TensionMode::Forbid;
    let sc = sc.validate().expect("valid scenario");
    match propagate(&sc) {
        Err(e @ PropagationError::Tension { .. }) => {
            let m = e.to_string();
            assert!(m.contains("layer 1") && m.contains("x = -1.000000"), "{m}");
            assert!(m.contains("down-right"), "{m}");
        }
        other => panic!("expected a tension error, got {other:?}"),
    }
}

#[test]
fn a_sideways_pull_on_a_two_neighbour_grain_is_tensile() {
    // fL = (Fz sin θ − Fx cos θ)/sin 2θ < 0 when Fx > Fz tan θ
    let o = run(
        json!({"kind": "slab", "width": 41, "layers": 40, "sides": "walls"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 10, "fx": 3.0, "fz": 1.0}]}),
    );
    let t = o.diagnostics.first_tensile.expect("tensile");
    assert_eq!(t.layer, 10);
    assert!(t.x.abs() < 1e-9);
    assert_eq!(t.contact, "down-left");
    let th = 30f64.to_radians();
    let want = (th.sin() - 3.0 * th.cos()) / (2.0 * th).sin();
    assert!((t.force - want).abs() < 1e-12, "{} vs {want}", t.force);
    // the pulling bond passes its pull on down the left ray: one tensile contact per layer
    assert_eq!(o.diagnostics.tensile_contacts, 30);
}

#[test]
fn trollope_row_force_pulling_is_tensile() {
    // A horizontal load toward +x enters the row force passed toward −x with a minus sign.
    let o = run(
        json!({"kind": "slab", "width": 21, "layers": 30, "sides": "walls"}),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.5}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 4, "fx": 1.0, "fz": 0.0}]}),
    );
    let d = &o.diagnostics;
    let t = d.first_tensile.expect("tensile");
    assert_eq!((t.layer, t.contact), (4, "row"), "{t:?}");
    assert!((t.force + 1.0).abs() < 1e-12, "{t:?}");
    assert!(
        d.tensile_contacts >= 10,
        "every grain left of the load passes −1: {d:?}"
    );
}

#[test]
fn overflow_stops_the_run_where_it_appears() {
    // 1e308 on one grain: its bonds carry 1e308 / (2 cos 80°) = inf
    let sc = scenario(
        json!({"kind": "slab", "width": 11, "layers": 20, "sides": "walls"}),
        json!({"kind": "symmetric", "theta_deg": 80}),
        json!({"grain_weight": 1.0, "point_loads": [{"x": 0.0, "layer": 2, "fz": 1e308}]}),
    );
    let sc = sc.validate().expect("valid scenario");
    match propagate(&sc) {
        Err(e @ PropagationError::NonFinite { .. }) => {
            let m = e.to_string();
            assert!(m.contains("layer 2") && m.contains("x = 0.000000"), "{m}");
            assert!(m.contains("infinite") || m.contains("NaN"), "{m}");
        }
        other => panic!("expected a non-finite error, got {other:?}"),
    }
    // two loads whose sum overflows: the total load is not a number, so nothing is reported
    let sc = scenario(
        json!({"kind": "slab", "width": 11, "layers": 20, "sides": "walls"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"grain_weight": 1.0, "point_loads": [
            {"x": -2.309401076758503, "layer": 2, "fz": 1.5e308},
            {"x": 2.309401076758503, "layer": 2, "fz": 1.5e308}
        ]}),
    );
    let sc = sc.validate().expect("valid scenario");
    match propagate(&sc) {
        Err(e @ PropagationError::NonFinite { .. }) => {
            assert!(e.to_string().contains("overflowed"), "{e}");
        }
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}

#[test]
fn unchecked_runs_skip_the_contact_pass_but_give_the_same_forces() {
    // tension = "unchecked" only drops the per-layer contact pass: same bits, nothing counted
    let lattice = json!({"kind": "slab", "width": 201, "layers": 100, "sides": "periodic"});
    let rule = json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5});
    let load = json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]});
    let checked = run(lattice.clone(), rule.clone(), load.clone());
    assert!(checked.diagnostics.tensile_contacts > 0);
    let mut sc = scenario(lattice, rule, load);
    sc.tension = forcelattice::scenario::TensionMode::Unchecked;
    let sc = sc.validate().expect("valid scenario");
    let o = propagate(&sc).expect("runs");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&o.base.force_z), bits(&checked.base.force_z));
    assert_eq!(bits(&o.base.force_x), bits(&checked.base.force_x));
    let d = &o.diagnostics;
    assert_eq!((d.contacts, d.tensile_contacts), (0, 0), "{d:?}");
    assert!(d.min_force.is_none() && d.first_tensile.is_none());
}

#[test]
fn unchecked_runs_still_refuse_a_non_finite_base() {
    // a load too large for f64 once spread: without the per-layer pass the NaN or infinity is
    // caught where it reaches the base
    let mut sc = scenario(
        json!({"kind": "slab", "width": 11, "layers": 20, "sides": "walls"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0e308}, {"x": 0.0, "layer": 1, "fz": 1.0e308}]}),
    );
    sc.tension = forcelattice::scenario::TensionMode::Unchecked;
    let sc = sc.validate().expect("valid scenario");
    match propagate(&sc) {
        Err(PropagationError::NonFinite { .. }) => {}
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}

/// The same scene with a zero extra-weight point load on one grain of every layer: the physics is
/// unchanged, but no bulk then folds its layer's contacts (a grain with extra weight makes the
/// checks take the separate pass, which counts every contact once). The fused checks, with their
/// block and thread boundaries and their shortcut for counting pulls, must agree with it exactly.
fn with_zero_loads(load: &serde_json::Value, layers: usize, x: f64) -> serde_json::Value {
    let mut load = load.clone();
    let pl = load["point_loads"].as_array().cloned().unwrap_or_default();
    let mut pl = pl;
    for n in 0..layers {
        pl.push(json!({"x": x, "layer": n, "fz": 0.0}));
    }
    load["point_loads"] = json!(pl);
    load
}

fn assert_same_diagnostics(
    a: &forcelattice::engine::Diagnostics,
    b: &forcelattice::engine::Diagnostics,
    what: &str,
) {
    assert_eq!(
        a.tensile_contacts, b.tensile_contacts,
        "{what}: {a:?} vs {b:?}"
    );
    assert_eq!(
        a.min_force.map(f64::to_bits),
        b.min_force.map(f64::to_bits),
        "{what}"
    );
    assert_eq!(a.first_tensile, b.first_tensile, "{what}");
    // (`contacts`, the number checked, may differ: a load widens a weightless run's window by
    // grains that carry nothing)
}

#[test]
fn fused_checks_count_exactly_what_the_separate_pass_counts() {
    // weightless point responses (pulls spread through the cone) and a weighted slab pushed
    // sideways, several blocks wide
    let cases = [
        (
            json!({"kind": "slab", "width": 3001, "layers": 400, "sides": "periodic"}),
            json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5}),
            json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]}),
            400,
        ),
        (
            json!({"kind": "slab", "width": 1601, "layers": 300, "sides": "walls"}),
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            json!({"grain_weight": 1.0, "point_loads": [{"x": 3.0, "layer": 0, "fx": 400.0, "fz": 1.0}]}),
            300,
        ),
        (
            json!({"kind": "slab", "width": 1201, "layers": 200, "sides": "periodic"}),
            json!({"kind": "three_neighbour", "theta_deg": 30, "alpha": 0.2}),
            json!({"grain_weight": 1.0, "point_loads": [{"x": 0.0, "layer": 0, "fx": 50.0, "fz": 0.0}]}),
            200,
        ),
    ];
    for (lattice, rule, load, layers) in cases {
        let fused = run(lattice.clone(), rule.clone(), load.clone());
        assert!(
            fused.diagnostics.tensile_contacts > 0,
            "{rule}: the scene must pull"
        );
        let sep = run(lattice, rule.clone(), with_zero_loads(&load, layers, 1.0));
        assert_same_diagnostics(&fused.diagnostics, &sep.diagnostics, &rule.to_string());
    }
}

#[test]
fn fused_checks_agree_across_threads_inside_a_layer() {
    // rows of 70001 grains are split across threads inside each layer (chunks share sources)
    let lattice = json!({"kind": "slab", "width": 70001, "layers": 12, "sides": "periodic"});
    let rule = json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5});
    let load = json!({"grain_weight": 1.0, "point_loads": [
        {"x": 0.0, "layer": 0, "fx": 5000.0, "fz": 0.0},
        {"x": 30000.0, "layer": 3, "fx": -7000.0, "fz": 0.0}]});
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| run(lattice.clone(), rule.clone(), load.clone()));
    let two = pool(2).install(|| run(lattice.clone(), rule.clone(), load.clone()));
    assert!(one.diagnostics.tensile_contacts > 0);
    assert_same_diagnostics(&one.diagnostics, &two.diagnostics, "1 vs 2 threads");
    assert_eq!(one.diagnostics.contacts, two.diagnostics.contacts);
    let sep = run(lattice, rule, with_zero_loads(&load, 12, 1.0));
    assert_same_diagnostics(&one.diagnostics, &sep.diagnostics, "fused vs separate");
}

#[test]
fn fused_checks_of_noisy_kernels_count_exactly() {
    use forcelattice::engine::{propagate_with, Domain};
    use forcelattice::noise::Param;
    use forcelattice::rng::block_stream;
    use forcelattice::rules::three_neighbour::ALPHA_RANGE;
    use forcelattice::rules::{NoisyAlphaThreeNeighbour, NoisyThreeNeighbour};
    use forcelattice::scenario::ANGLE_RANGE;
    let alpha = Param::Uniform { lo: 0.0, hi: 1.4 }
        .sampler("alpha", ALPHA_RANGE)
        .unwrap();
    let fixed = Param::Fixed(35.0).sampler("theta", ANGLE_RANGE).unwrap();
    let random = Param::Uniform { lo: 30.0, hi: 40.0 }
        .sampler("theta", ANGLE_RANGE)
        .unwrap();
    let lattice = json!({"kind": "slab", "width": 1500, "layers": 80, "sides": "periodic"});
    let rule = json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7});
    let load = json!({"grain_weight": 1.0});
    let sc = valid(lattice.clone(), rule.clone(), load.clone());
    let sc_sep = valid(lattice, rule, with_zero_loads(&load, 80, 1.0));
    let (d, d_sep) = (Domain::new(&sc), Domain::new(&sc_sep));
    let a = NoisyAlphaThreeNeighbour::new(fixed, alpha).unwrap();
    let fused = propagate_with(
        &d,
        &sc,
        [a.clone(), a.clone()],
        Some(&mut block_stream(5, 0)),
    );
    let sep = propagate_with(
        &d_sep,
        &sc_sep,
        [a.clone(), a],
        Some(&mut block_stream(5, 0)),
    );
    let (fused, sep) = (fused.unwrap(), sep.unwrap());
    assert!(fused.diagnostics.tensile_contacts > 0);
    assert_same_diagnostics(&fused.diagnostics, &sep.diagnostics, "random alpha");
    let k = NoisyThreeNeighbour::new(random, alpha);
    let fused = propagate_with(
        &d,
        &sc,
        [k.clone(), k.clone()],
        Some(&mut block_stream(6, 0)),
    );
    let sep = propagate_with(
        &d_sep,
        &sc_sep,
        [k.clone(), k],
        Some(&mut block_stream(6, 0)),
    );
    let (fused, sep) = (fused.unwrap(), sep.unwrap());
    assert!(fused.diagnostics.tensile_contacts > 0);
    assert_same_diagnostics(&fused.diagnostics, &sep.diagnostics, "random angle");
}
