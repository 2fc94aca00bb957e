//! Pictures written next to result.json: SVG plots of what a run found.

use crate::plot::{line_plot, Axis, LinePlot, PlotError, Series};
use crate::propagation::Outcome;
use crate::scenario::{LatticeSpec, Scenario};
use crate::theory;
use std::path::Path;

/// Continuum base profile σzz(x) (ρg = 1) for a wedge, where a continuum model applies
/// (see [`theory::base_szz_unit_rho_g`]).
pub fn continuum_wedge_base(sc: &Scenario, xs: &[f64]) -> Option<Vec<f64>> {
    if !matches!(sc.lattice, LatticeSpec::Wedge { .. }) {
        return None;
    }
    theory::base_szz_unit_rho_g(sc, xs)
}

/// Plot the base profile (σzz / ρg) with the continuum prediction overlaid, as `dir/base.svg`.
pub fn base_plot(dir: &Path, sc: &Scenario, out: &Outcome) -> Result<(), PlotError> {
    let b = &out.base;
    let w = sc.load.grain_weight;
    let rho_g = w / (out.column_spacing * out.layer_spacing);
    let (ys, ylabel): (Vec<f64>, &str) = if rho_g > 0.0 {
        (b.sigma_zz.iter().map(|v| v / rho_g).collect(), "σzz / ρg")
    } else {
        (b.sigma_zz.clone(), "σzz")
    };
    let theory = if rho_g > 0.0 && sc.load.point_loads.is_empty() && sc.load.overload == 0.0 {
        continuum_wedge_base(sc, &b.x)
    } else {
        None
    };
    let title = format!("{}: base at depth {}", sc.name, b.z);
    let mut plot = LinePlot::new(
        title,
        Axis::new("x").with_unit("layer spacings"),
        Axis::new(ylabel),
    )
    .with_series(Series::line("lattice", &b.x, &ys));
    if let Some(t) = &theory {
        plot = plot.with_series(Series::line("continuum OSL", &b.x, t).dashed());
    }
    line_plot(dir.join("base.svg"), &plot)
}
