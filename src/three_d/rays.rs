//! The exact continuum limit of the symmetric rule on triangular stacking: three straight rays.
//!
//! A force along a bond passes on unchanged, so a grain's weight `w` leaves it as three bond
//! forces of vertical component `w/3`, each travelling down a straight line at θ from the
//! vertical, along its azimuth `u_k`, to the floor. The rays of one family are parallel
//! translates, so the map from source points `(Q, d)` to landing points `P = Q + (H − d)·tanθ·u_k`
//! has unit Jacobian, and the vertical stress family `k` puts on the floor is the weight per unit
//! volume times the vertical length `h_k(P)` of its ray's segment inside the pile:
//!
//! `σzz(P) = (ρg/3)·Σ_k h_k(P)`, `ρg = w / (site_area · layer spacing)`.
//!
//! For a cone of height `H` (radius `χ·d` at depth `d`), the ray from the floor point `P` up
//! along `−u_k` is inside the pile down to `s = H − d` where `|P − s·tanθ·u_k| = χ (H − s)`:
//! `h_k` is the smallest root in `[0, H]` of `(t² − χ²)s² + 2(χ²H − t P·u_k)s + |P|² − χ²H² = 0`
//! (`t = tan θ`; the left side is `≤ 0` at `s = 0` and `≥ 0` at `s = H` when `χ ≥ t`).
//! docs/cones.md derives it.

/// `h_k(P)`: the vertical length of ray family `u`'s segment through the floor point `p` inside
/// a cone of height `h`, surface slope `chi` and bonds of reach `t` (0 outside the base).
pub fn ray_height(p: [f64; 2], u: [f64; 2], t: f64, chi: f64, h: f64) -> f64 {
    let p2 = p[0] * p[0] + p[1] * p[1];
    let c = p2 - chi * chi * h * h;
    if c > 0.0 {
        return 0.0;
    }
    let a = t * t - chi * chi;
    let b = 2.0 * (chi * chi * h - t * (p[0] * u[0] + p[1] * u[1]));
    let s = if a.abs() < 1e-14 * (t * t + chi * chi) {
        if b > 0.0 {
            -c / b
        } else {
            h
        }
    } else {
        let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
        let q = -0.5 * (b + b.signum() * disc);
        let roots = [q / a, if q != 0.0 { c / q } else { f64::NAN }];
        roots
            .into_iter()
            .filter(|r| r.is_finite() && *r >= -1e-12 * h)
            .fold(f64::INFINITY, f64::min)
    };
    s.clamp(0.0, h)
}

/// `σzz(P) = (ρg/3)·Σ_k h_k(P)` under a sieved cone.
pub fn cone_base(p: [f64; 2], dirs: &[[f64; 2]; 3], t: f64, chi: f64, h: f64, rho_g: f64) -> f64 {
    dirs.iter()
        .map(|u| ray_height(p, *u, t, chi, h))
        .sum::<f64>()
        * rho_g
        / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The root is where the ray leaves the cone: the point found lies on the surface, and a
    /// ray from the centre of a cone whose bonds are as steep as its surface reaches... the
    /// analytic value χH/(t + χ).
    #[test]
    fn the_ray_leaves_the_cone_on_its_surface() {
        let (t, chi, h) = (0.577, 1.732, 10.0);
        let u = [3f64.sqrt() / 2.0, 0.5];
        for p in [[0.0, 0.0], [3.0, -2.0], [-7.0, 1.0], [0.0, 16.0]] {
            let s = ray_height(p, u, t, chi, h);
            let q = [p[0] - s * t * u[0], p[1] - s * t * u[1]];
            let r = (q[0] * q[0] + q[1] * q[1]).sqrt();
            assert!((r - chi * (h - s)).abs() < 1e-9, "p={p:?} s={s} r={r}");
        }
        let s0 = ray_height([0.0, 0.0], u, t, chi, h);
        assert!((s0 - chi * h / (t + chi)).abs() < 1e-12);
        assert_eq!(ray_height([20.0, 0.0], u, t, chi, h), 0.0);
    }
}
