//! Wedges loaded by their own weight: the stress integrated along the straight characteristics
//! from the free surface, base profiles and forces, radial shape, and the closed forms.

use super::{finite, positive, Construction, ContinuumError, ContinuumResult, OslModel, Stress};
use serde::{Deserialize, Serialize};

/// Depth at which the straight line of slope `slope` through `(x, z)`, traced upward, meets
/// the free surface `x = ±chi z'` of the wedge. The line is `x' = b + slope z'` with
/// `b = x − slope z`; it meets the right surface if `b ≥ 0`, the left one otherwise.
/// Requires `chi − slope > 0` (if `b > 0`) or `chi + slope > 0` (if `b < 0`).
pub fn surface_entry_depth(x: f64, z: f64, slope: f64, chi: f64) -> f64 {
    let b = x - slope * z;
    if b >= 0.0 {
        b / (chi - slope)
    } else {
        -b / (chi + slope)
    }
}

/// Outgoing Riemann variables at the centreline of a poured OSL medium.
///
/// `a` is the incoming `R− = η σzz + λ− σxz` arriving at `x = 0+` and `b` the incoming
/// `η σzz − λ− σxz` arriving at `x = 0−`. Continuity of `σxz` and `σxx` across `x = 0`
/// gives `σxz(0) = (b − a)/(2λ+)`; returns `(R+(0+), R'(0−), σxz(0))` where
/// `R+ = η σzz + λ+ σxz` leaves to the right and `R' = η σzz − λ+ σxz` to the left.
pub fn centreline_matching(model: &OslModel, a: f64, b: f64) -> (f64, f64, f64) {
    let (lp, lm) = model.slopes();
    let sxz0 = (b - a) / (2.0 * lp);
    (a + (lp - lm) * sxz0, b - (lp - lm) * sxz0, sxz0)
}

/// `(σzz, σxz)` from the Riemann variables `R± = η σzz + λ± σxz`.
fn from_riemann(eta: f64, lp: f64, lm: f64, rp: f64, rm: f64) -> (f64, f64) {
    let d = lp - lm;
    ((lp * rm - lm * rp) / (eta * d), (rp - rm) / d)
}

fn wedge_stress_unchecked(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    x: f64,
    z: f64,
) -> Stress {
    if z <= 0.0 || x.abs() > chi * z {
        return Stress::default();
    }
    let eta = model.eta;
    let (lp, lm) = model.slopes();
    let src = eta * rho_g;
    match construction {
        Construction::Sieved => {
            let rp = src * (z - surface_entry_depth(x, z, lp, chi));
            let rm = src * (z - surface_entry_depth(x, z, lm, chi));
            let (szz, sxz) = from_riemann(eta, lp, lm, rp, rm);
            Stress {
                szz,
                sxz,
                sxx: model.closure_sxx(construction, x, szz, sxz),
            }
        }
        Construction::Poured => {
            // Solve in the right half (mirror image for x < 0: σzz, σxx even, σxz odd).
            let xa = x.abs();
            // Inward ray λ− < 0: traced upward it moves right, to the right surface.
            let rm = src * (z - surface_entry_depth(xa, z, lm, chi));
            // Outward ray λ+ > 0: traced upward it moves left, to the surface or to x = 0.
            let b = xa - lp * z;
            let rp = if b >= 0.0 {
                src * (z - surface_entry_depth(xa, z, lp, chi))
            } else {
                let z0 = -b / lp;
                // Incoming at 0+: inward ray of the right half (slope λ−).
                let a_in = src * (z0 - surface_entry_depth(0.0, z0, lm, chi));
                // Incoming at 0−: inward ray of the left half (slope −λ−).
                let b_in = src * (z0 - surface_entry_depth(0.0, z0, -lm, chi));
                let (out_right, _, _) = centreline_matching(model, a_in, b_in);
                out_right + src * (z - z0)
            };
            let (szz, sxz_right) = from_riemann(eta, lp, lm, rp, rm);
            let sxz = if x < 0.0 { -sxz_right } else { sxz_right };
            Stress {
                szz,
                sxz,
                sxx: model.closure_sxx(construction, x, szz, sxz),
            }
        }
    }
}

/// Stress at `(x, z)` in an OSL wedge of surface slope `chi` under body force `rho_g`,
/// obtained by integrating the Riemann variables along the straight characteristics from the
/// traction-free surface (and, for a poured pile, through the centreline matching).
/// Zero outside the pile (`|x| > chi z`) and at the apex.
pub fn wedge_stress(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    x: f64,
    z: f64,
) -> ContinuumResult<Stress> {
    model.check_wedge(construction, chi)?;
    finite("rho_g", rho_g)?;
    finite("x", x)?;
    finite("z", z)?;
    Ok(wedge_stress_unchecked(
        model,
        construction,
        chi,
        rho_g,
        x,
        z,
    ))
}

/// Base stress profile of a wedge of height `height`: [`wedge_stress`] at each `x` of `xs`
/// and depth `height`.
pub fn wedge_base_profile(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    height: f64,
    xs: &[f64],
) -> ContinuumResult<Vec<Stress>> {
    model.check_wedge(construction, chi)?;
    finite("rho_g", rho_g)?;
    positive("height", height)?;
    xs.iter()
        .map(|&x| {
            finite("x", x)?;
            Ok(wedge_stress_unchecked(
                model,
                construction,
                chi,
                rho_g,
                x,
                height,
            ))
        })
        .collect()
}

/// Weak radial stress-field scaling: `σ(x, h) = ρg h s(x/(χh))`. Returns `s(u)` for
/// `u ∈ [−1, 1]` (zero outside), i.e. the stress of the wedge with `ρg = 1`, `h = 1` at
/// `x = χu`.
pub fn radial_shape(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    u: f64,
) -> ContinuumResult<Stress> {
    wedge_stress(model, construction, chi, 1.0, chi * u, 1.0)
}

/// Integrated tractions on a horizontal cut through a wedge at depth `h`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BaseForces {
    /// `∫ σzz dx`: must equal the weight `ρg χ h²` above the cut.
    pub vertical: f64,
    /// `∫ σxz dx`: must vanish (no horizontal body force, traction-free surface).
    pub horizontal: f64,
    /// `∫ x σzz dx`: must vanish by moment balance about the apex (the weight's centroid is
    /// on the axis and `∫ σxz dx = 0`).
    pub moment: f64,
}

/// [`BaseForces`] of an OSL wedge at depth `h`, integrated exactly: the base stresses are
/// piecewise linear in `x` with kinks only where characteristics through the apex meet the
/// base, so Simpson's rule between those points is exact.
pub fn wedge_base_forces(
    model: &OslModel,
    construction: Construction,
    chi: f64,
    rho_g: f64,
    h: f64,
) -> ContinuumResult<BaseForces> {
    model.check_wedge(construction, chi)?;
    finite("rho_g", rho_g)?;
    positive("h", h)?;
    let (lp, lm) = model.slopes();
    let mut pts = vec![-chi * h, chi * h, 0.0];
    for l in [lp, lm, -lp, -lm] {
        if l.abs() < chi {
            pts.push(l * h);
        }
    }
    pts.sort_by(|a, b| a.total_cmp(b));
    pts.dedup();
    let mut out = BaseForces {
        vertical: 0.0,
        horizontal: 0.0,
        moment: 0.0,
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let m = 0.5 * (a + b);
        let s = |x: f64| wedge_stress_unchecked(model, construction, chi, rho_g, x, h);
        let (sa, sm, sb) = (s(a), s(m), s(b));
        let simpson = |fa: f64, fm: f64, fb: f64| (b - a) * (fa + 4.0 * fm + fb) / 6.0;
        out.vertical += simpson(sa.szz, sm.szz, sb.szz);
        out.horizontal += simpson(sa.sxz, sm.sxz, sb.sxz);
        out.moment += simpson(a * sa.szz, m * sm.szz, b * sb.szz);
    }
    Ok(out)
}

/// Closed form (derived in this module) of `σzz` at the base of a **poured** OSL wedge:
/// `ρg (χh − μ|x|/λ+)/(χ − λ−)` for `|x| ≤ λ+ h` (a V-shaped dip if `μ < 0`, a hump if
/// `μ > 0`) and `ρg (χh − |x|)[λ+/(χ − λ−) − λ−/(χ − λ+)]/(λ+ − λ−)` for
/// `λ+ h ≤ |x| ≤ χh`; zero outside. Reduces to [`symmetric_wedge_szz`] for `μ = 0`.
pub fn poured_osl_wedge_szz(
    model: &OslModel,
    chi: f64,
    rho_g: f64,
    x: f64,
    h: f64,
) -> ContinuumResult<f64> {
    model.check_wedge(Construction::Poured, chi)?;
    finite("rho_g", rho_g)?;
    positive("h", h)?;
    let (lp, lm) = model.slopes();
    let xa = finite("x", x)?.abs();
    Ok(if xa > chi * h {
        0.0
    } else if xa <= lp * h {
        rho_g * (chi * h - model.mu * xa / lp) / (chi - lm)
    } else {
        rho_g * (chi * h - xa) * (lp / (chi - lm) - lm / (chi - lp)) / (lp - lm)
    })
}

/// Closed form of docs/physics.md ("Sieved (symmetric) wedge: no dip"; *derived* there, confirmed by this module's tests) for `σzz`
/// at depth `h` in a wedge with the symmetric rule (OSL with `μ = 0`, `η = c0²`, `c0 < χ`):
/// `ρg χh/(χ + c0)` for `|x| ≤ c0 h`, `ρg χ(χh − |x|)/(χ² − c0²)` for `c0 h ≤ |x| ≤ χh`,
/// zero outside. (Sieved and poured coincide since `μ = 0`.)
pub fn symmetric_wedge_szz(c0: f64, chi: f64, rho_g: f64, x: f64, h: f64) -> ContinuumResult<f64> {
    positive("c0", c0)?;
    positive("chi", chi)?;
    if c0 >= chi {
        return Err(ContinuumError::RayOutsidePile { slope: c0, chi });
    }
    finite("rho_g", rho_g)?;
    positive("h", h)?;
    let xa = finite("x", x)?.abs();
    Ok(if xa > chi * h {
        0.0
    } else if xa <= c0 * h {
        rho_g * chi * h / (chi + c0)
    } else {
        rho_g * chi * (chi * h - xa) / (chi * chi - c0 * c0)
    })
}

/// Exact integral, upward along the line of slope `slope` through `(x, z)` to the free
/// surface, of a source per unit depth equal to `src_right` for `x' > 0` and `src_left`
/// for `x' < 0` (the line crosses `x' = 0` at most once).
pub fn integrate_upward(
    x: f64,
    z: f64,
    slope: f64,
    chi: f64,
    src_left: f64,
    src_right: f64,
) -> f64 {
    let z_entry = surface_entry_depth(x, z, slope, chi);
    let b = x - slope * z;
    let mut cuts = vec![z_entry, z];
    if slope != 0.0 {
        let z_cross = -b / slope;
        if z_cross > z_entry && z_cross < z {
            cuts.insert(1, z_cross);
        }
    }
    cuts.windows(2)
        .map(|w| {
            let xm = b + slope * 0.5 * (w[0] + w[1]);
            let src = if xm > 0.0 { src_right } else { src_left };
            src * (w[1] - w[0])
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::test_util::*;
    use crate::continuum::*;
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    #[test]
    fn continuum_wedge_satisfies_force_balance_closure_and_surface() {
        let rho_g = 1.7;
        for (m, chi) in cases() {
            let (lp, lm) = m.slopes();
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                check_pde(
                    |x, z| wedge_stress(&m, c, chi, rho_g, x, z).unwrap(),
                    |x, _, s| m.closure_sxx(c, x, s.szz, s.sxz),
                    chi,
                    rho_g,
                    &[lp, lm, -lp, -lm],
                );
            }
        }
    }

    #[test]
    fn continuum_riemann_variables_grow_by_eta_rho_g_along_characteristics() {
        let rho_g = 1.3;
        for (m, chi) in cases() {
            let (lp, lm) = m.slopes();
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                // Follow each characteristic inside the right half (x > 0 avoids the
                // centreline, where poured rays invert).
                for l in [lp, lm] {
                    let (x0, z0) = (0.5 * chi, 1.5);
                    let dz = 0.2;
                    let (x1, z1) = (x0 + l * dz, z0 + dz);
                    assert!(x1 > 0.0 && x1 < chi * z1);
                    let r = |x: f64, z: f64| {
                        let s = wedge_stress(&m, c, chi, rho_g, x, z).unwrap();
                        m.eta * s.szz + l * s.sxz
                    };
                    assert_relative_eq!(
                        r(x1, z1) - r(x0, z0),
                        m.eta * rho_g * dz,
                        max_relative = 1e-10
                    );
                }
            }
        }
    }

    #[test]
    fn continuum_characteristics_reproduce_symmetric_closed_form() {
        for (theta, chi) in [(20.0, 1.0), (30.0, 0.8), (40.0, 1.5), (10.0, 0.2)] {
            let c0 = (theta * DEG).tan();
            let m = OslModel::new(c0 * c0, 0.0);
            for c in [Construction::Sieved, Construction::Poured] {
                for h in [0.5, 1.0, 3.0] {
                    let rho_g = 2.0;
                    let xs = linspace(-1.05 * chi * h, 1.05 * chi * h, 211);
                    let prof = wedge_base_profile(&m, c, chi, rho_g, h, &xs).unwrap();
                    for (x, s) in xs.iter().zip(&prof) {
                        let exact = symmetric_wedge_szz(c0, chi, rho_g, *x, h).unwrap();
                        assert_abs_diff_eq!(s.szz, exact, epsilon = 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn continuum_characteristics_reproduce_poured_closed_form() {
        for (m, chi) in cases() {
            for h in [0.7, 2.0] {
                for x in linspace(-1.02 * chi * h, 1.02 * chi * h, 203) {
                    let s = wedge_stress(&m, Construction::Poured, chi, 1.4, x, h).unwrap();
                    let exact = poured_osl_wedge_szz(&m, chi, 1.4, x, h).unwrap();
                    assert_abs_diff_eq!(s.szz, exact, epsilon = 1e-9);
                }
            }
        }
    }

    #[test]
    fn continuum_total_forces_at_base() {
        for (m, chi) in cases() {
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                for (rho_g, h) in [(1.0, 1.0), (2.5, 0.4), (0.8, 6.0)] {
                    let w = rho_g * chi * h * h;
                    let bf = wedge_base_forces(&m, c, chi, rho_g, h).unwrap();
                    assert_relative_eq!(bf.vertical, w, max_relative = 1e-12);
                    assert_abs_diff_eq!(bf.horizontal, 0.0, epsilon = 1e-12 * w);
                    assert_abs_diff_eq!(bf.moment, 0.0, epsilon = 1e-12 * w * chi * h);
                    // Independent check: trapezoid on a fine uniform grid (no knowledge of
                    // the kinks); error O(Δx²) at the kinks.
                    let n = 20001;
                    let xs = linspace(-chi * h, chi * h, n);
                    let prof = wedge_base_profile(&m, c, chi, rho_g, h, &xs).unwrap();
                    let dx = 2.0 * chi * h / (n - 1) as f64;
                    let total: f64 = prof
                        .windows(2)
                        .map(|p| 0.5 * (p[0].szz + p[1].szz) * dx)
                        .sum();
                    assert_relative_eq!(total, w, max_relative = 1e-6);
                }
            }
        }
    }

    #[test]
    fn continuum_weak_radial_scaling() {
        for (m, chi) in cases() {
            for c in [Construction::Sieved, Construction::Poured] {
                if m.check_wedge(c, chi).is_err() {
                    continue;
                }
                let rho_g = 2.5;
                for h in [0.3, 1.0, 2.5, 7.0] {
                    for u in linspace(-1.1, 1.1, 45) {
                        let s = wedge_stress(&m, c, chi, rho_g, u * chi * h, h).unwrap();
                        let r = radial_shape(&m, c, chi, u).unwrap();
                        let scale = rho_g * h;
                        assert_abs_diff_eq!(s.szz, scale * r.szz, epsilon = 1e-12 * scale);
                        assert_abs_diff_eq!(s.sxz, scale * r.sxz, epsilon = 1e-12 * scale);
                        assert_abs_diff_eq!(s.sxx, scale * r.sxx, epsilon = 1e-12 * scale);
                    }
                }
            }
        }
    }

    fn max_szz(m: &OslModel, c: Construction, chi: f64) -> (f64, f64) {
        let xs = linspace(-chi, chi, 4001);
        let p = wedge_base_profile(m, c, chi, 1.0, 1.0, &xs).unwrap();
        let (i, s) = p
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.szz.total_cmp(&b.1.szz))
            .unwrap();
        (xs[i], s.szz)
    }

    #[test]
    fn continuum_poured_dip_hump_and_flat_top() {
        let poured = Construction::Poured;
        // μ < 0: central dip (FPA and a mirrored asymmetric lattice).
        for (m, chi) in [
            (OslModel::fpa(30.0 * DEG), 1.0 / (30.0 * DEG).tan()),
            (OslModel::fpa(35.0 * DEG), 1.0 / (35.0 * DEG).tan()),
            (OslModel::asymmetric(30.0 * DEG, 15.0 * DEG), 1.1),
        ] {
            assert!(m.mu < 0.0);
            let centre = wedge_stress(&m, poured, chi, 1.0, 0.0, 1.0).unwrap().szz;
            let (xmax, smax) = max_szz(&m, poured, chi);
            assert!(centre < smax - 1e-3, "no dip: {centre} vs {smax}");
            // The maximum sits where the outward characteristic from the apex meets the base.
            assert_abs_diff_eq!(xmax.abs(), m.slopes().0, epsilon = 1e-3);
        }
        // μ > 0: central hump (strict maximum at x = 0).
        let (m, chi) = (OslModel::asymmetric(15.0 * DEG, 30.0 * DEG), 1.1);
        let centre = wedge_stress(&m, poured, chi, 1.0, 0.0, 1.0).unwrap().szz;
        let (xmax, smax) = max_szz(&m, poured, chi);
        assert_abs_diff_eq!(xmax, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(centre, smax, epsilon = 1e-14);
        for x in [0.01, 0.1, 0.3] {
            let s = wedge_stress(&m, poured, chi, 1.0, x, 1.0).unwrap().szz;
            assert!(s < centre - 1e-4 * x);
        }
        // μ = 0: flat top of width 2 c0 h, neither dip nor hump.
        let (m, chi) = (OslModel::symmetric(25.0 * DEG), 1.2);
        let c0 = m.slopes().0;
        let centre = wedge_stress(&m, poured, chi, 1.0, 0.0, 1.0).unwrap().szz;
        let (_, smax) = max_szz(&m, poured, chi);
        assert_abs_diff_eq!(centre, smax, epsilon = 1e-12);
        for x in linspace(-c0, c0, 51) {
            let s = wedge_stress(&m, poured, chi, 1.0, x, 1.0).unwrap().szz;
            assert_abs_diff_eq!(s, centre, epsilon = 1e-12);
        }
    }

    #[test]
    fn continuum_poured_centreline_matching() {
        let (m, chi) = (OslModel::fpa(33.0 * DEG), 1.0 / (33.0 * DEG).tan());
        let c = Construction::Poured;
        let e = 1e-9;
        for z in [0.5, 1.0, 4.0] {
            let l = wedge_stress(&m, c, chi, 1.0, -e, z).unwrap();
            let r = wedge_stress(&m, c, chi, 1.0, e, z).unwrap();
            let o = wedge_stress(&m, c, chi, 1.0, 0.0, z).unwrap();
            assert_abs_diff_eq!(o.sxz, 0.0, epsilon = 1e-12 * z);
            assert_abs_diff_eq!(l.sxz, r.sxz, epsilon = 1e-8 * z);
            assert_abs_diff_eq!(l.sxx, r.sxx, epsilon = 1e-8 * z);
            assert_abs_diff_eq!(l.szz, r.szz, epsilon = 1e-8 * z);
            // Mirror symmetry.
            let a = wedge_stress(&m, c, chi, 1.0, 0.3 * z, z).unwrap();
            let b = wedge_stress(&m, c, chi, 1.0, -0.3 * z, z).unwrap();
            assert_abs_diff_eq!(a.szz, b.szz, epsilon = 1e-14 * z);
            assert_abs_diff_eq!(a.sxx, b.sxx, epsilon = 1e-14 * z);
            assert_abs_diff_eq!(a.sxz, -b.sxz, epsilon = 1e-14 * z);
        }
        // General matching conserves traction: with the returned σxz(0) and ησzz(0±) from the
        // incoming variables, σxx(0+) = σxx(0−) and σzz jumps by −2μσxz/η.
        let (lp, lm) = m.slopes();
        let (a, b) = (0.8, 0.3);
        let (rp, rl, sxz0) = centreline_matching(&m, a, b);
        let eszz_r = a - lm * sxz0;
        let eszz_l = b + lm * sxz0;
        assert_abs_diff_eq!(rp, eszz_r + lp * sxz0, epsilon = 1e-14);
        assert_abs_diff_eq!(rl, eszz_l - lp * sxz0, epsilon = 1e-14);
        let sxx_r = eszz_r + m.mu * sxz0;
        let sxx_l = eszz_l - m.mu * sxz0;
        assert_abs_diff_eq!(sxx_r, sxx_l, epsilon = 1e-14);
        assert_abs_diff_eq!(eszz_r - eszz_l, -2.0 * m.mu * sxz0, epsilon = 1e-14);
    }
}
