//! Pictures and tables: every plot file is produced, is well-formed SVG and holds the expected
//! series and rays; the CSV tables parse as plain CSV with a header row.

mod common;
use common::*;
use forcelattice::engine::{propagate, Outcome};
use forcelattice::ensemble::{self, EnsembleOptions};
use forcelattice::pictures::{self, EnsembleInfo};
use forcelattice::report::{write_result, ResultDoc};
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use svgplot::{svg_ray_names, svg_series_names};

/// Checks that the document is one `<svg>` element with balanced tags and quoted attributes.
fn assert_well_formed(svg: &str) {
    let s = svg.trim();
    assert!(s.starts_with("<svg"), "must start with <svg");
    assert!(s.ends_with("</svg>"), "must end with </svg>");
    let mut stack: Vec<&str> = Vec::new();
    let mut rest = s;
    let mut roots = 0;
    while let Some(lt) = rest.find('<') {
        assert!(!rest[..lt].contains('>'), "stray '>' in text");
        rest = &rest[lt..];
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
            if stack.is_empty() {
                roots += 1;
            }
            stack.push(tag.split_whitespace().next().expect("empty tag"));
        } else if stack.is_empty() {
            roots += 1;
        }
        rest = &rest[gt + 1..];
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    assert_eq!(roots, 1, "exactly one root element");
    assert!(
        !svg.contains("@@forcelattice-splice@@"),
        "marker left behind"
    );
}

fn read_svg(path: &Path) -> String {
    let s = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{} not written: {e}", path.display()));
    assert_well_formed(&s);
    s
}

/// The `data-slope` attributes of the rays, in order.
fn ray_slopes(svg: &str) -> Vec<String> {
    svg.match_indices("<g class=\"ray\"")
        .map(|(i, _)| {
            let tag = &svg[i..i + svg[i..].find('>').unwrap()];
            let a = tag.find("data-slope=\"").unwrap() + 12;
            tag[a..a + tag[a..].find('"').unwrap()].to_string()
        })
        .collect()
}

fn response(rule: Value, lattice: Value) -> Valid {
    Scenario::from_value(
        json!({
            "name": "resp",
            "lattice": lattice,
            "rule": rule,
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"profiles": [10, 20]}
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap()
}

fn slab() -> Value {
    json!({"kind": "slab", "width": 121, "layers": 40, "sides": "walls"})
}

/// Run as `forcelattice run` does: record the heat-map layers, take them out, write everything.
fn run_with_pictures(sc: &Valid, tag: &str) -> (TempDir, Outcome, Vec<PathBuf>) {
    let dir = tempdir(tag);
    let mut out = propagate(&pictures::recording_scenario(sc)).unwrap();
    let field = pictures::take_field(sc, &mut out);
    let doc = ResultDoc::new(sc, &out, 0.0, 1);
    // the heat map's table is one of the result's (written with result.json, listed in it)
    let mut files = match &field {
        Some(f) => {
            let r = forcelattice::report::ResponseTable {
                z: &f.z,
                x: &f.x,
                sigma_zz: f.sigma_zz.as_slice().unwrap(),
            };
            std::fs::create_dir_all(&dir).unwrap();
            forcelattice::report::write_run_files(&dir, &doc.with_response(&r), Some(&r)).unwrap()
        }
        None => write_result(&dir, &doc, false).unwrap(),
    };
    files.extend(
        pictures::write_pictures(&dir, sc, &out, field.as_ref(), Default::default()).unwrap(),
    );
    (dir, out, files)
}

#[test]
fn trollope_response_has_three_rays_two_diagonals_and_its_row() {
    let sc = response(
        json!({"kind": "trollope", "theta_deg": 30, "k": 0.5}),
        slab(),
    );
    let (dir, out, files) = run_with_pictures(&sc, "pic-trollope");
    for f in [
        "base.svg",
        "profiles.svg",
        "response.svg",
        "response_sigma_zz.csv",
    ] {
        assert!(files.contains(&dir.join(f)), "{f} listed");
    }
    // The heat-map layers are for the picture only.
    let layers: Vec<usize> = out.profiles.iter().map(|p| p.layer).collect();
    assert_eq!(layers, [10, 20]);
    let svg = read_svg(&dir.join("response.svg"));
    let names = svg_ray_names(&svg);
    assert_eq!(names.len(), 3, "{names:?}");
    assert!(names[2].starts_with("row"), "{names:?}");
    let t = 30f64.to_radians().tan();
    let slopes = ray_slopes(&svg);
    assert!((slopes[0].parse::<f64>().unwrap() - t).abs() < 1e-12);
    assert!((slopes[1].parse::<f64>().unwrap() + t).abs() < 1e-12);
    assert_eq!(slopes[2], "horizontal");
    assert!(
        svg.contains("data-x-end=\""),
        "the row ray ends at the wall"
    );
    assert!(svg.contains("<g class=\"heatmap-cells\" data-cells=\""));
    assert!(svg.contains("<g class=\"colorbar\""));
    let names = svg_series_names(&read_svg(&dir.join("base.svg")));
    assert_eq!(names, ["lattice"]);
}

#[test]
fn osl_rules_have_two_rays_at_the_characteristic_slopes() {
    let cases = [
        (
            json!({"kind": "symmetric", "theta_deg": 30}),
            [30f64.to_radians().tan(), -30f64.to_radians().tan()],
        ),
        (
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
            [20f64.to_radians().tan(), -40f64.to_radians().tan()],
        ),
        (
            json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.5}),
            [30f64.to_radians().tan(), -30f64.to_radians().tan() / 0.5],
        ),
        (
            json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5}),
            {
                let c = 45f64.to_radians();
                let c0 = c.tan() * (c.cos() / (c.cos() + 0.5)).sqrt();
                [c0, -c0]
            },
        ),
    ];
    for (rule, expected) in cases {
        let sc = response(rule.clone(), slab());
        let (dir, _, _) = run_with_pictures(&sc, "pic-osl");
        let svg = read_svg(&dir.join("response.svg"));
        assert_eq!(svg_ray_names(&svg).len(), 2, "{rule}");
        let slopes: Vec<f64> = ray_slopes(&svg)
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        for (s, e) in slopes.iter().zip(expected) {
            assert!((s - e).abs() < 1e-9, "{rule}: slope {s} against {e}");
        }
    }
}

#[test]
fn q_model_has_one_vertical_ray() {
    let sc = response(
        json!({"kind": "q_model", "neighbours": 3, "q": [0.25, 0.5, 0.25]}),
        json!({"kind": "slab", "width": 121, "layers": 40}),
    );
    let (dir, _, _) = run_with_pictures(&sc, "pic-q");
    let svg = read_svg(&dir.join("response.svg"));
    assert_eq!(svg_ray_names(&svg).len(), 1);
    assert_eq!(ray_slopes(&svg)[0].parse::<f64>().unwrap(), 0.0);
}

#[test]
fn poured_wedge_base_shows_the_dip_against_the_continuum() {
    let sc = Scenario::from_value(
        json!({
            "name": "poured",
            "lattice": {"kind": "wedge", "layers": 80, "surface_slope": 1.7320508075688772, "construction": "poured"},
            "rule": {"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15},
            "output": {"profiles": [40]}
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap();
    let (dir, out, files) = run_with_pictures(&sc, "pic-wedge");
    assert!(
        !files.contains(&dir.join("response.svg")),
        "no heat map for a wedge"
    );
    let svg = read_svg(&dir.join("base.svg"));
    // The raw sites (notch and ripple visible; named by the centreline junction that makes
    // them), the lattice averaged over equal bins, the continuum.
    assert_eq!(
        svg_series_names(&svg),
        [
            "lattice sites (linear centreline junction)",
            "lattice, mean over 50 equal bins",
            "continuum OSL"
        ]
    );
    assert!(svg.contains("x / (χ z)") && svg.contains("σzz / (ρg z)"));
    // The dip: the continuum is lower under the apex than at its peak.
    let xs = [0.0, 0.3 * 1.7320508075688772 * 80.0];
    let t = pictures::continuum_wedge_base(&sc, &xs).unwrap();
    assert!(t[0] < t[1], "continuum dip {t:?}");
    let b = &out.base;
    let peak = b.sigma_zz.iter().cloned().fold(0.0, f64::max);
    let centre =
        b.x.iter()
            .zip(&b.sigma_zz)
            .filter(|(x, _)| x.abs() < 3.0)
            .map(|(_, s)| *s)
            .fold(f64::INFINITY, f64::min);
    assert!(
        centre < 0.9 * peak,
        "lattice dip: centre {centre}, peak {peak}"
    );
    let names = svg_series_names(&read_svg(&dir.join("profiles.svg")));
    assert_eq!(
        names,
        [
            "z = 40: lattice",
            "z = 80: lattice",
            "continuum OSL (any depth)"
        ]
    );
}

#[test]
fn ensemble_pictures_have_error_bands_and_the_exact_mean() {
    let sc = Scenario::from_value(
        json!({
            "name": "noisy",
            "lattice": {"kind": "slab", "width": 81, "layers": 30},
            "rule": {"kind": "three_neighbour", "theta_deg": 45, "alpha": {"uniform": [0.0, 2.0]}},
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"profiles": [15]},
            "seed": 3,
            "samples": 40
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap();
    let opts = EnsembleOptions {
        threads: 1,
        shard: None,
        checkpoint: None,
    };
    let p = ensemble::run(&sc, &opts, None).unwrap();
    let e = ensemble::finish(&sc, &p).unwrap();
    let dir = tempdir("pic-ens");
    let field = pictures::mean_field(&sc).expect("mean field of a response");
    assert_eq!(field.source, "exact ensemble mean");
    let info = EnsembleInfo {
        samples: e.samples,
        histogram: None,
    };
    pictures::write_pictures(&dir, &sc, &e.outcome, Some(&field), info).unwrap();
    let svg = read_svg(&dir.join("base.svg"));
    let names = svg_series_names(&svg);
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(names[0].contains("± 1 s.e.") && names[0].contains("40 samples"));
    assert_eq!(names[1], "exact mean recursion");
    let band = &svg[svg.find("<g class=\"series\"").unwrap()..];
    assert!(
        band[..band.find("</g>").unwrap()].contains("<polygon"),
        "error band drawn"
    );
    let names = svg_series_names(&read_svg(&dir.join("profiles.svg")));
    assert_eq!(names.len(), 4, "{names:?}");
    let svg = read_svg(&dir.join("response.svg"));
    let rays = svg_ray_names(&svg);
    assert_eq!(rays.len(), 2);
    assert!(rays.iter().all(|r| r.starts_with("mean ray")), "{rays:?}");
}

#[test]
fn force_histogram_is_drawn_with_its_theory_curve() {
    let sc = Scenario::from_value(
        json!({
            "name": "qhist",
            "lattice": {"kind": "slab", "width": 64, "layers": 40},
            "rule": {"kind": "q_model", "neighbours": 3, "q": "uniform_simplex"},
            "load": {"grain_weight": 0, "overload": 1},
            "output": {"force_histogram": {"layer": 40, "bins": 20, "max": 4}},
            "seed": 5,
            "samples": 10
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap();
    let opts = EnsembleOptions {
        threads: 1,
        shard: None,
        checkpoint: None,
    };
    let p = ensemble::run(&sc, &opts, None).unwrap();
    let e = ensemble::finish(&sc, &p).unwrap();
    let doc = ResultDoc::from_ensemble(&sc, &e, (p.start, p.end), 0.0, 1);
    let dir = tempdir("pic-hist");
    write_result(&dir, &doc, false).unwrap();
    let info = EnsembleInfo {
        samples: e.samples,
        histogram: doc.force_histogram.as_ref(),
    };
    let files = pictures::write_pictures(&dir, &sc, &e.outcome, None, info).unwrap();
    assert!(files.contains(&dir.join("force_histogram.svg")));
    let svg = read_svg(&dir.join("force_histogram.svg"));
    let names = svg_series_names(&svg);
    assert_eq!(names.len(), 2, "{names:?}");
    assert_eq!(names[0], "lattice (pooled)");
    assert!(names[1].contains("P(v)"), "theory curve: {names:?}");
    assert!(svg.contains("data-kind=\"theory\""));
    let csv = std::fs::read_to_string(dir.join("force_histogram.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("layer,v_lo,v_hi,count,density,theory_density"));
}

/// Parses a CSV with Python's csv module (and pandas when it is installed), when python3 exists.
fn python_parses(path: &Path) -> Option<(usize, usize)> {
    let code = r#"
import csv, sys
with open(sys.argv[1], newline='') as f:
    rows = list(csv.reader(f))
assert len(rows) > 1
n = len(rows[0])
assert all(len(r) == n for r in rows), 'ragged rows'
for r in rows[1:]:
    for v in r:
        if v != '':
            float(v)
try:
    import pandas
    d = pandas.read_csv(sys.argv[1])
    assert d.shape == (len(rows) - 1, n), d.shape
except ImportError:
    pass
print(len(rows) - 1, n)
"#;
    let out = Command::new("python3")
        .arg("-c")
        .arg(code)
        .arg(path)
        .output()
        .ok()?;
    assert!(
        out.status.success(),
        "{}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut it = text.split_whitespace().map(|v| v.parse::<usize>().unwrap());
    Some((it.next()?, it.next()?))
}

#[test]
fn csv_tables_have_one_header_row_and_parse_as_plain_csv() {
    let sc = response(json!({"kind": "symmetric", "theta_deg": 30}), slab());
    let (dir, out, _) = run_with_pictures(&sc, "pic-csv");
    let base = std::fs::read_to_string(dir.join("base.csv")).unwrap();
    let mut lines = base.lines();
    let header = lines.next().unwrap();
    assert_eq!(header, forcelattice::report::PROFILE_CSV_HEADER);
    // plain names; the units are in result.json's `units` block
    let cols: Vec<&str> = header.split(',').collect();
    assert!(
        cols.contains(&"x") && cols.contains(&"sigma_zz"),
        "{header}"
    );
    assert_eq!(lines.count(), out.base.x.len());
    assert!(!base.contains('#'), "no comment lines");
    for f in ["base.csv", "profile_000010.csv", "response_sigma_zz.csv"] {
        let path = dir.join(f);
        let text = std::fs::read_to_string(&path).unwrap();
        let n = text.lines().next().unwrap().split(',').count();
        for l in text.lines() {
            assert_eq!(l.split(',').count(), n, "{f}: {l}");
        }
        if let Some((rows, cols)) = python_parses(&path) {
            assert_eq!(cols, n, "{f}");
            assert_eq!(rows, text.lines().count() - 1, "{f}");
        }
    }
}

#[test]
fn cli_run_writes_plots_unless_told_not_to_and_lists_rules() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/response_trollope.json");
    let out = tempdir("pic-cli");
    let st = Command::new(bin())
        .arg("run")
        .arg(&path)
        .args([
            "--set",
            "lattice.layers=40",
            "--set",
            "output.profiles=[20]",
        ])
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    for f in ["base.svg", "profiles.svg", "response.svg"] {
        read_svg(&out.join(f));
    }
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(
        r["profiles"].as_array().unwrap().len(),
        1,
        "picture layers not in result.json"
    );
    let bare = tempdir("pic-cli-bare");
    let st = Command::new(bin())
        .arg("run")
        .arg(&path)
        .args(["--set", "lattice.layers=40", "--set", "output.profiles=[]"])
        .args(["--no-plots", "--out"])
        .arg(&bare)
        .status()
        .unwrap();
    assert!(st.success());
    let svgs = std::fs::read_dir(&bare)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert_eq!(svgs, 0, "--no-plots writes no SVG");
    let o = Command::new(bin()).arg("rules").output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for kind in [
        "symmetric",
        "asymmetric",
        "three_neighbour",
        "trollope",
        "trollope_rectified",
        "q_model",
    ] {
        assert!(text.contains(&format!("\n{kind}\n")), "{kind} listed");
    }
    assert!(text.contains("continuum limit"));
    let o = Command::new(bin())
        .args(["run", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8(o.stdout).unwrap();
    for flag in [
        "--out",
        "--set",
        "--overwrite",
        "--no-plots",
        "--threads",
        "--shard",
        "--resume",
        "--checkpoint-every",
    ] {
        assert!(help.contains(flag), "{flag} in run --help");
    }
}
