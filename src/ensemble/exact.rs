//! Exact, order-independent sums: 128-bit fixed-point quantisation of forces and lobe moments.

use serde::{Deserialize, Serialize};

// `Exact` is serialised in `exact_json.rs` (a list of decimal strings, or a token)

/// A sum of quantised values, exact and order-independent.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Exact(pub Vec<i128>);

impl<'de> Deserialize<'de> for Exact {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v: Vec<String> = Vec::deserialize(d)?;
        v.iter()
            .map(|s| s.parse::<i128>().map_err(serde::de::Error::custom))
            .collect::<Result<Vec<_>, _>>()
            .map(Exact)
    }
}

impl Exact {
    pub(super) fn zeros(n: usize) -> Exact {
        Exact(vec![0; n])
    }
    pub(super) fn add(&mut self, other: &Exact) {
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            *a += *b;
        }
    }
}

/// Fixed-point scales of the accumulators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Scales {
    /// Values are rounded to multiples of 2^-shift1.
    pub shift1: i32,
    /// Squared values are rounded to multiples of 2^-shift2.
    pub shift2: i32,
    /// Binary exponent of the largest admissible |value|.
    pub bound_exp: i32,
}

impl Scales {
    /// Scales for values bounded by 64 × `total` over at most `samples` realisations.
    pub fn new(total: f64, samples: u64) -> Scales {
        let total = if total > 0.0 { total } else { 1.0 };
        let bound_exp = (64.0 * total).log2().ceil() as i32;
        let n_exp = ((samples + 1) as f64).log2().ceil() as i32;
        Scales {
            shift1: 124 - bound_exp - n_exp,
            shift2: 124 - 2 * bound_exp - n_exp,
            bound_exp,
        }
    }
    pub(super) fn bound(&self) -> f64 {
        2f64.powi(self.bound_exp)
    }
    #[inline]
    pub(super) fn q1(&self, v: f64) -> i128 {
        round_to_i128(v * pow2(self.shift1))
    }
    #[inline]
    pub(super) fn q2(&self, v: f64) -> i128 {
        round_to_i128(v * v * pow2(self.shift2))
    }
    pub(super) fn mean(&self, s1: i128, n: u64) -> f64 {
        s1 as f64 / 2f64.powi(self.shift1) / n as f64
    }
    pub(super) fn stderr(&self, s1: i128, s2: i128, n: u64) -> f64 {
        if n < 2 {
            return f64::NAN;
        }
        let nf = n as f64;
        let m = self.mean(s1, n);
        let m2 = s2 as f64 / 2f64.powi(self.shift2) / nf;
        let var = ((m2 - m * m) * nf / (nf - 1.0)).max(0.0);
        (var / nf).sqrt()
    }
}

/// `2^k` (the value `2f64.powi(k)` has), without a library call in the normal range.
#[inline]
pub(super) fn pow2(k: i32) -> f64 {
    if (-1022..=1023).contains(&k) {
        f64::from_bits(((k + 1023) as u64) << 52)
    } else {
        2f64.powi(k)
    }
}

/// `x.round() as i128` (round half away from zero, saturating, NaN to 0), with integer
/// operations instead of the `round` and `__fixdfti` library calls that dominated the per-site
/// quantisation of ensemble contributions.
#[inline]
pub(super) fn round_to_i128(x: f64) -> i128 {
    let bits = x.to_bits();
    let neg = bits >> 63 != 0;
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let sat = if neg { i128::MIN } else { i128::MAX };
    if exp == 0x7ff {
        return if x.is_nan() { 0 } else { sat };
    }
    if exp == 0 {
        return 0; // zero or subnormal: |x| < 0.5
    }
    let m = ((bits & ((1u64 << 52) - 1)) | (1u64 << 52)) as u128;
    let e = exp - 1075; // |x| = m · 2^e
    let mag = if e >= 0 {
        if e >= 75 {
            return sat; // |x| ≥ 2^127
        }
        m << e
    } else if e < -53 {
        0 // |x| < 0.5
    } else {
        let s = (-e) as u32;
        (m + (1u128 << (s - 1))) >> s
    };
    if neg {
        -(mag as i128)
    } else {
        mag as i128
    }
}

/// Products m_i m_j (i ≤ j) of a lobe's moments, in the order 00, 01, 02, 11, 12, 22.
pub(super) const PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// Fixed-point shifts for the lobe moments of point-load responses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MomentScales {
    /// Shifts of m0, m1, m2.
    pub m: [i32; 3],
    /// Shifts of the products in `PAIRS` order.
    pub mm: [i32; 6],
    /// Where the response is centred (the point load's x).
    pub centre: f64,
    /// One lobe (q-model) or two (vector rules).
    pub single: bool,
}

fn shift_for(bound: f64, samples: u64) -> i32 {
    let b = bound.max(f64::MIN_POSITIVE).log2().ceil() as i32;
    let n = ((samples + 1) as f64).log2().ceil() as i32;
    124 - b - n
}

impl MomentScales {
    pub(super) fn new(
        total: f64,
        xmax: f64,
        samples: u64,
        centre: f64,
        single: bool,
    ) -> MomentScales {
        let t = 64.0 * total.max(f64::MIN_POSITIVE);
        let x = xmax.max(1.0);
        let bound = |k: usize| t * x.powi(k as i32);
        let mut mm = [0; 6];
        for (j, (a, b)) in PAIRS.iter().enumerate() {
            mm[j] = shift_for(bound(*a) * bound(*b), samples);
        }
        MomentScales {
            m: [
                shift_for(bound(0), samples),
                shift_for(bound(1), samples),
                shift_for(bound(2), samples),
            ],
            mm,
            centre,
            single,
        }
    }
}

#[cfg(test)]
mod quantise_tests {
    use super::{pow2, round_to_i128};

    #[test]
    fn round_to_i128_is_round_then_cast() {
        let mut special = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            4503599627370495.5,
            4503599627370497.0,
            1e30,
            -1e30,
            1.7e38,
            -1.7e38,
            1e39,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        // a deterministic spread over magnitudes and signs
        let mut z = 0x1234_5678_9ABC_DEF0u64;
        for _ in 0..200_000 {
            z = crate::rng::splitmix64(&mut z.clone()) ^ z.rotate_left(17);
            let mant = f64::from_bits((z >> 12) | 0x3FF0_0000_0000_0000);
            let e = (z % 260) as i32 - 130;
            let x = mant * pow2(e) * if z & 1 == 0 { 1.0 } else { -1.0 };
            special.push(x);
            special.push(x.trunc() + 0.5);
        }
        for x in special {
            assert_eq!(round_to_i128(x), x.round() as i128, "{x:e}");
        }
    }

    #[test]
    fn pow2_is_powi() {
        for k in -1100..1100 {
            assert_eq!(pow2(k).to_bits(), 2f64.powi(k).to_bits(), "2^{k}");
        }
    }
}
