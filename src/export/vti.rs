//! The coarse-grained stress field as VTK XML ImageData (`field.vti`, for ParaView and VisIt).
//!
//! The bins of a [`StressField`] sit on a regular grid: bin `(k, j)` has its centre at
//! `x = (j + ½) w`, `z = k L + L/2` (`w` the bin width, `L` = `bin_layers`; see
//! [`crate::coarse_graining`]). The file holds that grid as **point data at the bin centres**:
//!
//! - VTK's x is the lattice's x; VTK's y is **−z** (height, the depth negated), so the pile stands
//!   upright in ParaView's default view. `Origin` is the deepest row's leftmost centre
//!   `((j_min + ½) w, −(k_max L + L/2), 0)`, `Spacing` is `(w, L, 1)`, `WholeExtent`
//!   `0 nx−1 0 ny−1 0 0` (`nx` bins across the widest row, `ny` rows). Point `(i, m)` (VTK order:
//!   i fastest) is bin `j = j_min + i` of row `k = k_max − m`.
//! - Arrays (`Float64`, one component): `sigma_zz`, `sigma_xx`, `sigma_xz`, `fill`,
//!   `mobilised_deg`. A grid point with no bin (outside a wedge's rows) is NaN in every array;
//!   `mobilised_deg` is NaN where the angle is undefined (a bin without stress; `null` in
//!   result.json, an empty field in field.csv).
//! - When `layers` is not a multiple of `bin_layers`, the deepest row holds fewer layers
//!   (`L_k`): its grid point sits at the nominal centre `k L + L/2`, its bins' own centre is
//!   `k L + L_k/2` (field.npy and field.csv have that one).
//!
//! Encoding: `format="binary"` (base64 of a `UInt64` byte count followed by the little-endian
//! values, encoded together), `header_type="UInt64"`, no compression: about 11 bytes per value.

use crate::coarse_graining::StressField;
use std::io::{self, Write};

/// The grid the field's bins lie on (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct FieldGrid {
    /// Points along x.
    pub nx: usize,
    /// Points along VTK's y (rows of bins).
    pub ny: usize,
    /// VTK coordinates of point `(0, 0)`: the deepest row's leftmost centre, y = −z.
    pub origin: [f64; 2],
    /// Distance between points: the bin width and `bin_layers`.
    pub spacing: [f64; 2],
    /// The VTK point id (`i + nx·m`) of each bin, in the field's bin order.
    pub point: Vec<usize>,
}

/// The grid of `f`'s bins; `None` for a field without bins.
pub fn field_grid(f: &StressField) -> Option<FieldGrid> {
    if f.is_empty() || f.bin_width.is_nan() || f.bin_width <= 0.0 || f.bin_layers == 0 {
        return None;
    }
    let (w, l) = (f.bin_width, f.bin_layers as f64);
    let cols: Vec<i64> = f.x().iter().map(|x| (x / w - 0.5).round() as i64).collect();
    let rows: Vec<i64> = f.z().iter().map(|z| (z / l).floor() as i64).collect();
    let (jmin, jmax) = (*cols.iter().min()?, *cols.iter().max()?);
    let (kmin, kmax) = (*rows.iter().min()?, *rows.iter().max()?);
    let nx = usize::try_from(jmax - jmin + 1).ok()?;
    let ny = usize::try_from(kmax - kmin + 1).ok()?;
    let point = cols
        .iter()
        .zip(&rows)
        .map(|(j, k)| (j - jmin) as usize + nx * (kmax - k) as usize)
        .collect();
    Some(FieldGrid {
        nx,
        ny,
        origin: [(jmin as f64 + 0.5) * w, -(kmax as f64 * l + 0.5 * l)],
        spacing: [w, l],
        point,
    })
}

/// The arrays of `field.vti`, in file order, with their columns in [`StressField::bins`].
pub const ARRAYS: [(&str, usize); 5] = [
    ("sigma_zz", StressField::SIGMA_ZZ),
    ("sigma_xx", StressField::SIGMA_XX),
    ("sigma_xz", StressField::SIGMA_XZ),
    ("fill", StressField::FILL),
    ("mobilised_deg", StressField::MOBILISED_DEG),
];

/// Write `f` as VTK XML ImageData into `w`; `Ok(false)` (nothing written) for a field without
/// bins.
pub fn write_field<W: Write + ?Sized>(w: &mut W, f: &StressField) -> io::Result<bool> {
    let Some(g) = field_grid(f) else {
        return Ok(false);
    };
    let ext = format!("0 {} 0 {} 0 0", g.nx - 1, g.ny - 1);
    write!(
        w,
        "<?xml version=\"1.0\"?>\n\
         <!-- forcelattice: the coarse-grained stress field, point data at the bin centres. \
         VTK x = x, VTK y = -z (depth), so the pile stands upright. NaN: no bin at that point \
         (every array), or an undefined angle (mobilised_deg). Lengths in layer spacings, \
         stresses in load unit / layer spacing, mobilised_deg in degrees; see \
         docs/results-format.md. -->\n\
         <VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n\
         \x20 <ImageData WholeExtent=\"{ext}\" Origin=\"{} {} 0\" Spacing=\"{} {} 1\">\n\
         \x20   <Piece Extent=\"{ext}\">\n\
         \x20     <PointData Scalars=\"sigma_zz\">\n",
        g.origin[0], g.origin[1], g.spacing[0], g.spacing[1]
    )?;
    let n = g.nx * g.ny;
    let mut values = vec![f64::NAN; n];
    let mut raw = Vec::with_capacity(8 + 8 * n);
    for (name, col) in ARRAYS {
        values.fill(f64::NAN);
        for (p, v) in g.point.iter().zip(f.column(col)) {
            values[*p] = *v;
        }
        raw.clear();
        raw.extend_from_slice(&((8 * n) as u64).to_le_bytes());
        for v in &values {
            raw.extend_from_slice(&v.to_le_bytes());
        }
        write!(
            w,
            "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"1\" \
             format=\"binary\">"
        )?;
        base64(w, &raw)?;
        writeln!(w, "</DataArray>")?;
    }
    w.write_all(
        b"      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n  \
          </ImageData>\n</VTKFile>\n",
    )?;
    Ok(true)
}

/// The standard base64 alphabet (RFC 4648), with `=` padding.
const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Write `bytes` base64-encoded into `w`, in pieces.
fn base64<W: Write + ?Sized>(w: &mut W, bytes: &[u8]) -> io::Result<()> {
    let mut out = Vec::with_capacity(1 << 16);
    for piece in bytes.chunks(3 * 16384) {
        out.clear();
        for c in piece.chunks(3) {
            let b = [
                c[0],
                c.get(1).copied().unwrap_or(0),
                c.get(2).copied().unwrap_or(0),
            ];
            let v = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
            for (k, shift) in [18, 12, 6, 0].into_iter().enumerate() {
                out.push(if k <= c.len() {
                    ALPHABET[((v >> shift) & 63) as usize]
                } else {
                    b'='
                });
            }
        }
        w.write_all(&out)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RFC 4648's test vectors.
    #[test]
    fn base64_vectors() {
        for (plain, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut out = Vec::new();
            base64(&mut out, plain.as_bytes()).unwrap();
            assert_eq!(String::from_utf8(out).unwrap(), enc);
        }
        // a long input is cut into pieces of whole 3-byte groups: the same text as one piece
        let long: Vec<u8> = (0..200_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let mut out = Vec::new();
        base64(&mut out, &long).unwrap();
        assert_eq!(out.len(), long.len().div_ceil(3) * 4);
        let mut head = Vec::new();
        base64(&mut head, &long[..3 * 16384]).unwrap();
        assert_eq!(&out[..head.len()], &head[..]);
    }
}
