//! Units of result.json and of the CSV tables: result.json's `units` block.
//!
//! Every number forcelattice writes measures one [`Kind`] of quantity, and every kind has one
//! unit ([physics.md](../docs/physics.md), conventions): lengths in layer spacings (h = 1; the
//! column spacing is `lattice.column_spacing` of them), forces in the unit of the scenario's loads
//! (`load.grain_weight`, the point loads' `fx`, `fz`), stresses as force per unit horizontal length
//! (the lattice is two-dimensional), angles in degrees, times in seconds.
//!
//! The CSV tables carry plain headers (`sigma_zz`, no bracketed unit); their columns are defined
//! here ([`PROFILE_COLUMNS`], [`FIELD_COLUMNS`], [`HISTOGRAM_COLUMNS`], [`RESPONSE_COLUMNS`]), so
//! the header a writer prints and the unit result.json names for it come from one list.
//! The `.npy` tables ([`crate::report::tables`]) have theirs here too ([`PROFILE_NPY_COLUMNS`], ...).
//! result.json's `units.tables` names, for each table file of the run (CSV and `.npy`), each
//! column's kind, and the
//! block's top level maps each kind to its unit: `units[units.tables["base.csv"]["sigma_zz"]]` is
//! `"load unit / layer spacing"`.

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

/// What a number measures, and so its unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A length: x, z, widths, spacings.
    Length,
    /// A force (a contact force, a load, a wall force).
    Force,
    /// A stress of the two-dimensional lattice: force per unit horizontal length.
    Stress,
    /// A body force per unit area (ρg): force per length².
    BodyForce,
    /// An angle, in degrees.
    Angle,
    /// Wall-clock time.
    Time,
    /// A pure number (ratios, fill fractions, v = load / mean load, densities of v).
    Dimensionless,
    /// A count of things (grains, bins, realisations): an integer.
    Count,
    /// An index (a layer number): an integer.
    Index,
}

impl Kind {
    /// Every kind, in the order of the `units` block.
    pub const ALL: [Kind; 9] = [
        Kind::Length,
        Kind::Force,
        Kind::Stress,
        Kind::BodyForce,
        Kind::Angle,
        Kind::Time,
        Kind::Dimensionless,
        Kind::Count,
        Kind::Index,
    ];

    /// The kind's key in the `units` block.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Length => "length",
            Kind::Force => "force",
            Kind::Stress => "stress",
            Kind::BodyForce => "body_force",
            Kind::Angle => "angle",
            Kind::Time => "time",
            Kind::Dimensionless => "dimensionless",
            Kind::Count => "count",
            Kind::Index => "index",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Kind::Length => "layer spacing",
            Kind::Force => "load unit",
            Kind::Stress => "load unit / layer spacing",
            Kind::BodyForce => "load unit / layer spacing^2",
            Kind::Angle => "degree",
            Kind::Time => "second",
            Kind::Dimensionless | Kind::Count | Kind::Index => "1",
        }
    }
}

/// What the unit names of the `units` block stand for.
const DEFINITIONS: [(&str, &str); 4] = [
    (
        "layer spacing",
        "the vertical distance between grain layers (h = 1: layer n is at depth z = n); the \
         horizontal distance between the grains of a layer is lattice.column_spacing layer spacings",
    ),
    (
        "load unit",
        "the unit the scenario's loads are given in (load.grain_weight, load.overload and the \
         point loads' fx, fz); every force is in it",
    ),
    (
        "load unit / layer spacing",
        "stress of the two-dimensional lattice: force per unit horizontal length (a site's force \
         over its Voronoi width cell_width; a bin's contact sum over its area)",
    ),
    (
        "degree",
        "angles are measured from the vertical; every key ending in _deg is an angle in degrees",
    ),
];

/// How keys name their units where [`QUANTITIES`] does not list them.
const CONVENTIONS: &str = "a key ending in _deg is an angle in degrees; a key ending in _stderr \
     (base.sigma_zz_stderr, ...) is the standard error of the quantity it names, in that \
     quantity's unit";

/// Quantities of result.json and their kinds, by path (`a.b` a key, `[]` every element of a
/// list). Parts of the document a run does not write are absent from it, not from this list.
pub const QUANTITIES: [(&str, Kind); 50] = [
    ("lattice.column_spacing", Kind::Length),
    ("lattice.layer_spacing", Kind::Length),
    ("lattice.layers", Kind::Count),
    ("lattice.grains", Kind::Count),
    ("total_load.fx", Kind::Force),
    ("total_load.fz", Kind::Force),
    ("base.layer", Kind::Index),
    ("base.z", Kind::Length),
    ("base.x", Kind::Length),
    ("base.sigma_zz", Kind::Stress),
    ("base.sigma_xz", Kind::Stress),
    ("base.force_z", Kind::Force),
    ("base.force_x", Kind::Force),
    ("base.cell_width", Kind::Length),
    ("profiles[].layer", Kind::Index),
    ("profiles[].z", Kind::Length),
    ("profiles[].x", Kind::Length),
    ("profiles[].sigma_zz", Kind::Stress),
    ("profiles[].sigma_xz", Kind::Stress),
    ("profiles[].force_z", Kind::Force),
    ("profiles[].force_x", Kind::Force),
    ("walls.left.fx", Kind::Force),
    ("walls.left.fz", Kind::Force),
    ("row_forces[].x", Kind::Length),
    ("row_forces[].r", Kind::Force),
    ("conservation.relative", Kind::Dimensionless),
    ("timing.seconds", Kind::Time),
    ("timing.grain_updates", Kind::Count),
    ("timing.threads", Kind::Count),
    ("samples", Kind::Count),
    ("field.bin_layers", Kind::Count),
    ("field.bin_columns", Kind::Count),
    ("field.bin_width", Kind::Length),
    ("field.x", Kind::Length),
    ("field.z", Kind::Length),
    ("field.sigma_zz", Kind::Stress),
    ("field.sigma_xx", Kind::Stress),
    ("field.sigma_xz", Kind::Stress),
    ("field.fill", Kind::Dimensionless),
    ("field.mobilised_deg", Kind::Angle),
    ("coulomb.max_mobilised_deg", Kind::Angle),
    ("coulomb.counted_bins", Kind::Count),
    ("force_histogram.v", Kind::Dimensionless),
    ("force_histogram.counts", Kind::Count),
    ("theory.rho_g", Kind::BodyForce),
    ("theory.height", Kind::Length),
    ("theory.base_profile.x", Kind::Length),
    ("theory.base_profile.sigma_zz", Kind::Stress),
    ("theory.base_profile.sigma_xz", Kind::Stress),
    ("theory.base_profile.sigma_xx", Kind::Stress),
];

/// One column of a CSV table: its plain header name and what it measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// Header name: a plain identifier (`[a-z_0-9]+`), no unit.
    pub name: &'static str,
    /// What it measures (its unit: [`Kind::unit`]).
    pub kind: Kind,
}

const fn col(name: &'static str, kind: Kind) -> Column {
    Column { name, kind }
}

/// Columns of `base.csv` and `profile_NNNNNN.csv`.
pub const PROFILE_COLUMNS: [Column; 7] = [
    col("layer", Kind::Index),
    col("z", Kind::Length),
    col("x", Kind::Length),
    col("sigma_zz", Kind::Stress),
    col("sigma_xz", Kind::Stress),
    col("force_z", Kind::Force),
    col("force_x", Kind::Force),
];

/// The columns ensembles of two or more realisations add to a profile table.
pub const PROFILE_STDERR_COLUMNS: [Column; 2] = [
    col("sigma_zz_stderr", Kind::Stress),
    col("sigma_xz_stderr", Kind::Stress),
];

/// Columns of `field.csv`, in the order of
/// [`StressField::COLUMNS`](crate::coarse_graining::StressField::COLUMNS).
pub const FIELD_COLUMNS: [Column; 7] = [
    col("x", Kind::Length),
    col("z", Kind::Length),
    col("sigma_zz", Kind::Stress),
    col("sigma_xx", Kind::Stress),
    col("sigma_xz", Kind::Stress),
    col("fill", Kind::Dimensionless),
    col("mobilised_deg", Kind::Angle),
];

/// Columns of `force_histogram.csv` (v = load / mean load is dimensionless, so is its density).
pub const HISTOGRAM_COLUMNS: [Column; 9] = [
    col("layer", Kind::Index),
    col("v_lo", Kind::Dimensionless),
    col("v_hi", Kind::Dimensionless),
    col("count", Kind::Count),
    col("density", Kind::Dimensionless),
    col("theory_density", Kind::Dimensionless),
    col("total", Kind::Count),
    col("overflow", Kind::Count),
    col("negative", Kind::Count),
];

/// Columns of `response_sigma_zz.csv` and `.npy` (the point-response heat map's data, written
/// when pictures are drawn).
pub const RESPONSE_COLUMNS: [Column; 3] = [
    col("z", Kind::Length),
    col("x", Kind::Length),
    col("sigma_zz", Kind::Stress),
];

/// Columns of `base.npy` and `profile_NNNNNN.npy`: the profile's per-site arrays, named as in
/// result.json (`base.x`, ...); ensembles of two or more realisations add
/// [`PROFILE_STDERR_COLUMNS`].
pub const PROFILE_NPY_COLUMNS: [Column; 6] = [
    col("x", Kind::Length),
    col("sigma_zz", Kind::Stress),
    col("sigma_xz", Kind::Stress),
    col("force_z", Kind::Force),
    col("force_x", Kind::Force),
    col("cell_width", Kind::Length),
];

/// Columns of `row_forces_NNNNNN.npy` (Trollope's row forces of one layer).
pub const ROW_FORCE_COLUMNS: [Column; 2] = [col("x", Kind::Length), col("r", Kind::Force)];

/// Columns of `force_histogram.npy`; a histogram with a theory adds [`HISTOGRAM_THEORY_COLUMN`].
pub const HISTOGRAM_NPY_COLUMNS: [Column; 5] = [
    col("v_lo", Kind::Dimensionless),
    col("v_hi", Kind::Dimensionless),
    col("v", Kind::Dimensionless),
    col("count", Kind::Count),
    col("density", Kind::Dimensionless),
];

/// The theory's density at the bin centres, in `force_histogram.npy`.
pub const HISTOGRAM_THEORY_COLUMN: Column = col("theory_density", Kind::Dimensionless);

/// Columns of `theory_base_profile.npy` (result.json's `theory.base_profile`).
pub const THEORY_PROFILE_COLUMNS: [Column; 4] = [
    col("x", Kind::Length),
    col("sigma_zz", Kind::Stress),
    col("sigma_xz", Kind::Stress),
    col("sigma_xx", Kind::Stress),
];

/// File name of the heat map's table.
pub use crate::io::RESPONSE_CSV;

/// A CSV header row (without the newline): the columns' plain names, comma-separated.
pub fn header(cols: &[Column]) -> String {
    cols.iter().map(|c| c.name).collect::<Vec<_>>().join(",")
}

/// A CSV field for a number: its shortest round-trip decimal form (in exponent form, `1.5e-150`,
/// below 1e-5 and from 1e16 on in magnitude), empty when it is NaN or
/// infinite (every CSV reader takes an empty field as missing; result.json writes `null` there
/// and lists the path under `non_finite`). Formats in place, without allocating.
pub fn csv_number(v: f64) -> CsvNumber {
    CsvNumber(v)
}

/// A number as a CSV field ([`csv_number`]).
#[derive(Clone, Copy, Debug)]
pub struct CsvNumber(pub f64);

impl std::fmt::Display for CsvNumber {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if self.0.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
            // shortest round-trip digits in exponent form: `{}` would spell 1e-150 with 150 zeros
            write!(f, "{:e}", self.0)
        } else if self.0.is_finite() {
            write!(f, "{}", self.0)
        } else {
            Ok(())
        }
    }
}

/// result.json's `units` block: each kind's unit, what the units mean, the kinds of the
/// document's quantities, and the columns of each CSV table the run writes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Units {
    /// CSV file name → its columns, in file order.
    pub tables: Vec<(String, Vec<Column>)>,
}

impl Units {
    /// The block with the table `file` added.
    pub fn with_table(mut self, file: impl Into<String>, cols: &[Column]) -> Units {
        self.tables.push((file.into(), cols.to_vec()));
        self
    }

    /// The columns of `file`, if the run writes it.
    pub fn table(&self, file: &str) -> Option<&[Column]> {
        self.tables
            .iter()
            .find(|(f, _)| f == file)
            .map(|(_, c)| c.as_slice())
    }
}

/// A list of (key, value) pairs written as a JSON object in their order.
struct Pairs<'a, V>(&'a [(&'a str, V)]);

impl<V: Serialize> Serialize for Pairs<'_, V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// The quantities of result.json's `base_summary` block (`crate::base_summary`) and their kinds, for result.json's `units.quantities`.
pub const BASE_SUMMARY_QUANTITIES: [(&str, Kind); 7] = [
    ("base_summary.centre_x", Kind::Length),
    ("base_summary.centre_sigma_zz", Kind::Stress),
    ("base_summary.max_sigma_zz", Kind::Stress),
    ("base_summary.max_x", Kind::Length),
    ("base_summary.dip", Kind::Dimensionless),
    ("base_summary.centre_mean_sigma_zz", Kind::Stress),
    ("base_summary.dip_mean", Kind::Dimensionless),
];

impl Serialize for Units {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        for k in Kind::ALL {
            m.serialize_entry(k.name(), k.unit())?;
        }
        m.serialize_entry("definitions", &Pairs(&DEFINITIONS))?;
        m.serialize_entry("conventions", CONVENTIONS)?;
        let quantities: Vec<(&str, &str)> = QUANTITIES
            .iter()
            .chain(&BASE_SUMMARY_QUANTITIES)
            .map(|(p, k)| (*p, k.name()))
            .collect();
        m.serialize_entry("quantities", &Pairs(&quantities))?;
        let tables: Vec<(&str, Vec<(&str, &str)>)> = self
            .tables
            .iter()
            .map(|(f, cols)| {
                (
                    f.as_str(),
                    cols.iter().map(|c| (c.name, c.kind.name())).collect(),
                )
            })
            .collect();
        let tables: Vec<(&str, Pairs<'_, &str>)> =
            tables.iter().map(|(f, c)| (*f, Pairs(c))).collect();
        m.serialize_entry("tables", &Pairs(&tables))?;
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(name: &str) -> bool {
        !name.is_empty()
            && name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
    }

    /// Every table's names are plain identifiers, unique within the table (the field table is
    /// checked against the stress field's own column list in its module).
    #[test]
    fn columns_are_plain_and_match_the_field() {
        let profile: Vec<Column> = PROFILE_COLUMNS
            .iter()
            .chain(&PROFILE_STDERR_COLUMNS)
            .copied()
            .collect();
        for t in [
            &profile[..],
            &FIELD_COLUMNS[..],
            &HISTOGRAM_COLUMNS[..],
            &RESPONSE_COLUMNS[..],
            &PROFILE_NPY_COLUMNS[..],
            &ROW_FORCE_COLUMNS[..],
            &HISTOGRAM_NPY_COLUMNS[..],
            &[HISTOGRAM_THEORY_COLUMN][..],
            &THEORY_PROFILE_COLUMNS[..],
        ] {
            for (i, c) in t.iter().enumerate() {
                assert!(plain(c.name), "{}", c.name);
                assert!(t[..i].iter().all(|o| o.name != c.name), "{} twice", c.name);
            }
        }
        assert_eq!(header(&RESPONSE_COLUMNS), "z,x,sigma_zz");
    }

    /// The block names every kind's unit, the quantities and each table's columns in order,
    /// and every kind a quantity or column uses is a key of the block.
    #[test]
    fn block_layout() {
        let u = Units::default().with_table("base.csv", &PROFILE_COLUMNS);
        let v = serde_json::to_value(&u).unwrap();
        assert_eq!(v["length"], "layer spacing");
        assert_eq!(v["stress"], "load unit / layer spacing");
        assert_eq!(v["angle"], "degree");
        assert_eq!(v["quantities"]["lattice.grains"], "count");
        let base = v["tables"]["base.csv"].as_object().unwrap();
        assert_eq!(base.len(), 7);
        assert_eq!(base["sigma_zz"], "stress");
        // column order survives (serde_json's map sorts, so read the text)
        let text = serde_json::to_string(&u).unwrap();
        let pos = |k: &str| text.find(&format!("\"{k}\":\"")).unwrap();
        assert!(pos("layer") < pos("z") && pos("sigma_zz") < pos("force_z"));
        for (_, k) in QUANTITIES {
            assert!(v[k.name()].is_string(), "{}", k.name());
        }
        for (unit, _) in DEFINITIONS {
            assert!(Kind::ALL.iter().any(|k| k.unit() == unit), "{unit}");
        }
        assert_eq!(csv_number(f64::NAN).to_string(), "");
        assert_eq!(csv_number(f64::NEG_INFINITY).to_string(), "");
        assert_eq!(csv_number(0.25).to_string(), "0.25");
        assert_eq!(csv_number(-3.0).to_string(), "-3");
        assert_eq!(csv_number(1e-7).to_string(), "1e-7");
        assert_eq!(csv_number(-1.5e-150).to_string(), "-1.5e-150");
        assert_eq!(csv_number(2.5e17).to_string(), "2.5e17");
        assert_eq!(csv_number(1e-5).to_string(), "0.00001");
        for v in [1.7763568394002505e-15, 3.0e-300, 1.0e300, 0.1 + 0.2] {
            assert_eq!(
                csv_number(v).to_string().parse::<f64>().unwrap(),
                v,
                "round trip"
            );
        }
    }
}
