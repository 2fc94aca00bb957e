//! The continuum OSL limit: coarse-grained stress fields, theory, and the automatic comparison.
//!
//! Numbers quoted in comments were measured with `cargo test --release --test continuum_limit
//! -- --nocapture` (each test prints what it measured).

mod common;
use common::*;
use forcelattice::coarse_graining::StressField;
use forcelattice::comparison::{self, Comparison};
use forcelattice::continuum::{self, OslModel};
use forcelattice::engine::{propagate, Outcome};
use forcelattice::rules::{self as rule_kit, TrollopeModel};
use forcelattice::scenario::{Scenario, Valid};
use forcelattice::theory::{self, Theory};
use serde_json::{json, Value};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// FPA-like poured pile: repose angle φ = 15°, principal axes at 45° ± φ/2 from the vertical.
/// The right half's inward bond is at θL = 45° + φ/2 = 52.5°, the outward one at
/// θR = 45° − φ/2 = 37.5°: tan θL tan θR = 1 (η = 1) and tan θR − tan θL = −2 tan φ (μ of the
/// FPA), and the surface is at repose, χ = cot φ. (Any φ runs: tests/fpa_repose.rs covers
/// φ = 25°–40°.)
const FPA_PHI: f64 = 15.0;

fn fpa_chi() -> f64 {
    1.0 / (FPA_PHI * DEG).tan()
}

fn fpa_rule() -> Value {
    json!({"kind": "asymmetric", "theta_left_deg": 45.0 + FPA_PHI / 2.0,
           "theta_right_deg": 45.0 - FPA_PHI / 2.0})
}

fn scenario_with(lattice: Value, rule: Value, load: Value, output: Value) -> Valid {
    let v = json!({"name": "continuum", "lattice": lattice, "rule": rule, "load": load,
                   "output": output});
    let sc = Scenario::from_value(v, "test").expect("valid scenario json");
    sc.validate().expect("valid scenario")
}

struct Run {
    sc: Valid,
    out: Outcome,
    theory: Theory,
    cmp: Comparison,
}

fn run_full(lattice: Value, rule: Value, load: Value, output: Value) -> Run {
    let sc = scenario_with(lattice, rule, load, output);
    let out = propagate(&sc).expect("propagates");
    let theory = theory::predict(&sc, &out.base.x).expect("theory");
    let cmp = comparison::compare(&sc, &out, &theory);
    Run {
        sc,
        out,
        theory,
        cmp,
    }
}

fn wedge(layers: usize, chi: f64, construction: &str) -> Value {
    json!({"kind": "wedge", "layers": layers, "surface_slope": chi, "construction": construction})
}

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

#[test]
fn wired_theory_reproduces_the_closed_forms() {
    let sqrt3 = 3f64.sqrt();
    let cases: Vec<(Value, Value)> = vec![
        (
            wedge(40, sqrt3, "sieved"),
            json!({"kind": "symmetric", "theta_deg": 30}),
        ),
        (
            wedge(40, 1.2, "poured"),
            json!({"kind": "symmetric", "theta_deg": 40}),
        ),
        (
            wedge(40, 1.5, "sieved"),
            json!({"kind": "three_neighbour", "theta_deg": 40, "alpha": 0.6}),
        ),
        (
            wedge(40, sqrt3, "poured"),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        ),
        (
            wedge(40, 1.5, "poured"),
            json!({"kind": "asymmetric", "theta_left_deg": 20, "theta_right_deg": 35}),
        ),
        (wedge(40, fpa_chi(), "poured"), fpa_rule()),
        (
            wedge(40, 2.0, "poured"),
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.3}),
        ),
        (
            wedge(40, 0.9, "poured"),
            json!({"kind": "trollope", "theta_deg": 35, "k": 0.8}),
        ),
        (
            wedge(40, 1.1, "poured"),
            json!({"kind": "trollope", "theta_deg": 30, "k": 1.0}),
        ),
    ];
    for (lattice, rule) in cases {
        let sc = scenario_with(
            lattice.clone(),
            rule.clone(),
            json!({"grain_weight": 1.7}),
            json!({}),
        );
        let chi = lattice["surface_slope"].as_f64().unwrap();
        let rho_g = theory::rho_g(&sc);
        for h in [1.0, 7.5, 40.0, 1234.0] {
            let xs: Vec<f64> = (0..=601)
                .map(|k| chi * h * (-1.1 + 2.2 * k as f64 / 601.0))
                .collect();
            let p = theory::stress_profile(&sc, h, &xs).unwrap();
            assert_eq!(p.method, "characteristics");
            // independent closed forms, called directly
            let closed: Vec<f64> = match &sc.rule {
                forcelattice::scenario::RuleSpec::Trollope(r) => {
                    use forcelattice::noise::Param;
                    let (Param::Fixed(t), Param::Fixed(k)) = (&r.theta_deg, &r.k) else {
                        panic!("a fixed Trollope rule")
                    };
                    let (theta, k) = (t.to_radians(), *k);
                    xs.iter()
                        .map(|&x| {
                            rule_kit::trollope_wedge_szz(
                                &TrollopeModel { theta, k },
                                chi,
                                rho_g,
                                x,
                                h,
                            )
                            .unwrap()
                        })
                        .collect()
                }
                r => {
                    let m = r.osl_model().unwrap().unwrap();
                    xs.iter()
                        .map(|&x| {
                            if m.mu == 0.0 {
                                continuum::symmetric_wedge_szz(m.eta.sqrt(), chi, rho_g, x, h)
                                    .unwrap()
                            } else {
                                continuum::poured_osl_wedge_szz(&m, chi, rho_g, x, h).unwrap()
                            }
                        })
                        .collect()
                }
            };
            let scale = rho_g * chi * h; // σ ~ ρg χ h
            let worst = p
                .sigma_zz
                .iter()
                .zip(&closed)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f64, f64::max);
            assert!(worst <= 1e-9 * scale.max(1.0), "{rule} h = {h}: {worst:e}");
            assert!(p.closed_form_max_abs_diff.unwrap() <= 1e-9 * scale.max(1.0));
            // total vertical force = weight of the continuum pile, ρg χ h²
            let dx = xs[1] - xs[0];
            let total: f64 = p
                .sigma_zz
                .windows(2)
                .map(|w| 0.5 * (w[0] + w[1]) * dx)
                .sum();
            assert!(
                (total - rho_g * chi * h * h).abs() < 2e-4 * rho_g * chi * h * h,
                "{rule}: {total}"
            );
        }
        // the picture overlay uses the same path (ρg = 1)
        let xs = [-3.0, 0.0, 0.5, 11.0];
        let pic = forcelattice::pictures::continuum_wedge_base(&sc, &xs).unwrap();
        let p = theory::stress_profile(&sc, 40.0, &xs).unwrap();
        for (a, b) in pic.iter().zip(&p.sigma_zz) {
            assert!((a * rho_g - b).abs() < 1e-12 * b.abs().max(1.0));
        }
    }
    // the sieved asymmetric wedge has no closed form; its characteristics solution conserves load
    let sc = scenario_with(
        wedge(40, 1.5, "sieved"),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        json!({}),
        json!({}),
    );
    let p = theory::stress_profile(&sc, 10.0, &[0.0]).unwrap();
    assert!(p.closed_form.is_none());
}

#[test]
fn ray_measurement_reads_profiles_not_formulas() {
    // synthetic profile: two Gaussian rays plus an alternating k = π residue between them
    let xs: Vec<f64> = (-300..=300).map(|i| i as f64 * 0.5).collect();
    let g = |x: f64, m: f64, s: f64, w: f64| w * (-(x - m).powi(2) / (2.0 * s * s)).exp();
    let fz: Vec<f64> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            g(x, -60.0, 4.0, 0.3)
                + g(x, 35.0, 2.5, 1.0)
                + if x.abs() < 20.0 {
                    1e-6 * if i % 2 == 0 { 1.0 } else { -1.0 }
                } else {
                    0.0
                }
        })
        .collect();
    let fx = vec![0.0; xs.len()];
    let rays = comparison::measure_rays(&xs, &fz, &fx);
    assert_eq!(rays.len(), 2, "{rays:?}");
    assert!(
        (rays[0].x + 60.0).abs() < 1e-6 && (rays[0].width - 4.0).abs() < 1e-3,
        "{rays:?}"
    );
    assert!(
        (rays[1].x - 35.0).abs() < 1e-6 && (rays[1].width - 2.5).abs() < 1e-3,
        "{rays:?}"
    );
    // a run compared with the wrong theory fails: the rays are not where the theory says
    let lattice = json!({"kind": "slab", "width": 801, "layers": 100});
    let load = json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]});
    let r = run_full(
        lattice.clone(),
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        load.clone(),
        json!({}),
    );
    assert!(r.cmp.rays.as_ref().unwrap().max_abs_dx < 1e-9);
    let wrong = scenario_with(
        lattice,
        json!({"kind": "asymmetric", "theta_left_deg": 20, "theta_right_deg": 40}),
        load,
        json!({}),
    );
    let th = theory::predict(&wrong, &r.out.base.x).unwrap();
    let cmp = comparison::compare(&r.sc, &r.out, &th);
    let dx = cmp.rays.unwrap().max_abs_dx;
    assert!(dx > 10.0, "a wrong prediction must show: {dx}");
}

#[test]
fn every_run_reports_theory_and_comparison() {
    let out = tempdir("continuum-run");
    let scen = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let st = std::process::Command::new(bin())
        .arg("run")
        .arg(scen.join("poured_wedge.json"))
        .args([
            "--set",
            "lattice.layers=120",
            "--set",
            "output.profiles=[60]",
            "--set",
        ])
        .arg(r#"output.field={"bin_layers":10,"bin_columns":6}"#)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    for key in [
        "eta",
        "mu",
        "slopes_x_positive",
        "slopes_x_negative",
        "closure",
    ] {
        assert!(r["theory"]["osl"].get(key).is_some(), "theory.osl.{key}");
    }
    let n = r["base"]["x"].as_array().unwrap().len();
    assert_eq!(r["theory"]["base_profile"]["x"], r["base"]["x"]);
    assert_eq!(
        r["theory"]["base_profile"]["sigma_zz"]
            .as_array()
            .unwrap()
            .len(),
        n
    );
    for key in ["max_rel", "rms_rel", "l1_rel", "max_at_x", "scale"] {
        assert!(
            r["comparison"]["base"]["sigma_zz"].get(key).is_some(),
            "{key}"
        );
    }
    assert_eq!(r["comparison"]["profiles"][0]["layer"], 60);
    assert_eq!(r["comparison"]["osl_fit"]["source"], "output.field");
    for key in [
        "bin_layers",
        "bin_columns",
        "bin_width",
        "x",
        "z",
        "sigma_zz",
        "sigma_xx",
        "sigma_xz",
        "fill",
    ] {
        assert!(r["field"].get(key).is_some(), "field.{key}");
    }
    let csv = std::fs::read_to_string(out.join("field.csv")).unwrap();
    // the original columns in their order, then the mobilised friction angle (issue 14)
    assert!(csv
        .lines()
        .any(|l| l == "x,z,sigma_zz,sigma_xx,sigma_xz,fill,mobilised_deg"));
    // without output.field: no field section, but the fit from the internal sample
    let out2 = tempdir("continuum-run2");
    let st = std::process::Command::new(bin())
        .arg("run")
        .arg(scen.join("response_three_neighbour.json"))
        .args([
            "--set",
            "lattice.layers=80",
            "--set",
            "output.profiles=[40]",
            "--no-plots",
            "--out",
        ])
        .arg(&out2)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("result.json")).unwrap()).unwrap();
    assert!(r.get("field").is_none());
    assert_eq!(r["comparison"]["osl_fit"]["source"], "sampled");
    assert_eq!(
        r["comparison"]["rays"]["depths"].as_array().unwrap().len(),
        2
    );
    assert!(r["theory"]["three_neighbour"]["c0"].as_f64().unwrap() > 0.0);
    // the theory command prints the predictions without running (of the 45°/15° poured wedge,
    // the bundled poured_wedge.json before it became the FPA pile at repose)
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/poured_wedge_45_15.json");
    let st = std::process::Command::new(bin())
        .arg("theory")
        .arg("--json")
        .arg(&fixture)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let t: Value = serde_json::from_slice(&st.stdout).expect("theory prints JSON");
    let eta = t["osl"]["eta"].as_f64().unwrap();
    assert!((eta - (45.0 * DEG).tan() * (15.0 * DEG).tan()).abs() < 1e-12);
    assert!(
        t["base_profile"]["closed_form_max_abs_diff"]
            .as_f64()
            .unwrap()
            < 1e-9
    );
    // bad field specs are rejected by name
    for (set, needle) in [
        (
            r#"output.field={"bin_layers":0,"bin_columns":3}"#,
            "bin_layers",
        ),
        (
            r#"output.field={"bin_layers":2,"bin_columns":3,"sigma_columns":1}"#,
            "sigma_columns",
        ),
        (
            r#"output.field={"bin_layers":2,"bin_colums":3}"#,
            "bin_colums",
        ),
    ] {
        let st = std::process::Command::new(bin())
            .arg("validate")
            .arg(scen.join("poured_wedge.json"))
            .args(["--set", set])
            .output()
            .unwrap();
        assert!(!st.status.success(), "{set} accepted");
        assert!(
            String::from_utf8_lossy(&st.stderr).contains(needle),
            "{set}"
        );
    }
}

#[test]
fn oversized_fields_are_refused_before_running() {
    let sc = scenario_with(
        wedge(20000, 3f64.sqrt(), "poured"),
        json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        json!({}),
        json!({"field": {"bin_layers": 1, "bin_columns": 1}}),
    );
    let t0 = std::time::Instant::now();
    let e = propagate(&sc).unwrap_err();
    assert!(e.to_string().contains("bin_layers"), "{e}");
    assert!(t0.elapsed().as_secs_f64() < 1.0);
}
