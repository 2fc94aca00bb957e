//! Valid ranges and the floats that close their open ends.

use super::*;
use crate::noise::range::{next_down, next_up};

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
