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
    // uniform on the simplex is drawn without transcendental functions: exact bits
    assert_bits(&fractions(&QParam::UniformSimplex, 3, 2), &PIN_Q_SIMPLEX);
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
// Re-pinned when "uniform_simplex" moved from normalised exponentials to the spacings of sorted
// uniforms (the same law, exact bits, vectorised; docs/performance.md). The old pin was
// [0.3454852502309442, 0.45574134572738473, 0.1987734040416712, 0.24582036132629084,
//  0.22852640489656073, 0.5256532337771483].
const PIN_Q_SIMPLEX: [f64; 6] = [
    0.48078268246255984,
    0.07145057268981003,
    0.4477667448476301,
    0.09434523154743824,
    0.657162698960317,
    0.24849206949224478,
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

// ---------------------------------------------------------------- uniform on the simplex

/// Kolmogorov–Smirnov distance of the sample `x` from the law with CDF `cdf`.
fn ks_distance(mut x: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    x.sort_unstable_by(f64::total_cmp);
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, &v)| {
            let f = cdf(v);
            (f - i as f64 / n).abs().max((f - (i + 1) as f64 / n).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn uniform_simplex_marginals_are_dirichlet_one() {
    // Dirichlet(1, …, 1) on n neighbours: every fraction is Beta(1, n − 1), with
    // CDF 1 − (1 − x)^(n − 1). KS test with a fixed seed; 1.95/√N is the 0.1 % critical value.
    let grains = 20_000;
    for n in [2, 3, 4, 5] {
        let out = fractions(&QParam::UniformSimplex, n, grains);
        let crit = 1.95 / (grains as f64).sqrt();
        for j in 0..n {
            let col: Vec<f64> = out.chunks_exact(n).map(|g| g[j]).collect();
            let d = ks_distance(col, |x| 1.0 - (1.0 - x).powi(n as i32 - 1));
            assert!(d < crit, "n = {n}, fraction {j}: KS distance {d} >= {crit}");
        }
        // and a wrong law is rejected by the same test: Beta(1, n) for the first fraction
        let col: Vec<f64> = out.chunks_exact(n).map(|g| g[0]).collect();
        let d = ks_distance(col, |x| 1.0 - (1.0 - x).powi(n as i32));
        assert!(
            d > crit,
            "n = {n}: the KS test cannot tell Beta(1, n) apart ({d})"
        );
    }
}

#[test]
fn uniform_simplex_joint_law_is_flat() {
    // three fractions: (q0, q2) is uniform on the triangle q0 + q2 ≤ 1 (density 2). χ² over the
    // cells of a 20 × 20 grid that meet the triangle: the 190 inside it have probability 2/400,
    // the 20 the diagonal halves 1/400; the cells above it must stay empty.
    let grains = 200_000;
    let out = fractions(&QParam::UniformSimplex, 3, grains);
    let m = 20;
    let mut counts = vec![0u64; m * m];
    for g in out.chunks_exact(3) {
        let (a, c) = ((g[0] * m as f64) as usize, (g[2] * m as f64) as usize);
        counts[a.min(m - 1) * m + c.min(m - 1)] += 1;
        assert_eq!(g[0] + g[1] + g[2], 1.0, "{g:?}");
    }
    let (mut chi2, mut cells) = (0.0, 0usize);
    for a in 0..m {
        for c in 0..m {
            let p = match (a + c).cmp(&(m - 1)) {
                std::cmp::Ordering::Less => 2.0,
                std::cmp::Ordering::Equal => 1.0,
                std::cmp::Ordering::Greater => 0.0,
            } / (m * m) as f64;
            let n = counts[a * m + c] as f64;
            if p == 0.0 {
                assert_eq!(n, 0.0, "cell ({a}, {c}) lies above q0 + q2 = 1");
                continue;
            }
            let e = p * grains as f64;
            chi2 += (n - e) * (n - e) / e;
            cells += 1;
        }
    }
    // 209 degrees of freedom: mean 209, sd 20.4; 300 is 4.4 sd out
    assert_eq!(cells, 210);
    assert!(chi2 < 300.0, "chi2 = {chi2} over {cells} cells");
}

#[test]
fn two_neighbour_simplex_is_the_uniform_scalar_law() {
    // the same law as q ~ U[0, 1], and the same draws
    let simplex = fractions(&QParam::UniformSimplex, 2, 64);
    let uniform = fractions(&QParam::Scalar(Param::Uniform { lo: 0.0, hi: 1.0 }), 2, 64);
    assert_bits(&simplex, &uniform);
    assert!(QParam::UniformSimplex
        .sampler(2)
        .unwrap()
        .scalar()
        .is_some());
}

#[test]
fn struct_of_arrays_simplex_fill_gives_the_grain_major_values() {
    let s = QParam::UniformSimplex.sampler(3).unwrap();
    assert!(s.is_simplex3());
    for len in [0, 1, 7, 8, 9, 100, 1025] {
        let mut want = vec![0.0; 3 * len];
        s.fill_fractions(&mut crate::rng::block_stream(3, 1), &mut want);
        let (mut scratch, mut q0, mut q2) = (vec![0.0; 2 * len], vec![0.0; len], vec![0.0; len]);
        let mut rng = crate::rng::block_stream(3, 1);
        fill_simplex3(&mut rng, &mut scratch, &mut q0, &mut q2);
        for g in 0..len {
            assert_eq!(q0[g].to_bits(), want[3 * g].to_bits());
            assert_eq!(q2[g].to_bits(), want[3 * g + 2].to_bits());
            assert_eq!((1.0 - q0[g] - q2[g]).to_bits(), want[3 * g + 1].to_bits());
        }
    }
}
