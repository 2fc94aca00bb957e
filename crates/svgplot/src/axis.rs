//! Plot axes: [`Axis`] (label, unit, linear or logarithmic, fixed or fitted range) and the
//! final range of an axis from its data.

use crate::PlotError;

/// One plot axis: label, unit, scale and optional fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Quantity name, e.g. `"x"` or `"σzz"`.
    pub label: String,
    /// Unit, printed as `label [unit]` when present.
    pub unit: Option<String>,
    /// Logarithmic scale (all plotted values must then be positive).
    pub log: bool,
    /// Fixed `(min, max)`; `None` fits the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with automatic range and no unit.
    pub fn new(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            unit: None,
            log: false,
            range: None,
        }
    }

    /// Sets the unit.
    pub fn with_unit(mut self, unit: impl Into<String>) -> Self {
        self.unit = Some(unit.into());
        self
    }

    /// Makes the axis logarithmic.
    pub fn logarithmic(mut self) -> Self {
        self.log = true;
        self
    }

    /// Fixes the axis range.
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }

    /// `label [unit]`, or the bare label without a unit.
    pub(crate) fn title(&self) -> String {
        match &self.unit {
            Some(u) if !u.is_empty() => format!("{} [{}]", self.label, u),
            _ => self.label.clone(),
        }
    }
}

/// Final axis range: the fixed range if given, else the data range,
/// widened when degenerate and padded by 5 % when `pad`.
pub(crate) fn axis_range(
    axis: &Axis,
    data: (f64, f64),
    pad: bool,
) -> Result<(f64, f64), PlotError> {
    if let Some((a, b)) = axis.range {
        if !(a.is_finite() && b.is_finite() && a < b) || (axis.log && a <= 0.0) {
            return Err(PlotError::InvalidParameter(format!(
                "range ({a}, {b}) of axis `{}` must be finite, increasing{}",
                axis.label,
                if axis.log { " and positive" } else { "" }
            )));
        }
        return Ok((a, b));
    }
    let (mut lo, mut hi) = data;
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(PlotError::InvalidParameter(format!(
            "axis `{}` has no drawable data",
            axis.label
        )));
    }
    if axis.log {
        let (mut a, mut b) = (lo.log10(), hi.log10());
        if b - a < 1e-12 {
            a -= 0.5;
            b += 0.5;
        } else if pad {
            let p = 0.05 * (b - a);
            a -= p;
            b += p;
        }
        Ok((10f64.powf(a), 10f64.powf(b)))
    } else {
        if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
            let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            lo -= d;
            hi += d;
        } else if pad {
            let p = 0.05 * (hi - lo);
            lo -= p;
            hi += p;
        }
        Ok((lo, hi))
    }
}

/// Data to drawing coordinates of an axis: log10 on a logarithmic axis, identity otherwise.
pub(crate) fn transform(log: bool) -> impl Fn(f64) -> f64 {
    move |v: f64| if log { v.log10() } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_pad_widen_and_reject() {
        let a = Axis::new("x");
        assert_eq!(axis_range(&a, (0.0, 10.0), false).unwrap(), (0.0, 10.0));
        assert_eq!(axis_range(&a, (0.0, 10.0), true).unwrap(), (-0.5, 10.5));
        assert_eq!(axis_range(&a, (0.0, 0.0), true).unwrap(), (-1.0, 1.0));
        let (lo, hi) = axis_range(&a, (2.0, 2.0), true).unwrap();
        assert!((lo - 1.8).abs() < 1e-12 && (hi - 2.2).abs() < 1e-12);
        let l = Axis::new("t").logarithmic();
        let (lo, hi) = axis_range(&l, (10.0, 10.0), true).unwrap();
        assert!((lo - 10f64.sqrt()).abs() < 1e-12 && (hi - 1000f64.sqrt()).abs() < 1e-9);
        assert_eq!(
            axis_range(&a.clone().with_range(-1.0, 1.0), (0.0, 5.0), true).unwrap(),
            (-1.0, 1.0)
        );
        assert!(axis_range(&a.clone().with_range(1.0, 0.0), (0.0, 1.0), true).is_err());
        assert!(axis_range(&l.clone().with_range(0.0, 1.0), (0.1, 1.0), true).is_err());
        assert!(axis_range(&a, (f64::INFINITY, f64::NEG_INFINITY), true).is_err());
        assert_eq!(transform(true)(100.0), 2.0);
        assert_eq!(transform(false)(100.0), 100.0);
    }

    #[test]
    fn titles_carry_the_unit() {
        assert_eq!(Axis::new("σzz").with_unit("mg").title(), "σzz [mg]");
        assert_eq!(Axis::new("σzz").with_unit("").title(), "σzz");
        assert_eq!(Axis::new("n").title(), "n");
    }
}
