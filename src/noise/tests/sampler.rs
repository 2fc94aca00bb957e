//! Samplers: exact statistics, sampling mechanics and pinned values.

use super::*;
use crate::numerics::special::normal_mass;
use crate::rng::stream;
use rand_distr::Distribution;

// ---------------------------------------------------------------- exact statistics

#[test]
fn expect_reproduces_closed_form_moments() {
    for (p, range) in laws() {
        let s = sampler(p, range);
        let m = s.mean();
        let v = s.variance();
        assert!(v > 0.0, "{p}");
        assert_rel(s.expect(|_| 1.0), 1.0, 1e-13);
        assert_rel(s.expect(|x| x), m, 1e-12);
        assert_rel(s.expect(|x| x * x), v + m * m, 1e-12);
        assert_rel(s.expect(|x| (x - m) * (x - m)), v, 1e-11);
    }
}

#[test]
fn expect_matches_closed_forms_of_non_polynomial_functions() {
    // Uniform: E[e^X] and E[tan θ].
    let s = sampler(Param::Uniform { lo: 0.1, hi: 0.4 }, K);
    assert_rel(
        s.expect(f64::exp),
        (0.4f64.exp() - 0.1f64.exp()) / 0.3,
        1e-13,
    );
    let s = sampler(Param::Uniform { lo: 20.0, hi: 70.0 }, THETA);
    let (a, b) = (20f64.to_radians(), 70f64.to_radians());
    assert_rel(
        s.expect(|t| t.to_radians().tan()),
        (a.cos().ln() - b.cos().ln()) / (b - a),
        1e-13,
    );
    // Truncated normal: moment generating function.
    for (mean, std, range) in [
        (0.2, 0.3, ALPHA),
        (0.9, 0.3, K),
        (0.5, 0.2, ValidRange::REAL),
    ] {
        let s = sampler(Param::Normal { mean, std }, range);
        let t = 1.7;
        let (al, be) = ((range.lo() - mean) / std, (range.hi() - mean) / std);
        let want = (mean * t + 0.5 * std * std * t * t).exp()
            * normal_mass(al - std * t, be - std * t)
            / normal_mass(al, be);
        assert_rel(s.expect(|x| (t * x).exp()), want, 1e-12);
    }
    // Beta: E[e^(tY)] = 1F1(a; a + b; t), summed as a series.
    for (a, b) in [(0.5, 0.5), (0.3, 2.7), (2.0, 5.0)] {
        let s = sampler(
            Param::Beta {
                a,
                b,
                lo: 0.0,
                hi: 1.0,
            },
            Q_RANGE,
        );
        let t: f64 = 2.5;
        let (mut term, mut want) = (1.0, 1.0);
        for k in 0..80 {
            let kf = k as f64;
            term *= (a + kf) / (a + b + kf) * t / (kf + 1.0);
            want += term;
        }
        assert_rel(s.expect(|y| (t * y).exp()), want, 1e-13);
    }
    // A beta(1, 1) is the uniform law.
    let u = sampler(Param::Uniform { lo: 0.2, hi: 0.9 }, K);
    let b = sampler(
        Param::Beta {
            a: 1.0,
            b: 1.0,
            lo: 0.2,
            hi: 0.9,
        },
        K,
    );
    assert_rel(b.expect(f64::sin), u.expect(f64::sin), 1e-14);
}

#[test]
fn monte_carlo_means_agree_with_expect() {
    let n = 200_000;
    type Named = (&'static str, fn(f64) -> f64);
    let gs: [Named; 3] = [
        ("x", |x| x),
        ("x^2", |x| x * x),
        ("cos", |x| (3.0 * x).cos()),
    ];
    for (i, (p, range)) in laws().into_iter().enumerate() {
        let s = sampler(p, range);
        let x = draws(&s, 100 + i as u64, n);
        assert!(x.iter().all(|&v| range.contains(v)), "{p}");
        for (gname, g) in gs {
            let e = s.expect(g);
            let var = s.expect(|x| g(x) * g(x)) - e * e;
            let se = (var / n as f64).sqrt();
            let mc = x.iter().map(|&v| g(v)).sum::<f64>() / n as f64;
            assert!(
                (mc - e).abs() < 4.0 * se,
                "{p} on {range}, E[{gname}]: MC {mc} vs exact {e} (se {se:e})"
            );
        }
    }
}

// ---------------------------------------------------------------- sampling mechanics

#[test]
fn fill_equals_repeated_sample() {
    for (p, range) in laws() {
        let s = sampler(p, range);
        let mut a = stream(7, 3);
        let mut b = a.clone();
        let mut out = vec![0.0; 257];
        s.fill(&mut a, &mut out);
        let one: Vec<f64> = (0..257).map(|_| s.sample(&mut b)).collect();
        assert_bits(&out, &one);
        assert_eq!(a, b, "{p}: generators must end in the same state");
    }
}

#[test]
fn fixed_parameters_use_no_randomness() {
    let s = sampler(Param::Fixed(0.3), K);
    assert!(s.is_fixed() && Param::Fixed(0.3).is_fixed());
    assert!(!Param::Uniform { lo: 0.1, hi: 0.2 }.is_fixed());
    let mut rng = stream(1, 1);
    let before = rng.clone();
    let mut out = [0.0; 5];
    s.fill(&mut rng, &mut out);
    assert_eq!(out, [0.3; 5]);
    assert_eq!(s.sample(&mut rng), 0.3);
    assert_eq!(rng, before);
    assert_eq!(
        (s.mean(), s.variance(), s.expect(|x| x * x)),
        (0.3, 0.0, 0.09)
    );
}

// ---------------------------------------------------------------- value stability

#[test]
fn uniform_values_are_stable() {
    let s = sampler(Param::Uniform { lo: 0.1, hi: 0.4 }, K);
    assert_bits(&draws(&s, 42, 4), &PIN_UNIFORM);
}

#[test]
fn normal_values_are_stable() {
    let s = sampler(
        Param::Normal {
            mean: 0.5,
            std: 0.2,
        },
        ValidRange::REAL,
    );
    assert_pinned(&draws(&s, 42, 4), &PIN_NORMAL);
    let s = sampler(
        Param::Normal {
            mean: 0.2,
            std: 0.3,
        },
        ALPHA,
    );
    assert_pinned(&draws(&s, 42, 4), &PIN_NORMAL_TRUNC);
}

#[test]
fn beta_values_are_stable() {
    // rand_distr uses Cheng's BB algorithm for min(a, b) > 1, BC otherwise.
    let s = sampler(
        Param::Beta {
            a: 2.0,
            b: 5.0,
            lo: 10.0,
            hi: 60.0,
        },
        THETA,
    );
    assert_pinned(&draws(&s, 42, 4), &PIN_BETA_BB);
    let s = sampler(
        Param::Beta {
            a: 0.5,
            b: 0.5,
            lo: 0.0,
            hi: 1.0,
        },
        K,
    );
    assert_pinned(&draws(&s, 42, 4), &PIN_BETA_BC);
}

// Values produced by stream(42, 0) with rand 0.10.5 / rand_distr 0.6.0. The
// uniform ones agree to 1e-16 with 0.1 + 0.3·(u64 >> 12)/2^52 computed from the
// independently reproduced stream (see rng.rs): uniform draws use one u64 each.
const PIN_UNIFORM: [f64; 4] = [
    0.265669976545711,
    0.24423480473876802,
    0.1283035694642315,
    0.3254523791523266,
];
const PIN_NORMAL: [f64; 4] = [
    0.5329328313363643,
    0.48457048623401544,
    -0.01078252034135152,
    0.607237818086298,
];
const PIN_NORMAL_TRUNC: [f64; 4] = [
    0.2493992470045464,
    0.1768557293510232,
    0.36085672712944683,
    0.16494069275407627,
];
const PIN_BETA_BB: [f64; 4] = [
    25.648813053026092,
    14.478339455341462,
    23.231741666325906,
    18.115755024756993,
];
const PIN_BETA_BC: [f64; 4] = [
    0.6033387485239587,
    0.4155775745000105,
    0.08806867880643181,
    0.761138063742262,
];

#[test]
fn uniform_f64_samples_exactly_as_rand_uniform() {
    use rand::distr::Uniform;
    for (lo, hi) in [
        (0.0, 1.0),
        (0.1, 0.4),
        (0.0, 1.4),
        (25.0, 35.0),
        (-3.0, 1e-3),
        (2.0, 2.0),
    ] {
        let ours = UniformF64::new_inclusive(lo, hi).unwrap();
        let theirs = Uniform::new_inclusive(lo, hi).unwrap();
        let mut a = stream(9, 9);
        let mut b = a.clone();
        for _ in 0..10_000 {
            let want = theirs.sample(&mut a);
            let got = ours.from_bits(rand::Rng::next_u64(&mut b));
            assert_eq!(got.to_bits(), want.to_bits(), "[{lo}, {hi}]");
        }
    }
    // the extremes of the 52 random bits stay inside [lo, hi]
    let u = UniformF64::new_inclusive(0.1, 0.4).unwrap();
    assert_eq!(u.from_bits(0), 0.1);
    assert!(u.from_bits(u64::MAX) <= 0.4);
}
