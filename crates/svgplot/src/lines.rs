//! Line plots ([`LinePlot`]): named series as lines, points or shaded bands against shared
//! linear or logarithmic axes, with a legend.

use crate::axis::{axis_range, transform, Axis};
use crate::chart::draw_frame;
use crate::figure::{draw_figure, layout, series_colors, series_legend, xy_chart};
use crate::legend::draw_legend;
use crate::marks::{draw_marks, mark_entries, Mark};
use crate::series::{draw_series_body, validate_series, Series, SeriesKind};
use crate::style::Rgb;
use crate::ticks::axis_ticks;
use crate::validate::{check_size, Extent};
use crate::write::write_atomic;
use crate::PlotError;
use std::path::Path;

/// A figure of named series against shared axes.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot<'a> {
    /// Figure title.
    pub title: String,
    /// Horizontal axis.
    pub x_axis: Axis,
    /// Vertical axis.
    pub y_axis: Axis,
    /// Series, drawn in this order (put bands first so lines lie on top).
    pub series: Vec<Series<'a>>,
    /// Vertical marks (e.g. where a theory puts a ray), drawn over the series.
    pub marks: Vec<Mark>,
    /// Width in pixels (at least 200).
    pub width: u32,
    /// Height in pixels (at least 150).
    pub height: u32,
}

impl<'a> LinePlot<'a> {
    /// An empty 800×560 figure.
    pub fn new(title: impl Into<String>, x_axis: Axis, y_axis: Axis) -> Self {
        LinePlot {
            title: title.into(),
            x_axis,
            y_axis,
            series: Vec::new(),
            marks: Vec::new(),
            width: 800,
            height: 560,
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series<'a>) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a vertical mark.
    pub fn with_mark(mut self, mark: Mark) -> Self {
        self.marks.push(mark);
        self
    }

    /// The figure as an SVG document (what [`line_plot`] writes).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        render_line_plot(self)
    }
}

/// Writes a [`LinePlot`] as SVG to `path`.
pub fn line_plot(path: impl AsRef<Path>, plot: &LinePlot<'_>) -> Result<(), PlotError> {
    let svg = render_line_plot(plot)?;
    write_atomic(path.as_ref(), &svg)
}

/// Validates and draws a line plot.
fn render_line_plot(p: &LinePlot<'_>) -> Result<String, PlotError> {
    check_size(p.width, p.height)?;
    if p.series.is_empty() {
        return Err(PlotError::NoSeries);
    }
    let mut ext = Extent::new();
    for s in &p.series {
        ext.merge(validate_series(s, p.x_axis.log, p.y_axis.log)?);
    }
    // Lines and bands fill the x range; markers get a margin so that the
    // outermost ones are not cut in half.
    let pad_x = p.series.iter().any(|s| s.kind == SeriesKind::Points);
    let (x0, x1) = axis_range(&p.x_axis, ext.x, pad_x)?;
    let (y0, y1) = axis_range(&p.y_axis, ext.y, true)?;
    let xticks = axis_ticks(p.x_axis.log, x0, x1, 7);
    let yticks = axis_ticks(p.y_axis.log, y0, y1, 6);
    let colors = series_colors(&p.series, 0);
    let mut legend = series_legend(&p.series, &colors);
    legend.extend(mark_entries(&p.marks));
    let lay = layout(&p.title, &yticks, &legend, 0.0, (p.width, p.height));
    let f = lay.frame;
    let (tx, ty) = (transform(p.x_axis.log), transform(p.y_axis.log));
    draw_figure(p.width, lay.height, &p.title, |root, sp| {
        let x = (&p.x_axis, (x0, x1), &xticks[..]);
        let y = (&p.y_axis, (y0, y1), &yticks[..]);
        let chart = xy_chart(root, &f, x, y)?;
        sp.put(root, "<g class=\"data\">")?;
        for (i, (s, &c)) in p.series.iter().zip(&colors).enumerate() {
            sp.open_group(root, "series", i, &s.name, "")?;
            draw_series_body(&chart, s, c, &tx, &ty, p.y_axis.log)?;
            crate::annotate::draw_marks(&chart, s, c, &tx, &ty)?;
            sp.close_group(root)?;
        }
        sp.close_group(root)?;
        draw_marks(root, sp, &chart, &p.marks, &tx)?;
        draw_frame(&chart)?;
        let white = Rgb(255, 255, 255);
        draw_legend(root, sp, lay.legend_at, &legend, white, lay.legend_cols)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::svg_series_names;
    use crate::testutil::{assert_well_formed, legend_texts, read_and_remove, tmp_path};

    #[test]
    fn line_plot_profile_with_prediction_and_band() {
        let x: Vec<f64> = (0..101).map(|i| -50.0 + i as f64).collect();
        let sim: Vec<f64> = x.iter().map(|&v| (-v * v / 200.0).exp() - 0.1).collect();
        let theory: Vec<f64> = x.iter().map(|&v| (-v * v / 220.0).exp() - 0.1).collect();
        let lo: Vec<f64> = sim.iter().map(|v| v - 0.05).collect();
        let hi: Vec<f64> = sim.iter().map(|v| v + 0.05).collect();
        let plot = LinePlot::new(
            "Base stress profile",
            Axis::new("x").with_unit("lattice units"),
            Axis::new("σzz").with_unit("mg"),
        )
        .with_series(Series::band("mean ± stderr", &x, &sim, &lo, &hi))
        .with_series(Series::points("single run", &x, &sim))
        .with_series(Series::line("continuum <elastic> & co", &x, &theory).dashed());
        let path = tmp_path("line");
        line_plot(&path, &plot).unwrap();
        let svg = read_and_remove(&path);
        assert_well_formed(&svg);
        let expected = ["mean ± stderr", "single run", "continuum <elastic> & co"];
        assert_eq!(svg_series_names(&svg), expected);
        assert_eq!(legend_texts(&svg), expected);
        assert!(svg.contains("lattice units"));
        assert!(svg.contains("σzz [mg]"));
        assert!(svg.contains("<polygon"), "band is shaded");
        let theory = &svg[svg.find("id=\"series-2-").unwrap()..];
        let theory = &theory[..theory.find("</g>").unwrap()];
        assert!(theory.matches("<polyline").count() > 5, "dashed series");
        // No temporary file left behind.
        let dir = path.parent().unwrap();
        let stem = path.file_name().unwrap().to_string_lossy().to_string();
        for e in std::fs::read_dir(dir).unwrap() {
            let n = e.unwrap().file_name().to_string_lossy().to_string();
            assert!(!(n.starts_with('.') && n.contains(&stem)), "temp left: {n}");
        }
    }

    #[test]
    fn log_log_error_vs_time() {
        let t: Vec<f64> = (0..20).map(|i| 10f64.powf(-3.0 + i as f64 * 0.3)).collect();
        let err: Vec<f64> = t.iter().map(|v| 0.5 / v.sqrt()).collect();
        let err2: Vec<f64> = t.iter().map(|v| 0.1 / v).collect();
        let plot = LinePlot::new(
            "Error vs wall time",
            Axis::new("wall time").with_unit("s").logarithmic(),
            Axis::new("L2 error").logarithmic(),
        )
        .with_series(Series::line("q-model", &t, &err))
        .with_series(Series::points("OSL", &t, &err2));
        let svg = render_line_plot(&plot).unwrap();
        assert_well_formed(&svg);
        assert_eq!(svg_series_names(&svg), ["q-model", "OSL"]);
        assert!(svg.contains("10⁻³") && svg.contains("10²"), "decade labels");

        let mut bad = err.clone();
        bad[3] = 0.0;
        let plot = LinePlot::new(
            "x",
            Axis::new("t").logarithmic(),
            Axis::new("e").logarithmic(),
        )
        .with_series(Series::line("bad", &t, &bad));
        assert!(matches!(
            render_line_plot(&plot),
            Err(PlotError::NonPositiveOnLogAxis { .. })
        ));
    }

    #[test]
    fn band_on_log_axis_clamps_non_positive_lower_edge() {
        let x = [1.0, 10.0, 100.0];
        let y = [1.0, 0.1, 0.01];
        let lo = [0.5, -0.1, 0.0];
        let hi = [1.5, 0.2, 0.02];
        let plot = LinePlot::new(
            "b",
            Axis::new("x").logarithmic(),
            Axis::new("y").logarithmic(),
        )
        .with_series(Series::band("band", &x, &y, &lo, &hi));
        let svg = render_line_plot(&plot).unwrap();
        assert_well_formed(&svg);
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn line_plot_svg_holds_title_labels_groups_and_legend() {
        let x = [0.0, 1.0, 2.0];
        let y = [0.0, 1.0, 4.0];
        let plot = LinePlot::new("Title <1>", Axis::new("x").with_unit("m"), Axis::new("y"))
            .with_series(Series::line("a", &x, &y));
        let svg = plot.to_svg().unwrap();
        assert_well_formed(&svg);
        assert!(svg.starts_with("<svg width=\"800\" height=\"560\""));
        assert!(svg.contains("Title &lt;1&gt;"));
        assert!(svg.contains("x [m]"));
        for tag in [
            "<g class=\"data\">",
            "<g class=\"legend\">",
            "<g class=\"series\" id=\"series-0-a\" data-name=\"a\">",
            "<g class=\"legend-entry\" data-name=\"a\">",
        ] {
            assert!(svg.contains(tag), "missing {tag}");
        }
        assert_eq!(svg, plot.to_svg().unwrap(), "deterministic");
    }

    #[test]
    fn points_outside_a_fixed_range_are_not_drawn() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let plot = LinePlot::new("p", Axis::new("x").with_range(0.5, 2.5), Axis::new("y"))
            .with_series(Series::points("p", &x, &x));
        let svg = plot.to_svg().unwrap();
        let group = &svg[svg.find("id=\"series-0-p\"").unwrap()..];
        let group = &group[..group.find("</g>").unwrap()];
        assert_eq!(group.matches("<circle").count(), 2);
        let bad = LinePlot::new("p", Axis::new("x").with_range(1.0, 1.0), Axis::new("y"))
            .with_series(Series::points("p", &x, &x));
        assert!(matches!(bad.to_svg(), Err(PlotError::InvalidParameter(_))));
        let small = LinePlot {
            width: 100,
            ..plot.clone()
        };
        assert!(matches!(
            small.to_svg(),
            Err(PlotError::InvalidParameter(_))
        ));
    }
}
