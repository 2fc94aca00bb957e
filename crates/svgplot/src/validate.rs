//! Checks of input data (finite, positive, increasing, figure size) and data extents.

use crate::PlotError;

/// `what` must hold finite values only.
pub(crate) fn check_finite(what: &str, v: &[f64]) -> Result<(), PlotError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PlotError::NonFinite { what: what.into() })
    }
}

/// `what` must be positive (drawn on a logarithmic axis).
pub(crate) fn check_positive(what: &str, v: &[f64]) -> Result<(), PlotError> {
    match v.iter().find(|&&x| x <= 0.0) {
        Some(&value) => Err(PlotError::NonPositiveOnLogAxis {
            what: what.into(),
            value,
        }),
        None => Ok(()),
    }
}

/// `what` must be strictly increasing.
pub(crate) fn check_increasing(what: &str, v: &[f64]) -> Result<(), PlotError> {
    if v.windows(2).all(|w| w[0] < w[1]) {
        Ok(())
    } else {
        Err(PlotError::NotIncreasing { what: what.into() })
    }
}

/// The figure must be between 200×150 and 20000×20000 pixels.
pub(crate) fn check_size(width: u32, height: u32) -> Result<(), PlotError> {
    if width < 200 || height < 150 || width > 20_000 || height > 20_000 {
        return Err(PlotError::InvalidParameter(format!(
            "figure size {width}x{height} must be within 200x150 .. 20000x20000"
        )));
    }
    Ok(())
}

/// `(min, max)` of `v`; `(+inf, -inf)` when empty.
pub(crate) fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// The `(min, max)` of the data on each axis; empty is `(+inf, -inf)`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Extent {
    /// Horizontal extent.
    pub(crate) x: (f64, f64),
    /// Vertical extent.
    pub(crate) y: (f64, f64),
}

impl Extent {
    /// Nothing yet.
    pub(crate) fn new() -> Self {
        Extent {
            x: (f64::INFINITY, f64::NEG_INFINITY),
            y: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Widens the horizontal extent to `v`.
    pub(crate) fn add_x(&mut self, v: &[f64]) {
        let (a, b) = min_max(v);
        self.x = (self.x.0.min(a), self.x.1.max(b));
    }

    /// Widens the vertical extent to `v`.
    pub(crate) fn add_y(&mut self, v: &[f64]) {
        let (a, b) = min_max(v);
        self.y = (self.y.0.min(a), self.y.1.max(b));
    }

    /// Widens the vertical extent to the positive values of `v` (for a logarithmic axis).
    pub(crate) fn add_y_positive(&mut self, v: &[f64]) {
        for &x in v.iter().filter(|&&x| x > 0.0) {
            self.y = (self.y.0.min(x), self.y.1.max(x));
        }
    }

    /// Widens to cover `o` as well.
    pub(crate) fn merge(&mut self, o: Extent) {
        self.x = (self.x.0.min(o.x.0), self.x.1.max(o.x.1));
        self.y = (self.y.0.min(o.y.0), self.y.1.max(o.y.1));
    }
}
