//! Heat maps ([`Heatmap`]): a depth × x map of a scalar field, drawn as merged cells, with a
//! colour bar and overlaid rays.

use crate::axis::Axis;
use crate::chart::{chart_in, draw_frame, draw_mesh, Area, Chart};
use crate::colorbar;
use crate::colormap::{sample_map, ColorMapping, ColorScale, BELOW_COLOR, ZERO_COLOR};
use crate::coord::TickAxis;
use crate::figure::{draw_figure, layout};
use crate::grid::{downsample, Grid};
use crate::legend::draw_legend;
use crate::rays::{draw_rays, ray_entries, Ray};
use crate::style::{color, render_err, Rgb};
use crate::tags::Splices;
use crate::ticks::linear_ticks;
use crate::validate::{check_finite, check_increasing, check_size};
use crate::write::write_atomic;
use crate::PlotError;
use plotters::element::Rectangle;
use plotters::style::Color;
use std::path::Path;

/// A depth × x map of a scalar field.
///
/// `values` is row-major with one row per depth: the value at `(x[i], z[k])`
/// is `values[k * x.len() + i]`. Coordinates are cell centres and must be
/// strictly increasing; depth increases downwards on the figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap<'a> {
    /// Figure title.
    pub title: String,
    /// Horizontal axis (label/unit; `range` and `log` are ignored).
    pub x_axis: Axis,
    /// Depth axis (label/unit; `range` and `log` are ignored).
    pub z_axis: Axis,
    /// Colour-bar label, e.g. `"σzz [mg]"`.
    pub value_label: String,
    /// Cell-centre abscissae (columns).
    pub x: &'a [f64],
    /// Cell-centre depths (rows).
    pub z: &'a [f64],
    /// Values, `z.len()` rows of `x.len()` columns.
    pub values: &'a [f64],
    /// Colour mapping.
    pub scale: ColorScale,
    /// Fixed value range for [`ColorScale::Linear`] (`None`: data range).
    pub value_range: Option<(f64, f64)>,
    /// Rays overlaid as dashed lines.
    pub rays: Vec<Ray>,
    /// Grids larger than this many cells per side are block-averaged down.
    pub max_cells: usize,
    /// Width in pixels (at least 200).
    pub width: u32,
    /// Height in pixels (at least 150).
    pub height: u32,
}

impl<'a> Heatmap<'a> {
    /// A 900×600 linear-scale map without rays, downsampled to ≤ 400×400.
    pub fn new(title: impl Into<String>, x: &'a [f64], z: &'a [f64], values: &'a [f64]) -> Self {
        Heatmap {
            title: title.into(),
            x_axis: Axis::new("x"),
            z_axis: Axis::new("depth z"),
            value_label: String::from("value"),
            x,
            z,
            values,
            scale: ColorScale::Linear,
            value_range: None,
            rays: Vec::new(),
            max_cells: 400,
            width: 900,
            height: 600,
        }
    }

    /// Adds a ray.
    pub fn with_ray(mut self, ray: Ray) -> Self {
        self.rays.push(ray);
        self
    }

    /// The figure as an SVG document (what [`heatmap`] writes).
    pub fn to_svg(&self) -> Result<String, PlotError> {
        render_heatmap(self)
    }
}

/// Writes a [`Heatmap`] as SVG to `path`.
pub fn heatmap(path: impl AsRef<Path>, map: &Heatmap<'_>) -> Result<(), PlotError> {
    let svg = render_heatmap(map)?;
    write_atomic(path.as_ref(), &svg)
}

/// Validates and draws a heat map.
fn render_heatmap(m: &Heatmap<'_>) -> Result<String, PlotError> {
    check_heatmap(m)?;
    let grid = downsample(m.x, m.z, m.values, m.max_cells);
    let cmap = ColorMapping::build(m.scale, m.value_range, &grid.values)?;
    let (xmin, xmax) = (grid.ex[0], grid.ex[grid.nx]);
    let (zmin, zmax) = (grid.ez[0], grid.ez[grid.nz]);
    let xticks = linear_ticks(xmin, xmax, 7);
    let zticks = linear_ticks(zmin, zmax, 6);
    let cticks = cmap.ticks();
    let ray_entries = ray_entries(&m.rays);
    // Layout: [z labels | map | colour bar + labels | legend], the legend below when long.
    let bar_block = colorbar::block_width(&cticks);
    let lay = layout(
        &m.title,
        &zticks,
        &ray_entries,
        bar_block,
        (m.width, m.height),
    );
    let f = lay.frame;
    let id = |v: f64| v;
    let blocks = grid.block;
    draw_figure(m.width, lay.height, &m.title, |root, sp| {
        let mut chart = chart_in(
            root,
            &f,
            TickAxis::new(xmin, xmax, &xticks, id, false),
            TickAxis::new(zmin, zmax, &zticks, id, true),
        )?;
        draw_cells(root, sp, &mut chart, &grid, &cmap)?;
        draw_mesh(&mut chart, &m.x_axis.title(), &m.z_axis.title(), false)?;
        draw_frame(&chart)?;
        let (xs, zs) = ((xmin, xmax), (zmin, zmax));
        draw_rays(root, sp, &chart, &m.rays, &ray_entries, xs, zs)?;
        let bar_at = (f.right, f.top, f.bottom);
        let label = colorbar::bar_label(&m.value_label, &cmap, blocks);
        colorbar::draw_colorbar(root, sp, &cmap, &cticks, bar_at, &label)?;
        let legend_bg = Rgb(0xf4, 0xf4, 0xf4);
        draw_legend(
            root,
            sp,
            lay.legend_at,
            &ray_entries,
            legend_bg,
            lay.legend_cols,
        )
    })
}

/// Checks the figure size, the grid (not empty, `values` of its shape, finite and increasing
/// coordinates, finite values), `max_cells` > 0 and that every ray is finite.
fn check_heatmap(m: &Heatmap<'_>) -> Result<(), PlotError> {
    check_size(m.width, m.height)?;
    let (nx, nz) = (m.x.len(), m.z.len());
    if nx == 0 || nz == 0 {
        return Err(PlotError::EmptyGrid);
    }
    if m.values.len() != nx * nz {
        return Err(PlotError::GridShape {
            rows: nz,
            cols: nx,
            got: m.values.len(),
        });
    }
    if m.max_cells == 0 {
        return Err(PlotError::InvalidParameter("max_cells must be > 0".into()));
    }
    check_finite("heat-map x coordinates", m.x)?;
    check_finite("heat-map z coordinates", m.z)?;
    check_finite("heat-map values", m.values)?;
    check_increasing("heat-map x coordinates", m.x)?;
    check_increasing("heat-map z coordinates", m.z)?;
    for r in &m.rays {
        let end_ok = r.x_end.is_none_or(|e| e.is_finite());
        if !(r.x0.is_finite() && r.z0.is_finite() && end_ok) || r.slope.is_nan() {
            return Err(PlotError::NonFinite {
                what: format!("ray `{}`", r.name),
            });
        }
    }
    Ok(())
}

/// `<g class="heatmap-cells">`: the grid's cells, horizontal runs of one colour level (of
/// 256) merged into one rectangle.
fn draw_cells(
    root: &Area<'_>,
    sp: &mut Splices,
    chart: &mut Chart<'_, '_>,
    grid: &Grid,
    cmap: &ColorMapping,
) -> Result<(), PlotError> {
    let lut: Vec<Rgb> = (0..256)
        .map(|i| sample_map(cmap.anchors(), i as f64 / 255.0))
        .collect();
    sp.put(
        root,
        format!(
            "<g class=\"heatmap-cells\" data-cells=\"{}x{}\" shape-rendering=\"crispEdges\">",
            grid.nx, grid.nz
        ),
    )?;
    let mut cells = Vec::new();
    for k in 0..grid.nz {
        let (z0, z1) = (grid.ez[k], grid.ez[k + 1]);
        let row = &grid.values[k * grid.nx..(k + 1) * grid.nx];
        // levels 256 and 257: values painted outside the map (zero, below the floor)
        let level = |v: f64| match cmap.special(v) {
            Some(c) if c == ZERO_COLOR => 256,
            Some(_) => 257,
            None => (cmap.t(v) * 255.0).round() as usize,
        };
        let mut i = 0;
        while i < grid.nx {
            let l = level(row[i]);
            let mut j = i + 1;
            while j < grid.nx && level(row[j]) == l {
                j += 1;
            }
            let c = match l {
                256 => ZERO_COLOR,
                257 => BELOW_COLOR,
                _ => lut.get(l).copied().unwrap_or(ZERO_COLOR),
            };
            cells.push(Rectangle::new(
                [(grid.ex[i], z0), (grid.ex[j], z1)],
                color(c).filled(),
            ));
            i = j;
        }
    }
    chart.draw_series(cells).map_err(render_err)?;
    sp.close_group(root)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::{
        assert_well_formed, cell_fills, legend_texts, read_and_remove, tmp_path,
    };
    use crate::{svg_ray_names, svg_series_names};

    fn point_load_response(nx: usize, nz: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..nx).map(|i| i as f64 - (nx / 2) as f64).collect();
        let z: Vec<f64> = (0..nz).map(|k| k as f64 + 1.0).collect();
        let mut v = Vec::with_capacity(nx * nz);
        for &zz in &z {
            for &xx in &x {
                // Two propagating peaks plus a tensile (negative) wake.
                let a = (-(xx - 0.7 * zz).powi(2) / (2.0 + 0.1 * zz)).exp();
                let b = (-(xx + 0.7 * zz).powi(2) / (2.0 + 0.1 * zz)).exp();
                let c = -0.4 * (-(xx.abs() - 1.5 * zz).powi(2) / (2.0 + 0.1 * zz)).exp();
                v.push((a + b + c) / zz.sqrt());
            }
        }
        (x, z, v)
    }

    #[test]
    fn heatmap_with_three_rays_and_tensile_values() {
        let (x, z, v) = point_load_response(121, 60);
        assert!(v.iter().any(|&s| s < 0.0));
        let map = Heatmap {
            x_axis: Axis::new("x").with_unit("grains"),
            z_axis: Axis::new("depth z").with_unit("layers"),
            value_label: "σzz [mg]".into(),
            ..Heatmap::new("Point-load response (Trollope)", &x, &z, &v)
        }
        .with_ray(Ray::new("left ray", 0.0, 0.0, -0.7))
        .with_ray(Ray::new("right ray", 0.0, 0.0, 0.7))
        .with_ray(Ray::horizontal("horizontal ray", 0.0, 0.0));
        let path = tmp_path("heat");
        heatmap(&path, &map).unwrap();
        let svg = read_and_remove(&path);
        assert_well_formed(&svg);
        let expected = ["left ray", "right ray", "horizontal ray"];
        assert_eq!(svg_ray_names(&svg), expected);
        assert_eq!(legend_texts(&svg), expected);
        assert!(svg_series_names(&svg).is_empty());
        assert!(svg.contains("data-cells=\"121x60\""));
        // Diverging map: the white midpoint is in the colour bar and both
        // blue (negative) and red (positive) cells are drawn.
        assert!(svg.contains("data-colormap=\"diverging\""));
        assert!(svg.contains("#f7f7f7"));
        assert!(svg.contains("data-slope=\"horizontal\""));
        let cmap = ColorMapping::build(ColorScale::Linear, None, &v).unwrap();
        assert!(cmap.diverging);
        let neg = v.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            cmap.t(neg) < 0.45,
            "negative values below the white midpoint"
        );
        let fills = cell_fills(&svg);
        assert!(
            fills.iter().any(|c| u32::from(c.2) > u32::from(c.0) + 15),
            "bluish (tensile) cells"
        );
        assert!(
            fills.iter().any(|c| u32::from(c.0) > u32::from(c.2) + 40),
            "reddish (compressive) cells"
        );
        assert!(svg.contains("σzz [mg]"));
    }

    #[test]
    fn heatmap_log_scales() {
        let (x, z, v) = point_load_response(41, 30);
        let map = Heatmap {
            scale: ColorScale::Log { decades: 3.0 },
            ..Heatmap::new("signed log", &x, &z, &v)
        };
        let svg = render_heatmap(&map).unwrap();
        assert_well_formed(&svg);
        let pos: Vec<f64> = v.iter().map(|s| s.abs() + 1e-9).collect();
        let map = Heatmap {
            scale: ColorScale::Log { decades: 4.0 },
            ..Heatmap::new("log", &x, &z, &pos)
        }
        .with_ray(Ray::new("a", 0.0, 0.0, 1.0))
        .with_ray(Ray::new("b", 0.0, 0.0, -1.0));
        let svg = render_heatmap(&map).unwrap();
        assert_well_formed(&svg);
        assert_eq!(svg_ray_names(&svg), ["a", "b"]);
        assert!(
            svg.contains("data-colormap=\"viridis\"") && svg.contains("#440154"),
            "viridis for positive data"
        );
        let bad = Heatmap {
            scale: ColorScale::Log { decades: 0.0 },
            ..Heatmap::new("bad", &x, &z, &pos)
        };
        assert!(matches!(
            render_heatmap(&bad),
            Err(PlotError::InvalidParameter(_))
        ));
    }

    #[test]
    fn large_heatmap_is_downsampled() {
        let (x, z, v) = point_load_response(1001, 850);
        let map = Heatmap::new("big", &x, &z, &v).with_ray(Ray::new("r", 0.0, 0.0, 0.7));
        let svg = render_heatmap(&map).unwrap();
        assert_well_formed(&svg);
        // 1001 → factor 3 → 334 columns; 850 → factor 3 → 284 rows.
        assert!(svg.contains("data-cells=\"334x284\""), "cells tag");
        assert!(svg.len() < 12_000_000, "svg size {}", svg.len());
    }

    #[test]
    fn heatmap_svg_tags_cells_colorbar_and_ray_parameters() {
        let x = [0.0, 1.0, 2.0];
        let z = [0.0, 1.0];
        let v = [1.0, 1.0, 2.0, 0.0, 0.5, 1.0];
        let map = Heatmap::new("m", &x, &z, &v)
            .with_ray(Ray::new("d", 0.0, 0.0, 0.5))
            .with_ray(Ray::horizontal_to("row", 1.0, 0.5, 2.0));
        let svg = map.to_svg().unwrap();
        assert_well_formed(&svg);
        assert!(svg.contains("<g class=\"heatmap-cells\" data-cells=\"3x2\""));
        assert!(svg.contains("data-colormap=\"viridis\" data-anchors=\"#440154,"));
        assert!(svg.contains(concat!(
            "<g class=\"ray\" id=\"ray-0-d\" data-name=\"d\" ",
            "data-x0=\"0\" data-z0=\"0\" data-slope=\"0.5\">"
        )));
        assert!(svg.contains(concat!(
            "id=\"ray-1-row\" data-name=\"row\" data-x0=\"1\" data-z0=\"0.5\" ",
            "data-slope=\"horizontal\" data-x-end=\"2\">"
        )));
        // The first row's two equal cells are merged: 2 + 3 rectangles.
        assert_eq!(cell_fills(&svg).len(), 5);
        let bad = Heatmap::new("m", &x, &z, &v).with_ray(Ray::new("nan", f64::NAN, 0.0, 1.0));
        assert!(matches!(bad.to_svg(), Err(PlotError::NonFinite { .. })));
        let bad = Heatmap::new("m", &[1.0, 0.0, 2.0], &z, &v);
        assert!(matches!(bad.to_svg(), Err(PlotError::NotIncreasing { .. })));
    }
}
