//! Σ base + walls = total load, to 1e-12 relative, for every rule and geometry.

mod common;
use common::*;
use serde_json::json;

fn geometries(rule: &serde_json::Value) -> Vec<serde_json::Value> {
    let trollope = rule["kind"] == "trollope";
    let symmetric = matches!(
        rule["kind"].as_str(),
        Some("symmetric") | Some("three_neighbour")
    );
    let mut g = vec![
        json!({"kind": "slab", "width": 64, "layers": 300, "sides": "walls"}),
        json!({"kind": "wedge", "layers": 200, "surface_slope": 2.5, "construction": "poured"}),
        json!({"kind": "wedge", "layers": 200, "surface_slope": 2.5, "construction": "poured", "symmetry": "half"}),
    ];
    if !trollope {
        g.push(json!({"kind": "slab", "width": 64, "layers": 300, "sides": "periodic"}));
        g.push(
            json!({"kind": "wedge", "layers": 200, "surface_slope": 2.5, "construction": "sieved"}),
        );
    }
    if symmetric {
        g.push(json!({"kind": "slab", "width": 64, "layers": 300, "sides": "walls", "symmetry": "half"}));
    }
    g
}

#[test]
fn total_load_is_conserved_for_every_rule_and_geometry() {
    let mut checked = 0;
    for rule in all_rules() {
        for lattice in geometries(&rule) {
            for load in [
                json!({"grain_weight": 1.0}),
                json!({"grain_weight": 0.7, "overload": 2.5, "point_loads": [{"x": 0.0, "layer": 5, "fz": 40.0}]}),
            ] {
                let o = run(lattice.clone(), rule.clone(), load.clone());
                let (ex, ez) = conservation_error(&o);
                assert!(
                    ex < 1e-12 && ez < 1e-12,
                    "rule {rule} lattice {lattice} load {load}: residual ({ex:e}, {ez:e})"
                );
                assert!(o.total_load.fz > 0.0);
                checked += 1;
            }
        }
    }
    assert!(checked >= 40, "checked {checked} cases");
}

#[test]
fn horizontal_point_loads_are_conserved_including_walls() {
    for rule in all_rules() {
        if rule["kind"] == "q_model" {
            continue; // scalar model: vertical loads only
        }
        let o = run(
            json!({"kind": "slab", "width": 40, "layers": 120, "sides": "walls"}),
            rule.clone(),
            json!({"grain_weight": 0.0, "point_loads": [{"x": 3.0, "layer": 10, "fx": 5.0, "fz": 2.0}]}),
        );
        let (ex, ez) = conservation_error(&o);
        assert!(ex < 1e-12 && ez < 1e-12, "{rule}: ({ex:e}, {ez:e})");
        assert!((o.total_load.fx - 5.0).abs() < 1e-12);
        let w = o.walls.expect("walled slab reports walls");
        assert!(
            w.left.fx.abs() + w.right.fx.abs() > 0.0,
            "{rule}: walls took nothing"
        );
    }
}

#[test]
fn walls_take_what_crosses_them() {
    // A narrow walled slab: most of the weight ends on the walls through the outer bonds.
    let o = run(
        json!({"kind": "slab", "width": 8, "layers": 400, "sides": "walls"}),
        json!({"kind": "symmetric", "theta_deg": 45}),
        json!({}),
    );
    let w = o.walls.unwrap();
    assert!(w.left.fz > 0.0 && w.right.fz > 0.0);
    // mirror symmetry of the walls
    assert!((w.left.fz - w.right.fz).abs() < 1e-9 * w.left.fz);
    assert!((w.left.fx + w.right.fx).abs() < 1e-9 * w.left.fz);
    // the left wall is pushed toward −x
    assert!(w.left.fx < 0.0);
    let (ex, ez) = conservation_error(&o);
    assert!(ex < 1e-12 && ez < 1e-12);
}
