//! The OSL theory of a cone of repose (docs/cone-theory.md): global equilibrium by an
//! independent quadrature, the traction-free surface, the equilibrium equations by finite
//! differences, the planar solver against the wedge's closed forms, and the dip of the poured
//! cone against the flat top of the sieved one.

use forcelattice::continuum::cone::{solve_cone, ConeSolution, Geometry, Hoop};
use forcelattice::continuum::{
    poured_osl_wedge_szz, symmetric_wedge_szz, wedge_stress, Construction, OslModel,
};
use forcelattice::numerics::quadrature::gauss_legendre;
use forcelattice::theory::cone::{
    cone_base_profile, fpa_closure, triangular_symmetric_closure, ConeBaseProfile,
};
use std::f64::consts::PI;

const DEG: f64 = PI / 180.0;

const HOOPS: [Hoop; 3] = [Hoop::EqualsRadial, Hoop::NoShear, Hoop::Linear(-0.4)];

/// (closure, construction, χ) of the cones the tests solve.
fn cones() -> Vec<(OslModel, Construction, f64)> {
    let mut out = Vec::new();
    for phi_deg in [30.0, 32.5, 35.0] {
        let chi = 1.0 / (phi_deg * DEG).tan();
        out.push((fpa_closure(phi_deg * DEG), Construction::Poured, chi));
        out.push((OslModel::new(1.0, 0.0), Construction::Sieved, chi));
    }
    out.push((
        triangular_symmetric_closure(35.0 * DEG),
        Construction::Sieved,
        1.2,
    ));
    out.push((
        OslModel::asymmetric(35.0 * DEG, 20.0 * DEG),
        Construction::Poured,
        1.3,
    ));
    out
}

fn profile(m: &OslModel, hoop: Hoop, c: Construction, chi: f64, r: &[f64]) -> ConeBaseProfile {
    cone_base_profile(m, hoop, chi, c, r).unwrap()
}

/// `2π ∫ σzz r dr / (ρg h³)` by Gauss–Legendre in the variables that make the profile smooth
/// (`u = λ+/(1 + e^{−s})` inside the apex characteristic, `u = λ+ + (χ − λ+) e^{−t}` outside),
/// from the profile at the nodes only.
fn base_integral(m: &OslModel, hoop: Hoop, c: Construction, chi: f64) -> f64 {
    let lp = m.slopes().0;
    let rule = gauss_legendre(20);
    let (mut us, mut ws) = (Vec::new(), Vec::new());
    for k in 0..40 {
        // inner: s in [−40 + 2k, −38 + 2k]
        let (a, b) = (-40.0 + 2.0 * k as f64, -38.0 + 2.0 * k as f64);
        for &(x, w) in &rule {
            let s = 0.5 * (a + b) + 0.5 * (b - a) * x;
            let u = lp / (1.0 + (-s).exp());
            let du = u * (lp / (1.0 + s.exp())) / lp;
            us.push(u);
            ws.push(0.5 * (b - a) * w * 2.0 * PI * u * du);
        }
    }
    for k in 0..20 {
        let (a, b) = (2.0 * k as f64, 2.0 * k as f64 + 2.0);
        for &(x, w) in &rule {
            let t = 0.5 * (a + b) + 0.5 * (b - a) * x;
            let d = (chi - lp) * (-t).exp();
            us.push(lp + d);
            ws.push(0.5 * (b - a) * w * 2.0 * PI * (lp + d) * d);
        }
    }
    let p = profile(m, hoop, c, chi, &us);
    p.sigma_zz.iter().zip(&ws).map(|(s, w)| s * w).sum()
}

#[test]
fn cone_base_carries_the_weight_by_independent_quadrature() {
    for (m, c, chi) in cones() {
        for hoop in HOOPS {
            let weight = PI * chi * chi / 3.0;
            let q = base_integral(&m, hoop, c, chi);
            assert!(
                ((q - weight) / weight).abs() < 1e-9,
                "{m:?} {hoop:?}: quadrature {q} vs weight {weight}"
            );
            let p = profile(&m, hoop, c, chi, &[]);
            assert!((p.weight - weight).abs() < 1e-15);
            assert!(((p.base_force - weight) / weight).abs() < 1e-9);
        }
    }
    // The brief's form: at repose, π h³ cot²φ ρg/3.
    let phi = 33.0 * DEG;
    let p = profile(
        &fpa_closure(phi),
        Hoop::EqualsRadial,
        Construction::Poured,
        1.0 / phi.tan(),
        &[],
    );
    assert!((p.weight - PI / (3.0 * phi.tan().powi(2))).abs() < 1e-14);
}

#[test]
fn free_surface_is_traction_free() {
    for (m, c, chi) in cones() {
        for hoop in HOOPS {
            let eps = [1e-4, 1e-6];
            let r: Vec<f64> = eps.iter().map(|e| chi * (1.0 - e)).chain([chi]).collect();
            let p = profile(&m, hoop, c, chi, &r);
            // Traction on the surface r = χz, normal ∝ (1, −χ): (σrr − χσrz, σrz − χσzz).
            let tr = |i: usize| {
                let a = p.sigma_rr[i] - chi * p.sigma_rz[i];
                let b = p.sigma_rz[i] - chi * p.sigma_zz[i];
                a.hypot(b)
            };
            assert_eq!(tr(2), 0.0);
            assert_eq!(p.sigma_phiphi[2], 0.0);
            // O(ε) as the surface is approached, with a bounded coefficient.
            assert!(tr(1) < 1e-5, "{}", tr(1));
            assert!(tr(1) < 2e-2 * tr(0) + 1e-12, "{} {}", tr(0), tr(1));
        }
    }
}

/// Stress over ρg at `(r, z)` from the self-similar solution.
fn field(sol: &ConeSolution, r: f64, z: f64) -> [f64; 4] {
    let s = sol.shape(&[r / z]).unwrap()[0];
    [s.szz * z, s.srz * z, s.srr * z, s.sphiphi * z]
}

#[test]
fn cone_satisfies_the_equilibrium_equations_and_closures() {
    for (m, c, chi) in cones() {
        let _ = c;
        for hoop in HOOPS {
            for geometry in [Geometry::Axisymmetric, Geometry::Planar] {
                let sol = solve_cone(&m, hoop, chi, geometry).unwrap();
                let g = if geometry == Geometry::Planar {
                    0.0
                } else {
                    1.0
                };
                let lp = sol.slopes.0;
                let e = 5e-5;
                let mut checked = 0;
                for z in [0.6, 1.0, 2.3] {
                    for i in 1..40 {
                        let u = chi * i as f64 / 40.0;
                        if (u - lp).abs() < 0.05 || chi - u < 0.03 {
                            continue;
                        }
                        let r = u * z;
                        let (rp, rm) = (field(&sol, r + e, z), field(&sol, r - e, z));
                        let (zp, zm) = (field(&sol, r, z + e), field(&sol, r, z - e));
                        let d = |a: [f64; 4], b: [f64; 4], k: usize| (a[k] - b[k]) / (2.0 * e);
                        let s = field(&sol, r, z);
                        let radial = d(rp, rm, 2) + d(zp, zm, 1) + g * (s[2] - s[3]) / r;
                        let vertical = d(rp, rm, 1) + d(zp, zm, 0) + g * s[1] / r;
                        assert!(radial.abs() < 1e-6, "{m:?} {hoop:?} u {u} z {z}: {radial}");
                        assert!((vertical - 1.0).abs() < 1e-6, "{m:?} u {u}: {vertical}");
                        assert!((s[2] - m.eta * s[0] - m.mu * s[1]).abs() < 1e-12 * z);
                        let nu = hoop.nu(m.mu);
                        assert!((s[3] - m.eta * s[0] - nu * s[1]).abs() < 1e-12 * z);
                        checked += 1;
                    }
                }
                assert!(checked > 80);
            }
        }
    }
}

#[test]
fn planar_geometry_reproduces_the_wedge_solutions() {
    for phi_deg in [25.0, 30.0, 33.0, 35.0] {
        let phi = phi_deg * DEG;
        let chi = 1.0 / phi.tan();
        for m in [
            fpa_closure(phi),
            OslModel::asymmetric(40.0 * DEG, 20.0 * DEG),
            OslModel::asymmetric(15.0 * DEG, 30.0 * DEG),
        ] {
            if m.check_wedge(Construction::Poured, chi).is_err() {
                continue;
            }
            let sol = solve_cone(&m, Hoop::EqualsRadial, chi, Geometry::Planar).unwrap();
            let xs: Vec<f64> = (0..=200)
                .map(|i| -1.01 * chi + 2.02 * chi * i as f64 / 200.0)
                .collect();
            for (x, s) in xs.iter().zip(sol.shape(&xs).unwrap()) {
                let want = poured_osl_wedge_szz(&m, chi, 1.0, *x, 1.0).unwrap();
                assert!(
                    (s.szz - want).abs() < 1e-9,
                    "{m:?} x {x}: {} vs {want}",
                    s.szz
                );
                let w = wedge_stress(&m, Construction::Poured, chi, 1.0, x.abs(), 1.0).unwrap();
                assert!((s.srz - w.sxz).abs() < 1e-9 && (s.srr - w.sxx).abs() < 1e-9);
            }
            assert!((sol.base_force - chi).abs() < 1e-9 * chi);
        }
        // The symmetric rule (sieved wedge): flat top χh/(χ + c0).
        for theta in [20.0, 30.0, 40.0] {
            let c0 = (theta * DEG).tan();
            if c0 >= chi {
                continue;
            }
            let sol = solve_cone(
                &OslModel::new(c0 * c0, 0.0),
                Hoop::EqualsRadial,
                chi,
                Geometry::Planar,
            )
            .unwrap();
            let xs: Vec<f64> = (0..=100).map(|i| chi * i as f64 / 100.0).collect();
            for (x, s) in xs.iter().zip(sol.shape(&xs).unwrap()) {
                let want = symmetric_wedge_szz(c0, chi, 1.0, *x, 1.0).unwrap();
                assert!((s.szz - want).abs() < 1e-9, "theta {theta} x {x}");
            }
        }
    }
}

#[test]
fn poured_cone_has_a_dip_and_sieved_cone_none() {
    for phi_deg in [30.0, 31.0, 32.0, 33.0, 34.0, 35.0] {
        let phi = phi_deg * DEG;
        let chi = 1.0 / phi.tan();
        let r: Vec<f64> = (0..=200).map(|i| chi * i as f64 / 200.0).collect();
        let p = profile(
            &fpa_closure(phi),
            Hoop::EqualsRadial,
            Construction::Poured,
            chi,
            &r,
        );
        assert!(p.dip && !p.tensile, "phi {phi_deg}");
        assert!(
            p.centre_over_peak < 0.7 && p.centre_over_peak > 0.5,
            "{}",
            p.centre_over_peak
        );
        // The ring of maximum lies beyond the apex characteristic (the wedge's peak is on it).
        assert!(p.peak_r_over_h > p.slopes[0] && p.peak_r_over_h < chi);
        for s in &p.sigma_zz {
            assert!(*s <= p.peak + 1e-12);
        }
        // Sieved, the same η and μ = 0: no dip, σzz never rises outward.
        for m in [
            OslModel::new(1.0, 0.0),
            triangular_symmetric_closure(40.0 * DEG),
        ] {
            let s = profile(&m, Hoop::EqualsRadial, Construction::Sieved, chi, &r);
            assert!(!s.dip && !s.tensile && s.peak_r_over_h == 0.0);
            assert_eq!(s.centre_over_peak, 1.0);
            for w in s.sigma_zz.windows(2) {
                assert!(w[1] <= w[0] + 1e-10);
            }
        }
    }
}

#[test]
fn the_hoop_closure_without_shear_pulls_under_a_poured_cone() {
    // σφφ = η σzz with the FPA closure: σzz < 0 at the axis; the tool says so.
    for phi_deg in [30.0, 35.0] {
        let phi = phi_deg * DEG;
        let chi = 1.0 / phi.tan();
        let p = profile(
            &fpa_closure(phi),
            Hoop::NoShear,
            Construction::Poured,
            chi,
            &[0.0],
        );
        assert!(p.centre < 0.0 && p.tensile, "{}", p.centre);
        assert!(p.note.starts_with("WARNING"));
        let ok = profile(
            &fpa_closure(phi),
            Hoop::EqualsRadial,
            Construction::Poured,
            chi,
            &[0.0],
        );
        assert!(!ok.note.contains("WARNING"));
    }
}

#[test]
fn axis_slope_matches_the_series_at_the_regular_singular_point() {
    // At u = 0: S_zz'(0) = −(2μ − ν)(η − P)/(2η²), P = η S_zz(0) (docs/cone-theory.md): a
    // conical point (the V of the dip) unless ν = 2μ or μ = ν = 0.
    for (m, chi) in [
        (fpa_closure(30.0 * DEG), 1.0 / (30.0 * DEG).tan()),
        (OslModel::asymmetric(35.0 * DEG, 20.0 * DEG), 1.3),
        (OslModel::new(0.8, 0.0), 1.2),
    ] {
        for hoop in HOOPS.into_iter().chain([Hoop::Linear(2.0 * m.mu)]) {
            let sol = solve_cone(&m, hoop, chi, Geometry::Axisymmetric).unwrap();
            let s = sol.shape(&[1e-6, 2e-6]).unwrap();
            let slope = (s[1].szz - s[0].szz) / 1e-6;
            let p = m.eta * sol.centre();
            let nu = hoop.nu(m.mu);
            let want = -(2.0 * m.mu - nu) * (m.eta - p) / (2.0 * m.eta * m.eta);
            assert!(
                (slope - want).abs() < 1e-4,
                "{m:?} {hoop:?}: {slope} vs {want}"
            );
        }
    }
}
