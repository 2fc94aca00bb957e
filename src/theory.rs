//! Continuum predictions for a scenario: the bridge between a lattice run and `continuum`.
//!
//! [`predict`] maps a scenario onto its continuum model and evaluates what the model says about
//! the same pile: the OSL coefficients η, μ and the characteristic slopes (roots of
//! `λ² − μλ − η = 0`, mirrored for `x < 0` in a poured pile), the rule's own facts (its
//! `Rule::theory`, e.g. ray speeds and spreading, shares, drift and diffusion), the base stress profile on a given x grid (integrated along the straight
//! characteristics, with the closed form alongside where one exists), the radial stress-field
//! shape, and the rays of a point-load response; for silos with frictional walls, Janssen's law
//! and the OSL model's characteristics reflected at the walls (`janssen.rs`).
//!
//! # Units and matching
//! Layer spacing 1, `ρg = grain_weight / column_spacing`, σ = force per unit horizontal length.
//! Profile `n` of a run (forces pushed onto layer `n`, i.e. the weight of `n` layers above the
//! cut) is compared with the continuum pile of height `n`; the base (`n = layers`) with
//! `H = layers`. A point load on layer `L` is at depth `d = n − L` above profile `n`, and it acts
//! at the position of the grain the engine puts it on (`x_grain`, the nearest grain, or the mean
//! of two equidistant ones), not at the requested `x`.
//!
//! # Which models
//! Each rule says (`Rule::continuum`, `Rule::point_rays`; `forcelattice rules` lists them); the
//! table is in [`crate::rules`].
//!
//! Where no model applies (slabs with rigid walls, overloads on wedges, rules without a wedge solution,
//! several point loads, point loads a rule cannot predict, weight together with point loads) the
//! prediction is
//! absent and `notes` says why. Rules with noisy parameters are predicted at their nominal
//! (mean) parameters.

use crate::continuum::{self, Construction as CConstruction, ContinuumError, Stress};
use crate::lattice::Domain;
use crate::lattice::Extent;
use crate::rules::rule::{Continuum, PointRayError, RayQuery};
use crate::rules::RuleError;
use crate::scenario::{Construction, LatticeSpec, LoadVia, Scenario, ScenarioError, Sides, Valid};
use serde::Serialize;
use thiserror::Error;

pub mod cone;
mod janssen;
pub mod strata;
pub use janssen::JanssenTheory;

/// Why a prediction is not available, or why the scenario cannot be predicted at all.
#[derive(Debug, Error)]
pub enum TheoryError {
    /// The scenario failed validation.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The continuum model rejects the parameters (e.g. a characteristic outside the pile).
    #[error("continuum model: {0}")]
    Continuum(#[from] ContinuumError),
    /// The rule's parameters are invalid.
    #[error(transparent)]
    Rule(#[from] RuleError),
    /// No continuum model of this kind of scene is wired up.
    #[error("no continuum prediction for {0}")]
    NoModel(&'static str),
}

/// The OSL model of a rule with an OSL limit.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct OslTheory {
    /// η.
    pub eta: f64,
    /// μ.
    pub mu: f64,
    /// The closure used.
    pub closure: &'static str,
    /// Characteristic slopes `dx/dz` for `x > 0`: `[λ+, λ−]`, roots of `λ² − μλ − η = 0`.
    pub slopes_x_positive: [f64; 2],
    /// Slopes for `x < 0`: `[−λ+, −λ−]` in a poured pile (mirrored closure), else `[λ+, λ−]`.
    pub slopes_x_negative: [f64; 2],
    /// `μ² + 4η > 0`.
    pub hyperbolic: bool,
}

/// Predicted stress on a horizontal cut.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProfileTheory {
    /// Depth of the cut (the continuum pile's height for a wedge).
    pub depth: f64,
    /// How it was computed: `characteristics` (wedges) or `uniform` (periodic slabs).
    pub method: &'static str,
    /// Positions.
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub x: Vec<f64>,
    /// σzz.
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub sigma_zz: Vec<f64>,
    /// σxz.
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub sigma_xz: Vec<f64>,
    /// σxx (including the row force of a rule that has one).
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub sigma_xx: Vec<f64>,
    /// Name of the independent closed form evaluated alongside, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_form: Option<&'static str>,
    /// Largest |σzz(characteristics) − σzz(closed form)| on the grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_form_max_abs_diff: Option<f64>,
}

/// Weak radial stress-field scaling: `σ(x, h) = ρg h s(x/(χh))` for every pile height.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RadialShapeTheory {
    /// `u = x/(χh)`.
    pub u: Vec<f64>,
    /// `s_zz(u)`.
    pub s_zz: Vec<f64>,
    /// `s_xz(u)`.
    pub s_xz: Vec<f64>,
}

/// One predicted ray of a point-load response.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct PredictedRay {
    /// Position (centre of the ray).
    pub x: f64,
    /// Slope `dx/dz` of the ray (drift per layer for the q-model peak).
    pub slope: f64,
    /// Vertical force carried (negative: tensile).
    pub fz: f64,
    /// Horizontal force carried.
    pub fx: f64,
    /// Standard deviation of the ray's force distribution in x (0 for a sharp ray).
    pub width: f64,
}

/// Predicted rays at one depth below the load.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RaySetTheory {
    /// Profile layer.
    pub layer: usize,
    /// Depth below the loaded layer.
    pub depth_below: f64,
    /// Rays, ascending in x.
    pub rays: Vec<PredictedRay>,
    /// Rules with a row force: horizontal force sent along the loaded row toward −x (it ends on the left wall).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub row_force: Option<f64>,
}

/// Continuum response to the scenario's point load.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PointResponseTheory {
    /// Requested position of the load.
    pub x_requested: f64,
    /// Position of the grain(s) the engine loads (the source point of the prediction).
    pub x_grain: f64,
    /// Loaded layer.
    pub layer: usize,
    /// Horizontal force.
    pub fx: f64,
    /// Vertical force.
    pub fz: f64,
    /// Predicted rays at each recorded profile below the load and at the base.
    pub depths: Vec<RaySetTheory>,
    /// A walled slab whose rays reach the base without touching a wall: the forces the walls
    /// take, `[fx, fz]` each (the left wall takes the row force, `fx = −row_force`, through
    /// whichever load path the load takes; see [`point_rays`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub walls: Option<PredictedWalls>,
}

/// Forces the side walls of a walled slab take from a point load (result.json
/// `theory.point_response.walls`), compared with the lattice's `walls`.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct PredictedWalls {
    /// Left wall `[fx, fz]`.
    pub left: [f64; 2],
    /// Right wall `[fx, fz]`.
    pub right: [f64; 2],
}

/// The walls of a full walled slab, `(xmin, xmax)` in real coordinates (None otherwise).
fn slab_walls(sc: &Valid) -> Option<(f64, f64)> {
    let d = Domain::new(sc);
    match (d.parts.len(), d.parts.first().map(|p| p.extent)) {
        (
            1,
            Some(Extent::Box {
                xmin,
                xmax,
                from_centre: false,
                ..
            }),
        ) if !d.aliased => Some((xmin, xmax)),
        _ => None,
    }
}

/// The predicted wall forces of a point response whose deepest ray set is `last`: the left wall
/// takes the row force, the right wall nothing, provided every ray (its centre ± 8 widths and
/// 2 spacings) stays clear of both walls down to the base.
fn predicted_walls(sc: &Valid, last: &RaySetTheory) -> Option<PredictedWalls> {
    let (xmin, xmax) = slab_walls(sc)?;
    let margin = 2.0 * column_spacing(sc);
    let clear = last
        .rays
        .iter()
        .all(|r| r.x - 8.0 * r.width - margin > xmin && r.x + 8.0 * r.width + margin < xmax);
    clear.then(|| PredictedWalls {
        left: [0.0 - last.row_force.unwrap_or(0.0), 0.0],
        right: [0.0, 0.0],
    })
}

/// Everything the continuum says about a scenario (`theory` in result.json).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Theory {
    /// Rule kind.
    pub rule: &'static str,
    /// `sieved` / `poured` for wedges.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub construction: Option<&'static str>,
    /// Grain spacing within a layer.
    pub column_spacing: f64,
    /// `grain_weight / column_spacing`.
    pub rho_g: f64,
    /// Continuum height matching the base, `layers`.
    pub height: f64,
    /// OSL model (rules with an OSL limit).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub osl: Option<OslTheory>,
    /// Rule specifics, under the rule's kind (e.g. `three_neighbour`: ray speed and spreading;
    /// `trollope`: directions and shares; `q_model`: drift and diffusion).
    #[serde(flatten)]
    pub rule_specific: std::collections::BTreeMap<&'static str, serde_json::Value>,
    /// Predicted base profile on the requested x grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_profile: Option<ProfileTheory>,
    /// Radial shape (wedges).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radial_shape: Option<RadialShapeTheory>,
    /// Point-load response (weightless scenarios with one point load).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point_response: Option<PointResponseTheory>,
    /// Noisy rules: speed and diffusion constant of each mean ray, from the averaged layer
    /// operator's symbol (`mean_response`); the full comparison is in result.json `mean_response`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_rays: Option<Vec<crate::mean_response::RayTheory>>,
    /// Noisy rules: the noise stability of the exactly averaged layer operator
    /// (`growth_per_layer`, `stable`); an unstable rule's mean response grows without bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_response: Option<crate::mean_response::NoiseStability>,
    /// Silos with frictional walls: Janssen's law and the OSL model's mean vertical stress.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub janssen: Option<JanssenTheory>,
    /// Why a prediction is missing, and caveats.
    pub notes: Vec<String>,
}

/// The continuum construction of a wedge (None for slabs).
pub fn construction(sc: &Scenario) -> Option<CConstruction> {
    match &sc.lattice {
        LatticeSpec::Wedge { construction, .. } => Some(match construction {
            Construction::Sieved => CConstruction::Sieved,
            Construction::Poured => CConstruction::Poured,
        }),
        LatticeSpec::Slab { .. } => None,
    }
}

/// Grain spacing within a layer.
pub fn column_spacing(sc: &Valid) -> f64 {
    sc.shape().spacing
}

/// Body force per unit area, `grain_weight / column_spacing` (layer spacing 1).
pub fn rho_g(sc: &Valid) -> f64 {
    sc.load.grain_weight / column_spacing(sc)
}

/// Horizontal bond reaches `Δx_b` per layer of the rule's lattice (right half's own space).
fn bond_dx(sc: &Valid) -> [f64; 3] {
    sc.shape().bond_dx
}

fn no_wedge() -> TheoryError {
    TheoryError::NoModel("a slab (no wedge construction)")
}

/// Continuum stress at the points `(x, z)` of a wedge loaded by its own weight (the whole
/// stress field, not only a cut); σxx includes the row force of a rule that has one.
pub fn stress_field(sc: &Valid, points: &[(f64, f64)]) -> Result<Vec<Stress>, TheoryError> {
    if !sc.load.point_loads.is_empty() || sc.load.overload != 0.0 || sc.load.grain_weight == 0.0 {
        return Err(TheoryError::NoModel(
            "a stress field unless the pile carries only its own weight",
        ));
    }
    let LatticeSpec::Wedge { surface_slope, .. } = &sc.lattice else {
        return Err(TheoryError::NoModel("the stress field of a slab"));
    };
    let chi = *surface_slope;
    let rho_g = rho_g(sc);
    match sc.rule.continuum()? {
        Continuum::Wedge(m) => points
            .iter()
            .map(|&(x, z)| Ok(m.stress(chi, rho_g, x, z)?))
            .collect(),
        Continuum::NoWedge { field, .. } => Err(TheoryError::NoModel(field)),
        Continuum::Osl(m) => {
            let c = construction(sc).ok_or_else(no_wedge)?;
            points
                .iter()
                .map(|&(x, z)| Ok(continuum::wedge_stress(&m, c, chi, rho_g, x, z)?))
                .collect()
        }
    }
}

/// Continuum stress at depth `depth` on the grid `xs`, for a scene loaded by its own weight
/// (plus a uniform overload on a periodic slab).
pub fn stress_profile(sc: &Valid, depth: f64, xs: &[f64]) -> Result<ProfileTheory, TheoryError> {
    profile_of(sc, column_spacing(sc), depth, xs)
}

/// [`stress_profile`] of `sc` (a valid scenario with its loads changed) whose rule's column
/// spacing is `spacing`.
fn profile_of(
    sc: &Scenario,
    spacing: f64,
    depth: f64,
    xs: &[f64],
) -> Result<ProfileTheory, TheoryError> {
    if !sc.load.point_loads.is_empty() {
        return Err(TheoryError::NoModel(
            "a weight profile with point loads (superpose the point response)",
        ));
    }
    let w = sc.load.grain_weight;
    let rho_g = w / spacing;
    let model = sc.rule.continuum()?;
    match &sc.lattice {
        LatticeSpec::Slab { sides, .. } => {
            if *sides == Sides::Walls && w != 0.0 && sc.load.overload == 0.0 {
                if let Some(p) = janssen::silo_profile(sc, depth, xs)? {
                    return Ok(p);
                }
            }
            if *sides == Sides::Walls {
                return Err(TheoryError::NoModel(
                    "a walled slab with rigid walls (give lattice.wall_friction_deg for Janssen's frictional walls)",
                ));
            }
            if w == 0.0 && sc.load.overload == 0.0 {
                return Err(TheoryError::NoModel("an unloaded scene"));
            }
            let szz = rho_g * depth + sc.load.overload / spacing;
            let eta = match &model {
                Continuum::Wedge(m) => m.slab_eta(),
                Continuum::Osl(m) => m.eta,
                Continuum::NoWedge { .. } => 0.0,
            };
            Ok(ProfileTheory {
                depth,
                method: "uniform",
                x: xs.to_vec(),
                sigma_zz: vec![szz; xs.len()],
                sigma_xz: vec![0.0; xs.len()],
                sigma_xx: vec![eta * szz; xs.len()],
                closed_form: None,
                closed_form_max_abs_diff: None,
            })
        }
        LatticeSpec::Wedge { surface_slope, .. } => {
            if sc.load.overload != 0.0 {
                return Err(TheoryError::NoModel(
                    "a wedge with an overload on its free surface",
                ));
            }
            if w == 0.0 {
                return Err(TheoryError::NoModel("a weightless wedge without loads"));
            }
            let chi = *surface_slope;
            let c = construction(sc).ok_or_else(no_wedge)?;
            let (stress, closed): (Vec<Stress>, Option<(&'static str, Vec<f64>)>) = match model {
                Continuum::Wedge(m) => {
                    let s = m.base_profile(chi, rho_g, depth, xs)?;
                    let cf = xs
                        .iter()
                        .map(|&x| m.closed_szz(chi, rho_g, x, depth))
                        .collect::<Result<Vec<f64>, _>>()?;
                    (s, Some((m.closed_form(), cf)))
                }
                Continuum::NoWedge { profile, .. } => return Err(TheoryError::NoModel(profile)),
                Continuum::Osl(m) => {
                    let s = continuum::wedge_base_profile(&m, c, chi, rho_g, depth, xs)?;
                    let cf = if m.mu == 0.0 {
                        let c0 = m.eta.sqrt();
                        Some((
                            "symmetric_wedge_szz",
                            xs.iter()
                                .map(|&x| continuum::symmetric_wedge_szz(c0, chi, rho_g, x, depth))
                                .collect::<Result<Vec<f64>, _>>()?,
                        ))
                    } else if c == CConstruction::Poured {
                        Some((
                            "poured_osl_wedge_szz",
                            xs.iter()
                                .map(|&x| continuum::poured_osl_wedge_szz(&m, chi, rho_g, x, depth))
                                .collect::<Result<Vec<f64>, _>>()?,
                        ))
                    } else {
                        None
                    };
                    (s, cf)
                }
            };
            let diff = closed.as_ref().map(|(_, cf)| {
                stress
                    .iter()
                    .zip(cf)
                    .map(|(s, c)| (s.szz - c).abs())
                    .fold(0.0f64, f64::max)
            });
            Ok(ProfileTheory {
                depth,
                method: "characteristics",
                x: xs.to_vec(),
                sigma_zz: stress.iter().map(|s| s.szz).collect(),
                sigma_xz: stress.iter().map(|s| s.sxz).collect(),
                sigma_xx: stress.iter().map(|s| s.sxx).collect(),
                closed_form: closed.map(|c| c.0),
                closed_form_max_abs_diff: diff,
            })
        }
    }
}

/// Continuum base profile `σzz(x)` with `ρg = 1` at the scenario's height (None where no model
/// applies). This is the curve the base-profile picture overlays.
pub fn base_szz_unit_rho_g(sc: &Valid, xs: &[f64]) -> Option<Vec<f64>> {
    if !sc.strata.is_empty() {
        return None; // not predicted for strata (theory/strata.rs)
    }
    let spacing = column_spacing(sc);
    let mut unit = sc.as_scenario().clone();
    unit.load.grain_weight = spacing;
    let h = sc.lattice.layers() as f64;
    profile_of(&unit, spacing, h, xs).ok().map(|p| p.sigma_zz)
}

/// Radial shape `s(u)` of a wedge (`ρg = 1`, `h = 1`, `x = χu`) on `points` values of `u`.
pub fn radial_shape(sc: &Valid, points: usize) -> Result<RadialShapeTheory, TheoryError> {
    let LatticeSpec::Wedge { surface_slope, .. } = &sc.lattice else {
        return Err(TheoryError::NoModel("the radial shape of a slab"));
    };
    let chi = *surface_slope;
    let u: Vec<f64> = (0..points)
        .map(|i| -1.0 + 2.0 * i as f64 / (points - 1).max(1) as f64)
        .collect();
    let xs: Vec<f64> = u.iter().map(|u| chi * u).collect();
    let spacing = column_spacing(sc);
    let mut unit = sc.as_scenario().clone();
    unit.load.grain_weight = spacing;
    unit.load.overload = 0.0;
    unit.load.point_loads.clear();
    let p = profile_of(&unit, spacing, 1.0, &xs)?;
    Ok(RadialShapeTheory {
        u,
        s_zz: p.sigma_zz,
        s_xz: p.sigma_xz,
    })
}

/// Position of the grain(s) a point load at `x` on layer `layer` is put on (as the engine does:
/// the nearest grain, or the mean of equidistant ones). None if the layer has no grain.
pub fn loaded_grain_x(sc: &Valid, layer: usize, x: f64) -> Option<f64> {
    let d = Domain::new(sc);
    let spacing = d.parts[0].shape.spacing;
    let tol = crate::lattice::SITE_EPS * spacing;
    let mut best: Vec<(f64, f64)> = Vec::new();
    for part in &d.parts {
        let row = part.row(layer);
        let period = match part.extent {
            Extent::Periodic { width } => Some(width as f64 * spacing),
            _ => None,
        };
        for a in row.lo..row.hi {
            let xr = part.x_real(layer, a);
            let images: &[f64] = if d.aliased { &[1.0, -1.0] } else { &[1.0] };
            for &m in images {
                let xi = m * xr;
                let mut dist = (xi - x).abs();
                let mut at = xi;
                if let Some(l) = period {
                    if l - dist < dist {
                        dist = l - dist;
                        at = if xi > x { xi - l } else { xi + l };
                    }
                }
                best.push((dist, at));
            }
        }
    }
    let m = best.iter().map(|b| b.0).fold(f64::INFINITY, f64::min);
    let mut sel: Vec<f64> = best
        .iter()
        .filter(|b| b.0 <= m + tol)
        .map(|b| b.1)
        .collect();
    sel.sort_by(f64::total_cmp);
    sel.dedup_by(|a, b| (*a - *b).abs() <= tol);
    if sel.is_empty() {
        None
    } else {
        Some(sel.iter().sum::<f64>() / sel.len() as f64)
    }
}

/// Predicted rays `depth_below` below a point force `(fx, fz)` at `x0` (the grain position).
/// Returns the rays (ascending in x) and, for a rule with a row force, the force sent along the row.
pub fn point_rays(
    sc: &Valid,
    x0: f64,
    fx: f64,
    fz: f64,
    depth_below: f64,
) -> Result<(Vec<PredictedRay>, Option<f64>), TheoryError> {
    let c = construction(sc);
    let via_weight = sc
        .load
        .point_loads
        .first()
        .is_none_or(|p| p.via == LoadVia::Weight);
    let q = RayQuery {
        x0,
        fx,
        fz,
        depth: depth_below,
        poured: c == Some(CConstruction::Poured),
        in_wedge: c.is_some(),
        via_weight,
        bond_dx: bond_dx(sc),
    };
    let r = sc.rule.point_rays(&q).map_err(|e| match e {
        PointRayError::Continuum(e) => TheoryError::Continuum(e),
        PointRayError::Rule(e) => TheoryError::Rule(e),
        PointRayError::NoModel(m) => TheoryError::NoModel(m),
    })?;
    let mut rays: Vec<PredictedRay> = r
        .rays
        .iter()
        .map(|r| PredictedRay {
            x: x0 + r.x_offset,
            slope: r.slope,
            fz: r.fz,
            fx: r.fx,
            width: r.width,
        })
        .collect();
    rays.sort_by(|a, b| a.x.total_cmp(&b.x));
    Ok((rays, r.row.map(|r| r.force)))
}

fn point_response(sc: &Valid) -> Result<PointResponseTheory, TheoryError> {
    if !sc.load.is_point_response() {
        return Err(TheoryError::NoModel(
            "a point response unless grains are weightless with exactly one point load",
        ));
    }
    let pl = &sc.load.point_loads[0];
    let x0 = loaded_grain_x(sc, pl.layer, pl.x)
        .ok_or(TheoryError::NoModel("a load on an empty layer"))?;
    let mut layers: Vec<usize> = sc
        .output
        .profiles
        .iter()
        .copied()
        .chain(std::iter::once(sc.lattice.layers()))
        .filter(|&n| n > pl.layer)
        .collect();
    layers.sort_unstable();
    layers.dedup();
    let mut depths = Vec::new();
    for n in layers {
        let d = (n - pl.layer) as f64;
        let (rays, row_force) = point_rays(sc, x0, pl.fx, pl.fz, d)?;
        depths.push(RaySetTheory {
            layer: n,
            depth_below: d,
            rays,
            row_force,
        });
    }
    let walls = depths.last().and_then(|last| predicted_walls(sc, last));
    Ok(PointResponseTheory {
        x_requested: pl.x,
        x_grain: x0,
        layer: pl.layer,
        fx: pl.fx,
        fz: pl.fz,
        depths,
        walls,
    })
}

/// Positions of the sites of layer `n` in real space, ascending, as a run's profile lists them.
pub fn lattice_sites(sc: &Valid, n: usize) -> Vec<f64> {
    let d = Domain::new(sc);
    let mut xs = Vec::new();
    if d.parts.len() == 2 || d.aliased {
        let (p0, p1) = (0, d.partner[0]);
        let (r0, r1) = (d.parts[p0].row(n), d.parts[p1].row(n));
        let skip = usize::from(r1.centre);
        for i in (skip..r1.len()).rev() {
            xs.push(-d.parts[p1].x_own(n, r1.lo + i as i64));
        }
        for i in 0..r0.len() {
            xs.push(d.parts[p0].x_own(n, r0.lo + i as i64));
        }
    } else {
        let part = d.parts[0];
        let row = part.row(n);
        xs = (row.lo..row.hi).map(|a| part.x_real(n, a)).collect();
        xs.sort_by(f64::total_cmp);
    }
    xs
}

/// Everything the continuum predicts for `sc`; the base profile is evaluated on `base_x`
/// (the run's base sites; [`lattice_sites`] gives them without running).
pub fn predict(sc: &Valid, base_x: &[f64]) -> Result<Theory, TheoryError> {
    if !sc.strata.is_empty() {
        return Ok(strata::predict(sc, base_x));
    }
    let spacing = column_spacing(sc);
    let c = construction(sc);
    let mut notes = Vec::new();
    if sc.rule.is_noisy() {
        notes.push(
            "rule parameters are drawn per grain: predictions are for the nominal (mean) rule"
                .to_string(),
        );
    }
    let osl = sc.rule.osl_model()?.map(|m| {
        let (lp, lm) = m.slopes();
        let poured = c == Some(CConstruction::Poured);
        OslTheory {
            eta: m.eta,
            mu: m.mu,
            closure: if poured {
                "sigma_xx = eta sigma_zz + mu sign(x) sigma_xz"
            } else {
                "sigma_xx = eta sigma_zz + mu sigma_xz"
            },
            slopes_x_positive: [lp, lm],
            slopes_x_negative: if poured { [-lp, -lm] } else { [lp, lm] },
            hyperbolic: m.is_hyperbolic(),
        }
    });
    let rule_specific = sc.rule.theory(&bond_dx(sc))?.into_iter().collect();
    let mean_response = if sc.rule.is_noisy() {
        match crate::mean_response::noise_stability(sc) {
            Ok(st) => {
                if !st.stable {
                    notes.push(format!(
                        "noise: the exactly averaged layer operator grows by {:.9} per layer (at k·spacing = {:.4}): the mean response is unstable and single realisations blow up (docs/ensembles.md, \"Noise stability\")",
                        st.growth_per_layer, st.wavenumber_times_spacing
                    ));
                }
                Some(st)
            }
            Err(e) => {
                notes.push(format!("mean response: {e}"));
                None
            }
        }
    } else {
        None
    };
    let height = sc.lattice.layers() as f64;
    let weighted = sc.load.grain_weight != 0.0 || sc.load.overload != 0.0;
    let base_profile = if weighted {
        match stress_profile(sc, height, base_x) {
            Ok(p) => Some(p),
            Err(e) => {
                notes.push(format!("base profile: {e}"));
                None
            }
        }
    } else {
        None
    };
    let radial_shape = match (&sc.lattice, &base_profile) {
        (LatticeSpec::Wedge { .. }, Some(_)) => radial_shape(sc, 101).ok(),
        _ => None,
    };
    let point_response = if sc.load.point_loads.is_empty() {
        None
    } else {
        match point_response(sc) {
            Ok(p) => Some(p),
            Err(e) => {
                notes.push(format!("point response: {e}"));
                None
            }
        }
    };
    Ok(Theory {
        rule: sc.rule.kind(),
        construction: c.map(|c| match c {
            CConstruction::Sieved => "sieved",
            CConstruction::Poured => "poured",
        }),
        column_spacing: spacing,
        rho_g: sc.load.grain_weight / spacing,
        height,
        osl,
        rule_specific,
        base_profile,
        radial_shape,
        point_response,
        mean_rays: (sc.rule.is_noisy() && sc.load.is_point_response())
            .then(|| crate::mean_response::mean_rays(sc)),
        mean_response,
        janssen: match janssen::janssen(sc) {
            Ok(j) => j,
            Err(e) => {
                notes.push(format!("janssen: {e}"));
                None
            }
        },
        notes,
    })
}
