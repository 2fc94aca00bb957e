//! The point-load (Green) response of an OSL medium: a force resolved along the two
//! characteristics through the load, refracted at the centreline of a poured wedge.

use super::{finite, non_negative, ContinuumResult, OslModel};
use serde::{Deserialize, Serialize};

/// Continuum point-load (Green) response of an OSL medium: one of the rays.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ray {
    /// Slope `dx/dz` of the ray at the depth considered.
    pub slope: f64,
    /// Horizontal position of the ray relative to the load point, at the depth considered.
    pub x_offset: f64,
    /// Horizontal component of the force carried (`= slope · fz`).
    pub fx: f64,
    /// Vertical component of the force carried (negative: tensile ray).
    pub fz: f64,
}

/// Response to a point force `(fx, fz)` in a **sieved** (unmirrored) OSL medium, or in a
/// poured one for a load whose rays do not reach the centreline (else use
/// [`point_response_poured`]): the force is resolved along the two downward characteristics
/// through the load point, `[λ+ ray, λ− ray]`, each carrying a force along itself, at
/// `depth_below` (≥ 0) below the load. The stress field is `σ = Σ f (λ², λ; λ, 1) δ(x − x_ray)`.
pub fn point_response(
    model: &OslModel,
    fx: f64,
    fz: f64,
    depth_below: f64,
) -> ContinuumResult<[Ray; 2]> {
    model.check()?;
    finite("fx", fx)?;
    finite("fz", fz)?;
    let d = non_negative("depth_below", depth_below)?;
    let (lp, lm) = model.slopes();
    let (fp, fm) = model.ray_forces(fx, fz);
    let ray = |l: f64, f: f64| Ray {
        slope: l,
        x_offset: l * d,
        fx: l * f,
        fz: f,
    };
    Ok([ray(lp, fp), ray(lm, fm)])
}

/// Response to a point force `(fx, fz)` applied at horizontal position `x0` (relative to the
/// centreline) in a **poured** OSL medium, at `depth_below` below the load. For `x0 > 0` the
/// rays have slopes `λ+` (outward) and `λ−` (inward); the inward ray meets the centreline at
/// depth `x0/|λ−|` below the load and there splits, by force balance at the junction, into an
/// outward ray on each side: `f (1 + λ−/λ+)/2` on slope `λ+` and `f (1 − λ−/λ+)/2` on slope
/// `−λ+` (vertical components). Mirror image for `x0 < 0`; a load exactly on the centreline
/// goes directly onto the two outward rays `±λ+`. Returns 2 rays, or 3 after a split (the
/// two refracted rays last: right then left); `x_offset` is relative to `x0`.
pub fn point_response_poured(
    model: &OslModel,
    x0: f64,
    fx: f64,
    fz: f64,
    depth_below: f64,
) -> ContinuumResult<Vec<Ray>> {
    model.check()?;
    let x0 = finite("x0", x0)?;
    finite("fx", fx)?;
    finite("fz", fz)?;
    let d = non_negative("depth_below", depth_below)?;
    if x0 < 0.0 {
        let rays = point_response_poured(model, -x0, -fx, fz, d)?;
        return Ok(rays
            .into_iter()
            .map(|r| Ray {
                slope: -r.slope,
                x_offset: -r.x_offset,
                fx: -r.fx,
                fz: r.fz,
            })
            .collect());
    }
    let (lp, lm) = model.slopes();
    // Force (fx, fz) delivered at the centreline, `since` above the depth considered, at
    // horizontal offset `at` from the load: onto the outward rays ±λ+ by force balance,
    // fa + fb = fz, λ+ (fa − fb) = fx.
    let on_centreline = |fx: f64, fz: f64, since: f64, at: f64| {
        let fa = 0.5 * (fz + fx / lp);
        let fb = 0.5 * (fz - fx / lp);
        [
            Ray {
                slope: lp,
                x_offset: at + lp * since,
                fx: lp * fa,
                fz: fa,
            },
            Ray {
                slope: -lp,
                x_offset: at - lp * since,
                fx: -lp * fb,
                fz: fb,
            },
        ]
    };
    if x0 == 0.0 {
        return Ok(on_centreline(fx, fz, d, 0.0).to_vec());
    }
    let (fp, fm) = model.ray_forces(fx, fz);
    let outward = Ray {
        slope: lp,
        x_offset: lp * d,
        fx: lp * fp,
        fz: fp,
    };
    let d_cross = x0 / (-lm);
    if d <= d_cross {
        Ok(vec![
            outward,
            Ray {
                slope: lm,
                x_offset: lm * d,
                fx: lm * fm,
                fz: fm,
            },
        ])
    } else {
        let [r, l] = on_centreline(lm * fm, fm, d - d_cross, -x0);
        Ok(vec![outward, r, l])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuum::test_util::*;
    use crate::continuum::*;
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    #[test]
    fn continuum_point_response_two_rays() {
        let (tl, tr) = (32.0 * DEG, 18.0 * DEG);
        let m = OslModel::asymmetric(tl, tr);
        for (fx, fz) in [(0.0, 1.0), (0.3, 1.0), (-0.7, 0.4), (2.0, 0.1)] {
            let d = 2.5;
            let [p, q] = point_response(&m, fx, fz, d).unwrap();
            // Force conservation and forces along the rays.
            assert_abs_diff_eq!(p.fx + q.fx, fx, epsilon = 1e-14);
            assert_abs_diff_eq!(p.fz + q.fz, fz, epsilon = 1e-14);
            for r in [p, q] {
                assert_abs_diff_eq!(r.fx, r.slope * r.fz, epsilon = 1e-15);
                assert_abs_diff_eq!(r.x_offset, r.slope * d, epsilon = 1e-15);
            }
            // Asymmetric two-neighbour lattice rule (docs/physics.md, "Asymmetric two-neighbour rule"): bond forces f_L, f_R along
            // (−sinθL, cosθL) and (sinθR, cosθR).
            let s = (tl + tr).sin();
            let f_l = (fz * tr.sin() - fx * tr.cos()) / s;
            let f_r = (fz * tl.sin() + fx * tl.cos()) / s;
            assert_relative_eq!(p.slope, tr.tan(), max_relative = 1e-14);
            assert_relative_eq!(q.slope, -tl.tan(), max_relative = 1e-14);
            assert_abs_diff_eq!(p.fz, f_r * tr.cos(), epsilon = 1e-14);
            assert_abs_diff_eq!(p.fx, f_r * tr.sin(), epsilon = 1e-14);
            assert_abs_diff_eq!(q.fz, f_l * tl.cos(), epsilon = 1e-14);
            assert_abs_diff_eq!(q.fx, -f_l * tl.sin(), epsilon = 1e-14);
        }
        // A large sideways push makes one ray tensile.
        let [_, q] = point_response(&m, 2.0, 0.1, 1.0).unwrap();
        assert!(q.fz < 0.0);
    }

    #[test]
    fn continuum_point_response_poured_crossing() {
        let m = OslModel::fpa(33.0 * DEG);
        let (lp, lm) = m.slopes();
        let (x0, fx, fz) = (0.6, 0.2, 1.0);
        let d_cross = x0 / -lm;
        let before = point_response_poured(&m, x0, fx, fz, 0.5 * d_cross).unwrap();
        assert_eq!(before.len(), 2);
        assert_eq!(
            before,
            point_response(&m, fx, fz, 0.5 * d_cross).unwrap().to_vec()
        );
        for d in [1.2 * d_cross, 5.0] {
            let rays = point_response_poured(&m, x0, fx, fz, d).unwrap();
            assert_eq!(rays.len(), 3);
            let sx: f64 = rays.iter().map(|r| r.fx).sum();
            let sz: f64 = rays.iter().map(|r| r.fz).sum();
            assert_abs_diff_eq!(sx, fx, epsilon = 1e-14);
            assert_abs_diff_eq!(sz, fz, epsilon = 1e-14);
            // Refracted rays leave the centreline at depth d_cross below the load.
            assert_abs_diff_eq!(rays[1].x_offset, -x0 + lp * (d - d_cross), epsilon = 1e-14);
            assert_abs_diff_eq!(rays[2].x_offset, -x0 - lp * (d - d_cross), epsilon = 1e-14);
            for r in &rays {
                assert_abs_diff_eq!(r.fx, r.slope * r.fz, epsilon = 1e-15);
            }
        }
        // Consistency with the field-level centreline matching: a δ-ray of vertical force f
        // on the inward family has R− = f(λ+ − λ−) per unit depth on x = 0; the outgoing
        // Riemann variables must equal the split forces times (λ+ − λ−).
        let rays = point_response_poured(&m, x0, fx, fz, 5.0).unwrap();
        let f_in = m.ray_forces(fx, fz).1;
        let (out_r, out_l, _) = centreline_matching(&m, f_in * (lp - lm), 0.0);
        assert_relative_eq!(out_r, rays[1].fz * (lp - lm), max_relative = 1e-12);
        assert_relative_eq!(out_l, rays[2].fz * (lp - lm), max_relative = 1e-12);
        // μ = 0: no refraction, the inward ray simply continues.
        let s = OslModel::symmetric(30.0 * DEG);
        let rays = point_response_poured(&s, x0, fx, fz, 5.0).unwrap();
        assert_abs_diff_eq!(rays[1].fz, 0.0, epsilon = 1e-15);
        let straight = point_response(&s, fx, fz, 5.0).unwrap()[1];
        assert_abs_diff_eq!(rays[2].fz, straight.fz, epsilon = 1e-14);
        assert_abs_diff_eq!(rays[2].x_offset, straight.x_offset, epsilon = 1e-13);
        // Mirror image and a load on the centreline.
        let l = point_response_poured(&m, -x0, -fx, fz, 5.0).unwrap();
        let r = point_response_poured(&m, x0, fx, fz, 5.0).unwrap();
        for (a, b) in l.iter().zip(&r) {
            assert_abs_diff_eq!(a.x_offset, -b.x_offset, epsilon = 1e-14);
            assert_abs_diff_eq!(a.fz, b.fz, epsilon = 1e-14);
        }
        let c = point_response_poured(&m, 0.0, fx, fz, 1.0).unwrap();
        assert_eq!(c.len(), 2);
        assert_abs_diff_eq!(c[0].fx + c[1].fx, fx, epsilon = 1e-14);
        assert_abs_diff_eq!(c[0].fz + c[1].fz, fz, epsilon = 1e-14);
    }

    /// Superposing the point responses of all weight elements of the wedge reproduces the
    /// characteristic solution of the base profile (bin averages). The discretisation is a
    /// midpoint rule in depth with each element spread uniformly over its width, so the
    /// error is O(δ²) away from kinks and O(δ/Δ) relative in the bins containing kinks.
    /// (In a symmetric wedge only the sum of the two split shares at the centreline matters;
    /// the split itself is tested by force balance in `continuum_point_response_poured_crossing`.)
    #[test]
    fn continuum_green_superposition_reproduces_wedge() {
        let (h, nz, nbins) = (1.0, 600usize, 40usize);
        let dz = h / nz as f64;
        for (m, chi, c) in [
            (
                OslModel::fpa(33.0 * DEG),
                1.0 / (33.0 * DEG).tan(),
                Construction::Poured,
            ),
            (
                OslModel::asymmetric(15.0 * DEG, 30.0 * DEG),
                1.1,
                Construction::Poured,
            ),
            (
                OslModel::asymmetric(30.0 * DEG, 15.0 * DEG),
                1.1,
                Construction::Sieved,
            ),
        ] {
            let width = 2.0 * chi * h;
            let bw = width / nbins as f64;
            let mut bins = vec![0.0; nbins];
            let mut deposit = |xa: f64, xb: f64, f: f64| {
                // Spread force f uniformly over [xa, xb] at the base.
                let (lo, hi) = if xa < xb { (xa, xb) } else { (xb, xa) };
                for (i, bin) in bins.iter_mut().enumerate() {
                    let b0 = -chi * h + i as f64 * bw;
                    let ov = (hi.min(b0 + bw) - lo.max(b0)).max(0.0);
                    if hi > lo {
                        *bin += f * ov / (hi - lo);
                    }
                }
            };
            for iz in 0..nz {
                let z = (iz as f64 + 0.5) * dz;
                let half = chi * z;
                let nx = 2 * ((half / dz).ceil() as usize).max(1);
                let wx = 2.0 * half / nx as f64;
                for ix in 0..nx {
                    let (xa, xb) = (-half + ix as f64 * wx, -half + (ix + 1) as f64 * wx);
                    let w = wx * dz; // ρg = 1
                                     // Sub-sample each element so that split rays are resolved.
                    let ns = 4;
                    for s in 0..ns {
                        let sa = xa + (xb - xa) * s as f64 / ns as f64;
                        let sb = xa + (xb - xa) * (s + 1) as f64 / ns as f64;
                        let xm = 0.5 * (sa + sb);
                        let rays = match c {
                            Construction::Poured => {
                                point_response_poured(&m, xm, 0.0, w / ns as f64, h - z).unwrap()
                            }
                            Construction::Sieved => point_response(&m, 0.0, w / ns as f64, h - z)
                                .unwrap()
                                .to_vec(),
                        };
                        for r in rays {
                            let x = xm + r.x_offset;
                            let half_w = 0.5 * (sb - sa);
                            deposit(x - half_w, x + half_w, r.fz);
                        }
                    }
                }
            }
            let total: f64 = bins.iter().sum();
            assert_relative_eq!(total, chi * h * h, max_relative = 1e-9);
            let mut max_err: f64 = 0.0;
            for (i, b) in bins.iter().enumerate() {
                let b0 = -chi * h + i as f64 * bw;
                let xs = linspace(b0, b0 + bw, 201);
                let p = wedge_base_profile(&m, c, chi, 1.0, h, &xs).unwrap();
                let avg: f64 = p
                    .windows(2)
                    .map(|q| 0.5 * (q[0].szz + q[1].szz))
                    .sum::<f64>()
                    / 200.0;
                max_err = max_err.max((b / bw - avg).abs());
            }
            // σzz ~ 1 here; measured max error 4e-6 to 1.4e-5 (nz = 600), tolerance 1e-4.
            assert!(max_err < 1e-4, "{m:?} {c:?}: max bin error {max_err}");
        }
    }
}
