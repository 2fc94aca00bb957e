//! Validation of a parameter against its range: the truncation rule.

use super::*;
use crate::noise::bounded::Accept;
use crate::numerics::special::normal_upper_tail;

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

#[test]
fn beta_shapes_too_large_for_the_quadrature_are_refused() {
    // (a − 1)² overflows in the Gauss–Jacobi recurrence of `expect`: a clean refusal, not a panic.
    let p = Param::Beta {
        a: 1e300,
        b: 1.0,
        lo: 10.0,
        hi: 60.0,
    };
    let e = p.validate("theta", THETA).unwrap_err();
    assert!(matches!(e, NoiseError::Malformed { .. }), "{e}");
    assert!(e.to_string().contains("smaller shapes"), "{e}");
}
