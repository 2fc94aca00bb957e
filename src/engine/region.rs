//! A stratum with a core (`lattice.strata[k].core`, the "plastic cone"): two regions side by
//! side in every layer, each with its own rule.
//!
//! The core (|x| < w(n)) and the mantle around it are two engines, each over the stratum's
//! whole wedge with its rows cut to its region ([`crate::lattice::Band`]), each monomorphised for
//! its own kernel: the hot loop of a region never branches on the other. Per layer both step
//! their own grains; a bond of a region's grain that lands beyond the region's edge (inside the
//! pile) is not deposited but *spilled* (`boundary::Sink`), and after the layer every spilled
//! force is moved onto the union of the two regions' grains of the next layer by the linear split
//! of [`crate::lattice::strata::transfer`] (force and first moment conserved; where a spilled
//! bond ends on a grain, that grain takes it whole). The regions meet in no other way. The
//! engines are driven through the object-safe [`Region`] (one dynamic call per layer and
//! region, never per grain). docs/strata.md, "A core inside a stratum".

use super::error::PropagationError;
use super::outcome::{Diagnostics, ForceSum, Outcome, Profile};
use super::stage::Carry;
use super::step::{rows_of, Engine};
use crate::arch::Isa;
use crate::coarse_graining::FieldAccumulator;
use crate::lattice::strata::{gather, grains, scatter, transfer, CoreEdge, Grain, Interface};
use crate::lattice::Domain;
use crate::rules::{Force, Kernel, KernelVisitor};
use crate::scenario::{ScenarioError, TensionMode, Valid};

/// Forces given to a region's grains of one layer: per part, per local index (own
/// coordinates; None: nothing given).
type PerPart = Vec<Vec<Option<Force>>>;

/// What a region's step of one layer gives back: the forces that crossed its edge (real x,
/// real force) and the field observer.
type Stepped = Result<(Vec<(f64, Force)>, Option<FieldAccumulator>), PropagationError>;

/// One region's engine, seen layer by layer.
trait Region {
    /// The region's domain (rows cut to its band).
    fn domain(&self) -> &Domain;
    /// The engine's force unit.
    fn unit(&self) -> f64;
    /// Set the forces arriving on the first layer stepped.
    fn seed(&mut self, per: &PerPart);
    /// Step layer `n` onto layer `n + 1` (the field observer, if given, books layer `n`): the
    /// forces that crossed the region's edge (real x, real force, engine units).
    fn step(&mut self, n: usize, field: Option<FieldAccumulator>) -> Stepped;
    /// Add the forces the other region (and this one) gave across the edge to layer `n + 1`,
    /// then make layer `n + 1` current.
    fn land(&mut self, n: usize, per: &PerPart);
    /// The profile of the forces arriving on layer `n` (the current layer).
    fn profile(&self, n: usize) -> Profile;
    /// The outcome after the last layer (base profile, checks of the base).
    fn finish(&mut self) -> Result<Outcome, PropagationError>;
    /// The running sums: loads, grain updates, diagnostics.
    fn sums(&self) -> (ForceSum, u64, Diagnostics);
    /// The real-space forces on the grains `gs` of the current layer.
    fn forces(&self, gs: &[Grain]) -> Vec<Force>;
}

impl<K: Kernel> Region for Engine<'_, K, FieldAccumulator> {
    fn domain(&self) -> &Domain {
        self.d
    }
    fn unit(&self) -> f64 {
        self.unit
    }
    fn seed(&mut self, per: &PerPart) {
        for (p, v) in per.iter().enumerate() {
            let b = &mut self.cur[p];
            for (i, f) in v.iter().enumerate() {
                if let Some(f) = f {
                    b.set(i, *f);
                    b.mark(i, i + 1);
                }
            }
        }
    }
    fn step(&mut self, n: usize, field: Option<FieldAccumulator>) -> Stepped {
        // the layer loop of `Engine::layer`, without loads and row forces (refused with a core)
        self.observer = field;
        let rows = rows_of(self.d, n);
        let rows_next = rows_of(self.d, n + 1);
        self.spill.clear();
        self.step_layer(n, &rows, &rows_next, &[], None)?;
        self.observe_layer(n, &rows, &[]);
        if self.tension != TensionMode::Unchecked {
            self.diagnose(n, &rows, &[])?;
        }
        Ok((std::mem::take(&mut self.spill), self.observer.take()))
    }
    fn land(&mut self, n: usize, per: &PerPart) {
        for (p, v) in per.iter().enumerate() {
            for (i, f) in v.iter().enumerate() {
                if let Some(f) = f {
                    self.next[p].add(i, *f);
                }
            }
        }
        let rows_next = rows_of(self.d, n + 1);
        self.held
            .release(&mut self.next, &rows_next, n + 1 == self.d.layers);
        super::boundary::balance_centre(self.d, &mut self.next, &rows_next);
        std::mem::swap(&mut self.cur, &mut self.next);
    }
    fn profile(&self, n: usize) -> Profile {
        Engine::profile(self, n, &rows_of(self.d, n))
    }
    fn finish(&mut self) -> Result<Outcome, PropagationError> {
        let rows = rows_of(self.d, self.d.layers);
        Ok(Engine::finish(self, &rows, Vec::new(), Vec::new())?.0)
    }
    fn sums(&self) -> (ForceSum, u64, Diagnostics) {
        (self.total, self.updates, self.diag.clone())
    }
    fn forces(&self, gs: &[Grain]) -> Vec<Force> {
        gather(self.d, gs, |p, i| [self.cur[p].fx[i], self.cur[p].fz[i]])
    }
}

/// What a region's engine starts from.
struct Start {
    /// The first layer stepped.
    begin: usize,
    /// The running sums of the strata above (given to the mantle only).
    sums: Option<(ForceSum, u64, Diagnostics)>,
}

/// Builds a region's engine for its rule's kernels.
struct Build<'a> {
    d: &'a Domain,
    sc: &'a Valid,
    isa: Isa,
    start: Start,
}

impl<'a> KernelVisitor for Build<'a> {
    type Output = Result<Box<dyn Region + 'a>, PropagationError>;
    fn visit<K: Kernel>(self, kernels: [K; 2]) -> Self::Output {
        let Build { d, sc, isa, start } = self;
        let mut e: Engine<'a, K, FieldAccumulator> = Engine::new(d, sc, kernels)?.on(isa);
        e.light_cone = false; // a core needs weighted grains (validation)
        e.begin = start.begin;
        e.profile_layers
            .retain(|&n| n > start.begin && n <= d.layers);
        if let Some((total, updates, diag)) = start.sums {
            e.total = total;
            e.updates = updates;
            e.diag = diag;
        }
        Ok(Box::new(e))
    }
}

/// The engine of a region on `d` running `sc`'s rule.
fn build<'a>(
    d: &'a Domain,
    sc: &'a Valid,
    isa: Isa,
    start: Start,
) -> Result<Box<dyn Region + 'a>, PropagationError> {
    let sieved = super::stage::sieved_wedge(sc);
    sc.rule
        .with_kernel(sieved, Build { d, sc, isa, start })
        .map_err(|e| PropagationError::from(ScenarioError::from(e)))?
}

/// The grains of layer `n` of both regions, in ascending real x: (region, grain).
fn union(regions: &[&dyn Region; 2], n: usize) -> Vec<(usize, Grain)> {
    let mut u: Vec<(usize, Grain)> = Vec::new();
    for (r, reg) in regions.iter().enumerate() {
        u.extend(grains(reg.domain(), n).into_iter().map(|g| (r, g)));
    }
    u.sort_by(|a, b| a.1.x.total_cmp(&b.1.x));
    u
}

/// Move `from` (real x, real force) onto the grains `u` of layer `n` of both regions; per
/// region, the forces its parts' copies receive, and the transfer's record.
fn share(
    regions: &[&dyn Region; 2],
    n: usize,
    u: &[(usize, Grain)],
    from: &[(f64, Force)],
) -> ([PerPart; 2], crate::lattice::strata::Transfer) {
    let xs: Vec<f64> = u.iter().map(|(_, g)| g.x).collect();
    let (forces, t) = transfer(from, &xs, None);
    let per = std::array::from_fn(|r| {
        let d = regions[r].domain();
        let (gs, fs): (Vec<Grain>, Vec<Option<Force>>) = u
            .iter()
            .zip(&forces)
            .filter(|((q, _), _)| *q == r)
            .map(|((_, g), f)| (*g, *f))
            .unzip();
        let lens: Vec<usize> = d.parts.iter().map(|p| p.row(n).len()).collect();
        scatter(d, &gs, &fs, &lens)
    });
    (per, t)
}

/// The profile of both regions' grains of one layer, `a` (the mantle) and `b` (the core): the
/// two merged in ascending x, each grain's cell the half distance between its neighbours (its
/// region's spacing at the pile's two ends). One of them empty: the other as it is.
fn merged(a: Profile, sa: f64, b: Profile, sb: f64) -> Profile {
    if b.x.is_empty() {
        return a;
    }
    if a.x.is_empty() {
        return b;
    }
    let mut all: Vec<(f64, f64, f64, f64)> = Vec::with_capacity(a.x.len() + b.x.len());
    for (p, s) in [(&a, sa), (&b, sb)] {
        for j in 0..p.x.len() {
            all.push((p.x[j], p.force_x[j], p.force_z[j], s));
        }
    }
    all.sort_by(|u, v| u.0.total_cmp(&v.0));
    let m = all.len();
    let x: Vec<f64> = all.iter().map(|g| g.0).collect();
    let cell_width: Vec<f64> = (0..m)
        .map(|j| {
            if m < 3 || j == 0 || j + 1 == m {
                all[j].3
            } else {
                0.5 * (x[j + 1] - x[j - 1])
            }
        })
        .collect();
    let force_x: Vec<f64> = all.iter().map(|g| g.1).collect();
    let force_z: Vec<f64> = all.iter().map(|g| g.2).collect();
    let sigma = |f: &[f64]| -> Vec<f64> { f.iter().zip(&cell_width).map(|(f, c)| f / c).collect() };
    Profile {
        sigma_zz: sigma(&force_z),
        sigma_xz: sigma(&force_x),
        x,
        force_x,
        force_z,
        cell_width,
        ..a
    }
}

/// Diagnostics of two regions of one stratum: counts added, the smallest force, the first
/// tensile contact (topmost, then leftmost); the condition number the largest of the carried one
/// and of the regions that stepped a grain here (`active`).
fn merged_diag(a: &Diagnostics, b: &Diagnostics, cond: f64) -> Diagnostics {
    let min_force = match (a.min_force, b.min_force) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    };
    let first_tensile = match (a.first_tensile, b.first_tensile) {
        (Some(x), Some(y)) => Some(if (y.layer, y.x) < (x.layer, x.x) {
            y
        } else {
            x
        }),
        (x, y) => x.or(y),
    };
    Diagnostics {
        contacts: a.contacts + b.contacts,
        tensile_contacts: a.tensile_contacts + b.tensile_contacts,
        min_force,
        first_tensile,
        tension_rtol: a.tension_rtol,
        condition_number: cond,
    }
}

/// Run a stratum with a core: the mantle on `dm` (stage scenario `sm`), the core on `dc`
/// (stage scenario `scc`), both with rows cut to their band, from the carry of the strata above.
/// The stratum's outcome, what it hands to the next, the interface with the stratum above and
/// the record of the core's edge.
pub(super) fn run_cored(
    (dm, sm): (&Domain, &Valid),
    (dc, scc): (&Domain, &Valid),
    isa: Isa,
    carry: Carry,
) -> Result<(Outcome, Carry, Option<Interface>, CoreEdge), PropagationError> {
    let begin = carry.layer;
    let carried_cond = carry.diag.as_ref().map(|d| d.condition_number);
    // the mantle continues the sums of the strata above; the core starts from zero
    let sums = (
        carry.total,
        carry.updates,
        carry.diag.clone().unwrap_or_default(),
    );
    let mut mantle = build(
        dm,
        sm,
        isa,
        Start {
            begin,
            sums: Some(sums),
        },
    )?;
    let mut core = build(dc, scc, isa, Start { begin, sums: None })?;
    if mantle.unit() != carry.unit || core.unit() != carry.unit {
        return Err(ScenarioError::Invalid {
            key: "load".into(),
            value: "(given)".into(),
            allowed: "strata: the loads are too large against the grain weight for a common force unit; scale them down".into(),
        }
        .into());
    }
    let unit = carry.unit;
    let conds = [
        crate::limits::condition_number(&sm.rule),
        crate::limits::condition_number(&scc.rule),
    ];
    let mut record = None;
    if begin > 0 {
        let u = union(&[&*mantle, &*core], begin);
        let (per, t) = share(&[&*mantle, &*core], begin, &u, &carry.forces);
        mantle.seed(&per[0]);
        core.seed(&per[1]);
        let s = |v: [f64; 2]| [unit * v[0], unit * v[1]];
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
    let mut profile_layers = sm.output.profiles.clone();
    profile_layers.retain(|&n| n > begin && n <= dm.layers);
    profile_layers.sort_unstable();
    profile_layers.dedup();
    let (sm_s, sc_s) = (dm.parts[0].shape.spacing, dc.parts[0].shape.spacing);
    let mut edge = CoreEdge::default();
    let mut field = carry.field;
    let mut profiles = Vec::new();
    let updates_before = [mantle.sums().1, core.sums().1];
    for n in begin..dm.layers {
        if n % 32 == 0 && crate::interrupt::requested() {
            return Err(PropagationError::Interrupted { layer: n });
        }
        let (mut spill, f) = mantle.step(n, field)?;
        let (spill_c, f) = core.step(n, f)?;
        field = f;
        spill.extend(spill_c);
        let empty: [PerPart; 2] = [Vec::new(), Vec::new()];
        let per = if spill.is_empty() {
            empty
        } else {
            let u = union(&[&*mantle, &*core], n + 1);
            let (per, t) = share(&[&*mantle, &*core], n + 1, &u, &spill);
            edge.book(&t, sm_s.max(sc_s));
            per
        };
        mantle.land(n, &per[0]);
        core.land(n, &per[1]);
        if profile_layers.binary_search(&(n + 1)).is_ok() {
            profiles.push(merged(
                mantle.profile(n + 1),
                sm_s,
                core.profile(n + 1),
                sc_s,
            ));
        }
    }
    let om = mantle.finish()?;
    let oc = core.finish()?;
    let (tm, um, dgm) = mantle.sums();
    let (tc, uc, dgc) = core.sums();
    let mut total = tm;
    total.add(tc.value());
    let active = [um > updates_before[0], uc > updates_before[1]];
    let cond = [
        carried_cond,
        active[0].then_some(conds[0]),
        active[1].then_some(conds[1]),
    ]
    .into_iter()
    .flatten()
    .fold(None, |a: Option<f64>, c| Some(a.map_or(c, |a| a.max(c))))
    .unwrap_or(1.0);
    let diag = merged_diag(&dgm, &dgc, cond);
    let base_spacing = if om.base.x.is_empty() { sc_s } else { sm_s };
    let base = merged(om.base.clone(), sm_s, oc.base.clone(), sc_s);
    let u = union(&[&*mantle, &*core], dm.layers);
    let mut forces = Vec::with_capacity(u.len());
    for (r, reg) in [&*mantle, &*core].iter().enumerate() {
        let gs: Vec<Grain> = u.iter().filter(|(q, _)| *q == r).map(|(_, g)| *g).collect();
        forces.extend(gs.iter().map(|g| g.x).zip(reg.forces(&gs)));
    }
    forces.sort_by(|a, b| a.0.total_cmp(&b.0));
    edge.scale(unit);
    let outcome = Outcome {
        column_spacing: base_spacing,
        total_load: [unit * total.value()[0], unit * total.value()[1]].into(),
        base,
        profiles,
        grain_updates: um + uc,
        diagnostics: diag.clone(),
        ..om
    };
    let next = Carry {
        layer: dm.layers,
        forces,
        total,
        walls: carry.walls,
        diag: Some(diag),
        updates: um + uc,
        field,
        light_cone: carry.light_cone,
        unit,
    };
    Ok((outcome, next, record, edge))
}
