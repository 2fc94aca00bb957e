//! Deep lattices: total-load conservation to 1e-12 relative at every depth, and its growth with
//! depth (the error-growth table of docs/hard-cases.md: run with `--nocapture` to print it).
//!
//! Reproduce the table:
//! `cargo test --release --test deep_lattices -- --nocapture --test-threads 1`

mod common;
use common::*;
use serde_json::{json, Value};

/// Every rule, with a Trollope variant usable on periodic slabs (k = 1: no row force).
fn rules(periodic: bool) -> Vec<Value> {
    all_rules()
        .into_iter()
        .map(|r| {
            if periodic && r["kind"] == "trollope" {
                json!({"kind": "trollope", "theta_deg": 30, "k": 1.0})
            } else {
                r
            }
        })
        .collect()
}

fn label(rule: &Value) -> String {
    let mut m = rule.as_object().unwrap().clone();
    let kind = m.remove("kind").unwrap();
    let params: Vec<String> = m.iter().map(|(k, v)| format!("{k}={v}")).collect();
    format!("{} {}", kind.as_str().unwrap(), params.join(" "))
}

fn narrow(sides: &str) {
    let depths = [100usize, 1_000, 10_000, 100_000, 1_000_000];
    let mut table = format!(
        "narrow slab, width 16, sides = {sides}, grain_weight 0.7: |base + walls − total| / |total|\n| rule |"
    );
    for d in depths {
        table += &format!(" {d} |");
    }
    table += "\n";
    for rule in rules(sides == "periodic") {
        table += &format!("| {} |", label(&rule));
        for layers in depths {
            let o = run(
                json!({"kind": "slab", "width": 16, "layers": layers, "sides": sides}),
                rule.clone(),
                json!({"grain_weight": 0.7}),
            );
            let (ex, ez) = conservation_error(&o);
            let e = ex.max(ez);
            assert!(e < 1e-12, "{rule} {sides} {layers} layers: residual {e:e}");
            assert_eq!(o.diagnostics.tensile_contacts, 0, "{rule}");
            if sides == "periodic" {
                // every column carries the same load: each base site holds layers × weight
                let want = 0.7 * layers as f64;
                for f in &o.base.force_z {
                    assert!(
                        (f - want).abs() < 1e-12 * want,
                        "{rule} {layers}: site {f} vs {want}"
                    );
                }
            }
            table += &format!(" {e:.1e} |");
        }
        table += "\n";
    }
    eprintln!("{table}");
}

#[test]
fn narrow_periodic_slab_conserves_load_and_per_site_forces_to_a_million_layers() {
    narrow("periodic");
}

#[test]
fn narrow_walled_slab_conserves_load_to_a_million_layers() {
    narrow("walls");
}

#[test]
fn wide_lattices_conserve_load_at_ten_thousand_layers() {
    let chi = 1.8;
    let cases = [
        (
            json!({"kind": "wedge", "surface_slope": chi, "construction": "poured"}),
            json!({"kind": "asymmetric", "theta_left_deg": 45, "theta_right_deg": 15}),
        ),
        (
            json!({"kind": "wedge", "surface_slope": chi, "construction": "poured"}),
            json!({"kind": "trollope", "theta_deg": 30, "k": 0.4}),
        ),
        (
            json!({"kind": "wedge", "surface_slope": chi, "construction": "sieved"}),
            json!({"kind": "three_neighbour", "theta_deg": 35, "alpha": 0.7}),
        ),
        (
            json!({"kind": "slab", "width": 2000, "sides": "walls"}),
            json!({"kind": "q_model", "neighbours": 3, "q": [0.2, 0.5, 0.3]}),
        ),
    ];
    let mut table = String::from("wide lattices, grain_weight 0.7: relative residual\n| lattice, rule | 100 | 1000 | 10000 |\n");
    for (lattice, rule) in cases {
        table += &format!(
            "| {} {}, {} |",
            lattice["kind"].as_str().unwrap_or(""),
            lattice["construction"].as_str().unwrap_or("walls"),
            label(&rule)
        );
        for layers in [100, 1_000, 10_000] {
            let mut l = lattice.clone();
            l["layers"] = json!(layers);
            let o = run(l, rule.clone(), json!({"grain_weight": 0.7}));
            let (ex, ez) = conservation_error(&o);
            let e = ex.max(ez);
            assert!(e < 1e-12, "{lattice} {rule} {layers}: residual {e:e}");
            table += &format!(" {e:.1e} |");
        }
        table += "\n";
    }
    eprintln!("{table}");
}
