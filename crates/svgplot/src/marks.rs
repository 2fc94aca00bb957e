//! Vertical marks on line plots ([`Mark`]): where a theory puts something along x (a
//! characteristic ray crossing a profile), drawn as a dotted line across the plot's height with
//! a short label at its top (e.g. the ray's predicted share of the load).

use crate::chart::{Area, Chart};
use crate::legend::{pixel_line, Sample};
use crate::style::{color, font, px, render_err, Rgb, FONT_TICK, MARK_DASH};
use crate::tags::Splices;
use crate::text::{plain_text, xml_escape};
use crate::PlotError;
use plotters::element::Text;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::Color;

/// A vertical line at `x` across a [`LinePlot`](crate::LinePlot), with `label` written at its
/// top. Marks of one `name` share one legend entry; marks outside the x range are not drawn
/// (they do not widen it).
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Legend text (shared by the marks of one name).
    pub name: String,
    /// Where, in data units of the x axis.
    pub x: f64,
    /// Text at the top of the line (empty: none), e.g. `"0.50"`.
    pub label: String,
    /// Colour.
    pub color: Rgb,
}

impl Mark {
    /// A mark at `x` named `name`, labelled `label`, in `color`.
    pub fn new(name: impl Into<String>, x: f64, label: impl Into<String>, color: Rgb) -> Self {
        Mark {
            name: name.into(),
            x,
            label: label.into(),
            color,
        }
    }
}

/// The legend entries of `marks`: one per name, in order of first appearance.
pub(crate) fn mark_entries(marks: &[Mark]) -> Vec<(String, Sample)> {
    let mut out: Vec<(String, Sample)> = Vec::new();
    for m in marks {
        if !out.iter().any(|(n, _)| n == &m.name) {
            out.push((m.name.clone(), Sample::Mark { color: m.color }));
        }
    }
    out
}

/// `<g class="marks">`: each mark inside the x range in `<g class="mark" data-name data-x
/// data-label>`, a dotted vertical line over the plotting area with its label at the top; `tx`
/// maps data x to the chart's (log) x.
pub(crate) fn draw_marks(
    root: &Area<'_>,
    sp: &mut Splices,
    chart: &Chart<'_, '_>,
    marks: &[Mark],
    tx: &dyn Fn(f64) -> f64,
) -> Result<(), PlotError> {
    if marks.is_empty() {
        return Ok(());
    }
    let (xr, yr) = (chart.x_range(), chart.y_range());
    sp.put(root, "<g class=\"marks\">")?;
    // labels of nearby marks are staggered so that they do not overprint
    let mut last_label: Option<(i32, i32)> = None;
    let mut drawn: Vec<(i32, String)> = Vec::new();
    for m in marks {
        if !m.x.is_finite() {
            continue;
        }
        let x = tx(m.x);
        if !(x >= xr.start && x <= xr.end) {
            continue;
        }
        sp.put(
            root,
            format!(
                "<g class=\"mark\" data-name=\"{}\" data-x=\"{}\" data-label=\"{}\">",
                xml_escape(&m.name),
                m.x,
                xml_escape(&m.label)
            ),
        )?;
        let (bx, top) = chart.backend_coord(&(x, yr.end));
        let (_, bottom) = chart.backend_coord(&(x, yr.start));
        let style = color(m.color).stroke_width(1);
        pixel_line(root, (bx, top), (bx, bottom), style, Some(MARK_DASH))?;
        // one label per place: marks of several depths at one x say it once
        let repeat = drawn
            .iter()
            .any(|(x, l)| (x - bx).abs() <= 3 && l == &m.label);
        if !m.label.is_empty() && !repeat {
            drawn.push((bx, m.label.clone()));
            let row = match last_label {
                Some((lx, r)) if (bx - lx).abs() < 34 => (r + 1) % 3,
                _ => 0,
            };
            last_label = Some((bx, row));
            root.draw(&Text::new(
                plain_text(&m.label),
                (bx + 3, top + 4 + px(FONT_TICK + 1.0) * row),
                font(FONT_TICK - 1.0)
                    .color(&color(m.color))
                    .pos(Pos::new(HPos::Left, VPos::Top)),
            ))
            .map_err(render_err)?;
        }
        sp.close_group(root)?;
    }
    sp.close_group(root)
}
