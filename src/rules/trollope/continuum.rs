//! Continuum limits of Trollope's rules: the three-characteristic wedge solution of Trollope's
//! rule ([`TrollopeModel`], [`trollope_wedge_stress`], the closed form [`trollope_wedge_szz`]) and
//! the OSL model of the rectified rule.

use crate::continuum::{
    finite, integrate_upward, positive, ContinuumError, ContinuumResult, OslModel, Stress,
};
use crate::rules::rule::{PointRay, PointRays, RowRay};
use serde::{Deserialize, Serialize};

/// The point-load response of Trollope's rule in an open medium (a slab), following the load
/// path.
///
/// * Given as **extra weight** (`via_weight`), a load `(fx, fz)` is shared by the grain's rule:
///   `fz/(1+k)` (vertical) down the outward diagonal `+tan θ`, `k fz/(1+k)` down the inward one
///   `−tan θ`, and `(1−k) tan θ fz/(1+k) − fx` horizontally along its own row toward −x (the
///   horizontal part of the load goes into the row).
/// * Pushed **through the contacts**, the load is resolved along the grain's two upper contacts
///   and carried straight on: `(fz + fx/tan θ)/2` down `+tan θ`, `(fz − fx/tan θ)/2` down
///   `−tan θ` (the unique decomposition along `(sin θ, cos θ)` and `(−sin θ, cos θ)`), and no row
///   force.
///
/// The row force is returned in both cases (zero through the contacts), so a walled slab's left
/// wall takes `−row` as its horizontal thrust either way.
pub fn trollope_point_rays(
    theta: f64,
    k: f64,
    fx: f64,
    fz: f64,
    depth: f64,
    via_weight: bool,
) -> PointRays {
    let t = theta.tan();
    let (out, inw, row, labels) = if via_weight {
        (
            fz / (1.0 + k),
            k * fz / (1.0 + k),
            (1.0 - k) * t * fz / (1.0 + k) - fx,
            [
                "diagonal {slope}: 1/(1+k) of the load".to_string(),
                "diagonal {slope}: k/(1+k)".to_string(),
            ],
        )
    } else {
        let (o, i) = (0.5 * (fz + fx / t), 0.5 * (fz - fx / t));
        let label = |f: f64| {
            if fx == 0.0 {
                "diagonal {slope}: half the load".to_string()
            } else {
                format!("diagonal {{slope}}: vertical {f:.3} (along the contacts)")
            }
        };
        (o, i, 0.0, [label(o), label(i)])
    };
    let [l_out, l_in] = labels;
    PointRays {
        rays: vec![
            PointRay {
                x_offset: t * depth,
                slope: t,
                fz: out,
                fx: t * out,
                width: 0.0,
                label: l_out,
            },
            PointRay {
                x_offset: -t * depth,
                slope: -t,
                fz: inw,
                fx: -t * inw,
                width: 0.0,
                label: l_in,
            },
        ],
        row: Some(RowRay {
            force: row,
            label: via_weight
                .then(|| format!("(1−k)tanθ/(1+k) = {:.3}", (1.0 - k) * t / (1.0 + k))),
        }),
    }
}

impl OslModel {
    /// Rectified Trollope rule (`rules::TrollopeRectified`), diagonals at `±theta`, share `k`:
    /// `η = tan²θ/k`, `μ = −tanθ (1−k)/k`, characteristics `λ+ = tanθ` (outward diagonal) and
    /// `λ− = −tanθ/k`; the same continuum as the asymmetric rule with `tanθR = tanθ`,
    /// `tanθL = tanθ/k`. `k = 1` is the symmetric rule.
    pub fn trollope_rectified(theta: f64, k: f64) -> Self {
        let t = theta.tan();
        OslModel {
            eta: t * t / k,
            mu: -t * (1.0 - k) / k,
        }
    }
}

/// Trollope's "clastic discontinua" rule (not an OSL model: three characteristic directions,
/// the two diagonals `dx/dz = ±tanθ` and the horizontal).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrollopeModel {
    /// Angle of the diagonal contacts from the vertical.
    pub theta: f64,
    /// Share parameter, `0 < k ≤ 1` (`k = 1` is the symmetric rule).
    pub k: f64,
}

impl TrollopeModel {
    fn check(&self, chi: f64) -> ContinuumResult<f64> {
        positive("theta", self.theta)?;
        if !(self.k > 0.0 && self.k <= 1.0) {
            return Err(ContinuumError::InvalidParameter {
                name: "k",
                value: self.k,
            });
        }
        positive("chi", chi)?;
        let t = self.theta.tan();
        if !(t > 0.0 && t < chi) {
            return Err(ContinuumError::RayOutsidePile { slope: t, chi });
        }
        Ok(t)
    }
}

/// Continuum stress of a Trollope wedge, with its three force-chain families.
///
/// Each diagonal family is a stress `τ e⊗e` along its direction, so a family carrying
/// vertical flux `F` contributes `σzz = F`, `σxz = ±T F`, `σxx = T² F`; the horizontal chains
/// contribute `σxx = r`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrollopeStress {
    /// Vertical force flux (per unit length) carried by the down-right diagonals (slope `+T`).
    pub down_right: f64,
    /// Vertical force flux carried by the down-left diagonals (slope `−T`).
    pub down_left: f64,
    /// Horizontal force per unit depth carried along the rows (`r`).
    pub horizontal: f64,
    /// Total stress: `σzz = F_dr + F_dl`, `σxz = T (F_dr − F_dl)`, `σxx = T² σzz + r`.
    pub stress: Stress,
}

/// Stress at `(x, z)` in a Trollope wedge, by integrating along its three characteristic
/// directions from the free surface.
///
/// In the continuum (per unit area, docs/physics.md, "Trollope's rule") the weight `ρg` enters the
/// *outward* diagonal (pointing away from the centreline) with vertical share `1/(1+k)` and
/// the inward one with `k/(1+k)` (forces `1/[c(1+k)]`, `k/[c(1+k)]` along the bonds), while
/// the horizontal row force grows by `(1 − k) T ρg/(1+k)` per unit length from the free
/// surface toward the centreline. This is exactly what force balance requires. Both halves
/// meet at `x = 0` with equal `r` (the wedge is symmetric, so the centre row is balanced).
pub fn trollope_wedge_stress(
    model: &TrollopeModel,
    chi: f64,
    rho_g: f64,
    x: f64,
    z: f64,
) -> ContinuumResult<TrollopeStress> {
    let t = model.check(chi)?;
    finite("rho_g", rho_g)?;
    finite("x", x)?;
    finite("z", z)?;
    Ok(trollope_unchecked(model.k, t, chi, rho_g, x, z))
}

fn trollope_unchecked(k: f64, t: f64, chi: f64, rho_g: f64, x: f64, z: f64) -> TrollopeStress {
    if z <= 0.0 || x.abs() > chi * z {
        return TrollopeStress {
            down_right: 0.0,
            down_left: 0.0,
            horizontal: 0.0,
            stress: Stress::default(),
        };
    }
    let outward = rho_g / (1.0 + k);
    let inward = rho_g * k / (1.0 + k);
    // Down-right chains are outward in the right half, inward in the left half.
    let down_right = integrate_upward(x, z, t, chi, inward, outward);
    let down_left = integrate_upward(x, z, -t, chi, outward, inward);
    // Row force: integrate dr = (1−k) T ρg/(1+k) dx' from the surface x' = ±χz to x.
    let horizontal = (1.0 - k) * t * rho_g / (1.0 + k) * (chi * z - x.abs());
    let szz = down_right + down_left;
    TrollopeStress {
        down_right,
        down_left,
        horizontal,
        stress: Stress {
            szz,
            sxz: t * (down_right - down_left),
            sxx: t * t * szz + horizontal,
        },
    }
}

/// Base profile of a Trollope wedge of height `height`: [`trollope_wedge_stress`] at each
/// `x` of `xs`.
pub fn trollope_wedge_base_profile(
    model: &TrollopeModel,
    chi: f64,
    rho_g: f64,
    height: f64,
    xs: &[f64],
) -> ContinuumResult<Vec<TrollopeStress>> {
    positive("height", height)?;
    xs.iter()
        .map(|&x| trollope_wedge_stress(model, chi, rho_g, x, height))
        .collect()
}

/// Closed form of docs/physics.md ("Trollope wedge"; *derived* there, confirmed by this module's tests) for `σzz`
/// at depth `h` in a Trollope wedge, `T = tanθ < χ`:
/// `ρg [2kχh/(χ+T) + (1−k)|x|/T]/(1+k)` for `|x| ≤ Th` (a V-shaped dip for `k < 1`),
/// `ρg (χh − |x|)[1/(χ−T) + k/(χ+T)]/(1+k)` for `Th ≤ |x| ≤ χh`, zero outside.
pub fn trollope_wedge_szz(
    model: &TrollopeModel,
    chi: f64,
    rho_g: f64,
    x: f64,
    h: f64,
) -> ContinuumResult<f64> {
    let t = model.check(chi)?;
    let k = model.k;
    finite("rho_g", rho_g)?;
    positive("h", h)?;
    let xa = finite("x", x)?.abs();
    Ok(if xa > chi * h {
        0.0
    } else if xa <= t * h {
        rho_g * (2.0 * k * chi * h / (chi + t) + (1.0 - k) * xa / t) / (1.0 + k)
    } else {
        rho_g * (chi * h - xa) * (1.0 / (chi - t) + k / (chi + t)) / (1.0 + k)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::symmetric_wedge_szz;
    use crate::continuum::test_util::{check_pde, linspace};
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// Force balance of the Trollope continuum stress (no OSL closure: σxx = T²σzz + r with an
    /// independent row force r).
    #[test]
    fn continuum_trollope_force_balance_and_total() {
        for (theta, k, chi) in [
            (30.0 * DEG, 0.5, 1.0),
            (20.0 * DEG, 0.2, 0.6),
            (35.0 * DEG, 1.0, 1.3),
        ] {
            let m = TrollopeModel { theta, k };
            let t = theta.tan();
            let rho_g = 1.6;
            check_pde(
                |x, z| trollope_wedge_stress(&m, chi, rho_g, x, z).unwrap().stress,
                |x, z, s| {
                    let r = trollope_wedge_stress(&m, chi, rho_g, x, z)
                        .unwrap()
                        .horizontal;
                    t * t * s.szz + r
                },
                chi,
                rho_g,
                &[t, -t],
            );
            for h in [0.5, 2.0] {
                let n = 40001;
                let xs = linspace(-chi * h, chi * h, n);
                let p = trollope_wedge_base_profile(&m, chi, rho_g, h, &xs).unwrap();
                let dx = 2.0 * chi * h / (n - 1) as f64;
                let fz: f64 = p
                    .windows(2)
                    .map(|q| 0.5 * (q[0].stress.szz + q[1].stress.szz) * dx)
                    .sum();
                let fx: f64 = p
                    .windows(2)
                    .map(|q| 0.5 * (q[0].stress.sxz + q[1].stress.sxz) * dx)
                    .sum();
                assert_relative_eq!(fz, rho_g * chi * h * h, max_relative = 1e-7);
                assert_abs_diff_eq!(fx, 0.0, epsilon = 1e-9);
                // Horizontal chains: zero at the surface, (1−k)Tρgχh/(1+k) at the centre.
                assert_abs_diff_eq!(p[0].horizontal, 0.0, epsilon = 1e-12);
                assert_relative_eq!(
                    p[n / 2].horizontal,
                    (1.0 - k) * t * rho_g * chi * h / (1.0 + k),
                    max_relative = 1e-12,
                    epsilon = 1e-15
                );
            }
        }
    }

    #[test]
    fn continuum_trollope_reproduces_closed_form_and_dip() {
        for (theta, k, chi) in [
            (30.0 * DEG, 0.5, 1.0),
            (20.0 * DEG, 0.2, 0.6),
            (35.0 * DEG, 0.9, 1.3),
            (30.0 * DEG, 1.0, 1.0),
        ] {
            let m = TrollopeModel { theta, k };
            let t = theta.tan();
            for h in [0.5, 1.0, 4.0] {
                let rho_g = 1.3;
                let xs = linspace(-1.05 * chi * h, 1.05 * chi * h, 211);
                let p = trollope_wedge_base_profile(&m, chi, rho_g, h, &xs).unwrap();
                for (x, s) in xs.iter().zip(&p) {
                    let exact = trollope_wedge_szz(&m, chi, rho_g, *x, h).unwrap();
                    assert_abs_diff_eq!(s.stress.szz, exact, epsilon = 1e-9);
                    if k == 1.0 {
                        let sym = symmetric_wedge_szz(t, chi, rho_g, *x, h).unwrap();
                        assert_abs_diff_eq!(s.stress.szz, sym, epsilon = 1e-9);
                        assert_abs_diff_eq!(s.horizontal, 0.0, epsilon = 1e-15);
                    }
                }
                let centre = trollope_wedge_szz(&m, chi, rho_g, 0.0, h).unwrap();
                let at_ray = trollope_wedge_szz(&m, chi, rho_g, t * h, h).unwrap();
                if k < 1.0 {
                    // V-shaped dip: slope (1−k)/(T(1+k)) ρg.
                    assert!(centre < at_ray);
                    assert_relative_eq!(
                        (at_ray - centre) / (t * h),
                        rho_g * (1.0 - k) / (t * (1.0 + k)),
                        max_relative = 1e-12
                    );
                } else {
                    assert_relative_eq!(centre, at_ray, max_relative = 1e-12);
                }
            }
        }
        assert!(
            trollope_wedge_szz(&TrollopeModel { theta: 0.5, k: 0.0 }, 1.0, 1.0, 0.0, 1.0).is_err()
        );
        assert!(
            trollope_wedge_szz(&TrollopeModel { theta: 0.9, k: 0.5 }, 1.0, 1.0, 0.0, 1.0).is_err()
        );
    }

    /// Both load paths conserve the load: the two diagonals carry `(fx + row, fz)` (the row force
    /// `row` is sent toward −x, so the grain's reaction adds it to the diagonals).
    #[test]
    fn trollope_point_rays_conserve_the_load_on_both_paths() {
        for (theta, k) in [(30.0 * DEG, 0.5), (20.0 * DEG, 0.2), (45.0 * DEG, 1.0)] {
            for (fx, fz) in [(0.0, 1.0), (0.3, 1.0), (-0.2, 0.7)] {
                for via_weight in [true, false] {
                    let r = trollope_point_rays(theta, k, fx, fz, 3.0, via_weight);
                    let row = r.row.as_ref().map_or(f64::NAN, |r| r.force);
                    let sx: f64 = r.rays.iter().map(|r| r.fx).sum();
                    let sz: f64 = r.rays.iter().map(|r| r.fz).sum();
                    assert_abs_diff_eq!(sz, fz, epsilon = 1e-15);
                    assert_abs_diff_eq!(sx - row, fx, epsilon = 1e-15);
                    if !via_weight {
                        assert_eq!(row, 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn trollope_stress_serializes() {
        let v = serde_json::json!({
            "trollope": trollope_wedge_stress(&TrollopeModel { theta: 0.5, k: 0.5 }, 1.0, 1.0, 0.1, 1.0).unwrap(),
        });
        assert!(serde_json::to_string(&v).is_ok());
    }
}
