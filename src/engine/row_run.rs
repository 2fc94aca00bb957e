//! The row forces of a run of grains that all add the same push to the row force (Trollope's
//! rule in the bulk of a row), in closed form: `r_1 = r + c`, `r_2 = r_1 + c`, …, each sum
//! rounded to nearest, exactly as the grain-by-grain loop forms them, without the loop.
//!
//! Within one binade `[2^E, 2^(E+1))` every value is an integer multiple of `u = 2^(E−52)`.
//! Write `c = (k + f) u` with an integer `k` and `0 ≤ f < 1`. When both neighbours `(R + k) u`
//! and `(R + k + 1) u` of the exact sum `r + c = (R + k + f) u` lie in the binade, the sum rounds
//! to `(R + k) u` for `f < ½` and to `(R + k + 1) u` for `f > ½`, whatever `R`: the sequence grows
//! by the same `d u` each step, so a whole stretch of it is `R + j d` in integers. The step out of
//! a binade, a tie (`f = ½`, which rounds by parity) and values outside the normal range are done
//! by the floating-point addition itself, so every value is bit for bit the loop's.

/// What a run of row forces `r_1 … r_m` holds: the first and the last value. The sequence is
/// non-decreasing (only runs with `r ≥ 0` and `c ≥ 0` are taken), so these are its smallest and
/// largest values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RowRun {
    /// `r_1 = r + c`.
    pub first: f64,
    /// `r_m`.
    pub last: f64,
}

/// The row forces of `m ≥ 1` grains that each add `c` to the row force `r` they receive, in
/// closed form; `None` unless `r ≥ 0`, `c ≥ 0` and both are finite (the caller then loops).
pub(super) fn uniform_row(r: f64, c: f64, m: usize) -> Option<RowRun> {
    if m == 0 || !(r >= 0.0 && c >= 0.0 && r.is_finite() && c.is_finite()) {
        return None;
    }
    let first = r + c;
    if c == 0.0 {
        // no push (a rule whose row force is in the incident force): r + 0 is r
        return Some(RowRun { first, last: first });
    }
    let mut r = first;
    let mut left = (m - 1) as u64;
    while left > 0 {
        if let Some((last, mant, d)) = stretch(r, c) {
            if d == 0 {
                // r + c rounds back to r: the sequence stands still
                break;
            }
            if mant <= last {
                // every step that starts at or below `last` stays inside the binade
                let j = ((last - mant) / d + 1).min(left);
                r = with_mantissa(r, mant + j * d);
                left -= j;
                continue;
            }
        }
        r += c;
        left -= 1;
    }
    Some(RowRun { first, last: r })
}

const MANT_BITS: u32 = 52;
const HIDDEN: u64 = 1 << MANT_BITS;

/// For `r` (positive, normal, not too small) and `c`: `(last, R, d)`, where `R` is `r`'s integer
/// mantissa (in `[2^52, 2^53)`), `d` the rounded step in units of `r`'s ulp and `last` the largest
/// mantissa a step may start from and stay in the binade; `None` for a tie or a value the closed
/// form does not take (then one floating-point step is made).
#[inline]
fn stretch(r: f64, c: f64) -> Option<(u64, u64, u64)> {
    let bits = r.to_bits();
    let e = (bits >> MANT_BITS) & 0x7ff;
    // r normal, and 2^(1075 − e) a normal power of two (e ≥ 53), below infinity
    if !(53..0x7ff).contains(&e) {
        return None;
    }
    let scale = f64::from_bits((1075 + 1023 - e) << MANT_BITS); // 2^(1075 − e) = 1 / ulp(r)
    let cu = c * scale; // exact: a power-of-two scaling that neither overflows nor underflows here
    if !cu.is_finite() || cu >= HIDDEN as f64 {
        return None;
    }
    let k = cu.floor();
    let f = cu - k;
    if f == 0.5 {
        return None;
    }
    let k = k as u64;
    let d = if f < 0.5 { k } else { k + 1 };
    let mant = (bits & (HIDDEN - 1)) | HIDDEN;
    // both neighbours of (R + k + f) u in the binade: R + k + 1 ≤ 2^53 − 1
    let last = (2 * HIDDEN).checked_sub(k + 2)?;
    Some((last, mant, d))
}

/// `r` with its integer mantissa replaced by `mant` (in `[2^52, 2^53)`, same binade).
#[inline]
fn with_mantissa(r: f64, mant: u64) -> f64 {
    debug_assert!((HIDDEN..2 * HIDDEN).contains(&mant));
    f64::from_bits((r.to_bits() & !(HIDDEN - 1)) | (mant & (HIDDEN - 1)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::splitmix64;

    fn serial(r: f64, c: f64, m: usize) -> (f64, f64) {
        let mut v = r + c;
        let first = v;
        for _ in 1..m {
            v += c;
        }
        (first, v)
    }

    fn check(r: f64, c: f64, m: usize) {
        let want = serial(r, c, m);
        let got = uniform_row(r, c, m).unwrap();
        assert_eq!(
            (got.first.to_bits(), got.last.to_bits()),
            (want.0.to_bits(), want.1.to_bits()),
            "r = {r:e}, c = {c:e}, m = {m}: {got:?} vs {want:?}"
        );
    }

    #[test]
    fn closed_form_gives_the_bits_of_the_loop() {
        // Trollope-like pushes, short numbers (ties), tiny and huge steps, binade crossings
        for &c in &[
            0.2886751345948129,
            0.5,
            0.75,
            1.0,
            3.0,
            1e-300,
            1e-17,
            0.1,
            1e300,
            f64::MAX / 4.0,
            f64::MIN_POSITIVE,
        ] {
            for &r in &[0.0, -0.0, 0.3, 1.0, 1e6, 4503599627370495.0, 1e-310, 1e308] {
                for m in [1, 2, 3, 17, 1000, 4096, 100_000] {
                    check(r, c, m);
                }
            }
        }
        // random pushes from 2^-63 to 2^17 (full mantissas), random starts and lengths
        let mut state = 5u64;
        let mut next = move || splitmix64(&mut state);
        for _ in 0..2000 {
            let c = f64::from_bits(0x3c00_0000_0000_0000 + next() % 0x0500_0000_0000_0000);
            let r = if next() % 2 == 0 {
                0.0
            } else {
                c * (next() % 10_000) as f64 * 1.2345
            };
            check(r, c, 1 + (next() % 20_000) as usize);
        }
    }

    #[test]
    fn runs_it_does_not_take_are_refused() {
        assert!(uniform_row(-1.0, 1.0, 5).is_none());
        assert_eq!(
            uniform_row(0.0, 0.0, 5),
            Some(RowRun {
                first: 0.0,
                last: 0.0
            })
        );
        assert!(uniform_row(1.0, -1.0, 5).is_none());
        assert!(uniform_row(f64::NAN, 1.0, 5).is_none());
        assert!(uniform_row(1.0, f64::INFINITY, 5).is_none());
        assert!(uniform_row(1.0, 1.0, 0).is_none());
    }
}
