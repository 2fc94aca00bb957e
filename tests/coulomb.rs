//! The Coulomb verdict: the mobilised friction angle of the coarse-grained field, against the
//! OSL wedge solution's outer sector and against the material's friction angle.

mod common;

use common::{bin, tempdir};
use forcelattice::coarse_graining::coulomb::{
    mobilised_deg, outer_sector_mobilised_deg, CoulombVerdict, TOLERANCE_DEG,
};
use forcelattice::coarse_graining::StressField;
use forcelattice::continuum::{wedge_stress, Construction, OslModel};
use forcelattice::engine::propagate;
use forcelattice::report::ResultDoc;
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};
use std::process::Command;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn scenario(v: Value) -> Valid {
    Scenario::from_value(v, "test").unwrap().validate().unwrap()
}

/// The FPA rule at repose φ: θL = 45° + φ/2 inward, θR = 45° − φ/2 outward, χ = cot φ, poured.
fn fpa(phi: f64, layers: usize) -> Valid {
    scenario(json!({
        "name": "fpa",
        "lattice": {"kind": "wedge", "layers": layers, "surface_slope": 1.0 / (phi * DEG).tan(),
                    "construction": "poured"},
        "rule": {"kind": "asymmetric", "theta_left_deg": 45.0 + phi / 2.0,
                 "theta_right_deg": 45.0 - phi / 2.0},
        "material": {"friction_deg": phi}
    }))
}

fn wedge(rule: Value, chi: f64, construction: &str, layers: usize) -> Valid {
    scenario(json!({
        "name": "w",
        "lattice": {"kind": "wedge", "layers": layers, "surface_slope": chi,
                    "construction": construction},
        "rule": rule
    }))
}

fn verdict_and_field(sc: &Valid) -> (CoulombVerdict, StressField) {
    let out = propagate(sc).unwrap();
    let doc = ResultDoc::new(sc, &out, 0.0, 1);
    (
        doc.coulomb.expect("a wedge has a verdict"),
        doc.field.expect("a wedge has a field"),
    )
}

/// Mobilised angles of the full bins lying wholly in the outer sector of one side: between the
/// characteristic `x = slope · z` (|slope| < χ) and the free surface (`side` = +1 right, −1 left).
fn outer_sector(field: &StressField, slope: f64, side: f64) -> Vec<f64> {
    let (fill, phi) = (field.fill(), field.mobilised_deg());
    (0..field.len())
        .filter(|&i| fill[i] >= 0.999)
        .filter(|&i| {
            let (x0, x1) = field.x_range(i);
            let (_, z1) = field.z_range(i);
            // the bin's inner corner lies beyond the characteristic at the bin's bottom
            if side > 0.0 {
                x0 > slope * z1
            } else {
                x1 < slope * z1
            }
        })
        .map(|i| phi[i])
        .collect()
}

/// Mobilised angles of the full bins lying wholly inside the inner sector `|x| < slope · z`.
fn inner_sector(field: &StressField, slope: f64) -> Vec<f64> {
    let (fill, phi) = (field.fill(), field.mobilised_deg());
    (0..field.len())
        .filter(|&i| fill[i] >= 0.999)
        .filter(|&i| {
            let (x0, x1) = field.x_range(i);
            let (z0, _) = field.z_range(i);
            x0.abs().max(x1.abs()) < slope * z0
        })
        .map(|i| phi[i])
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    assert!(!v.is_empty(), "no bins");
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// The seed's point: the FPA pile at repose mobilises at most φ everywhere and exactly φ in its
/// outer sectors (within the stated tolerances, at 400 layers with the default bins of 20 layers;
/// measured: max − φ = −0.020°, +0.028°, −0.042° at φ = 15°, 20°, 25°; outer-sector medians
/// −0.08°, −0.10°, −0.14°, falling about fourfold at 1600 layers).
#[test]
fn fpa_at_repose_mobilises_at_most_phi_and_phi_in_its_outer_sector() {
    for phi in [15.0, 20.0, 25.0] {
        let (v, field) = verdict_and_field(&fpa(phi, 400));
        assert_eq!(field.bin_layers, 20, "default bins");
        assert!(field.default_bins);
        assert_eq!(v.friction_deg, Some(phi));
        assert_eq!(v.admissible, Some(true), "{phi}: {v:?}");
        assert_eq!(v.fraction_above, Some(0.0));
        assert!(v.warning.is_none());
        assert!(
            v.max_mobilised_deg <= phi + 0.05 && v.max_mobilised_deg >= phi - 0.1,
            "{phi}: max {}",
            v.max_mobilised_deg
        );
        let lp = ((45.0 - phi / 2.0) * DEG).tan();
        let right = outer_sector(&field, lp, 1.0);
        let left = outer_sector(&field, -lp, -1.0);
        assert_eq!(right.len(), left.len(), "mirror symmetry");
        let m400 = median(right.clone()) - phi;
        assert!(m400.abs() < 0.2, "{phi}: outer median − φ = {m400}");
        assert!(right.iter().all(|&a| a <= phi + 0.05));
        // the inner sector stays clear of failure
        let inner = inner_sector(&field, lp);
        assert!(
            inner.iter().all(|&a| a < phi - 0.5),
            "{phi}: inner max {}",
            inner.iter().cloned().fold(0.0, f64::max)
        );
        // and the outer sector converges to φ with depth (bins of 80 layers at 1600)
        let (v, field) = verdict_and_field(&fpa(phi, 1600));
        assert_eq!(v.admissible, Some(true));
        let m1600 = median(outer_sector(&field, lp, 1.0)) - phi;
        assert!(
            m1600.abs() < 0.05 && m1600.abs() < 0.5 * m400.abs(),
            "{phi}: outer median − φ {m400} at 400 layers, {m1600} at 1600"
        );
    }
}

/// The closed form of the outer sector's mobilised angle agrees with the continuum wedge
/// solution evaluated there (to rounding), for poured and sieved piles.
#[test]
fn outer_sector_formula_is_the_continuum_solution() {
    let cases = [
        (
            OslModel::new(1.0, -2.0 * (25.0 * DEG).tan()),
            1.0 / (25.0 * DEG).tan(),
        ),
        (OslModel::new((30.0 * DEG).tan().powi(2), 0.0), 3f64.sqrt()),
        (
            OslModel::new(
                (45.0 * DEG).tan() * (15.0 * DEG).tan(),
                (15.0 * DEG).tan() - 1.0,
            ),
            3f64.sqrt(),
        ),
        (OslModel::new(0.5, 0.3), 2.0),
    ];
    for (m, chi) in cases {
        let (lp, _) = m.slopes();
        let want = outer_sector_mobilised_deg(m.eta, m.mu, chi);
        for c in [Construction::Poured, Construction::Sieved] {
            for u in [0.2, 0.5, 0.9] {
                let x = lp + u * (chi - lp);
                let s = wedge_stress(&m, c, chi, 1.0, x, 1.0).unwrap();
                let got = mobilised_deg(s.sxx, s.szz, s.sxz);
                assert!(
                    (got - want).abs() < 1e-9,
                    "{m:?} {c:?} u={u}: {got} vs {want}"
                );
            }
        }
    }
    // the two shipped piles that could not stand: 45° and asin(1/√3) = 35.26°
    let poured = outer_sector_mobilised_deg(
        (45.0 * DEG).tan() * (15.0 * DEG).tan(),
        (15.0 * DEG).tan() - 1.0,
        3f64.sqrt(),
    );
    assert!((poured - 45.0).abs() < 1e-9, "{poured}");
    let sieved = outer_sector_mobilised_deg(1.0 / 3.0, 0.0, 3f64.sqrt());
    assert!(
        (sieved - (1.0 / 3f64.sqrt()).asin() / DEG).abs() < 1e-9,
        "{sieved}"
    );
}

/// The lattice's outer sectors mobilise the angle of the formula, for asymmetric and symmetric
/// rules, poured and sieved (a sieved asymmetric pile's left half is the mirror rule: −μ).
#[test]
fn lattice_outer_sector_follows_the_formula() {
    let t = |d: f64| (d * DEG).tan();
    let cases = [
        (
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
            3f64.sqrt(),
            "poured",
        ),
        (
            json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 25}),
            2.0,
            "poured",
        ),
        (
            json!({"kind": "asymmetric", "theta_left_deg": 35, "theta_right_deg": 20}),
            2.0,
            "sieved",
        ),
        (
            json!({"kind": "symmetric", "theta_deg": 30}),
            3f64.sqrt(),
            "sieved",
        ),
        (json!({"kind": "symmetric", "theta_deg": 20}), 2.0, "sieved"),
    ];
    for (rule, chi, construction) in cases {
        let (tl, tr) = match rule["kind"].as_str().unwrap() {
            "symmetric" => {
                let a = rule["theta_deg"].as_f64().unwrap();
                (a, a)
            }
            _ => (
                rule["theta_left_deg"].as_f64().unwrap(),
                rule["theta_right_deg"].as_f64().unwrap(),
            ),
        };
        let (eta, mu) = (t(tl) * t(tr), t(tr) - t(tl));
        let sc = wedge(rule.clone(), chi, construction, 400);
        let (v, field) = verdict_and_field(&sc);
        let right = outer_sector_mobilised_deg(eta, mu, chi);
        // left half: poured mirrors the rule (same angle), sieved keeps it (the mirror of the
        // left half is the rule with θL, θR swapped: μ → −μ)
        let left = if construction == "poured" {
            right
        } else {
            outer_sector_mobilised_deg(eta, -mu, chi)
        };
        let (lp, lm) = (t(tr), -t(tl));
        let left_edge = if construction == "poured" { -lp } else { lm };
        let mr = median(outer_sector(&field, lp, 1.0));
        let ml = median(outer_sector(&field, left_edge, -1.0));
        assert!(
            (mr - right).abs() < 0.2,
            "{rule} right: lattice {mr}, formula {right}"
        );
        assert!(
            (ml - left).abs() < 0.2,
            "{rule} left: lattice {ml}, formula {left}"
        );
        // the outer sector is where the pile mobilises most for these rules
        let most = right.max(left);
        assert!(
            (v.max_mobilised_deg - most).abs() < 0.3,
            "{rule}: max {} against the outer sector's {most}",
            v.max_mobilised_deg
        );
    }
}

/// An inadmissible pile (the old hero: 45°/15° poured on a 30° slope, outer sector 45°) is a
/// warning in the summary and in result.json.
#[test]
fn a_pile_that_cannot_stand_is_a_warning() {
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/poured_wedge_45_15.json");
    let out = tempdir("coulomb-warn");
    let st = Command::new(bin())
        .arg("run")
        .arg(&fixture)
        .args(["--set", r#"material={"friction_deg": 30}"#, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let stdout = String::from_utf8_lossy(&st.stdout);
    assert!(
        stdout.contains("NOT admissible for friction 30 deg")
            && stdout.contains("warning: Coulomb: the pile mobilises up to 44.9"),
        "{stdout}"
    );
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let c = &r["coulomb"];
    assert_eq!(c["admissible"], false);
    assert_eq!(c["friction_deg"], 30.0);
    assert!(c["warning"].as_str().unwrap().contains("could not stand"));
    let max = c["max_mobilised_deg"].as_f64().unwrap();
    assert!((max - 45.0).abs() < 0.1, "{max}");
    // the whole pile mobilises more than 30°: the inner sector too
    assert!(c["fraction_above"].as_f64().unwrap() > 0.99);
    assert_eq!(c["fraction_by"], "area");
    assert_eq!(c["tolerance_deg"], TOLERANCE_DEG);
    assert_eq!(c["field_source"], "default");
    assert_eq!(r["field"]["default_bins"], true);
    // the picture: every counted bin outlined above the break, the break on the colour bar
    let svg = std::fs::read_to_string(out.join("coulomb.svg")).unwrap();
    assert!(svg.contains("binmap-threshold") && svg.contains("φ = 30°"));
    let above = svg.split("binmap-above").nth(1).unwrap();
    let outlined = above.split("</g>").next().unwrap().matches("<rect").count();
    assert_eq!(outlined, c["counted_bins"].as_u64().unwrap() as usize);
    // field.csv has the angle as its last column
    let csv = std::fs::read_to_string(out.join("field.csv")).unwrap();
    assert!(csv
        .lines()
        .any(|l| l == "x,z,sigma_zz,sigma_xx,sigma_xz,fill,mobilised_deg"));
    // without a material: the angle, but no verdict
    let out2 = tempdir("coulomb-nomat");
    let st = Command::new(bin())
        .arg("run")
        .arg(&fixture)
        .args([
            "--no-plots",
            "--set",
            "lattice.layers=100",
            "--set",
            "output.profiles=[]",
            "--out",
        ])
        .arg(&out2)
        .output()
        .unwrap();
    assert!(st.status.success());
    let r: Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("result.json")).unwrap()).unwrap();
    assert!(r["coulomb"]["max_mobilised_deg"].as_f64().unwrap() > 40.0);
    for k in ["friction_deg", "admissible", "fraction_above"] {
        assert!(r["coulomb"][k].is_null(), "{k}");
    }
    assert!(!String::from_utf8_lossy(&st.stdout).contains("warning: Coulomb"));
}

/// The angle column is the formula applied to the bin's stress, and the verdict counts only
/// bins covered at least half.
#[test]
fn the_column_is_the_mobilised_angle_of_the_bins_stress() {
    let (v, f) = verdict_and_field(&fpa(20.0, 200));
    let mut partial = 0;
    for i in 0..f.len() {
        let want = mobilised_deg(f.sigma_xx()[i], f.sigma_zz()[i], f.sigma_xz()[i]);
        let got = f.mobilised_deg()[i];
        assert!(got == want || (got.is_nan() && want.is_nan()), "bin {i}");
        partial += usize::from(f.fill()[i] < 0.5);
    }
    assert!(partial > 0, "the surface cuts some bins");
    assert_eq!(
        v.counted_bins + partial,
        v.bins,
        "only the partial bins are left out"
    );
}

/// Slabs get a verdict only with `output.field`; the material is validated.
#[test]
fn slabs_and_material_validation() {
    let base = json!({
        "name": "slab",
        "lattice": {"kind": "slab", "width": 101, "layers": 40, "sides": "walls"},
        "rule": {"kind": "symmetric", "theta_deg": 30},
        "material": {"friction_deg": 30}
    });
    let sc = scenario(base.clone());
    let out = propagate(&sc).unwrap();
    assert!(ResultDoc::new(&sc, &out, 0.0, 1).coulomb.is_none());
    let mut with_field = base.clone();
    with_field["output"] = json!({"field": {"bin_layers": 8, "bin_columns": 8}});
    let sc = scenario(with_field);
    let out = propagate(&sc).unwrap();
    let v = ResultDoc::new(&sc, &out, 0.0, 1).coulomb.expect("verdict");
    assert!(v.max_mobilised_deg > 0.0 && v.max_mobilised_deg <= 90.0);
    assert_eq!(v.field_source, "output.field");
    for bad in [json!(0), json!(90), json!(-5), json!(120), json!("steep")] {
        let mut s = base.clone();
        s["material"] = json!({"friction_deg": bad});
        let err = Scenario::from_value(s, "t").and_then(|s| s.validate().map(|_| ()));
        let msg = err.expect_err("refused").to_string();
        assert!(msg.contains("friction_deg"), "{bad}: {msg}");
    }
    let mut s = base;
    s["material"] = json!({"friction_deg": 30, "cohesion": 1});
    assert!(Scenario::from_value(s, "t").is_err());
}

/// Every bundled scenario either declares a material and is admissible, or says in its
/// description why the verdict does not apply; every wedge declares one.
#[test]
fn every_bundled_scenario_can_stand_or_says_why_not() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let sc = Scenario::load(&path, &[]).unwrap().validate().unwrap();
        let wedge = sc.as_scenario().to_value()["lattice"]["kind"] == "wedge";
        match sc.material {
            Some(m) => {
                let (v, _) = verdict_and_field(&sc);
                assert_eq!(v.admissible, Some(true), "{}: {v:?}", path.display());
                assert!(v.max_mobilised_deg <= m.friction_deg + TOLERANCE_DEG);
                checked += 1;
            }
            None => {
                assert!(
                    !wedge,
                    "{}: a wedge must declare its material",
                    path.display()
                );
                assert!(
                    sc.description.contains("Coulomb verdict: not applicable"),
                    "{}",
                    path.display()
                );
            }
        }
    }
    assert!(checked >= 5, "{checked} wedges checked");
}
