//! Strata (`lattice.strata`): one engine run per stratum, each monomorphised for its own rule.
//!
//! Stratum k runs its stage scenario ([`crate::scenario::strata::stage`]: the whole lattice with
//! the stratum's rule and construction) from its top layer to its bottom layer. The run starts
//! from what the stratum above left: the forces arriving on the stratum's top layer (moved onto
//! this stratum's lattice by [`crate::lattice::strata::transfer`]), and the running sums of the
//! loads, wall forces, checks and grain updates, and the stress-field observer, which go on
//! accumulating. A switch of rule is a new visitor run over the carried buffers, never a branch
//! per grain; two identical strata give the bits of one rule (same sites, same sums in the same
//! order).

use super::error::PropagationError;
use super::observer::with_field;
use super::outcome::{Diagnostics, ForceSum, Outcome, Profile};
use super::step::{rows_of, Engine};
use crate::arch::Isa;
use crate::coarse_graining::FieldAccumulator;
use crate::lattice::strata::{gather, grains, period, scatter, transfer, Interface, StrataRun};
use crate::lattice::{Band, Domain, Extent};
use crate::rules::{Force, Kernel, KernelVisitor};
use crate::scenario::{strata, Construction, LatticeSpec, ScenarioError, Valid};

/// What one stratum hands to the next.
pub(super) struct Carry {
    /// The layer whose incident forces `forces` are (the stratum's top layer).
    pub(super) layer: usize,
    /// Real x and real force (engine units) of each grain of that layer, upper lattice.
    pub(super) forces: Vec<(f64, Force)>,
    /// Every load applied so far.
    pub(super) total: ForceSum,
    /// The forces taken by the left and the right wall so far (real space).
    pub(super) walls: [ForceSum; 2],
    /// What the checks found so far.
    pub(super) diag: Option<Diagnostics>,
    /// Grain updates so far.
    pub(super) updates: u64,
    /// The stress-field observer.
    pub(super) field: Option<FieldAccumulator>,
    /// Whether only grains holding force are visited (the scenario's, for every stratum).
    pub(super) light_cone: bool,
    /// The engine's force unit (the scenario's, for every stratum).
    pub(super) unit: f64,
}

/// One stratum's run.
struct Stage<'a> {
    domain: &'a Domain,
    sc: &'a Valid,
    isa: Isa,
    carry: Carry,
}

impl KernelVisitor for Stage<'_> {
    type Output = Result<(Outcome, Carry, Option<Interface>), PropagationError>;
    fn visit<K: Kernel>(self, kernels: [K; 2]) -> Self::Output {
        run_stage(self, kernels)
    }
}

/// The walls of `d` as (left, right) in real space, from the engine's per-part sums
/// (the layout of `boundary::walls_out`).
fn walls_real(d: &Domain, w: &[[ForceSum; 2]]) -> [ForceSum; 2] {
    let boxed = matches!(d.parts.first().map(|p| p.extent), Some(Extent::Box { .. }));
    match (boxed, w.len()) {
        (true, 1) => [w[0][0], w[0][1]],
        (true, n) if n >= 2 => [w[1][1], w[0][1]],
        _ => [ForceSum::default(); 2],
    }
}

/// The per-part wall sums of `d` holding the real (left, right) sums `lr`.
fn walls_parts(d: &Domain, lr: [ForceSum; 2]) -> Vec<[ForceSum; 2]> {
    let mut w = vec![[ForceSum::default(); 2]; d.parts.len()];
    match w.len() {
        1 => w[0] = lr,
        n if n >= 2 => {
            w[1][1] = lr[0];
            w[0][1] = lr[1];
        }
        _ => {}
    }
    w
}

fn run_stage<K: Kernel>(
    st: Stage<'_>,
    kernels: [K; 2],
) -> Result<(Outcome, Carry, Option<Interface>), PropagationError> {
    let Stage {
        domain: d,
        sc,
        isa,
        carry,
    } = st;
    let begin = carry.layer;
    let mut e = Engine::new(d, sc, kernels)?.on(isa);
    if let Some(f) = carry.field {
        e = e.observed_by(f);
    }
    if e.unit != carry.unit {
        return Err(ScenarioError::Invalid {
            key: "load".into(),
            value: "(given)".into(),
            allowed: "strata: the loads are too large against the grain weight for a common force unit; scale them down".into(),
        }
        .into());
    }
    e.light_cone = carry.light_cone;
    e.begin = begin;
    e.loads.retain(|l| l.layer >= begin && l.layer < d.layers);
    e.profile_layers.retain(|&n| n > begin && n <= d.layers);
    e.total = carry.total;
    e.walls = walls_parts(d, carry.walls);
    e.updates = carry.updates;
    if let Some(mut diag) = carry.diag {
        diag.condition_number = diag.condition_number.max(e.diag.condition_number);
        e.diag = diag;
    }
    let mut record = None;
    if begin > 0 {
        let gs = grains(d, begin);
        let to: Vec<f64> = gs.iter().map(|g| g.x).collect();
        let (forces, t) = transfer(&carry.forces, &to, period(d));
        let rows = rows_of(d, begin);
        let lens: Vec<usize> = rows.iter().map(|r| r.len()).collect();
        let per = scatter(d, &gs, &forces, &lens);
        // the grains given a force (in a light-cone run: the upper stratum's visited window,
        // moved) are the window this stratum starts from
        for (p, v) in per.iter().enumerate() {
            let b = &mut e.cur[p];
            for (i, f) in v.iter().enumerate() {
                if let Some(f) = f {
                    b.set(i, *f);
                    b.mark(i, i + 1);
                }
            }
        }
        let u = e.unit;
        let s = |v: [f64; 2]| [u * v[0], u * v[1]];
        record = Some(Interface {
            layer: begin,
            transfer: crate::lattice::strata::Transfer {
                force_before: s(t.force_before),
                force_after: s(t.force_after),
                moment_before: s(t.moment_before),
                moment_after: s(t.moment_after),
                edge_moment: s(t.edge_moment),
                ..t
            },
            ..Interface::default()
        });
    }
    let (outcome, field) = e.steps(None)?;
    let mut base = grains(d, d.layers);
    if e.light_cone {
        // only the grains the run visited carry force (others hold zeros, or nothing)
        let inside = |p: usize, i: usize| {
            let (a, b) = e.cur[p].dirty;
            a <= i && i < b
        };
        base.retain(|g| inside(g.at.0, g.at.1) || g.centre.is_some_and(|q| inside(q, 0)));
    }
    let f = gather(d, &base, |p, i| [e.cur[p].fx[i], e.cur[p].fz[i]]);
    let next = Carry {
        layer: d.layers,
        forces: base.iter().map(|g| g.x).zip(f).collect(),
        total: e.total,
        walls: walls_real(d, &e.walls),
        diag: Some(e.diag.clone()),
        updates: e.updates,
        field,
        light_cone: e.light_cone,
        unit: e.unit,
    };
    Ok((outcome, next, record))
}

/// Whether a stage's kernels are built for a sieved wedge (as [`super::dispatch`] decides).
pub(super) fn sieved_wedge(sc: &Valid) -> bool {
    matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Sieved,
            ..
        }
    )
}

/// Run a valid stratified scenario: each stratum with its own kernels, the strata joined by the
/// interface transfer. The outcome is that of one run (base, profiles, sums, field), with
/// [`Outcome::strata`] recording each interface.
pub(super) fn propagate_strata(sc: &Valid, isa: Isa) -> Result<Outcome, PropagationError> {
    let stages = strata::stages(sc)?;
    let ranges = strata::ranges(&sc.strata);
    // the field's bins as a run of the top stratum's rule alone lays them out
    let first = stages.first().ok_or_else(|| {
        PropagationError::from(ScenarioError::Invalid {
            key: "lattice.strata".into(),
            value: "[]".into(),
            allowed: "give at least one stratum".into(),
        })
    })?;
    let top = Domain::new(first);
    let mut carry = Carry {
        layer: 0,
        forces: Vec::new(),
        total: ForceSum::default(),
        walls: [ForceSum::default(); 2],
        diag: None,
        updates: 0,
        field: Some(FieldAccumulator::for_scenario(first, &top)?),
        light_cone: sc.load.grain_weight == 0.0 && sc.load.overload == 0.0,
        unit: super::force_unit(sc),
    };
    let mut profiles: Vec<Profile> = Vec::new();
    let mut grains_total = 0.0;
    let mut interfaces = Vec::new();
    let mut last = None;
    let cores = strata::core_stages(sc)?;
    let mut core_edges = Vec::new();
    for (k, (stage, &(t, b))) in stages.iter().zip(&ranges).enumerate() {
        let mut d = Domain::new(stage);
        d.layers = b;
        if let (Some(core_sc), Some(spec)) = (&cores[k], &sc.strata[k].core) {
            // the plastic cone: the core and the mantle side by side in every layer
            let chi = match sc.lattice {
                LatticeSpec::Wedge { surface_slope, .. } => surface_slope,
                LatticeSpec::Slab { .. } => 0.0,
            };
            let band = |core| Band {
                w0: spec.half_width,
                slope: spec.fraction * chi,
                core,
            };
            let mut dc = Domain::new(core_sc);
            dc.layers = b;
            for p in &mut d.parts {
                p.band = Some(band(false));
            }
            for p in &mut dc.parts {
                p.band = Some(band(true));
            }
            for n in t..b {
                grains_total += d.layer_grains(n) + dc.layer_grains(n);
            }
            let (out, next, record, mut edge) =
                super::region::run_cored((&d, stage), (&dc, core_sc), isa, carry)?;
            if let Some(mut r) = record {
                r.above = k.saturating_sub(1);
                r.below = k;
                interfaces.push(r);
            }
            edge.stratum = k;
            edge.layers = [t, b];
            core_edges.push(edge);
            profiles.extend(out.profiles.iter().cloned());
            carry = next;
            last = Some(out);
            continue;
        }
        for n in t..b {
            grains_total += d.layer_grains(n);
        }
        let run = Stage {
            domain: &d,
            sc: stage,
            isa,
            carry,
        };
        let (out, next, record) = stage
            .rule
            .with_kernel(sieved_wedge(stage), run)
            .map_err(|e| PropagationError::from(ScenarioError::from(e)))??;
        if let Some(mut r) = record {
            r.above = k.saturating_sub(1);
            r.below = k;
            interfaces.push(r);
        }
        profiles.extend(out.profiles.iter().cloned());
        carry = next;
        last = Some(out);
    }
    let Some(out) = last else {
        return Err(ScenarioError::Invalid {
            key: "lattice.strata".into(),
            value: "[]".into(),
            allowed: "give at least one stratum".into(),
        }
        .into());
    };
    let outcome = Outcome {
        layers: sc.lattice.layers(),
        grains: grains_total,
        profiles,
        strata: Some(StrataRun {
            interfaces,
            cores: core_edges,
        }),
        ..out
    };
    with_field((outcome, carry.field))
}
