//! The frame of a figure: plotters' chart on the SVG backend with its plotting area at a given
//! pixel rectangle, the mesh (grid, axes, ticks, axis titles), the black frame and the title.

use crate::coord::TickAxis;
use crate::style::{font, px, render_err, text_width, FONT_LABEL, FONT_TICK, FONT_TITLE};
use crate::text::plain_text;
use crate::ticks::{max_label_chars, Tick};
use crate::PlotError;
use plotters::backend::SVGBackend;
use plotters::chart::{ChartBuilder, ChartContext};
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::{Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontStyle, IntoFont, RGBColor, TextStyle, BLACK};

/// The whole figure: plotters' drawing area on the SVG backend, in pixels.
pub(crate) type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;
/// The coordinate system of the plotting area.
pub(crate) type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<TickAxis, TickAxis>>;

/// Plot area in pixels.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    /// Left edge.
    pub(crate) left: f64,
    /// Top edge.
    pub(crate) top: f64,
    /// Right edge.
    pub(crate) right: f64,
    /// Bottom edge.
    pub(crate) bottom: f64,
}

/// Builds a chart whose plotting area is exactly `f` inside `root`.
pub(crate) fn chart_in<'a, 'b>(
    root: &'a Area<'b>,
    f: &Frame,
    x: TickAxis,
    y: TickAxis,
) -> Result<Chart<'a, 'b>, PlotError> {
    let (w, h) = root.dim_in_pixel();
    ChartBuilder::on(root)
        .margin_top(px(f.top).max(0) as u32)
        .margin_right((w as i32 - px(f.right)).max(0) as u32)
        .margin_left(0)
        .margin_bottom(0)
        .x_label_area_size((h as i32 - px(f.bottom)).max(0) as u32)
        .y_label_area_size(px(f.left).max(0) as u32)
        .build_cartesian_2d(x, y)
        .map_err(render_err)
}

/// Grid lines (optional), axes, ticks, tick labels and axis titles.
pub(crate) fn draw_mesh(
    chart: &mut Chart<'_, '_>,
    x_title: &str,
    y_title: &str,
    grid: bool,
) -> Result<(), PlotError> {
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(plain_text(x_title))
        .y_desc(plain_text(y_title))
        .label_style(font(FONT_TICK))
        .axis_desc_style(font(FONT_LABEL))
        .bold_line_style(RGBColor(0xdc, 0xdc, 0xdc))
        .light_line_style(RGBColor(0xf0, 0xf0, 0xf0))
        .axis_style(BLACK)
        .set_all_tick_mark_size(6)
        .x_label_offset(0)
        .y_label_offset(0);
    if !grid {
        mesh.disable_mesh();
    }
    mesh.draw().map_err(render_err)
}

/// A black frame around the plotting area.
pub(crate) fn draw_frame(chart: &Chart<'_, '_>) -> Result<(), PlotError> {
    let xr = chart.x_range();
    let yr = chart.y_range();
    chart
        .plotting_area()
        .draw(&Rectangle::new(
            [(xr.start, yr.start), (xr.end, yr.end)],
            BLACK.stroke_width(1),
        ))
        .map_err(render_err)
}

/// The bold figure title centred at the top (nothing for an empty title).
pub(crate) fn draw_title(root: &Area<'_>, width: u32, title: &str) -> Result<(), PlotError> {
    if title.is_empty() {
        return Ok(());
    }
    let style = TextStyle::from(
        ("sans-serif", FONT_TITLE * 1.24)
            .into_font()
            .style(FontStyle::Bold),
    )
    .pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(
        plain_text(title),
        (px(width as f64 / 2.0), 26),
        style,
    ))
    .map_err(render_err)
}

/// Room left of the plotting area for the tick labels and the axis title.
pub(crate) fn left_margin(yticks: &[Tick]) -> f64 {
    14.0 + text_width(max_label_chars(yticks), FONT_TICK) + 6.0 + FONT_LABEL + 10.0
}

/// Room below the plotting area for the tick labels and the axis title.
pub(crate) const BOTTOM_MARGIN: f64 = 12.0 + FONT_TICK + 10.0 + FONT_LABEL + 14.0;
/// Room above the plotting area for the title.
pub(crate) const TOP_MARGIN: f64 = 48.0;
