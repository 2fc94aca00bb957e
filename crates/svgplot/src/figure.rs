//! What every figure shares around its plotting area: the SVG document (white background,
//! title, spliced group tags), the frame left of a right-hand block, and the series' default
//! colours and legend entries.

use crate::axis::{transform, Axis};
use crate::chart::{chart_in, draw_mesh, draw_title, left_margin, Area, Chart, Frame};
use crate::chart::{BOTTOM_MARGIN, TOP_MARGIN};
use crate::coord::TickAxis;
use crate::legend::{legend_width, Sample};
use crate::series::{series_sample, Series};
use crate::style::{render_err, Rgb, PALETTE};
use crate::tags::Splices;
use crate::ticks::Tick;
use crate::PlotError;
use plotters::backend::SVGBackend;
use plotters::drawing::IntoDrawingArea;
use plotters::style::WHITE;

/// Draws a `width`×`height` figure and returns its SVG document: a white background and the
/// title, then `draw` (everything else, tagging its groups in the splices), then the splices
/// applied.
pub(crate) fn draw_figure(
    width: u32,
    height: u32,
    title: &str,
    draw: impl FnOnce(&Area<'_>, &mut Splices) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut buf = String::new();
    let mut sp = Splices::default();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        draw_title(&root, width, title)?;
        draw(&root, &mut sp)?;
        root.present().map_err(render_err)?;
    }
    sp.apply(&buf)
}

/// The plotting area of a figure `height` pixels high: room for the y tick labels (`yticks`) on
/// the left, the title above, the x axis below, and its right edge at `right` (but at least
/// 60 pixels right of its left edge).
pub(crate) fn frame_left_of(yticks: &[Tick], right: f64, height: u32) -> Frame {
    let left = left_margin(yticks);
    Frame {
        left,
        top: TOP_MARGIN,
        right: right.max(left + 60.0),
        bottom: height as f64 - BOTTOM_MARGIN,
    }
}

/// The plotting area of a `width`×`height` figure whose `legend` stands on its right, 15
/// pixels from it and from the figure's edge.
pub(crate) fn frame_with_legend(
    yticks: &[Tick],
    legend: &[(String, Sample)],
    width: u32,
    height: u32,
) -> Frame {
    let lw = legend_width(legend);
    frame_left_of(yticks, width as f64 - 15.0 - lw - 15.0, height)
}

/// One axis of an x-y chart: the axis, its range (data values) and its ticks.
pub(crate) type AxisSpan<'t> = (&'t Axis, (f64, f64), &'t [Tick]);

/// The chart of an x-y figure (line plot, histogram) in the plotting area `f`, each axis linear
/// or logarithmic, with its grid, ticks and axis titles drawn.
pub(crate) fn xy_chart<'a, 'b>(
    root: &'a Area<'b>,
    f: &Frame,
    (x_axis, (x0, x1), xticks): AxisSpan<'_>,
    (y_axis, (y0, y1), yticks): AxisSpan<'_>,
) -> Result<Chart<'a, 'b>, PlotError> {
    let (tx, ty) = (transform(x_axis.log), transform(y_axis.log));
    let mut chart = chart_in(
        root,
        f,
        TickAxis::new(tx(x0), tx(x1), xticks, &tx, false),
        TickAxis::new(ty(y0), ty(y1), yticks, &ty, false),
    )?;
    draw_mesh(&mut chart, &x_axis.title(), &y_axis.title(), true)?;
    Ok(chart)
}

/// Each series' colour: its own, or else the palette's, counting from palette entry `first`.
pub(crate) fn series_colors(series: &[Series<'_>], first: usize) -> Vec<Rgb> {
    series
        .iter()
        .enumerate()
        .map(|(i, s)| s.color.unwrap_or(PALETTE[(i + first) % PALETTE.len()]))
        .collect()
}

/// The legend entries of `series` drawn in `colors`.
pub(crate) fn series_legend(series: &[Series<'_>], colors: &[Rgb]) -> Vec<(String, Sample)> {
    series
        .iter()
        .zip(colors)
        .map(|(s, &c)| (s.name.clone(), series_sample(s, c)))
        .collect()
}
