//! Base profiles of cones of repose in the OSL continuum (docs/cone-theory.md): the poured cone
//! (FPA closure) against the sieved cone (the symmetric closure with the same η = 1), each
//! against the wedge of the same closure, at φ = 33°; writes `docs/cone_base_profiles.svg` (or
//! the path given as the first argument) and prints the centre and peak of each for
//! φ = 30°…35° and both hoop closures.
//!
//! `cargo run --release --example cone_profiles [OUT.svg]`

use forcelattice::continuum::cone::{solve_cone, Geometry, Hoop};
use forcelattice::continuum::{poured_osl_wedge_szz, Construction, OslModel};
use forcelattice::theory::cone::{cone_base_profile, fpa_closure};
use std::path::PathBuf;
use svgplot::{line_plot, Axis, LinePlot, Rgb, Series};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The picture's angle of repose.
const PHI_DEG: f64 = 33.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out_path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("docs/cone_base_profiles.svg"));
    table()?;
    let phi = PHI_DEG * DEG;
    let chi = 1.0 / phi.tan();
    let n = 481;
    let r: Vec<f64> = (0..n)
        .map(|i| -chi + 2.0 * chi * i as f64 / (n - 1) as f64)
        .collect();
    let fpa = fpa_closure(phi);
    let sym = OslModel::new(1.0, 0.0);
    let hoop = Hoop::EqualsRadial;
    let poured = cone_base_profile(&fpa, hoop, chi, Construction::Poured, &r)?;
    let sieved = cone_base_profile(&sym, hoop, chi, Construction::Sieved, &r)?;
    let poured_nos = cone_base_profile(&fpa, Hoop::NoShear, chi, Construction::Poured, &r)?;
    let wedge = |m: &OslModel| -> Result<Vec<f64>, Box<dyn std::error::Error>> {
        Ok(r.iter()
            .map(|&x| poured_osl_wedge_szz(m, chi, 1.0, x, 1.0))
            .collect::<Result<_, _>>()?)
    };
    let (wp, ws) = (wedge(&fpa)?, wedge(&sym)?);
    let blue = Rgb(0x1f, 0x4e, 0x9a);
    let red = Rgb(0xc0, 0x39, 0x2b);
    let mut plot = LinePlot::new(
        format!(
            "Base of a pile at repose, φ = {PHI_DEG}°: centre/peak {:.3} (poured cone), {:.3} (poured wedge)",
            poured.centre_over_peak,
            wp[n / 2] / wp.iter().cloned().fold(0.0, f64::max)
        ),
        Axis::new("r / h (cone), x / h (wedge)").with_range(-chi, chi),
        Axis::new("base σzz / (ρ g h)").with_range(-0.2, 0.9),
    )
    .with_series(Series::line("poured cone: FPA, η = 1, μ = −2 tan φ, σφφ = σrr", &r, &poured.sigma_zz).with_color(red).with_width(3))
    .with_series(Series::line("poured cone, σφφ = η σzz (pulls at the axis)", &r, &poured_nos.sigma_zz).with_color(Rgb(0xe6, 0x7e, 0x22)))
    .with_series(Series::line("sieved cone: η = 1, μ = 0", &r, &sieved.sigma_zz).with_color(blue).with_width(3))
    .with_series(Series::line("poured wedge (FPA)", &r, &wp).with_color(red).dashed())
    .with_series(Series::line("sieved wedge (η = 1, μ = 0)", &r, &ws).with_color(blue).dashed());
    plot.width = 900;
    plot.height = 560;
    line_plot(&out_path, &plot)?;
    println!("wrote {}", out_path.display());
    Ok(())
}

/// The centre and the peak of the poured (FPA) and sieved (η = 1, μ = 0) cones and wedges.
fn table() -> Result<(), Box<dyn std::error::Error>> {
    println!("phi  hoop           | poured cone: centre  peak  r_peak/h  centre/peak | sieved cone: centre  peak  r_peak/h | poured wedge: centre  peak  x_peak/h | weight err");
    for phi_deg in [30.0, 31.0, 32.0, 33.0, 34.0, 35.0] {
        let phi = phi_deg * DEG;
        let chi = 1.0 / phi.tan();
        for (name, hoop) in [
            ("s_ff = s_rr", Hoop::EqualsRadial),
            ("s_ff = eta s_zz", Hoop::NoShear),
        ] {
            let p = cone_base_profile(&fpa_closure(phi), hoop, chi, Construction::Poured, &[])?;
            let s = cone_base_profile(
                &OslModel::new(1.0, 0.0),
                hoop,
                chi,
                Construction::Sieved,
                &[],
            )?;
            let w = solve_cone(&fpa_closure(phi), hoop, chi, Geometry::Planar)?;
            let (wu, wpk) = w.peak()?;
            let err = ((p.base_force - p.weight) / p.weight)
                .abs()
                .max(((s.base_force - s.weight) / s.weight).abs());
            println!(
                "{phi_deg:.0}  {name:<15}| {:.6} {:.6} {:.6} {:.6} | {:.6} {:.6} {:.6} | {:.6} {:.6} {:.6} | {err:.1e}",
                p.centre, p.peak, p.peak_r_over_h, p.centre_over_peak, s.centre, s.peak, s.peak_r_over_h,
                w.centre(), wpk, wu
            );
        }
    }
    Ok(())
}
