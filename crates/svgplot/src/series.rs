//! Data series ([`Series`]: lines, points, shaded bands): their validation against the axes
//! and their drawing into a chart, lines clipped to the plotting area.

use crate::chart::Chart;
use crate::clip::clip_polyline;
use crate::legend::Sample;
use crate::style::{color, render_err, Rgb, SERIES_DASH};
use crate::validate::{check_finite, check_positive, Extent};
use crate::PlotError;
use plotters::element::{Circle, DashedPathElement, PathElement, Polygon};
use plotters::style::{Color, ShapeStyle};

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeriesKind<'a> {
    /// A polyline through the points.
    Line,
    /// A marker at each point.
    Points,
    /// A shaded band between `lo` and `hi` (same length as `x`) plus a line
    /// through `y`, e.g. mean ± standard error. On a logarithmic y axis,
    /// non-positive `lo` values are clamped to the bottom of the axis.
    Band {
        /// Lower edge of the band.
        lo: &'a [f64],
        /// Upper edge of the band.
        hi: &'a [f64],
    },
}

/// A named data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series<'a> {
    /// Name shown in the legend and in the SVG tag.
    pub name: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates (same length as `x`).
    pub y: &'a [f64],
    /// Drawing style.
    pub kind: SeriesKind<'a>,
    /// Colour; `None` takes the next palette colour.
    pub color: Option<Rgb>,
    /// Dashed line (for `Line` and the centre line of `Band`).
    pub dashed: bool,
    /// Line width in pixels (2 unless set); a point series' marker radius is this plus 1.
    pub width: u32,
    /// A text beside each point (same length as `x`), e.g. the parameter of a run.
    pub labels: Option<&'a [String]>,
    /// A line drawn with a marker at each point too (one legend entry).
    pub markers: bool,
}

impl<'a> Series<'a> {
    /// A line series.
    pub fn line(name: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            name: name.into(),
            x,
            y,
            kind: SeriesKind::Line,
            color: None,
            dashed: false,
            width: 2,
            labels: None,
            markers: false,
        }
    }

    /// A point (marker) series.
    pub fn points(name: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            kind: SeriesKind::Points,
            ..Series::line(name, x, y)
        }
    }

    /// A band `lo..hi` around the centre line `y`.
    pub fn band(
        name: impl Into<String>,
        x: &'a [f64],
        y: &'a [f64],
        lo: &'a [f64],
        hi: &'a [f64],
    ) -> Self {
        Series {
            kind: SeriesKind::Band { lo, hi },
            ..Series::line(name, x, y)
        }
    }

    /// Sets the colour.
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// Draws the line dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// Sets the line width (pixels, at least 1; a point series' marker radius is this + 1).
    pub fn with_width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }

    /// Writes `labels[i]` beside point `i` (above and right of it, in the series colour).
    pub fn with_labels(mut self, labels: &'a [String]) -> Self {
        self.labels = Some(labels);
        self
    }

    /// Draws a marker at each point of a line too.
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }
}

/// Validates a series against the axes; returns the (x, y) data extents,
/// counting only values drawable on the axes.
pub(crate) fn validate_series(
    s: &Series<'_>,
    log_x: bool,
    log_y: bool,
) -> Result<Extent, PlotError> {
    let name = &s.name;
    if s.x.is_empty() {
        return Err(PlotError::EmptySeries { name: name.clone() });
    }
    let n = s.x.len();
    let len_check = |what: &'static str, got: usize| {
        if got == n {
            Ok(())
        } else {
            Err(PlotError::LengthMismatch {
                name: name.clone(),
                what,
                expected: n,
                got,
            })
        }
    };
    len_check("y", s.y.len())?;
    if let Some(l) = s.labels {
        len_check("labels", l.len())?;
    }
    check_finite(&format!("series `{name}` x"), s.x)?;
    check_finite(&format!("series `{name}` y"), s.y)?;
    if log_x {
        check_positive(&format!("series `{name}` x"), s.x)?;
    }
    if log_y {
        check_positive(&format!("series `{name}` y"), s.y)?;
    }
    let mut ext = Extent::new();
    ext.add_x(s.x);
    ext.add_y(s.y);
    if let SeriesKind::Band { lo, hi } = s.kind {
        len_check("lo", lo.len())?;
        len_check("hi", hi.len())?;
        check_finite(&format!("series `{name}` lo"), lo)?;
        check_finite(&format!("series `{name}` hi"), hi)?;
        if log_y {
            check_positive(&format!("series `{name}` hi"), hi)?;
            ext.add_y_positive(lo);
        } else {
            ext.add_y(lo);
        }
        ext.add_y(hi);
    }
    Ok(ext)
}

/// A data-space polyline (already transformed), clipped to the chart.
fn chart_polyline(
    chart: &Chart<'_, '_>,
    pts: &[(f64, f64)],
    style: ShapeStyle,
    dash: Option<(u32, u32)>,
) -> Result<(), PlotError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let area = chart.plotting_area();
    for run in clip_polyline(pts, (xr.start, xr.end, yr.start, yr.end)) {
        match dash {
            Some((d, g)) => area.draw(&DashedPathElement::new(run, d as i32, g as i32, style)),
            None => area.draw(&PathElement::new(run, style)),
        }
        .map_err(render_err)?;
    }
    Ok(())
}

/// Draws one series (without its group tags) in transformed coordinates.
pub(crate) fn draw_series_body(
    chart: &Chart<'_, '_>,
    s: &Series<'_>,
    c: Rgb,
    tx: &dyn Fn(f64) -> f64,
    ty: &dyn Fn(f64) -> f64,
    log_y: bool,
) -> Result<(), PlotError> {
    let dash = s.dashed.then_some(SERIES_DASH);
    let pts: Vec<(f64, f64)> = s.x.iter().zip(s.y).map(|(&a, &b)| (tx(a), ty(b))).collect();
    let style = color(c).stroke_width(s.width.max(1));
    match s.kind {
        SeriesKind::Line => chart_polyline(chart, &pts, style, dash),
        SeriesKind::Points => {
            let (xr, yr) = (chart.x_range(), chart.y_range());
            let inside = |p: &&(f64, f64)| {
                p.0 >= xr.start && p.0 <= xr.end && p.1 >= yr.start && p.1 <= yr.end
            };
            let area = chart.plotting_area();
            for &p in pts.iter().filter(inside) {
                area.draw(&Circle::new(p, s.width.max(1) + 1, color(c).filled()))
                    .map_err(render_err)?;
            }
            Ok(())
        }
        SeriesKind::Band { lo, hi } => {
            // Non-positive lower edges sit on the bottom of a log axis.
            let bottom = chart.y_range().start;
            let mut poly: Vec<(f64, f64)> =
                s.x.iter().zip(hi).map(|(&a, &b)| (tx(a), ty(b))).collect();
            poly.extend(
                s.x.iter()
                    .zip(lo)
                    .rev()
                    .map(|(&a, &b)| (tx(a), if log_y && b <= 0.0 { bottom } else { ty(b) })),
            );
            chart
                .plotting_area()
                .draw(&Polygon::new(poly, color(c).mix(0.25).filled()))
                .map_err(render_err)?;
            chart_polyline(chart, &pts, style, dash)
        }
    }
}

/// The legend sample of a series drawn in `color`.
pub(crate) fn series_sample(s: &Series<'_>, color: Rgb) -> Sample {
    match s.kind {
        SeriesKind::Line => Sample::Line {
            color,
            dashed: s.dashed,
        },
        SeriesKind::Points => Sample::Points { color },
        SeriesKind::Band { .. } => Sample::Band {
            color,
            dashed: s.dashed,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::style::PALETTE;

    #[test]
    fn validation_reports_extents_and_bad_bands() {
        let x = [1.0, 2.0, 3.0];
        let y = [2.0, 1.0, 5.0];
        let lo = [0.0, 0.5, 4.0];
        let hi = [3.0, 1.5, 6.0];
        let band = Series::band("b", &x, &y, &lo, &hi);
        let e = validate_series(&band, false, false).unwrap();
        assert_eq!((e.x, e.y), ((1.0, 3.0), (0.0, 6.0)));
        // On a logarithmic axis a non-positive lower edge stays out of the extent.
        assert_eq!(validate_series(&band, false, true).unwrap().y, (0.5, 6.0));
        let short = [1.0];
        assert!(matches!(
            validate_series(&Series::band("b", &x, &y, &short, &hi), false, false),
            Err(PlotError::LengthMismatch { what: "lo", .. })
        ));
        let negative = [1.0, -1.0, 2.0];
        assert!(matches!(
            validate_series(&Series::line("l", &x, &negative), false, true),
            Err(PlotError::NonPositiveOnLogAxis { value, .. }) if value == -1.0
        ));
        let s = Series::points("p", &x, &y).with_color(PALETTE[3]).dashed();
        assert!(matches!(
            series_sample(&s, PALETTE[3]),
            Sample::Points { .. }
        ));
        assert!(matches!(
            series_sample(&Series::line("l", &x, &y).dashed(), PALETTE[0]),
            Sample::Line { dashed: true, .. }
        ));
    }
}
