//! The response heat map of a point load (`response.svg`, `response_sigma_zz.csv`): σzz of
//! the recorded layers on a regular (depth × x) grid whose cells sit on the grains' own
//! positions, with the predicted rays.
//!
//! **Cells on the grains.** Each grain stands for the σzz over its own cell, one column
//! spacing `s` wide and centred on it. Where every recorded layer has its grains on one
//! column grid (a non-staggered lattice), the heat map's cells are those cells. On a staggered
//! lattice (every other layer shifted by half a spacing, e.g. rectified Trollope's) the grid is
//! half a spacing fine and each grain fills the two half-cells of its own cell, so every cell
//! of a row inside the layer's extent holds the σzz of the grain it belongs to: no cell between
//! grains reads 0 inside a ray. Generally, a cell takes the value of the nearest grain of its
//! layer when its centre lies within that grain's cell, and 0 only outside the layer.

use super::{is_point_response, predicted_rays, recording_scenario};
use crate::arrays::row_major;
use crate::engine::{Outcome, Profile};
use crate::scenario::{Scenario, Valid};
use ndarray::{s, Array2};
use std::path::{Path, PathBuf};
use svgplot::{heatmap, Axis, ColorScale, Heatmap, PlotError};

/// σzz of a point-load response on a regular (depth × x) grid, for the heat map.
///
/// Lengths are in layer spacings, σzz in force / length.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseField {
    /// Cell centres: the lattice's columns (spacing: its column spacing), or half-spacing
    /// cells on a staggered lattice (see the module docs).
    pub x: Vec<f64>,
    /// Depths: a few rows above and at the load's layer (zero: nothing crosses above the load),
    /// then the recorded layers below it.
    pub z: Vec<f64>,
    /// σzz, layers × sites: shape `(z.len(), x.len())`, `sigma_zz[[k, i]]` at `(x[i], z[k])`
    /// (axis 0 the depth, axis 1 x; row-major, one row per depth).
    pub sigma_zz: Array2<f64>,
    /// Where the numbers come from, for titles (`"lattice"`, `"exact ensemble mean"`).
    pub source: &'static str,
}

/// Build the heat-map field from an outcome of [`recording_scenario`]`(sc)` and cut the
/// outcome's profiles back to the ones `sc` asks for. `None` unless `sc` is a point-load
/// response.
pub fn take_field(sc: &Scenario, out: &mut Outcome) -> Option<ResponseField> {
    let field = if is_point_response(sc) {
        let mut rows: Vec<&Profile> = out.profiles.iter().collect();
        rows.push(&out.base);
        rows.sort_by_key(|p| p.layer);
        rows.dedup_by_key(|p| p.layer);
        grid_field(sc, &rows, out.column_spacing, "lattice")
    } else {
        None
    };
    out.profiles
        .retain(|p| sc.output.profiles.contains(&p.layer));
    field
}

/// The heat-map field of a noisy point-load response: the exact ensemble-mean recursion at the
/// heat-map layers. `None` unless `sc` is a point-load response (or the recursion fails).
pub fn mean_field(sc: &Valid) -> Option<ResponseField> {
    if !is_point_response(sc) {
        return None;
    }
    let mut o = crate::mean_response::exact_mean(&recording_scenario(sc)).ok()?;
    let mut f = take_field(sc, &mut o)?;
    f.source = "exact ensemble mean";
    Some(f)
}

/// Column offsets of the recorded layers relative to the first grid column, as fractions of a
/// spacing in `[0, 1)`: 0 for a layer on the grid.
fn layer_offsets(rows: &[&&Profile], lo: f64, spacing: f64) -> Vec<f64> {
    rows.iter()
        .filter_map(|p| p.x.first())
        .map(|&x0| ((x0 - lo) / spacing).rem_euclid(1.0))
        .collect()
}

/// σzz of the grain of profile `p` whose cell (`spacing` wide, centred on it) holds `c`, else
/// 0 (outside the layer). `p.x` is increasing.
fn grain_value(p: &Profile, c: f64, spacing: f64) -> f64 {
    let i = p.x.partition_point(|&x| x < c);
    let near = [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter(|&j| j < p.x.len())
        .min_by(|&a, &b| (p.x[a] - c).abs().total_cmp(&(p.x[b] - c).abs()));
    match near {
        Some(j) if (p.x[j] - c).abs() <= 0.5 * spacing * (1.0 + 1e-9) => {
            p.sigma_zz.get(j).copied().unwrap_or(0.0)
        }
        _ => 0.0,
    }
}

fn grid_field(
    sc: &Scenario,
    rows: &[&Profile],
    spacing: f64,
    source: &'static str,
) -> Option<ResponseField> {
    let z0 = sc.load.point_loads[0].layer as f64 * (rows[0].z / rows[0].layer.max(1) as f64);
    let below: Vec<&&Profile> = rows.iter().filter(|p| p.z > z0).collect();
    // The x extent where the response is not negligible (|σzz| > 1e-6 of its maximum), with a
    // margin of two spacings and 5 % of its width: a wide slab's empty parts are not gridded.
    let max = below
        .iter()
        .flat_map(|p| p.sigma_zz.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let live = |v: f64| max == 0.0 || v.abs() > 1e-6 * max;
    let (a, b) = below
        .iter()
        .flat_map(|p| p.x.iter().zip(&p.sigma_zz))
        .filter(|(_, &v)| live(v))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (&x, _)| {
            (a.min(x), b.max(x))
        });
    let (lo_all, hi_all) = rows
        .iter()
        .flat_map(|p| p.x.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !(lo_all.is_finite() && hi_all.is_finite() && spacing > 0.0) {
        return None;
    }
    let margin = 2.0 * spacing + 0.05 * (b - a).max(0.0);
    let (lo, hi) = if a <= b {
        // whole spacings from the lattice's first column, so the grid stays on the grains
        let k0 = ((a - margin - lo_all) / spacing).floor().max(0.0);
        let k1 = ((b + margin - lo_all) / spacing).ceil();
        (lo_all + k0 * spacing, (lo_all + k1 * spacing).min(hi_all))
    } else {
        (lo_all, hi_all)
    };
    // One cell per grain when every layer sits on the grid, else half-spacing cells.
    let on_grid = layer_offsets(&below, lo_all, spacing)
        .iter()
        .all(|&o| !(1e-6..=1.0 - 1e-6).contains(&o));
    let (step, first) = if on_grid {
        (spacing, lo)
    } else {
        (0.5 * spacing, lo - 0.25 * spacing)
    };
    let last = if on_grid { hi } else { hi + 0.75 * spacing };
    let nx = ((last - first) / step).round() as usize + 1;
    let x: Vec<f64> = (0..nx).map(|i| first + i as f64 * step).collect();
    // A few zero rows above the load keep it (and a horizontal ray through it) off the frame.
    let dz = rows
        .iter()
        .map(|p| p.z - z0)
        .find(|&d| d > 0.0)
        .unwrap_or(1.0);
    let pad = (rows.len() / 40).max(1);
    let mut z: Vec<f64> = (0..=pad).rev().map(|k| z0 - k as f64 * dz).collect();
    z.extend(below.iter().map(|p| p.z));
    if z.len() < 2 {
        return None;
    }
    // the pad rows stay zero; each recorded layer below the load fills its row
    let mut v = Array2::zeros((z.len(), nx));
    for (p, mut row) in below.iter().zip(v.rows_mut().into_iter().skip(pad + 1)) {
        for (cell, &c) in row.iter_mut().zip(&x) {
            *cell = grain_value(p, c, spacing);
        }
    }
    Some(crop_field(ResponseField {
        x,
        z,
        sigma_zz: v,
        source,
    }))
}

/// Keep the columns where the response is not negligible (|σzz| > 1e-6 of its maximum), with a
/// margin of 5 % of the width on either side.
fn crop_field(f: ResponseField) -> ResponseField {
    let nx = f.x.len();
    let max = f.sigma_zz.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max == 0.0 {
        return f;
    }
    let mut first = nx;
    let mut last = 0;
    for row in f.sigma_zz.rows() {
        for (i, v) in row.iter().enumerate() {
            if v.abs() > 1e-6 * max {
                first = first.min(i);
                last = last.max(i);
            }
        }
    }
    if first > last {
        return f;
    }
    let margin = ((last - first + 1) / 20).max(2);
    let a = first.saturating_sub(margin);
    let b = (last + margin).min(nx - 1);
    // a fresh row-major array of the kept columns
    let mut sigma_zz = Array2::zeros((f.z.len(), b - a + 1));
    sigma_zz.assign(&f.sigma_zz.slice(s![.., a..=b]));
    ResponseField {
        x: f.x[a..=b].to_vec(),
        z: f.z,
        sigma_zz,
        source: f.source,
    }
}

/// Draw `response.svg`: the field on a logarithmic colour scale with the predicted rays;
/// `subtitle` ([`super::subtitle`]) is appended to the title.
pub(super) fn response_plot(
    dir: &Path,
    sc: &Valid,
    f: &ResponseField,
    subtitle: &str,
) -> Result<PathBuf, PlotError> {
    let load = &sc.load.point_loads[0];
    let title = format!(
        "{}: σzz below a point load at x = {}, layer {} ({}){subtitle}",
        sc.name, load.x, load.layer, f.source
    );
    let values = row_major(&f.sigma_zz);
    let mut map = Heatmap {
        x_axis: Axis::new("x").with_unit("layer spacings"),
        z_axis: Axis::new("depth z").with_unit("layer spacings"),
        value_label: "σzz [force / length]".into(),
        ..Heatmap::new(title, &f.x, &f.z, &values)
    };
    map.width = 1000;
    map.height = 640;
    // Sharp rays and diffusing ones differ by orders of magnitude: a logarithmic colour scale
    // over three decades shows both (signed, on a diverging map, where σzz < 0).
    map.scale = ColorScale::Log { decades: 3.0 };
    for r in predicted_rays(sc) {
        map = map.with_ray(r);
    }
    let path = dir.join("response.svg");
    heatmap(&path, &map)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The heat map's axis order: `sigma_zz[[k, i]]` is σzz at depth `z[k]` and `x[i]`, read
    /// off the recorded profiles; `response_sigma_zz.csv` lists it row-major (z outer, x inner),
    /// as it did when the grid was a flat `Vec`.
    #[test]
    fn response_field_is_depths_by_x() {
        let sc = Scenario::from_json_str(
            r#"{"lattice": {"kind": "slab", "width": 41, "layers": 12}, "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5},
                "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 2, "fz": 1}]}}"#,
        )
        .unwrap()
        .validate()
        .unwrap();
        let mut out = crate::engine::propagate(&recording_scenario(&sc)).unwrap();
        let mut rows: Vec<Profile> = out.profiles.clone();
        rows.push(out.base.clone());
        let f = take_field(&sc, &mut out).unwrap();
        assert_eq!(f.sigma_zz.dim(), (f.z.len(), f.x.len()));
        assert!(f.sigma_zz.is_standard_layout());
        assert!(f.x.len() < 41, "cropped: {}", f.x.len());
        let mut checked = 0;
        for p in rows.iter().filter(|p| p.z > f.z[0]) {
            let k = f.z.iter().position(|&z| z == p.z).unwrap();
            for (i, &x) in f.x.iter().enumerate() {
                let j = p.x.iter().position(|&px| (px - x).abs() < 1e-9).unwrap();
                assert_eq!(f.sigma_zz[[k, i]], p.sigma_zz[j], "z = {}, x = {x}", p.z);
                checked += 1;
            }
        }
        assert!(checked > 100);
        // the rows above the load are zero
        assert!(f.sigma_zz.row(0).iter().all(|&v| v == 0.0));
        let csv = crate::report::tables::response_csv(&crate::report::ResponseTable {
            z: &f.z,
            x: &f.x,
            sigma_zz: f.sigma_zz.as_slice().unwrap(),
        });
        let flat = row_major(&f.sigma_zz);
        let nx = f.x.len();
        let mut old = String::from("z,x,sigma_zz\n");
        for (k, z) in f.z.iter().enumerate() {
            for (i, x) in f.x.iter().enumerate() {
                old += &format!(
                    "{},{},{}\n",
                    crate::units::csv_number(*z),
                    crate::units::csv_number(*x),
                    crate::units::csv_number(flat[k * nx + i])
                );
            }
        }
        assert_eq!(csv, old);
    }

    /// Cropping keeps the same columns of every depth as the flat-`Vec` crop did.
    #[test]
    fn crop_keeps_the_responding_columns() {
        let (nz, nx) = (3, 60);
        let x: Vec<f64> = (0..nx).map(|i| i as f64 - 30.0).collect();
        let z = vec![0.0, 1.0, 2.0];
        let flat: Vec<f64> = (0..nz * nx)
            .map(|q| {
                let (k, i) = (q / nx, q % nx);
                if (25..=27 + k).contains(&i) {
                    (q + 1) as f64
                } else {
                    0.0
                }
            })
            .collect();
        let f = ResponseField {
            x: x.clone(),
            z: z.clone(),
            sigma_zz: Array2::from_shape_vec((nz, nx), flat.clone()).unwrap(),
            source: "lattice",
        };
        let c = crop_field(f);
        // columns 25 ..= 29 respond, margin 2
        let (a, b) = (23, 31);
        assert_eq!(c.x, x[a..=b].to_vec());
        assert_eq!(c.z, z);
        let old: Vec<f64> = flat
            .chunks_exact(nx)
            .flat_map(|row| row[a..=b].iter().copied())
            .collect();
        assert_eq!(row_major(&c.sigma_zz).as_ref(), old.as_slice());
        assert_eq!(c.sigma_zz.dim(), (nz, b - a + 1));
        assert_eq!(c.sigma_zz[[2, 29 - a]], (2 * nx + 29 + 1) as f64);
    }
}
