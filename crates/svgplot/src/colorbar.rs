//! The colour bar right of a heat map: strips of the colour map in
//! `<g class="colorbar">`, a frame, ticks with labels and the rotated value label.

use crate::chart::Area;
use crate::colormap::{sample_map, ColorMapping};
use crate::legend::pixel_line;
use crate::style::{color, font, px, render_err, text_width, FONT_LABEL, FONT_TICK};
use crate::tags::Splices;
use crate::text::plain_text;
use crate::ticks::{max_label_chars, Tick};
use crate::PlotError;
use plotters::element::{Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontTransform, BLACK};

/// Gap between the map and the bar, pixels.
const BAR_GAP: f64 = 18.0;
/// Width of the bar, pixels.
const BAR_W: f64 = 18.0;
/// Number of colour strips the bar is drawn with.
const STRIPS: usize = 128;

/// Width of the labels of `ticks`, pixels.
fn label_width(ticks: &[Tick]) -> f64 {
    text_width(max_label_chars(ticks), FONT_TICK)
}

/// Room the colour bar with the tick labels `ticks` takes right of the map, pixels.
pub(crate) fn block_width(ticks: &[Tick]) -> f64 {
    BAR_GAP + BAR_W + 8.0 + label_width(ticks) + 10.0 + FONT_LABEL + 6.0
}

/// Draws the colour bar of `cmap` right of a map whose right edge is at `right`, from `top`
/// to `bottom`, with the ticks `ticks` ([`ColorMapping::ticks`]) and the value `label`.
pub(crate) fn draw_colorbar(
    root: &Area<'_>,
    sp: &mut Splices,
    cmap: &ColorMapping,
    ticks: &[Tick],
    (right, top, bottom): (f64, f64, f64),
    label: &str,
) -> Result<(), PlotError> {
    let bx = right + BAR_GAP;
    let (bt, bb) = (top, bottom);
    let anchors = cmap.anchors();
    let list: Vec<String> = anchors.iter().map(|c| c.hex()).collect();
    sp.put(
        root,
        format!(
            "<g class=\"colorbar\" data-colormap=\"{}\" data-anchors=\"{}\" shape-rendering=\"crispEdges\">",
            if cmap.diverging { "diverging" } else { "viridis" },
            list.join(",")
        ),
    )?;
    for s in 0..STRIPS {
        let ya = bb - (s + 1) as f64 / STRIPS as f64 * (bb - bt);
        let yb = bb - s as f64 / STRIPS as f64 * (bb - bt);
        let c = sample_map(anchors, (s as f64 + 0.5) / STRIPS as f64);
        root.draw(&Rectangle::new(
            [(px(bx), px(ya)), (px(bx + BAR_W), px(yb))],
            color(c).filled(),
        ))
        .map_err(render_err)?;
    }
    root.draw(&Rectangle::new(
        [(px(bx), px(bt)), (px(bx + BAR_W), px(bb))],
        BLACK.stroke_width(1),
    ))
    .map_err(render_err)?;
    for t in ticks {
        let py = bb - cmap.t(t.value) * (bb - bt);
        let len = if t.label.is_some() { 5.0 } else { 3.0 };
        pixel_line(
            root,
            (px(bx + BAR_W), px(py)),
            (px(bx + BAR_W + len), px(py)),
            BLACK.stroke_width(1),
            None,
        )?;
        if let Some(l) = &t.label {
            root.draw(&Text::new(
                l.text(),
                (px(bx + BAR_W + 8.0), px(py)),
                font(FONT_TICK).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(render_err)?;
        }
    }
    let lx = bx + BAR_W + 8.0 + label_width(ticks) + 10.0 + FONT_LABEL * 0.5;
    let ly = (bt + bb) / 2.0;
    root.draw(&Text::new(
        plain_text(label),
        (px(lx), px(ly)),
        font(FONT_LABEL)
            .pos(Pos::new(HPos::Center, VPos::Center))
            .transform(FontTransform::Rotate270),
    ))
    .map_err(render_err)?;
    sp.close_group(root)
}
