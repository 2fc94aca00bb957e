//! The coarse-grained stress field a run records: a table of bins × columns (see
//! [`StressField`]), written to result.json as one list per column and to `field.csv` as one
//! row per bin.

use crate::arrays::{List, NullableList};
use crate::scenario::FieldKernel;
use crate::units::csv_number;
use ndarray::{Array2, ArrayView1};
use serde::ser::{SerializeStruct, Serializer};
use serde::Serialize;
use std::fmt::Write as _;

/// A coarse-grained stress field: one row per bin, the rows of z bins from the top, each from
/// low to high x.
///
/// The bins form a table [`StressField::bins`] of shape `(len, 7)`: axis 0 the bin, axis 1 the
/// column, in the order of [`StressField::COLUMNS`] (the columns of `field.csv`):
///
/// | index | column | unit |
/// |---|---|---|
/// | [`X`](Self::X) `= 0` | bin centre x | layer spacings (the lattice's length unit) |
/// | [`Z`](Self::Z) `= 1` | bin centre depth z | layer spacings |
/// | [`SIGMA_ZZ`](Self::SIGMA_ZZ) `= 2` | σzz | force / length (a 2-D stress: force per length of cut) |
/// | [`SIGMA_XX`](Self::SIGMA_XX) `= 3` | σxx | force / length |
/// | [`SIGMA_XZ`](Self::SIGMA_XZ) `= 4` | σxz | force / length |
/// | [`FILL`](Self::FILL) `= 5` | fraction of the bin covered by grain cells | 1 |
/// | [`MOBILISED_DEG`](Self::MOBILISED_DEG) `= 6` | mobilised friction angle φ_mob of the bin's stress ([`coulomb`](super::coulomb)) | degrees |
///
/// The z bins hold different numbers of x bins (a wedge widens with depth), so the table is not
/// reshaped to z × x. result.json keeps its layout: one list per column, named as in
/// [`StressField::COLUMNS`].
#[derive(Clone, Debug, PartialEq)]
pub struct StressField {
    /// Layers per bin.
    pub bin_layers: usize,
    /// Grain spacings per bin.
    pub bin_columns: usize,
    /// Contact weighting in x.
    pub kernel: FieldKernel,
    /// Gaussian kernel: standard deviation in x (length units).
    pub sigma: Option<f64>,
    /// Bin width in x (`bin_columns × column_spacing`).
    pub bin_width: f64,
    /// Only these layers were observed (the comparison's internal sample), if not all.
    pub sampled_layers: Option<Vec<usize>>,
    /// The bins are a wedge's default (no `output.field` was given; see
    /// [`FieldAccumulator`](super::FieldAccumulator)'s module docs).
    pub default_bins: bool,
    /// Bins × columns (see the type's docs); always `COLUMNS.len()` columns.
    bins: Array2<f64>,
}

impl StressField {
    /// Column names, in the order of axis 1 of [`StressField::bins`].
    pub const COLUMNS: [&'static str; 7] = [
        "x",
        "z",
        "sigma_zz",
        "sigma_xx",
        "sigma_xz",
        "fill",
        "mobilised_deg",
    ];
    /// Column of the bin centre x.
    pub const X: usize = 0;
    /// Column of the bin centre depth z.
    pub const Z: usize = 1;
    /// Column of σzz.
    pub const SIGMA_ZZ: usize = 2;
    /// Column of σxx.
    pub const SIGMA_XX: usize = 3;
    /// Column of σxz.
    pub const SIGMA_XZ: usize = 4;
    /// Column of the covered fraction.
    pub const FILL: usize = 5;
    /// Column of the mobilised friction angle in degrees.
    pub const MOBILISED_DEG: usize = 6;

    /// An empty field (no bins yet).
    pub(super) fn empty(
        bin_layers: usize,
        bin_columns: usize,
        kernel: FieldKernel,
        sigma: Option<f64>,
        bin_width: f64,
        sampled_layers: Option<Vec<usize>>,
    ) -> StressField {
        StressField {
            bin_layers,
            bin_columns,
            kernel,
            sigma,
            bin_width,
            sampled_layers,
            default_bins: false,
            bins: Array2::zeros((0, Self::COLUMNS.len())),
        }
    }

    /// Set the bins from their values, row-major, each bin in the order of
    /// [`StressField::COLUMNS`] (a trailing partial bin, which the accumulator never makes, is
    /// dropped).
    pub(super) fn set_bins(&mut self, mut flat: Vec<f64>) {
        let c = Self::COLUMNS.len();
        let n = flat.len() / c;
        flat.truncate(n * c);
        self.bins = Array2::from_shape_vec((n, c), flat).unwrap_or_else(|_| Array2::zeros((0, c)));
    }

    /// The table of bins: shape `(len, 7)`, axis 0 the bin, axis 1 the column (see the type's
    /// docs), row-major.
    pub fn bins(&self) -> &Array2<f64> {
        &self.bins
    }

    /// One column of [`StressField::bins`] (`StressField::X` … `StressField::FILL`), one value
    /// per bin.
    pub fn column(&self, c: usize) -> ArrayView1<'_, f64> {
        self.bins.column(c)
    }

    /// Bin centres, x.
    pub fn x(&self) -> ArrayView1<'_, f64> {
        self.column(Self::X)
    }

    /// Bin centres, depth z.
    pub fn z(&self) -> ArrayView1<'_, f64> {
        self.column(Self::Z)
    }

    /// σzz per bin.
    pub fn sigma_zz(&self) -> ArrayView1<'_, f64> {
        self.column(Self::SIGMA_ZZ)
    }

    /// σxx per bin.
    pub fn sigma_xx(&self) -> ArrayView1<'_, f64> {
        self.column(Self::SIGMA_XX)
    }

    /// σxz per bin.
    pub fn sigma_xz(&self) -> ArrayView1<'_, f64> {
        self.column(Self::SIGMA_XZ)
    }

    /// Fraction of each bin covered by grain cells.
    pub fn fill(&self) -> ArrayView1<'_, f64> {
        self.column(Self::FILL)
    }

    /// Mobilised friction angle per bin, degrees ([`super::coulomb::mobilised_deg`]).
    pub fn mobilised_deg(&self) -> ArrayView1<'_, f64> {
        self.column(Self::MOBILISED_DEG)
    }

    /// Depth interval `[top, bottom)` of bin `i` (its layers' bonds: `bin_layers` layers, fewer
    /// in the last row).
    pub fn z_range(&self, i: usize) -> (f64, f64) {
        let l = self.bin_layers as f64;
        let z = self.bins[[i, Self::Z]];
        let top = (z / l).floor() * l;
        (top, 2.0 * z - top)
    }

    /// Area of bin `i` (bin width × its layers).
    pub fn bin_area(&self, i: usize) -> f64 {
        let (a, b) = self.z_range(i);
        self.bin_width * (b - a)
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        self.bins.nrows()
    }

    /// True if no bin was recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Where the bins come from: `"output.field"` (requested), `"default"` (a wedge's default
    /// bins) or `"sampled"` (the internal sample).
    pub fn source(&self) -> &'static str {
        if self.is_sampled() {
            "sampled"
        } else if self.default_bins {
            "default"
        } else {
            "output.field"
        }
    }

    /// Whether this is the internal sample rather than a requested field.
    pub fn is_sampled(&self) -> bool {
        self.sampled_layers.is_some()
    }

    /// x interval `[lo, hi)` of bin `i`.
    pub fn x_range(&self, i: usize) -> (f64, f64) {
        let h = 0.5 * self.bin_width;
        let x = self.bins[[i, Self::X]];
        (x - h, x + h)
    }

    /// CSV: the plain header `x,z,sigma_zz,sigma_xx,sigma_xz,fill,mobilised_deg` (no comment
    /// line: the bins and kernel are in result.json's `field`, the units in its `units`), then one
    /// row per bin; a value that is not finite (the angle of a bin without stress) is empty.
    pub fn csv(&self) -> String {
        let mut s = Self::COLUMNS.join(",");
        s += "\n";
        for bin in self.bins.rows() {
            for (c, v) in bin.iter().enumerate() {
                let sep = if c == 0 { "" } else { "," };
                // writing to a String cannot fail
                let _ = write!(s, "{sep}{}", csv_number(*v));
            }
            s.push('\n');
        }
        s
    }
}

/// result.json's layout: the settings, then one list per column.
impl Serialize for StressField {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let optional = usize::from(self.sigma.is_some())
            + usize::from(self.is_sampled())
            + usize::from(self.default_bins);
        let mut m = s.serialize_struct("StressField", 4 + optional + Self::COLUMNS.len())?;
        m.serialize_field("bin_layers", &self.bin_layers)?;
        m.serialize_field("bin_columns", &self.bin_columns)?;
        m.serialize_field("kernel", &self.kernel)?;
        match &self.sigma {
            Some(v) => m.serialize_field("sigma", v)?,
            None => m.skip_field("sigma")?,
        }
        m.serialize_field("bin_width", &self.bin_width)?;
        match &self.sampled_layers {
            Some(v) => m.serialize_field("sampled_layers", v)?,
            None => m.skip_field("sampled_layers")?,
        }
        if self.default_bins {
            m.serialize_field("default_bins", &true)?;
        } else {
            m.skip_field("default_bins")?;
        }
        for (c, name) in Self::COLUMNS.iter().enumerate() {
            if crate::arrays::in_files(name) {
                // result.json without inline tables: the bins are in field.npy
                m.skip_field(name)?;
            } else if c == Self::MOBILISED_DEG {
                // undefined for a bin without stress: an explicit null (documented)
                m.serialize_field(name, &NullableList(&self.column(c)))?;
            } else {
                m.serialize_field(name, &List(&self.column(c)))?;
            }
        }
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::StressField;
    use crate::scenario::FieldKernel;
    use serde::Serialize;

    /// The layout of `StressField` before its bins became an `Array2`: one `Vec` per column.
    #[derive(Serialize)]
    struct OldLayout {
        bin_layers: usize,
        bin_columns: usize,
        kernel: FieldKernel,
        #[serde(skip_serializing_if = "Option::is_none")]
        sigma: Option<f64>,
        bin_width: f64,
        #[serde(skip_serializing_if = "Option::is_none")]
        sampled_layers: Option<Vec<usize>>,
        x: Vec<f64>,
        z: Vec<f64>,
        sigma_zz: Vec<f64>,
        sigma_xx: Vec<f64>,
        sigma_xz: Vec<f64>,
        fill: Vec<f64>,
        mobilised_deg: Vec<f64>,
    }

    /// Three bins: bin `i` has column `c` equal to `10 i + c + 0.5` (fill: 1 − 0.25 i).
    fn bins() -> Vec<[f64; 7]> {
        (0..3)
            .map(|i| {
                let v = |c: usize| 10.0 * i as f64 + c as f64 + 0.5;
                [v(0), v(1), v(2), v(3), v(4), 1.0 - 0.25 * i as f64, v(6)]
            })
            .collect()
    }

    fn field(sigma: Option<f64>, sampled: Option<Vec<usize>>) -> StressField {
        let mut f = StressField::empty(2, 3, FieldKernel::Box, sigma, 2.1, sampled);
        f.set_bins(bins().concat());
        f
    }

    fn old(sigma: Option<f64>, sampled: Option<Vec<usize>>) -> OldLayout {
        let col = |c: usize| bins().iter().map(|b| b[c]).collect::<Vec<f64>>();
        OldLayout {
            bin_layers: 2,
            bin_columns: 3,
            kernel: FieldKernel::Box,
            sigma,
            bin_width: 2.1,
            sampled_layers: sampled,
            x: col(0),
            z: col(1),
            sigma_zz: col(2),
            sigma_xx: col(3),
            sigma_xz: col(4),
            fill: col(5),
            mobilised_deg: col(6),
        }
    }

    /// result.json keeps its layout: the same JSON, byte for byte, with and without the
    /// optional settings (the columns of the old layout in their order, the mobilised angle
    /// appended at the end).
    #[test]
    fn json_is_the_old_layout() {
        for (sigma, sampled) in [(None, None), (Some(0.7), Some(vec![3, 9]))] {
            let new = field(sigma, sampled.clone());
            let old = old(sigma, sampled);
            assert_eq!(
                serde_json::to_string_pretty(&new).unwrap(),
                serde_json::to_string_pretty(&old).unwrap()
            );
            assert_eq!(
                serde_json::to_string(&new).unwrap(),
                serde_json::to_string(&old).unwrap()
            );
        }
    }

    /// Axis 0 is the bin, axis 1 the column in the order of `COLUMNS`; the named accessors read
    /// those columns, and the CSV has one row per bin with the same columns.
    #[test]
    fn axis_order_is_bins_by_columns() {
        let f = field(None, None);
        assert_eq!(f.bins().dim(), (3, StressField::COLUMNS.len()));
        assert!(f.bins().is_standard_layout());
        for (i, b) in bins().iter().enumerate() {
            assert_eq!(f.bins().row(i).to_vec(), b.to_vec());
            assert_eq!(f.x()[i], b[0]);
            assert_eq!(f.z()[i], b[1]);
            assert_eq!(f.sigma_zz()[i], b[2]);
            assert_eq!(f.sigma_xx()[i], b[3]);
            assert_eq!(f.sigma_xz()[i], b[4]);
            assert_eq!(f.fill()[i], b[5]);
            assert_eq!(f.mobilised_deg()[i], b[6]);
        }
        let consts = [
            StressField::X,
            StressField::Z,
            StressField::SIGMA_ZZ,
            StressField::SIGMA_XX,
            StressField::SIGMA_XZ,
            StressField::FILL,
            StressField::MOBILISED_DEG,
        ];
        assert_eq!(consts, [0, 1, 2, 3, 4, 5, 6]);
        let csv = f.csv();
        let lines: Vec<&str> = csv.lines().collect();
        let names: Vec<&str> = crate::units::FIELD_COLUMNS.iter().map(|c| c.name).collect();
        assert_eq!(names, StressField::COLUMNS);
        assert_eq!(
            lines[0],
            "x,z,sigma_zz,sigma_xx,sigma_xz,fill,mobilised_deg"
        );
        assert_eq!(lines[1], "0.5,1.5,2.5,3.5,4.5,1,6.5");
        assert_eq!(lines[3], "20.5,21.5,22.5,23.5,24.5,0.5,26.5");
        assert_eq!(f.x_range(1), (10.5 - 1.05, 10.5 + 1.05));
    }
}
