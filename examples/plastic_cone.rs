//! The base of the bundled plastic cone (`scenarios/plastic_cone.json`: a sieved bcc core of a
//! quarter of the pile's half-width inside a poured FPA mantle) beside the plain poured pile's,
//! a core of half the half-width, and the plain sieved pile (the core holding the whole pile):
//! writes `docs/plastic_cone_base.svg` (or the path given as the first argument) and prints each
//! run's base centre over base maximum.
//!
//! `cargo run --release --example plastic_cone [OUT.svg]`

use forcelattice::engine::propagate;
use forcelattice::pictures::{core_bases_svg, CoreBase};
use forcelattice::scenario::Scenario;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out_path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("docs/plastic_cone_base.svg"));
    let chi = 3f64.sqrt();
    let mut runs = Vec::new();
    for (name, fraction) in [
        ("poured FPA alone", 0.0),
        ("plastic cone: sieved bcc core, |x| < 0.25 χz", 0.25),
        ("sieved bcc core, |x| < 0.5 χz", 0.5),
        ("sieved bcc alone (core = pile)", 1.0),
    ] {
        let sc = Scenario::load(
            Path::new("scenarios/plastic_cone.json"),
            &[format!("lattice.strata.0.core.fraction={fraction}")],
        )?
        .validate()?;
        let out = propagate(&sc)?;
        let b = &out.base;
        let max = b.sigma_zz.iter().fold(0.0f64, |m, v| m.max(*v));
        let (s, n) =
            b.x.iter()
                .zip(&b.sigma_zz)
                .filter(|(x, _)| x.abs() <= 0.05 * chi * b.z)
                .fold((0.0, 0.0), |(s, n), (_, v)| (s + v, n + 1.0));
        println!(
            "{name}: base centre {:.2}, maximum {max:.2}, centre/max {:.3}",
            s / n,
            s / n / max
        );
        runs.push((
            name,
            out,
            (fraction > 0.0 && fraction < 1.0).then_some(fraction),
        ));
    }
    let pics: Vec<CoreBase> = runs
        .iter()
        .map(|(name, out, edge)| CoreBase {
            name: name.to_string(),
            out,
            edge: *edge,
            chi,
        })
        .collect();
    core_bases_svg(
        &out_path,
        "Base of a poured pile (FPA, repose 30°, 360 layers) with a sieved plastic cone",
        &pics,
    )?;
    println!("wrote {}", out_path.display());
    Ok(())
}
