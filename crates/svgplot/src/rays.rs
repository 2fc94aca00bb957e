//! Rays overlaid on heat maps ([`Ray`]): straight lines from a source downwards (or
//! horizontal), tagged with their parameters, clipped to the map, dashed with a dark halo.

use crate::chart::{Area, Chart};
use crate::clip::clip_segment;
use crate::legend::{draw_ray_line, Sample};
use crate::style::Rgb;
use crate::tags::Splices;
use crate::PlotError;

/// Ray colours and dash patterns (cycled); rays get a dark halo so that
/// they stay visible on every colour map.
const RAY_COLORS: [Rgb; 5] = [
    Rgb(0xff, 0x00, 0xff),
    Rgb(0x00, 0xe5, 0xff),
    Rgb(0xff, 0x8c, 0x00),
    Rgb(0xff, 0xff, 0xff),
    Rgb(0x7f, 0xff, 0x00),
];
/// Dash and gap lengths of rays, pixels (cycled).
const RAY_DASHES: [(u32, u32); 4] = [(9, 9), (4, 8), (16, 8), (2, 6)];

/// A straight line overlaid on a [`Heatmap`](crate::Heatmap).
///
/// A ray starts at the source `(x0, z0)` and runs downwards (increasing
/// depth) as `x = x0 + slope·(z − z0)` to the bottom of the map. A slope of
/// ±infinity (see [`Ray::horizontal`]) means a horizontal line `z = z0`
/// across the whole width of the map, or from `x0` to `x_end` when that is
/// set (see [`Ray::horizontal_to`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Ray {
    /// Name shown in the legend and in the SVG tag.
    pub name: String,
    /// Source abscissa.
    pub x0: f64,
    /// Source depth.
    pub z0: f64,
    /// dx/dz; infinite for a horizontal ray.
    pub slope: f64,
    /// For a horizontal ray: where it ends (`None`: across the whole map).
    /// Ignored for other rays.
    pub x_end: Option<f64>,
}

impl Ray {
    /// A ray from `(x0, z0)` going down with slope `dx/dz`.
    pub fn new(name: impl Into<String>, x0: f64, z0: f64, slope: f64) -> Self {
        Ray {
            name: name.into(),
            x0,
            z0,
            slope,
            x_end: None,
        }
    }

    /// A horizontal line at depth `z0` through `x0` (slope = +∞).
    pub fn horizontal(name: impl Into<String>, x0: f64, z0: f64) -> Self {
        Ray::new(name, x0, z0, f64::INFINITY)
    }

    /// A horizontal line at depth `z0` from `x0` to `x_end` only (e.g. a row
    /// force passed from a loaded grain to one end of its row).
    pub fn horizontal_to(name: impl Into<String>, x0: f64, z0: f64, x_end: f64) -> Self {
        Ray {
            x_end: Some(x_end),
            ..Ray::horizontal(name, x0, z0)
        }
    }

    /// Whether the ray is horizontal.
    pub fn is_horizontal(&self) -> bool {
        self.slope.is_infinite()
    }
}

/// The legend entries of `rays`: colour and dash pattern cycled by index.
pub(crate) fn ray_entries(rays: &[Ray]) -> Vec<(String, Sample)> {
    rays.iter()
        .enumerate()
        .map(|(i, r)| {
            (
                r.name.clone(),
                Sample::Ray {
                    color: RAY_COLORS[i % RAY_COLORS.len()],
                    dash: RAY_DASHES[i % RAY_DASHES.len()],
                },
            )
        })
        .collect()
}

/// `<g class="rays">` with one tagged group per ray, each drawn clipped to the map
/// `x_range` × `z_range`; `entries` are the rays' legend entries ([`ray_entries`]).
pub(crate) fn draw_rays(
    root: &Area<'_>,
    sp: &mut Splices,
    chart: &Chart<'_, '_>,
    rays: &[Ray],
    entries: &[(String, Sample)],
    (xmin, xmax): (f64, f64),
    (zmin, zmax): (f64, f64),
) -> Result<(), PlotError> {
    sp.put(root, "<g class=\"rays\">")?;
    for (i, (r, (_, sample))) in rays.iter().zip(entries).enumerate() {
        let Sample::Ray { color: c, dash } = *sample else {
            continue;
        };
        let slope_attr = if r.is_horizontal() {
            String::from("horizontal")
        } else {
            format!("{}", r.slope)
        };
        let end_attr = r
            .x_end
            .map(|e| format!(" data-x-end=\"{e}\""))
            .unwrap_or_default();
        sp.open_group(
            root,
            "ray",
            i,
            &r.name,
            &format!(
                " data-x0=\"{}\" data-z0=\"{}\" data-slope=\"{slope_attr}\"{end_attr}",
                r.x0, r.z0
            ),
        )?;
        let (p0, p1) = if r.is_horizontal() {
            match r.x_end {
                Some(e) => ((r.x0, r.z0), (e, r.z0)),
                None => ((xmin, r.z0), (xmax, r.z0)),
            }
        } else {
            let zend = zmax.max(r.z0);
            ((r.x0, r.z0), (r.x0 + r.slope * (zend - r.z0), zend))
        };
        if let Some([ax, az, bx, bz]) = clip_segment(p0, p1, (xmin, xmax, zmin, zmax)) {
            let a = chart.backend_coord(&(ax, az));
            let b = chart.backend_coord(&(bx, bz));
            draw_ray_line(root, a, b, c, dash)?;
        }
        sp.close_group(root)?;
    }
    sp.close_group(root)
}
