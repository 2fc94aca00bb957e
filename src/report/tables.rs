//! The tables of a result: which `.npy`, `.csv` and `.vti` files a run writes beside
//! result.json, and result.json's `arrays` block that names them.
//!
//! Every array of the document that grows with the run is a column of one table, and every
//! table is written as a NumPy file ([`crate::export::npy`]: a 2-D `<f8` array, rows × columns,
//! C order), for every run:
//!
//! | table | file | rows | columns |
//! |---|---|---|---|
//! | `base` | `base.npy` | sites | [`units::PROFILE_NPY_COLUMNS`] (+ stderr) |
//! | `profiles[i]` | `profile_NNNNNN.npy` | sites | the same |
//! | `row_forces[i]` | `row_forces_NNNNNN.npy` | grains | [`units::ROW_FORCE_COLUMNS`] |
//! | `field` | `field.npy` (and `field.vti`) | bins | [`units::FIELD_COLUMNS`] |
//! | `force_histogram` | `force_histogram.npy` | bins | [`units::HISTOGRAM_NPY_COLUMNS`] (+ theory) |
//! | `theory.base_profile` | `theory_base_profile.npy` | sites | [`units::THEORY_PROFILE_COLUMNS`] |
//! | `response` | `response_sigma_zz.npy` | cells | [`units::RESPONSE_COLUMNS`] (with the pictures) |
//!
//! **Inline or not.** While the document's tables hold at most [`INLINE_MAX_VALUES`] numbers
//! together, result.json also holds them inline, as the JSON lists it always had (so small runs
//! read as before); above that it holds only the `arrays` block's references, and result.json
//! stays small at any width (an inline number takes at most 34 bytes of pretty JSON, 26 on
//! average: under 1 MB with the rest of the document). `arrays.inline`
//! says which. The `.npy` files are written either way, so a script that reads them works for
//! every run.
//!
//! **CSV twins.** The profile tables, the field, the histogram and the heat map also have their
//! CSV table (their own columns: [`units`]), written while it has at most [`CSV_MAX_ROWS`] rows;
//! a bigger one is skipped (formatting decimals would cost more than the run: 0.7 CPU-s per
//! million rows), listed under `arrays.csv_skipped` and in the summary.

use super::ResultDoc;
use crate::export::{npy, vti};
use crate::io::{
    self, write_file, write_file_with, WriteError, BASE_CSV, BASE_NPY, FIELD_CSV, FIELD_NPY,
    FIELD_VTI, FORCE_HISTOGRAM_CSV, FORCE_HISTOGRAM_NPY, RESPONSE_CSV, RESPONSE_NPY,
    THEORY_BASE_NPY,
};
use crate::units::{self, Column};
use serde::Serialize;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

pub use crate::limits::{CSV_MAX_ROWS, INLINE_MAX_VALUES};

/// How the files' arrays are laid out, for the `arrays` block.
pub const NPY_FORMAT: &str = "NumPy .npy v1.0: one 2-D array of little-endian float64 (<f8) \
     per table, shape [rows, columns], C order; columns named by `columns`, kinds in \
     units.tables; NaN where result.json has null";

/// One table: its files, columns and shape.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TableRef {
    /// The NumPy file (in the output directory).
    pub npy: String,
    /// Its columns, in order (axis 1).
    pub columns: Vec<&'static str>,
    /// `[rows, columns]`.
    pub shape: [usize; 2],
    /// The CSV twin, when written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
    /// The heat map's grid `[depths, x]`: the rows are its cells, depth outer, x inner.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<[usize; 2]>,
    /// The field as VTK XML ImageData (ParaView), when written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vti: Option<String>,
}

/// The tables of `theory`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TheoryTables {
    /// The predicted base profile.
    pub base_profile: TableRef,
}

/// result.json's `arrays` block: where each table of the run is, and whether result.json holds
/// the tables inline too. Its keys mirror the document's (`arrays.profiles[i]` is the table of
/// `profiles[i]`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ArraysBlock {
    /// result.json holds the tables' columns inline as well (the tables are small).
    pub inline: bool,
    /// Numbers in the document's tables.
    pub values: usize,
    /// [`INLINE_MAX_VALUES`].
    pub inline_max_values: usize,
    /// [`CSV_MAX_ROWS`].
    pub csv_max_rows: usize,
    /// [`NPY_FORMAT`].
    pub format: &'static str,
    /// The base profile.
    pub base: TableRef,
    /// The requested profiles, in the order of `profiles`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub profiles: Vec<TableRef>,
    /// Trollope's row forces, in the order of `row_forces`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub row_forces: Vec<TableRef>,
    /// The coarse-grained stress field.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<TableRef>,
    /// The force histogram.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_histogram: Option<TableRef>,
    /// The theory's tables.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theory: Option<TheoryTables>,
    /// The point response's heat map (written with the pictures).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<TableRef>,
    /// CSV tables not written: more than [`CSV_MAX_ROWS`] rows (their `.npy` file has them).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub csv_skipped: Vec<String>,
}

/// The heat map of a point response, borrowed for writing: σzz on the grid `z × x`, row-major
/// (one row per depth).
#[derive(Clone, Copy, Debug)]
pub struct ResponseTable<'a> {
    /// Depths of the rows.
    pub z: &'a [f64],
    /// Positions of the columns.
    pub x: &'a [f64],
    /// σzz, `z.len() × x.len()` values, depth outer.
    pub sigma_zz: &'a [f64],
}

impl npy::Rows for ResponseTable<'_> {
    fn rows(&self) -> usize {
        self.sigma_zz
            .len()
            .min(self.z.len().saturating_mul(self.x.len()))
    }
    fn cols(&self) -> usize {
        3
    }
    fn row(&self, i: usize, out: &mut [f64]) {
        let nx = self.x.len().max(1);
        out[0] = self.z[i / nx];
        out[1] = self.x[i % nx];
        out[2] = self.sigma_zz[i];
    }
}

/// A table's reference, its CSV twin decided by its row count.
fn table(npy: String, cols: &[Column], rows: usize, csv: Option<String>) -> TableRef {
    TableRef {
        npy,
        columns: cols.iter().map(|c| c.name).collect(),
        shape: [rows, cols.len()],
        csv: csv.filter(|_| rows <= CSV_MAX_ROWS),
        grid: None,
        vti: None,
    }
}

/// The columns of a profile's `.npy` table.
pub fn profile_npy_columns(p: &crate::engine::Profile) -> Vec<Column> {
    let mut cols = units::PROFILE_NPY_COLUMNS.to_vec();
    if p.sigma_zz_stderr.is_some() && p.sigma_xz_stderr.is_some() {
        cols.extend(units::PROFILE_STDERR_COLUMNS);
    }
    cols
}

fn histogram_columns(h: &super::HistogramDoc) -> Vec<Column> {
    let mut cols = units::HISTOGRAM_NPY_COLUMNS.to_vec();
    if h.theory.is_some() {
        cols.push(units::HISTOGRAM_THEORY_COLUMN);
    }
    cols
}

/// What `doc` writes: the `arrays` block (without a response; [`with_response`] adds it) and
/// the `units.tables` entries of every file, `(file, columns)`, in writing order.
pub(super) fn block(doc: &ResultDoc) -> (ArraysBlock, Vec<(String, Vec<Column>)>) {
    let mut listing = Vec::new();
    let mut skipped = Vec::new();
    let mut note = |t: &TableRef, npy_cols: Vec<Column>, csv_cols: Vec<Column>, csv: &str| {
        match &t.csv {
            Some(c) => listing.push((c.clone(), csv_cols)),
            None => skipped.push(csv.to_string()),
        }
        listing.push((t.npy.clone(), npy_cols));
    };
    let profile = |p: &crate::engine::Profile, npy: String, csv: String| {
        table(npy, &profile_npy_columns(p), p.x.len(), Some(csv))
    };
    let base = profile(&doc.base, BASE_NPY.into(), BASE_CSV.into());
    note(
        &base,
        profile_npy_columns(&doc.base),
        super::profile_columns(&doc.base),
        BASE_CSV,
    );
    let mut profiles = Vec::new();
    for p in &doc.profiles {
        let csv = io::profile_csv_name(p.layer);
        let t = profile(p, io::profile_npy_name(p.layer), csv.clone());
        note(&t, profile_npy_columns(p), super::profile_columns(p), &csv);
        profiles.push(t);
    }
    let mut values: usize = std::iter::once(&base)
        .chain(&profiles)
        .map(|t| t.shape[0] * t.shape[1])
        .sum();
    let mut more = Vec::new();
    let row_forces: Vec<TableRef> = doc
        .row_forces
        .iter()
        .map(|r| {
            let t = table(
                io::row_forces_npy_name(r.layer),
                &units::ROW_FORCE_COLUMNS,
                r.x.len(),
                None,
            );
            more.push((t.npy.clone(), units::ROW_FORCE_COLUMNS.to_vec()));
            t
        })
        .collect();
    let force_histogram = doc.force_histogram.as_ref().map(|h| {
        let cols = histogram_columns(h);
        let t = table(
            FORCE_HISTOGRAM_NPY.into(),
            &cols,
            h.counts.len(),
            Some(FORCE_HISTOGRAM_CSV.into()),
        );
        note(
            &t,
            cols,
            units::HISTOGRAM_COLUMNS.to_vec(),
            FORCE_HISTOGRAM_CSV,
        );
        t
    });
    let field = doc.field.as_ref().map(|f| {
        let mut t = table(
            FIELD_NPY.into(),
            &units::FIELD_COLUMNS,
            f.len(),
            Some(FIELD_CSV.into()),
        );
        t.vti = vti::field_grid(f).map(|_| FIELD_VTI.to_string());
        note(
            &t,
            units::FIELD_COLUMNS.to_vec(),
            units::FIELD_COLUMNS.to_vec(),
            FIELD_CSV,
        );
        t
    });
    let theory = doc
        .theory
        .as_ref()
        .and_then(|t| t.base_profile.as_ref())
        .map(|b| {
            let t = table(
                THEORY_BASE_NPY.into(),
                &units::THEORY_PROFILE_COLUMNS,
                b.x.len(),
                None,
            );
            more.push((t.npy.clone(), units::THEORY_PROFILE_COLUMNS.to_vec()));
            TheoryTables { base_profile: t }
        });
    values += row_forces
        .iter()
        .chain(&force_histogram)
        .chain(&field)
        .chain(theory.as_ref().map(|t| &t.base_profile))
        .map(|t| t.shape[0] * t.shape[1])
        .sum::<usize>();
    listing.extend(more);
    let block = ArraysBlock {
        inline: values <= INLINE_MAX_VALUES,
        values,
        inline_max_values: INLINE_MAX_VALUES,
        csv_max_rows: CSV_MAX_ROWS,
        format: NPY_FORMAT,
        base,
        profiles,
        row_forces,
        field,
        force_histogram,
        theory,
        response: None,
        csv_skipped: skipped,
    };
    (block, listing)
}

/// The heat map's reference and its `units.tables` entries.
pub(super) fn response_ref(r: &ResponseTable<'_>) -> (TableRef, Vec<(String, Vec<Column>)>) {
    let rows = npy::Rows::rows(r);
    let mut t = table(
        RESPONSE_NPY.into(),
        &units::RESPONSE_COLUMNS,
        rows,
        Some(RESPONSE_CSV.into()),
    );
    t.grid = Some([r.z.len(), r.x.len()]);
    let mut listing = Vec::new();
    if let Some(c) = &t.csv {
        listing.push((c.clone(), units::RESPONSE_COLUMNS.to_vec()));
    }
    listing.push((t.npy.clone(), units::RESPONSE_COLUMNS.to_vec()));
    (t, listing)
}

/// The heat map's CSV: `z,x,sigma_zz`, one row per cell, depth outer.
pub fn response_csv(r: &ResponseTable<'_>) -> String {
    use crate::units::csv_number as n;
    let mut s = units::header(&units::RESPONSE_COLUMNS) + "\n";
    let mut row = [0.0; 3];
    for i in 0..npy::Rows::rows(r) {
        npy::Rows::row(r, i, &mut row);
        s += &format!("{},{},{}\n", n(row[0]), n(row[1]), n(row[2]));
    }
    s
}

fn write_npy(dir: &Path, name: &str, t: &dyn npy::Rows) -> Result<PathBuf, WriteError> {
    let path = dir.join(name);
    write_file_with(&path, |w| npy::write(w, t))?;
    Ok(path)
}

fn columns(cols: Vec<&[f64]>) -> npy::Columns<'_> {
    npy::Columns(cols.into_iter().map(Cow::Borrowed).collect())
}

fn profile_rows(p: &crate::engine::Profile) -> npy::Columns<'_> {
    let mut c = vec![
        &p.x[..],
        &p.sigma_zz,
        &p.sigma_xz,
        &p.force_z,
        &p.force_x,
        &p.cell_width,
    ];
    if let (Some(a), Some(b)) = (&p.sigma_zz_stderr, &p.sigma_xz_stderr) {
        c.extend([&a[..], &b[..]]);
    }
    columns(c)
}

/// Write every table `doc.arrays` lists into `dir` (the `.npy` files, the CSV twins it keeps,
/// `field.vti`), in the order of `units.tables`; returns their paths.
pub(super) fn write_tables(
    dir: &Path,
    doc: &ResultDoc,
    response: Option<&ResponseTable<'_>>,
) -> Result<Vec<PathBuf>, WriteError> {
    let a = &doc.arrays;
    let mut out = Vec::new();
    let mut csv = |t: &TableRef, text: &dyn Fn() -> String| -> Result<(), WriteError> {
        if let Some(name) = &t.csv {
            let path = dir.join(name);
            write_file(&path, text().as_bytes())?;
            out.push(path);
        }
        Ok(())
    };
    csv(&a.base, &|| super::profile_csv(&doc.base))?;
    let mut npys = vec![write_npy(dir, &a.base.npy, &profile_rows(&doc.base))?];
    for (t, p) in a.profiles.iter().zip(&doc.profiles) {
        csv(t, &|| super::profile_csv(p))?;
        npys.push(write_npy(dir, &t.npy, &profile_rows(p))?);
    }
    if let (Some(t), Some(h)) = (&a.force_histogram, &doc.force_histogram) {
        csv(t, &|| super::histogram_csv(h))?;
        let n = h.counts.len();
        let edges = crate::arrays::row_major(&h.edges);
        let (v, density) = (
            crate::arrays::row_major(&h.v),
            crate::arrays::row_major(&h.density),
        );
        let counts: Vec<f64> = h.counts.iter().map(|&c| c as f64).collect();
        let mut cols: Vec<Cow<'_, [f64]>> = vec![
            Cow::Borrowed(edges.get(..n).unwrap_or(&[])),
            Cow::Borrowed(edges.get(1..n + 1).unwrap_or(&[])),
            v,
            Cow::Owned(counts),
            density,
        ];
        if let Some(th) = &h.theory {
            cols.push(crate::arrays::row_major(th));
        }
        npys.push(write_npy(dir, &t.npy, &npy::Columns(cols))?);
    }
    if let (Some(t), Some(f)) = (&a.field, &doc.field) {
        csv(t, &|| f.csv())?;
        let values = crate::arrays::row_major(f.bins());
        let rows = npy::RowMajor {
            values: &values,
            cols: units::FIELD_COLUMNS.len(),
        };
        npys.push(write_npy(dir, &t.npy, &rows)?);
        if let Some(name) = &t.vti {
            let path = dir.join(name);
            write_file_with(&path, |w| vti::write_field(w, f).map(|_| ()))?;
            npys.push(path);
        }
    }
    if let (Some(t), Some(r)) = (&a.response, response) {
        csv(t, &|| response_csv(r))?;
        npys.push(write_npy(dir, &t.npy, r)?);
    }
    for (t, r) in a.row_forces.iter().zip(&doc.row_forces) {
        npys.push(write_npy(dir, &t.npy, &columns(vec![&r.x, &r.r]))?);
    }
    if let (Some(t), Some(b)) = (
        &a.theory,
        doc.theory.as_ref().and_then(|t| t.base_profile.as_ref()),
    ) {
        let rows = columns(vec![&b.x, &b.sigma_zz, &b.sigma_xz, &b.sigma_xx]);
        npys.push(write_npy(dir, &t.base_profile.npy, &rows)?);
    }
    out.extend(npys);
    Ok(out)
}
