//! The continuum OSL limit: coarse-grained stress fields, theory, and the automatic comparison.
//!
//! Numbers quoted in comments were measured with `cargo test --release --test continuum_limit
//! -- --nocapture` (each test prints what it measured).

mod common;
use common::osl::*;
use forcelattice::coarse_graining::StressField;
use forcelattice::continuum::OslModel;
use forcelattice::engine::Outcome;
use forcelattice::rules::{self as rule_kit};
use forcelattice::theory::{self};
use serde_json::{json, Value};

fn field(out: &Outcome) -> &StressField {
    let f = out.field.as_ref().expect("field recorded");
    assert!(!f.is_sampled());
    f
}

/// Largest |σxx − η σzz − μ s σxz| over a bin's scale |σxx| + η|σzz| + |μ σxz| (at least 10⁻³
/// of the field's largest |σzz|), over the bins
/// `keep` selects (s = sign(x) if `poured`). Returns (worst relative residual, bins checked).
fn osl_residual(
    f: &StressField,
    eta: f64,
    mu: f64,
    poured: bool,
    keep: impl Fn(usize) -> bool,
) -> (f64, usize) {
    let (mut worst, mut n) = (0.0f64, 0);
    let global = f
        .sigma_zz()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for i in 0..f.len() {
        if !keep(i) {
            continue;
        }
        let s = if poured { f.x()[i].signum() } else { 1.0 };
        let (zz, xx, xz) = (f.sigma_zz()[i], f.sigma_xx()[i], f.sigma_xz()[i]);
        let r = xx - eta * zz - mu * s * xz;
        let scale = xx.abs() + eta * zz.abs() + (mu * xz).abs();
        if scale < 1e-12 * global {
            continue; // empty bin (light cone)
        }
        // rounding is relative to the contributions summed, not to their (possibly cancelling)
        // net: measure residuals against at least 10⁻³ of the field's largest σzz
        worst = worst.max(r.abs() / scale.max(1e-3 * global));
        n += 1;
    }
    (worst, n)
}

#[test]
fn two_neighbour_rules_obey_osl_bin_by_bin() {
    let box_bins = json!({"field": {"bin_layers": 7, "bin_columns": 5}});
    let gauss = json!({"field": {"bin_layers": 5, "bin_columns": 3, "kernel": "gaussian",
                                 "sigma_columns": 2.0}});
    let sqrt3 = 3f64.sqrt();
    let point = json!({"grain_weight": 0.0,
                       "point_loads": [{"x": 3.0, "layer": 4, "fx": 0.3, "fz": 1.0}]});
    let cases = vec![
        (
            wedge(150, sqrt3, "sieved"),
            json!({"kind": "symmetric", "theta_deg": 30}),
            json!({}),
            false,
        ),
        (
            wedge(150, 1.5, "sieved"),
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            json!({}),
            false,
        ),
        (
            wedge(150, sqrt3, "poured"),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
            json!({}),
            true,
        ),
        (wedge(150, fpa_chi(), "poured"), fpa_rule(), json!({}), true),
        (
            json!({"kind": "wedge", "layers": 150, "surface_slope": fpa_chi(), "construction": "poured", "symmetry": "half"}),
            fpa_rule(),
            json!({}),
            true,
        ),
        (
            wedge(150, sqrt3, "poured"),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
            point.clone(),
            true,
        ),
        (
            json!({"kind": "slab", "width": 301, "layers": 120}),
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            point.clone(),
            false,
        ),
        (
            json!({"kind": "slab", "width": 60, "layers": 120, "sides": "walls"}),
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            json!({}),
            false,
        ),
    ];
    for (lattice, rule, load, poured) in cases {
        let sc = scenario_with(lattice.clone(), rule.clone(), load.clone(), json!({}));
        let m = sc.rule.osl_model().unwrap().unwrap();
        // Box bins: every bin, the free surface and the centreline included.
        let r = run_full(
            lattice.clone(),
            rule.clone(),
            load.clone(),
            box_bins.clone(),
        );
        let f = field(&r.out);
        let (worst, n) = osl_residual(f, m.eta, m.mu, poured, |_| true);
        println!("{rule} {lattice} {load}: box bins {n}, worst relative residual {worst:.2e}");
        assert!(n > 50, "too few bins checked: {n}");
        assert!(worst < 1e-12, "{rule} {lattice}: OSL residual {worst:e}");
        // Gaussian kernel: a poured pile's halves mix within 5σ of the centreline.
        let r = run_full(lattice.clone(), rule.clone(), load, gauss.clone());
        let f = field(&r.out);
        let band = 5.0 * f.sigma.unwrap();
        let (worst, n) = osl_residual(f, m.eta, m.mu, poured, |i| {
            let (lo, hi) = f.x_range(i);
            !poured || hi <= -band || lo >= band
        });
        assert!(n > 50);
        assert!(worst < 1e-12, "{rule} gaussian: OSL residual {worst:e}");
        if poured {
            let (mixed, _) = osl_residual(f, m.eta, m.mu, poured, |i| f.x()[i].abs() < band);
            println!("  gaussian: worst {worst:.2e}; inside the centre band {mixed:.2e}");
            assert!(mixed > 1e-6, "the centre band should mix the two halves");
        }
    }
}

#[test]
fn three_neighbour_rule_has_sigma_xx_equal_c0_squared_sigma_zz() {
    let cases = vec![
        (
            wedge(160, 1.5, "sieved"),
            json!({}),
            json!({"field": {"bin_layers": 4, "bin_columns": 6}}),
        ),
        (
            wedge(160, 1.5, "poured"),
            json!({}),
            json!({"field": {"bin_layers": 9, "bin_columns": 2}}),
        ),
        (
            json!({"kind": "slab", "width": 401, "layers": 150}),
            json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fx": -0.2, "fz": 1.0}]}),
            json!({"field": {"bin_layers": 3, "bin_columns": 1}}),
        ),
        (
            wedge(160, 1.5, "sieved"),
            json!({}),
            json!({"field": {"bin_layers": 4, "bin_columns": 4, "kernel": "gaussian"}}),
        ),
    ];
    for (theta, alpha) in [(35.0, 0.7), (45.0, 0.5)] {
        let c0 = rule_kit::ThreeNeighbourLattice {
            theta: theta * DEG,
            alpha,
        }
        .c0();
        for (lattice, load, output) in &cases {
            let rule = json!({"kind": "three_neighbour", "theta_deg": theta, "alpha": alpha});
            let r = run_full(lattice.clone(), rule, load.clone(), output.clone());
            let f = field(&r.out);
            let (worst, n) = osl_residual(f, c0 * c0, 0.0, false, |_| true);
            println!(
                "three-neighbour {theta} {alpha} {lattice} {output}: {n} bins, worst {worst:.2e}"
            );
            assert!(n > 50);
            assert!(
                worst < 1e-12,
                "{lattice}: sigma_xx != c0^2 sigma_zz ({worst:e})"
            );
            let fit = r.cmp.osl_fit.as_ref().unwrap();
            assert!((fit.eta.unwrap() - c0 * c0).abs() < 1e-12, "{fit:?}");
        }
    }
}

#[test]
fn field_sums_the_contact_forces_layer_by_layer() {
    // Σ over a row of bins of σzz·area is the vertical force crossing the cuts below the bin's
    // layers, Σ_n F_z(n → n+1); same for σxz. Layers 0..=49 with bins of 7 layers (last bin: 1).
    let layers = 50;
    let profiles: Vec<usize> = (1..=layers).collect();
    for (lattice, rule) in [
        (wedge(layers, fpa_chi(), "poured"), fpa_rule()),
        (
            json!({"kind": "wedge", "layers": layers, "surface_slope": fpa_chi(), "construction": "poured", "symmetry": "half"}),
            fpa_rule(),
        ),
        (
            wedge(layers, 2.0, "poured"),
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
        ),
        (
            wedge(layers, 2.0, "sieved"),
            json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
        ),
    ] {
        let r = run_full(
            lattice.clone(),
            rule.clone(),
            json!({}),
            json!({"profiles": profiles, "field": {"bin_layers": 7, "bin_columns": 3}}),
        );
        let f = field(&r.out);
        let w = f.bin_width;
        let spacing = r.out.column_spacing;
        assert!((w - 3.0 * spacing).abs() < 1e-12);
        let mut k = 0;
        while k * 7 < layers {
            let lk = 7.min(layers - 7 * k);
            let zc = (7 * k) as f64 + 0.5 * lk as f64;
            let (mut fz, mut fx) = (0.0, 0.0);
            for i in 0..f.len() {
                if (f.z()[i] - zc).abs() < 1e-9 {
                    fz += f.sigma_zz()[i] * w * lk as f64;
                    fx += f.sigma_xz()[i] * w * lk as f64;
                }
            }
            let (mut ez, mut ex) = (0.0, 0.0);
            for n in 7 * k..7 * k + lk {
                let t = r.out.profiles[n].total(); // profile n + 1: crossing n -> n + 1
                ex += t[0];
                ez += t[1];
            }
            assert!(
                (fz - ez).abs() < 1e-10 * ez,
                "{rule}: row {k}: {fz} vs {ez}"
            );
            assert!(
                (fx - ex).abs() < 1e-10 * ez,
                "{rule}: row {k}: {fx} vs {ex}"
            );
            k += 1;
        }
        // inside the pile every bin is full
        let full = (0..f.len())
            .filter(|&i| (f.fill()[i] - 1.0).abs() < 1e-9)
            .count();
        assert!(
            full > f.len() / 3,
            "{rule}: {full} full bins of {}",
            f.len()
        );
        assert!(f.fill().iter().all(|&v| (-1e-12..=1.0 + 1e-9).contains(&v)));
    }
}

#[test]
fn half_domain_field_equals_full_domain_field() {
    for rule in [
        fpa_rule(),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.3}),
    ] {
        let output = json!({"field": {"bin_layers": 6, "bin_columns": 4}});
        let full = run_full(
            wedge(90, fpa_chi(), "poured"),
            rule.clone(),
            json!({}),
            output.clone(),
        );
        let half = run_full(
            json!({"kind": "wedge", "layers": 90, "surface_slope": fpa_chi(), "construction": "poured", "symmetry": "half"}),
            rule.clone(),
            json!({}),
            output,
        );
        let (a, b) = (field(&full.out), field(&half.out));
        assert_eq!(a.len(), b.len(), "{rule}");
        let scale = a.sigma_zz().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..a.len() {
            assert!((a.x()[i] - b.x()[i]).abs() < 1e-12 && (a.z()[i] - b.z()[i]).abs() < 1e-12);
            for (u, v) in [
                (a.sigma_zz()[i], b.sigma_zz()[i]),
                (a.sigma_xx()[i], b.sigma_xx()[i]),
                (a.sigma_xz()[i], b.sigma_xz()[i]),
                (a.fill()[i], b.fill()[i]),
            ] {
                assert!((u - v).abs() < 1e-11 * scale, "{rule} bin {i}: {u} vs {v}");
            }
        }
    }
}

#[test]
fn fitted_eta_and_mu_match_the_rule_and_can_fail() {
    // The fit reads the coarse-grained field only; for OSL rules it recovers η, μ to rounding,
    // from the requested field or from the internal sample.
    let sqrt3 = 3f64.sqrt();
    for (lattice, rule, output) in [
        (wedge(200, fpa_chi(), "poured"), fpa_rule(), json!({})),
        (
            wedge(200, fpa_chi(), "poured"),
            fpa_rule(),
            json!({"field": {"bin_layers": 10, "bin_columns": 8}}),
        ),
        (
            wedge(200, 1.5, "sieved"),
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            json!({}),
        ),
        (
            wedge(200, sqrt3, "sieved"),
            json!({"kind": "symmetric", "theta_deg": 30}),
            json!({}),
        ),
    ] {
        let r = run_full(lattice, rule.clone(), json!({}), output);
        let fit = r.cmp.osl_fit.as_ref().expect("fit");
        println!("{rule}: {fit:?}");
        let (eta, mu) = (fit.eta_predicted.unwrap(), fit.mu_predicted.unwrap());
        assert!(
            (fit.eta.unwrap() - eta).abs() < 1e-10 * eta.max(1.0),
            "{fit:?}"
        );
        assert!((fit.mu.unwrap() - mu).abs() < 1e-10, "{fit:?}");
        assert!(fit.residual_rel < 1e-12, "{fit:?}");
        assert!(fit.bins_used > 100);
    }
    // FPA-like rule: the fit finds η = 1 and μ = −2 tan φ.
    let r = run_full(
        wedge(200, fpa_chi(), "poured"),
        fpa_rule(),
        json!({}),
        json!({}),
    );
    let fit = r.cmp.osl_fit.unwrap();
    assert!(
        (fit.eta.unwrap() - 1.0).abs() < 1e-10
            && (fit.mu.unwrap() + 2.0 * (FPA_PHI * DEG).tan()).abs() < 1e-10
    );
    // A load on the centreline of a poured pile goes onto the two outward rays ±λ+ only: every
    // bin sees the same direction and the fit must say that η and μ are not determined.
    let r = run_full(
        wedge(200, 3f64.sqrt(), "poured"),
        json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 10, "fz": 1.0}]}),
        json!({}),
    );
    let fit = r.cmp.osl_fit.unwrap();
    assert!(
        fit.eta.is_none() && fit.mu.is_none() && fit.note.is_some(),
        "{fit:?}"
    );
    // off the centreline the inward ray gives the second direction
    let r = run_full(
        wedge(200, 3f64.sqrt(), "poured"),
        json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        json!({"grain_weight": 0.0, "point_loads": [{"x": 30.0, "layer": 40, "fx": 0.2, "fz": 1.0}]}),
        json!({}),
    );
    let fit = r.cmp.osl_fit.unwrap();
    assert!(
        (fit.eta.unwrap() - fit.eta_predicted.unwrap()).abs() < 1e-10,
        "{fit:?}"
    );
    assert!(
        (fit.mu.unwrap() - fit.mu_predicted.unwrap()).abs() < 1e-10,
        "{fit:?}"
    );
    // Trollope's rule is not OSL: its row forces add to σxx beyond any η σzz + μ sign(x) σxz.
    let r = run_full(
        wedge(200, 2.0, "poured"),
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.3}),
        json!({}),
        json!({"field": {"bin_layers": 10, "bin_columns": 4}}),
    );
    let fit = r.cmp.osl_fit.unwrap();
    println!("trollope k = 0.3: {fit:?}");
    assert!(fit.eta_predicted.is_none());
    assert!(fit.residual_rel > 1e-2, "{fit:?}");
    // The field's σxx carries the row force: σxx − T² σzz ≥ 0, and it is 0 for k = 1.
    let t2 = (30.0 * DEG).tan().powi(2);
    let f = field(&r.out);
    let extra: f64 = (0..f.len())
        .map(|i| f.sigma_xx()[i] - t2 * f.sigma_zz()[i])
        .sum();
    assert!(extra > 0.0);
    let k1 = run_full(
        wedge(200, 2.0, "poured"),
        json!({"kind": "trollope", "theta_deg": 30, "k": 1.0}),
        json!({}),
        json!({"field": {"bin_layers": 10, "bin_columns": 4}}),
    );
    let (worst, _) = osl_residual(field(&k1.out), t2, 0.0, false, |_| true);
    assert!(worst < 1e-12, "{worst}");
}

/// Three-neighbour rays measured from the profiles (moments per ray, no formula involved).
#[test]
fn three_neighbour_rays_move_at_sqrt_one_minus_a_and_spread_at_a_over_two() {
    let depths = [25usize, 50, 100, 200, 400, 800, 1600];
    for (theta, alpha) in [(45.0, 0.5), (30.0, 1.2)] {
        let n_max = *depths.last().unwrap();
        let lat = rule_kit::ThreeNeighbourLattice {
            theta: theta * DEG,
            alpha,
        };
        let (v, dvar) = (lat.ray_speed_columns(), lat.variance_rate_columns2());
        let r = run_full(
            json!({"kind": "slab", "width": 2 * n_max + 101, "layers": n_max}),
            json!({"kind": "three_neighbour", "theta_deg": theta, "alpha": alpha}),
            json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]}),
            json!({"profiles": depths[..depths.len() - 1]}),
        );
        let spacing = r.out.column_spacing;
        let rays = r.cmp.rays.as_ref().expect("ray comparison");
        assert!(rays.counts_agree);
        // Position and variance are n·v and n·a/2 up to bounded offsets (measured: −0.135 column
        // and −0.018 column² for θ = 45°, α = 0.5), so x/n and var/n approach the rates as 1/n.
        // The variance offset settles only after ~200 layers (the load left between the rays
        // still overlaps them at depth 100), so its deviation shrinks monotonically from there.
        let mut prev = (f64::INFINITY, f64::INFINITY);
        let mut rows = Vec::new();
        for d in &rays.depths {
            assert_eq!(d.measured.len(), 2);
            let right = d.measured[1];
            let n = d.depth_below;
            let (x, var) = (right.x / spacing, (right.width / spacing).powi(2));
            let dev = ((x / n - v).abs(), (var / n - dvar).abs());
            rows.push((n, x / n, var / n, dev));
            assert!((right.fz - 0.5).abs() < 1e-3, "{right:?}");
            assert!((x - n * v).abs() < 0.5, "position offset at {n}: {rows:?}");
            assert!(
                (var - n * dvar).abs() < 0.5,
                "variance offset at {n}: {rows:?}"
            );
            assert!(dev.0 < prev.0, "speed deviation must shrink: {rows:?}");
            if n > 200.0 {
                assert!(dev.1 < prev.1, "variance deviation must shrink: {rows:?}");
            }
            prev = dev;
            // mirror symmetry of the two rays
            assert!(
                (d.measured[0].x + right.x).abs() < 1e-9 * right.x.abs(),
                "{:?}",
                d.measured
            );
        }
        println!("theta {theta} alpha {alpha}: sqrt(1-a) = {v:.6}, a/2 = {dvar:.6}; (depth, x/n, var/n, |dev|): {rows:?}");
        let last = rows.last().unwrap();
        assert!(last.3 .0 < 3e-4 && last.3 .1 < 1e-4, "{last:?}");
        // Differential rates between the two deepest profiles: offsets cancel.
        let rates = rays.rates.as_ref().expect("rates");
        for rr in &rates.rays {
            let sp = rr.measured_speed.abs() / spacing;
            let vr = rr.measured_variance_rate / (spacing * spacing);
            println!(
                "  rates {}..{}: speed {sp:.9} (pred {v:.9}), variance {vr:.9} (pred {dvar:.9})",
                rates.from_layer, rates.to_layer
            );
            assert!((sp - v).abs() < 1e-7 * v, "speed {sp} vs {v}");
            assert!(
                (vr - dvar).abs() < 1e-5 * dvar,
                "variance rate {vr} vs {dvar}"
            );
        }
    }
}

fn fpa_wedge(layers: usize, output: Value) -> Run {
    run_full(
        wedge(layers, fpa_chi(), "poured"),
        fpa_rule(),
        json!({}),
        output,
    )
}

#[test]
fn fpa_rule_is_the_fpa_model() {
    let phi = FPA_PHI * DEG;
    let sc = scenario_with(
        wedge(10, fpa_chi(), "poured"),
        fpa_rule(),
        json!({}),
        json!({}),
    );
    let m = sc.rule.osl_model().unwrap().unwrap();
    let fpa = OslModel::fpa(phi);
    assert!((m.eta - 1.0).abs() < 1e-14 && (m.eta - fpa.eta).abs() < 1e-14);
    assert!((m.mu - fpa.mu).abs() < 1e-14);
    // the characteristics are perpendicular (λ+ λ− = −η = −1): the principal axes
    let (lp, lm) = m.slopes();
    assert!((lp * lm + 1.0).abs() < 1e-14);
    assert!((lp - (45.0 * DEG - 0.5 * phi).tan()).abs() < 1e-14);
    assert!((lm + (45.0 * DEG + 0.5 * phi).tan()).abs() < 1e-14);
    // the wired theory reports the same slopes, mirrored for x < 0
    let th = theory::predict(&sc, &[0.0]).unwrap();
    let o = th.osl.unwrap();
    assert_eq!(o.slopes_x_positive, [lp, lm]);
    assert_eq!(o.slopes_x_negative, [-lp, -lm]);
}

#[test]
fn poured_fpa_wedge_converges_to_the_characteristics_solution() {
    // Site by site the lattice keeps a fixed-amplitude (±5 %) quasi-periodic modulation inside the
    // fan |x| < λ+ H that the centreline feeds (the linear split of crossing bonds shares each
    // layer's force between two sites with a layer-dependent fraction), so the site-wise L1 error
    // levels off near 1.1 %; averaged over the 100 bins of `l1_rel_binned` it is gone and the
    // error falls like 1/H. Measured (H: site-wise, binned): 50: 2.98 %, 2.25 %; 100: 2.07 %,
    // 1.11 %; 200: 1.52 %, 0.57 %; 400: 1.29 %, 0.30 %; 800: 1.18 %, 0.15 %; 1600: 1.13 %, 0.08 %.
    let heights = [50usize, 100, 200, 400, 800, 1600];
    let mut l1 = Vec::new();
    let mut binned = Vec::new();
    let mut notch = Vec::new();
    let mut dips = Vec::new();
    for &h in &heights {
        let r = fpa_wedge(h, json!({}));
        let b = r.cmp.base.as_ref().expect("base comparison");
        l1.push(b.sigma_zz.l1_rel);
        binned.push(b.sigma_zz.l1_rel_binned);
        // centreline notch: lattice − continuum force in the band |x| < 2 spacings, as a share of
        // the load, and the depth of the notch at the site nearest x = 0
        let p = r.theory.base_profile.as_ref().unwrap();
        let s = r.out.column_spacing;
        let (mut missing, mut sites) = (0.0, 0);
        for i in 0..r.out.base.x.len() {
            if r.out.base.x[i].abs() < 2.0 * s {
                missing += (r.out.base.sigma_zz[i] - p.sigma_zz[i]) * s;
                sites += 1;
            }
        }
        let c = b.centre.unwrap();
        notch.push((
            h,
            sites,
            missing / r.out.total_load.fz,
            c.lattice / c.theory,
        ));
        // The dip: mean σzz over 2s < |x| < 2s + 0.05 H (beside the notch) over the maximum, on the
        // lattice and in the continuum (centre/peak = χ/(χ − μ) = 0.874 in the continuum).
        let band = |v: &[f64]| {
            let sel: Vec<f64> = (0..v.len())
                .filter(|&i| {
                    let x = r.out.base.x[i].abs();
                    x > 2.0 * s && x < 2.0 * s + 0.05 * h as f64
                })
                .map(|i| v[i])
                .collect();
            let max = v.iter().cloned().fold(0.0f64, f64::max);
            sel.iter().sum::<f64>() / sel.len() as f64 / max
        };
        let (dip_lat, dip_th) = (band(&r.out.base.sigma_zz), band(&p.sigma_zz));
        dips.push((h, dip_lat, dip_th));
        assert!(dip_th < 0.9 && dip_lat < 0.9, "no dip: {dips:?}");
        if h >= 200 {
            assert!((dip_lat - dip_th).abs() < 0.01, "dip depth: {dips:?}");
        }
    }
    // rate: binned L1 ~ H^-p, least squares in log-log
    let k = heights.len() as f64;
    let lx: Vec<f64> = heights.iter().map(|&h| (h as f64).ln()).collect();
    let ly: Vec<f64> = binned.iter().map(|e| e.ln()).collect();
    let (mx, my) = (lx.iter().sum::<f64>() / k, ly.iter().sum::<f64>() / k);
    let slope = lx
        .iter()
        .zip(&ly)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / lx.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    println!(
        "FPA poured wedge (phi = {FPA_PHI}): (H, site-wise L1, binned L1) {:?}",
        heights
            .iter()
            .zip(l1.iter().zip(&binned))
            .collect::<Vec<_>>()
    );
    println!("  binned rate p = {:.3}; dips (H, lattice, continuum) {dips:?}; notch (H, sites in |x|<2s, missing load share, centre lattice/theory): {notch:?}", -slope);
    for w in l1.windows(2) {
        assert!(w[1] < w[0], "site-wise L1 must fall with depth: {l1:?}");
    }
    for w in binned.windows(2) {
        assert!(
            w[1] < 0.6 * w[0],
            "binned L1 must fall like 1/H: {binned:?}"
        );
    }
    assert!(-slope > 0.9, "convergence rate {}", -slope);
    assert!(l1[3] < 0.02, "site-wise L1 at 400 layers: {}", l1[3]);
    assert!(binned[3] < 0.005, "binned L1 at 400 layers: {}", binned[3]);
    // The notch: the site nearest x = 0 sits 20-40 % below the continuum at every depth
    // (measured 0.76, 0.73, 0.64, 0.60, 0.81, 0.81 of it), but the band |x| < 2 spacings (4 sites)
    // holds a fixed number of sites, so the load it misses is O(1/H) of the pile's (measured
    // share × H: 0.18, 0.38, 0.32, 0.28, 0.30, 0.09).
    for &(h, sites, share, _) in &notch {
        assert_eq!(sites, 4);
        assert!(share.abs() < 0.5 / h as f64, "{notch:?}");
    }
}

#[test]
fn coarse_grained_field_converges_to_the_continuum_field() {
    // Bins of H/20 × H/20 spacings, compared with the continuum stress averaged over the same
    // bins; for Trollope's rule σxx includes the row forces (continuum: T² σzz + r). Measured L1
    // at H = 100, 200, 400, 800 (σzz, σxx, σxz): FPA 0.67/0.48/3.6 % → 0.078/0.055/0.45 %;
    // Trollope k = 0.3: 0.32/1.0/0.29 % → 0.035/0.12/0.028 %. (Comparing with the value at the
    // bin centre instead leaves a height-independent floor from the bins the apex rays cross;
    // booking a grain on a bin edge by rounding, rather than always to the bin above, made
    // Trollope's bins, whose grains fall exactly on edges, err by 4-7 %.)
    for (rule, chi) in [
        (fpa_rule(), fpa_chi()),
        (json!({"kind": "trollope", "theta_deg": 30, "k": 0.3}), 2.0),
    ] {
        let mut errs: Vec<[f64; 3]> = Vec::new();
        for h in [100usize, 200, 400, 800] {
            let b = h / 20;
            let r = run_full(
                wedge(h, chi, "poured"),
                rule.clone(),
                json!({}),
                json!({"field": {"bin_layers": b, "bin_columns": b}}),
            );
            let f = r.cmp.field.as_ref().expect("field comparison");
            assert_eq!(f.source, "output.field");
            assert!(f.bins > 500);
            errs.push([f.sigma_zz.l1_rel, f.sigma_xx.l1_rel, f.sigma_xz.l1_rel]);
        }
        println!("{rule}: field L1 (zz, xx, xz) at H = 100..800: {errs:?}");
        for w in errs.windows(2) {
            for (next, prev) in w[1].iter().zip(&w[0]) {
                assert!(*next < 0.6 * prev, "{rule}: {errs:?}");
            }
        }
        assert!(errs[3].iter().all(|&e| e < 0.005), "{rule}: {errs:?}");
    }
}

/// Conservative remap of a profile onto bins of u = x/(χH): each site's force is spread over
/// its cell, the bin value is force per unit length over ρg H (the radial shape's units).
fn remap(
    b: &forcelattice::engine::Profile,
    chi: f64,
    h: f64,
    rho_g: f64,
    edges: &[f64],
) -> Vec<f64> {
    let m = b.x.len();
    let mut out = vec![0.0; edges.len() - 1];
    for i in 0..m {
        let c = b.force_z[i] / b.sigma_zz[i].max(f64::MIN_POSITIVE); // cell width
        let c = if b.sigma_zz[i] != 0.0 { c } else { 0.0 };
        let (lo, hi) = (
            (b.x[i] - 0.5 * c) / (chi * h),
            (b.x[i] + 0.5 * c) / (chi * h),
        );
        if hi <= lo {
            continue;
        }
        for k in 0..out.len() {
            let ov = hi.min(edges[k + 1]) - lo.max(edges[k]);
            if ov > 0.0 {
                out[k] += b.force_z[i] * ov / (hi - lo);
            }
        }
    }
    for k in 0..out.len() {
        out[k] /= (edges[k + 1] - edges[k]) * chi * h * rho_g * h;
    }
    out
}

#[test]
fn base_profiles_obey_radial_scaling_across_heights() {
    // σ(x, H) = ρg H s(x/(χH)): rescaled base profiles of different heights coincide (bin
    // averages over 100 bins of u, so the one-site centreline notch counts with its true load).
    let heights = [100usize, 200, 400, 800];
    let nb = 100;
    let edges: Vec<f64> = (0..=nb)
        .map(|k| -1.0 + 2.0 * k as f64 / nb as f64)
        .collect();
    let l1 = |a: &[f64], b: &[f64]| {
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>()
            / b.iter().map(|y| y.abs()).sum::<f64>()
    };
    for (chi, construction, rule) in [
        (fpa_chi(), "poured", fpa_rule()),
        (
            3f64.sqrt(),
            "sieved",
            json!({"kind": "symmetric", "theta_deg": 30}),
        ),
        (
            3f64.sqrt(),
            "poured",
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        ),
    ] {
        let mut scaled: Vec<Vec<f64>> = Vec::new();
        let mut shape = Vec::new();
        for &h in &heights {
            let r = run_full(
                wedge(h, chi, construction),
                rule.clone(),
                json!({}),
                json!({}),
            );
            let hf = h as f64;
            scaled.push(remap(&r.out.base, chi, hf, r.theory.rho_g, &edges));
            if shape.is_empty() {
                // bin averages of s(u) = σ(χu, 1)/ρg (piecewise linear: 64 sub-intervals)
                shape = (0..nb)
                    .map(|k| {
                        let us: Vec<f64> = (0..=64)
                            .map(|j| chi * (edges[k] + (edges[k + 1] - edges[k]) * j as f64 / 64.0))
                            .collect();
                        let p = theory::stress_profile(&r.sc, 1.0, &us).unwrap();
                        p.sigma_zz
                            .windows(2)
                            .map(|w| 0.5 * (w[0] + w[1]))
                            .sum::<f64>()
                            / 64.0
                            / r.theory.rho_g
                    })
                    .collect();
            }
        }
        let pair: Vec<f64> = scaled.windows(2).map(|w| l1(&w[0], &w[1])).collect();
        let vs_shape: Vec<f64> = scaled.iter().map(|s| l1(s, &shape)).collect();
        println!(
            "{rule} {construction}: L1 between consecutive heights {pair:?}; vs s(u) {vs_shape:?}"
        );
        for w in pair.windows(2) {
            assert!(w[1] < w[0], "{pair:?}");
        }
        for w in vs_shape.windows(2) {
            assert!(w[1] < w[0], "{vs_shape:?}");
        }
        assert!(*pair.last().unwrap() < 0.01 && *vs_shape.last().unwrap() < 0.01);
    }
}
