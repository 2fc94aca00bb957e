//! SVG plotting for simulation output, drawn with `plotters` (SVG backend).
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
//! `Text`) for the data, rays, legend and colour bar. What this module adds:
//!
//! * **Ticks.** Tick positions and labels (1-2-5 steps, decades with minor
//!   ticks on log axes, labels `10⁻³` written with Unicode superscripts) are
//!   computed here and handed to `plotters` through a small custom
//!   coordinate type; data on a logarithmic axis are drawn in log10 space.
//! * **Clipping.** `plotters` clamps points that fall outside the plotting
//!   area onto its edge, which bends lines; lines and rays are therefore
//!   clipped here (Liang–Barsky) before they are drawn.
//! * **Tagging.** `plotters` has no SVG groups. While drawing, a one-pixel
//!   marker `<text>` is placed where a group opens or closes; after
//!   rendering, each marker element is replaced by the raw tag (see
//!   `Splices`). Heat-map cells of one colour along a row are merged into one
//!   rectangle to keep files small.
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

#![deny(missing_docs)]

use plotters::backend::SVGBackend;
use plotters::chart::{ChartBuilder, ChartContext};
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, IntoDrawingArea};
use plotters::element::{Circle, DashedPathElement, PathElement, Polygon, Rectangle, Text};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    Color, FontStyle, FontTransform, IntoFont, RGBColor, ShapeStyle, TextStyle, BLACK, WHITE,
};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Errors raised while validating plot data or writing the SVG file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The plot has no data series at all.
    #[error("the plot has no data series")]
    NoSeries,
    /// A series (or histogram, or sample set) has no points.
    #[error("series `{name}` is empty")]
    EmptySeries {
        /// Name of the offending series.
        name: String,
    },
    /// Two arrays that must have equal (or related) lengths do not.
    #[error("series `{name}`: `{what}` has {got} values, expected {expected}")]
    LengthMismatch {
        /// Name of the offending series.
        name: String,
        /// Which array has the wrong length.
        what: &'static str,
        /// Expected number of values.
        expected: usize,
        /// Actual number of values.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{what} contains a non-finite value (NaN or infinity)")]
    NonFinite {
        /// Which input holds the value.
        what: String,
    },
    /// A value that must be drawn on a logarithmic axis is zero or negative.
    #[error("{what} has the non-positive value {value} on a logarithmic axis")]
    NonPositiveOnLogAxis {
        /// Which input holds the value.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// The heat-map grid has no cells.
    #[error("the heat-map grid is empty")]
    EmptyGrid,
    /// The heat-map value array does not match the coordinate arrays.
    #[error("heat-map values have {got} entries, expected {rows} rows (z) x {cols} columns (x)")]
    GridShape {
        /// Number of depth rows (length of the z coordinates).
        rows: usize,
        /// Number of columns (length of the x coordinates).
        cols: usize,
        /// Actual number of values.
        got: usize,
    },
    /// Coordinates that must be strictly increasing are not.
    #[error("{what} must be strictly increasing")]
    NotIncreasing {
        /// Which coordinate array is at fault.
        what: String,
    },
    /// A parameter (size, range, number of bins, ...) is unusable.
    #[error("invalid plot parameter: {0}")]
    InvalidParameter(String),
    /// The drawing library reported an error while rendering.
    #[error("cannot render the plot: {0}")]
    Render(String),
    /// Writing the output file failed.
    #[error("cannot write plot to {}: {source}", path.display())]
    Io {
        /// Destination path.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb` notation.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    fn lerp(a: Rgb, b: Rgb, t: f64) -> Rgb {
        let f = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
        Rgb(f(a.0, b.0), f(a.1, b.1), f(a.2, b.2))
    }
}

/// Default series colours (the "tab10" palette), in the order they are used.
pub const PALETTE: [Rgb; 10] = [
    Rgb(0x1f, 0x77, 0xb4),
    Rgb(0xff, 0x7f, 0x0e),
    Rgb(0x2c, 0xa0, 0x2c),
    Rgb(0xd6, 0x27, 0x28),
    Rgb(0x94, 0x67, 0xbd),
    Rgb(0x8c, 0x56, 0x4b),
    Rgb(0xe3, 0x77, 0xc2),
    Rgb(0x7f, 0x7f, 0x7f),
    Rgb(0xbc, 0xbd, 0x22),
    Rgb(0x17, 0xbe, 0xcf),
];

/// Viridis, sampled at 11 equidistant points.
const VIRIDIS: [Rgb; 11] = [
    Rgb(0x44, 0x01, 0x54),
    Rgb(0x48, 0x24, 0x75),
    Rgb(0x41, 0x44, 0x87),
    Rgb(0x35, 0x5f, 0x8d),
    Rgb(0x2a, 0x78, 0x8e),
    Rgb(0x21, 0x91, 0x8c),
    Rgb(0x22, 0xa8, 0x84),
    Rgb(0x44, 0xbf, 0x70),
    Rgb(0x7a, 0xd1, 0x51),
    Rgb(0xbd, 0xdf, 0x26),
    Rgb(0xfd, 0xe7, 0x25),
];

/// Diverging blue–white–red map (ColorBrewer RdBu, reversed): negative
/// values blue, zero white, positive values red.
const DIVERGING: [Rgb; 11] = [
    Rgb(0x05, 0x30, 0x61),
    Rgb(0x21, 0x66, 0xac),
    Rgb(0x43, 0x93, 0xc3),
    Rgb(0x92, 0xc5, 0xde),
    Rgb(0xd1, 0xe5, 0xf0),
    Rgb(0xf7, 0xf7, 0xf7),
    Rgb(0xfd, 0xdb, 0xc7),
    Rgb(0xf4, 0xa5, 0x82),
    Rgb(0xd6, 0x60, 0x4d),
    Rgb(0xb2, 0x18, 0x2b),
    Rgb(0x67, 0x00, 0x1f),
];

/// Ray colours and dash patterns (cycled); rays get a dark halo so that
/// they stay visible on every colour map.
const RAY_COLORS: [Rgb; 5] = [
    Rgb(0xff, 0x00, 0xff),
    Rgb(0x00, 0xe5, 0xff),
    Rgb(0xff, 0xff, 0xff),
    Rgb(0xff, 0xa5, 0x00),
    Rgb(0x7f, 0xff, 0x00),
];
/// Dash and gap lengths of rays, pixels (cycled).
const RAY_DASHES: [(u32, u32); 4] = [(9, 9), (4, 8), (16, 8), (2, 6)];

fn sample_map(anchors: &[Rgb], t: f64) -> Rgb {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (anchors.len() - 1) as f64;
    let i = (s.floor() as usize).min(anchors.len() - 2);
    Rgb::lerp(anchors[i], anchors[i + 1], s - i as f64)
}

/// One plot axis: label, unit, scale and optional fixed range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Quantity name, e.g. `"x"` or `"σzz"`.
    pub label: String,
    /// Unit, printed as `label [unit]` when present.
    pub unit: Option<String>,
    /// Logarithmic scale (all plotted values must then be positive).
    pub log: bool,
    /// Fixed `(min, max)`; `None` fits the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis with automatic range and no unit.
    pub fn new(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            unit: None,
            log: false,
            range: None,
        }
    }

    /// Sets the unit.
    pub fn with_unit(mut self, unit: impl Into<String>) -> Self {
        self.unit = Some(unit.into());
        self
    }

    /// Makes the axis logarithmic.
    pub fn logarithmic(mut self) -> Self {
        self.log = true;
        self
    }

    /// Fixes the axis range.
    pub fn with_range(mut self, min: f64, max: f64) -> Self {
        self.range = Some((min, max));
        self
    }

    fn title(&self) -> String {
        match &self.unit {
            Some(u) if !u.is_empty() => format!("{} [{}]", self.label, u),
            _ => self.label.clone(),
        }
    }
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeriesKind<'a> {
    /// A polyline through the points.
    Line,
    /// A marker at each point.
    Points,
    /// A shaded band between `lo` and `hi` (same length as `x`) plus a line
    /// through `y`, e.g. mean ± standard error. On a logarithmic y axis,
    /// non-positive `lo` values are clamped to the bottom of the axis.
    Band {
        /// Lower edge of the band.
        lo: &'a [f64],
        /// Upper edge of the band.
        hi: &'a [f64],
    },
}

/// A named data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series<'a> {
    /// Name shown in the legend and in the SVG tag.
    pub name: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates (same length as `x`).
    pub y: &'a [f64],
    /// Drawing style.
    pub kind: SeriesKind<'a>,
    /// Colour; `None` takes the next palette colour.
    pub color: Option<Rgb>,
    /// Dashed line (for `Line` and the centre line of `Band`).
    pub dashed: bool,
}

impl<'a> Series<'a> {
    /// A line series.
    pub fn line(name: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            name: name.into(),
            x,
            y,
            kind: SeriesKind::Line,
            color: None,
            dashed: false,
        }
    }

    /// A point (marker) series.
    pub fn points(name: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            kind: SeriesKind::Points,
            ..Series::line(name, x, y)
        }
    }

    /// A band `lo..hi` around the centre line `y`.
    pub fn band(
        name: impl Into<String>,
        x: &'a [f64],
        y: &'a [f64],
        lo: &'a [f64],
        hi: &'a [f64],
    ) -> Self {
        Series {
            kind: SeriesKind::Band { lo, hi },
            ..Series::line(name, x, y)
        }
    }

    /// Sets the colour.
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// Draws the line dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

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
            width: 800,
            height: 560,
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series<'a>) -> Self {
        self.series.push(series);
        self
    }
}

/// Colour mapping of a [`Heatmap`].
///
/// Whenever the data contain negative values (tensile stress), a diverging
/// blue–white–red map symmetric about zero is used, so negative values stay
/// visible; otherwise a viridis-like sequential map. Negative values within
/// 1e-12 of the largest magnitude count as rounding noise (zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColorScale {
    /// Linear in the value. With negative values: symmetric about zero,
    /// limits ±max|v|.
    Linear,
    /// Logarithmic in the value, spanning `decades` decades below the
    /// largest magnitude (smaller magnitudes take the end colour). With
    /// negative values: signed logarithm, `sign(v)·log10(|v|/floor)`, on the
    /// diverging map (white = |v| below the floor).
    Log {
        /// Number of decades shown (> 0).
        decades: f64,
    },
}

/// A straight line overlaid on a [`Heatmap`].
///
/// A ray starts at the source `(x0, z0)` and runs downwards (increasing
/// depth) as `x = x0 + slope·(z − z0)` to the bottom of the map. A slope of
/// ±infinity (see [`Ray::horizontal`]) means a horizontal line `z = z0`
/// across the whole width of the map, or from `x0` to `x_end` when that is
/// set (see [`Ray::horizontal_to`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Ray {
    /// Name shown in the legend and in the SVG tag.
    pub name: String,
    /// Source abscissa.
    pub x0: f64,
    /// Source depth.
    pub z0: f64,
    /// dx/dz; infinite for a horizontal ray.
    pub slope: f64,
    /// For a horizontal ray: where it ends (`None`: across the whole map).
    /// Ignored for other rays.
    pub x_end: Option<f64>,
}

impl Ray {
    /// A ray from `(x0, z0)` going down with slope `dx/dz`.
    pub fn new(name: impl Into<String>, x0: f64, z0: f64, slope: f64) -> Self {
        Ray {
            name: name.into(),
            x0,
            z0,
            slope,
            x_end: None,
        }
    }

    /// A horizontal line at depth `z0` through `x0` (slope = +∞).
    pub fn horizontal(name: impl Into<String>, x0: f64, z0: f64) -> Self {
        Ray::new(name, x0, z0, f64::INFINITY)
    }

    /// A horizontal line at depth `z0` from `x0` to `x_end` only (e.g. a row
    /// force passed from a loaded grain to one end of its row).
    pub fn horizontal_to(name: impl Into<String>, x0: f64, z0: f64, x_end: f64) -> Self {
        Ray {
            x_end: Some(x_end),
            ..Ray::horizontal(name, x0, z0)
        }
    }

    /// Whether the ray is horizontal.
    pub fn is_horizontal(&self) -> bool {
        self.slope.is_infinite()
    }
}

/// A depth × x map of a scalar field.
///
/// `values` is row-major with one row per depth: the value at `(x[i], z[k])`
/// is `values[k * x.len() + i]`. Coordinates are cell centres and must be
/// strictly increasing; depth increases downwards on the figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap<'a> {
    /// Figure title.
    pub title: String,
    /// Horizontal axis (label/unit; `range` and `log` are ignored).
    pub x_axis: Axis,
    /// Depth axis (label/unit; `range` and `log` are ignored).
    pub z_axis: Axis,
    /// Colour-bar label, e.g. `"σzz [mg]"`.
    pub value_label: String,
    /// Cell-centre abscissae (columns).
    pub x: &'a [f64],
    /// Cell-centre depths (rows).
    pub z: &'a [f64],
    /// Values, `z.len()` rows of `x.len()` columns.
    pub values: &'a [f64],
    /// Colour mapping.
    pub scale: ColorScale,
    /// Fixed value range for [`ColorScale::Linear`] (`None`: data range).
    pub value_range: Option<(f64, f64)>,
    /// Rays overlaid as dashed lines.
    pub rays: Vec<Ray>,
    /// Grids larger than this many cells per side are block-averaged down.
    pub max_cells: usize,
    /// Width in pixels (at least 200).
    pub width: u32,
    /// Height in pixels (at least 150).
    pub height: u32,
}

impl<'a> Heatmap<'a> {
    /// A 900×600 linear-scale map without rays, downsampled to ≤ 400×400.
    pub fn new(title: impl Into<String>, x: &'a [f64], z: &'a [f64], values: &'a [f64]) -> Self {
        Heatmap {
            title: title.into(),
            x_axis: Axis::new("x"),
            z_axis: Axis::new("depth z"),
            value_label: String::from("value"),
            x,
            z,
            values,
            scale: ColorScale::Linear,
            value_range: None,
            rays: Vec::new(),
            max_cells: 400,
            width: 900,
            height: 600,
        }
    }

    /// Adds a ray.
    pub fn with_ray(mut self, ray: Ray) -> Self {
        self.rays.push(ray);
        self
    }
}

/// A normalised distribution drawn as bars, with optional theory curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram<'a> {
    /// Figure title.
    pub title: String,
    /// Horizontal axis (the variable `v`).
    pub x_axis: Axis,
    /// Vertical axis (the density `P(v)`); may be logarithmic.
    pub y_axis: Axis,
    /// Name of the bar series.
    pub name: String,
    /// Bin edges, strictly increasing, `density.len() + 1` values.
    pub bin_edges: &'a [f64],
    /// Density in each bin (non-negative).
    pub density: &'a [f64],
    /// Bar colour; `None` for the first palette colour.
    pub color: Option<Rgb>,
    /// Curves overlaid on the bars (e.g. a theoretical P(v)).
    pub theory: Vec<Series<'a>>,
    /// Width in pixels (at least 200).
    pub width: u32,
    /// Height in pixels (at least 150).
    pub height: u32,
}

impl<'a> Histogram<'a> {
    /// An 800×560 histogram without theory curves.
    pub fn new(
        title: impl Into<String>,
        name: impl Into<String>,
        bin_edges: &'a [f64],
        density: &'a [f64],
    ) -> Self {
        Histogram {
            title: title.into(),
            x_axis: Axis::new("v"),
            y_axis: Axis::new("P(v)"),
            name: name.into(),
            bin_edges,
            density,
            color: None,
            theory: Vec::new(),
            width: 800,
            height: 560,
        }
    }

    /// Adds a theory curve.
    pub fn with_theory(mut self, series: Series<'a>) -> Self {
        self.theory.push(series);
        self
    }
}

/// Bins `samples` into `bins` equal bins over `range` (default: the sample
/// range) and normalises to a probability density (∫P dv = 1 over the
/// counted samples). Samples outside `range` are ignored.
///
/// Returns `(bin_edges, density)`, ready for [`Histogram`].
pub fn density_histogram(
    samples: &[f64],
    bins: usize,
    range: Option<(f64, f64)>,
) -> Result<(Vec<f64>, Vec<f64>), PlotError> {
    if samples.is_empty() {
        return Err(PlotError::EmptySeries {
            name: "samples".into(),
        });
    }
    if bins == 0 {
        return Err(PlotError::InvalidParameter("bins must be > 0".into()));
    }
    check_finite("samples", samples)?;
    let (mut lo, mut hi) = match range {
        Some((a, b)) => {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return Err(PlotError::InvalidParameter(format!(
                    "histogram range ({a}, {b}) must be finite with min < max"
                )));
            }
            (a, b)
        }
        None => min_max(samples),
    };
    if lo == hi {
        lo -= 0.5;
        hi += 0.5;
    }
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u64; bins];
    let mut total = 0u64;
    for &s in samples {
        if s < lo || s > hi {
            continue;
        }
        let i = (((s - lo) / width) as usize).min(bins - 1);
        counts[i] += 1;
        total += 1;
    }
    let edges: Vec<f64> = (0..=bins).map(|i| lo + width * i as f64).collect();
    let norm = if total > 0 {
        1.0 / (total as f64 * width)
    } else {
        0.0
    };
    let density = counts.iter().map(|&c| c as f64 * norm).collect();
    Ok((edges, density))
}

/// Names of all series (`<g class="series" data-name=...>`) in an SVG
/// produced by this module, in document (= input) order.
pub fn svg_series_names(svg: &str) -> Vec<String> {
    tagged_names(svg, "series")
}

/// Names of all rays (`<g class="ray" data-name=...>`) in a heat-map SVG
/// produced by this module, in input order.
pub fn svg_ray_names(svg: &str) -> Vec<String> {
    tagged_names(svg, "ray")
}

fn tagged_names(svg: &str, class: &str) -> Vec<String> {
    let needle = format!("<g class=\"{class}\"");
    let mut names = Vec::new();
    let mut rest = svg;
    while let Some(pos) = rest.find(&needle) {
        rest = &rest[pos + needle.len()..];
        let tag_end = rest.find('>').unwrap_or(rest.len());
        let tag = &rest[..tag_end];
        if let Some(a) = tag.find("data-name=\"") {
            let value = &tag[a + 11..];
            if let Some(b) = value.find('"') {
                names.push(xml_unescape(&value[..b]));
            }
        }
    }
    names
}

/// Writes a [`LinePlot`] as SVG to `path`.
pub fn line_plot(path: impl AsRef<Path>, plot: &LinePlot<'_>) -> Result<(), PlotError> {
    let svg = render_line_plot(plot)?;
    write_atomic(path.as_ref(), &svg)
}

/// Writes a [`Heatmap`] as SVG to `path`.
pub fn heatmap(path: impl AsRef<Path>, map: &Heatmap<'_>) -> Result<(), PlotError> {
    let svg = render_heatmap(map)?;
    write_atomic(path.as_ref(), &svg)
}

/// Writes a [`Histogram`] as SVG to `path`.
pub fn histogram_plot(path: impl AsRef<Path>, hist: &Histogram<'_>) -> Result<(), PlotError> {
    let svg = render_histogram(hist)?;
    write_atomic(path.as_ref(), &svg)
}

// ---------------------------------------------------------------------------
// Validation helpers

fn check_finite(what: &str, v: &[f64]) -> Result<(), PlotError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PlotError::NonFinite { what: what.into() })
    }
}

fn check_positive(what: &str, v: &[f64]) -> Result<(), PlotError> {
    match v.iter().find(|&&x| x <= 0.0) {
        Some(&value) => Err(PlotError::NonPositiveOnLogAxis {
            what: what.into(),
            value,
        }),
        None => Ok(()),
    }
}

fn check_increasing(what: &str, v: &[f64]) -> Result<(), PlotError> {
    if v.windows(2).all(|w| w[0] < w[1]) {
        Ok(())
    } else {
        Err(PlotError::NotIncreasing { what: what.into() })
    }
}

fn check_size(width: u32, height: u32) -> Result<(), PlotError> {
    if width < 200 || height < 150 || width > 20_000 || height > 20_000 {
        return Err(PlotError::InvalidParameter(format!(
            "figure size {width}x{height} must be within 200x150 .. 20000x20000"
        )));
    }
    Ok(())
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// Validates a series against the axes; returns the (x, y) data extents,
/// counting only values drawable on the axes.
fn validate_series(s: &Series<'_>, log_x: bool, log_y: bool) -> Result<Extent, PlotError> {
    let name = &s.name;
    if s.x.is_empty() {
        return Err(PlotError::EmptySeries { name: name.clone() });
    }
    let n = s.x.len();
    let len_check = |what: &'static str, got: usize| {
        if got == n {
            Ok(())
        } else {
            Err(PlotError::LengthMismatch {
                name: name.clone(),
                what,
                expected: n,
                got,
            })
        }
    };
    len_check("y", s.y.len())?;
    check_finite(&format!("series `{name}` x"), s.x)?;
    check_finite(&format!("series `{name}` y"), s.y)?;
    if log_x {
        check_positive(&format!("series `{name}` x"), s.x)?;
    }
    if log_y {
        check_positive(&format!("series `{name}` y"), s.y)?;
    }
    let mut ext = Extent::new();
    ext.add_x(s.x);
    ext.add_y(s.y);
    if let SeriesKind::Band { lo, hi } = s.kind {
        len_check("lo", lo.len())?;
        len_check("hi", hi.len())?;
        check_finite(&format!("series `{name}` lo"), lo)?;
        check_finite(&format!("series `{name}` hi"), hi)?;
        if log_y {
            check_positive(&format!("series `{name}` hi"), hi)?;
            ext.add_y_positive(lo);
        } else {
            ext.add_y(lo);
        }
        ext.add_y(hi);
    }
    Ok(ext)
}

#[derive(Debug, Clone, Copy)]
struct Extent {
    x: (f64, f64),
    y: (f64, f64),
}

impl Extent {
    fn new() -> Self {
        Extent {
            x: (f64::INFINITY, f64::NEG_INFINITY),
            y: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }
    fn add_x(&mut self, v: &[f64]) {
        let (a, b) = min_max(v);
        self.x = (self.x.0.min(a), self.x.1.max(b));
    }
    fn add_y(&mut self, v: &[f64]) {
        let (a, b) = min_max(v);
        self.y = (self.y.0.min(a), self.y.1.max(b));
    }
    fn add_y_positive(&mut self, v: &[f64]) {
        for &x in v.iter().filter(|&&x| x > 0.0) {
            self.y = (self.y.0.min(x), self.y.1.max(x));
        }
    }
    fn merge(&mut self, o: Extent) {
        self.x = (self.x.0.min(o.x.0), self.x.1.max(o.x.1));
        self.y = (self.y.0.min(o.y.0), self.y.1.max(o.y.1));
    }
}

/// Final axis range: the fixed range if given, else the data range,
/// widened when degenerate and padded by 5 % when `pad`.
fn axis_range(axis: &Axis, data: (f64, f64), pad: bool) -> Result<(f64, f64), PlotError> {
    if let Some((a, b)) = axis.range {
        if !(a.is_finite() && b.is_finite() && a < b) || (axis.log && a <= 0.0) {
            return Err(PlotError::InvalidParameter(format!(
                "range ({a}, {b}) of axis `{}` must be finite, increasing{}",
                axis.label,
                if axis.log { " and positive" } else { "" }
            )));
        }
        return Ok((a, b));
    }
    let (mut lo, mut hi) = data;
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(PlotError::InvalidParameter(format!(
            "axis `{}` has no drawable data",
            axis.label
        )));
    }
    if axis.log {
        let (mut a, mut b) = (lo.log10(), hi.log10());
        if b - a < 1e-12 {
            a -= 0.5;
            b += 0.5;
        } else if pad {
            let p = 0.05 * (b - a);
            a -= p;
            b += p;
        }
        Ok((10f64.powf(a), 10f64.powf(b)))
    } else {
        if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
            let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            lo -= d;
            hi += d;
        } else if pad {
            let p = 0.05 * (hi - lo);
            lo -= p;
            hi += p;
        }
        Ok((lo, hi))
    }
}

// ---------------------------------------------------------------------------
// Scales and ticks

#[derive(Debug, Clone, PartialEq)]
enum Label {
    Plain(String),
    Pow10(i32),
}

impl Label {
    /// The label as text; powers of ten with Unicode superscripts (`10⁻³`).
    fn text(&self) -> String {
        match self {
            Label::Plain(s) => s.clone(),
            Label::Pow10(k) => {
                let sup: String = k
                    .to_string()
                    .chars()
                    .map(|c| match c {
                        '-' => '⁻',
                        '0' => '⁰',
                        '1' => '¹',
                        '2' => '²',
                        '3' => '³',
                        '4' => '⁴',
                        '5' => '⁵',
                        '6' => '⁶',
                        '7' => '⁷',
                        '8' => '⁸',
                        _ => '⁹',
                    })
                    .collect();
                format!("10{sup}")
            }
        }
    }

    fn chars(&self) -> usize {
        match self {
            Label::Plain(s) => s.chars().count(),
            Label::Pow10(k) => 2 + k.to_string().len(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Tick {
    value: f64,
    label: Option<Label>,
}

fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn fmt_tick(v: f64, step: f64) -> String {
    let step_exp = step.log10().floor();
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    if !(1e-4..1e5).contains(&step) {
        if v == 0.0 {
            return "0".into();
        }
        let e = v.abs().log10().floor();
        let prec = (e - step_exp).clamp(0.0, 4.0) as usize;
        format!("{v:.prec$e}")
    } else {
        let decimals = (-step_exp).max(0.0) as usize;
        format!("{v:.decimals$}")
    }
}

fn linear_ticks(lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    let step = nice_step((hi - lo) / target.max(1) as f64);
    if !(step.is_finite() && step > 0.0) {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|i| {
            let v = i as f64 * step;
            Tick {
                value: v,
                label: Some(Label::Plain(fmt_tick(v, step))),
            }
        })
        .collect()
}

fn log_ticks(lo: f64, hi: f64) -> Vec<Tick> {
    let (a, b) = (lo.log10(), hi.log10());
    let kmin = (a - 1e-9).ceil() as i32;
    let kmax = (b + 1e-9).floor() as i32;
    let in_range = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let mut ticks = Vec::new();
    if kmax - kmin >= 1 {
        let count = (kmax - kmin + 1) as usize;
        let stride = count.div_ceil(8).max(1) as i32;
        for k in (kmin - 1)..=kmax {
            let v = 10f64.powi(k);
            if in_range(v) {
                let labelled = (k - kmin).rem_euclid(stride) == 0;
                ticks.push(Tick {
                    value: v,
                    label: labelled.then_some(Label::Pow10(k)),
                });
            }
            if b - a <= 12.0 {
                for m in 2..=9 {
                    let w = m as f64 * v;
                    if in_range(w) {
                        ticks.push(Tick {
                            value: w,
                            label: None,
                        });
                    }
                }
            }
        }
        return ticks;
    }
    // Less than two decades: label 1, 2, 5 × 10^k.
    for k in (kmin - 1)..=(kmax + 1) {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if in_range(v) {
                ticks.push(Tick {
                    value: v,
                    label: Some(Label::Plain(fmt_sig(v))),
                });
            }
        }
    }
    if ticks.len() < 3 {
        // Very narrow range: linear ticks placed on the log scale.
        ticks = linear_ticks(lo, hi, 4)
            .into_iter()
            .filter(|t| t.value > 0.0)
            .collect();
    }
    ticks
}

fn fmt_sig(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        let s = format!("{v:.2e}");
        // Trim trailing zeros of the mantissa.
        if let Some((m, e)) = s.split_once('e') {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            return format!("{m}e{e}");
        }
        s
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

fn axis_ticks(log: bool, lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    if log {
        log_ticks(lo, hi)
    } else {
        linear_ticks(lo, hi, target)
    }
}

fn max_label_chars(ticks: &[Tick]) -> usize {
    ticks
        .iter()
        .filter_map(|t| t.label.as_ref().map(Label::chars))
        .max()
        .unwrap_or(1)
}

// ---------------------------------------------------------------------------
// Drawing with plotters

/// Tick-label font size, SVG pixels.
const FONT_TICK: f64 = 12.0;
/// Axis-title font size, SVG pixels.
const FONT_LABEL: f64 = 14.0;
/// Figure-title font size, SVG pixels.
const FONT_TITLE: f64 = 17.0;
/// Legend font size, SVG pixels.
const FONT_LEGEND: f64 = 13.0;

/// Rough text width for layout (sans-serif averages ~0.6 em per glyph).
fn text_width(chars: usize, size: f64) -> f64 {
    chars as f64 * size * 0.6
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Characters not allowed in XML 1.0.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Text as plotters' SVG backend writes it: XML-escaped, control characters
/// (which XML 1.0 forbids) replaced by spaces before plotters sees them.
fn plain_text(s: &str) -> String {
    s.chars()
        .map(|c| if (c as u32) < 0x20 { ' ' } else { c })
        .collect()
}

fn slug(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() {
        "unnamed".into()
    } else {
        out
    }
}

type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<TickAxis, TickAxis>>;

fn render_err(e: impl std::fmt::Display) -> PlotError {
    PlotError::Render(e.to_string())
}

fn color(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A plotters text style of `px` SVG pixels (plotters' SVG backend writes
/// `font-size = size / 1.24`).
fn font(px: f64) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", px * 1.24).into_font())
}

fn px(v: f64) -> i32 {
    v.round().clamp(-1e6, 1e6) as i32
}

/// Marker text that [`Splices::apply`] replaces by raw SVG.
const MARK: &str = "@@forcelattice-splice@@";

/// Raw SVG snippets (group tags, attributes) spliced into plotters' output.
///
/// plotters has no notion of SVG groups. Each snippet is represented while
/// drawing by a one-pixel marker `<text>` element at its place in the
/// document; after rendering, [`Splices::apply`] replaces every marker
/// element by its snippet.
#[derive(Default)]
struct Splices(Vec<String>);

impl Splices {
    fn put(&mut self, area: &Area<'_>, raw: impl Into<String>) -> Result<(), PlotError> {
        let marker = format!("{MARK}{}{MARK}", self.0.len());
        self.0.push(raw.into());
        area.draw(&Text::new(marker, (0, 0), font(1.0)))
            .map_err(render_err)
    }

    fn open_group(
        &mut self,
        area: &Area<'_>,
        class: &str,
        index: usize,
        name: &str,
        extra: &str,
    ) -> Result<(), PlotError> {
        self.put(
            area,
            format!(
                "<g class=\"{class}\" id=\"{class}-{index}-{}\" data-name=\"{}\"{extra}>",
                slug(name),
                xml_escape(name)
            ),
        )
    }

    fn close_group(&mut self, area: &Area<'_>) -> Result<(), PlotError> {
        self.put(area, "</g>")
    }

    fn apply(&self, svg: &str) -> Result<String, PlotError> {
        let mut out = String::with_capacity(svg.len());
        let mut rest = svg;
        for (i, raw) in self.0.iter().enumerate() {
            let needle = format!(">\n{MARK}{i}{MARK}\n</text>\n");
            let lost = || PlotError::Render(format!("SVG marker {i} not found"));
            let pos = rest.find(&needle).ok_or_else(lost)?;
            let start = rest[..pos].rfind("<text").ok_or_else(lost)?;
            out.push_str(&rest[..start]);
            out.push_str(raw);
            out.push('\n');
            rest = &rest[pos + needle.len()..];
        }
        out.push_str(rest);
        Ok(out)
    }
}

/// A plotters coordinate: linear over already transformed values (log10 for
/// a logarithmic axis), with explicit ticks and labels.
#[derive(Debug, Clone)]
struct TickAxis {
    lo: f64,
    hi: f64,
    /// Maps `lo` to the far end (depth increasing downwards).
    reversed: bool,
    /// Labelled ticks: position, label.
    major: Vec<(f64, String)>,
    /// Unlabelled ticks (light grid lines).
    minor: Vec<f64>,
}

impl TickAxis {
    fn new(lo: f64, hi: f64, ticks: &[Tick], t: impl Fn(f64) -> f64, reversed: bool) -> Self {
        let eps = 1e-9 * (hi - lo).abs();
        let inside = |v: f64| v >= lo - eps && v <= hi + eps;
        let mut major = Vec::new();
        let mut minor = Vec::new();
        for tk in ticks {
            let v = t(tk.value);
            if !inside(v) {
                continue;
            }
            match &tk.label {
                Some(l) => major.push((v, l.text())),
                None => minor.push(v),
            }
        }
        TickAxis {
            lo,
            hi,
            reversed,
            major,
            minor,
        }
    }
}

impl Ranged for TickAxis {
    type ValueType = f64;
    type FormatOption = NoDefaultFormatting;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let mut f = (v - self.lo) / (self.hi - self.lo);
        if self.reversed {
            f = 1.0 - f;
        }
        let p = limit.0 as f64 + f * (limit.1 - limit.0) as f64;
        if p.is_nan() {
            limit.0
        } else {
            px(p)
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.iter().map(|m| m.0).collect()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for TickAxis {
    fn format_ext(&self, v: &f64) -> String {
        self.major
            .iter()
            .min_by(|a, b| (a.0 - v).abs().total_cmp(&(b.0 - v).abs()))
            .map(|m| m.1.clone())
            .unwrap_or_default()
    }
}

/// Plot area in pixels.
#[derive(Debug, Clone, Copy)]
struct Frame {
    left: f64,
    top: f64,
    right: f64,
    bottom: f64,
}

/// Builds a chart whose plotting area is exactly `f` inside `root`.
fn chart_in<'a, 'b>(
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
fn draw_mesh(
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
fn draw_frame(chart: &Chart<'_, '_>) -> Result<(), PlotError> {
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

fn draw_title(root: &Area<'_>, width: u32, title: &str) -> Result<(), PlotError> {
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

fn left_margin(yticks: &[Tick]) -> f64 {
    14.0 + text_width(max_label_chars(yticks), FONT_TICK) + 6.0 + FONT_LABEL + 10.0
}

const BOTTOM_MARGIN: f64 = 12.0 + FONT_TICK + 10.0 + FONT_LABEL + 14.0;
const TOP_MARGIN: f64 = 48.0;

#[derive(Debug, Clone)]
enum Sample {
    Line { color: Rgb, dashed: bool },
    Points { color: Rgb },
    Band { color: Rgb, dashed: bool },
    Bar { color: Rgb },
    Ray { color: Rgb, dash: (u32, u32) },
}

const LEGEND_ROW: f64 = 20.0;
/// Dash and gap of dashed series, pixels.
const SERIES_DASH: (u32, u32) = (7, 4);

fn legend_width(entries: &[(String, Sample)]) -> f64 {
    let chars = entries
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0);
    10.0 + 28.0 + 8.0 + text_width(chars, FONT_LEGEND) + 10.0
}

/// A pixel-space line, solid or dashed, on the root area.
fn pixel_line(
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

fn draw_legend(
    root: &Area<'_>,
    sp: &mut Splices,
    x: f64,
    y: f64,
    entries: &[(String, Sample)],
    bg: Rgb,
) -> Result<(), PlotError> {
    if entries.is_empty() {
        return Ok(());
    }
    let w = legend_width(entries);
    let h = 8.0 + LEGEND_ROW * entries.len() as f64;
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
        let cy = px(y + 4.0 + LEGEND_ROW * (i as f64 + 0.5));
        let (sx0, sx1) = (px(x + 10.0), px(x + 38.0));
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

/// A ray in pixel coordinates: a dark dashed halo under the coloured dashes
/// keeps it visible on light and dark cells alike; the gaps show the data.
fn draw_ray_line(
    root: &Area<'_>,
    a: (i32, i32),
    b: (i32, i32),
    c: Rgb,
    dash: (u32, u32),
) -> Result<(), PlotError> {
    pixel_line(root, a, b, BLACK.mix(0.7).stroke_width(4), Some(dash))?;
    pixel_line(root, a, b, color(c).stroke_width(2), Some(dash))
}

/// Splits a polyline into the runs that lie inside the rectangle
/// `(xmin, xmax, ymin, ymax)`, clipping the segments that cross its edge.
fn clip_polyline(pts: &[(f64, f64)], r: (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let flush = |cur: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if cur.len() >= 2 {
            runs.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some([ax, ay, bx, by]) => {
                if cur.last() != Some(&(ax, ay)) {
                    flush(&mut cur, &mut runs);
                    cur.push((ax, ay));
                }
                cur.push((bx, by));
                if (bx, by) != w[1] {
                    flush(&mut cur, &mut runs);
                }
            }
            None => flush(&mut cur, &mut runs),
        }
    }
    flush(&mut cur, &mut runs);
    runs
}

/// A data-space polyline (already transformed), clipped to the chart.
fn chart_polyline(
    chart: &Chart<'_, '_>,
    pts: &[(f64, f64)],
    style: ShapeStyle,
    dash: Option<(u32, u32)>,
) -> Result<(), PlotError> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let area = chart.plotting_area();
    for run in clip_polyline(pts, (xr.start, xr.end, yr.start, yr.end)) {
        match dash {
            Some((d, g)) => area.draw(&DashedPathElement::new(run, d as i32, g as i32, style)),
            None => area.draw(&PathElement::new(run, style)),
        }
        .map_err(render_err)?;
    }
    Ok(())
}

/// Draws one series (without its group tags) in transformed coordinates.
fn draw_series_body(
    chart: &Chart<'_, '_>,
    s: &Series<'_>,
    c: Rgb,
    tx: &dyn Fn(f64) -> f64,
    ty: &dyn Fn(f64) -> f64,
    log_y: bool,
) -> Result<(), PlotError> {
    let dash = s.dashed.then_some(SERIES_DASH);
    let pts: Vec<(f64, f64)> = s.x.iter().zip(s.y).map(|(&a, &b)| (tx(a), ty(b))).collect();
    let style = color(c).stroke_width(2);
    match s.kind {
        SeriesKind::Line => chart_polyline(chart, &pts, style, dash),
        SeriesKind::Points => {
            let (xr, yr) = (chart.x_range(), chart.y_range());
            let inside = |p: &&(f64, f64)| {
                p.0 >= xr.start && p.0 <= xr.end && p.1 >= yr.start && p.1 <= yr.end
            };
            let area = chart.plotting_area();
            for &p in pts.iter().filter(inside) {
                area.draw(&Circle::new(p, 3, color(c).filled()))
                    .map_err(render_err)?;
            }
            Ok(())
        }
        SeriesKind::Band { lo, hi } => {
            // Non-positive lower edges sit on the bottom of a log axis.
            let bottom = chart.y_range().start;
            let mut poly: Vec<(f64, f64)> =
                s.x.iter().zip(hi).map(|(&a, &b)| (tx(a), ty(b))).collect();
            poly.extend(
                s.x.iter()
                    .zip(lo)
                    .rev()
                    .map(|(&a, &b)| (tx(a), if log_y && b <= 0.0 { bottom } else { ty(b) })),
            );
            chart
                .plotting_area()
                .draw(&Polygon::new(poly, color(c).mix(0.25).filled()))
                .map_err(render_err)?;
            chart_polyline(chart, &pts, style, dash)
        }
    }
}

fn series_sample(s: &Series<'_>, color: Rgb) -> Sample {
    match s.kind {
        SeriesKind::Line => Sample::Line {
            color,
            dashed: s.dashed,
        },
        SeriesKind::Points => Sample::Points { color },
        SeriesKind::Band { .. } => Sample::Band {
            color,
            dashed: s.dashed,
        },
    }
}

fn transform(log: bool) -> impl Fn(f64) -> f64 {
    move |v: f64| if log { v.log10() } else { v }
}

// ---------------------------------------------------------------------------
// Line plot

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

    let colors: Vec<Rgb> = p
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| s.color.unwrap_or(PALETTE[i % PALETTE.len()]))
        .collect();
    let legend: Vec<(String, Sample)> = p
        .series
        .iter()
        .zip(&colors)
        .map(|(s, &c)| (s.name.clone(), series_sample(s, c)))
        .collect();

    let (w, h) = (p.width as f64, p.height as f64);
    let lw = legend_width(&legend);
    let f = Frame {
        left: left_margin(&yticks),
        top: TOP_MARGIN,
        right: (w - 15.0 - lw - 15.0).max(left_margin(&yticks) + 60.0),
        bottom: h - BOTTOM_MARGIN,
    };
    let (tx, ty) = (transform(p.x_axis.log), transform(p.y_axis.log));
    let mut buf = String::new();
    let mut sp = Splices::default();
    {
        let root = SVGBackend::with_string(&mut buf, (p.width, p.height)).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        draw_title(&root, p.width, &p.title)?;
        let mut chart = chart_in(
            &root,
            &f,
            TickAxis::new(tx(x0), tx(x1), &xticks, &tx, false),
            TickAxis::new(ty(y0), ty(y1), &yticks, &ty, false),
        )?;
        draw_mesh(&mut chart, &p.x_axis.title(), &p.y_axis.title(), true)?;
        sp.put(&root, "<g class=\"data\">")?;
        for (i, (s, &c)) in p.series.iter().zip(&colors).enumerate() {
            sp.open_group(&root, "series", i, &s.name, "")?;
            draw_series_body(&chart, s, c, &tx, &ty, p.y_axis.log)?;
            sp.close_group(&root)?;
        }
        sp.close_group(&root)?;
        draw_frame(&chart)?;
        draw_legend(
            &root,
            &mut sp,
            f.right + 15.0,
            f.top,
            &legend,
            Rgb(255, 255, 255),
        )?;
        root.present().map_err(render_err)?;
    }
    sp.apply(&buf)
}

// ---------------------------------------------------------------------------
// Heat map

fn cell_edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - (c[1] - c[0]) / 2.0);
    e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
    e
}

/// Block-averaged grid.
struct Grid {
    nx: usize,
    nz: usize,
    /// Column edges, `nx + 1`.
    ex: Vec<f64>,
    /// Row edges, `nz + 1`.
    ez: Vec<f64>,
    values: Vec<f64>,
}

fn block_factor(n: usize, max: usize) -> usize {
    n.div_ceil(max).max(1)
}

fn downsample(x: &[f64], z: &[f64], values: &[f64], max_cells: usize) -> Grid {
    let (nx, nz) = (x.len(), z.len());
    let (ex_full, ez_full) = (cell_edges(x), cell_edges(z));
    let (fx, fz) = (block_factor(nx, max_cells), block_factor(nz, max_cells));
    if fx == 1 && fz == 1 {
        return Grid {
            nx,
            nz,
            ex: ex_full,
            ez: ez_full,
            values: values.to_vec(),
        };
    }
    let (mx, mz) = (nx.div_ceil(fx), nz.div_ceil(fz));
    let mut sum = vec![0.0f64; mx * mz];
    let mut count = vec![0u32; mx * mz];
    for (k, row) in values.chunks_exact(nx).enumerate() {
        let base = (k / fz) * mx;
        for (i, &v) in row.iter().enumerate() {
            sum[base + i / fx] += v;
            count[base + i / fx] += 1;
        }
    }
    for (s, &c) in sum.iter_mut().zip(&count) {
        *s /= c as f64;
    }
    let ex = (0..=mx).map(|i| ex_full[(i * fx).min(nx)]).collect();
    let ez = (0..=mz).map(|k| ez_full[(k * fz).min(nz)]).collect();
    Grid {
        nx: mx,
        nz: mz,
        ex,
        ez,
        values: sum,
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Transform {
    Linear { lo: f64, hi: f64 },
    Log { lo: f64, hi: f64 },
    SymLog { floor: f64, max: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct ColorMapping {
    transform: Transform,
    diverging: bool,
}

impl ColorMapping {
    fn build(
        scale: ColorScale,
        range: Option<(f64, f64)>,
        values: &[f64],
    ) -> Result<Self, PlotError> {
        let (vmin, vmax) = min_max(values);
        let maxabs = vmin.abs().max(vmax.abs());
        // Negative values within rounding (1e-12 of the largest magnitude) of zero are noise,
        // not tensile stress: they do not switch to the diverging map.
        let tensile = vmin < -1e-12 * maxabs;
        match scale {
            ColorScale::Linear => {
                let (mut lo, mut hi) = match range {
                    Some((a, b)) => {
                        if !(a.is_finite() && b.is_finite() && a < b) {
                            return Err(PlotError::InvalidParameter(format!(
                                "value range ({a}, {b}) must be finite with min < max"
                            )));
                        }
                        (a, b)
                    }
                    None => (if tensile { vmin } else { vmin.max(0.0) }, vmax),
                };
                if lo < 0.0 {
                    let m = lo.abs().max(hi.abs());
                    return Ok(ColorMapping {
                        transform: Transform::Linear { lo: -m, hi: m },
                        diverging: true,
                    });
                }
                if hi - lo <= 1e-12 * hi.abs() {
                    let d = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
                    lo = (lo - d).max(0.0);
                    hi += d;
                }
                Ok(ColorMapping {
                    transform: Transform::Linear { lo, hi },
                    diverging: false,
                })
            }
            ColorScale::Log { decades } => {
                if !(decades.is_finite() && decades > 0.0) {
                    return Err(PlotError::InvalidParameter(format!(
                        "log colour scale needs decades > 0, got {decades}"
                    )));
                }
                if maxabs == 0.0 {
                    return Ok(ColorMapping {
                        transform: Transform::Log { lo: 0.1, hi: 1.0 },
                        diverging: false,
                    });
                }
                let min_nonzero = values
                    .iter()
                    .map(|v| v.abs())
                    .filter(|&v| v > 0.0)
                    .fold(f64::INFINITY, f64::min);
                let mut floor = (maxabs * 10f64.powf(-decades)).max(min_nonzero);
                if floor >= maxabs {
                    floor = maxabs / 10.0;
                }
                if tensile {
                    Ok(ColorMapping {
                        transform: Transform::SymLog { floor, max: maxabs },
                        diverging: true,
                    })
                } else {
                    Ok(ColorMapping {
                        transform: Transform::Log {
                            lo: floor,
                            hi: maxabs,
                        },
                        diverging: false,
                    })
                }
            }
        }
    }

    /// Position in the colour map, 0..=1.
    fn t(&self, v: f64) -> f64 {
        let t = match self.transform {
            Transform::Linear { lo, hi } => (v - lo) / (hi - lo),
            Transform::Log { lo, hi } => {
                if v <= lo {
                    0.0
                } else {
                    (v / lo).log10() / (hi / lo).log10()
                }
            }
            Transform::SymLog { floor, max } => {
                let d = (max / floor).log10();
                let u = if v.abs() <= floor {
                    0.0
                } else {
                    v.signum() * ((v.abs() / floor).log10() / d).min(1.0)
                };
                (u + 1.0) / 2.0
            }
        };
        t.clamp(0.0, 1.0)
    }

    fn anchors(&self) -> &'static [Rgb] {
        if self.diverging {
            &DIVERGING
        } else {
            &VIRIDIS
        }
    }

    fn ticks(&self) -> Vec<Tick> {
        match self.transform {
            Transform::Linear { lo, hi } => linear_ticks(lo, hi, 6),
            Transform::Log { lo, hi } => log_ticks(lo, hi),
            Transform::SymLog { floor, max } => {
                let kmin = (floor.log10() - 1e-9).ceil() as i32;
                let kmax = (max.log10() + 1e-9).floor() as i32;
                let count = (kmax - kmin + 1).max(0) as usize;
                let stride = count.div_ceil(4).max(1) as i32;
                let mut ticks = vec![Tick {
                    value: 0.0,
                    label: Some(Label::Plain("0".into())),
                }];
                let mut k = kmax;
                while k >= kmin {
                    let v = 10f64.powi(k);
                    ticks.push(Tick {
                        value: v,
                        label: Some(Label::Plain(fmt_sig(v))),
                    });
                    ticks.push(Tick {
                        value: -v,
                        label: Some(Label::Plain(fmt_sig(-v))),
                    });
                    k -= stride;
                }
                ticks
            }
        }
    }
}

/// Clips the segment to the rectangle (Liang–Barsky).
fn clip_segment(p0: (f64, f64), p1: (f64, f64), r: (f64, f64, f64, f64)) -> Option<[f64; 4]> {
    let (xmin, xmax, ymin, ymax) = r;
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, p0.0 - xmin),
        (dx, xmax - p0.0),
        (-dy, p0.1 - ymin),
        (dy, ymax - p0.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    // Unclipped ends are returned exactly, so that consecutive segments of
    // a polyline join up.
    let a = if t0 == 0.0 {
        p0
    } else {
        (p0.0 + t0 * dx, p0.1 + t0 * dy)
    };
    let b = if t1 == 1.0 {
        p1
    } else {
        (p0.0 + t1 * dx, p0.1 + t1 * dy)
    };
    Some([a.0, a.1, b.0, b.1])
}

fn render_heatmap(m: &Heatmap<'_>) -> Result<String, PlotError> {
    check_size(m.width, m.height)?;
    let (nx, nz) = (m.x.len(), m.z.len());
    if nx == 0 || nz == 0 {
        return Err(PlotError::EmptyGrid);
    }
    if m.values.len() != nx * nz {
        return Err(PlotError::GridShape {
            rows: nz,
            cols: nx,
            got: m.values.len(),
        });
    }
    if m.max_cells == 0 {
        return Err(PlotError::InvalidParameter("max_cells must be > 0".into()));
    }
    check_finite("heat-map x coordinates", m.x)?;
    check_finite("heat-map z coordinates", m.z)?;
    check_finite("heat-map values", m.values)?;
    check_increasing("heat-map x coordinates", m.x)?;
    check_increasing("heat-map z coordinates", m.z)?;
    for r in &m.rays {
        let end_ok = r.x_end.is_none_or(|e| e.is_finite());
        if !(r.x0.is_finite() && r.z0.is_finite() && end_ok) || r.slope.is_nan() {
            return Err(PlotError::NonFinite {
                what: format!("ray `{}`", r.name),
            });
        }
    }

    let grid = downsample(m.x, m.z, m.values, m.max_cells);
    let cmap = ColorMapping::build(m.scale, m.value_range, &grid.values)?;
    let lut: Vec<Rgb> = (0..256)
        .map(|i| sample_map(cmap.anchors(), i as f64 / 255.0))
        .collect();

    let (xmin, xmax) = (grid.ex[0], grid.ex[grid.nx]);
    let (zmin, zmax) = (grid.ez[0], grid.ez[grid.nz]);
    let xticks = linear_ticks(xmin, xmax, 7);
    let zticks = linear_ticks(zmin, zmax, 6);
    let cticks = cmap.ticks();

    let ray_entries: Vec<(String, Sample)> = m
        .rays
        .iter()
        .enumerate()
        .map(|(i, r)| {
            (
                r.name.clone(),
                Sample::Ray {
                    color: RAY_COLORS[i % RAY_COLORS.len()],
                    dash: RAY_DASHES[i % RAY_DASHES.len()],
                },
            )
        })
        .collect();

    // Layout: [z labels | map | colour bar + labels | legend].
    let (w, h) = (m.width as f64, m.height as f64);
    const BAR_GAP: f64 = 18.0;
    const BAR_W: f64 = 18.0;
    let bar_labels = text_width(max_label_chars(&cticks), FONT_TICK);
    let bar_block = BAR_GAP + BAR_W + 8.0 + bar_labels + 10.0 + FONT_LABEL + 6.0;
    let legend_block = if ray_entries.is_empty() {
        0.0
    } else {
        legend_width(&ray_entries) + 12.0
    };
    let left = left_margin(&zticks);
    let f = Frame {
        left,
        top: TOP_MARGIN,
        right: (w - 10.0 - legend_block - bar_block).max(left + 60.0),
        bottom: h - BOTTOM_MARGIN,
    };
    let id = |v: f64| v;

    let mut buf = String::new();
    let mut sp = Splices::default();
    {
        let root = SVGBackend::with_string(&mut buf, (m.width, m.height)).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        draw_title(&root, m.width, &m.title)?;
        let mut chart = chart_in(
            &root,
            &f,
            TickAxis::new(xmin, xmax, &xticks, id, false),
            TickAxis::new(zmin, zmax, &zticks, id, true),
        )?;

        // Cells: horizontal runs of one colour level merged into one rectangle.
        sp.put(
            &root,
            format!(
                "<g class=\"heatmap-cells\" data-cells=\"{}x{}\" shape-rendering=\"crispEdges\">",
                grid.nx, grid.nz
            ),
        )?;
        let mut cells = Vec::new();
        for k in 0..grid.nz {
            let (z0, z1) = (grid.ez[k], grid.ez[k + 1]);
            let row = &grid.values[k * grid.nx..(k + 1) * grid.nx];
            let level = |v: f64| (cmap.t(v) * 255.0).round() as usize;
            let mut i = 0;
            while i < grid.nx {
                let l = level(row[i]);
                let mut j = i + 1;
                while j < grid.nx && level(row[j]) == l {
                    j += 1;
                }
                cells.push(Rectangle::new(
                    [(grid.ex[i], z0), (grid.ex[j], z1)],
                    color(lut[l]).filled(),
                ));
                i = j;
            }
        }
        chart.draw_series(cells).map_err(render_err)?;
        sp.close_group(&root)?;

        draw_mesh(&mut chart, &m.x_axis.title(), &m.z_axis.title(), false)?;
        draw_frame(&chart)?;

        // Rays, clipped to the map.
        sp.put(&root, "<g class=\"rays\">")?;
        for (i, (r, (_, sample))) in m.rays.iter().zip(&ray_entries).enumerate() {
            let Sample::Ray { color: c, dash } = *sample else {
                continue;
            };
            let slope_attr = if r.is_horizontal() {
                String::from("horizontal")
            } else {
                format!("{}", r.slope)
            };
            let end_attr = r
                .x_end
                .map(|e| format!(" data-x-end=\"{e}\""))
                .unwrap_or_default();
            sp.open_group(
                &root,
                "ray",
                i,
                &r.name,
                &format!(
                    " data-x0=\"{}\" data-z0=\"{}\" data-slope=\"{slope_attr}\"{end_attr}",
                    r.x0, r.z0
                ),
            )?;
            let (p0, p1) = if r.is_horizontal() {
                match r.x_end {
                    Some(e) => ((r.x0, r.z0), (e, r.z0)),
                    None => ((xmin, r.z0), (xmax, r.z0)),
                }
            } else {
                let zend = zmax.max(r.z0);
                ((r.x0, r.z0), (r.x0 + r.slope * (zend - r.z0), zend))
            };
            if let Some([ax, az, bx, bz]) = clip_segment(p0, p1, (xmin, xmax, zmin, zmax)) {
                let a = chart.backend_coord(&(ax, az));
                let b = chart.backend_coord(&(bx, bz));
                draw_ray_line(&root, a, b, c, dash)?;
            }
            sp.close_group(&root)?;
        }
        sp.close_group(&root)?;

        // Colour bar: strips of the colour map, ticks and labels.
        let bx = f.right + BAR_GAP;
        let (bt, bb) = (f.top, f.bottom);
        let anchors = cmap.anchors();
        let list: Vec<String> = anchors.iter().map(|c| c.hex()).collect();
        sp.put(
            &root,
            format!(
                "<g class=\"colorbar\" data-colormap=\"{}\" data-anchors=\"{}\" shape-rendering=\"crispEdges\">",
                if cmap.diverging { "diverging" } else { "viridis" },
                list.join(",")
            ),
        )?;
        const STRIPS: usize = 128;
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
        for t in &cticks {
            let py = bb - cmap.t(t.value) * (bb - bt);
            let len = if t.label.is_some() { 5.0 } else { 3.0 };
            pixel_line(
                &root,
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
        let lx = bx + BAR_W + 8.0 + bar_labels + 10.0 + FONT_LABEL * 0.5;
        let ly = (bt + bb) / 2.0;
        root.draw(&Text::new(
            plain_text(&m.value_label),
            (px(lx), px(ly)),
            font(FONT_LABEL)
                .pos(Pos::new(HPos::Center, VPos::Center))
                .transform(FontTransform::Rotate270),
        ))
        .map_err(render_err)?;
        sp.close_group(&root)?;

        draw_legend(
            &root,
            &mut sp,
            f.right + bar_block + 6.0,
            f.top,
            &ray_entries,
            Rgb(0xe6, 0xe6, 0xe6),
        )?;
        root.present().map_err(render_err)?;
    }
    sp.apply(&buf)
}

// ---------------------------------------------------------------------------
// Histogram

fn render_histogram(hg: &Histogram<'_>) -> Result<String, PlotError> {
    check_size(hg.width, hg.height)?;
    if hg.density.is_empty() {
        return Err(PlotError::EmptySeries {
            name: hg.name.clone(),
        });
    }
    if hg.bin_edges.len() != hg.density.len() + 1 {
        return Err(PlotError::LengthMismatch {
            name: hg.name.clone(),
            what: "bin_edges",
            expected: hg.density.len() + 1,
            got: hg.bin_edges.len(),
        });
    }
    check_finite(&format!("histogram `{}` bin edges", hg.name), hg.bin_edges)?;
    check_finite(&format!("histogram `{}` density", hg.name), hg.density)?;
    check_increasing(&format!("histogram `{}` bin edges", hg.name), hg.bin_edges)?;
    if let Some(&v) = hg.density.iter().find(|&&v| v < 0.0) {
        return Err(PlotError::InvalidParameter(format!(
            "histogram `{}` has negative density {v}",
            hg.name
        )));
    }
    if hg.x_axis.log {
        check_positive(&format!("histogram `{}` bin edges", hg.name), hg.bin_edges)?;
    }
    let log_y = hg.y_axis.log;

    let mut ext = Extent::new();
    ext.add_x(hg.bin_edges);
    if log_y {
        ext.add_y_positive(hg.density);
    } else {
        ext.add_y(hg.density);
        ext.add_y(&[0.0]);
    }
    for s in &hg.theory {
        ext.merge(validate_series(s, hg.x_axis.log, log_y)?);
    }
    if log_y && !ext.y.0.is_finite() {
        return Err(PlotError::InvalidParameter(format!(
            "histogram `{}` has no positive density for a logarithmic axis",
            hg.name
        )));
    }
    let (x0, x1) = axis_range(&hg.x_axis, ext.x, false)?;
    let (y0, y1) = if log_y || hg.y_axis.range.is_some() {
        axis_range(&hg.y_axis, ext.y, true)?
    } else {
        let (lo, hi) = axis_range(&hg.y_axis, ext.y, false)?;
        (lo.min(0.0), if hi > 0.0 { hi * 1.05 } else { hi })
    };
    let xticks = axis_ticks(hg.x_axis.log, x0, x1, 7);
    let yticks = axis_ticks(log_y, y0, y1, 6);

    let bar_color = hg.color.unwrap_or(PALETTE[0]);
    let colors: Vec<Rgb> = hg
        .theory
        .iter()
        .enumerate()
        .map(|(i, s)| s.color.unwrap_or(PALETTE[(i + 1) % PALETTE.len()]))
        .collect();
    let mut legend = vec![(hg.name.clone(), Sample::Bar { color: bar_color })];
    legend.extend(
        hg.theory
            .iter()
            .zip(&colors)
            .map(|(s, &c)| (s.name.clone(), series_sample(s, c))),
    );

    let (w, h) = (hg.width as f64, hg.height as f64);
    let lw = legend_width(&legend);
    let left = left_margin(&yticks);
    let f = Frame {
        left,
        top: TOP_MARGIN,
        right: (w - 15.0 - lw - 15.0).max(left + 60.0),
        bottom: h - BOTTOM_MARGIN,
    };
    let (tx, ty) = (transform(hg.x_axis.log), transform(log_y));
    let mut buf = String::new();
    let mut sp = Splices::default();
    {
        let root = SVGBackend::with_string(&mut buf, (hg.width, hg.height)).into_drawing_area();
        root.fill(&WHITE).map_err(render_err)?;
        draw_title(&root, hg.width, &hg.title)?;
        let mut chart = chart_in(
            &root,
            &f,
            TickAxis::new(tx(x0), tx(x1), &xticks, &tx, false),
            TickAxis::new(ty(y0), ty(y1), &yticks, &ty, false),
        )?;
        draw_mesh(&mut chart, &hg.x_axis.title(), &hg.y_axis.title(), true)?;
        sp.put(&root, "<g class=\"data\">")?;
        sp.open_group(&root, "series", 0, &hg.name, " data-kind=\"bars\"")?;
        let (xr, yr) = (chart.x_range(), chart.y_range());
        let base = if log_y { yr.start } else { 0.0 };
        let narrow = (f.right - f.left) / hg.density.len() as f64 <= 4.0;
        let mut bars = Vec::new();
        for (e, &d) in hg.bin_edges.windows(2).zip(hg.density) {
            if log_y && d <= 0.0 {
                continue;
            }
            let xa = tx(e[0]).clamp(xr.start, xr.end);
            let xb = tx(e[1]).clamp(xr.start, xr.end);
            let top = ty(d).clamp(yr.start, yr.end);
            if xb <= xa {
                continue;
            }
            bars.push(Rectangle::new(
                [(xa, base), (xb, top)],
                color(bar_color).mix(0.75).filled(),
            ));
            if !narrow {
                bars.push(Rectangle::new(
                    [(xa, base), (xb, top)],
                    WHITE.stroke_width(1),
                ));
            }
        }
        chart.draw_series(bars).map_err(render_err)?;
        sp.close_group(&root)?;
        for (i, (s, &c)) in hg.theory.iter().zip(&colors).enumerate() {
            sp.open_group(&root, "series", i + 1, &s.name, " data-kind=\"theory\"")?;
            draw_series_body(&chart, s, c, &tx, &ty, log_y)?;
            sp.close_group(&root)?;
        }
        sp.close_group(&root)?;
        draw_frame(&chart)?;
        draw_legend(
            &root,
            &mut sp,
            f.right + 15.0,
            f.top,
            &legend,
            Rgb(255, 255, 255),
        )?;
        root.present().map_err(render_err)?;
    }
    sp.apply(&buf)
}

// ---------------------------------------------------------------------------
// Output

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `contents` to a temporary file next to `path`, then renames it
/// over `path`, so readers never see a partial file.
fn write_atomic(path: &Path, contents: &str) -> Result<(), PlotError> {
    let io_err = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file_name = path.file_name().ok_or_else(|| {
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let tmp = dir.join(format!(
        ".{}.{}.{}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        TMP_COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(contents.as_bytes())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp_path(tag: &str) -> PathBuf {
        static N: AtomicU64 = AtomicU64::new(0);
        std::env::temp_dir().join(format!(
            "forcelattice-plot-{}-{}-{}.svg",
            tag,
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ))
    }

    /// Checks that the document is one `<svg>` element with balanced tags.
    fn assert_well_formed(svg: &str) {
        let s = svg.trim();
        assert!(s.starts_with("<svg"), "must start with <svg");
        assert!(s.ends_with("</svg>"), "must end with </svg>");
        let mut stack: Vec<&str> = Vec::new();
        let mut rest = s;
        let mut roots = 0;
        while let Some(lt) = rest.find('<') {
            assert!(
                !rest[..lt].contains('>'),
                "stray '>' in text: {:?}",
                &rest[..lt.min(80)]
            );
            rest = &rest[lt..];
            if let Some(after) = rest.strip_prefix("<!--") {
                let end = after.find("-->").expect("unterminated comment");
                rest = &after[end + 3..];
                continue;
            }
            let gt = rest.find('>').expect("unterminated tag");
            let tag = &rest[1..gt];
            assert!(!tag.contains('<'), "'<' inside tag: {tag:?}");
            assert_eq!(
                tag.matches('"').count() % 2,
                0,
                "unbalanced quotes: {tag:?}"
            );
            if let Some(name) = tag.strip_prefix('/') {
                let open = stack.pop().expect("closing tag without opening");
                assert_eq!(open, name.trim(), "mismatched closing tag");
            } else if !tag.ends_with('/') {
                let name = tag.split_whitespace().next().expect("empty tag");
                if stack.is_empty() {
                    roots += 1;
                }
                stack.push(name);
            } else if stack.is_empty() {
                roots += 1;
            }
            rest = &rest[gt + 1..];
        }
        assert!(stack.is_empty(), "unclosed tags: {stack:?}");
        assert_eq!(roots, 1, "exactly one root element");
    }

    fn read_and_remove(path: &Path) -> String {
        let s = std::fs::read_to_string(path).expect("plot file written");
        std::fs::remove_file(path).unwrap();
        s
    }

    /// The text shown in each legend entry (the content of its `<text>`).
    fn legend_texts(svg: &str) -> Vec<String> {
        let needle = "<g class=\"legend-entry\"";
        svg.match_indices(needle)
            .map(|(i, _)| {
                let rest = &svg[i..];
                let rest = &rest[..rest.find("</g>").unwrap()];
                let t = rest.find("<text").unwrap();
                let rest = &rest[t..];
                let body = &rest[rest.find('>').unwrap() + 1..rest.find("</text>").unwrap()];
                xml_unescape(body.trim())
            })
            .collect()
    }

    /// Fill colours of the heat-map cells.
    fn cell_fills(svg: &str) -> Vec<Rgb> {
        let start = svg.find("<g class=\"heatmap-cells\"").unwrap();
        let cells = &svg[start..start + svg[start..].find("</g>").unwrap()];
        cells
            .match_indices("<rect ")
            .map(|(i, _)| {
                let tag = &cells[i..i + cells[i..].find("/>").unwrap()];
                let hex = &tag[tag.find("fill=\"#").unwrap() + 7..][..6];
                let c = |k: usize| u8::from_str_radix(&hex[k..k + 2], 16).unwrap();
                Rgb(c(0), c(2), c(4))
            })
            .collect()
    }

    #[test]
    fn no_markers_left_and_fonts_are_plain_svg_text() {
        let x = [0.0, 1.0, 2.0];
        let plot = LinePlot::new("t", Axis::new("x"), Axis::new("y"))
            .with_series(Series::line("a", &x, &x));
        let svg = render_line_plot(&plot).unwrap();
        assert!(!svg.contains(MARK));
        assert!(svg.contains("<text") && svg.contains("font-family=\"sans-serif\""));
        assert!(!svg.contains("<image") && !svg.contains("@font-face"));
    }

    #[test]
    fn lines_leaving_a_fixed_range_are_clipped_not_clamped() {
        let runs = clip_polyline(
            &[(-1.0, 0.5), (0.5, 0.5), (1.0, 2.0), (1.5, 0.5)],
            (0.0, 2.0, 0.0, 1.0),
        );
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0][0], (0.0, 0.5));
        assert_eq!(runs[0][1], (0.5, 0.5));
        assert!((runs[0][2].1 - 1.0).abs() < 1e-12);
        assert!((runs[1][0].1 - 1.0).abs() < 1e-12);
        assert_eq!(runs[1][1], (1.5, 0.5));
    }

    #[test]
    fn well_formed_checker_rejects_bad_documents() {
        assert_well_formed("<svg a=\"1\"><g><rect/></g></svg>\n");
        for bad in [
            "<svg><g></svg>",
            "<svg></g></svg>",
            "<svg><g></g>",
            "<svg/><svg/>",
        ] {
            let r = std::panic::catch_unwind(|| assert_well_formed(bad));
            assert!(r.is_err(), "accepted {bad:?}");
        }
    }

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

    fn point_load_response(nx: usize, nz: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..nx).map(|i| i as f64 - (nx / 2) as f64).collect();
        let z: Vec<f64> = (0..nz).map(|k| k as f64 + 1.0).collect();
        let mut v = Vec::with_capacity(nx * nz);
        for &zz in &z {
            for &xx in &x {
                // Two propagating peaks plus a tensile (negative) wake.
                let a = (-(xx - 0.7 * zz).powi(2) / (2.0 + 0.1 * zz)).exp();
                let b = (-(xx + 0.7 * zz).powi(2) / (2.0 + 0.1 * zz)).exp();
                let c = -0.4 * (-(xx.abs() - 1.5 * zz).powi(2) / (2.0 + 0.1 * zz)).exp();
                v.push((a + b + c) / zz.sqrt());
            }
        }
        (x, z, v)
    }

    #[test]
    fn heatmap_with_three_rays_and_tensile_values() {
        let (x, z, v) = point_load_response(121, 60);
        assert!(v.iter().any(|&s| s < 0.0));
        let map = Heatmap {
            x_axis: Axis::new("x").with_unit("grains"),
            z_axis: Axis::new("depth z").with_unit("layers"),
            value_label: "σzz [mg]".into(),
            ..Heatmap::new("Point-load response (Trollope)", &x, &z, &v)
        }
        .with_ray(Ray::new("left ray", 0.0, 0.0, -0.7))
        .with_ray(Ray::new("right ray", 0.0, 0.0, 0.7))
        .with_ray(Ray::horizontal("horizontal ray", 0.0, 0.0));
        let path = tmp_path("heat");
        heatmap(&path, &map).unwrap();
        let svg = read_and_remove(&path);
        assert_well_formed(&svg);
        let expected = ["left ray", "right ray", "horizontal ray"];
        assert_eq!(svg_ray_names(&svg), expected);
        assert_eq!(legend_texts(&svg), expected);
        assert!(svg_series_names(&svg).is_empty());
        assert!(svg.contains("data-cells=\"121x60\""));
        // Diverging map: the white midpoint is in the colour bar and both
        // blue (negative) and red (positive) cells are drawn.
        assert!(svg.contains("data-colormap=\"diverging\""));
        assert!(svg.contains("#f7f7f7"));
        assert!(svg.contains("data-slope=\"horizontal\""));
        let cmap = ColorMapping::build(ColorScale::Linear, None, &v).unwrap();
        assert!(cmap.diverging);
        let neg = v.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            cmap.t(neg) < 0.45,
            "negative values below the white midpoint"
        );
        let fills = cell_fills(&svg);
        assert!(
            fills.iter().any(|c| c.2 > c.0 + 40),
            "bluish (tensile) cells"
        );
        assert!(
            fills.iter().any(|c| c.0 > c.2 + 40),
            "reddish (compressive) cells"
        );
        assert!(svg.contains("σzz [mg]"));
    }

    #[test]
    fn heatmap_log_scales() {
        let (x, z, v) = point_load_response(41, 30);
        let map = Heatmap {
            scale: ColorScale::Log { decades: 3.0 },
            ..Heatmap::new("signed log", &x, &z, &v)
        };
        let svg = render_heatmap(&map).unwrap();
        assert_well_formed(&svg);
        let pos: Vec<f64> = v.iter().map(|s| s.abs() + 1e-9).collect();
        let map = Heatmap {
            scale: ColorScale::Log { decades: 4.0 },
            ..Heatmap::new("log", &x, &z, &pos)
        }
        .with_ray(Ray::new("a", 0.0, 0.0, 1.0))
        .with_ray(Ray::new("b", 0.0, 0.0, -1.0));
        let svg = render_heatmap(&map).unwrap();
        assert_well_formed(&svg);
        assert_eq!(svg_ray_names(&svg), ["a", "b"]);
        assert!(
            svg.contains("data-colormap=\"viridis\"") && svg.contains("#440154"),
            "viridis for positive data"
        );
        let bad = Heatmap {
            scale: ColorScale::Log { decades: 0.0 },
            ..Heatmap::new("bad", &x, &z, &pos)
        };
        assert!(matches!(
            render_heatmap(&bad),
            Err(PlotError::InvalidParameter(_))
        ));
    }

    #[test]
    fn large_heatmap_is_downsampled() {
        let (x, z, v) = point_load_response(1001, 850);
        let map = Heatmap::new("big", &x, &z, &v).with_ray(Ray::new("r", 0.0, 0.0, 0.7));
        let svg = render_heatmap(&map).unwrap();
        assert_well_formed(&svg);
        // 1001 → factor 3 → 334 columns; 850 → factor 3 → 284 rows.
        assert!(svg.contains("data-cells=\"334x284\""), "cells tag");
        assert!(svg.len() < 12_000_000, "svg size {}", svg.len());
    }

    #[test]
    fn downsample_averages_blocks() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let z = [0.0, 1.0];
        let v = [1.0, 3.0, 5.0, 7.0, 3.0, 5.0, 7.0, 9.0];
        let g = downsample(&x, &z, &v, 2);
        assert_eq!((g.nx, g.nz), (2, 2));
        assert_eq!(g.values, vec![2.0, 6.0, 4.0, 8.0]);
        assert_eq!(g.ex, vec![-0.5, 1.5, 3.5]);
        let g = downsample(&x, &z, &v, 1);
        assert_eq!((g.nx, g.nz), (1, 1));
        assert_eq!(g.values, vec![5.0]);
    }

    #[test]
    fn rays_are_clipped_to_the_map() {
        let r = (0.0, 10.0, 0.0, 5.0);
        let seg = clip_segment((5.0, 0.0), (25.0, 10.0), r).unwrap();
        assert!((seg[2] - 10.0).abs() < 1e-12 && (seg[3] - 2.5).abs() < 1e-12);
        assert!(clip_segment((20.0, 0.0), (30.0, 5.0), r).is_none());
    }

    #[test]
    fn histogram_with_theory_curve() {
        // Exponential force distribution, as in the q-model.
        let samples: Vec<f64> = (1..5000).map(|i| -(1.0 - i as f64 / 5000.0).ln()).collect();
        let (edges, density) = density_histogram(&samples, 40, None).unwrap();
        let integral: f64 = edges
            .windows(2)
            .zip(&density)
            .map(|(e, d)| (e[1] - e[0]) * d)
            .sum();
        assert!((integral - 1.0).abs() < 1e-12);
        let v: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let p: Vec<f64> = v.iter().map(|x| (-x).exp()).collect();
        let hist = Histogram {
            x_axis: Axis::new("v = f / <f>"),
            ..Histogram::new("Force distribution", "simulation", &edges, &density)
        }
        .with_theory(Series::line("exp(-v)", &v, &p));
        let path = tmp_path("hist");
        histogram_plot(&path, &hist).unwrap();
        let svg = read_and_remove(&path);
        assert_well_formed(&svg);
        assert_eq!(svg_series_names(&svg), ["simulation", "exp(-v)"]);
        assert_eq!(legend_texts(&svg), ["simulation", "exp(-v)"]);
        assert!(svg.contains("v = f / &lt;f&gt;"));

        let log_hist = Histogram {
            y_axis: Axis::new("P(v)").logarithmic(),
            ..hist.clone()
        };
        let svg = render_histogram(&log_hist).unwrap();
        assert_well_formed(&svg);

        // Negative values on a linear axis are fine.
        let (e2, d2) = density_histogram(&[-3.0, -1.0, -1.0, 2.0], 5, None).unwrap();
        let svg = render_histogram(&Histogram::new("neg", "n", &e2, &d2)).unwrap();
        assert_well_formed(&svg);
        assert!(density_histogram(&[], 5, None).is_err());
        assert!(density_histogram(&[1.0], 0, None).is_err());
    }

    #[test]
    fn ticks_and_labels() {
        let t = linear_ticks(0.0, 1.0, 5);
        let labels: Vec<_> = t
            .iter()
            .map(|t| match &t.label {
                Some(Label::Plain(s)) => s.clone(),
                _ => String::new(),
            })
            .collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let t = linear_ticks(-1e-6, 1e-6, 4);
        assert!(t.iter().any(|t| t.label == Some(Label::Plain("0".into()))));
        let t = linear_ticks(-0.5, 0.5, 4);
        assert!(t
            .iter()
            .all(|t| t.label != Some(Label::Plain("-0.0".into()))));
        let t = log_ticks(1e-3, 1e2);
        let majors: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(majors.first(), Some(&Label::Pow10(-3)));
        assert_eq!(majors.last(), Some(&Label::Pow10(2)));
        let t = log_ticks(3.0, 7.0);
        assert!(t.len() >= 3);
    }

    #[test]
    fn names_roundtrip_through_escaping() {
        let x = [0.0, 1.0];
        let name = "a<b & \"c\" 'd'";
        let plot = LinePlot::new("t", Axis::new("x"), Axis::new("y"))
            .with_series(Series::line(name, &x, &x));
        let svg = render_line_plot(&plot).unwrap();
        assert_well_formed(&svg);
        assert_eq!(svg_series_names(&svg), [name]);
        assert!(svg.contains("id=\"series-0-a_b____c___d_\""));
    }
}
