//! The custom plotters coordinate of every axis ([`TickAxis`]): linear over already
//! transformed values, with the ticks and labels of `ticks.rs` instead of plotters' own.

use crate::style::px;
use crate::ticks::Tick;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};

/// A plotters coordinate: linear over already transformed values (log10 for
/// a logarithmic axis), with explicit ticks and labels.
#[derive(Debug, Clone)]
pub(crate) struct TickAxis {
    lo: f64,
    hi: f64,
    /// Maps `lo` to the far end (depth increasing downwards).
    reversed: bool,
    /// Labelled ticks: position, label.
    major: Vec<(f64, String)>,
    /// Unlabelled ticks (light grid lines).
    minor: Vec<f64>,
}

impl TickAxis {
    /// The axis over `lo..hi` (transformed values) with the `ticks` (data values, brought
    /// to the axis by `t`) that fall inside it.
    pub(crate) fn new(
        lo: f64,
        hi: f64,
        ticks: &[Tick],
        t: impl Fn(f64) -> f64,
        reversed: bool,
    ) -> Self {
        let eps = 1e-9 * (hi - lo).abs();
        let inside = |v: f64| v >= lo - eps && v <= hi + eps;
        let mut major = Vec::new();
        let mut minor = Vec::new();
        for tk in ticks {
            let v = t(tk.value);
            if !inside(v) {
                continue;
            }
            match &tk.label {
                Some(l) => major.push((v, l.text())),
                None => minor.push(v),
            }
        }
        TickAxis {
            lo,
            hi,
            reversed,
            major,
            minor,
        }
    }
}

impl Ranged for TickAxis {
    type ValueType = f64;
    type FormatOption = NoDefaultFormatting;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let mut f = (v - self.lo) / (self.hi - self.lo);
        if self.reversed {
            f = 1.0 - f;
        }
        let p = limit.0 as f64 + f * (limit.1 - limit.0) as f64;
        if p.is_nan() {
            limit.0
        } else {
            px(p)
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.iter().map(|m| m.0).collect()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for TickAxis {
    fn format_ext(&self, v: &f64) -> String {
        self.major
            .iter()
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|m| m.1.clone())
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ticks::{linear_ticks, log_ticks, Label};
    use plotters::coord::ranged1d::{BoldPoints, LightPoints};

    #[test]
    fn maps_linearly_and_reversed() {
        let ticks = linear_ticks(0.0, 10.0, 5);
        let a = TickAxis::new(0.0, 10.0, &ticks, |v| v, false);
        assert_eq!(a.map(&0.0, (100, 200)), 100);
        assert_eq!(a.map(&10.0, (100, 200)), 200);
        assert_eq!(a.map(&2.5, (100, 200)), 125);
        assert_eq!(a.map(&f64::NAN, (100, 200)), 100);
        let r = TickAxis::new(0.0, 10.0, &ticks, |v| v, true);
        assert_eq!(r.map(&0.0, (100, 200)), 200);
        assert_eq!(r.map(&10.0, (100, 200)), 100);
        assert_eq!(r.range(), 0.0..10.0);
    }

    #[test]
    fn key_points_are_the_given_ticks_inside_the_range() {
        let tick = |value: f64, label: Option<&str>| Tick {
            value,
            label: label.map(|l| Label::Plain(l.into())),
        };
        let ticks = [
            tick(-1.0, Some("-1")),
            tick(0.0, Some("0")),
            tick(0.5, None),
            tick(1.0, Some("1")),
            tick(2.0, Some("2")),
        ];
        let a = TickAxis::new(0.0, 1.0, &ticks, |v| v, false);
        assert_eq!(a.key_points(BoldPoints(100)), [0.0, 1.0]);
        assert_eq!(a.key_points(LightPoints::new(10, 100)), [0.5]);
        assert_eq!(a.format_ext(&0.9), "1");
        // A logarithmic axis: ticks in data units, the axis in log10 units.
        let a = TickAxis::new(0.0, 2.0, &log_ticks(1.0, 100.0), f64::log10, false);
        assert_eq!(a.key_points(BoldPoints(10)), [0.0, 1.0, 2.0]);
        assert_eq!(a.format_ext(&1.0), "10¹");
        assert_eq!(a.key_points(LightPoints::new(3, 100)).len(), 16);
    }
}
