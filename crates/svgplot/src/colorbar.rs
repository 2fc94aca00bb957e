//! The colour bar right of a heat map: strips of the colour map in
//! `<g class="colorbar">`, a frame, ticks with labels and the rotated value label.

use crate::chart::Area;
use crate::colormap::{sample_map, ColorMapping};
use crate::legend::pixel_line;
use crate::style::{color, font, px, render_err, text_width, FONT_LABEL, FONT_TICK};
use crate::tags::Splices;
use crate::text::plain_text;
use crate::ticks::{fmt_sig, max_label_chars, Tick};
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

/// Room the colour bar with the tick labels `ticks` takes right of the map, pixels (the
/// rotated label has two lines: the value and the scale).
pub(crate) fn block_width(ticks: &[Tick]) -> f64 {
    BAR_GAP + BAR_W + 8.0 + label_width(ticks) + 10.0 + FONT_LABEL + 4.0 + FONT_TICK + 6.0
}

/// Height of the swatch under the bar that shows the colour of an exact zero, pixels.
const ZERO_SWATCH: f64 = 12.0;

/// The colour bar's rotated label: `value_label`, and on a second line what the scale is
/// ([`ColorMapping::describe`]) and, when the grid was block-averaged, over how many cells.
pub(crate) fn bar_label(value_label: &str, cmap: &ColorMapping, block: (usize, usize)) -> String {
    let mut second = cmap.describe();
    if block != (1, 1) {
        second += &format!("; cells: means of {}×{}", block.0, block.1);
    }
    format!("{value_label}\n{second}")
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
    // the colours outside the map (sequential maps): zero, and below a log scale's floor, in
    // swatches below the bar
    let mut swatches = Vec::new();
    if let Some(c) = cmap.special(0.0) {
        swatches.push((c, "0".to_string()));
    }
    if let Some(lo) = cmap.below() {
        if let Some(c) = cmap.special(0.5 * lo) {
            swatches.push((c, format!("< {}", fmt_sig(lo))));
        }
    }
    for (k, (c, text)) in swatches.iter().enumerate() {
        let ya = bb + 6.0 + k as f64 * (ZERO_SWATCH + 4.0);
        let yb = ya + ZERO_SWATCH;
        let corners = [(px(bx), px(ya)), (px(bx + BAR_W), px(yb))];
        root.draw(&Rectangle::new(corners, color(*c).filled()))
            .map_err(render_err)?;
        root.draw(&Rectangle::new(corners, BLACK.stroke_width(1)))
            .map_err(render_err)?;
        root.draw(&Text::new(
            text.clone(),
            (px(bx + BAR_W + 8.0), px((ya + yb) / 2.0)),
            font(FONT_TICK).pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(render_err)?;
    }
    let mut lx = bx + BAR_W + 8.0 + label_width(ticks) + 10.0 + FONT_LABEL * 0.5;
    let ly = (bt + bb) / 2.0;
    for (k, line) in label.split('\n').enumerate() {
        let size = if k == 0 { FONT_LABEL } else { FONT_TICK };
        root.draw(&Text::new(
            plain_text(line),
            (px(lx), px(ly)),
            font(size)
                .pos(Pos::new(HPos::Center, VPos::Center))
                .transform(FontTransform::Rotate270),
        ))
        .map_err(render_err)?;
        lx += FONT_LABEL * 0.5 + 4.0 + FONT_TICK * 0.5;
    }
    sp.close_group(root)
}
