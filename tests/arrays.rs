//! Binary tables and ParaView files: every table of a run is a NumPy `.npy` file that holds the
//! in-memory result bit for bit (read here by an independent header parser), result.json stays
//! under 1 MB at any width (the tables inline only while small), CSV twins of huge tables are
//! skipped and the summary says so, and `field.vti` is VTK XML ImageData whose grid and arrays
//! are the coarse-grained field's (parsed with roxmltree, decoded with the base64 crate).

mod common;
use base64::Engine as _;
use common::*;
use forcelattice::app::{compute, write, ComputeOptions, RunOutput};
use forcelattice::coarse_graining::StressField;
use forcelattice::engine::Profile;
use forcelattice::scenario::{Scenario, Valid};
use serde_json::Value;
use std::path::Path;

/// A `.npy` file read strictly: version 1.0, `<f8`, C order, a 2-D shape, a 64-byte aligned
/// header ending in a newline, exactly rows × columns values after it.
fn read_npy(path: &Path) -> (usize, usize, Vec<f64>) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&b[..6], b"\x93NUMPY", "{}: magic", path.display());
    assert_eq!(&b[6..8], &[1, 0], "{}: version 1.0", path.display());
    let len = u16::from_le_bytes([b[8], b[9]]) as usize;
    let start = 10 + len;
    assert_eq!(
        start % 64,
        0,
        "{}: data not 64-byte aligned",
        path.display()
    );
    let header = std::str::from_utf8(&b[10..start]).unwrap();
    assert!(header.ends_with('\n'));
    let dict = header.trim_end();
    assert!(dict.starts_with('{') && dict.ends_with('}'), "{dict}");
    assert!(dict.contains("'descr': '<f8'"), "{dict}");
    assert!(dict.contains("'fortran_order': False"), "{dict}");
    let shape = &dict[dict.find("'shape': (").unwrap() + 10..];
    let shape = &shape[..shape.find(')').unwrap()];
    let dims: Vec<usize> = shape
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(dims.len(), 2, "{}: 2-D", path.display());
    let data = &b[start..];
    assert_eq!(
        data.len(),
        8 * dims[0] * dims[1],
        "{}: size",
        path.display()
    );
    let v = data
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    (dims[0], dims[1], v)
}

/// Column `name` of a table read by [`read_npy`] whose columns `arrays_entry.columns` names.
fn npy_column(dir: &Path, entry: &Value, name: &str) -> Vec<f64> {
    let (rows, cols, v) = read_npy(&dir.join(entry["npy"].as_str().unwrap()));
    let names: Vec<&str> = entry["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(names.len(), cols);
    assert_eq!(entry["shape"], serde_json::json!([rows, cols]));
    let c = names.iter().position(|n| *n == name).unwrap();
    (0..rows).map(|i| v[i * cols + c]).collect()
}

/// Bit-for-bit equality (NaN equals NaN of the same bits).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn valid(json: &str) -> Valid {
    Scenario::from_json_str(json).unwrap().validate().unwrap()
}

/// Compute and write a scenario into `dir` through the library, as `run` does.
fn run_into(sc: &Valid, dir: &Path, plots: bool) -> (RunOutput, Value) {
    let opts = ComputeOptions {
        pictures: plots,
        repeats: 1,
        ..Default::default()
    };
    let c = compute(sc, &opts, None, &()).unwrap();
    let out = write(sc, dir, c, false, plots).unwrap();
    let r =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    (out, r)
}

/// Every profile column of `p` equals the table `entry` bit for bit.
fn check_profile(dir: &Path, entry: &Value, p: &Profile) {
    for (name, col) in [
        ("x", &p.x),
        ("sigma_zz", &p.sigma_zz),
        ("sigma_xz", &p.sigma_xz),
        ("force_z", &p.force_z),
        ("force_x", &p.force_x),
        ("cell_width", &p.cell_width),
    ] {
        assert!(
            same_bits(&npy_column(dir, entry, name), col),
            "layer {}: {name}",
            p.layer
        );
    }
}

fn check_field(dir: &Path, entry: &Value, f: &StressField) {
    for (c, name) in StressField::COLUMNS.iter().enumerate() {
        let col: Vec<f64> = f.column(c).to_vec();
        assert!(
            same_bits(&npy_column(dir, entry, name), &col),
            "field {name}"
        );
    }
}

/// A million grains wide, a few layers: result.json stays under 1 MB and names the tables, the
/// tables are `.npy` files equal to the in-memory result bit for bit, the CSV twins of the
/// million-row tables are skipped (and the summary says so), the field's small CSV is kept.
#[test]
fn a_wide_run_writes_its_tables_as_npy_and_a_small_result_json() {
    let sc = valid(
        r#"{"name": "wide", "lattice": {"kind": "slab", "width": 1000000, "layers": 6},
            "rule": {"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7},
            "load": {"grain_weight": 1},
            "output": {"profiles": [3], "field": {"bin_layers": 3, "bin_columns": 2000}}}"#,
    );
    let root = tempdir("arrays-wide");
    let dir = root.join("wide");
    let (out, r) = run_into(&sc, &dir, false);
    let size = std::fs::metadata(dir.join("result.json")).unwrap().len();
    assert!(size < 1 << 20, "result.json is {size} bytes");
    let a = &r["arrays"];
    assert_eq!(a["inline"], false);
    assert!(a["values"].as_u64().unwrap() > a["inline_max_values"].as_u64().unwrap());
    // no inline table: only the scalars of each object
    assert!(r["base"].get("x").is_none() && r["base"]["layer"] == 6);
    assert!(r["profiles"][0].get("sigma_zz").is_none());
    assert!(r["field"].get("sigma_zz").is_none() && r["field"]["bin_layers"] == 3);
    assert!(r["theory"]["base_profile"].get("x").is_none());
    let doc = &out.doc;
    assert_eq!(doc.base.x.len(), 1_000_000);
    check_profile(&dir, &a["base"], &doc.base);
    check_profile(&dir, &a["profiles"][0], &doc.profiles[0]);
    check_field(&dir, &a["field"], doc.field.as_ref().unwrap());
    let tb = doc.theory.as_ref().unwrap().base_profile.as_ref().unwrap();
    let t = &a["theory"]["base_profile"];
    for (name, col) in [
        ("x", &tb.x),
        ("sigma_zz", &tb.sigma_zz),
        ("sigma_xz", &tb.sigma_xz),
        ("sigma_xx", &tb.sigma_xx),
    ] {
        assert!(same_bits(&npy_column(&dir, t, name), col), "theory {name}");
    }
    // huge CSV twins skipped, listed, and said in the summary; the small field CSV is written
    assert!(!dir.join("base.csv").exists() && !dir.join("profile_000003.csv").exists());
    assert_eq!(
        a["csv_skipped"],
        serde_json::json!(["base.csv", "profile_000003.csv"])
    );
    assert!(a["base"].get("csv").is_none());
    assert_eq!(a["field"]["csv"], "field.csv");
    assert!(dir.join("field.csv").exists() && dir.join("field.vti").exists());
    assert!(
        out.message
            .contains("base.csv, profile_000003.csv not written"),
        "{}",
        out.message
    );
    assert!(
        out.message.contains("names their .npy files"),
        "{}",
        out.message
    );
    // the units block lists exactly the table files written
    let listed: Vec<&String> = r["units"]["tables"].as_object().unwrap().keys().collect();
    for f in &listed {
        assert!(dir.join(f.as_str()).exists(), "{f} listed, not written");
    }
    for f in ["base.npy", "profile_000003.npy", "field.npy", "field.csv"] {
        assert!(listed.iter().any(|l| *l == f), "{f} not listed");
    }
    // the summary's file list names every file written
    for f in std::fs::read_dir(&dir).unwrap() {
        let name = f.unwrap().file_name().to_string_lossy().to_string();
        assert!(out.message.contains(&name), "{name} not in the summary");
    }
    std::fs::remove_dir_all(&root).ok();
}

/// A small run keeps its tables inline in result.json (as the JSON lists it always had) and
/// writes the same numbers to its `.npy` files; the inline lists and the files agree.
#[test]
fn a_small_run_keeps_inline_lists_and_writes_npy_twins() {
    let sc = valid(
        r#"{"name": "small", "lattice": {"kind": "wedge", "layers": 60,
            "surface_slope": 1.7320508075688772, "construction": "poured"},
            "rule": {"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15},
            "load": {"grain_weight": 1}, "output": {"profiles": [20, 40]}}"#,
    );
    let root = tempdir("arrays-small");
    let dir = root.join("small");
    let (out, r) = run_into(&sc, &dir, false);
    let a = &r["arrays"];
    assert_eq!(a["inline"], true);
    let doc = &out.doc;
    check_profile(&dir, &a["base"], &doc.base);
    for (i, p) in doc.profiles.iter().enumerate() {
        check_profile(&dir, &a["profiles"][i], p);
        assert_eq!(
            a["profiles"][i]["npy"],
            format!("profile_{:06}.npy", p.layer)
        );
    }
    check_field(&dir, &a["field"], doc.field.as_ref().unwrap());
    // the inline lists are the same numbers
    let inline: Vec<f64> = r["base"]["sigma_zz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let file = npy_column(&dir, &a["base"], "sigma_zz");
    assert_eq!(inline.len(), file.len());
    for (x, y) in inline.iter().zip(&file) {
        assert!((x - y).abs() <= 2.0 * f64::EPSILON * x.abs(), "{x} vs {y}");
    }
    assert_eq!(a["base"]["csv"], "base.csv");
    assert!(dir.join("base.csv").exists());
    // the summary names the new files
    for f in ["base.npy", "profile_000020.npy", "field.npy", "field.vti"] {
        assert!(out.message.contains(f), "{f}: {}", out.message);
    }
    std::fs::remove_dir_all(&root).ok();
}

/// The heat map of a point response is a table of the run: `response_sigma_zz.csv` and `.npy`,
/// listed in `units.tables` and `arrays.response` with its grid, equal to each other.
#[test]
fn the_response_heat_map_is_a_listed_table() {
    let sc = valid(
        r#"{"name": "resp", "lattice": {"kind": "slab", "width": 81, "layers": 30},
            "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5},
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 2, "fz": 1}]}}"#,
    );
    let root = tempdir("arrays-response");
    let dir = root.join("resp");
    let (_, r) = run_into(&sc, &dir, true);
    let t = &r["arrays"]["response"];
    assert_eq!(t["npy"], "response_sigma_zz.npy");
    assert_eq!(t["csv"], "response_sigma_zz.csv");
    let tables = &r["units"]["tables"];
    for f in ["response_sigma_zz.csv", "response_sigma_zz.npy"] {
        assert_eq!(tables[f]["sigma_zz"], "stress", "{f}");
        assert_eq!(tables[f]["z"], "length", "{f}");
    }
    let grid = t["grid"].as_array().unwrap();
    let (nz, nx) = (
        grid[0].as_u64().unwrap() as usize,
        grid[1].as_u64().unwrap() as usize,
    );
    let s = npy_column(&dir, t, "sigma_zz");
    assert_eq!(s.len(), nz * nx);
    let csv = std::fs::read_to_string(dir.join("response_sigma_zz.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), s.len());
    let z = npy_column(&dir, t, "z");
    for (i, line) in rows.iter().enumerate() {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(f[2].to_bits(), s[i].to_bits(), "cell {i}");
        assert_eq!(f[0].to_bits(), z[i].to_bits(), "cell {i}");
    }
    // depth outer: z is constant along each row of the grid
    assert!((0..nz).all(|k| z[k * nx..(k + 1) * nx].iter().all(|&v| v == z[k * nx])));
    assert!(s.iter().any(|&v| v > 0.0));
    std::fs::remove_dir_all(&root).ok();
}

/// The values of a VTK `DataArray` with `format="binary"`: base64 of a UInt64 byte count and
/// the little-endian Float64 values, encoded together.
fn data_array(node: roxmltree::Node<'_, '_>) -> Vec<f64> {
    assert_eq!(node.attribute("type"), Some("Float64"));
    assert_eq!(node.attribute("format"), Some("binary"));
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(node.text().unwrap_or("").trim())
        .unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 8 + n);
    bytes[8..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

/// `field.vti` is ImageData on the bins' grid: WholeExtent spans the bins, Origin and Spacing
/// put every bin's point at its centre (x, −z), each named array holds the bin's value bit for
/// bit, grid points without a bin are NaN, and an undefined mobilised angle is NaN.
#[test]
fn field_vti_is_the_field_on_its_grid() {
    // a wedge whose depth (45) is not a multiple of the bin height (10): a partial last row;
    // a weightless slab with one point load: bins without stress (undefined angle)
    let cases = [
        r#"{"name": "w", "lattice": {"kind": "wedge", "layers": 45,
            "surface_slope": 1.7320508075688772, "construction": "poured"},
            "rule": {"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15},
            "load": {"grain_weight": 1},
            "output": {"field": {"bin_layers": 10, "bin_columns": 4}}}"#,
        r#"{"name": "s", "lattice": {"kind": "slab", "width": 60, "layers": 20},
            "rule": {"kind": "symmetric", "theta_deg": 30},
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"field": {"bin_layers": 4, "bin_columns": 3}}}"#,
    ];
    let root = tempdir("arrays-vti");
    for (case, json) in cases.iter().enumerate() {
        let sc = valid(json);
        let dir = root.join(format!("c{case}"));
        let (out, r) = run_into(&sc, &dir, false);
        assert_eq!(r["arrays"]["field"]["vti"], "field.vti");
        let f = out.doc.field.as_ref().unwrap();
        let text = std::fs::read_to_string(dir.join("field.vti")).unwrap();
        let xml = roxmltree::Document::parse(&text).unwrap();
        let root_el = xml.root_element();
        assert_eq!(root_el.tag_name().name(), "VTKFile");
        assert_eq!(root_el.attribute("type"), Some("ImageData"));
        assert_eq!(root_el.attribute("byte_order"), Some("LittleEndian"));
        assert_eq!(root_el.attribute("header_type"), Some("UInt64"));
        let img = root_el
            .children()
            .find(|n| n.has_tag_name("ImageData"))
            .unwrap();
        let ext = numbers(img.attribute("WholeExtent").unwrap());
        let origin = numbers(img.attribute("Origin").unwrap());
        let spacing = numbers(img.attribute("Spacing").unwrap());
        assert_eq!(ext[0], 0.0);
        assert_eq!(ext[2], 0.0);
        assert_eq!(&ext[4..], &[0.0, 0.0]);
        let (nx, ny) = (ext[1] as usize + 1, ext[3] as usize + 1);
        assert_eq!(spacing[0], f.bin_width);
        assert_eq!(spacing[1], f.bin_layers as f64);
        let piece = img.children().find(|n| n.has_tag_name("Piece")).unwrap();
        assert_eq!(piece.attribute("Extent"), img.attribute("WholeExtent"));
        let pd = piece
            .children()
            .find(|n| n.has_tag_name("PointData"))
            .unwrap();
        let arrays: Vec<(String, Vec<f64>)> = pd
            .children()
            .filter(|n| n.has_tag_name("DataArray"))
            .map(|n| (n.attribute("Name").unwrap().to_string(), data_array(n)))
            .collect();
        let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            ["sigma_zz", "sigma_xx", "sigma_xz", "fill", "mobilised_deg"]
        );
        for (_, v) in &arrays {
            assert_eq!(v.len(), nx * ny);
        }
        // every bin sits on a grid point at its centre, holding its values
        let z_last = f.z().iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let partial_last = !sc.lattice.layers().is_multiple_of(f.bin_layers);
        let mut hit = vec![false; nx * ny];
        for b in 0..f.len() {
            let (x, z) = (f.x()[b], f.z()[b]);
            let i = ((x - origin[0]) / spacing[0]).round();
            let m = ((-z - origin[1]) / spacing[1]).round();
            assert!(i >= 0.0 && (i as usize) < nx && m >= 0.0 && (m as usize) < ny);
            let (i, m) = (i as usize, m as usize);
            let px = origin[0] + i as f64 * spacing[0];
            let py = origin[1] + m as f64 * spacing[1];
            assert!(
                (px - x).abs() <= 1e-9 * x.abs().max(1.0),
                "bin {b}: x {px} vs {x}"
            );
            if z == z_last && partial_last {
                // the partial last row: the nominal centre kL + L/2, below the bins' own
                let k = (z / spacing[1]).floor();
                assert_eq!(-py, k * spacing[1] + 0.5 * spacing[1], "bin {b}");
                assert!(-py > z);
            } else {
                assert!(
                    (-py - z).abs() <= 1e-9 * z.abs().max(1.0),
                    "bin {b}: z {py} vs {z}"
                );
            }
            let p = i + nx * m;
            assert!(!hit[p], "two bins on one point");
            hit[p] = true;
            for (name, v) in &arrays {
                let c = StressField::COLUMNS.iter().position(|n| n == name).unwrap();
                assert_eq!(v[p].to_bits(), f.column(c)[b].to_bits(), "bin {b} {name}");
            }
        }
        for (p, h) in hit.iter().enumerate() {
            if !h {
                assert!(arrays.iter().all(|(_, v)| v[p].is_nan()), "point {p}");
            }
        }
        let undefined = f.mobilised_deg().iter().filter(|v| v.is_nan()).count();
        if case == 1 {
            assert!(undefined > 0, "the slab case has bins without stress");
        }
        if case == 0 {
            assert!(partial_last);
            assert!(
                hit.iter().any(|h| !h),
                "the wedge leaves grid points without a bin"
            );
        }
    }
    std::fs::remove_dir_all(&root).ok();
}
