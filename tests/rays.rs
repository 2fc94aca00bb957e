//! Exact rays of the two-neighbour rules: a point load travels on exactly two rays.

mod common;
use common::*;
use serde_json::json;

fn spikes(theta_l: f64, theta_r: f64, depth: usize, fx: f64, fz: f64) {
    let rule = json!({"kind": "asymmetric", "theta_left_deg": theta_l, "theta_right_deg": theta_r});
    let o = run(
        json!({"kind": "slab", "width": 4 * depth + 17, "layers": depth, "sides": "periodic"}),
        rule,
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fx": fx, "fz": fz}]}),
    );
    let (tl, tr) = (theta_l.to_radians(), theta_r.to_radians());
    let s = (tl + tr).sin();
    // Shares of docs/physics.md: fL = (Fz sinθR − Fx cosθR)/sin(θL+θR), fR = (Fz sinθL + Fx cosθL)/sin(θL+θR)
    let fl = (fz * tr.sin() - fx * tr.cos()) / s;
    let fr = (fz * tl.sin() + fx * tl.cos()) / s;
    // odd width: layer 0 has a grain exactly at x = 0
    let x0 = 0.0;
    let xl = x0 - depth as f64 * tl.tan();
    let xr = x0 + depth as f64 * tr.tan();
    let b = &o.base;
    let scale = fx.hypot(fz);
    let mut found = [false, false];
    for i in 0..b.x.len() {
        let (x, gx, gz) = (b.x[i], b.force_x[i], b.force_z[i]);
        if (x - xl).abs() < 1e-6 {
            assert!(
                (gx - (-fl * tl.sin())).abs() < 1e-12 * scale,
                "left fx {gx}"
            );
            assert!((gz - fl * tl.cos()).abs() < 1e-12 * scale, "left fz {gz}");
            found[0] = true;
        } else if (x - xr).abs() < 1e-6 {
            assert!((gx - fr * tr.sin()).abs() < 1e-12 * scale, "right fx {gx}");
            assert!((gz - fr * tr.cos()).abs() < 1e-12 * scale, "right fz {gz}");
            found[1] = true;
        } else {
            assert!(
                gx.abs() < 1e-12 * scale && gz.abs() < 1e-12 * scale,
                "force off the rays at x = {x}: ({gx}, {gz})"
            );
        }
    }
    assert!(found[0] && found[1], "both rays present at depth {depth}");
}

#[test]
fn symmetric_rule_point_load_travels_on_two_rays() {
    for depth in [1, 7, 50, 333] {
        spikes(30.0, 30.0, depth, 0.0, 1.0);
        spikes(60.0, 60.0, depth, 0.3, 2.0);
    }
}

#[test]
fn asymmetric_rule_point_load_travels_on_two_rays() {
    for depth in [1, 10, 101, 400] {
        spikes(40.0, 20.0, depth, 0.0, 1.0);
        spikes(15.0, 50.0, depth, -0.4, 1.0);
    }
}

#[test]
fn response_computation_stays_in_the_light_cone() {
    // weightless grains: only the grains that carry force are visited (O(depth^2), not width × depth)
    let depth = 200;
    let o = run(
        json!({"kind": "slab", "width": 100000, "layers": depth, "sides": "periodic"}),
        json!({"kind": "symmetric", "theta_deg": 30}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]}),
    );
    let cone = (depth * (depth + 1)) as u64; // at most ~ n+1 grains in layer n's window
    assert!(
        o.grain_updates <= cone,
        "visited {} grains, light cone holds {cone}",
        o.grain_updates
    );
    assert!((o.base.total()[1] - 1.0).abs() < 1e-12);
}
