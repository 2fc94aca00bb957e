//! What every figure shares around its plotting area: the SVG document (white background,
//! title, spliced group tags), the frame left of a right-hand block, and the series' default
//! colours and legend entries.

use crate::axis::{transform, Axis};
use crate::chart::BOTTOM_MARGIN;
use crate::chart::{chart_in, draw_mesh, draw_title, left_margin, top_margin, Area, Chart, Frame};
use crate::coord::TickAxis;
use crate::legend::{legend_height, legend_width, Sample};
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
/// the left, `top` pixels above (the title: [`top_margin`]), the x axis below, and its right
/// edge at `right` (but at least 60 pixels right of its left edge).
pub(crate) fn frame_left_of(yticks: &[Tick], right: f64, height: u32, top: f64) -> Frame {
    let left = left_margin(yticks);
    Frame {
        left,
        top,
        right: right.max(left + 60.0),
        bottom: height as f64 - BOTTOM_MARGIN,
    }
}

/// Where a figure's legend goes and how big the figure becomes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    /// The plotting area.
    pub(crate) frame: Frame,
    /// Top-left corner of the legend box.
    pub(crate) legend_at: (f64, f64),
    /// Legend columns (1 right of the plot; more below it).
    pub(crate) legend_cols: usize,
    /// Height of the whole figure (the requested height, plus the rows of a legend below).
    pub(crate) height: u32,
}

/// A legend wider than this fraction of the figure goes below the plot, in columns, so the
/// plot keeps its width.
const LEGEND_RIGHT_MAX: f64 = 0.3;

/// The layout of a `width`×`height` figure titled `title` with `legend` and a block
/// `right_block` pixels wide right of the plot (a colour bar; 0 for none): the legend right of
/// everything, 15 pixels from it and from the figure's edge, when it is narrow; else below
/// the x axis in as many columns as fit, the figure growing by its rows (the plot keeps its
/// size).
pub(crate) fn layout(
    title: &str,
    yticks: &[Tick],
    legend: &[(String, Sample)],
    right_block: f64,
    (width, height): (u32, u32),
) -> Layout {
    let top = top_margin(title, width);
    let lw = legend_width(legend);
    let w = width as f64;
    if legend.is_empty() || lw <= LEGEND_RIGHT_MAX * w {
        let pad = if legend.is_empty() { 0.0 } else { 15.0 + lw };
        let frame = frame_left_of(yticks, w - 15.0 - pad - right_block, height, top);
        let x = frame.right + right_block + 15.0;
        return Layout {
            frame,
            legend_at: (x, frame.top),
            legend_cols: 1,
            height,
        };
    }
    let frame = frame_left_of(yticks, w - 20.0 - right_block, height, top);
    let avail = (w - 2.0 * 15.0).max(lw);
    let cols = ((avail / lw).floor() as usize).clamp(1, legend.len());
    let rows = legend.len().div_ceil(cols);
    let x = ((w - cols as f64 * lw) / 2.0).max(5.0);
    Layout {
        frame,
        legend_at: (x, height as f64 + 6.0),
        legend_cols: cols,
        height: height + legend_height(rows) as u32 + 16,
    }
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

/// The legend entries of `series` drawn in `colors`: one per distinct name and look.
pub(crate) fn series_legend(series: &[Series<'_>], colors: &[Rgb]) -> Vec<(String, Sample)> {
    // series drawn alike under one name (a theory curve at every depth) share one entry
    let mut out: Vec<(String, Sample)> = Vec::new();
    for (s, &c) in series.iter().zip(colors) {
        let e = (s.name.clone(), series_sample(s, c));
        if !out.contains(&e) {
            out.push(e);
        }
    }
    out
}
