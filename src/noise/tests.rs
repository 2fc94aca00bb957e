use super::*;
use crate::numerics::special::{normal_mass, normal_upper_tail};
use crate::rng::stream;

const THETA: ValidRange = ValidRange::open(0.0, 90.0);
const K: ValidRange = ValidRange::left_open(0.0, 1.0);
const ALPHA: ValidRange = ValidRange::at_least(0.0);

fn parse(s: &str) -> Result<Param, String> {
    serde_json::from_str::<Param>(s).map_err(|e| e.to_string())
}

fn parse_q(s: &str) -> Result<QParam, String> {
    serde_json::from_str::<QParam>(s).map_err(|e| e.to_string())
}

fn sampler(p: Param, range: ValidRange) -> Sampler {
    p.sampler("x", range).expect("valid parameter")
}

fn rel_close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs().max(f64::MIN_POSITIVE)
}

#[track_caller]
fn assert_rel(got: f64, want: f64, tol: f64) {
    assert!(
        rel_close(got, want, tol),
        "got {got:e}, want {want:e}, relative error {:e} > {tol:e}",
        ((got - want) / want).abs()
    );
}

/// Pins exact bit patterns (for laws computed without transcendental
/// functions, which every platform rounds the same way).
#[track_caller]
fn assert_bits(got: &[f64], want: &[f64]) {
    let g: Vec<u64> = got.iter().map(|x| x.to_bits()).collect();
    let w: Vec<u64> = want.iter().map(|x| x.to_bits()).collect();
    assert_eq!(g, w, "got {got:?}, want {want:?}");
}

/// Pins values of laws whose samplers use ln/exp, within 1e-14 relative:
/// a platform libm may differ in the last ulp, a changed stream gives
/// completely different numbers.
#[track_caller]
fn assert_pinned(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert!(rel_close(*g, *w, 1e-14), "got {got:?}, want {want:?}");
    }
}

fn draws(s: &Sampler, seed: u64, n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    s.fill(&mut stream(seed, 0), &mut out);
    out
}

// ---------------------------------------------------------------- ranges

#[test]
fn valid_range_contains_and_displays() {
    assert!(!THETA.contains(0.0) && THETA.contains(1e-300) && !THETA.contains(90.0));
    assert!(!K.contains(0.0) && K.contains(1.0) && !K.contains(1.0 + 1e-15));
    assert!(ALPHA.contains(0.0) && ALPHA.contains(1e300) && !ALPHA.contains(f64::INFINITY));
    assert!(!ALPHA.contains(f64::NAN));
    assert_eq!(THETA.to_string(), "(0, 90)");
    assert_eq!(K.to_string(), "(0, 1]");
    assert_eq!(ALPHA.to_string(), "[0, +inf)");
    assert_eq!(Q_RANGE.to_string(), "[0, 1]");
    assert_eq!(ValidRange::REAL.to_string(), "(-inf, +inf)");
    // An infinite end is open even if asked closed.
    assert!(ValidRange::closed(0.0, f64::INFINITY).hi_open());
}

#[test]
#[should_panic(expected = "lo < hi")]
fn valid_range_rejects_reversed_ends() {
    let _ = ValidRange::closed(1.0, 0.0);
}

#[test]
fn closed_bounds_are_the_nearest_admissible_floats() {
    let (lo, hi) = THETA.closed_bounds();
    assert_eq!(lo, f64::from_bits(1));
    assert!(lo > 0.0 && THETA.contains(lo));
    assert!(hi < 90.0 && THETA.contains(hi) && !THETA.contains(next_up(hi)));
    assert_eq!(next_down(1.0), 1.0 - f64::EPSILON / 2.0);
    assert_eq!(next_up(-1.0), -1.0 + f64::EPSILON / 2.0);
    assert_eq!(next_up(f64::NEG_INFINITY), f64::MIN);
}

// ---------------------------------------------------------------- serde

#[test]
fn param_json_round_trips_in_the_same_shape() {
    for (input, canonical) in [
        ("0.3", "0.3"),
        ("2", "2.0"),
        (r#"{"uniform":[0.1,0.4]}"#, r#"{"uniform":[0.1,0.4]}"#),
        (
            r#"{"normal":{"mean":0.5,"std":0.1}}"#,
            r#"{"normal":{"mean":0.5,"std":0.1}}"#,
        ),
        (
            r#"{"beta":{"a":2.0,"b":3.0,"lo":10.0,"hi":20.0}}"#,
            r#"{"beta":{"a":2.0,"b":3.0,"lo":10.0,"hi":20.0}}"#,
        ),
        (
            r#"{"beta":{"a":0.5,"b":0.5}}"#,
            r#"{"beta":{"a":0.5,"b":0.5,"lo":0.0,"hi":1.0}}"#,
        ),
    ] {
        let p = parse(input).unwrap();
        let out = serde_json::to_string(&p).unwrap();
        assert_eq!(out, canonical);
        assert_eq!(parse(&out).unwrap(), p);
    }
    assert_eq!(
        parse(r#"{"normal":{"mean":1,"std":2}}"#).unwrap(),
        Param::Normal {
            mean: 1.0,
            std: 2.0
        }
    );
}

#[test]
fn param_json_errors_say_what_is_allowed() {
    for bad in [
        r#""0.3""#,
        "[0.1, 0.2]",
        "true",
        r#"{"unifrom":[0,1]}"#,
        r#"{"uniform":[0,1],"normal":{"mean":0,"std":1}}"#,
        r#"{"normal":{"mean":0,"sd":1}}"#,
        r#"{"normal":{"mean":0,"std":1,"sd":1}}"#,
        r#"{"uniform":[0,1,2]}"#,
    ] {
        let e = parse(bad).unwrap_err();
        assert!(e.contains(r#"{"uniform": [lo, hi]}"#), "{bad}: {e}");
    }
    let e = parse(r#"{"normal":{"mean":0,"std":1,"sd":1}}"#).unwrap_err();
    assert!(e.contains("unknown field `sd`"), "{e}");
    let e = parse(r#"{"unifrom":[0,1]}"#).unwrap_err();
    assert!(e.contains("unifrom"), "{e}");
    // Ill-formed laws are refused at parse time with the reason.
    let e = parse(r#"{"uniform":[0.5,0.1]}"#).unwrap_err();
    assert!(e.contains("lo <= hi"), "{e}");
    let e = parse(r#"{"normal":{"mean":0,"std":-1}}"#).unwrap_err();
    assert!(e.contains("std must be >= 0"), "{e}");
    let e = parse(r#"{"beta":{"a":0,"b":1}}"#).unwrap_err();
    assert!(e.contains("must be > 0"), "{e}");
    let e = parse(r#"{"beta":{"a":1,"b":1,"lo":2,"hi":2}}"#).unwrap_err();
    assert!(e.contains("lo < hi"), "{e}");
}

#[test]
fn qparam_json_round_trips_in_the_same_shape() {
    for (input, want) in [
        ("0.25", QParam::Scalar(Param::Fixed(0.25))),
        (
            r#"{"uniform":[0.2,0.8]}"#,
            QParam::Scalar(Param::Uniform { lo: 0.2, hi: 0.8 }),
        ),
        ("[0.2,0.5,0.3]", QParam::Explicit(vec![0.2, 0.5, 0.3])),
        (r#""uniform_simplex""#, QParam::UniformSimplex),
        (r#""singular""#, QParam::Singular),
        (r#"{"dirichlet":0.5}"#, QParam::Dirichlet(0.5)),
    ] {
        let q = parse_q(input).unwrap();
        assert_eq!(q, want);
        let out = serde_json::to_string(&q).unwrap();
        assert_eq!(parse_q(&out).unwrap(), q, "{out}");
    }
    assert_eq!(
        serde_json::to_string(&QParam::Dirichlet(2.0)).unwrap(),
        r#"{"dirichlet":2.0}"#
    );
    assert_eq!(
        serde_json::to_string(&QParam::UniformSimplex).unwrap(),
        r#""uniform_simplex""#
    );
}

#[test]
fn qparam_json_errors_are_clear() {
    let e = parse_q(r#""uniform""#).unwrap_err();
    assert!(
        e.contains("\"uniform_simplex\"") && e.contains("\"singular\""),
        "{e}"
    );
    let e = parse_q("[0.5, 0.6]").unwrap_err();
    assert!(e.contains("sum to"), "{e}");
    let e = parse_q("[1.5, -0.5]").unwrap_err();
    assert!(e.contains("[0, 1]"), "{e}");
    let e = parse_q(r#"{"dirichlet":-1}"#).unwrap_err();
    assert!(e.contains("> 0"), "{e}");
    let e = parse_q("null").unwrap_err();
    assert!(e.contains("uniform_simplex"), "{e}");
}

// ---------------------------------------------------------------- validation

#[test]
fn fixed_values_must_be_inside_the_range() {
    assert!(Param::Fixed(45.0).validate("theta", THETA).is_ok());
    let e = Param::Fixed(90.0).validate("theta", THETA).unwrap_err();
    assert_eq!(
        e,
        NoiseError::OutOfRange {
            name: "theta".into(),
            value: 90.0,
            range: THETA
        }
    );
    assert_eq!(
        e.to_string(),
        "parameter `theta` = 90 is outside its valid range (0, 90)"
    );
    assert!(Param::Fixed(0.0).validate("k", K).is_err());
    assert!(Param::Fixed(1.0).validate("k", K).is_ok());
    // Degenerate laws are fixed values and checked as such.
    assert!(Param::Uniform { lo: 0.0, hi: 0.0 }
        .validate("k", K)
        .is_err());
    let s = sampler(
        Param::Normal {
            mean: 0.5,
            std: 0.0,
        },
        K,
    );
    assert_eq!(s.fixed_value(), Some(0.5));
    assert!(sampler(
        Param::Normal {
            mean: 0.5,
            std: -0.0
        },
        K
    )
    .is_fixed());
}

#[test]
fn bounded_supports_leaving_the_range_are_refused() {
    let e = Param::Uniform { lo: -0.1, hi: 0.5 }
        .validate("alpha", ALPHA)
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("`alpha`")
            && msg.contains(r#"{"uniform":[-0.1,0.5]}"#)
            && msg.contains("[0, +inf)"),
        "{msg}"
    );
    assert!(Param::Uniform { lo: 10.0, hi: 95.0 }
        .validate("theta", THETA)
        .is_err());
    let beta = Param::Beta {
        a: 2.0,
        b: 2.0,
        lo: 0.5,
        hi: 1.2,
    };
    assert!(matches!(
        beta.validate("k", K),
        Err(NoiseError::SupportOutsideRange { hi, .. }) if hi == 1.2
    ));
    // Touching an open end is allowed (probability zero)...
    assert!(Param::Uniform { lo: 0.0, hi: 90.0 }
        .validate("theta", THETA)
        .is_ok());
    assert!(Param::Beta {
        a: 0.5,
        b: 0.5,
        lo: 0.0,
        hi: 1.0
    }
    .validate("k", K)
    .is_ok());
    // ...and the malformed-law check names the parameter.
    let e = Param::Normal {
        mean: 0.0,
        std: -1.0,
    }
    .validate("alpha", ALPHA)
    .unwrap_err();
    assert!(
        e.to_string().starts_with("parameter `alpha`: normal std"),
        "{e}"
    );
}

#[test]
fn samples_never_hit_an_excluded_end() {
    // beta(0.01, 1) underflows to exactly 0 with probability ≈ 1e-3, although
    // 0 has probability zero under the law; with k ∈ (0, 1] all draws must be > 0.
    let s = sampler(
        Param::Beta {
            a: 0.01,
            b: 1.0,
            lo: 0.0,
            hi: 1.0,
        },
        K,
    );
    let x = draws(&s, 3, 20_000);
    assert!(x.iter().all(|&v| K.contains(v)));
    // The same law on a closed range does produce exact zeros: the check is
    // what removes them.
    let s = sampler(
        Param::Beta {
            a: 0.01,
            b: 1.0,
            lo: 0.0,
            hi: 1.0,
        },
        Q_RANGE,
    );
    assert!(draws(&s, 3, 20_000).contains(&0.0));
    let acc = Accept::new(K, 0.0, 1.0);
    assert!(acc.needed && !acc.ok(0.0) && acc.ok(f64::from_bits(1)) && acc.ok(1.0));
    assert!(!Accept::new(K, 0.1, 1.0).needed);
}

#[test]
fn normal_is_truncated_and_refused_when_mostly_outside() {
    // Mean outside but 2.3 % of the mass inside: accepted, truncated.
    let p = Param::Normal {
        mean: -0.2,
        std: 0.1,
    };
    let s = sampler(p, ALPHA);
    assert_rel(s.acceptance(), normal_upper_tail(2.0), 1e-15);
    assert!(draws(&s, 1, 10_000).iter().all(|&x| x >= 0.0));
    assert!(s.mean() > 0.0);
    // 3.5 std outside: mass 2.3e-4 < 1e-3, refused with an actionable message.
    let p = Param::Normal {
        mean: -0.35,
        std: 0.1,
    };
    let e = p.validate("alpha", ALPHA).unwrap_err();
    match &e {
        NoiseError::TruncationTooSevere { acceptance, .. } => {
            assert_rel(*acceptance, normal_upper_tail(3.5), 1e-14)
        }
        other => panic!("wrong error {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("`alpha`") && msg.contains("2.326e-4") && msg.contains("move the mean"),
        "{msg}"
    );
    // Far outside: the mass underflows to zero, still a clean refusal.
    assert!(Param::Normal {
        mean: 1e6,
        std: 1.0
    }
    .validate("k", K)
    .is_err());
}

// ---------------------------------------------------------------- exact statistics

fn laws() -> Vec<(Param, ValidRange)> {
    vec![
        (Param::Uniform { lo: 0.1, hi: 0.4 }, K),
        (Param::Uniform { lo: 0.0, hi: 90.0 }, THETA),
        (
            Param::Normal {
                mean: 0.5,
                std: 0.2,
            },
            ValidRange::REAL,
        ),
        (
            Param::Normal {
                mean: 0.2,
                std: 0.3,
            },
            ALPHA,
        ),
        (
            Param::Normal {
                mean: 0.9,
                std: 0.3,
            },
            K,
        ),
        (
            Param::Normal {
                mean: -0.2,
                std: 0.1,
            },
            ALPHA,
        ),
        (
            Param::Normal {
                mean: 30.0,
                std: 20.0,
            },
            THETA,
        ),
        (
            Param::Beta {
                a: 2.0,
                b: 5.0,
                lo: 10.0,
                hi: 60.0,
            },
            THETA,
        ),
        (
            Param::Beta {
                a: 0.5,
                b: 0.5,
                lo: 0.0,
                hi: 1.0,
            },
            K,
        ),
        (
            Param::Beta {
                a: 0.3,
                b: 1.7,
                lo: 0.0,
                hi: 2.0,
            },
            ALPHA,
        ),
    ]
}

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

fn fractions(q: &QParam, n: usize, grains: usize) -> Vec<f64> {
    let mut out = vec![f64::NAN; n * grains];
    q.fill_fractions(n, &mut stream(42, 0), &mut out).unwrap();
    out
}

#[test]
fn fraction_values_are_stable() {
    let q = QParam::Scalar(Param::Uniform { lo: 0.2, hi: 0.8 });
    assert_bits(&fractions(&q, 2, 2), &PIN_Q_SCALAR);
    assert_pinned(&fractions(&QParam::UniformSimplex, 3, 2), &PIN_Q_SIMPLEX);
    assert_pinned(&fractions(&QParam::Dirichlet(0.5), 3, 2), &PIN_Q_DIRICHLET);
    assert_bits(&fractions(&QParam::Singular, 3, 4), &PIN_Q_SINGULAR);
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
const PIN_Q_SCALAR: [f64; 4] = [
    0.531339953091422,
    0.468660046908578,
    0.48846960947753604,
    0.511530390522464,
];
const PIN_Q_SIMPLEX: [f64; 6] = [
    0.3454852502309442,
    0.45574134572738473,
    0.1987734040416712,
    0.24582036132629084,
    0.22852640489656073,
    0.5256532337771483,
];
const PIN_Q_DIRICHLET: [f64; 6] = [
    0.3181267645485342,
    0.5672309556928263,
    0.11464227975863953,
    0.4292975350952487,
    0.10101801265148762,
    0.46968445225326366,
];
const PIN_Q_SINGULAR: [f64; 12] = [0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];

// ---------------------------------------------------------------- q-model

#[test]
fn fraction_laws_are_validated_against_the_neighbour_count() {
    assert!(QParam::Scalar(Param::Fixed(0.3)).validate(2).is_ok());
    let e = QParam::Scalar(Param::Fixed(0.3)).validate(3).unwrap_err();
    assert!(e.to_string().contains("rule has 3"), "{e}");
    let e = QParam::Scalar(Param::Fixed(1.2)).validate(2).unwrap_err();
    assert!(e.to_string().contains("[0, 1]"), "{e}");
    let e = QParam::Scalar(Param::Uniform { lo: 0.5, hi: 1.5 })
        .validate(2)
        .unwrap_err();
    assert!(matches!(e, NoiseError::SupportOutsideRange { .. }));
    assert!(QParam::Explicit(vec![0.2, 0.3, 0.5]).validate(3).is_ok());
    assert!(QParam::Explicit(vec![0.2, 0.3, 0.5]).validate(2).is_err());
    let e = QParam::Explicit(vec![0.2, 0.3, 0.5 + 1e-11])
        .validate(3)
        .unwrap_err();
    assert!(e.to_string().contains("sum to"), "{e}");
    assert!(QParam::Explicit(vec![0.2, 0.3, 0.5 + 1e-13])
        .validate(3)
        .is_ok());
    assert!(QParam::Explicit(vec![1.5, -0.5]).validate(2).is_err());
    assert!(QParam::Dirichlet(0.0).validate(3).is_err());
    assert!(QParam::Singular.validate(0).is_err());
    assert!(QParam::UniformSimplex.validate(5).is_ok());
}

#[test]
fn fractions_are_valid_per_grain() {
    let grains = 1000;
    for (q, n) in [
        (
            QParam::Scalar(Param::Beta {
                a: 2.0,
                b: 2.0,
                lo: 0.0,
                hi: 1.0,
            }),
            2,
        ),
        (QParam::Explicit(vec![0.25, 0.75]), 2),
        (QParam::UniformSimplex, 3),
        (QParam::Dirichlet(0.01), 4),
        (QParam::Dirichlet(3.0), 3),
        (QParam::Singular, 3),
        (QParam::Singular, 1),
    ] {
        let out = fractions(&q, n, grains);
        for g in out.chunks_exact(n) {
            assert!(g.iter().all(|&x| (0.0..=1.0).contains(&x)), "{q:?}: {g:?}");
            let sum: f64 = g.iter().sum();
            assert!((sum - 1.0).abs() < 1e-14, "{q:?}: {g:?}");
        }
        if q == QParam::Singular {
            assert!(out.iter().all(|&x| x == 0.0 || x == 1.0));
        }
    }
}

#[test]
#[should_panic(expected = "not a multiple")]
fn fraction_buffer_must_hold_whole_grains() {
    let s = QParam::UniformSimplex.sampler(3).unwrap();
    s.fill_fractions(&mut stream(0, 0), &mut [0.0; 4]);
}

#[test]
fn fixed_fractions_use_no_randomness() {
    for q in [
        QParam::Scalar(Param::Fixed(0.3)),
        QParam::Explicit(vec![0.3, 0.7]),
    ] {
        assert!(q.is_fixed());
        let s = q.sampler(2).unwrap();
        assert!(s.is_fixed());
        let mut rng = stream(3, 3);
        let before = rng.clone();
        let mut out = [0.0; 6];
        s.fill_fractions(&mut rng, &mut out);
        assert_eq!(rng, before);
        assert_eq!(out, [0.3, 0.7, 0.3, 0.7, 0.3, 0.7]);
    }
    assert!(!QParam::Singular.is_fixed());
}

#[test]
fn fraction_moments_agree_with_monte_carlo() {
    let grains = 100_000;
    for (q, n) in [
        (QParam::Scalar(Param::Uniform { lo: 0.2, hi: 0.9 }), 2),
        (QParam::UniformSimplex, 2),
        (QParam::UniformSimplex, 3),
        (QParam::Dirichlet(0.4), 3),
        (QParam::Singular, 3),
        (QParam::Explicit(vec![0.1, 0.6, 0.3]), 3),
    ] {
        let s = q.sampler(n).unwrap();
        let mut out = vec![0.0; n * grains];
        s.fill_fractions(&mut stream(11, 0), &mut out);
        let mean = s.mean_fractions();
        let second = s.second_moments();
        for i in 0..n {
            for j in 0..n {
                let m2 = second[i * n + j];
                // The product q_i q_j lies in [0, 1]: variance <= m2 - m2².
                let se = ((m2 - m2 * m2).max(0.0) / grains as f64).sqrt();
                let mc: f64 = out.chunks_exact(n).map(|g| g[i] * g[j]).sum::<f64>() / grains as f64;
                assert!(
                    (mc - m2).abs() <= 4.0 * se + 1e-15,
                    "{q:?}: E[q{i} q{j}] MC {mc} vs {m2}"
                );
            }
            let row: f64 = (0..n).map(|j| second[i * n + j]).sum();
            assert_rel(row, mean[i], 1e-14);
        }
    }
    // Uniform on the two-simplex: q ~ U(0, 1), so E[q²] = 1/3.
    let s = QParam::UniformSimplex.sampler(2).unwrap();
    assert_rel(s.second_moments()[0], 1.0 / 3.0, 1e-15);
}

#[test]
fn scalar_fractions_follow_the_scalar_sampler_stream() {
    let p = Param::Normal {
        mean: 0.4,
        std: 0.2,
    };
    let s = p.sampler("q", Q_RANGE).unwrap();
    let want = draws(&s, 42, 3);
    let got = fractions(&QParam::Scalar(p), 2, 3);
    for g in 0..3 {
        assert_eq!(got[2 * g].to_bits(), want[g].to_bits());
        assert_eq!(got[2 * g + 1].to_bits(), (1.0 - want[g]).to_bits());
    }
}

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
        let ours = super::UniformF64::new_inclusive(lo, hi).unwrap();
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
    let u = super::UniformF64::new_inclusive(0.1, 0.4).unwrap();
    assert_eq!(u.from_bits(0), 0.1);
    assert!(u.from_bits(u64::MAX) <= 0.4);
}
