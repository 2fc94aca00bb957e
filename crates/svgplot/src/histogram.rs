//! Histograms ([`Histogram`]): a normalised distribution drawn as bars, with optional theory
//! curves, and [`density_histogram`] to bin samples into one.

use crate::axis::{axis_range, transform, Axis};
use crate::chart::{draw_frame, Chart};
use crate::figure::{draw_figure, layout, series_colors, series_legend, xy_chart};
use crate::legend::{draw_legend, Sample};
use crate::series::{draw_series_body, validate_series, Series};
use crate::style::{color, render_err, Rgb, PALETTE};
use crate::ticks::axis_ticks;
use crate::validate::{
    check_finite, check_increasing, check_positive, check_size, min_max, Extent,
};
use crate::write::write_atomic;
use crate::PlotError;
use plotters::element::Rectangle;
use plotters::style::{Color, WHITE};
use std::path::Path;

/// A normalised distribution drawn as bars, with optional theory curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram<'a> {
    /// Figure title.
    pub title: String,
    /// Horizontal axis (the variable `v`).
    pub x_axis: Axis,
    /// Vertical axis (the density `P(v)`); may be logarithmic.
    pub y_axis: Axis,
    /// Name of the bar series.
    pub name: String,
    /// Bin edges, strictly increasing, `density.len() + 1` values.
    pub bin_edges: &'a [f64],
    /// Density in each bin (non-negative).
    pub density: &'a [f64],
    /// Bar colour; `None` for the first palette colour.
    pub color: Option<Rgb>,
    /// Curves overlaid on the bars (e.g. a theoretical P(v)).
    pub theory: Vec<Series<'a>>,
    /// Width in pixels (at least 200).
    pub width: u32,
    /// Height in pixels (at least 150).
    pub height: u32,
}

impl<'a> Histogram<'a> {
    /// An 800×560 histogram without theory curves.
    pub fn new(
        title: impl Into<String>,
        name: impl Into<String>,
        bin_edges: &'a [f64],
        density: &'a [f64],
    ) -> Self {
        Histogram {
            title: title.into(),
            x_axis: Axis::new("v"),
            y_axis: Axis::new("P(v)"),
            name: name.into(),
            bin_edges,
            density,
            color: None,
            theory: Vec::new(),
            width: 800,
            height: 560,
        }
    }

    /// Adds a theory curve.
    pub fn with_theory(mut self, series: Series<'a>) -> Self {
        self.theory.push(series);
        self
    }

    /// The figure as an SVG document (what [`histogram_plot`] writes).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        render_histogram(self)
    }
}

/// Bins `samples` into `bins` equal bins over `range` (default: the sample
/// range) and normalises to a probability density (∫P dv = 1 over the
/// counted samples). Samples outside `range` are ignored.
///
/// Returns `(bin_edges, density)`, ready for [`Histogram`].
pub fn density_histogram(
    samples: &[f64],
    bins: usize,
    range: Option<(f64, f64)>,
) -> Result<(Vec<f64>, Vec<f64>), PlotError> {
    if samples.is_empty() {
        return Err(PlotError::EmptySeries {
            name: "samples".into(),
        });
    }
    if bins == 0 {
        return Err(PlotError::InvalidParameter("bins must be > 0".into()));
    }
    check_finite("samples", samples)?;
    let (mut lo, mut hi) = match range {
        Some((a, b)) => {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return Err(PlotError::InvalidParameter(format!(
                    "histogram range ({a}, {b}) must be finite with min < max"
                )));
            }
            (a, b)
        }
        None => min_max(samples),
    };
    if lo == hi {
        lo -= 0.5;
        hi += 0.5;
    }
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u64; bins];
    let mut total = 0u64;
    for &s in samples {
        if s < lo || s > hi {
            continue;
        }
        let i = (((s - lo) / width) as usize).min(bins - 1);
        counts[i] += 1;
        total += 1;
    }
    let edges: Vec<f64> = (0..=bins).map(|i| lo + width * i as f64).collect();
    let norm = if total > 0 {
        1.0 / (total as f64 * width)
    } else {
        0.0
    };
    let density = counts.iter().map(|&c| c as f64 * norm).collect();
    Ok((edges, density))
}

/// Writes a [`Histogram`] as SVG to `path`.
pub fn histogram_plot(path: impl AsRef<Path>, hist: &Histogram<'_>) -> Result<(), PlotError> {
    let svg = render_histogram(hist)?;
    write_atomic(path.as_ref(), &svg)
}

/// Validates and draws a histogram.
fn render_histogram(hg: &Histogram<'_>) -> Result<String, PlotError> {
    check_histogram(hg)?;
    let log_y = hg.y_axis.log;
    let ext = histogram_extent(hg)?;
    let (x0, x1) = axis_range(&hg.x_axis, ext.x, false)?;
    let (y0, y1) = density_range(hg, ext.y)?;
    let xticks = axis_ticks(hg.x_axis.log, x0, x1, 7);
    let yticks = axis_ticks(log_y, y0, y1, 6);
    let bar_color = hg.color.unwrap_or(PALETTE[0]);
    let colors = series_colors(&hg.theory, 1);
    let mut legend = vec![(hg.name.clone(), Sample::Bar { color: bar_color })];
    legend.extend(series_legend(&hg.theory, &colors));
    let lay = layout(&hg.title, &yticks, &legend, 0.0, (hg.width, hg.height));
    let f = lay.frame;
    let (tx, ty) = (transform(hg.x_axis.log), transform(log_y));
    draw_figure(hg.width, lay.height, &hg.title, |root, sp| {
        let x = (&hg.x_axis, (x0, x1), &xticks[..]);
        let y = (&hg.y_axis, (y0, y1), &yticks[..]);
        let mut chart = xy_chart(root, &f, x, y)?;
        sp.put(root, "<g class=\"data\">")?;
        sp.open_group(root, "series", 0, &hg.name, " data-kind=\"bars\"")?;
        let narrow = (f.right - f.left) / hg.density.len() as f64 <= 4.0;
        draw_bars(&mut chart, hg, bar_color, narrow, &tx, &ty)?;
        sp.close_group(root)?;
        for (i, (s, &c)) in hg.theory.iter().zip(&colors).enumerate() {
            sp.open_group(root, "series", i + 1, &s.name, " data-kind=\"theory\"")?;
            draw_series_body(&chart, s, c, &tx, &ty, log_y)?;
            sp.close_group(root)?;
        }
        sp.close_group(root)?;
        draw_frame(&chart)?;
        let white = Rgb(255, 255, 255);
        draw_legend(root, sp, lay.legend_at, &legend, white, lay.legend_cols)
    })
}

/// Checks the figure size and the bars: at least one, one more edge than densities, finite,
/// increasing edges (positive on a logarithmic x axis), no negative density.
fn check_histogram(hg: &Histogram<'_>) -> Result<(), PlotError> {
    check_size(hg.width, hg.height)?;
    if hg.density.is_empty() {
        return Err(PlotError::EmptySeries {
            name: hg.name.clone(),
        });
    }
    if hg.bin_edges.len() != hg.density.len() + 1 {
        return Err(PlotError::LengthMismatch {
            name: hg.name.clone(),
            what: "bin_edges",
            expected: hg.density.len() + 1,
            got: hg.bin_edges.len(),
        });
    }
    check_finite(&format!("histogram `{}` bin edges", hg.name), hg.bin_edges)?;
    check_finite(&format!("histogram `{}` density", hg.name), hg.density)?;
    check_increasing(&format!("histogram `{}` bin edges", hg.name), hg.bin_edges)?;
    if let Some(&v) = hg.density.iter().find(|&&v| v < 0.0) {
        return Err(PlotError::InvalidParameter(format!(
            "histogram `{}` has negative density {v}",
            hg.name
        )));
    }
    if hg.x_axis.log {
        check_positive(&format!("histogram `{}` bin edges", hg.name), hg.bin_edges)?;
    }
    Ok(())
}

/// The data extent of the bars (down to 0 on a linear y axis, the positive densities on a
/// logarithmic one) and of the validated theory curves.
fn histogram_extent(hg: &Histogram<'_>) -> Result<Extent, PlotError> {
    let log_y = hg.y_axis.log;
    let mut ext = Extent::new();
    ext.add_x(hg.bin_edges);
    if log_y {
        ext.add_y_positive(hg.density);
    } else {
        ext.add_y(hg.density);
        ext.add_y(&[0.0]);
    }
    for s in &hg.theory {
        ext.merge(validate_series(s, hg.x_axis.log, log_y)?);
    }
    if log_y && !ext.y.0.is_finite() {
        return Err(PlotError::InvalidParameter(format!(
            "histogram `{}` has no positive density for a logarithmic axis",
            hg.name
        )));
    }
    Ok(ext)
}

/// The density axis' range for the data range `y`: padded on a logarithmic or fixed axis;
/// otherwise from 0 (or below) to 5% above the highest bar.
fn density_range(hg: &Histogram<'_>, y: (f64, f64)) -> Result<(f64, f64), PlotError> {
    if hg.y_axis.log || hg.y_axis.range.is_some() {
        axis_range(&hg.y_axis, y, true)
    } else {
        let (lo, hi) = axis_range(&hg.y_axis, y, false)?;
        Ok((lo.min(0.0), if hi > 0.0 { hi * 1.05 } else { hi }))
    }
}

/// The bars, clamped to the plotting area and filled in `bar_color`; outlined in white unless
/// `narrow` (bars of 4 pixels or less). Empty bars are left out on a logarithmic axis.
fn draw_bars(
    chart: &mut Chart<'_, '_>,
    hg: &Histogram<'_>,
    bar_color: Rgb,
    narrow: bool,
    tx: &dyn Fn(f64) -> f64,
    ty: &dyn Fn(f64) -> f64,
) -> Result<(), PlotError> {
    let log_y = hg.y_axis.log;
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let base = if log_y { yr.start } else { 0.0 };
    let mut bars = Vec::new();
    for (e, &d) in hg.bin_edges.windows(2).zip(hg.density) {
        if log_y && d <= 0.0 {
            continue;
        }
        let xa = tx(e[0]).clamp(xr.start, xr.end);
        let xb = tx(e[1]).clamp(xr.start, xr.end);
        let top = ty(d).clamp(yr.start, yr.end);
        if xb <= xa {
            continue;
        }
        bars.push(Rectangle::new(
            [(xa, base), (xb, top)],
            color(bar_color).mix(0.75).filled(),
        ));
        if !narrow {
            bars.push(Rectangle::new(
                [(xa, base), (xb, top)],
                WHITE.stroke_width(1),
            ));
        }
    }
    chart.draw_series(bars).map_err(render_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::svg_series_names;
    use crate::testutil::{assert_well_formed, legend_texts, read_and_remove, tmp_path};

    #[test]
    fn histogram_with_theory_curve() {
        // Exponential force distribution, as in the q-model.
        let samples: Vec<f64> = (1..5000).map(|i| -(1.0 - i as f64 / 5000.0).ln()).collect();
        let (edges, density) = density_histogram(&samples, 40, None).unwrap();
        let integral: f64 = edges
            .windows(2)
            .zip(&density)
            .map(|(e, d)| (e[1] - e[0]) * d)
            .sum();
        assert!((integral - 1.0).abs() < 1e-12);
        let v: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let p: Vec<f64> = v.iter().map(|x| (-x).exp()).collect();
        let hist = Histogram {
            x_axis: Axis::new("v = f / <f>"),
            ..Histogram::new("Force distribution", "simulation", &edges, &density)
        }
        .with_theory(Series::line("exp(-v)", &v, &p));
        let path = tmp_path("hist");
        histogram_plot(&path, &hist).unwrap();
        let svg = read_and_remove(&path);
        assert_well_formed(&svg);
        assert_eq!(svg_series_names(&svg), ["simulation", "exp(-v)"]);
        assert_eq!(legend_texts(&svg), ["simulation", "exp(-v)"]);
        assert!(svg.contains("v = f / &lt;f&gt;"));

        let log_hist = Histogram {
            y_axis: Axis::new("P(v)").logarithmic(),
            ..hist.clone()
        };
        let svg = render_histogram(&log_hist).unwrap();
        assert_well_formed(&svg);

        // Negative values on a linear axis are fine.
        let (e2, d2) = density_histogram(&[-3.0, -1.0, -1.0, 2.0], 5, None).unwrap();
        let svg = render_histogram(&Histogram::new("neg", "n", &e2, &d2)).unwrap();
        assert_well_formed(&svg);
        assert!(density_histogram(&[], 5, None).is_err());
        assert!(density_histogram(&[1.0], 0, None).is_err());
    }

    #[test]
    fn density_histogram_bins_within_the_range() {
        let (e, d) = density_histogram(&[0.1, 0.2, 0.6, 5.0, -1.0], 2, Some((0.0, 1.0))).unwrap();
        assert_eq!(e, [0.0, 0.5, 1.0]);
        // Three samples counted, bins 0.5 wide.
        assert!((d[0] - 4.0 / 3.0).abs() < 1e-12 && (d[1] - 2.0 / 3.0).abs() < 1e-12);
        // One distinct value gets a range one unit wide.
        let (e, d) = density_histogram(&[2.0, 2.0], 1, None).unwrap();
        assert_eq!((e, d), (vec![1.5, 2.5], vec![1.0]));
        assert!(density_histogram(&[1.0], 3, Some((1.0, 0.0))).is_err());
        assert!(matches!(
            density_histogram(&[f64::NAN], 3, None),
            Err(PlotError::NonFinite { .. })
        ));
    }

    #[test]
    fn histogram_svg_tags_bars_and_theory() {
        let edges = [0.0, 1.0, 2.0];
        let density = [0.25, 0.75];
        let x = [0.0, 2.0];
        let flat = [0.5, 0.5];
        let hist = Histogram::new("h", "bars", &edges, &density)
            .with_theory(Series::line("flat", &x, &flat));
        let svg = hist.to_svg().unwrap();
        assert_well_formed(&svg);
        assert!(svg.contains(
            "<g class=\"series\" id=\"series-0-bars\" data-name=\"bars\" data-kind=\"bars\">"
        ));
        assert!(svg.contains("id=\"series-1-flat\" data-name=\"flat\" data-kind=\"theory\">"));
        let bars = &svg[svg.find("data-kind=\"bars\"").unwrap()..];
        let bars = &bars[..bars.find("</g>").unwrap()];
        assert_eq!(
            bars.matches("<rect").count(),
            4,
            "two bars, filled and outlined"
        );
        let negative = [0.5, -0.1];
        assert!(matches!(
            Histogram::new("h", "n", &edges, &negative).to_svg(),
            Err(PlotError::InvalidParameter(_))
        ));
    }
}
