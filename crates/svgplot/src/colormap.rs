//! Colour maps of heat maps: the viridis and diverging anchor colours, the value scales
//! ([`ColorScale`]) and the mapping of values to colours and colour-bar ticks.

use crate::style::Rgb;
use crate::ticks::{fmt_sig, linear_ticks, log_ticks, Label, Tick};
use crate::validate::min_max;
use crate::PlotError;

/// Viridis, sampled at 11 equidistant points.
const VIRIDIS: [Rgb; 11] = [
    Rgb(0x44, 0x01, 0x54),
    Rgb(0x48, 0x24, 0x75),
    Rgb(0x41, 0x44, 0x87),
    Rgb(0x35, 0x5f, 0x8d),
    Rgb(0x2a, 0x78, 0x8e),
    Rgb(0x21, 0x91, 0x8c),
    Rgb(0x22, 0xa8, 0x84),
    Rgb(0x44, 0xbf, 0x70),
    Rgb(0x7a, 0xd1, 0x51),
    Rgb(0xbd, 0xdf, 0x26),
    Rgb(0xfd, 0xe7, 0x25),
];

/// Diverging blue–white–red map (ColorBrewer RdBu, reversed): negative
/// values blue, zero white, positive values red.
const DIVERGING: [Rgb; 11] = [
    Rgb(0x05, 0x30, 0x61),
    Rgb(0x21, 0x66, 0xac),
    Rgb(0x43, 0x93, 0xc3),
    Rgb(0x92, 0xc5, 0xde),
    Rgb(0xd1, 0xe5, 0xf0),
    Rgb(0xf7, 0xf7, 0xf7),
    Rgb(0xfd, 0xdb, 0xc7),
    Rgb(0xf4, 0xa5, 0x82),
    Rgb(0xd6, 0x60, 0x4d),
    Rgb(0xb2, 0x18, 0x2b),
    Rgb(0x67, 0x00, 0x1f),
];

/// The colour of an exact zero on a sequential map: white, outside the map, so "no force"
/// never reads as "the smallest force".
pub(crate) const ZERO_COLOR: Rgb = Rgb(0xff, 0xff, 0xff);

/// The colour of a non-zero value below a sequential logarithmic scale's floor: light grey,
/// outside the map, so "below the scale" reads neither as zero nor as the floor's colour.
pub(crate) const BELOW_COLOR: Rgb = Rgb(0xdd, 0xdd, 0xdd);

/// The colour at `t` (clamped to 0..=1; NaN counts as 0) of the piecewise-linear map through
/// `anchors`.
pub(crate) fn sample_map(anchors: &[Rgb], t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (anchors.len() - 1) as f64;
    let i = (s.floor() as usize).min(anchors.len() - 2);
    Rgb::lerp(anchors[i], anchors[i + 1], s - i as f64)
}

/// Colour mapping of a [`Heatmap`](crate::Heatmap).
///
/// Whenever the data contain negative values (tensile stress), a diverging
/// blue–white–red map symmetric about zero is used, so negative values stay
/// visible; otherwise a viridis-like sequential map, on which an exact zero is
/// painted white (outside the map: "nothing" never reads as "the least"). Negative
/// values within 1e-12 of the largest magnitude count as rounding noise (zero).
/// The colour bar states the scale's range and what it clips.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColorScale {
    /// Linear in the value. With negative values: symmetric about zero,
    /// limits ±max|v|.
    Linear,
    /// Logarithmic in the value, spanning `decades` decades below the
    /// largest magnitude (smaller non-zero magnitudes take the end colour, and
    /// the colour bar says so). With
    /// negative values: signed logarithm, `sign(v)·log10(|v|/floor)`, on the
    /// diverging map (white = |v| below the floor).
    Log {
        /// Number of decades shown (> 0).
        decades: f64,
    },
}

/// How values are brought to the 0..=1 position in the colour map.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Transform {
    Linear { lo: f64, hi: f64 },
    Log { lo: f64, hi: f64 },
    SymLog { floor: f64, max: f64 },
}

/// The colour mapping of one heat map: value transform and colour map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ColorMapping {
    /// Value to map position.
    transform: Transform,
    /// Blue–white–red map (negative values present) instead of viridis.
    pub(crate) diverging: bool,
}

impl ColorMapping {
    /// The mapping of `values` (already downsampled) for `scale` and an optional fixed
    /// linear `range`.
    pub(crate) fn build(
        scale: ColorScale,
        range: Option<(f64, f64)>,
        values: &[f64],
    ) -> Result<Self, PlotError> {
        let (vmin, vmax) = min_max(values);
        let maxabs = vmin.abs().max(vmax.abs());
        // Negative values within rounding (1e-12 of the largest magnitude) of zero are noise,
        // not tensile stress: they do not switch to the diverging map.
        let tensile = vmin < -1e-12 * maxabs;
        match scale {
            ColorScale::Linear => {
                let (mut lo, mut hi) = match range {
                    Some((a, b)) => {
                        if !(a.is_finite() && b.is_finite() && a < b) {
                            return Err(PlotError::InvalidParameter(format!(
                                "value range ({a}, {b}) must be finite with min < max"
                            )));
                        }
                        (a, b)
                    }
                    None => (if tensile { vmin } else { vmin.max(0.0) }, vmax),
                };
                if lo < 0.0 {
                    let m = lo.abs().max(hi.abs());
                    return Ok(ColorMapping {
                        transform: Transform::Linear { lo: -m, hi: m },
                        diverging: true,
                    });
                }
                if hi - lo <= 1e-12 * hi.abs() {
                    let d = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
                    lo = (lo - d).max(0.0);
                    hi += d;
                }
                Ok(ColorMapping {
                    transform: Transform::Linear { lo, hi },
                    diverging: false,
                })
            }
            ColorScale::Log { decades } => {
                if !(decades.is_finite() && decades > 0.0) {
                    return Err(PlotError::InvalidParameter(format!(
                        "log colour scale needs decades > 0, got {decades}"
                    )));
                }
                if maxabs == 0.0 {
                    return Ok(ColorMapping {
                        transform: Transform::Log { lo: 0.1, hi: 1.0 },
                        diverging: false,
                    });
                }
                // The floor is the scale's: a value just above the smallest one keeps a colour
                // of the map (it is not pushed to the end colour by the data's own minimum).
                let mut floor = maxabs * 10f64.powf(-decades);
                if floor >= maxabs {
                    floor = maxabs / 10.0;
                }
                if tensile {
                    Ok(ColorMapping {
                        transform: Transform::SymLog { floor, max: maxabs },
                        diverging: true,
                    })
                } else {
                    Ok(ColorMapping {
                        transform: Transform::Log {
                            lo: floor,
                            hi: maxabs,
                        },
                        diverging: false,
                    })
                }
            }
        }
    }

    /// Position in the colour map, 0..=1.
    pub(crate) fn t(&self, v: f64) -> f64 {
        let t = match self.transform {
            Transform::Linear { lo, hi } => (v - lo) / (hi - lo),
            Transform::Log { lo, hi } => {
                if v <= lo {
                    0.0
                } else {
                    (v / lo).log10() / (hi / lo).log10()
                }
            }
            Transform::SymLog { floor, max } => {
                let d = (max / floor).log10();
                let u = if v.abs() <= floor {
                    0.0
                } else {
                    v.signum() * ((v.abs() / floor).log10() / d).min(1.0)
                };
                (u + 1.0) / 2.0
            }
        };
        t.clamp(0.0, 1.0)
    }

    /// The colour of a value painted outside the map: on a sequential map an exact zero
    /// ([`ZERO_COLOR`]) and, on a logarithmic one, a magnitude below the floor
    /// ([`BELOW_COLOR`]).
    pub(crate) fn special(&self, v: f64) -> Option<Rgb> {
        if self.diverging {
            return None;
        }
        if v == 0.0 {
            return Some(ZERO_COLOR);
        }
        match self.transform {
            Transform::Log { lo, .. } if v.abs() < lo => Some(BELOW_COLOR),
            _ => None,
        }
    }

    /// The floor of a sequential logarithmic scale (below it: [`BELOW_COLOR`]).
    pub(crate) fn below(&self) -> Option<f64> {
        match self.transform {
            Transform::Log { lo, .. } if !self.diverging => Some(lo),
            _ => None,
        }
    }

    /// The scale's lower and upper ends, in value units.
    pub(crate) fn range(&self) -> (f64, f64) {
        match self.transform {
            Transform::Linear { lo, hi } | Transform::Log { lo, hi } => (lo, hi),
            Transform::SymLog { floor, max } => (floor, max),
        }
    }

    /// What the colour bar says about its scale: kind, range and what is clipped, e.g.
    /// `"log scale 0.000551 to 0.551; white: 0"`.
    pub(crate) fn describe(&self) -> String {
        let (lo, hi) = self.range();
        match self.transform {
            Transform::Linear { .. } if self.diverging => {
                format!("linear, {} to {}; white: 0", fmt_sig(lo), fmt_sig(hi))
            }
            Transform::Linear { .. } => {
                format!(
                    "linear {} to {}; white: exactly 0",
                    fmt_sig(lo),
                    fmt_sig(hi)
                )
            }
            Transform::Log { .. } => format!(
                "log {} to {}; grey: below {}; white: 0",
                fmt_sig(lo),
                fmt_sig(hi),
                fmt_sig(lo)
            ),
            Transform::SymLog { .. } => format!(
                "signed log, |v| {} to {}; white: |v| < {}",
                fmt_sig(lo),
                fmt_sig(hi),
                fmt_sig(lo)
            ),
        }
    }

    /// The colour map's anchor colours.
    pub(crate) fn anchors(&self) -> &'static [Rgb] {
        if self.diverging {
            &DIVERGING
        } else {
            &VIRIDIS
        }
    }

    /// Ticks of the colour bar, in value units.
    pub(crate) fn ticks(&self) -> Vec<Tick> {
        match self.transform {
            Transform::Linear { lo, hi } => linear_ticks(lo, hi, 6),
            Transform::Log { lo, hi } => log_ticks(lo, hi),
            Transform::SymLog { floor, max } => {
                let kmin = (floor.log10() - 1e-9).ceil() as i32;
                let kmax = (max.log10() + 1e-9).floor() as i32;
                let count = (kmax - kmin + 1).max(0) as usize;
                let stride = count.div_ceil(4).max(1) as i32;
                let mut ticks = vec![Tick {
                    value: 0.0,
                    label: Some(Label::Plain("0".into())),
                }];
                let mut k = kmax;
                while k >= kmin {
                    let v = 10f64.powi(k);
                    ticks.push(Tick {
                        value: v,
                        label: Some(Label::Plain(fmt_sig(v))),
                    });
                    ticks.push(Tick {
                        value: -v,
                        label: Some(Label::Plain(fmt_sig(-v))),
                    });
                    k -= stride;
                }
                ticks
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_map_hits_anchors_and_clamps() {
        assert_eq!(sample_map(&VIRIDIS, 0.0), VIRIDIS[0]);
        assert_eq!(sample_map(&VIRIDIS, 0.5), VIRIDIS[5]);
        assert_eq!(sample_map(&VIRIDIS, 1.0), VIRIDIS[10]);
        assert_eq!(sample_map(&VIRIDIS, -3.0), VIRIDIS[0]);
        assert_eq!(sample_map(&VIRIDIS, f64::NAN), VIRIDIS[0]);
        assert_eq!(sample_map(&DIVERGING, 0.5), Rgb(0xf7, 0xf7, 0xf7));
    }

    #[test]
    fn mappings_choose_the_map_by_sign() {
        let m = ColorMapping::build(ColorScale::Linear, None, &[0.0, 1.0, 4.0]).unwrap();
        assert!(!m.diverging);
        assert_eq!(
            (m.t(0.0), m.t(2.0), m.t(4.0), m.t(9.0)),
            (0.0, 0.5, 1.0, 1.0)
        );
        // Rounding noise below zero does not switch to the diverging map.
        let m = ColorMapping::build(ColorScale::Linear, None, &[-1e-15, 1.0]).unwrap();
        assert!(!m.diverging);
        let m = ColorMapping::build(ColorScale::Linear, None, &[-1.0, 3.0]).unwrap();
        assert!(m.diverging);
        assert_eq!(m.transform, Transform::Linear { lo: -3.0, hi: 3.0 });
        assert_eq!(m.t(0.0), 0.5);
        assert!(ColorMapping::build(ColorScale::Linear, Some((1.0, 1.0)), &[1.0]).is_err());
        let log = ColorScale::Log { decades: 2.0 };
        let m = ColorMapping::build(log, None, &[1e-5, 1.0, 100.0]).unwrap();
        let Transform::Log { lo, hi } = m.transform else {
            panic!("log transform expected, got {:?}", m.transform);
        };
        assert!((lo - 1.0).abs() < 1e-12 && hi == 100.0);
        assert_eq!(m.t(1e-3), 0.0);
        assert!((m.t(10.0) - 0.5).abs() < 1e-12);
    }

    /// An exact zero on a sequential map is painted outside the map (white); the data's
    /// smallest non-zero value keeps a colour of the map above its end (the asymmetric rule's
    /// weak ray, 0.2515 beside 0.55, was painted like the background before).
    #[test]
    fn zero_is_not_the_smallest_value() {
        let log = ColorScale::Log { decades: 3.0 };
        let m = ColorMapping::build(log, None, &[0.0, 0.2515, 0.551]).unwrap();
        assert_eq!(m.special(0.0), Some(ZERO_COLOR));
        assert_eq!(m.special(0.2515), None);
        assert!(m.t(0.2515) > 0.8, "{}", m.t(0.2515));
        assert_ne!(sample_map(m.anchors(), m.t(0.2515)), ZERO_COLOR);
        assert!(!VIRIDIS.contains(&ZERO_COLOR));
        let (lo, hi) = m.range();
        assert!((lo / 0.551e-3 - 1.0).abs() < 1e-12 && hi == 0.551);
        assert!(m.describe().contains("white: 0"), "{}", m.describe());
        // below the floor: grey, neither zero's white nor the floor's colour
        assert_eq!(m.special(1e-5), Some(BELOW_COLOR));
        assert_eq!(m.special(lo), None);
        assert!(!VIRIDIS.contains(&BELOW_COLOR) && BELOW_COLOR != ZERO_COLOR);
        let lin = ColorMapping::build(ColorScale::Linear, None, &[0.0, 0.2, 0.43]).unwrap();
        assert_eq!(lin.special(0.0), Some(ZERO_COLOR));
        assert!(lin.t(0.2) > 0.4);
        // On the diverging map zero is the white midpoint itself.
        let div = ColorMapping::build(ColorScale::Linear, None, &[-1.0, 0.0, 1.0]).unwrap();
        assert_eq!(div.special(0.0), None);
    }

    #[test]
    fn signed_log_ticks_are_symmetric_about_zero() {
        let scale = ColorScale::Log { decades: 3.0 };
        let m = ColorMapping::build(scale, None, &[-10.0, 1000.0]).unwrap();
        assert!(m.diverging);
        let labels: Vec<String> = m
            .ticks()
            .iter()
            .filter_map(|t| t.label.as_ref().map(Label::text))
            .collect();
        // the floor is the scale's (3 decades below 1000), not the data's smallest value
        assert_eq!(
            labels,
            ["0", "1000", "-1000", "100", "-100", "10", "-10", "1", "-1"]
        );
        assert!(m.describe().starts_with("signed log"));
        assert_eq!(m.t(0.0), 0.5);
        assert_eq!((m.t(1000.0), m.t(-1000.0)), (1.0, 0.0));
    }
}
