//! The frame of a figure: plotters' chart on the SVG backend with its plotting area at a given
//! pixel rectangle, the mesh (grid, axes, ticks, axis titles), the black frame and the title.

use crate::coord::TickAxis;
use crate::style::{
    font, px, render_err, text_width, FONT_LABEL, FONT_SUBTITLE, FONT_TICK, FONT_TITLE,
};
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
    // the x axis' labels take BOTTOM_MARGIN below the plot; anything below that (a legend)
    // is margin
    let below = (h as i32 - px(f.bottom)).max(0);
    let labels = below.min(px(BOTTOM_MARGIN));
    ChartBuilder::on(root)
        .margin_top(px(f.top).max(0) as u32)
        .margin_right((w as i32 - px(f.right)).max(0) as u32)
        .margin_left(0)
        .margin_bottom((below - labels) as u32)
        .x_label_area_size(labels as u32)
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

/// The lines of a figure title `width` pixels wide: split at `\n`, each line longer than the
/// figure wrapped at its last `", "`, `"; "`, `" ("` or space that fits. The first line is the
/// title proper (bold), the others its subtitle.
pub(crate) fn title_lines(title: &str, width: u32) -> Vec<String> {
    let mut out = Vec::new();
    for (k, line) in title.split('\n').enumerate() {
        let size = if k == 0 { FONT_TITLE } else { FONT_SUBTITLE };
        let max = (((width as f64 - 24.0) / (size * 0.6)).floor() as usize).max(10);
        let mut rest: Vec<char> = line.trim().chars().collect();
        while rest.len() > max {
            let head: String = rest[..max].iter().collect();
            let cut = [", ", "; ", " (", " "]
                .iter()
                .filter_map(|sep| head.rfind(sep).map(|i| (i, sep.len())))
                .find(|&(i, _)| i > max / 3)
                .map(|(i, l)| {
                    let keep = head[..i].chars().count();
                    // keep the comma or semicolon on this line, the bracket on the next
                    if head[i..].starts_with(" (") || head[i..].starts_with(' ') {
                        (keep, keep + 1)
                    } else {
                        (keep + 1, keep + l)
                    }
                })
                .unwrap_or((max, max));
            out.push(
                rest[..cut.0]
                    .iter()
                    .collect::<String>()
                    .trim_end()
                    .to_string(),
            );
            rest = rest[cut.1.min(rest.len())..].to_vec();
        }
        if !rest.is_empty() || k == 0 {
            out.push(rest.iter().collect());
        }
    }
    out
}

/// Room above the plotting area for the title `title` of a figure `width` pixels wide.
pub(crate) fn top_margin(title: &str, width: u32) -> f64 {
    let n = title_lines(title, width).len().max(1);
    TOP_MARGIN + TITLE_LINE * (n - 1) as f64
}

/// The bold figure title centred at the top, wrapped ([`title_lines`]); lines after the first
/// (a subtitle) in a smaller regular font (nothing for an empty title).
pub(crate) fn draw_title(root: &Area<'_>, width: u32, title: &str) -> Result<(), PlotError> {
    if title.is_empty() {
        return Ok(());
    }
    let bold = TextStyle::from(
        ("sans-serif", FONT_TITLE * 1.24)
            .into_font()
            .style(FontStyle::Bold),
    )
    .pos(Pos::new(HPos::Center, VPos::Center));
    let regular = font(FONT_SUBTITLE).pos(Pos::new(HPos::Center, VPos::Center));
    for (k, line) in title_lines(title, width).iter().enumerate() {
        let style = if k == 0 { &bold } else { &regular };
        root.draw(&Text::new(
            plain_text(line),
            (px(width as f64 / 2.0), px(26.0 + TITLE_LINE * k as f64)),
            style.clone(),
        ))
        .map_err(render_err)?;
    }
    Ok(())
}

/// Room left of the plotting area for the tick labels and the axis title.
pub(crate) fn left_margin(yticks: &[Tick]) -> f64 {
    14.0 + text_width(max_label_chars(yticks), FONT_TICK) + 6.0 + FONT_LABEL + 10.0
}

/// Room below the plotting area for the tick labels and the axis title.
pub(crate) const BOTTOM_MARGIN: f64 = 12.0 + FONT_TICK + 10.0 + FONT_LABEL + 14.0;
/// Room above the plotting area for a one-line title.
pub(crate) const TOP_MARGIN: f64 = 48.0;
/// Height of each further title line, pixels.
const TITLE_LINE: f64 = 20.0;

#[cfg(test)]
mod tests {
    use super::*;

    /// Titles split at newlines and wrap at a separator that fits; a short title is one line.
    #[test]
    fn titles_wrap_at_separators() {
        assert_eq!(title_lines("short", 800), ["short"]);
        assert_eq!(title_lines("a: b\n--set x=1", 800), ["a: b", "--set x=1"]);
        let long = "response_asymmetric: σzz below a point load at x = 0, layer 0 (lattice), and more words";
        let l = title_lines(long, 400);
        assert!(l.len() >= 2, "{l:?}");
        for line in &l {
            assert!(
                line.chars().count() as f64 * FONT_TITLE * 0.6 <= 400.0,
                "{line}"
            );
        }
        assert_eq!(l.join(" "), long);
        assert_eq!(top_margin("a\nb", 800), TOP_MARGIN + TITLE_LINE);
    }
}
