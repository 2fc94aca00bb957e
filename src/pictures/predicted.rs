//! What theory predicts for a point-load response, for the pictures: the characteristic rays
//! over the heat map ([`predicted_rays`]), and, on a profile at some depth below the load, where
//! the rays cross it with their shares of the load and, for rays with a width (the q-model's
//! diffusing peak, the three-neighbour rule's spreading rays), the Gaussian they spread into
//! ([`profile_prediction`]).
//!
//! Predicted rays for a load at `(x0, z0)`: the slopes and labels of the rule's `point_rays`
//! (the same function the theory uses; for an OSL rule `x = x0 + λ± (z − z0)`), mirrored in the
//! left half of a poured wedge, plus, for a rule with a row force, the load's own row
//! (horizontal) from the load to where its row force ends (the left wall of a slab, the
//! centreline of a wedge). Noisy rules get the mean rays of the averaged layer operator.

use super::is_point_response;
use crate::rules::rule::{PointRays, RayQuery};
use crate::scenario::{Construction, LatticeSpec, LoadVia, Valid};
use svgplot::Ray;

fn fmt_slope(s: f64) -> String {
    format!("{s:+.3}")
}

/// The characteristic rays a point-load response should follow (see the module docs), from the
/// load `(x0, z0)`, with names that say what they are and the share of the load's fz each
/// carries. Noisy rules get the mean rays of the averaged layer operator. Empty unless
/// [`is_point_response`].
pub fn predicted_rays(sc: &Valid) -> Vec<Ray> {
    if !is_point_response(sc) {
        return Vec::new();
    }
    let load = &sc.load.point_loads[0];
    let (x0, z0) = (load.x, load.layer as f64);
    // The left half of a poured wedge runs the mirror image of the rule.
    let mirrored = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Poured,
            ..
        }
    ) && x0 < 0.0;
    let m = |s: f64| if mirrored { -s } else { s };
    let row_end = match &sc.lattice {
        LatticeSpec::Wedge { .. } => Some(0.0),
        LatticeSpec::Slab { .. } => None,
    };
    let mut rays = Vec::new();
    if sc.rule.is_noisy() {
        for (i, r) in crate::mean_response::mean_rays(sc).iter().enumerate() {
            rays.push(Ray::new(
                format!(
                    "mean ray {}: dx/dz = {}, D = {:.3}",
                    i + 1,
                    fmt_slope(m(r.speed)),
                    r.diffusion
                ),
                x0,
                z0,
                m(r.speed),
            ));
        }
        if sc.rule.row_force_k().is_some() {
            rays.push(row_ray(x0, z0, row_end, sc));
        }
        return rays;
    }
    // The rays of the open medium (the picture mirrors them and ends the row itself).
    let q = RayQuery {
        x0,
        fx: load.fx,
        fz: load.fz,
        depth: 1.0,
        poured: false,
        in_wedge: false,
        via_weight: load.via == LoadVia::Weight,
        bond_dx: crate::lattice::Domain::new(sc).parts[0].shape.bond_dx,
    };
    let Ok(p) = sc.rule.point_rays(&q) else {
        return rays;
    };
    for r in &p.rays {
        let mut name = r.label.replace("{slope}", &fmt_slope(m(r.slope)));
        if load.fz != 0.0 {
            name += &format!(", share {:.3}", r.fz / load.fz);
        }
        rays.push(Ray::new(name, x0, z0, m(r.slope)));
    }
    if let Some(label) = p.row.and_then(|r| r.label) {
        let mut row = row_ray(x0, z0, row_end, sc);
        row.name = format!("{}: {label}", row.name);
        rays.push(row);
    }
    rays
}

fn row_ray(x0: f64, z0: f64, row_end: Option<f64>, sc: &Valid) -> Ray {
    match row_end {
        // Wedge: the row force runs toward the centreline.
        Some(c) if x0 != c => Ray::horizontal_to("row (horizontal) to the centreline", x0, z0, c),
        Some(_) => Ray::horizontal("row (horizontal), centre grain", x0, z0),
        // Slab: toward the left wall (the leftmost grain of the row).
        None => {
            let part = &crate::lattice::Domain::new(sc).parts[0];
            let left = part.x_off + z0 * part.shape.drift;
            Ray::horizontal_to("row (horizontal) to the left wall", x0, z0, left)
        }
    }
}

/// Where theory puts a point load's response on one profile.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfilePrediction {
    /// Each ray crossing the profile: x, its share of the load's fz (`None` for a noisy rule's
    /// mean ray, whose share the mean operator does not give), its width (standard deviation,
    /// 0 for a sharp ray).
    pub rays: Vec<(f64, Option<f64>, f64)>,
    /// σzz at the profile's x of the rays with a width, each a Gaussian of its width carrying
    /// its fz (force / length: it integrates to the rays' load); `None` when every ray is sharp.
    pub spread: Option<Vec<f64>>,
}

/// The rule's rays at `depth` layers below the load (right-half coordinates, unmirrored).
fn rays_at(sc: &Valid, depth: f64) -> Option<PointRays> {
    let load = sc.load.point_loads.first()?;
    let q = RayQuery {
        x0: load.x,
        fx: load.fx,
        fz: load.fz,
        depth,
        poured: false,
        in_wedge: false,
        via_weight: load.via == LoadVia::Weight,
        bond_dx: crate::lattice::Domain::new(sc).parts[0].shape.bond_dx,
    };
    sc.rule.point_rays(&q).ok()
}

/// The prediction on the profile recorded at `layer` with sites `xs` (see
/// [`ProfilePrediction`]); `None` unless [`is_point_response`] and the layer lies below the
/// load.
pub fn profile_prediction(sc: &Valid, layer: usize, xs: &[f64]) -> Option<ProfilePrediction> {
    if !is_point_response(sc) {
        return None;
    }
    let load = sc.load.point_loads.first()?;
    let depth = layer.checked_sub(load.layer).filter(|&d| d > 0)? as f64;
    let mirrored = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Poured,
            ..
        }
    ) && load.x < 0.0;
    let m = |s: f64| if mirrored { -s } else { s };
    if sc.rule.is_noisy() {
        let rays = crate::mean_response::mean_rays(sc)
            .iter()
            .map(|r| (load.x + m(r.speed) * depth, None, 0.0))
            .collect();
        return Some(ProfilePrediction { rays, spread: None });
    }
    let p = rays_at(sc, depth)?;
    let share = |fz: f64| (load.fz != 0.0).then(|| fz / load.fz);
    let rays: Vec<(f64, Option<f64>, f64)> = p
        .rays
        .iter()
        .map(|r| (load.x + m(r.x_offset), share(r.fz), r.width))
        .collect();
    let wide: Vec<(f64, f64, f64)> = p
        .rays
        .iter()
        .filter(|r| r.width > 0.0 && r.width.is_finite())
        .map(|r| (load.x + m(r.x_offset), r.fz, r.width))
        .collect();
    let spread = (!wide.is_empty()).then(|| {
        xs.iter()
            .map(|&x| {
                wide.iter()
                    .map(|&(c, fz, w)| {
                        let u = (x - c) / w;
                        fz * (-0.5 * u * u).exp() / (w * (2.0 * std::f64::consts::PI).sqrt())
                    })
                    .sum()
            })
            .collect()
    });
    Some(ProfilePrediction { rays, spread })
}
