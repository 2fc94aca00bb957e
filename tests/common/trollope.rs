//! Shared by Trollope's tests (tests/trollope.rs, tests/trollope_balance.rs): diagonal
//! contact forces, site lookup, runs with profiles and row forces, and their comparison.

use forcelattice::engine::{propagate, Outcome, Profile, RowForces};
use serde_json::{json, Value};

pub const DEG: f64 = std::f64::consts::PI / 180.0;

/// Diagonal contact forces `(p, q)` of a force that arrived along the two diagonals:
/// `p` along `(s, c)` (down-right), `q` along `(−s, c)` (down-left).
pub fn diagonals(f: [f64; 2], theta: f64) -> (f64, f64) {
    let (s, c) = theta.sin_cos();
    (0.5 * (f[1] / c + f[0] / s), 0.5 * (f[1] / c - f[0] / s))
}

/// Index of the site at `x` (within 1e-6), if any.
pub fn site(xs: &[f64], x: f64) -> Option<usize> {
    let i = xs.partition_point(|&v| v < x - 1e-6);
    (i < xs.len() && (xs[i] - x).abs() < 1e-6).then_some(i)
}

/// Position of the grain of layer `n` nearest `x` in a walled slab of `width` grains (Trollope's
/// lattice: spacing 2t, drift t).
pub fn slab_grain(width: usize, n: usize, theta: f64, x: f64) -> f64 {
    let t = theta.tan();
    let x0 = -(width as f64 - 1.0) * t + n as f64 * t;
    let a = ((x - x0) / (2.0 * t))
        .round()
        .clamp(0.0, width as f64 - 1.0);
    x0 + 2.0 * t * a
}

pub fn trollope(kind: &str, theta_deg: f64, k: f64) -> Value {
    json!({"kind": kind, "theta_deg": theta_deg, "k": k})
}

pub fn all_layers(from: usize, to: usize) -> Vec<usize> {
    (from..=to).collect()
}

/// Run with profiles at `profiles` and row forces at `rows`.
pub fn run_out(
    lattice: Value,
    rule: Value,
    load: Value,
    profiles: &[usize],
    rows: &[usize],
) -> Outcome {
    let v = json!({"name": "test", "lattice": lattice, "rule": rule, "load": load,
                   "output": {"profiles": profiles, "row_forces": rows}});
    let sc = forcelattice::scenario::Scenario::from_value(v, "test")
        .and_then(forcelattice::scenario::Scenario::validate)
        .expect("valid scenario");
    propagate(&sc).expect("propagates")
}

pub fn profile_at(o: &Outcome, n: usize) -> &Profile {
    if n == o.layers {
        return &o.base;
    }
    o.profiles
        .iter()
        .find(|p| p.layer == n)
        .expect("profile recorded")
}

pub fn rows_at(o: &Outcome, n: usize) -> &RowForces {
    o.row_forces
        .iter()
        .find(|p| p.layer == n)
        .expect("row forces recorded")
}

pub fn response(rule: Value, lattice: Value, load: Value) -> Outcome {
    run_out(lattice, rule, load, &[7, 30], &[])
}

/// Largest difference between two outcomes' recorded profiles, base and walls.
pub fn max_diff(a: &Outcome, b: &Outcome) -> f64 {
    let mut m: f64 = 0.0;
    let pairs = std::iter::once((&a.base, &b.base)).chain(a.profiles.iter().zip(&b.profiles));
    for (p, q) in pairs {
        assert_eq!(p.x.len(), q.x.len());
        for i in 0..p.x.len() {
            assert!((p.x[i] - q.x[i]).abs() < 1e-9);
            m = m.max((p.force_x[i] - q.force_x[i]).abs());
            m = m.max((p.force_z[i] - q.force_z[i]).abs());
        }
    }
    if let (Some(u), Some(v)) = (a.walls, b.walls) {
        for (f, g) in [(u.left, v.left), (u.right, v.right)] {
            m = m.max((f.fx - g.fx).abs()).max((f.fz - g.fz).abs());
        }
    }
    m
}

pub fn wedge(layers: usize, chi: f64) -> Value {
    json!({"kind": "wedge", "layers": layers, "surface_slope": chi, "construction": "poured"})
}
