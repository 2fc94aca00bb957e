//! The sieved and the poured cone of `scenarios/cones/` on the lattice against theory
//! (docs/cones.md): base σzz/(ρgh) against r/h, ring averages, at 100 layers (or the layers
//! given as the second argument). Sieved: the symmetric rule (θ = 30°) against its exact
//! three-ray theory and the OSL cone of the averaged closure η = tan²θ/2. Poured: FPA at
//! repose 30°, each grain's texture oriented by its azimuth, against the OSL poured cone of the
//! rule's own closure (fpa_closure(30°), σφφ = η σzz − tan θL σrz). Writes
//! `docs/cone_lattice_profiles.svg` (or the path given as the first argument).
//!
//! `cargo run --release --example cone_lattice_profiles [OUT.svg] [LAYERS]`

use forcelattice::scenario::three_d::{read_document, Scenario3d};
use forcelattice::three_d::{compute, Run3d};
use std::path::{Path, PathBuf};
use svgplot::{line_plot, Axis, LinePlot, Rgb, Series};

fn run(file: &str, layers: usize) -> Result<Run3d, Box<dyn std::error::Error>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let doc = read_document(&path, &[format!("lattice.layers={layers}")])?;
    let sc = Scenario3d::from_value(doc, file)?.validate()?;
    Ok(compute(&sc)?)
}

/// r/h and the columns of `base_radial` over ρgh.
fn scaled(r: &Run3d) -> (Vec<f64>, Vec<f64>, Vec<f64>, Option<Vec<f64>>) {
    let (h, s) = match &r.doc.theory {
        Some(t) => (t.height, t.rho_g * t.height),
        None => (1.0, 1.0),
    };
    let b = &r.doc.base_radial;
    let f = |v: &[f64], k: f64| v.iter().map(|x| x / k).collect::<Vec<f64>>();
    (
        f(&b.r, h),
        f(&b.sigma_zz, s),
        b.theory_sigma_zz
            .as_deref()
            .map(|t| f(t, s))
            .unwrap_or_default(),
        b.osl_sigma_zz.as_deref().map(|t| f(t, s)),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("docs/cone_lattice_profiles.svg"));
    let layers: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(100);
    let sieved = run("scenarios/cones/sieved_cone.json", layers)?;
    let poured = run("scenarios/cones/poured_cone.json", layers)?;
    let (sr, sl, st, so) = scaled(&sieved);
    let (pr, pl, pt, _) = scaled(&poured);
    let so = so.unwrap_or_default();
    let blue = Rgb(0x1f, 0x4e, 0x9a);
    let red = Rgb(0xc0, 0x39, 0x2b);
    let cp = |r: &Run3d| {
        r.doc
            .comparison
            .as_ref()
            .and_then(|c| c.osl.as_ref())
            .map_or(f64::NAN, |o| o.base_l1_relative)
    };
    let mut plot = LinePlot::new(
        format!(
            "Cones of {layers} layers, surface at 30°: base against theory (L1 vs OSL: sieved {:.3}, poured {:.3})",
            cp(&sieved),
            cp(&poured)
        ),
        Axis::new("r / h").with_range(0.0, 1.8),
        Axis::new("base σzz / (ρ g h), ring average").with_range(0.0, 0.8),
    )
    .with_series(Series::points("sieved lattice (symmetric rule, θ = 30°)", &sr, &sl).with_color(blue))
    .with_series(Series::line("sieved: exact three-ray theory", &sr, &st).with_color(blue).dashed())
    .with_series(Series::line("sieved: OSL cone, averaged closure η = tan²θ/2, μ = 0", &sr, &so).with_color(Rgb(0x27, 0xae, 0x60)).with_width(2))
    .with_series(Series::points("poured lattice (FPA, φ = 30°, texture by azimuth)", &pr, &pl).with_color(red))
    .with_series(Series::line("poured: OSL cone, the rule's closure (fpa_closure, σφφ = ησzz − tanθL σrz)", &pr, &pt).with_color(Rgb(0x80, 0x10, 0x10)).with_width(2));
    plot.width = 1000;
    plot.height = 620;
    line_plot(&out, &plot)?;
    println!("wrote {}", out.display());
    for (name, r) in [("sieved", &sieved), ("poured", &poured)] {
        if let Some(o) = r.doc.comparison.as_ref().and_then(|c| c.osl.as_ref()) {
            println!(
                "{name}: L1 vs OSL {:.4}, centre lattice/OSL {:.4}, peak lattice/OSL {:.4}",
                o.base_l1_relative, o.centre_ratio, o.peak_ratio
            );
        }
    }
    Ok(())
}
