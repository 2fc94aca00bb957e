//! The base profiles of the two bundled silo fills side by side: runs
//! `scenarios/silo_poured.json` and `scenarios/silo_sieved.json` and writes
//! `docs/silo_fills.svg` (or the path given as the first argument).
//!
//! `cargo run --release --example silo_fills [OUT.svg]`

use forcelattice::engine::propagate;
use forcelattice::pictures::{silo_fills_svg, silo_theory};
use forcelattice::scenario::Scenario;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out_path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("docs/silo_fills.svg"));
    let mut runs = Vec::new();
    for name in ["silo_poured", "silo_sieved"] {
        let sc = Scenario::load(Path::new(&format!("scenarios/{name}.json")), &[])?.validate()?;
        let out = propagate(&sc)?;
        let th = silo_theory(&sc, &out).ok_or("no theory for a bundled silo")?;
        runs.push((name, out, th));
    }
    let (p, s) = (&runs[0], &runs[1]);
    silo_fills_svg(&out_path, (p.0, &p.1, &p.2), (s.0, &s.1, &s.2))?;
    println!("wrote {}", out_path.display());
    Ok(())
}
