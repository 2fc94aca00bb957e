//! Helpers shared by the continuum tests (and the rules' continuum tests).

#![allow(dead_code)]

use super::*;
use approx::assert_abs_diff_eq;

/// One degree in radians.
pub(crate) const DEG: f64 = std::f64::consts::PI / 180.0;

/// Wedge/model combinations used throughout: (model, chi).
pub(crate) fn cases() -> Vec<(OslModel, f64)> {
    vec![
        (OslModel::symmetric(25.0 * DEG), 1.2),
        (OslModel::symmetric(40.0 * DEG), 0.9),
        (OslModel::asymmetric(30.0 * DEG, 15.0 * DEG), 1.1), // μ < 0
        (OslModel::asymmetric(15.0 * DEG, 30.0 * DEG), 1.1), // μ > 0
        (OslModel::three_neighbour(35.0 * DEG, 0.4), 1.0),
        (OslModel::fpa(25.0 * DEG), 1.0 / (25.0 * DEG).tan()),
    ]
}

pub(crate) fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Checks force balance, the closure and the free-surface conditions of a stress field by
/// central differences away from the kinks (the field is piecewise linear, so the
/// differences are exact up to rounding).
pub(crate) fn check_pde<F: Fn(f64, f64) -> Stress>(
    field: F,
    closure: impl Fn(f64, f64, Stress) -> f64,
    chi: f64,
    rho_g: f64,
    kinks: &[f64],
) {
    let h = 1e-5;
    let mut checked = 0;
    for iz in 1..=7 {
        let z = 0.37 * iz as f64;
        for ix in 0..41 {
            let x = chi * z * (-0.98 + 1.96 * ix as f64 / 40.0);
            let near_kink = kinks
                .iter()
                .chain([0.0].iter())
                .any(|&l| (x - l * z).abs() < 10.0 * h * (1.0 + l.abs()));
            if near_kink {
                continue;
            }
            let dx =
                |f: &dyn Fn(Stress) -> f64| (f(field(x + h, z)) - f(field(x - h, z))) / (2.0 * h);
            let dz =
                |f: &dyn Fn(Stress) -> f64| (f(field(x, z + h)) - f(field(x, z - h))) / (2.0 * h);
            let fx = dx(&|s| s.sxx) + dz(&|s| s.sxz);
            let fz = dx(&|s| s.sxz) + dz(&|s| s.szz);
            assert_abs_diff_eq!(fx, 0.0, epsilon = 1e-6 * rho_g);
            assert_abs_diff_eq!(fz, rho_g, epsilon = 1e-6 * rho_g);
            let s = field(x, z);
            assert_abs_diff_eq!(s.sxx, closure(x, z, s), epsilon = 1e-12 * rho_g * z);
            checked += 1;
        }
        // Traction-free surfaces x = ±χz: σ·n = 0 (here all components vanish).
        for side in [-1.0, 1.0] {
            let s = field(side * chi * z, z);
            for c in [s.szz, s.sxz, s.sxx] {
                assert_abs_diff_eq!(c, 0.0, epsilon = 1e-12 * rho_g * z);
            }
        }
    }
    assert!(checked > 200);
}
