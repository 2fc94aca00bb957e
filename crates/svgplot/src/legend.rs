//! The legend box (a sample and a name per entry, each in `<g class="legend-entry">`) and the
//! pixel-space lines it shares with the rays of heat maps.

use crate::chart::Area;
use crate::style::{
    color, font, px, render_err, text_width, Rgb, FONT_LEGEND, MARK_DASH, SERIES_DASH,
};
use crate::tags::Splices;
use crate::text::{plain_text, xml_escape};
use crate::PlotError;
use plotters::element::{Circle, DashedPathElement, PathElement, Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, RGBColor, ShapeStyle, BLACK};

/// What a legend entry shows left of its name.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Sample {
    /// A line, solid or dashed.
    Line { color: Rgb, dashed: bool },
    /// A marker.
    Points { color: Rgb },
    /// A shaded band with its centre line.
    Band { color: Rgb, dashed: bool },
    /// A histogram bar.
    Bar { color: Rgb },
    /// A heat-map ray (dashed, with its halo).
    Ray { color: Rgb, dash: (u32, u32) },
    /// A vertical mark of a line plot (dotted).
    Mark { color: Rgb },
}

/// Height of one legend entry, pixels.
const LEGEND_ROW: f64 = 20.0;

/// Width of the legend box of `entries`, pixels.
pub(crate) fn legend_width(entries: &[(String, Sample)]) -> f64 {
    let chars = entries
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0);
    10.0 + 28.0 + 8.0 + text_width(chars, FONT_LEGEND) + 10.0
}

/// Height of a legend box of `rows` entries, pixels.
pub(crate) fn legend_height(rows: usize) -> f64 {
    8.0 + LEGEND_ROW * rows as f64
}

/// A pixel-space line, solid or dashed, on the root area.
pub(crate) fn pixel_line(
    root: &Area<'_>,
    a: (i32, i32),
    b: (i32, i32),
    style: ShapeStyle,
    dash: Option<(u32, u32)>,
) -> Result<(), PlotError> {
    match dash {
        Some((d, g)) => root.draw(&DashedPathElement::new(
            vec![a, b],
            d as i32,
            g as i32,
            style,
        )),
        None => root.draw(&PathElement::new(vec![a, b], style)),
    }
    .map_err(render_err)
}

/// The legend box at `(x, y)` with background `bg`: one tagged entry per name, in order, in
/// `cols` columns (filled row by row).
pub(crate) fn draw_legend(
    root: &Area<'_>,
    sp: &mut Splices,
    (x, y): (f64, f64),
    entries: &[(String, Sample)],
    bg: Rgb,
    cols: usize,
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let cols = cols.clamp(1, entries.len());
    let cw = legend_width(entries);
    let w = cw * cols as f64;
    let h = legend_height(entries.len().div_ceil(cols));
    sp.put(root, "<g class=\"legend\">")?;
    let corners = [(px(x), px(y)), (px(x + w), px(y + h))];
    root.draw(&Rectangle::new(corners, color(bg).filled()))
        .map_err(render_err)?;
    root.draw(&Rectangle::new(
        corners,
        RGBColor(0x99, 0x99, 0x99).stroke_width(1),
    ))
    .map_err(render_err)?;
    for (i, (name, sample)) in entries.iter().enumerate() {
        sp.put(
            root,
            format!(
                "<g class=\"legend-entry\" data-name=\"{}\">",
                xml_escape(name)
            ),
        )?;
        let (row, col) = (i / cols, i % cols);
        let cy = px(y + 4.0 + LEGEND_ROW * (row as f64 + 0.5));
        let ex = x + cw * col as f64;
        let (sx0, sx1) = (px(ex + 10.0), px(ex + 38.0));
        let line = |c: Rgb, dashed: bool| {
            pixel_line(
                root,
                (sx0, cy),
                (sx1, cy),
                color(c).stroke_width(2),
                dashed.then_some(SERIES_DASH),
            )
        };
        match *sample {
            Sample::Line { color: c, dashed } => line(c, dashed)?,
            Sample::Points { color: c } => root
                .draw(&Circle::new(((sx0 + sx1) / 2, cy), 4, color(c).filled()))
                .map_err(render_err)?,
            Sample::Band { color: c, dashed } => {
                root.draw(&Rectangle::new(
                    [(sx0, cy - 6), (sx1, cy + 6)],
                    color(c).mix(0.25).filled(),
                ))
                .map_err(render_err)?;
                line(c, dashed)?;
            }
            Sample::Bar { color: c } => root
                .draw(&Rectangle::new(
                    [(sx0 + 5, cy - 6), (sx1 - 5, cy + 6)],
                    color(c).mix(0.75).filled(),
                ))
                .map_err(render_err)?,
            Sample::Ray { color: c, dash } => {
                draw_ray_line(root, (sx0, cy), (sx1, cy), c, dash)?;
            }
            Sample::Mark { color: c } => {
                mark_sample(root, (sx0, cy), (sx1, cy), c)?;
            }
        }
        root.draw(&Text::new(
            plain_text(name),
            (sx1 + 8, cy),
            font(FONT_LEGEND).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(render_err)?;
        sp.close_group(root)?;
    }
    sp.close_group(root)
}

/// A ray in pixel coordinates: a thin translucent dark halo under thin coloured dashes
/// keeps it visible on light and dark cells alike without hiding the lattice's own ray under
/// it; the gaps show the data.
pub(crate) fn draw_ray_line(
    root: &Area<'_>,
    a: (i32, i32),
    b: (i32, i32),
    c: Rgb,
    dash: (u32, u32),
) -> Result<(), PlotError> {
    pixel_line(root, a, b, BLACK.mix(0.45).stroke_width(3), Some(dash))?;
    pixel_line(root, a, b, color(c).stroke_width(1), Some(dash))
}

/// The dotted line of a mark's legend sample, from `a` to `b`.
pub(crate) fn mark_sample(
    root: &Area<'_>,
    a: (i32, i32),
    b: (i32, i32),
    c: Rgb,
) -> Result<(), PlotError> {
    pixel_line(root, a, b, color(c).stroke_width(2), Some(MARK_DASH))
}
