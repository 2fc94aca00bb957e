//! The one error type of the crate: bad plot data or parameters, rendering and I/O failures.

use std::path::PathBuf;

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
