//! Strata (`lattice.strata`): piles and silos built in layers of different texture.
//! docs/strata.md.

mod common;

use forcelattice::engine::propagate;
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};

fn parse(v: Value) -> Result<Valid, String> {
    Scenario::from_value(v, "test")
        .and_then(|s| s.validate())
        .map_err(|e| e.to_string())
}

fn stratified(lattice: Value, strata: Value, load: Value) -> Valid {
    let mut lattice = lattice;
    lattice["strata"] = strata;
    parse(json!({"name": "t", "lattice": lattice, "load": load}))
        .expect("valid stratified scenario")
}

fn doc(sc: &Valid) -> ResultDoc {
    let out = propagate(sc).expect("propagates");
    ResultDoc::new(sc, &out, 0.0, 1)
}

/// The numbers of result.json, without the scenario (written differently), the timing, and
/// what only a stratified run has or lacks (theory and its comparison, the `strata` block, the
/// listing of the theory's table in `arrays` and `units`).
fn numbers(d: &ResultDoc) -> Value {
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
        ] {
            m.remove(k);
        }
    }
    v
}

fn symmetric() -> Value {
    json!({"kind": "symmetric", "theta_deg": 30})
}

/// Two identical strata give the bits of one rule: base, profiles, walls, total load, field,
/// Coulomb verdict, diagnostics, grain updates — for a poured wedge (two parts), a silo with
/// frictional walls, and a point response in a periodic slab (the light cone).
#[test]
fn two_identical_strata_equal_one_rule_bit_for_bit() {
    let fpa = json!({"kind": "asymmetric", "theta_left_deg": 52.5, "theta_right_deg": 37.5});
    let cases = [
        (
            json!({"kind": "wedge", "layers": 90, "surface_slope": 3.7320508075688776, "construction": "poured"}),
            fpa.clone(),
            Some("poured"),
            json!({"grain_weight": 1}),
        ),
        (
            json!({"kind": "slab", "width": 30, "layers": 120, "sides": "walls", "wall_friction_deg": 20}),
            json!({"kind": "three_neighbour", "theta_deg": 30, "alpha": 0.5}),
            None,
            json!({"grain_weight": 1}),
        ),
        (
            json!({"kind": "slab", "width": 64, "layers": 80}),
            symmetric(),
            None,
            json!({"grain_weight": 0, "point_loads": [{"x": 0.3, "layer": 5, "fz": 1, "fx": 0.2}]}),
        ),
    ];
    for (lattice, rule, construction, load) in cases {
        let mut one_lattice = lattice.clone();
        if let Some(c) = construction {
            one_lattice["construction"] = json!(c);
        }
        let mut scen = json!({"name": "t", "lattice": one_lattice, "rule": rule, "load": load});
        scen["output"] = json!({"profiles": [20, 37, 60]});
        let one = parse(scen).expect("valid");
        let n = lattice["layers"].as_u64().unwrap();
        let mut st = json!({"layers": 37, "rule": rule});
        if let Some(c) = construction {
            st["construction"] = json!(c);
        }
        let mut rest = st.clone();
        rest["layers"] = json!(n - 37);
        let mut l2 = lattice.clone();
        if let Some(m) = l2.as_object_mut() {
            m.remove("construction");
        }
        l2["strata"] = json!([st, rest]);
        let two = parse(
            json!({"name": "t", "lattice": l2, "load": load, "output": {"profiles": [20, 37, 60]}}),
        )
        .expect("valid");
        let (a, b) = (doc(&one), doc(&two));
        assert_eq!(numbers(&a), numbers(&b), "{lattice}");
        let s = b.strata.as_ref().expect("strata block");
        assert_eq!(s.interfaces.len(), 1);
        assert_eq!(s.interfaces[0].coincident_share, 1.0, "{lattice}");
    }
}

/// Mixed strata (different spacing, staggering, three-bond and q-model lattices, sieved and
/// poured) conserve the load: base + walls = total to 1e-12; every interface conserves force
/// and moment to 1e-12 (beyond the end grains the moment moved is reported, not hidden).
#[test]
fn mixed_strata_conserve_force_and_moment() {
    let fpa = json!({"kind": "fpa", "repose_deg": 30});
    let asym = json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 25});
    let three = json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7});
    let q = json!({"kind": "q_model", "neighbours": 2, "q": 0.3});
    let cases = [
        (
            json!({"kind": "wedge", "layers": 150, "surface_slope": 1.7320508075688772}),
            json!([
                {"layers": 50, "rule": fpa, "construction": "poured"},
                {"layers": 50, "rule": symmetric()},
                {"layers": 50, "rule": asym, "construction": "poured"}
            ]),
        ),
        (
            json!({"kind": "slab", "width": 40, "layers": 150, "sides": "walls", "wall_friction_deg": 20}),
            json!([
                {"layers": 70, "rule": symmetric()},
                {"layers": 80, "rule": fpa, "construction": "poured"}
            ]),
        ),
        (
            json!({"kind": "slab", "width": 48, "layers": 120}),
            json!([
                {"layers": 40, "rule": q},
                {"layers": 40, "rule": json!({"kind": "symmetric", "theta_deg": 26.56505117707799})},
                {"layers": 40, "rule": json!({"kind": "symmetric", "theta_deg": 45})}
            ]),
        ),
        (
            json!({"kind": "wedge", "layers": 120, "surface_slope": 2.0}),
            json!([
                {"layers": 60, "rule": three},
                {"layers": 60, "rule": symmetric()}
            ]),
        ),
    ];
    for (lattice, strata) in cases {
        let sc = stratified(lattice.clone(), strata, json!({"grain_weight": 1}));
        let out = propagate(&sc).expect("propagates");
        let (ex, ez) = common::conservation_error(&out);
        assert!(ex < 1e-12 && ez < 1e-12, "{lattice}: {ex:e} {ez:e}");
        let d = ResultDoc::new(&sc, &out, 0.0, 1);
        let s = d.strata.as_ref().expect("strata block");
        assert_eq!(s.interfaces.len(), sc.strata.len() - 1);
        for i in &s.interfaces {
            assert!(i.force_relative_error < 1e-12, "{lattice}: {i:?}");
            assert!(i.moment_relative_error < 1e-12, "{lattice}: {i:?}");
        }
        // the lattices differ: the forces really were interpolated
        assert!(
            s.interfaces.iter().any(|i| i.coincident_share < 1.0),
            "{lattice}: {:?}",
            s.interfaces
        );
    }
}

/// Inside each stratum the coarse-grained field obeys that stratum's own closure (fitted on
/// the bins wholly inside it, away from the walls), and the Coulomb verdict is given.
#[test]
fn each_stratum_keeps_its_closure_and_the_field_and_coulomb_are_reported() {
    let sc = parse(
        serde_json::from_str(
            &std::fs::read_to_string(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/scenarios/stratified_pile.json"
            ))
            .unwrap(),
        )
        .unwrap(),
    )
    .expect("valid");
    let d = doc(&sc);
    let s = d.strata.as_ref().expect("strata block");
    assert_eq!(s.strata.len(), 2);
    for k in &s.strata {
        let (eta, mu) = (k.theory.eta.unwrap(), k.theory.mu.unwrap());
        assert!(k.bins >= 10, "{k:?}");
        assert!((k.fitted_eta.unwrap() - eta).abs() < 1e-9, "{k:?}");
        assert!((k.fitted_mu.unwrap_or(0.0) - mu).abs() < 1e-9, "{k:?}");
    }
    assert!((s.strata[0].theory.eta.unwrap() - 1.0).abs() < 1e-12);
    assert!((s.strata[1].theory.eta.unwrap() - 0.6).abs() < 1e-9);
    assert!(d.field.is_some(), "the field is reported");
    let c = d.coulomb.as_ref().expect("the Coulomb verdict is reported");
    assert!(c.max_mobilised_deg.is_finite());
    let th = d.theory.as_ref().expect("theory");
    assert!(
        th.base_profile.is_none(),
        "the base of a stratified pile is not predicted"
    );
    assert!(th.notes.iter().any(|n| n.contains("not predicted")));
    assert!(d
        .summary()
        .contains("stratum 1 (layers 120..360, sieved bcc)"));
}

/// The stratified pile runs from the command line and its base is drawn (base.svg).
#[test]
fn a_stratified_pile_runs_and_its_base_is_drawn() {
    let root = common::tempdir("strata");
    let dir = root.join("pile");
    let st = std::process::Command::new(common::bin())
        .args([
            "run",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/scenarios/stratified_pile.json"
            ),
        ])
        .args(["--set", "lattice.layers=90"])
        .args([
            "--set",
            "lattice.strata.0.layers=30",
            "--set",
            "lattice.strata.1.layers=60",
        ])
        .args(["--set", "output.profiles=[30]"])
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("runs");
    let text =
        String::from_utf8_lossy(&st.stdout).to_string() + &String::from_utf8_lossy(&st.stderr);
    assert!(st.status.success(), "{text}");
    assert!(text.contains("interface at layer 30"), "{text}");
    let svg = std::fs::read_to_string(dir.join("base.svg")).expect("base.svg");
    assert!(svg.contains("<svg") && svg.len() > 1000);
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    // the scenario is written as given: strata under the lattice, no top-level rule
    assert!(v["scenario"]["rule"].is_null());
    assert_eq!(v["scenario"]["lattice"]["strata"][1]["layers"], 60);
    assert!(
        v["strata"]["interfaces"][0]["force_relative_error"]
            .as_f64()
            .unwrap()
            < 1e-12
    );
    // and reads back to the same scenario
    let again = Scenario::from_value(v["scenario"].clone(), "result").expect("reads back");
    assert_eq!(again.strata.len(), 2);
}

/// What strata refuse, with messages that say what to do.
#[test]
fn strata_refuse_what_they_cannot_run() {
    let wedge = json!({"kind": "wedge", "layers": 20, "surface_slope": 2.0});
    let bad = |lattice: Value, strata: Value, extra: Option<(&str, Value)>| {
        let mut l = lattice;
        l["strata"] = strata;
        let mut v = json!({"name": "t", "lattice": l});
        if let Some((k, x)) = extra {
            v[k] = x;
        }
        parse(v).expect_err("refused")
    };
    let e = bad(
        wedge.clone(),
        json!([{"layers": 20, "rule": symmetric()}]),
        Some(("rule", symmetric())),
    );
    assert!(e.contains("no top-level `rule`"), "{e}");
    let e = bad(
        wedge.clone(),
        json!([{"layers": 5, "rule": symmetric()}]),
        None,
    );
    assert!(e.contains("must cover lattice.layers = 20"), "{e}");
    // a deeper stack is cut at lattice.layers (--set lattice.layers=N runs the top N layers)
    let cut = parse(
        json!({"name": "t", "lattice": {"kind": "wedge", "layers": 12, "surface_slope": 2.0,
        "strata": [{"layers": 10, "rule": symmetric()}, {"layers": 10, "rule": symmetric()}]}}),
    )
    .expect("cut");
    assert_eq!(
        cut.strata.iter().map(|s| s.layers).collect::<Vec<_>>(),
        vec![10, 2]
    );
    let e = bad(
        wedge.clone(),
        json!([{"layers": 10, "rule": symmetric()}, {"layers": 10, "rule": {"kind": "q_model", "neighbours": 2, "q": 0.5}}]),
        None,
    );
    assert!(e.contains("vertical loads only"), "{e}");
    let e = bad(
        wedge.clone(),
        json!([{"layers": 10, "rule": symmetric()}, {"layers": 10, "rule": {"kind": "trollope", "theta_deg": 30, "k": 0.4}}]),
        None,
    );
    assert!(e.contains("row force"), "{e}");
    let e = bad(
        wedge.clone(),
        json!([{"layers": 10, "rule": symmetric()}, {"layers": 10, "rule": {"kind": "symmetric", "theta_deg": 95}}]),
        None,
    );
    assert!(e.contains("lattice.strata[1].rule"), "{e}");
    let e = bad(
        json!({"kind": "slab", "width": 20, "layers": 20, "sides": "walls"}),
        json!([{"layers": 10, "rule": symmetric()}, {"layers": 10, "rule": {"kind": "symmetric", "theta_deg": 40}}]),
        None,
    );
    assert!(e.contains("does not divide the slab's width"), "{e}");
}

/// A point load inside one stratum spreads along that stratum's rays: predicted at the
/// recorded profiles down to the stratum's bottom (none below the interface) and measured there.
#[test]
fn a_point_load_follows_its_own_stratums_rays() {
    let sc = parse(json!({
        "name": "t",
        "lattice": {"kind": "slab", "width": 200, "layers": 90, "strata": [
            {"layers": 60, "rule": symmetric()},
            {"layers": 30, "rule": {"kind": "three_neighbour", "theta_deg": 30, "alpha": 0.5}}
        ]},
        "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 5, "fz": 1}]},
        "output": {"profiles": [25, 45, 60, 75]}
    }))
    .expect("valid");
    let d = doc(&sc);
    let pr = d
        .theory
        .as_ref()
        .and_then(|t| t.point_response.as_ref())
        .expect("the load's stratum predicts its rays");
    let layers: Vec<usize> = pr.depths.iter().map(|s| s.layer).collect();
    assert_eq!(layers, vec![25, 45, 60], "only inside the loaded stratum");
    let rays = d
        .comparison
        .as_ref()
        .and_then(|c| c.rays.as_ref())
        .expect("rays compared");
    assert!(rays.counts_agree, "{rays:?}");
    assert!(rays.max_abs_dx < 1e-9, "{}", rays.max_abs_dx);
    assert!(rays.max_abs_fz_rel < 1e-9, "{}", rays.max_abs_fz_rel);
}
