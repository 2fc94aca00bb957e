//! `coulomb.svg`: the mobilised friction angle of the coarse-grained field over the pile, on a
//! 0–90° colour scale that breaks at the material's friction angle (cool below, warm and
//! outlined above), with the free surface and the characteristics through the apex that bound
//! the outer sectors (where the OSL continuum of a pile at repose is exactly at incipient
//! failure: [`crate::coarse_graining::coulomb::outer_sector_mobilised_deg`]).

use crate::coarse_graining::coulomb::{counted_bins, outer_sector_mobilised_deg};
use crate::coarse_graining::StressField;
use crate::scenario::{Construction, LatticeSpec, Valid};
use std::path::{Path, PathBuf};
use svgplot::{bin_map, BinMap, Cell, PlotError, Polyline, Rgb};

/// File name of the picture.
pub const COULOMB_SVG: &str = "coulomb.svg";

/// The outer-sector boundaries of a wedge `(right, left)` as slopes `x/z`: the characteristic
/// whose upward trace leaves the right half's outer sector (`λ+`), and the left half's (`−λ+`
/// poured, `λ−` sieved); `None` without an OSL continuum with rays inside the pile.
fn sector_slopes(sc: &Valid, chi: f64, construction: Construction) -> Option<(f64, f64)> {
    if !sc.strata.is_empty() {
        return None; // strata: one closure per stratum, no sectors through the apex
    }
    let m = sc.rule.osl_model().ok().flatten()?;
    let (lp, lm) = m.slopes();
    let left = match construction {
        Construction::Poured => -lp,
        Construction::Sieved => lm,
    };
    (lp.is_finite() && lp.abs() < chi && left.abs() < chi).then_some((lp, left))
}

/// Draw `coulomb.svg` for a wedge's field (nothing for slabs: their point loads have no free
/// surface to draw; the field's column is in field.csv).
pub(super) fn coulomb_plot(
    dir: &Path,
    sc: &Valid,
    field: &StressField,
    subtitle: &str,
) -> Result<Option<PathBuf>, PlotError> {
    let LatticeSpec::Wedge {
        surface_slope: chi,
        construction,
        ..
    } = sc.lattice
    else {
        return Ok(None);
    };
    if field.is_empty() {
        return Ok(None);
    }
    let mask = counted_bins(field);
    let phi = field.mobilised_deg();
    let cells: Vec<Cell> = (0..field.len())
        .map(|i| {
            let (x0, x1) = field.x_range(i);
            let (z0, z1) = field.z_range(i);
            Cell {
                x0,
                x1,
                z0,
                z1,
                value: phi[i],
                counted: mask[i],
            }
        })
        .collect();
    if !cells.iter().any(|c| c.value.is_finite()) {
        return Ok(None);
    }
    let h = sc.lattice.layers() as f64;
    let friction = sc.material.map(|m| m.friction_deg);
    let black = Rgb(0, 0, 0);
    let mut lines = vec![Polyline {
        name: format!("free surface x = ±{chi:.4} z"),
        points: vec![(-chi * h, h), (0.0, 0.0), (chi * h, h)],
        dashed: false,
        color: black,
    }];
    let mut sector = String::new();
    if let Some((r, l)) = sector_slopes(sc, chi, construction) {
        let model = sc.rule.osl_model().ok().flatten();
        if let Some(m) = model {
            let outer = outer_sector_mobilised_deg(m.eta, m.mu, chi);
            sector = format!("; OSL outer sector {outer:.2}°");
        }
        for slope in [r, l] {
            lines.push(Polyline {
                name: "outer-sector edge (characteristic)".into(),
                points: vec![(0.0, 0.0), (slope * h, h)],
                dashed: true,
                color: Rgb(0x33, 0x33, 0x33),
            });
        }
    }
    let title = match friction {
        Some(f) => format!(
            "{}: mobilised friction angle φ_mob (material φ = {f}°{sector}){subtitle}",
            sc.name
        ),
        None => format!(
            "{}: mobilised friction angle φ_mob (no material given{sector}){subtitle}",
            sc.name
        ),
    };
    let map = BinMap {
        title,
        x_label: "x [layer spacings]".into(),
        z_label: format!(
            "depth z [layer spacings] (bins {} × {:.3})",
            field.bin_layers, field.bin_width
        ),
        value_label: "φ_mob [deg]".into(),
        cells: &cells,
        range: (0.0, 90.0),
        threshold: friction,
        threshold_label: friction.map_or(String::new(), |f| format!("φ = {f}°")),
        lines,
        width: 1200,
        height: 560,
    };
    let path = dir.join(COULOMB_SVG);
    bin_map(&path, &map)?;
    Ok(Some(path))
}
