//! svgplot: small SVG figures drawn with `plotters` (SVG backend), with tagged groups.
//!
//! Three kinds of figure are produced, each written atomically (a temporary
//! file in the destination directory, then a rename):
//!
//! * [`line_plot`]: named series drawn as lines, points or shaded bands
//!   (e.g. mean ± standard error), with optional logarithmic axes (log-log
//!   plots such as error against run time are first-class);
//! * [`heatmap`]: a depth × x map of a scalar field with a colour bar and
//!   overlaid straight rays (e.g. the propagation directions of a model);
//! * [`histogram_plot`]: a normalised distribution drawn as bars, with
//!   optional theory curves.
//!
//! # How the figures are drawn
//!
//! Every figure is drawn by `plotters` into a `String` through its
//! `SVGBackend`: a `ChartBuilder` coordinate system per plot, `plotters`'
//! mesh for the axes, ticks, grid and axis titles, and `plotters` elements
//! (`PathElement`, `DashedPathElement`, `Circle`, `Polygon`, `Rectangle`,
//! `Text`) for the data, rays, legend and colour bar. What this crate adds:
//!
//! * **Ticks.** Tick positions and labels (1-2-5 steps, decades with minor
//!   ticks on log axes, labels `10⁻³` written with Unicode superscripts) are
//!   computed here (`ticks.rs`) and handed to `plotters` through a small
//!   custom coordinate type (`coord.rs`); data on a logarithmic axis are
//!   drawn in log10 space.
//! * **Clipping.** `plotters` clamps points that fall outside the plotting
//!   area onto its edge, which bends lines; lines and rays are therefore
//!   clipped here (Liang–Barsky, `clip.rs`) before they are drawn.
//! * **Tagging.** `plotters` has no SVG groups. While drawing, a one-pixel
//!   marker `<text>` is placed where a group opens or closes; after
//!   rendering, each marker element is replaced by the raw tag (`tags.rs`).
//!   Heat-map cells of one colour along a row are merged into one rectangle
//!   to keep files small.
//!
//! **Fonts.** `plotters` is built with `default-features = false` and without
//! its `ttf`/`ab_glyph` features, so it uses its built-in "naive" text
//! metrics (a width estimate per character) and needs no font files and no
//! system font library. Text is written as plain SVG `<text>` elements with
//! `font-family="sans-serif"`; any SVG viewer renders them with its own
//! fonts. Layout (margins, legend width) uses the same kind of estimate.
//!
//! # Tagging
//!
//! Every data series is wrapped in `<g class="series" id="series-N-SLUG"
//! data-name="NAME">` and every ray in `<g class="ray" id="ray-N-SLUG"
//! data-name="NAME">`, where `N` is the index in the input, `SLUG` is the
//! name reduced to `[A-Za-z0-9_-]` and `NAME` is the full (XML-escaped)
//! name. The legend repeats each name as text, inside
//! `<g class="legend-entry" data-name="NAME">`. [`svg_series_names`] and
//! [`svg_ray_names`] recover the names, in input order, from an SVG string.
//! Heat maps also carry `<g class="heatmap-cells" data-cells="NXxNZ">` and
//! `<g class="colorbar" data-colormap="viridis|diverging">`.
//!
//! # Source layout
//!
//! One file per figure (`lines.rs`, `heatmap.rs` with `rays.rs`, `colormap.rs`,
//! `colorbar.rs` and `grid.rs`, `histogram.rs`), the parts they share (`axis.rs`,
//! `ticks.rs`, `coord.rs`, `chart.rs`, `series.rs`, `legend.rs`, `clip.rs`,
//! `style.rs`), the SVG text around them (`tags.rs`, `text.rs`), input checks
//! (`validate.rs`), atomic writing (`write.rs`) and the error type (`error.rs`).
//!
//! # Example
//!
//! ```
//! use svgplot::{line_plot, svg_series_names, Axis, LinePlot, Series};
//!
//! let x = [1.0, 10.0, 100.0, 1000.0];
//! let err = [0.5, 0.16, 0.05, 0.016];
//! let plot = LinePlot::new(
//!     "Error against run time",
//!     Axis::new("wall time").with_unit("s").logarithmic(),
//!     Axis::new("L2 error").logarithmic(),
//! )
//! .with_series(Series::points("measured", &x, &err))
//! .with_series(Series::line("∝ t^(−1/2)", &x, &[0.5, 0.158, 0.05, 0.0158]).dashed());
//!
//! // As a string ...
//! let svg = plot.to_svg()?;
//! assert!(svg.starts_with("<svg") && svg.contains("10²"));
//! assert_eq!(svg_series_names(&svg), ["measured", "∝ t^(−1/2)"]);
//!
//! // ... or written atomically to a file.
//! let path = std::env::temp_dir().join(format!("svgplot-doc-{}.svg", std::process::id()));
//! line_plot(&path, &plot)?;
//! assert_eq!(std::fs::read_to_string(&path).unwrap(), svg);
//! # std::fs::remove_file(&path).unwrap();
//! # Ok::<(), svgplot::PlotError>(())
//! ```
#![deny(missing_docs)]

mod annotate;
mod axis;
mod binmap;
mod chart;
mod clip;
mod colorbar;
mod colormap;
mod coord;
mod error;
mod figure;
mod grid;
mod heatmap;
mod histogram;
mod legend;
mod lines;
mod marks;
mod rays;
mod series;
mod style;
mod tags;
mod text;
mod ticks;
mod validate;
mod write;

#[cfg(test)]
mod testutil;

pub use axis::Axis;
pub use binmap::{bin_map, BinMap, Cell, Polyline};
pub use colormap::ColorScale;
pub use error::PlotError;
pub use heatmap::{heatmap, Heatmap};
pub use histogram::{density_histogram, histogram_plot, Histogram};
pub use lines::{line_plot, LinePlot};
pub use marks::Mark;
pub use rays::Ray;
pub use series::{Series, SeriesKind};
pub use style::{Rgb, PALETTE};
pub use tags::{svg_ray_names, svg_series_names};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::tmp_path;

    #[test]
    fn empty_and_inconsistent_series_are_errors() {
        let x = [1.0, 2.0];
        let y = [1.0];
        let path = tmp_path("empty");
        let plot = LinePlot::new("e", Axis::new("x"), Axis::new("y")).with_series(Series::line(
            "nothing",
            &[],
            &[],
        ));
        match line_plot(&path, &plot) {
            Err(PlotError::EmptySeries { name }) => assert_eq!(name, "nothing"),
            other => panic!("unexpected {other:?}"),
        }
        assert!(!path.exists());
        let plot = LinePlot::new("e", Axis::new("x"), Axis::new("y"));
        assert!(matches!(line_plot(&path, &plot), Err(PlotError::NoSeries)));
        let plot = LinePlot::new("e", Axis::new("x"), Axis::new("y"))
            .with_series(Series::line("short", &x, &y));
        assert!(matches!(
            line_plot(&path, &plot),
            Err(PlotError::LengthMismatch { what: "y", .. })
        ));
        let nan = [1.0, f64::NAN];
        let plot = LinePlot::new("e", Axis::new("x"), Axis::new("y"))
            .with_series(Series::line("nan", &x, &nan));
        assert!(matches!(
            line_plot(&path, &plot),
            Err(PlotError::NonFinite { .. })
        ));
        let hist = Histogram::new("h", "empty", &[0.0], &[]);
        assert!(matches!(
            histogram_plot(&path, &hist),
            Err(PlotError::EmptySeries { .. })
        ));
        let map = Heatmap::new("m", &[], &[1.0], &[]);
        assert!(matches!(heatmap(&path, &map), Err(PlotError::EmptyGrid)));
        let map = Heatmap::new("m", &[0.0, 1.0], &[1.0], &[1.0]);
        assert!(matches!(
            heatmap(&path, &map),
            Err(PlotError::GridShape { .. })
        ));
        assert!(!path.exists());
    }
}
