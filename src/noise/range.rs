//! The valid range of a rule parameter ([`ValidRange`]: an interval, each end open or closed)
//! and the neighbouring floats of a value (`next_up`, `next_down`) that close an open end.

use std::fmt;

/// The interval of admissible values of a rule parameter, each end open or
/// closed: θ ∈ (0°, 90°) is [`ValidRange::open(0.0, 90.0)`](ValidRange::open),
/// k ∈ (0, 1] is [`ValidRange::left_open(0.0, 1.0)`](ValidRange::left_open),
/// α ≥ 0 is [`ValidRange::at_least(0.0)`](ValidRange::at_least), q ∈ \[0, 1\]
/// is [`ValidRange::closed(0.0, 1.0)`](ValidRange::closed).
///
/// An infinite end is always open. The constructors panic if `lo < hi` fails
/// (ranges are constants of the code, so that is a programming error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidRange {
    lo: f64,
    hi: f64,
    lo_open: bool,
    hi_open: bool,
}

impl ValidRange {
    /// The range from `lo` to `hi` with the given openness of each end.
    ///
    /// # Panics
    /// If `lo < hi` does not hold (including NaN ends).
    pub const fn new(lo: f64, hi: f64, lo_open: bool, hi_open: bool) -> Self {
        assert!(lo < hi, "ValidRange needs lo < hi");
        ValidRange {
            lo,
            hi,
            lo_open: lo_open || lo == f64::NEG_INFINITY,
            hi_open: hi_open || hi == f64::INFINITY,
        }
    }
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, false, false)
    }
    /// `(lo, hi)`.
    pub const fn open(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, true, true)
    }
    /// `(lo, hi]`.
    pub const fn left_open(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, true, false)
    }
    /// `[lo, hi)`.
    pub const fn right_open(lo: f64, hi: f64) -> Self {
        Self::new(lo, hi, false, true)
    }
    /// `[lo, +∞)`.
    pub const fn at_least(lo: f64) -> Self {
        Self::new(lo, f64::INFINITY, false, true)
    }
    /// `(lo, +∞)`.
    pub const fn greater_than(lo: f64) -> Self {
        Self::new(lo, f64::INFINITY, true, true)
    }
    /// The whole real line `(−∞, +∞)`.
    pub const REAL: ValidRange = ValidRange::new(f64::NEG_INFINITY, f64::INFINITY, true, true);

    /// Lower end.
    pub fn lo(&self) -> f64 {
        self.lo
    }
    /// Upper end.
    pub fn hi(&self) -> f64 {
        self.hi
    }
    /// Whether the lower end is excluded.
    pub fn lo_open(&self) -> bool {
        self.lo_open
    }
    /// Whether the upper end is excluded.
    pub fn hi_open(&self) -> bool {
        self.hi_open
    }
    /// Whether `x` is an admissible value (NaN never is).
    pub fn contains(&self, x: f64) -> bool {
        let above = if self.lo_open {
            x > self.lo
        } else {
            x >= self.lo
        };
        let below = if self.hi_open {
            x < self.hi
        } else {
            x <= self.hi
        };
        above && below
    }
    /// Whether a law whose support is the closed interval `[a, b]` (a ≤ b) is
    /// admissible: `[a, b]` lies in the closure of the range, and if `a < b` it
    /// may touch an open end (a probability-zero event the sampler redraws); a
    /// point support must be a valid value itself.
    pub(super) fn admits_support(&self, a: f64, b: f64) -> bool {
        if a == b {
            return self.contains(a);
        }
        a >= self.lo && b <= self.hi && a.is_finite() && b.is_finite()
    }
    /// Closed floating-point bounds equivalent to the range: `x` is admissible
    /// iff `lo_c <= x <= hi_c`.
    pub(super) fn closed_bounds(&self) -> (f64, f64) {
        let lo = if self.lo_open {
            next_up(self.lo)
        } else {
            self.lo
        };
        let hi = if self.hi_open {
            next_down(self.hi)
        } else {
            self.hi
        };
        (lo, hi)
    }
}

impl fmt::Display for ValidRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let end = |x: f64| {
            if x == f64::INFINITY {
                "+inf".to_string()
            } else if x == f64::NEG_INFINITY {
                "-inf".to_string()
            } else {
                format!("{x}")
            }
        };
        write!(
            f,
            "{}{}, {}{}",
            if self.lo_open { '(' } else { '[' },
            end(self.lo),
            end(self.hi),
            if self.hi_open { ')' } else { ']' }
        )
    }
}

/// The next representable f64 above `x` (for finite or −∞ `x`).
pub(super) fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let bits = x.to_bits();
    f64::from_bits(if x > 0.0 { bits + 1 } else { bits - 1 })
}

/// The next representable f64 below `x`.
pub(super) fn next_down(x: f64) -> f64 {
    -next_up(-x)
}
