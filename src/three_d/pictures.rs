//! The pictures of a 3D run: the base map (σzz over x, y) and the radial profile against the
//! theory (in r/h and σzz/ρgh when the grains have weight).

use super::engine::Outcome3d;
use super::report::ResultDoc3d;
use std::path::{Path, PathBuf};
use svgplot::{heatmap, line_plot, Axis, Heatmap, LinePlot, PlotError, Rgb, Series};

/// Cells per side of the base map.
const MAP_CELLS: usize = 160;

/// The base's σzz averaged into a `cells × cells` grid over its bounding square: cell centres
/// and values (row-major, one row per y), cells without a grain 0.
pub fn base_grid(x: &[f64], y: &[f64], v: &[f64], cells: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let half = x
        .iter()
        .chain(y)
        .fold(0.0f64, |m, a| m.max(a.abs()))
        .max(1e-9)
        * (1.0 + 1e-9);
    let n = cells.max(1);
    let w = 2.0 * half / n as f64;
    let mut sum = vec![0.0; n * n];
    let mut count = vec![0u32; n * n];
    for g in 0..x.len() {
        let i = (((x[g] + half) / w) as usize).min(n - 1);
        let j = (((y[g] + half) / w) as usize).min(n - 1);
        sum[j * n + i] += v[g];
        count[j * n + i] += 1;
    }
    let centres: Vec<f64> = (0..n).map(|k| -half + (k as f64 + 0.5) * w).collect();
    let values = sum
        .iter()
        .zip(&count)
        .map(|(s, c)| if *c > 0 { s / *c as f64 } else { 0.0 })
        .collect();
    (centres.clone(), centres, values)
}

/// Draw `base_map.svg` and `base_radial.svg` into `dir`.
pub fn write_pictures(
    dir: &Path,
    doc: &ResultDoc3d,
    out: &Outcome3d,
) -> Result<Vec<PathBuf>, PlotError> {
    let area = doc.lattice.site_area;
    let b = &out.base;
    let szz: Vec<f64> = b.fz.iter().map(|f| f / area).collect();
    let cells = MAP_CELLS.min(((b.x.len() as f64).sqrt() as usize).max(1));
    let (gx, gy, gv) = base_grid(&b.x, &b.y, &szz, cells);
    let name = if doc.name.is_empty() {
        "3D run"
    } else {
        &doc.name
    };
    let mut map = Heatmap::new(
        format!(
            "{name}: base σzz, {} layers, {} stacking",
            doc.lattice.layers, doc.lattice.stacking
        ),
        &gx,
        &gy,
        &gv,
    );
    map.x_axis = Axis::new("x").with_unit("layer spacings");
    map.z_axis = Axis::new("y (increasing downward)").with_unit("layer spacings");
    map.value_label = "σzz [weight / area]".into();
    map.width = 760;
    map.height = 700;
    let map_path = dir.join("base_map.svg");
    heatmap(&map_path, &map)?;

    let r = &doc.base_radial;
    let (scale_r, scale_s, xl, yl) = match &doc.theory {
        Some(t) if t.rho_g > 0.0 => (
            t.height,
            t.rho_g * t.height,
            "r / h",
            "σzz / ρgh (ring average)",
        ),
        _ => (1.0, 1.0, "r [layer spacings]", "σzz (ring average)"),
    };
    let rx: Vec<f64> = r.r.iter().map(|v| v / scale_r).collect();
    let ry: Vec<f64> = r.sigma_zz.iter().map(|v| v / scale_s).collect();
    let ty: Option<Vec<f64>> = r
        .theory_sigma_zz
        .as_ref()
        .map(|t| t.iter().map(|v| v / scale_s).collect());
    let mut plot = LinePlot::new(
        format!("{name}: base, azimuthal average"),
        Axis::new(xl),
        Axis::new(yl),
    )
    .with_series(Series::points("lattice", &rx, &ry));
    let oy: Option<Vec<f64>> = r
        .osl_sigma_zz
        .as_ref()
        .map(|t| t.iter().map(|v| v / scale_s).collect());
    if let (Some(ty), Some(t)) = (&ty, &doc.theory) {
        let label = match t.kind {
            "three_rays_cone" => "theory (exact lattice): three rays, (ρg/3) Σ h_k",
            "osl_cone" => "theory: OSL cone, the rule's closure",
            _ => "theory: ρgh",
        };
        plot = plot.with_series(Series::line(label, &rx, ty).dashed());
    }
    if let Some(oy) = &oy {
        plot = plot.with_series(
            Series::line("OSL cone, averaged closure η = tan²θ/2", &rx, oy)
                .with_color(Rgb(0, 140, 60))
                .with_width(2),
        );
    }
    let radial_path = dir.join("base_radial.svg");
    line_plot(&radial_path, &plot)?;
    Ok(vec![map_path, radial_path])
}
