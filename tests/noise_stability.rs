//! Noise stability of the exactly averaged layer operator (`theory.mean_response`): random
//! contact angles in the two-neighbour rules grow the mean response by √g per layer,
//! g = ⟨tan θ⟩⟨cot θ⟩ (docs/ensembles.md, "Noise stability"); random α in the three-neighbour rule
//! does not; the Monte Carlo mean's alternating component grows at the predicted rate.

use forcelattice::ensemble::{self, EnsembleOptions};
use forcelattice::mean_response;
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use forcelattice::theory;
use serde_json::{json, Value};
use std::f64::consts::PI;

fn point_response(
    rule: Value,
    width: usize,
    layers: usize,
    profiles: Vec<usize>,
    seed: u64,
    samples: u64,
) -> Valid {
    Scenario::from_value(
        json!({
            "name": "stability",
            "lattice": {"kind": "slab", "width": width, "layers": layers, "sides": "periodic"},
            "rule": rule,
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"profiles": profiles},
            "seed": seed,
            "samples": samples
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap()
}

/// ∫_a^b f by composite Simpson with `n` (even) intervals: the test's own quadrature, independent
/// of the library's adaptive Gauss–Legendre.
fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// g = ⟨tan θ⟩⟨cot θ⟩ for the density `p` (unnormalised, degrees) on [a, b].
fn g_of(p: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let n = 200_000;
    let z = simpson(p, a, b, n);
    let tan = simpson(&|d: f64| p(d) * d.to_radians().tan(), a, b, n) / z;
    let cot = simpson(&|d: f64| p(d) / d.to_radians().tan(), a, b, n) / z;
    tan * cot
}

fn stability(sc: &Valid) -> mean_response::NoiseStability {
    theory::predict(sc, &[])
        .unwrap()
        .mean_response
        .expect("a noisy rule has a mean_response")
}

#[test]
fn random_angle_growth_is_sqrt_g_for_uniform_and_normal_laws() {
    // uniform on [20°, 40°]
    let g_u = g_of(&|_| 1.0, 20.0, 40.0);
    // normal, mean 30°, std 3°: truncated to (0°, 90°) its density at 0° is e^−50 of the peak,
    // so the (formally log-divergent) ⟨cot θ⟩ tail below 1° adds less than 1e-19: [1°, 60°] suffices
    let normal = |d: f64| (-0.5 * ((d - 30.0) / 3.0f64).powi(2)).exp();
    let g_n = g_of(&normal, 1.0, 60.0);
    for (law, g) in [
        (json!({"uniform": [20.0, 40.0]}), g_u),
        (json!({"normal": {"mean": 30.0, "std": 3.0}}), g_n),
    ] {
        assert!(g > 1.0);
        let sc = point_response(
            json!({"kind": "symmetric", "theta_deg": law}),
            101,
            40,
            vec![],
            1,
            10,
        );
        let st = stability(&sc);
        println!(
            "{law}: g = {g:.12}, sqrt g = {:.12}, growth_per_layer = {:.12} at k s = {:.12}",
            g.sqrt(),
            st.growth_per_layer,
            st.wavenumber_times_spacing
        );
        assert!(
            (st.growth_per_layer - g.sqrt()).abs() < 1e-9,
            "{law}: {} vs {}",
            st.growth_per_layer,
            g.sqrt()
        );
        assert!(
            (st.wavenumber_times_spacing - PI).abs() < 1e-6,
            "{}",
            st.wavenumber_times_spacing
        );
        assert!(!st.stable);
        // the result document says so: theory.mean_response, a warning in comparison and summary
        let p = ensemble::run(
            &sc,
            &EnsembleOptions {
                threads: 1,
                ..Default::default()
            },
            None,
        )
        .unwrap();
        let e = ensemble::finish(&sc, &p).unwrap();
        let doc = ResultDoc::from_ensemble(&sc, &e, (p.start, p.end), 0.0, 1);
        let v = serde_json::to_value(&doc).unwrap();
        assert_eq!(v["theory"]["mean_response"]["stable"], json!(false));
        let w = v["comparison"]["warnings"].as_array().unwrap();
        assert!(
            w.iter()
                .any(|w| w.as_str().unwrap().contains("noise instability")),
            "{w:?}"
        );
        assert!(
            doc.summary().contains("warning: noise instability"),
            "{}",
            doc.summary()
        );
    }
}

/// With one angle fixed the asymmetric rule stays stable: its left bond's share of the incident
/// force is `u vᵀ F` with `u = (−sin θL, cos θL)/sin(θL + θR)`, `v = (−cos θR, sin θR)` and
/// `vᵀu = 1` for every θL, so the average `⟨u⟩vᵀ` is still a projector and the averaged symbol
/// `e^{iφL} P + e^{iφR} (1 − P)` has eigenvalues of modulus 1. Both angles random: unstable.
#[test]
fn asymmetric_rule_is_stable_with_one_random_angle_and_unstable_with_two() {
    let one = point_response(
        json!({"kind": "asymmetric", "theta_left_deg": {"uniform": [30.0, 50.0]}, "theta_right_deg": 20}),
        101,
        40,
        vec![],
        1,
        10,
    );
    let st = stability(&one);
    println!("one random angle: {st:?}");
    assert!(
        st.stable && (st.growth_per_layer - 1.0).abs() < 1e-12,
        "{st:?}"
    );
    let two = point_response(
        json!({"kind": "asymmetric", "theta_left_deg": {"uniform": [30.0, 50.0]}, "theta_right_deg": {"uniform": [10.0, 30.0]}}),
        101,
        40,
        vec![],
        1,
        10,
    );
    let st = stability(&two);
    println!("two random angles: {st:?}");
    // measured 1.000388: weaker than the tied symmetric rule (independent angles decorrelate
    // the two bonds)
    assert!(!st.stable && st.growth_per_layer > 1.0003, "{st:?}");
    // a fixed rule has no mean_response section
    let fixed = point_response(
        json!({"kind": "symmetric", "theta_deg": 30}),
        101,
        40,
        vec![],
        1,
        1,
    );
    assert!(theory::predict(&fixed, &[])
        .unwrap()
        .mean_response
        .is_none());
}

#[test]
fn random_alpha_in_the_three_neighbour_rule_is_stable() {
    for law in [
        json!({"uniform": [0.0, 2.0]}),
        json!({"normal": {"mean": 0.5, "std": 0.4}}),
        json!({"beta": {"a": 0.5, "b": 0.5, "lo": 0.0, "hi": 3.0}}),
    ] {
        let sc = point_response(
            json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": law}),
            101,
            40,
            vec![],
            1,
            10,
        );
        let st = stability(&sc);
        println!(
            "alpha {law}: growth_per_layer = {:.15}",
            st.growth_per_layer
        );
        assert!(st.stable, "{law}: {st:?}");
        // the k = 0 mode carries the total load: exactly 1
        assert!((st.growth_per_layer - 1.0).abs() < 1e-12, "{law}: {st:?}");
    }
    // random k in Trollope's rule and a random q-model are stable too
    for rule in [
        json!({"kind": "trollope", "theta_deg": 30, "k": {"uniform": [0.2, 1.0]}}),
        json!({"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"}),
    ] {
        let lattice = if rule["kind"] == "trollope" {
            json!({"kind": "slab", "width": 101, "layers": 40, "sides": "walls"})
        } else {
            json!({"kind": "slab", "width": 101, "layers": 40, "sides": "periodic"})
        };
        let sc = Scenario::from_value(
            json!({"name": "s", "lattice": lattice, "rule": rule,
                   "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}, "samples": 4}),
            "test",
        )
        .unwrap()
        .validate()
        .unwrap();
        let st = stability(&sc);
        assert!(st.stable, "{rule}: {st:?}");
    }
}

/// `Σ_x f(x) e^{−iπx/s}`: the alternating (k s = π) Fourier component of a force profile.
fn alternating(x: &[f64], f: &[f64], s: f64) -> (f64, f64) {
    x.iter().zip(f).fold((0.0, 0.0), |(re, im), (x, f)| {
        let ph = PI * x / s;
        (re + f * ph.cos(), im - f * ph.sin())
    })
}

/// The alternating component of the mean grows by g every two layers (the averaged operator at
/// k s = π is T = −i [[0, ⟨tan θ⟩], [⟨cot θ⟩, 0]], so T² = −g). The exact mean recursion shows it to
/// rounding; the Monte Carlo mean to its statistical error. Sizes: θ uniform on [20°, 40°]
/// (g = 1.05797, so g^8 = 1.5696 per 16 layers), profiles at 16, 32 and 48 layers (the component
/// grows 2.5-fold), a slab wide enough that the light cone never wraps, 8 independent batches
/// (seeds) of 1500 realisations each, whose spread gives the error (measured: 1.5695 ± 0.0085 and
/// 1.5672 ± 0.0112 for the two 16-layer steps); asserted within 3 standard errors of g^8 and more
/// than 5 standard errors above 1 (the stable answer).
#[test]
fn monte_carlo_alternating_component_grows_at_the_predicted_rate() {
    let rule = json!({"kind": "symmetric", "theta_deg": {"uniform": [20.0, 40.0]}});
    let g = g_of(&|_| 1.0, 20.0, 40.0);
    let profiles = vec![16, 32, 48];
    let layers = 48;
    let width = 2 * layers + 21;
    // exact mean recursion: |F(n + 2)| = g |F(n)| to rounding
    let sc = point_response(rule.clone(), width, layers, profiles.clone(), 1, 2);
    let s = sc.shape().spacing;
    let exact = mean_response::exact_mean(&sc).unwrap();
    let amp = |p: &forcelattice::engine::Profile| {
        let (re, im) = alternating(&p.x, &p.force_z, s);
        re.hypot(im)
    };
    let ex: Vec<f64> = exact.profiles.iter().map(amp).collect();
    for w in ex.windows(2) {
        let r = w[1] / w[0];
        assert!(
            (r / g.powi(8) - 1.0).abs() < 1e-10,
            "exact: {r} vs {}",
            g.powi(8)
        );
    }
    // Monte Carlo: batches with different seeds
    let batches = 8;
    let mut ratios = Vec::new();
    for b in 0..batches {
        let sc = point_response(
            rule.clone(),
            width,
            layers,
            profiles.clone(),
            1000 + b,
            1500,
        );
        let p = ensemble::run(
            &sc,
            &EnsembleOptions {
                threads: 2,
                ..Default::default()
            },
            None,
        )
        .unwrap();
        let e = ensemble::finish(&sc, &p).unwrap();
        let a: Vec<f64> = e.outcome.profiles.iter().map(amp).collect();
        ratios.push((a[1] / a[0], a[2] / a[1]));
    }
    for (i, pick) in [|r: &(f64, f64)| r.0, |r: &(f64, f64)| r.1]
        .iter()
        .enumerate()
    {
        let v: Vec<f64> = ratios.iter().map(pick).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let se = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>()
            / (v.len() - 1) as f64
            / v.len() as f64)
            .sqrt();
        let want = g.powi(8);
        println!(
            "layers {}→{}: measured {m:.5} ± {se:.5}, predicted g^8 = {want:.5}",
            profiles[i],
            profiles[i + 1]
        );
        assert!((m - want).abs() < 3.0 * se + 1e-3, "{m} ± {se} vs {want}");
        // and it is not the stable answer (ratio 1)
        assert!(m - 1.0 > 5.0 * se, "{m} ± {se}");
    }
}

/// Hostile laws: a law whose exact statistics cannot be computed is refused when the scenario is
/// validated, naming the parameter, so nothing panics after an ensemble has run.
#[test]
fn degenerate_laws_are_refused_up_front_naming_the_parameter() {
    for (rule, key) in [
        (
            json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": {"beta": {"a": 1e300, "b": 2, "lo": 0, "hi": 2}}}),
            "rule.alpha",
        ),
        (
            json!({"kind": "symmetric", "theta_deg": {"beta": {"a": 2, "b": 1e200, "lo": 10, "hi": 50}}}),
            "rule.theta_deg",
        ),
    ] {
        let r = Scenario::from_value(
            json!({"name": "d", "lattice": {"kind": "slab", "width": 41, "layers": 10, "sides": "periodic"},
                   "rule": rule, "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}, "samples": 3}),
            "test",
        )
        .unwrap()
        .validate();
        let e = r.expect_err("refused");
        assert!(e.to_string().contains(key), "{e}");
    }
    // the mean-response layer itself, handed an unvalidated scenario with such a law, returns an
    // error naming the parameter (never a panic)
    let raw = Scenario::from_value(
        json!({"name": "d", "lattice": {"kind": "slab", "width": 41, "layers": 10, "sides": "periodic"},
               "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": {"beta": {"a": 1e300, "b": 2, "lo": 0, "hi": 2}}},
               "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]}, "samples": 3}),
        "test",
    )
    .unwrap();
    let e = mean_response::mean_coefs(&raw).expect_err("no mean coefficients");
    assert!(e.to_string().contains("rule.alpha"), "{e}");
    // extreme but computable laws: a result, finite stability, no panic
    for a in [1e-300, 1e-20, 1e20, 1e150] {
        let sc = point_response(
            json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": {"beta": {"a": a, "b": 2, "lo": 0, "hi": 2}}}),
            41,
            10,
            vec![],
            1,
            3,
        );
        let st = stability(&sc);
        assert!(st.growth_per_layer.is_finite(), "a = {a}: {st:?}");
    }
}
