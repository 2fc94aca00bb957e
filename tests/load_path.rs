//! Theory follows the load path: a point load pushed through the contacts (`"via": "contacts"`)
//! and the same load given as extra weight have their own predicted shares, row force and wall
//! thrust, and the lattice matches each (Trollope's rule at several θ and k; every other rule
//! splits the vector sum, so for it the two paths are the same).

use forcelattice::comparison;
use forcelattice::engine::propagate;
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use forcelattice::theory;
use serde_json::{json, Value};

fn slab(rule: Value, fx: f64, fz: f64, via: &str, sides: &str) -> Valid {
    let rows = if rule["kind"] == "trollope" {
        json!([2])
    } else {
        json!([])
    };
    Scenario::from_value(
        json!({
            "name": "load_path",
            "lattice": {"kind": "slab", "width": 301, "layers": 60, "sides": sides},
            "rule": rule,
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 2, "fx": fx, "fz": fz, "via": via}]},
            "output": {"profiles": [20, 40], "row_forces": rows}
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap()
}

#[test]
fn trollope_shares_row_force_and_wall_thrust_follow_the_load_path() {
    let mut cases = 0;
    for theta in [20.0f64, 30.0, 45.0] {
        for k in [0.2, 0.5, 0.8, 1.0] {
            for (fx, fz) in [(0.0, 1.0), (0.15, 1.0), (-0.1, 0.6)] {
                for via in ["weight", "contacts"] {
                    let rule = json!({"kind": "trollope", "theta_deg": theta, "k": k});
                    let sc = slab(rule, fx, fz, via, "walls");
                    let out = propagate(&sc).unwrap();
                    let th = theory::predict(&sc, &out.base.x).unwrap();
                    let pr = th.point_response.as_ref().unwrap();
                    let t = theta.to_radians().tan();
                    let base = pr.depths.last().unwrap();
                    // the predicted shares and row force, by load path
                    let (out_share, in_share, row) = if via == "weight" {
                        (
                            fz / (1.0 + k),
                            k * fz / (1.0 + k),
                            (1.0 - k) * t * fz / (1.0 + k) - fx,
                        )
                    } else {
                        (0.5 * (fz + fx / t), 0.5 * (fz - fx / t), 0.0)
                    };
                    assert!(
                        (base.rays[1].fz - out_share).abs() < 1e-15,
                        "{theta} {k} {via}"
                    );
                    assert!(
                        (base.rays[0].fz - in_share).abs() < 1e-15,
                        "{theta} {k} {via}"
                    );
                    assert_eq!(base.row_force, Some(row));
                    // the lattice: rays, row force, walls
                    let c = comparison::compare(&sc, &out, &th);
                    let rays = c.rays.as_ref().unwrap();
                    assert!(rays.counts_agree, "{theta} {k} {via}");
                    assert!(
                        rays.max_abs_fz_rel < 1e-12,
                        "{theta} {k} {via} ({fx}, {fz}): {}",
                        rays.max_abs_fz_rel
                    );
                    let rf = &out.row_forces[0];
                    let x0 = pr.x_grain;
                    for (x, r) in rf.x.iter().zip(&rf.r) {
                        if *x < x0 - 1e-9 {
                            assert!(
                                (r - row).abs() < 1e-12,
                                "{theta} {k} {via}: row force {r} at x = {x}, predicted {row}"
                            );
                        }
                    }
                    let w = out.walls.unwrap();
                    assert!(
                        (w.left.fx + row).abs() < 1e-12,
                        "{theta} {k} {via}: wall {} vs {}",
                        w.left.fx,
                        -row
                    );
                    let pw = pr.walls.unwrap();
                    assert_eq!(pw.left, [0.0 - row, 0.0]);
                    assert!(c.checks.iter().any(|c| c.quantity == "walls.left.fx"));
                    assert!(c.checks.iter().all(|c| c.agrees), "{:?}", c.checks);
                    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
                    let doc = ResultDoc::new(&sc, &out, 0.0, 1);
                    // (a tensile-contact warning is physics: a row force against fx < 0 pulls)
                    assert!(!doc.summary().contains("contradicts"), "{}", doc.summary());
                    cases += 1;
                }
            }
        }
    }
    assert_eq!(cases, 72);
}

/// The check can fail: the extra-weight prediction applied to a load pushed through the contacts
/// (what theory did before it followed the load path) disagrees with the lattice's walls.
#[test]
fn the_wall_check_fails_for_the_wrong_load_path() {
    let rule = json!({"kind": "trollope", "theta_deg": 30, "k": 0.5});
    let contacts = slab(rule.clone(), 0.0, 1.0, "contacts", "walls");
    let weight = slab(rule, 0.0, 1.0, "weight", "walls");
    let out = propagate(&contacts).unwrap();
    let wrong = theory::predict(&weight, &out.base.x).unwrap();
    let c = comparison::compare(&contacts, &out, &wrong);
    let bad: Vec<_> = c.checks.iter().filter(|c| !c.agrees).collect();
    assert_eq!(bad.len(), 1, "{:?}", c.checks);
    assert_eq!(bad[0].quantity, "walls.left.fx");
    assert!((bad[0].predicted + 0.5 * 30f64.to_radians().tan() / 1.5).abs() < 1e-15);
    assert!(c.warnings[0].contains("walls.left.fx"), "{:?}", c.warnings);
    // and the old false ray deviation: the shares 2/3, 1/3 against the lattice's 1/2, 1/2
    assert!((c.rays.unwrap().max_abs_fz_rel - 0.5).abs() < 1e-12);
}

/// Every other rule splits the vector sum of the forces on a grain: both load paths give the
/// same bits on the lattice and the same prediction.
#[test]
fn other_rules_are_indifferent_to_the_load_path() {
    for rule in [
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4}),
        json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
    ] {
        let fx = if rule["kind"] == "q_model" { 0.0 } else { 0.2 };
        let sides = if rule["kind"] == "trollope_rectified" {
            "walls"
        } else {
            "periodic"
        };
        let a = slab(rule.clone(), fx, 1.0, "weight", sides);
        let b = slab(rule.clone(), fx, 1.0, "contacts", sides);
        let (oa, ob) = (propagate(&a).unwrap(), propagate(&b).unwrap());
        let bits = |o: &forcelattice::engine::Outcome| -> Vec<u64> {
            o.base
                .force_z
                .iter()
                .chain(&o.base.force_x)
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&oa), bits(&ob), "{rule}");
        let (ta, tb) = (
            theory::predict(&a, &oa.base.x).unwrap(),
            theory::predict(&b, &ob.base.x).unwrap(),
        );
        assert_eq!(ta.point_response, tb.point_response, "{rule}");
        let c = comparison::compare(&b, &ob, &tb);
        assert!(c.warnings.is_empty(), "{rule}: {:?}", c.warnings);
    }
}
