//! NumPy `.npy` files: format version 1.0, one 2-D array of little-endian `f8` in C (row-major)
//! order, shape `(rows, columns)`.
//!
//! The file is the 6-byte magic `\x93NUMPY`, the version bytes `1 0`, the header length (`u16`,
//! little-endian), the header (a Python dict literal
//! `{'descr': '<f8', 'fortran_order': False, 'shape': (R, C), }` padded with spaces and ended by
//! `\n`, so that the data starts at a multiple of 64 bytes), then `R × C` values, row by row.
//! `numpy.load` reads it as it is (and `numpy.load(path, mmap_mode="r")` maps it without reading).
//!
//! Written by hand rather than through `ndarray-npy`: the tables are streamed from the result's
//! columns (a profile holds one `Vec` per column) without building a row-major copy first, and
//! the crate would raise the minimum Rust version (1.88 against this crate's 1.85).

use std::borrow::Cow;
use std::io::{self, Write};

/// The magic string every `.npy` file starts with.
pub const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// The data of a 2-D `<f8` array start at a multiple of this many bytes.
pub const ALIGN: usize = 64;

/// The header of a `rows × cols` array of `<f8` in C order: magic, version 1.0, header length,
/// the dict padded with spaces to [`ALIGN`] and ended by a newline.
pub fn header(rows: usize, cols: usize) -> Vec<u8> {
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    let prefix = MAGIC.len() + 2 + 2;
    let unpadded = prefix + dict.len() + 1;
    let pad = (ALIGN - unpadded % ALIGN) % ALIGN;
    // the dict of two integers is under 100 bytes: the length always fits the u16 of v1.0
    let len = (dict.len() + pad + 1) as u16;
    let mut h = Vec::with_capacity(unpadded + pad);
    h.extend_from_slice(MAGIC);
    h.extend_from_slice(&[1, 0]);
    h.extend_from_slice(&len.to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h.resize(h.len() + pad, b' ');
    h.push(b'\n');
    h
}

/// A table to write: its shape and a way to read one row.
pub trait Rows {
    /// Number of rows.
    fn rows(&self) -> usize;
    /// Number of columns.
    fn cols(&self) -> usize;
    /// Fill `out` (`cols()` long) with row `i`.
    fn row(&self, i: usize, out: &mut [f64]);
    /// Fill `out` (`n × cols()` long, row-major) with rows `i .. i + n`.
    fn rows_into(&self, i: usize, n: usize, out: &mut [f64]) {
        let c = self.cols();
        for (k, o) in out.chunks_exact_mut(c.max(1)).take(n).enumerate() {
            self.row(i + k, o);
        }
    }
}

/// A table given as equally long columns (the profile's `Vec`s, say; a missing value of a
/// shorter column reads as NaN).
pub struct Columns<'a>(pub Vec<Cow<'a, [f64]>>);

impl Rows for Columns<'_> {
    fn rows(&self) -> usize {
        self.0.first().map_or(0, |c| c.len())
    }
    fn cols(&self) -> usize {
        self.0.len()
    }
    fn row(&self, i: usize, out: &mut [f64]) {
        for (o, c) in out.iter_mut().zip(&self.0) {
            *o = c.get(i).copied().unwrap_or(f64::NAN);
        }
    }
    fn rows_into(&self, i: usize, n: usize, out: &mut [f64]) {
        // column by column: one strided pass per column instead of a call per row
        let cols = self.0.len();
        for (j, c) in self.0.iter().enumerate() {
            let have = c.get(i..).map_or(&[][..], |v| &v[..n.min(v.len())]);
            let slots = out.iter_mut().skip(j).step_by(cols.max(1)).take(n);
            for (k, o) in slots.enumerate() {
                *o = have.get(k).copied().unwrap_or(f64::NAN);
            }
        }
    }
}

/// A table already laid out row-major (`values.len() = rows × cols`).
pub struct RowMajor<'a> {
    /// The values, row by row.
    pub values: &'a [f64],
    /// Columns per row (at least 1).
    pub cols: usize,
}

impl Rows for RowMajor<'_> {
    fn rows(&self) -> usize {
        self.values.len() / self.cols.max(1)
    }
    fn cols(&self) -> usize {
        self.cols
    }
    fn row(&self, i: usize, out: &mut [f64]) {
        let c = self.cols;
        out.copy_from_slice(&self.values[i * c..(i + 1) * c]);
    }
    fn rows_into(&self, i: usize, n: usize, out: &mut [f64]) {
        let c = self.cols;
        out[..n * c].copy_from_slice(&self.values[i * c..(i + n) * c]);
    }
}

/// Write `t` as a `.npy` file (header and data) into `w`.
pub fn write<W: Write + ?Sized>(w: &mut W, t: &dyn Rows) -> io::Result<()> {
    let (rows, cols) = (t.rows(), t.cols());
    w.write_all(&header(rows, cols))?;
    if cols == 0 {
        return Ok(());
    }
    // blocks of about 64 KiB: the rows gathered as floats, then their little-endian bytes
    let per = ((1usize << 13) / cols).max(1);
    let mut vals = vec![0.0; per * cols];
    let mut buf = vec![0u8; per * cols * 8];
    let mut i = 0;
    while i < rows {
        let n = per.min(rows - i);
        let v = &mut vals[..n * cols];
        t.rows_into(i, n, v);
        let b = &mut buf[..n * cols * 8];
        for (o, x) in b.chunks_exact_mut(8).zip(v.iter()) {
            o.copy_from_slice(&x.to_le_bytes());
        }
        w.write_all(b)?;
        i += n;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks of rows give the bytes of the rows one by one, across block boundaries, with a
    /// shorter column read as NaN.
    #[test]
    fn blocks_are_rows() {
        let a: Vec<f64> = (0..20_003).map(|i| i as f64 * 0.25 - 7.0).collect();
        let b: Vec<f64> = (0..20_003).map(|i| (i as f64).sqrt()).collect();
        let c: Vec<f64> = (0..19_000).map(|i| -(i as f64)).collect();
        let t = Columns(vec![
            Cow::Borrowed(&a),
            Cow::Borrowed(&b),
            Cow::Borrowed(&c),
        ]);
        let mut out = Vec::new();
        write(&mut out, &t).unwrap();
        let mut expected = header(20_003, 3);
        let mut row = [0.0; 3];
        for i in 0..20_003 {
            t.row(i, &mut row);
            for v in row {
                expected.extend_from_slice(&v.to_le_bytes());
            }
        }
        assert_eq!(out, expected);
        let values: Vec<f64> = (0..3 * 5000).map(|i| i as f64).collect();
        let mut rm = Vec::new();
        write(
            &mut rm,
            &RowMajor {
                values: &values,
                cols: 3,
            },
        )
        .unwrap();
        let mut expected = header(5000, 3);
        for v in &values {
            expected.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(rm, expected);
    }

    /// The header is 64-byte aligned, ends in a newline and names the shape; the data follow
    /// row by row as little-endian f8.
    #[test]
    fn layout() {
        for (rows, cols) in [(0, 0), (3, 2), (2_000_001, 8), (usize::MAX, 7)] {
            let h = header(rows, cols);
            assert_eq!(h.len() % ALIGN, 0);
            assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
            let len = u16::from_le_bytes([h[8], h[9]]) as usize;
            assert_eq!(10 + len, h.len());
            assert_eq!(*h.last().unwrap(), b'\n');
            let text = std::str::from_utf8(&h[10..]).unwrap();
            assert!(text.starts_with(&format!(
                "{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}"
            )));
        }
        let (a, b) = ([1.0, -2.5, f64::NAN], [0.1, 1e-300, f64::INFINITY]);
        let mut out = Vec::new();
        write(
            &mut out,
            &Columns(vec![Cow::Borrowed(&a), Cow::Borrowed(&b)]),
        )
        .unwrap();
        let data = &out[header(3, 2).len()..];
        let read: Vec<f64> = data
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(read.len(), 6);
        for (i, v) in [1.0, 0.1, -2.5, 1e-300, f64::NAN, f64::INFINITY]
            .iter()
            .enumerate()
        {
            assert_eq!(read[i].to_bits(), v.to_bits(), "{i}");
        }
        let mut rm = Vec::new();
        let flat = [1.0, 0.1, -2.5, 1e-300, f64::NAN, f64::INFINITY];
        write(
            &mut rm,
            &RowMajor {
                values: &flat,
                cols: 2,
            },
        )
        .unwrap();
        assert_eq!(rm, out);
    }
}
