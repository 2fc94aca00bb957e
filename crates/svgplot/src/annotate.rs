//! What a line plot draws on top of a series' body: the markers of a line drawn
//! [`with_markers`](crate::Series::with_markers) and the text beside each point of a series drawn
//! [`with_labels`](crate::Series::with_labels) (the parameter of a run, say), both skipped for
//! points outside the plotting area.

use crate::chart::Chart;
use crate::series::{Series, SeriesKind};
use crate::style::{color, font, render_err, Rgb};
use crate::text::plain_text;
use crate::PlotError;
use plotters::element::{Circle, EmptyElement, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::Color;

/// Label font size, SVG pixels.
const FONT_POINT_LABEL: f64 = 11.0;

/// Markers and labels of `s` drawn in `c`, in transformed coordinates.
pub(crate) fn draw_marks(
    chart: &Chart<'_, '_>,
    s: &Series<'_>,
    c: Rgb,
    tx: &dyn Fn(f64) -> f64,
    ty: &dyn Fn(f64) -> f64,
) -> Result<(), PlotError> {
    let markers = s.markers && s.kind == SeriesKind::Line;
    if !markers && s.labels.is_none() {
        return Ok(());
    }
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let area = chart.plotting_area();
    let rgb = color(c);
    let style = font(FONT_POINT_LABEL)
        .color(&rgb)
        .pos(Pos::new(HPos::Left, VPos::Bottom));
    for (i, (&x, &y)) in s.x.iter().zip(s.y).enumerate() {
        let p = (tx(x), ty(y));
        if !(p.0 >= xr.start && p.0 <= xr.end && p.1 >= yr.start && p.1 <= yr.end) {
            continue;
        }
        if markers {
            area.draw(&Circle::new(p, 3, color(c).filled()))
                .map_err(render_err)?;
        }
        if let Some(text) = s.labels.and_then(|l| l.get(i)) {
            let mark = EmptyElement::at(p) + Text::new(plain_text(text), (5, -4), style.clone());
            area.draw(&mark).map_err(render_err)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::{Axis, LinePlot, PlotError, Series};

    #[test]
    fn labels_and_markers_are_drawn_inside_the_area_only() {
        let x = [1.0, 2.0, 3.0];
        let y = [1.0, 4.0, 9.0];
        let labels: Vec<String> = ["n=10", "n=20", "n=40"].map(String::from).to_vec();
        let plot = LinePlot::new("p", Axis::new("x").with_range(0.5, 2.5), Axis::new("y"))
            .with_series(
                Series::line("runs", &x, &y)
                    .with_markers()
                    .with_labels(&labels),
            );
        let svg = plot.to_svg().unwrap();
        let group = &svg[svg.find("id=\"series-0-runs\"").unwrap()..];
        let group = &group[..group.find("</g>").unwrap()];
        assert_eq!(group.matches("<circle").count(), 2, "{group}");
        assert!(
            group.contains("\nn=10\n</text>") && group.contains("\nn=20\n</text>"),
            "{group}"
        );
        assert!(!group.contains("n=40"));
        let short = &labels[..2];
        let bad = LinePlot::new("p", Axis::new("x"), Axis::new("y"))
            .with_series(Series::line("runs", &x, &y).with_labels(short));
        assert!(matches!(
            bad.to_svg(),
            Err(PlotError::LengthMismatch { what: "labels", .. })
        ));
    }
}
