//! q-model fractions: JSON forms, pinned values, validation and moments.

use super::*;
use crate::rng::stream;

// ---------------------------------------------------------------- serde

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

// ---------------------------------------------------------------- value stability

#[test]
fn fraction_values_are_stable() {
    let q = QParam::Scalar(Param::Uniform { lo: 0.2, hi: 0.8 });
    assert_bits(&fractions(&q, 2, 2), &PIN_Q_SCALAR);
    assert_pinned(&fractions(&QParam::UniformSimplex, 3, 2), &PIN_Q_SIMPLEX);
    assert_pinned(&fractions(&QParam::Dirichlet(0.5), 3, 2), &PIN_Q_DIRICHLET);
    assert_bits(&fractions(&QParam::Singular, 3, 4), &PIN_Q_SINGULAR);
}

// Values produced by stream(42, 0) with rand 0.10.5 / rand_distr 0.6.0.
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
