//! The CSV tables and the `units` block: every bundled scenario, run small, writes CSVs that a
//! strict reader takes as they are (one plain header row of `[a-z_0-9]+` names, the same number
//! of fields in every row, every field a finite number or empty), their columns are the ones
//! result.json's `units.tables` names, their values are result.json's, and the counts of
//! result.json are integers.

mod common;
use common::*;
use forcelattice::units;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A table read strictly: header names and rows of values (`None` for an empty field).
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<Option<f64>>>,
}

impl Table {
    fn column(&self, name: &str) -> Vec<Option<f64>> {
        let c = self.header.iter().position(|h| h == name).unwrap();
        self.rows.iter().map(|r| r[c]).collect()
    }
}

/// Parse `text` as strict CSV, or say what is wrong with it.
fn strict_csv(text: &str) -> Result<Table, String> {
    if text.contains('\r') || text.contains('"') {
        return Err("carriage return or quote".into());
    }
    let body = text.strip_suffix('\n').ok_or("no final newline")?;
    let mut lines = body.split('\n');
    let header: Vec<String> = lines
        .next()
        .ok_or("empty")?
        .split(',')
        .map(str::to_string)
        .collect();
    for h in &header {
        let plain = !h.is_empty()
            && h.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
        if !plain {
            return Err(format!("header name {h:?} is not a plain identifier"));
        }
    }
    if header.iter().collect::<BTreeSet<_>>().len() != header.len() {
        return Err("a header name repeats".into());
    }
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate() {
        let fields: Vec<&str> = l.split(',').collect();
        if fields.len() != header.len() {
            return Err(format!(
                "row {}: {} fields, header has {}",
                i + 1,
                fields.len(),
                header.len()
            ));
        }
        let mut row = Vec::new();
        for f in fields {
            if f.is_empty() {
                row.push(None);
                continue;
            }
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() => row.push(Some(v)),
                _ => return Err(format!("row {}: {f:?} is not a finite number", i + 1)),
            }
        }
        rows.push(row);
    }
    Ok(Table { header, rows })
}

/// `--set` overrides that make a bundled scenario small (40 layers, a profile at 20, at most 4
/// realisations), keeping every kind of output it asks for.
fn small(sc: &Value) -> Vec<String> {
    let mut s = vec!["lattice.layers=40".to_string()];
    if sc["lattice"].get("heap").is_some() {
        // a silo's heap must reach its walls within the 40 layers
        s.push("lattice.width=16".into());
    }
    let out = &sc["output"];
    if out.get("profiles").is_some() {
        s.push("output.profiles=[20]".into());
    }
    if out.get("row_forces").is_some() {
        s.push("output.row_forces=[20]".into());
    }
    if out.get("force_histogram").is_some() {
        s.push("output.force_histogram.layer=30".into());
    }
    if sc.get("samples").is_some() {
        s.push("samples=4".into());
    }
    s
}

/// Run every bundled scenario small (with pictures) into its own directory under `root`.
fn run_all(root: &Path) -> Vec<(String, PathBuf)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    let mut runs = Vec::new();
    for p in paths {
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        let sc: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let out = root.join(&name);
        let mut cmd = Command::new(bin());
        cmd.arg("run").arg(&p);
        for s in small(&sc) {
            cmd.args(["--set", &s]);
        }
        let st = cmd.arg("--out").arg(&out).output().unwrap();
        assert!(
            st.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&st.stderr)
        );
        runs.push((name, out));
    }
    assert!(runs.len() >= 15, "{} bundled scenarios", runs.len());
    runs
}

/// The values at `path` (`a.b`, `[]` every element) of `v`, flattened.
fn at<'a>(v: &'a Value, path: &str) -> Vec<&'a Value> {
    let mut cur = vec![v];
    for part in path.split('.') {
        let (key, each) = match part.strip_suffix("[]") {
            Some(k) => (k, true),
            None => (part, false),
        };
        let mut next = Vec::new();
        for c in cur {
            if let Some(x) = c.get(key) {
                match (each, x.as_array()) {
                    (true, Some(a)) => next.extend(a),
                    _ => next.push(x),
                }
            }
        }
        cur = next;
    }
    cur.into_iter()
        .flat_map(|x| match x.as_array() {
            Some(a) => a.iter().collect(),
            None => vec![x],
        })
        .collect()
}

/// The strict reading of each CSV file of `dir`, by name.
fn tables_of(dir: &Path) -> Vec<(String, Table)> {
    let mut t: Vec<(String, Table)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            let text = std::fs::read_to_string(&p).unwrap();
            let table = strict_csv(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (name, table)
        })
        .collect();
    t.sort_by(|a, b| a.0.cmp(&b.0));
    t
}

/// The f64 values of the JSON list `v` (`None` for null).
fn numbers(v: &Value) -> Vec<Option<f64>> {
    v.as_array().unwrap().iter().map(|x| x.as_f64()).collect()
}

/// Whether a CSV column holds the JSON list's numbers: the same missing values, and the same
/// numbers up to the last bit serde_json's default (not exactly rounding) parser may miss; the
/// CSV's decimals are Rust's shortest round-trip form, so `str::parse` reads them exactly.
fn same_numbers(csv: &[Option<f64>], json: &[Option<f64>]) -> bool {
    csv.len() == json.len()
        && csv.iter().zip(json).all(|(a, b)| match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs()),
            (None, None) => true,
            _ => false,
        })
}

#[test]
fn every_csv_of_every_bundled_scenario_reads_strictly_and_has_its_units() {
    let root = tempdir("tables");
    let runs = run_all(&root);
    let mut seen = BTreeSet::new();
    let mut quantities_found = BTreeSet::new();
    let mut kinds = BTreeSet::new();
    for (name, dir) in &runs {
        let r: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap())
                .unwrap();
        let ub = &r["units"];
        let listed = ub["tables"].as_object().unwrap();
        let tables = tables_of(dir);
        // every table written with result.json (CSV and .npy, the heat map's included) is
        // listed with its columns in file order, and nothing else is
        let mut written: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .filter(|f| f.ends_with(".csv") || f.ends_with(".npy"))
            .collect();
        written.sort();
        let mut names: Vec<&str> = listed.keys().map(String::as_str).collect();
        names.sort();
        assert_eq!(written, names, "{name}: table files against units.tables");
        let text = std::fs::read_to_string(dir.join("result.json")).unwrap();
        for (file, t) in &tables {
            seen.insert(file.clone());
            if file == units::RESPONSE_CSV {
                assert_eq!(t.header.join(","), units::header(&units::RESPONSE_COLUMNS));
            }
            let cols = listed[file].as_object().unwrap();
            let kinds_of: Vec<&str> = t
                .header
                .iter()
                .map(|h| {
                    cols.get(h)
                        .and_then(Value::as_str)
                        .unwrap_or_else(|| panic!("{name}/{file}: {h} has no unit"))
                })
                .collect();
            assert_eq!(cols.len(), t.header.len(), "{name}/{file}");
            // in file order: the listing's keys appear in result.json in the header's order
            let block = &text[text.find(&format!("\"{file}\": {{")).unwrap()..];
            let mut last = 0;
            for h in &t.header {
                let p = block.find(&format!("\"{h}\":")).unwrap();
                assert!(p >= last, "{name}/{file}: {h} out of order");
                last = p;
            }
            for (h, k) in t.header.iter().zip(&kinds_of) {
                assert!(ub[*k].is_string(), "{name}/{file}: kind {k} has no unit");
                kinds.insert(k.to_string());
                if matches!(*k, "count" | "index") {
                    for v in t.column(h).into_iter().flatten() {
                        assert_eq!(v.fract(), 0.0, "{name}/{file}: {h} = {v}");
                    }
                }
            }
            assert!(!t.rows.is_empty(), "{name}/{file}: no rows");
        }
        // the profile tables hold result.json's numbers exactly (shortest round-trip decimals)
        let base = &tables.iter().find(|(f, _)| f == "base.csv").unwrap().1;
        for col in ["x", "sigma_zz", "sigma_xz", "force_z", "force_x"] {
            assert!(
                same_numbers(&base.column(col), &numbers(&r["base"][col])),
                "{name}: base {col}"
            );
        }
        if let Some((_, f)) = tables.iter().find(|(f, _)| f == "field.csv") {
            for col in ["z", "sigma_zz", "mobilised_deg"] {
                assert!(
                    same_numbers(&f.column(col), &numbers(&r["field"][col])),
                    "{name}: field {col}"
                );
            }
        }
        // counts are integers in JSON
        assert!(
            r["lattice"]["grains"].is_u64(),
            "{name}: {}",
            r["lattice"]["grains"]
        );
        assert!(r["lattice"]["layers"].is_u64());
        for (path, kind) in ub["quantities"].as_object().unwrap() {
            let vals = at(&r, path);
            if !vals.is_empty() {
                quantities_found.insert(path.clone());
            }
            let kind = kind.as_str().unwrap();
            assert!(ub[kind].is_string(), "{path}: kind {kind}");
            if matches!(kind, "count" | "index") {
                for v in vals {
                    assert!(v.is_u64(), "{name}: {path} = {v} is not an integer");
                }
            }
        }
    }
    // every kind of table was exercised, and every quantity named exists in some run
    for f in [
        "base.csv",
        "profile_000020.csv",
        "field.csv",
        "force_histogram.csv",
        "response_sigma_zz.csv",
    ] {
        assert!(seen.contains(f), "no run wrote {f}");
    }
    for k in [
        "length",
        "force",
        "stress",
        "angle",
        "index",
        "count",
        "dimensionless",
    ] {
        assert!(kinds.contains(k), "no column of kind {k}");
    }
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(runs[0].1.join("result.json")).unwrap())
            .unwrap();
    for path in r["units"]["quantities"].as_object().unwrap().keys() {
        assert!(
            quantities_found.contains(path),
            "units.quantities names {path}, which no bundled run writes"
        );
    }
    pandas_reads(&root);
    std::fs::remove_dir_all(&root).ok();
}

/// With python3 and pandas installed, `pandas.read_csv(path)` of every table gives a frame of
/// the header's columns, one row per line and numeric columns only; skipped otherwise.
fn pandas_reads(root: &Path) {
    let code = r#"
import sys, glob, os
try:
    import pandas
except ImportError:
    print("skip"); sys.exit(0)
n = 0
for p in glob.glob(os.path.join(sys.argv[1], '*', '*.csv')):
    lines = open(p).read().splitlines()
    d = pandas.read_csv(p)
    assert list(d.columns) == lines[0].split(','), p
    assert d.shape[0] == len(lines) - 1, p
    assert all(pandas.api.types.is_numeric_dtype(t) for t in d.dtypes), (p, d.dtypes)
    n += 1
print(n)
"#;
    let Ok(out) = Command::new("python3")
        .arg("-c")
        .arg(code)
        .arg(root)
        .output()
    else {
        return;
    };
    if out.status.code() == Some(0) {
        let said = String::from_utf8_lossy(&out.stdout);
        assert!(said.trim() == "skip" || said.trim().parse::<usize>().unwrap() > 30);
    } else {
        panic!("pandas: {}", String::from_utf8_lossy(&out.stderr));
    }
}

/// The strict reader rejects what the old tables had: a comment line, a bracketed unit, NaN.
#[test]
fn the_strict_reader_rejects_the_old_tables() {
    assert!(strict_csv("# bins\nx,z\n1,2\n").is_err());
    assert!(strict_csv("x [layer spacing],z\n1,2\n").is_err());
    assert!(strict_csv("x,z\n1,NaN\n").is_err());
    assert!(strict_csv("x,z\n1\n").is_err());
    let t = strict_csv("x,z\n1,\n-2.5,3e-7\n").unwrap();
    assert_eq!(t.column("z"), vec![None, Some(3e-7)]);
}
