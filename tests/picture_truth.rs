//! Pictures that show what the lattice did: the heat map's cells carry each grain's σzz over
//! its own cell (so a row of the map carries the layer's load, no fake zeros between grains on a
//! staggered lattice), the profile plots mark where theory puts the rays with the shares the
//! lattice actually carries, the q-model's and three-neighbour rule's Gaussian spreads match
//! the lattice, the colour bar states its range, and titles name the `--set` overrides.

mod common;
use common::*;
use forcelattice::engine::{propagate, Outcome, Profile};
use forcelattice::pictures::{self, predicted::profile_prediction, EnsembleInfo};
use forcelattice::scenario::{Scenario, Valid};
use serde_json::{json, Value};

fn response(name: &str, rule: Value, width: usize, layers: usize) -> Valid {
    Scenario::from_value(
        json!({
            "name": name,
            "lattice": {"kind": "slab", "width": width, "layers": layers, "sides": "walls"},
            "rule": rule,
            "load": {"grain_weight": 0, "point_loads": [{"x": 0, "layer": 0, "fz": 1}]},
            "output": {"profiles": [layers / 2]}
        }),
        "test",
    )
    .unwrap()
    .validate()
    .unwrap()
}

/// Run as `forcelattice run` does and write the pictures with `overrides`.
fn pictures_of(
    sc: &Valid,
    tag: &str,
    overrides: &[String],
) -> (TempDir, Outcome, pictures::ResponseField) {
    let dir = tempdir(tag);
    let mut out = propagate(&pictures::recording_scenario(sc)).unwrap();
    let rec = out.clone();
    let field = pictures::take_field(sc, &mut out).expect("a point-load response");
    let info = EnsembleInfo::default();
    pictures::write_pictures_with(&dir, sc, &out, Some(&field), info, overrides).unwrap();
    (dir, rec, field)
}

fn svg(dir: &std::path::Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap()
}

/// Every row of the heat map carries its layer's σzz: Σ cells σ Δx equals Σ grains σ s for
/// each recorded layer, on the staggered lattice of rectified Trollope (every other layer
/// shifted by half a spacing: the cells are half a spacing wide, each grain fills its two) and
/// on the unstaggered three-neighbour lattice (one cell per grain). Cells of one grain hold its
/// value, and no cell between two loaded grains of a layer reads 0.
#[test]
fn heat_map_rows_carry_each_layers_load_on_the_grains_own_cells() {
    for (rule, staggered) in [
        (
            json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.5}),
            true,
        ),
        (
            json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5}),
            false,
        ),
    ] {
        let sc = response("cells", rule.clone(), 301, 60);
        let (_, rec, f) = pictures_of(&sc, "truth-cells", &[]);
        let s = rec.column_spacing;
        let dx = f.x[1] - f.x[0];
        let want = if staggered { 0.5 * s } else { s };
        assert!(
            (dx - want).abs() < 1e-9 * s,
            "{rule}: cell width {dx}, spacing {s}"
        );
        let mut rows: Vec<&Profile> = rec.profiles.iter().collect();
        rows.push(&rec.base);
        let mut checked = 0;
        for p in rows {
            let Some(k) = f.z.iter().position(|&z| z == p.z) else {
                continue;
            };
            let row = f.sigma_zz.row(k);
            let lattice: f64 = p.sigma_zz.iter().sum::<f64>() * s;
            let picture: f64 = row.iter().sum::<f64>() * dx;
            assert!(
                (picture - lattice).abs() < 1e-6 * lattice.abs().max(1e-12),
                "{rule} layer {}: picture carries {picture}, lattice {lattice}",
                p.layer
            );
            // between the first and the last loaded cell of the row, a zero cell is a zero
            // grain
            let nz: Vec<usize> = (0..row.len()).filter(|&i| row[i] != 0.0).collect();
            if let (Some(&a), Some(&b)) = (nz.first(), nz.last()) {
                for i in a..=b {
                    if row[i] == 0.0 {
                        let j = p
                            .x
                            .iter()
                            .enumerate()
                            .min_by(|u, v| (u.1 - f.x[i]).abs().total_cmp(&(v.1 - f.x[i]).abs()))
                            .unwrap()
                            .0;
                        assert_eq!(p.sigma_zz[j], 0.0, "{rule}: fake zero at x = {}", f.x[i]);
                    }
                }
            }
            checked += 1;
        }
        assert!(checked >= 2, "{rule}: rows checked {checked}");
    }
}

/// The marks on the base plot sit where the lattice's rays arrive, labelled with the shares of
/// the load the lattice carries on either side (asymmetric rule: 1 − s and s, s the left share).
#[test]
fn base_marks_the_predicted_rays_with_the_shares_the_lattice_carries() {
    let sc = response(
        "asym",
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        601,
        120,
    );
    let (dir, rec, _) = pictures_of(&sc, "truth-marks", &[]);
    let base = svg(&dir, "base.svg");
    let marks: Vec<(f64, String)> = base
        .match_indices("<g class=\"mark\"")
        .map(|(i, _)| {
            let tag = &base[i..i + base[i..].find('>').unwrap()];
            let attr = |k: &str| {
                let a = tag.find(&format!("{k}=\"")).unwrap() + k.len() + 2;
                tag[a..a + tag[a..].find('"').unwrap()].to_string()
            };
            (attr("data-x").parse().unwrap(), attr("data-label"))
        })
        .collect();
    assert_eq!(marks.len(), 2, "{marks:?}");
    let b = &rec.base;
    let s = rec.column_spacing;
    let total: f64 = b.sigma_zz.iter().sum::<f64>() * s;
    for (x, label) in &marks {
        // the lattice's peak on this side of the load
        let side = |v: f64| v.signum() == x.signum();
        let (px, _) = b.x.iter().zip(&b.sigma_zz).filter(|(v, _)| side(**v)).fold(
            (0.0, f64::NEG_INFINITY),
            |m, (&v, &z)| if z > m.1 { (v, z) } else { m },
        );
        assert!((px - x).abs() <= s, "mark at {x}, lattice peak at {px}");
        let share: f64 =
            b.x.iter()
                .zip(&b.sigma_zz)
                .filter(|(v, _)| side(**v))
                .map(|(_, z)| z * s)
                .sum::<f64>()
                / total;
        assert_eq!(label, &format!("{share:.2}"), "mark at {x}");
    }
}

/// Rays with a width spread into Gaussians that match the lattice (q-model: one diffusing
/// peak; three-neighbour: two spreading rays), and the plots draw them.
#[test]
fn predicted_gaussian_spreads_match_the_lattice() {
    for (rule, name) in [
        (
            json!({"kind": "q_model", "neighbours": 3, "q": [0.25, 0.5, 0.25]}),
            "predicted Gaussian (σ = ",
        ),
        (
            json!({"kind": "three_neighbour", "theta_deg": 45, "alpha": 0.5}),
            "predicted Gaussian rays",
        ),
    ] {
        let sc = response("spread", rule.clone(), 401, 150);
        let (dir, rec, _) = pictures_of(&sc, "truth-spread", &[]);
        let b = &rec.base;
        let pr = profile_prediction(&sc, b.layer, &b.x).expect("a prediction");
        let spread = pr.spread.expect("rays with a width");
        let l1: f64 = b
            .sigma_zz
            .iter()
            .zip(&spread)
            .map(|(a, t)| (a - t).abs())
            .sum();
        let mass: f64 = b.sigma_zz.iter().map(|a| a.abs()).sum();
        assert!(l1 < 0.05 * mass, "{rule}: L1 {l1} against {mass}");
        assert!(
            svg(&dir, "base.svg").contains(name),
            "{rule}: base shows {name}"
        );
        assert!(svg(&dir, "profiles.svg").contains("predicted"), "{rule}");
    }
}

/// The heat map's colour bar states its range and paints zero apart; titles name the overrides
/// (and only when there are some).
#[test]
fn colour_bar_states_its_range_and_titles_name_the_overrides() {
    let sc = response(
        "asym",
        json!({"kind": "asymmetric", "theta_left_deg": 40, "theta_right_deg": 20}),
        201,
        40,
    );
    let sets = [
        "lattice.layers=40".to_string(),
        "rule.theta_left_deg=40".to_string(),
    ];
    let (dir, _, f) = pictures_of(&sc, "truth-titles", &sets);
    let max = f.sigma_zz.iter().cloned().fold(0.0f64, f64::max);
    let map = svg(&dir, "response.svg");
    assert!(map.contains("white: 0"), "zero is named on the bar");
    let top = format!("to {}", (max * 1e4).round() / 1e4);
    assert!(map.contains(&top), "the bar's top {top} is stated");
    for name in ["base.svg", "profiles.svg", "response.svg"] {
        let s = svg(&dir, name);
        assert!(
            s.contains("--set lattice.layers=40, rule.theta_left_deg=40"),
            "{name} names the overrides"
        );
    }
    let (dir, _, _) = pictures_of(&sc, "truth-plain", &[]);
    assert!(!svg(&dir, "base.svg").contains("--set"));
    assert_eq!(pictures::subtitle(&[]), "");
    let long = format!(
        "material={{\"friction_deg\": 30, \"note\": \"{}\"}}",
        "x".repeat(80)
    );
    let sub = pictures::subtitle(&[long]);
    assert!(sub.ends_with('…') && sub.chars().count() < 60, "{sub}");
}
