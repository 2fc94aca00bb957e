//! A silo scenario (a walled slab with `wall_friction_deg`) mapped onto the continuum's
//! [`Silo`]: Janssen's law with `K = η` from the rule's OSL closure, the deep OSL state (centre
//! and edge), and the hyperbolic model's reflected characteristics (a poured fill's traced in its
//! right half and reflected on the axis): result.json `theory.janssen` and `theory.base_profile`.
//! docs/silos.md.

use super::{ProfileTheory, TheoryError};
use crate::continuum::janssen::{DeepState, Silo};
use crate::lattice::Domain;
use crate::rules::rule::Continuum;
use crate::scenario::{Construction, LatticeSpec, Scenario, Sides};
use serde::Serialize;

/// `theory.janssen`: what Janssen and the OSL model say about a silo with frictional walls.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct JanssenTheory {
    /// Wall friction angle φw (degrees) and coefficient μw = tan φw.
    pub wall_friction_deg: f64,
    /// `tan φw`.
    pub mu_w: f64,
    /// Janssen's K: η of the rule's OSL closure.
    pub k: f64,
    /// μ of the closure (0 for the symmetric and three-neighbour rules).
    pub mu: f64,
    /// Width between the walls, `width × spacing`.
    pub width: f64,
    /// Weight per unit area of the fill: a deep layer's weight over `W` (the staggered rows of a
    /// walled slab may hold one grain fewer than `width`).
    pub rho_g: f64,
    /// `sieved` or `poured`.
    pub construction: &'static str,
    /// Depth at which a heap meets the walls (0 without a heap).
    pub fill_level: f64,
    /// Janssen's length `ℓ = W/(2Kμw)`.
    pub length: f64,
    /// Janssen's saturation `ρgW/(2Kμw)`.
    pub saturation: f64,
    /// The deep OSL state (σzz at the centre, the walls, its mean; σxx): the saturation of the
    /// OSL model itself, `mean = saturation` unless the fill is poured with μ ≠ 0.
    pub deep: DeepState,
    /// The reflection coefficients `[r_R, r_L]` of the Riemann variables at the right wall and
    /// the left wall (a poured fill: at the axis, where `r_L = 1`), and the depth of one round
    /// trip, `D/λ+ + D/|λ−|` with `D` the width (a poured fill: the half-width).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reflection: Option<[f64; 2]>,
    /// See `reflection`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub round_trip_depth: Option<f64>,
    /// Depths compared (the recorded profiles and the base).
    pub depths: Vec<f64>,
    /// Janssen's mean σzz at `depths`.
    pub janssen_mean: Vec<f64>,
    /// The hyperbolic model's mean σzz at `depths`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hyperbolic_mean: Option<Vec<f64>>,
}

/// The continuum silo of a scenario with frictional walls (None otherwise) and whether it is
/// poured; an error when the rule has no OSL closure.
pub(super) fn silo_of(sc: &Scenario) -> Result<Option<(Silo, bool)>, TheoryError> {
    let LatticeSpec::Slab {
        width,
        sides: Sides::Walls,
        silo,
        ..
    } = &sc.lattice
    else {
        return Ok(None);
    };
    let Some(mu_w) = silo.wall_tan() else {
        return Ok(None);
    };
    let m = match sc.rule.continuum()? {
        Continuum::Osl(m) => m,
        _ => {
            return Err(TheoryError::NoModel(
                "a silo of a rule without an OSL closure (Janssen's K)",
            ))
        }
    };
    let shape = sc.rule.shape()?;
    let d = Domain::with_shape(&sc.lattice, shape);
    let w = *width as f64 * shape.spacing;
    let n = d.layers;
    let per_layer = if n >= 2 {
        0.5 * (d.layer_grains(n - 1) + d.layer_grains(n - 2))
    } else {
        d.layer_grains(0)
    };
    let poured = silo.construction() == Construction::Poured;
    Ok(Some((
        Silo {
            eta: m.eta,
            mu: m.mu,
            mu_w,
            width: w,
            rho_g: sc.load.grain_weight * per_layer / w,
            heap_chi: silo.heap.map(|h| h.surface_slope),
            poured,
        },
        poured,
    )))
}

/// `theory.janssen` of a silo scenario (None without frictional walls or weight).
pub(super) fn janssen(sc: &Scenario) -> Result<Option<JanssenTheory>, TheoryError> {
    let Some((s, poured)) = silo_of(sc)? else {
        return Ok(None);
    };
    if sc.load.grain_weight == 0.0 || !sc.load.point_loads.is_empty() || sc.load.overload != 0.0 {
        return Ok(None);
    }
    let LatticeSpec::Slab { silo, .. } = &sc.lattice else {
        return Ok(None);
    };
    let mut depths: Vec<f64> = sc.output.profiles.iter().map(|&p| p as f64).collect();
    depths.push(sc.lattice.layers() as f64);
    depths.sort_by(f64::total_cmp);
    depths.dedup();
    Ok(Some(JanssenTheory {
        wall_friction_deg: silo.wall_friction_deg.unwrap_or(0.0),
        mu_w: s.mu_w,
        k: s.eta,
        mu: s.mu,
        width: s.width,
        rho_g: s.rho_g,
        construction: if poured { "poured" } else { "sieved" },
        fill_level: s.fill_level(),
        length: s.janssen_length(),
        saturation: s.saturation(),
        deep: s.deep_state(poured),
        reflection: Some({
            let (a, b) = s.reflection();
            [a, b]
        }),
        round_trip_depth: Some(s.round_trip_depth()),
        janssen_mean: depths.iter().map(|&z| s.janssen_mean(z)).collect(),
        hyperbolic_mean: Some(depths.iter().map(|&z| s.hyperbolic_mean(z)).collect()),
        depths,
    }))
}

/// The stress at depth `depth` on `xs` of a silo with frictional walls, from the reflected
/// characteristics (a poured fill's traced in its right half, reflected on the axis; None for
/// other scenes).
pub(super) fn silo_profile(
    sc: &Scenario,
    depth: f64,
    xs: &[f64],
) -> Result<Option<ProfileTheory>, TheoryError> {
    let Some((s, poured)) = silo_of(sc)? else {
        return Ok(None);
    };
    let st: Vec<(f64, f64)> = xs.iter().map(|&x| s.stress(x, depth)).collect();
    Ok(Some(ProfileTheory {
        depth,
        method: if poured {
            "characteristics reflected at the wall and on the axis (poured: mu mirrored at x = 0)"
        } else {
            "characteristics reflected at the walls"
        },
        x: xs.to_vec(),
        sigma_zz: st.iter().map(|v| v.0).collect(),
        sigma_xz: st.iter().map(|v| v.1).collect(),
        sigma_xx: xs
            .iter()
            .zip(&st)
            .map(|(&x, v)| s.sigma_xx(x, v.0, v.1))
            .collect(),
        closed_form: None,
        closed_form_max_abs_diff: None,
    }))
}
