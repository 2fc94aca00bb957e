//! The propagation engine: layer by layer, grain by grain, forces travel down to the support.
//!
//! The state is double-buffered (the forces arriving on layer `n` are read while those arriving on
//! layer `n + 1` are written), stored as struct-of-arrays (`fx`, `fz`) per part, and only the rows
//! being updated are held in memory: a base-only run needs O(width) memory whatever the depth.
//! The engine is generic over the rule's [`Kernel`], so each rule is compiled into its own loop; the
//! bulk of each row runs without bounds logic, only the few grains at a row's ends go through the
//! boundary code (walls, centreline, periodic wrap).
//!
//! When grains are weightless and there is no overload (a point-load response), only sites that
//! carry force are visited: the work stays inside the light cone of the loads.

// Hot loops index several parallel arrays at once; iterator chains would obscure them.
#![allow(clippy::needless_range_loop)]

use crate::coarse_graining::{FieldAccumulator, FieldError, LayerState, StressField};
mod bulk;
pub use bulk::Isa;

use crate::lattice::{mirror, Extent, HighEnd, LowEnd, Part, Row, SITE_EPS};
use crate::rng::BlockRng;
use crate::rules::{
    Block, Force, Kernel, QModel, QModel2, QModel3, ThreeNeighbour, Trollope, TrollopeRectified,
    TwoNeighbour,
};
use crate::scenario::{
    Construction, LatticeSpec, LoadVia, NominalRule, Scenario, ScenarioError, Sides, Symmetry,
    TensionMode,
};
use serde::Serialize;
use thiserror::Error;

/// Errors raised while propagating forces.
#[derive(Debug, Error)]
pub enum PropagationError {
    /// The scenario failed validation.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A bond pointed out of a pile through its free surface (a geometry the validator should stop).
    #[error("layer {layer}: a force left the pile through its free surface at x = {x:.6}; make lattice.surface_slope larger than the bonds' reach")]
    LeftPile {
        /// Layer of the grain that pushed.
        layer: usize,
        /// Where the bond would have ended.
        x: f64,
    },
    /// The requested stress field cannot be recorded.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A noisy rule was given to the deterministic engine.
    #[error("rule parameters drawn per grain need the ensemble engine (forcelattice::ensemble); propagate() runs fixed rules only")]
    NoisyRule,
    /// A force became NaN or infinite: an overflow or a singular rule, never a result.
    #[error("a force became {what} at layer {layer}, x = {x:.6} ({detail}); stopping: this is an overflow or a degenerate rule, not a result. Check the load magnitudes (forces must stay far below 1e308) and the rule's parameters")]
    NonFinite {
        /// Layer of the grain where it first appeared.
        layer: usize,
        /// Position of that grain.
        x: f64,
        /// "NaN" or "infinite".
        what: &'static str,
        /// Which force.
        detail: String,
    },
    /// `tension = "forbid"` and a contact would pull.
    #[error("tension = \"forbid\": the grain at layer {layer}, x = {x:.6} would pull on its {contact} contact (force {force:.6e}, below -{rtol:e} times the layer's largest contact force); cohesionless grains cannot hold this load with this rule. Remove \"tension\": \"forbid\" to run anyway and count tensile contacts in diagnostics.tensile_contacts")]
    Tension {
        /// Layer of the grain.
        layer: usize,
        /// Position of the grain.
        x: f64,
        /// Which contact (down-left, down-right, vertical, row).
        contact: &'static str,
        /// The contact force magnitude (negative: pulling).
        force: f64,
        /// The relative tolerance ([`TENSION_RTOL`]).
        rtol: f64,
    },
    /// A point load does not fall on the lattice.
    #[error("load.point_loads[{index}]: x = {x} is outside layer {layer}, whose grains span [{min:.6}, {max:.6}]")]
    LoadOutside {
        /// Index in the scenario's list.
        index: usize,
        /// Requested position.
        x: f64,
        /// Requested layer.
        layer: usize,
        /// Leftmost grain.
        min: f64,
        /// Rightmost grain.
        max: f64,
    },
}

/// A contact counts as tensile when its force is below `−TENSION_RTOL` times the largest contact
/// force magnitude in its layer: smaller pulls are indistinguishable from rounding (a bond that
/// should carry exactly nothing, e.g. beside a ray, carries ±1e-16 of its neighbours' forces).
pub const TENSION_RTOL: f64 = 1e-9;

/// Where a contact force was found.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct ContactAt {
    /// Layer of the grain that pushes through the contact.
    pub layer: usize,
    /// Position of that grain.
    pub x: f64,
    /// Which contact, in real space: `down-left`, `down-right`, `vertical` or `row` (Trollope's
    /// horizontal row force passed by the grain).
    pub contact: &'static str,
    /// The contact force magnitude (negative: pulling).
    pub force: f64,
}

/// Per-run diagnostics: tension and conditioning.
///
/// A contact force's magnitude has the sign of its bond force's z component (bonds point down);
/// Trollope's row force is compressive when ≥ 0.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Diagnostics {
    /// Contact forces checked: every bond of every grain visited, plus Trollope's row forces.
    pub contacts: u64,
    /// Contacts that pull (see [`TENSION_RTOL`]).
    pub tensile_contacts: u64,
    /// Smallest contact force magnitude (negative: tensile); `None` if no contact was checked.
    pub min_force: Option<f64>,
    /// The first tensile contact: topmost layer, leftmost grain.
    pub first_tensile: Option<ContactAt>,
    /// The relative tolerance used for tension ([`TENSION_RTOL`]).
    pub tension_rtol: f64,
    /// Condition number of the rule's decomposition ([`crate::limits::condition_number`]).
    pub condition_number: f64,
}

impl Default for Diagnostics {
    fn default() -> Self {
        Diagnostics {
            contacts: 0,
            tensile_contacts: 0,
            min_force: None,
            first_tensile: None,
            tension_rtol: TENSION_RTOL,
            condition_number: 1.0,
        }
    }
}

/// What one diagnostic pass over a row found: the first-pass folds and the count below a limit.
#[derive(Clone, Copy, Debug, Default)]
struct Scan {
    small: bulk::Smallest,
    count: u64,
}

impl Scan {
    fn merge(&mut self, o: Scan) {
        self.small = self.small.merge(o.small);
        self.count += o.count;
    }

    /// One contact magnitude `q`, counted against `limit`.
    fn one(q: f64, limit: f64) -> Scan {
        Scan {
            small: bulk::Smallest::of(q),
            count: u64::from(q < limit),
        }
    }
}

/// Name of bond `b` of a kernel with `bonds` bonds (`b == bonds` is Trollope's row), in real space.
fn contact_name(bonds: usize, b: usize, mirrored: bool) -> &'static str {
    let (left, right) = if mirrored {
        ("down-right", "down-left")
    } else {
        ("down-left", "down-right")
    };
    match (bonds, b) {
        (_, b) if b == bonds => "row",
        (_, 0) => left,
        (3, 1) => "vertical",
        _ => right,
    }
}

/// Neumaier-compensated sum (accurate totals over millions of grains).
#[derive(Clone, Copy, Debug, Default)]
pub struct Accumulator {
    sum: f64,
    comp: f64,
}

impl Accumulator {
    /// Add one value.
    #[inline]
    pub fn add(&mut self, v: f64) {
        let t = self.sum + v;
        if self.sum.abs() >= v.abs() {
            self.comp += (self.sum - t) + v;
        } else {
            self.comp += (v - t) + self.sum;
        }
        self.sum = t;
    }
    /// The sum.
    pub fn value(&self) -> f64 {
        self.sum + self.comp
    }
}

/// A compensated force-vector sum.
#[derive(Clone, Copy, Debug, Default)]
pub struct ForceSum {
    x: Accumulator,
    z: Accumulator,
}

impl ForceSum {
    /// Add a force.
    #[inline]
    pub fn add(&mut self, f: Force) {
        self.x.add(f[0]);
        self.z.add(f[1]);
    }
    /// The total `[fx, fz]`.
    pub fn value(&self) -> Force {
        [self.x.value(), self.z.value()]
    }
}

/// Forces crossing one horizontal cut, per grain and per unit length.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Profile {
    /// Profile `n` holds the forces pushed onto layer `n` by layer `n − 1`; `n = layers` is the base.
    pub layer: usize,
    /// Depth of the cut, `layer × layer_spacing`.
    pub z: f64,
    /// Positions of the receiving sites, ascending.
    pub x: Vec<f64>,
    /// Vertical force per unit horizontal length (σzz on the cut).
    pub sigma_zz: Vec<f64>,
    /// Horizontal force per unit horizontal length (σxz on the cut).
    pub sigma_xz: Vec<f64>,
    /// Vertical force received by each site.
    pub force_z: Vec<f64>,
    /// Horizontal force received by each site.
    pub force_x: Vec<f64>,
    /// Width of the cut each site stands for (σ = force / cell width): the grain spacing, or
    /// half the distance between its neighbours where the spacing is irregular (wedge centreline).
    pub cell_width: Vec<f64>,
    /// Ensemble runs: mean σzz over the realisations (equal to `sigma_zz`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_zz_mean: Option<Vec<f64>>,
    /// Ensemble runs: standard error of the mean σzz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_zz_stderr: Option<Vec<f64>>,
    /// Ensemble runs: mean σxz over the realisations (equal to `sigma_xz`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_xz_mean: Option<Vec<f64>>,
    /// Ensemble runs: standard error of the mean σxz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_xz_stderr: Option<Vec<f64>>,
}

impl Profile {
    /// Total force crossing the cut (compensated sum).
    pub fn total(&self) -> Force {
        let mut s = ForceSum::default();
        for (fx, fz) in self.force_x.iter().zip(&self.force_z) {
            s.add([*fx, *fz]);
        }
        s.value()
    }
}

/// Forces taken by the side walls of a slab.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Walls {
    /// Total force on the left wall `{fx, fz}`.
    pub left: ForceXZ,
    /// Total force on the right wall.
    pub right: ForceXZ,
}

/// A force with named components, as written to result.json.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Default)]
pub struct ForceXZ {
    /// Horizontal component (toward +x).
    pub fx: f64,
    /// Vertical component (downward).
    pub fz: f64,
}

impl From<Force> for ForceXZ {
    fn from(f: Force) -> Self {
        ForceXZ { fx: f[0], fz: f[1] }
    }
}

/// Trollope-specific bookkeeping: rows whose horizontal forces could not balance.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Default)]
pub struct RowBalance {
    /// Rows where the two row forces meeting at the centreline differed (beyond rounding).
    pub unbalanced_rows: u64,
    /// Largest mismatch of the meeting row forces.
    pub max_mismatch: f64,
    /// First layer with a mismatch, if any.
    pub first_layer: Option<usize>,
}

/// Trollope's horizontal row force at every grain of one layer (`output.row_forces`).
///
/// `r[j]` is the compressive force in the horizontal contact on the inner side of grain `j` (the
/// side toward the centreline of a wedge, toward the left wall of a slab): the row force the grain
/// passes on. It is zero at the free surface (or right wall) end of a row. Where the rows of the two
/// halves of a wedge meet (the centre grain, or the two innermost grains when no grain sits on
/// x = 0) the contact carries the mean of the two rows' thrusts; their difference is the
/// mismatch reported in [`RowBalance`]. On a walled slab the leftmost value is the row's thrust
/// on the left wall.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RowForces {
    /// Grain layer (0 = top).
    pub layer: usize,
    /// Depth of the layer, `layer × layer_spacing`.
    pub z: f64,
    /// Positions of the grains, ascending.
    pub x: Vec<f64>,
    /// Compressive row force in each grain's inner contact.
    pub r: Vec<f64>,
}

/// Everything one propagation produces.
#[derive(Clone, Debug, Serialize)]
pub struct Outcome {
    /// Horizontal distance between neighbouring grains of a layer.
    pub column_spacing: f64,
    /// Vertical distance between layers.
    pub layer_spacing: f64,
    /// Number of grain layers.
    pub layers: usize,
    /// Number of grains in the (full) domain.
    pub grains: f64,
    /// Sum of every load applied: weights, point loads, overload.
    pub total_load: ForceXZ,
    /// The base profile (the forces arriving on the support).
    pub base: Profile,
    /// Requested profiles, in the order asked.
    pub profiles: Vec<Profile>,
    /// Side-wall forces, for walled slabs.
    pub walls: Option<Walls>,
    /// Horizontal row-force balance (Trollope's rules only).
    pub row_balance: Option<RowBalance>,
    /// Requested row-force layers (`output.row_forces`, Trollope's rules), in ascending order.
    pub row_forces: Vec<RowForces>,
    /// Grain updates performed (grains visited by the kernel).
    pub grain_updates: u64,
    /// Coarse-grained stress field: the one `output.field` asks for, else the internal sample
    /// the comparison fits η and μ on (see `coarse_graining`).
    pub field: Option<StressField>,
    /// Tension and conditioning diagnostics.
    pub diagnostics: Diagnostics,
}

/// A domain: its parts and how they connect.
#[derive(Clone, Debug)]
pub struct Domain {
    /// One part (slab) or two (wedge: right, then mirrored left), or one aliased part (half).
    pub parts: Vec<Part>,
    /// Partner of each part across the centreline.
    pub partner: Vec<usize>,
    /// Half domain: part 0 is its own mirror image.
    pub aliased: bool,
    /// Number of grain layers.
    pub layers: usize,
}

fn shape_of(rule: &NominalRule) -> crate::rules::LatticeShape {
    match rule {
        NominalRule::Symmetric { theta } => TwoNeighbour::new(*theta, *theta).shape(),
        NominalRule::Asymmetric { theta_l, theta_r } => {
            TwoNeighbour::new(*theta_l, *theta_r).shape()
        }
        NominalRule::ThreeNeighbour { theta, alpha } => ThreeNeighbour::new(*theta, *alpha).shape(),
        NominalRule::Trollope { theta, k } => Trollope::new(*theta, *k).shape(),
        NominalRule::TrollopeRectified { theta, k } => TrollopeRectified::new(*theta, *k).shape(),
        NominalRule::QModel { q } => QModel::new(q).shape(),
    }
}

fn mirrored_shape(s: crate::rules::LatticeShape) -> crate::rules::LatticeShape {
    // Bonds end at dx_b = drift + offset_b * spacing. Reflecting them (dx -> -dx) and re-sorting
    // gives drift' = spacing - drift for offsets {-1, 0} and drift' = -drift for {-1, 0, 1}.
    let two_bonds = s.bond_dx[2] == 0.0 && s.bond_dx[1] > s.bond_dx[0];
    if two_bonds {
        crate::rules::LatticeShape {
            spacing: s.spacing,
            drift: s.spacing - s.drift,
            bond_dx: [-s.bond_dx[1], -s.bond_dx[0], 0.0],
        }
    } else {
        crate::rules::LatticeShape {
            spacing: s.spacing,
            drift: -s.drift,
            bond_dx: [-s.bond_dx[2], -s.bond_dx[1], -s.bond_dx[0]],
        }
    }
}

impl Domain {
    /// Lay out the domain a (validated) scenario asks for.
    pub fn new(sc: &Scenario) -> Domain {
        let shape = shape_of(&sc.rule.nominal_rule());
        let half = sc.lattice.symmetry() == Symmetry::Half;
        match &sc.lattice {
            LatticeSpec::Slab {
                width,
                layers,
                sides,
                ..
            } => {
                let s = shape.spacing;
                let x_off = -0.5 * (*width as f64 - 1.0) * s;
                let l = *width as f64 * s;
                match sides {
                    Sides::Periodic => Domain {
                        parts: vec![Part {
                            shape,
                            x_off,
                            mirrored: false,
                            extent: Extent::Periodic { width: *width },
                            low: LowEnd::Wall,
                            high: HighEnd::Wall,
                        }],
                        partner: vec![0],
                        aliased: false,
                        layers: *layers,
                    },
                    Sides::Walls => Domain {
                        parts: vec![Part {
                            shape,
                            x_off,
                            mirrored: false,
                            extent: Extent::Box {
                                xmin: -0.5 * l,
                                xmax: 0.5 * l,
                                from_centre: half,
                            },
                            low: if half { LowEnd::Centre } else { LowEnd::Wall },
                            high: HighEnd::Wall,
                        }],
                        partner: vec![0],
                        aliased: half,
                        layers: *layers,
                    },
                }
            }
            LatticeSpec::Wedge {
                layers,
                surface_slope,
                construction,
                ..
            } => {
                let right = Part {
                    shape,
                    x_off: 0.0,
                    mirrored: false,
                    extent: Extent::Wedge {
                        chi: *surface_slope,
                    },
                    low: LowEnd::Centre,
                    high: HighEnd::FreeSurface,
                };
                if half {
                    return Domain {
                        parts: vec![right],
                        partner: vec![0],
                        aliased: true,
                        layers: *layers,
                    };
                }
                let left_shape = match construction {
                    Construction::Poured => shape,
                    Construction::Sieved => mirrored_shape(shape),
                };
                let left = Part {
                    shape: left_shape,
                    mirrored: true,
                    ..right
                };
                Domain {
                    parts: vec![right, left],
                    partner: vec![1, 0],
                    aliased: false,
                    layers: *layers,
                }
            }
        }
    }

    /// Number of grains in the full domain (centre grains counted once).
    pub fn grains(&self) -> f64 {
        let mut g = 0.0;
        for n in 0..self.layers {
            g += self.layer_grains(n);
        }
        g
    }

    /// Grains of one layer in the full domain.
    fn layer_grains(&self, n: usize) -> f64 {
        let mut g = 0.0;
        for p in &self.parts {
            let r = p.row(n);
            g += r.len() as f64 - if r.centre { 0.5 } else { 0.0 };
        }
        if self.aliased {
            2.0 * g
        } else {
            g
        }
    }
}

/// Run a scenario with the given kernels (right part, left/mirrored part) and generator.
///
/// Used by the ensemble (noisy kernels, one generator per realisation) and by the mean-response
/// theory (a linear kernel with averaged coefficients). The scenario must be valid.
pub fn propagate_with<K: Kernel>(
    domain: &Domain,
    sc: &Scenario,
    kernels: [K; 2],
    rng: Option<&mut BlockRng>,
) -> Result<Outcome, PropagationError> {
    Engine::new(domain, sc, kernels)?.run(rng)
}

/// [`propagate_with`] without the stress-field observer (the `field` of the outcome is `None`):
/// for callers that do not use it, such as the ensembles, which average profiles only. Saves the
/// coarse-graining work (the internal sample costs a few grain updates per grain it visits).
pub fn propagate_without_field<K: Kernel>(
    domain: &Domain,
    sc: &Scenario,
    kernels: [K; 2],
    rng: Option<&mut BlockRng>,
) -> Result<Outcome, PropagationError> {
    let mut e = Engine::new(domain, sc, kernels)?;
    e.field = None;
    e.run(rng)
}

/// Check that every point load falls on the lattice (what [`propagate`] would refuse), without
/// running anything. Cost: one pass over each loaded layer.
pub fn check_point_loads(sc: &Scenario) -> Result<(), PropagationError> {
    let domain = Domain::new(sc);
    let mut placed = Vec::new();
    for (index, pl) in sc.load.point_loads.iter().enumerate() {
        place_load(
            &domain,
            index,
            pl.layer,
            pl.x,
            [pl.fx, pl.fz],
            false,
            &mut placed,
        )?;
    }
    Ok(())
}

/// Run a validated scenario's deterministic propagation.
pub fn propagate(sc: &Scenario) -> Result<Outcome, PropagationError> {
    propagate_on(sc, Isa::detect())
}

/// [`propagate`] with the bulk loop compiled for instruction-set level `isa` (which the CPU must
/// support: take it from [`Isa::available`]). Every level gives the same bits; this exists for
/// tests and benchmarks.
pub fn propagate_on(sc: &Scenario, isa: Isa) -> Result<Outcome, PropagationError> {
    assert!(
        Isa::available().contains(&isa),
        "{isa:?} is not supported by this CPU"
    );
    sc.validate()?;
    if sc.rule.is_noisy() {
        return Err(PropagationError::NoisyRule);
    }
    let domain = Domain::new(sc);
    let sieved = matches!(
        sc.lattice,
        LatticeSpec::Wedge {
            construction: Construction::Sieved,
            ..
        }
    );
    match sc.rule.nominal_rule() {
        NominalRule::Symmetric { theta } => {
            let k = TwoNeighbour::new(theta, theta);
            Engine::new(&domain, sc, [k, k])?.on(isa).run(None)
        }
        NominalRule::Asymmetric { theta_l, theta_r } => {
            let k = TwoNeighbour::new(theta_l, theta_r);
            let left = if sieved { k.mirrored() } else { k };
            Engine::new(&domain, sc, [k, left])?.on(isa).run(None)
        }
        NominalRule::ThreeNeighbour { theta, alpha } => {
            let k = ThreeNeighbour::new(theta, alpha);
            Engine::new(&domain, sc, [k, k])?.on(isa).run(None)
        }
        NominalRule::Trollope { theta, k } => {
            let k = Trollope::new(theta, k);
            Engine::new(&domain, sc, [k, k])?.on(isa).run(None)
        }
        NominalRule::TrollopeRectified { theta, k } => {
            let k = TrollopeRectified::new(theta, k);
            Engine::new(&domain, sc, [k, k])?.on(isa).run(None)
        }
        NominalRule::QModel { q } => {
            let q = QModel::new(&q);
            let left = if sieved { q.mirrored() } else { q };
            if q.neighbours() == 2 {
                Engine::new(&domain, sc, [QModel2(q), QModel2(left)])?
                    .on(isa)
                    .run(None)
            } else {
                Engine::new(&domain, sc, [QModel3(q), QModel3(left)])?
                    .on(isa)
                    .run(None)
            }
        }
    }
}

/// One buffer of incident forces for a part's row.
///
/// Clearing is deferred: [`Buf::clear`] only marks the old values *stale*. The bulk loop then
/// writes its interior targets without reading them (saving a zeroing pass and a read per site),
/// and everything else is zeroed on demand: [`Buf::settle_except`] before a part's bulk, and any
/// single deposit that lands on a stale site zeroes the whole stale range first. Invariant: every
/// site outside `stale` holds its true value (zero or accumulated forces), and no buffer is stale
/// once every part of the layer has been stepped.
#[derive(Clone, Debug, Default)]
struct Buf {
    fx: Vec<f64>,
    fz: Vec<f64>,
    /// Local index range that may hold non-zero values.
    dirty: (usize, usize),
    /// Local index range holding values of an earlier layer, to be treated as zero.
    stale: (usize, usize),
    /// Every `fx` is +0 (rules without horizontal forces keep it so; the bulk then need not
    /// zero the `fx` of the stale sites it overwrites).
    fx_zero: bool,
}

impl Buf {
    fn new(cap: usize) -> Buf {
        Buf {
            fx: vec![0.0; cap],
            fz: vec![0.0; cap],
            dirty: (0, 0),
            stale: (0, 0),
            fx_zero: true,
        }
    }
    /// Make the buffer logically zero (its old values become stale).
    fn clear(&mut self) {
        self.settle();
        self.stale = self.dirty;
        self.dirty = (0, 0);
    }
    fn zero(&mut self, a: usize, b: usize) {
        if a < b {
            self.fx[a..b].fill(0.0);
            self.fz[a..b].fill(0.0);
        }
    }
    /// Zero every stale site outside `[a, b)`; the stale range shrinks to its part inside.
    fn settle_except(&mut self, a: usize, b: usize) {
        let (s0, s1) = self.stale;
        if s0 >= s1 {
            return;
        }
        let k0 = a.clamp(s0, s1);
        let k1 = b.clamp(k0, s1);
        self.zero(s0, k0);
        self.zero(k1, s1);
        self.stale = if k0 < k1 { (k0, k1) } else { (0, 0) };
    }
    /// Zero every stale site.
    fn settle(&mut self) {
        self.settle_except(0, 0);
    }
    /// Set site `i` (which must not be stale) to `f`.
    fn set(&mut self, i: usize, f: Force) {
        debug_assert!(i < self.stale.0 || i >= self.stale.1);
        if f[0].to_bits() != 0 {
            self.fx_zero = false;
        }
        self.fx[i] = f[0];
        self.fz[i] = f[1];
    }
    #[inline]
    fn mark(&mut self, a: usize, b: usize) {
        if a >= b {
            return;
        }
        if self.dirty.0 >= self.dirty.1 {
            self.dirty = (a, b);
        } else {
            self.dirty = (self.dirty.0.min(a), self.dirty.1.max(b));
        }
    }
    #[inline]
    fn add(&mut self, i: usize, f: Force) {
        if i >= self.stale.0 && i < self.stale.1 {
            self.settle();
        }
        if f[0].to_bits() != 0 {
            self.fx_zero = false;
        }
        self.fx[i] += f[0];
        self.fz[i] += f[1];
        self.mark(i, i + 1);
    }
}

/// A load on one grain copy: layer, part, lattice index, force in own coordinates, and whether
/// it arrives through the grain's upper contacts (added to its incident force) rather than as
/// extra weight (added to its own load).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlacedLoad {
    pub(crate) layer: usize,
    pub(crate) part: usize,
    pub(crate) site: i64,
    pub(crate) force: Force,
    pub(crate) contacts: bool,
}

struct Engine<'a, K: Kernel> {
    d: &'a Domain,
    kernels: [K; 2],
    /// Weight of a grain in engine units: 1, or 0 for weightless grains.
    weight: f64,
    /// The engine's force unit in scenario units (see [`force_unit`]); results are scaled by it.
    unit: f64,
    light_cone: bool,
    loads: Vec<PlacedLoad>,
    profile_layers: Vec<usize>,
    row_layers: Vec<usize>,
    /// Per-part scratch: the row force of each grain of the layer being recorded (ROW_IN_SUM rules).
    row_r: Vec<Vec<f64>>,
    /// Whether the layer being stepped is one of `row_layers`.
    recording: bool,
    cur: Vec<Buf>,
    next: Vec<Buf>,
    walls: Vec<[ForceSum; 2]>,
    total: ForceSum,
    row_balance: RowBalance,
    updates: u64,
    field: Option<FieldAccumulator>,
    tension: TensionMode,
    diag: Diagnostics,
    /// Per part: the source window of the layer being diagnosed.
    windows: Vec<(usize, usize)>,
    /// Per part: the horizontal correction applied to the innermost grain this layer (Trollope).
    centre_hx: [f64; 2],
    /// Instruction-set level of the bulk loop.
    isa: Isa,
    /// Scratch block of the bulk loop.
    scratch: Box<Block>,
    /// Per part: the bulk source range of this layer whose smallest contact the bulk found
    /// (the first pass of the checks, fused into the bulk).
    fused: Vec<Option<(usize, usize, bulk::Smallest)>>,
    /// Whether the last layer checked had pulling contacts (then the bulk counts them too).
    tensile: bool,
}

/// Where the sites of a layer end up when deposits land on them.
struct Sink<'a> {
    d: &'a Domain,
    rows: &'a [Row],
    layer: usize,
    next: &'a mut [Buf],
    walls: &'a mut [[ForceSum; 2]],
}

impl Sink<'_> {
    /// Deposit force `v` (own coordinates of part `p`) on lattice site `t` of the layer.
    fn deposit(&mut self, p: usize, t: i64, v: Force) -> Result<(), PropagationError> {
        let part = &self.d.parts[p];
        let row = self.rows[p];
        if let Extent::Periodic { width } = part.extent {
            let i = t.rem_euclid(width as i64) as usize;
            self.next[p].add(i, v);
            return Ok(());
        }
        if t >= row.lo && t < row.hi {
            self.next[p].add((t - row.lo) as usize, v);
            return Ok(());
        }
        if t >= row.hi {
            return match part.high {
                HighEnd::Wall => {
                    self.walls[p][1].add(part.to_real(v));
                    Ok(())
                }
                HighEnd::FreeSurface => Err(PropagationError::LeftPile {
                    layer: self.layer - 1,
                    x: part.x_real(self.layer, t),
                }),
            };
        }
        match part.low {
            LowEnd::Wall => {
                self.walls[p][0].add(part.to_real(v));
                Ok(())
            }
            LowEnd::Centre => self.cross(p, t, v),
        }
    }

    /// A bond of part `p` ends beyond the centreline, at own position x < 0.
    fn cross(&mut self, p: usize, t: i64, v: Force) -> Result<(), PropagationError> {
        let n = self.layer;
        let part = self.d.parts[p];
        let q = self.d.partner[p];
        let qpart = self.d.parts[q];
        let qrow = self.rows[q];
        let y = -part.x_own(n, t); // landing point in the partner's own coordinates (> 0)
        let vq = mirror(v);
        let sq = qpart.shape.spacing;
        let yq0 = qpart.x_own(n, qrow.lo);
        if y >= yq0 - SITE_EPS * sq {
            let u = (y - yq0) / sq;
            let j = (u + SITE_EPS).floor();
            let frac = u - j;
            let j = j as i64 + qrow.lo;
            // Near the apex of a coarse poured lattice the far grain may lie beyond the free
            // surface: then the near grain (the partner's outermost) takes the whole force.
            if frac <= SITE_EPS || (j + 1 >= qrow.hi && qpart.high == HighEnd::FreeSurface) {
                return self.deposit(q, j, vq);
            }
            // the second share is the remainder, so the two add up to the force to rounding
            let a = [(1.0 - frac) * vq[0], (1.0 - frac) * vq[1]];
            self.deposit(q, j, a)?;
            return self.deposit(q, j + 1, [vq[0] - a[0], vq[1] - a[1]]);
        }
        // Between our own first site (at −x_own(lo) ≤ 0 in partner coordinates) and the partner's.
        let row = self.rows[p];
        let y_own = -part.x_own(n, row.lo);
        let frac = (y - y_own) / (yq0 - y_own);
        let a = [(1.0 - frac) * v[0], (1.0 - frac) * v[1]];
        self.deposit(p, row.lo, a)?;
        self.deposit(q, qrow.lo, mirror([v[0] - a[0], v[1] - a[1]]))
    }
}

impl<'a, K: Kernel> Engine<'a, K> {
    fn new(d: &'a Domain, sc: &Scenario, kernels: [K; 2]) -> Result<Self, PropagationError> {
        let l = d.layers;
        let cap = d
            .parts
            .iter()
            .map(|p| {
                [0, 1, l.saturating_sub(1), l]
                    .iter()
                    .map(|&n| p.row(n).len())
                    .max()
                    .unwrap_or(0)
            })
            .max()
            .unwrap_or(0)
            + 2;
        let np = d.parts.len();
        let unit = force_unit(sc);
        let mut loads = Vec::new();
        for (index, pl) in sc.load.point_loads.iter().enumerate() {
            let contacts = pl.via == LoadVia::Contacts;
            let f = [pl.fx / unit, pl.fz / unit];
            place_load(d, index, pl.layer, pl.x, f, contacts, &mut loads)?;
        }
        let overload = sc.load.overload / unit;
        if overload != 0.0 {
            for n in 0..l {
                for (p, part) in d.parts.iter().enumerate() {
                    let row = part.row(n);
                    if row.is_empty() {
                        continue;
                    }
                    let is_slab = !matches!(part.extent, Extent::Wedge { .. });
                    if is_slab && n > 0 {
                        break;
                    }
                    let sites: Vec<i64> = if is_slab {
                        (row.lo..row.hi).collect()
                    } else {
                        vec![row.hi - 1]
                    };
                    for a in sites {
                        let half = row.centre && a == row.lo;
                        let f = if half { 0.5 * overload } else { overload };
                        loads.push(PlacedLoad {
                            layer: n,
                            part: p,
                            site: a,
                            force: [0.0, f],
                            contacts: false,
                        });
                    }
                }
            }
        }
        loads.sort_by_key(|x| (x.layer, x.part, x.site));
        let mut profile_layers = sc.output.profiles.clone();
        profile_layers.sort_unstable();
        profile_layers.dedup();
        let mut row_layers = if K::ROW {
            sc.output.row_forces.clone()
        } else {
            Vec::new()
        };
        row_layers.sort_unstable();
        row_layers.dedup();
        let row_cap = if K::ROW_IN_SUM && !row_layers.is_empty() {
            cap
        } else {
            0
        };
        Ok(Engine {
            d,
            kernels,
            weight: if sc.load.grain_weight > 0.0 { 1.0 } else { 0.0 },
            unit,
            light_cone: sc.load.grain_weight == 0.0 && overload == 0.0,
            loads,
            profile_layers,
            row_layers,
            row_r: vec![vec![0.0; row_cap]; np],
            recording: false,
            cur: (0..np).map(|_| Buf::new(cap)).collect(),
            next: (0..np).map(|_| Buf::new(cap)).collect(),
            walls: vec![[ForceSum::default(); 2]; np],
            total: ForceSum::default(),
            row_balance: RowBalance::default(),
            updates: 0,
            field: Some(FieldAccumulator::for_scenario(sc, d)?),
            tension: sc.tension,
            diag: Diagnostics {
                condition_number: crate::limits::condition_number(&sc.rule),
                ..Diagnostics::default()
            },
            windows: vec![(0, 0); np],
            centre_hx: [0.0; 2],
            isa: Isa::detect(),
            scratch: Box::default(),
            fused: vec![None; np],
            tensile: false,
        })
    }

    /// Use instruction-set level `isa` for the bulk loop (same bits at every level).
    fn on(mut self, isa: Isa) -> Self {
        self.isa = isa;
        self
    }

    fn run(mut self, mut rng: Option<&mut BlockRng>) -> Result<Outcome, PropagationError> {
        let d = self.d;
        let np = d.parts.len();
        let mut profiles = Vec::new();
        let mut row_forces = Vec::new();
        let mut load_cursor = 0;
        let first_load_layer = self.loads.first().map(|l| l.layer).unwrap_or(d.layers);
        // Layers above the first load carry nothing when grains are weightless.
        let start = if self.light_cone { first_load_layer } else { 0 };
        // Outputs requested above the first load of a response are zero: record them too.
        for m in 0..=start {
            let rows_m: Vec<Row> = d.parts.iter().map(|p| p.row(m)).collect();
            if m > 0 && self.profile_layers.binary_search(&m).is_ok() {
                profiles.push(self.profile(m, &rows_m));
            }
            if m < start && self.row_layers.binary_search(&m).is_ok() {
                let zero = vec![Accumulator::default(); np];
                row_forces.push(self.row_forces(m, &rows_m, &[], &zero));
            }
        }
        let mut rows: Vec<Row> = d.parts.iter().map(|p| p.row(start)).collect();
        for n in start..d.layers {
            let rows_next: Vec<Row> = d.parts.iter().map(|p| p.row(n + 1)).collect();
            for b in &mut self.next {
                b.clear();
            }
            // uniform weights
            if self.weight != 0.0 {
                let g = d.layer_grains(n);
                self.total.add([0.0, self.weight * g]);
            }
            let load_end = self.loads[load_cursor..]
                .iter()
                .position(|l| l.layer != n)
                .map(|k| load_cursor + k)
                .unwrap_or(self.loads.len());
            let loads: Vec<PlacedLoad> = self.loads[load_cursor..load_end].to_vec();
            load_cursor = load_end;
            let mut row_push = vec![Accumulator::default(); np];
            self.recording = self.row_layers.binary_search(&n).is_ok();
            if self.recording {
                for v in &mut self.row_r {
                    v.fill(0.0);
                }
            }
            for p in 0..np {
                self.apply_contact_loads(p, rows[p], &loads);
                let win = self.window(p, rows[p], &loads);
                if win.0 < win.1 {
                    if let Some(rng) = rng.as_deref_mut() {
                        bulk::begin_layer(self.isa, &mut self.kernels[p.min(1)], rng, win);
                    }
                }
                self.step_part(p, n, rows[p], &rows_next, &loads, win, &mut row_push[p])?;
            }
            if K::ROW {
                self.finish_rows(n, &rows, &rows_next, &row_push)?;
            }
            if self.recording {
                row_forces.push(self.row_forces(n, &rows, &loads, &row_push));
            }
            self.observe_layer(n, &rows, &loads);
            if self.tension != TensionMode::Unchecked {
                self.diagnose(n, &rows, &loads)?;
            }
            self.balance_centre(&rows_next);
            std::mem::swap(&mut self.cur, &mut self.next);
            rows = rows_next;
            if self.profile_layers.binary_search(&(n + 1)).is_ok() {
                profiles.push(self.profile(n + 1, &rows));
            }
        }
        let base = if self.profile_layers.last() == Some(&d.layers) {
            profiles.last().cloned().expect("recorded")
        } else {
            self.profile(d.layers, &rows)
        };
        self.check_base(&rows)?;
        let walls = self.walls_out();
        let row_balance = K::ROW.then_some(RowBalance {
            max_mismatch: self.unit * self.row_balance.max_mismatch,
            ..self.row_balance
        });
        Ok(Outcome {
            column_spacing: d.parts[0].shape.spacing,
            layer_spacing: 1.0,
            layers: d.layers,
            grains: d.grains(),
            total_load: self.scaled(self.total.value()).into(),
            base,
            profiles,
            walls,
            row_balance,
            row_forces,
            grain_updates: self.updates,
            field: self.field.take().map(FieldAccumulator::finish),
            diagnostics: self.diag.clone(),
        })
    }

    /// Hand the incident forces of layer `n` to the stress-field observer (coarse_graining).
    fn observe_layer(&mut self, n: usize, rows: &[Row], loads: &[PlacedLoad]) {
        let Some(mut field) = self.field.take() else {
            return;
        };
        if field.wants(n) {
            let last = self.cur.len() - 1;
            let window = |p: usize| {
                let len = rows[p].len();
                let (a, b) = if self.light_cone {
                    self.cur[p].dirty
                } else {
                    (0, len)
                };
                (a.min(len), b.min(len))
            };
            let st = LayerState {
                n,
                rows,
                fx: [&self.cur[0].fx, &self.cur[last].fx],
                fz: [&self.cur[0].fz, &self.cur[last].fz],
                windows: [window(0), window(last)],
                weight: self.weight,
                loads,
            };
            field.observe(self.d, &self.kernels, &st);
        }
        self.field = Some(field);
    }

    /// The grains of part `p`'s row that may carry force: all of them, or (weightless grains) the
    /// ones holding force or a load.
    fn source_window(&self, p: usize, row: Row, loads: &[PlacedLoad]) -> (usize, usize) {
        let len = row.len();
        let (mut w0, mut w1) = if self.light_cone {
            self.cur[p].dirty
        } else {
            (0, len)
        };
        for l in loads.iter().filter(|l| l.part == p) {
            let i = (l.site - row.lo) as usize;
            if w0 >= w1 {
                (w0, w1) = (i, i + 1);
            } else {
                (w0, w1) = (w0.min(i), w1.max(i + 1));
            }
        }
        (w0, w1.min(len))
    }

    /// The contact forces of grain `i` of part `p` in layer `n`'s row, as signed magnitudes (sign
    /// of the bond force's z component, or of Trollope's row force `r`), with the
    /// row force passed on to the next grain. `own` is the grain's own load, `r` the row force it
    /// receives from its higher-index neighbour.
    #[inline(always)]
    fn contacts(&self, p: usize, i: usize, own: Force, r: f64) -> ([f64; 4], f64, bool) {
        let k = &self.kernels[p.min(1)];
        let cur = &self.cur[p];
        let mut out = k.split(i, [cur.fx[i], cur.fz[i]], own);
        let hx = self.centre_hx[p];
        if i == 0 && hx != 0.0 {
            let h = k.horizontal_correction(0, hx);
            for b in 0..K::BONDS {
                out[b] = [out[b][0] + h[b][0], out[b][1] + h[b][1]];
            }
        }
        let mut c = [0.0; 4];
        let mut finite = true;
        for b in 0..K::BONDS {
            let v = out[b];
            finite &= (v[0] + v[1]).is_finite();
            let m = v[0].hypot(v[1]);
            c[b] = if v[1] < 0.0 { -m } else { m };
        }
        let mut r2 = r;
        if K::ROW {
            r2 = r + k.row_push(i, own);
            finite &= r2.is_finite();
            c[K::BONDS] = r2;
        }
        (c, r2, finite)
    }

    /// Visit every grain of part `p`'s diagnosis window, from the high end (where Trollope's row
    /// force starts at zero) to the low end, with its contacts as signed magnitudes.
    fn each_grain(
        &self,
        p: usize,
        row: Row,
        loads: &[PlacedLoad],
        mut f: impl FnMut(usize, &[f64], bool),
    ) {
        let (w0, w1) = self.windows[p];
        let nc = K::BONDS + usize::from(K::ROW);
        let mut r = 0.0;
        for i in (w0..w1).rev() {
            let own = self.own_load(p, row, loads, i);
            let (cs, r2, finite) = self.contacts(p, i, own, r);
            r = r2;
            f(i, &cs[..nc], finite);
        }
    }

    /// One pass over part `p`'s diagnosis window: the smallest and largest signed contact
    /// magnitude, the number of contacts below `limit`, and a sum that is not finite iff some force
    /// is not. Grains with their own load, the centre grain and a corrected innermost grain go
    /// through [`Engine::contacts`]; the others through a tight loop with the uniform weight.
    /// Without `full` (the first pass of a layer), the bulk grains' part was folded by the bulk
    /// loop itself (`fused`) and is skipped here.
    fn scan(&self, p: usize, row: Row, loads: &[PlacedLoad], limit: f64, full: bool) -> Scan {
        let (w0, w1) = self.windows[p];
        let mut sc = Scan::default();
        if w0 >= w1 {
            return sc;
        }
        // special grains (local indices, descending): loaded sites, the centre grain, the grain
        // corrected by the centreline balance
        let mut special: Vec<usize> = loads
            .iter()
            .filter(|l| l.part == p)
            .map(|l| (l.site - row.lo) as usize)
            .collect();
        if row.centre || self.centre_hx[p] != 0.0 {
            special.push(0);
        }
        special.retain(|&i| i >= w0 && i < w1);
        special.sort_unstable_by(|a, b| b.cmp(a));
        special.dedup();
        let k = &self.kernels[p.min(1)];
        let cur = &self.cur[p];
        let own = [0.0, self.weight];
        // the bulk already folded its sources (first pass only); special grains among them
        // carry no extra weight (or the bulk would not have folded), so they are not repeated
        let fused = match self.fused[p] {
            Some((f0, f1, small)) if !full => {
                sc.merge(Scan { small, count: 0 });
                (f0, f1)
            }
            _ => (0, 0),
        };
        special.retain(|&i| i < fused.0 || i >= fused.1);
        let mut r = 0.0;
        let mut hi = w1;
        for seg in special.iter().map(|&i| Some(i)).chain([None]) {
            let lo = seg.map_or(w0, |i| i + 1);
            // bulk grains lo..hi (from the high end for Trollope, whose row force runs that way)
            let (fx, fz) = (&cur.fx[lo..hi.max(lo)], &cur.fz[lo..hi.max(lo)]);
            if K::ROW {
                // the row force r runs grain by grain; the folds go to per-position
                // accumulators, so they do not form one long dependency chain
                let mut acc = crate::rules::Checks::new();
                let mut count = 0u64;
                for j in (0..fx.len()).rev() {
                    let m = k.contact_forces(lo + j, [fx[j], fz[j]], own);
                    r += k.row_push(lo + j, own);
                    let mut c = [0.0; 4];
                    c[..K::BONDS].copy_from_slice(&m[..K::BONDS]);
                    c[K::BONDS] = r;
                    let c = &c[..=K::BONDS];
                    acc.fold::<true>(j % crate::rules::BLOCK_CAP, c, true);
                    count += c.iter().filter(|&&q| q < limit).count() as u64;
                }
                let used = fx.len().min(crate::rules::BLOCK_CAP);
                sc.merge(Scan {
                    small: bulk::reduce_checks(&acc, used),
                    count,
                });
            } else {
                // the bulk already folded its sources into `fused` (first pass only)
                let skip = match self.fused[p] {
                    Some((f0, f1, _)) if !full => {
                        (f0.clamp(lo, hi.max(lo)), f1.clamp(lo, hi.max(lo)))
                    }
                    _ => (lo, lo),
                };
                for (a, b) in [(lo, skip.0), (skip.1.max(skip.0), hi.max(lo))] {
                    if a < b {
                        let (fx, fz) = (&cur.fx[a..b], &cur.fz[a..b]);
                        let e = bulk::contact_extremes(self.isa, k, a, fx, fz, own, limit);
                        sc.merge(Scan {
                            small: e.small,
                            count: e.count,
                        });
                    }
                }
            }
            if let Some(i) = seg {
                let (cs, r2, _) = self.contacts(p, i, self.own_load(p, row, loads, i), r);
                r = r2;
                for &q in &cs[..K::BONDS + usize::from(K::ROW)] {
                    sc.merge(Scan::one(q, limit));
                }
                hi = i;
            }
        }
        sc
    }

    /// The own load of grain `i` of part `p`'s row: its weight (half for the centre grain) plus the
    /// point loads on it.
    fn own_load(&self, p: usize, row: Row, loads: &[PlacedLoad], i: usize) -> Force {
        let w = if row.centre && i == 0 {
            0.5 * self.weight
        } else {
            self.weight
        };
        let a = row.lo + i as i64;
        let mut own = [0.0, w];
        // loads through the contacts (and every load of a ROW_IN_SUM rule) are in the incident force
        for l in loads
            .iter()
            .filter(|l| l.part == p && l.site == a && !(l.contacts || K::ROW_IN_SUM))
        {
            own[0] += l.force[0];
            own[1] += l.force[1];
        }
        own
    }

    /// Per-layer checks on the grains of layer `n` (incident forces in `self.cur`): every contact
    /// force is recomputed in a separate pass (the bulk loop stays as it is); NaN and infinity stop
    /// the run where they first appear; tensile contacts are counted, or stop the run when
    /// `tension = "forbid"`. A counting pass runs only when some contact is negative, and a pass
    /// that locates a contact only for the first tensile one of the run, or a non-finite force.
    fn diagnose(
        &mut self,
        n: usize,
        rows: &[Row],
        loads: &[PlacedLoad],
    ) -> Result<(), PropagationError> {
        let d = self.d;
        let nb = K::BONDS;
        let nc = nb + usize::from(K::ROW);
        let np = d.parts.len();
        let mut total = Scan::default();
        for p in 0..np {
            let row = rows[p];
            let (mut w0, mut w1) = self.source_window(p, row, loads);
            let periodic = matches!(d.parts[p].extent, Extent::Periodic { .. });
            if w0 < w1 && K::ROW && !periodic {
                // Trollope's row force runs on from the window to the low end of the row
                w0 = 0;
            }
            if self.centre_hx[p] != 0.0 && !row.is_empty() {
                // the innermost grain took a correction from the centreline balance
                w0 = 0;
                w1 = w1.max(1);
            }
            self.windows[p] = (w0, w1);
            self.diag.contacts += ((w1.max(w0) - w0) * nc) as u64;
            total.merge(self.scan(p, row, loads, f64::NEG_INFINITY, false));
        }
        let at = |(p, i, b): (usize, usize, usize), q: f64| {
            let part = d.parts[p];
            ContactAt {
                layer: n,
                x: part.x_real(n, rows[p].lo + i as i64),
                contact: contact_name(nb, b, part.mirrored),
                force: self.unit * q,
            }
        };
        if !total.small.check.is_finite() {
            // locate the first grain with a non-finite force
            for p in 0..np {
                let mut bad = None;
                self.each_grain(p, rows[p], loads, |i, _, finite| {
                    if !finite {
                        bad = Some(i);
                    }
                });
                if let Some(i) = bad {
                    let inc = self.scaled([self.cur[p].fx[i], self.cur[p].fz[i]]);
                    let own = self.scaled(self.own_load(p, rows[p], loads, i));
                    let what = if inc.iter().chain(&own).any(|v| v.is_nan()) {
                        "NaN"
                    } else if inc.iter().chain(&own).any(|v| v.is_infinite()) {
                        "infinite"
                    } else {
                        "NaN or infinite"
                    };
                    return Err(PropagationError::NonFinite {
                        layer: n,
                        x: d.parts[p].x_real(n, rows[p].lo + i as i64),
                        what,
                        detail: format!(
                            "a contact force of this grain is not finite; its incident force (fx, fz) = ({:e}, {:e}), its own load = ({:e}, {:e})",
                            inc[0], inc[1], own[0], own[1]
                        ),
                    });
                }
            }
        }
        if total.small.mn.is_finite() {
            let m = self.unit * total.small.mn;
            if self.diag.min_force.is_none_or(|v| m < v) {
                self.diag.min_force = Some(m);
            }
        }
        self.tensile = total.small.mn < 0.0;
        if total.small.mn >= 0.0 {
            return Ok(());
        }
        // tensile: contacts below −TENSION_RTOL × the layer's largest magnitude; when even the
        // weakest pulling contact is below that, they all are, and the first pass counted them
        let limit = -TENSION_RTOL * total.small.mx;
        let count = if total.small.counted && total.small.neg_max < limit {
            total.small.negatives
        } else {
            let mut count = 0;
            for p in 0..np {
                count += self.scan(p, rows[p], loads, limit, true).count;
            }
            count
        };
        self.diag.tensile_contacts += count;
        if count == 0 || (self.diag.first_tensile.is_some() && self.tension == TensionMode::Allow) {
            return Ok(());
        }
        // locate the leftmost tensile contact of the layer
        let mut first: Option<((usize, usize, usize), f64, f64)> = None; // (where, q, x)
        for p in 0..np {
            let row = rows[p];
            let part = d.parts[p];
            self.each_grain(p, row, loads, |i, cs, _| {
                for (b, &q) in cs.iter().enumerate() {
                    if q < limit {
                        let x = part.x_real(n, row.lo + i as i64);
                        if first.is_none_or(|f| x < f.2) {
                            first = Some(((p, i, b), q, x));
                        }
                    }
                }
            });
        }
        if let Some((w, q, _)) = first {
            let c = at(w, q);
            self.diag.first_tensile.get_or_insert(c);
            if self.tension == TensionMode::Forbid {
                return Err(PropagationError::Tension {
                    layer: c.layer,
                    x: c.x,
                    contact: c.contact,
                    force: c.force,
                    rtol: TENSION_RTOL,
                });
            }
        }
        Ok(())
    }

    /// NaN or infinity in the forces arriving on the support, on the walls, or in the total load.
    fn check_base(&self, rows: &[Row]) -> Result<(), PropagationError> {
        let d = self.d;
        let n = d.layers;
        let total = self.scaled(self.total.value());
        if !(total[0].is_finite() && total[1].is_finite()) {
            return Err(PropagationError::NonFinite {
                layer: n,
                x: 0.0,
                what: if total.iter().any(|v| v.is_nan()) {
                    "NaN"
                } else {
                    "infinite"
                },
                detail: format!(
                    "the sum of all applied loads (fx, fz) = ({:e}, {:e}) overflowed",
                    total[0], total[1]
                ),
            });
        }
        for p in 0..d.parts.len() {
            let row = rows[p];
            for i in 0..row.len() {
                let f = self.scaled([self.cur[p].fx[i], self.cur[p].fz[i]]);
                if !(f[0].is_finite() && f[1].is_finite()) {
                    return Err(PropagationError::NonFinite {
                        layer: n,
                        x: d.parts[p].x_real(n, row.lo + i as i64),
                        what: if f[0].is_nan() || f[1].is_nan() {
                            "NaN"
                        } else {
                            "infinite"
                        },
                        detail: format!(
                            "force arriving on the support (fx, fz) = ({:e}, {:e})",
                            f[0], f[1]
                        ),
                    });
                }
            }
        }
        for (p, w) in self.walls.iter().enumerate() {
            for (side, s) in ["left", "right"].iter().zip(w) {
                let f = s.value();
                if !(f[0].is_finite() && f[1].is_finite()) {
                    return Err(PropagationError::NonFinite {
                        layer: n,
                        x: if *side == "left" {
                            f64::NEG_INFINITY
                        } else {
                            f64::INFINITY
                        },
                        what: "infinite",
                        detail: format!("total force on the {side} wall of part {p}"),
                    });
                }
            }
        }
        Ok(())
    }

    /// A force in scenario units.
    fn scaled(&self, f: Force) -> Force {
        [self.unit * f[0], self.unit * f[1]]
    }

    fn walls_out(&self) -> Option<Walls> {
        let d = self.d;
        let part = &d.parts[0];
        match (part.extent, d.aliased) {
            (Extent::Box { .. }, false) => Some(Walls {
                left: self.scaled(self.walls[0][0].value()).into(),
                right: self.scaled(self.walls[0][1].value()).into(),
            }),
            (Extent::Box { .. }, true) => {
                let r = self.scaled(self.walls[0][1].value());
                Some(Walls {
                    left: mirror(r).into(),
                    right: r.into(),
                })
            }
            _ => None,
        }
    }

    /// Loads through the upper contacts (and every load of a ROW_IN_SUM rule) join the incident
    /// force of their grain before the layer is stepped.
    fn apply_contact_loads(&mut self, p: usize, row: Row, loads: &[PlacedLoad]) {
        for l in loads.iter().filter(|l| l.part == p) {
            if l.contacts || K::ROW_IN_SUM {
                let i = (l.site - row.lo) as usize;
                self.cur[p].add(i, l.force);
            }
        }
    }

    /// Grains of part `p`'s row `row` that can carry force this layer (local indices).
    fn window(&self, p: usize, row: Row, loads: &[PlacedLoad]) -> (usize, usize) {
        let (mut w0, w1) = self.source_window(p, row, loads);
        if (K::ROW || K::ROW_IN_SUM) && w0 < w1 {
            // the row force runs to the low end of the row, whose grain may need balancing
            w0 = 0;
        }
        (w0, w1)
    }

    /// Propagate part `p` from layer `n` to layer `n + 1`, over the source window `(w0, w1)`.
    #[allow(clippy::too_many_arguments)]
    fn step_part(
        &mut self,
        p: usize,
        n: usize,
        row: Row,
        rows_next: &[Row],
        loads: &[PlacedLoad],
        (w0, w1): (usize, usize),
        row_push: &mut Accumulator,
    ) -> Result<(), PropagationError> {
        let d = self.d;
        let part = d.parts[p];
        let len = row.len();
        let rn = rows_next[p];
        self.fused[p] = None;
        if w0 >= w1 {
            self.next[p].settle();
            return Ok(());
        }
        let rec = self.recording;
        let Engine {
            kernels,
            cur,
            next,
            walls,
            total,
            updates,
            weight,
            row_r,
            isa,
            scratch,
            fused,
            tension,
            tensile,
            ..
        } = self;
        let k = &kernels[p.min(1)];
        let own = [0.0, *weight];
        let centre_own = [0.0, 0.5 * *weight];
        if K::ROW_IN_SUM {
            // Sweep the row from its outer end (r = 0 there: nothing lies beyond w1) to its inner
            // end, folding (r_out − r_in, 0) into each grain's incident force. The row force reaches
            // every grain inward of the window (the window starts at 0 for such rules).
            let cur = &mut cur[p];
            let rr = &mut row_r[p];
            let mut r_in = 0.0;
            for i in (0..w1).rev() {
                let o = if row.centre && i == 0 {
                    centre_own
                } else {
                    own
                };
                let f = [cur.fx[i] - r_in + o[0], cur.fz[i] + o[1]];
                let r_out = k.row_out(i, f);
                cur.fx[i] += r_out - r_in;
                if rec {
                    rr[i] = r_out;
                }
                r_in = r_out;
            }
            cur.mark(0, w1);
            row_push.add(r_in);
        }
        *updates += (w1 - w0) as u64;
        // Bulk: every target inside the next row, no centre grain.
        let offs = &K::OFFSETS[..K::BONDS];
        let min_off = *offs.iter().min().expect("bonds");
        let max_off = *offs.iter().max().expect("bonds");
        let shift = row.lo - rn.lo;
        let b0 = (-(shift + min_off)).max(0) as usize;
        let b0 = b0.max(usize::from(row.centre));
        let b1 = (rn.len() as i64 - shift - max_off).max(0) as usize;
        let (b0, b1) = (b0.max(w0), b1.min(w1));
        if b0 < b1 {
            // Sites the bulk overwrites whole (all their sources are bulk grains) may stay stale;
            // every other stale site is zeroed before the bulk adds to it.
            let interior = (
                (b0 as i64 + shift + max_off) as usize,
                (b1 as i64 + shift + min_off).max(0) as usize,
            );
            let nb = &mut next[p];
            nb.settle_except(interior.0, interior.1);
            let c = &cur[p];
            // The first pass of the contact checks runs inside the bulk, unless a grain of the bulk
            // has extra weight (its contacts are not the bulk's: the separate pass takes them).
            let check = *tension != TensionMode::Unchecked
                && !K::ROW
                && !loads
                    .iter()
                    .any(|l| l.part == p && !(l.contacts || K::ROW_IN_SUM));
            let src = bulk::Sources {
                cfx: &c.fx[..len],
                cfz: &c.fz[..len],
                shift,
                b0,
                b1,
                own,
                fresh: nb.stale,
                fx_zero: nb.fx_zero,
                check,
                count: *tensile,
            };
            if K::X_BONDS.iter().take(K::BONDS).any(|&x| x) {
                nb.fx_zero = false;
            }
            nb.stale = (0, 0); // the bulk writes every stale site
            let (t0, t1) = src.targets::<K>();
            let (nfx, nfz) = (&mut nb.fx[t0..t1], &mut nb.fz[t0..t1]);
            let small = bulk_targets(*isa, k, &src, nfx, nfz, t0, scratch);
            fused[p] = check.then_some((b0, b1, small));
            nb.mark(t0, t1);
            if K::ROW && !K::ROW_IN_SUM {
                // every bulk grain adds the same push to its row
                for i in b0..b1 {
                    row_push.add(k.row_push(i, own));
                }
            }
        }
        // Edges: the grains of the window outside the bulk.
        let (e0, e1) = if b0 < b1 { (b0, b1) } else { (w1, w1) };
        let mut sink = Sink {
            d,
            rows: rows_next,
            layer: n + 1,
            next: &mut next[..],
            walls: &mut walls[..],
        };
        for i in (w0..e0).chain(e1..w1) {
            let a = row.lo + i as i64;
            let o = if row.centre && i == 0 {
                centre_own
            } else {
                own
            };
            let c = &cur[p];
            let out = k.split(i, [c.fx[i], c.fz[i]], o);
            for b in 0..K::BONDS {
                sink.deposit(p, a + K::OFFSETS[b], out[b])?;
            }
            if K::ROW && !K::ROW_IN_SUM {
                row_push.add(k.row_push(i, o));
            }
        }
        // Extra weight on single grains, by linearity (loads through the contacts, and every load
        // of a ROW_IN_SUM rule, are already in the incident force).
        for l in loads.iter().filter(|l| l.part == p) {
            if !(l.contacts || K::ROW_IN_SUM) {
                let li = (l.site - row.lo) as usize;
                let out = k.split(li, [0.0, 0.0], l.force);
                for b in 0..K::BONDS {
                    sink.deposit(p, l.site + K::OFFSETS[b], out[b])?;
                }
                if K::ROW {
                    row_push.add(k.row_push(li, l.force));
                }
            }
            let real = part.to_real(l.force);
            total.add(real);
            if d.aliased {
                total.add(mirror(real));
            }
        }
        Ok(())
    }

    /// End Trollope's row forces of layer `n`: on a wall, or where the two halves meet.
    fn finish_rows(
        &mut self,
        n: usize,
        rows: &[Row],
        rows_next: &[Row],
        push: &[Accumulator],
    ) -> Result<(), PropagationError> {
        let d = self.d;
        let np = d.parts.len();
        let r: Vec<f64> = push.iter().map(|a| a.value()).collect();
        let mut sink = Sink {
            d,
            rows: rows_next,
            layer: n + 1,
            next: &mut self.next,
            walls: &mut self.walls,
        };
        let mut mismatch: f64 = 0.0;
        let mut scale: f64 = 0.0;
        self.centre_hx = [0.0; 2];
        for p in 0..np {
            let part = d.parts[p];
            if rows[p].is_empty() || matches!(part.extent, Extent::Periodic { .. }) {
                continue;
            }
            match part.low {
                LowEnd::Wall => sink.walls[p][0].add(part.to_real([-r[p], 0.0])),
                LowEnd::Centre => {
                    let q = d.partner[p];
                    let c = 0.5 * (r[p] + r[q]);
                    let hx = c - r[p];
                    self.centre_hx[p] = hx;
                    mismatch = mismatch.max((r[p] - r[q]).abs());
                    scale = scale.max(r[p].abs()).max(r[q].abs());
                    if hx != 0.0 {
                        let out = self.kernels[p.min(1)].horizontal_correction(0, hx);
                        for b in 0..K::BONDS {
                            sink.deposit(p, rows[p].lo + K::OFFSETS[b], out[b])?;
                        }
                    }
                }
            }
        }
        if mismatch > 1e-12 * scale.max(f64::MIN_POSITIVE) && mismatch > 0.0 {
            let rb = &mut self.row_balance;
            rb.unbalanced_rows += 1;
            rb.max_mismatch = rb.max_mismatch.max(mismatch);
            rb.first_layer.get_or_insert(n);
        }
        Ok(())
    }

    /// Row force at every grain of layer `n` (called after [`Engine::finish_rows`]; only for the
    /// layers of `output.row_forces`, so it may allocate).
    fn row_forces(
        &self,
        n: usize,
        rows: &[Row],
        loads: &[PlacedLoad],
        push: &[Accumulator],
    ) -> RowForces {
        let d = self.d;
        let np = d.parts.len();
        let mut per_part: Vec<Vec<f64>> = Vec::with_capacity(np);
        for p in 0..np {
            let row = rows[p];
            let len = row.len();
            let k = &self.kernels[p.min(1)];
            let mut r = vec![0.0; len];
            if K::ROW_IN_SUM {
                r.copy_from_slice(&self.row_r[p][..len]);
            } else {
                // Trollope: r at a grain = sum of the pushes of the grains from the outer end to it.
                let mut pushes = vec![0.0; len];
                for (i, v) in pushes.iter_mut().enumerate() {
                    let half = row.centre && i == 0;
                    let w = if half { 0.5 * self.weight } else { self.weight };
                    *v = k.row_push(i, [0.0, w]);
                }
                for l in loads.iter().filter(|l| l.part == p && !l.contacts) {
                    let li = (l.site - row.lo) as usize;
                    pushes[li] += k.row_push(li, l.force);
                }
                let mut acc = 0.0;
                for i in (0..len).rev() {
                    acc += pushes[i];
                    r[i] = acc;
                }
            }
            let part = d.parts[p];
            if len > 0 && part.low == LowEnd::Centre {
                // the two halves' rows meet in this contact: it carries their mean thrust
                r[0] = 0.5 * (push[p].value() + push[d.partner[p]].value());
            }
            per_part.push(r);
        }
        let mut xs = Vec::new();
        let mut rs = Vec::new();
        if d.parts.len() == 2 || d.aliased {
            let (p0, p1) = (0, d.partner[0]);
            let (r0, r1) = (rows[p0], rows[p1]);
            for i in (usize::from(r1.centre)..r1.len()).rev() {
                xs.push(-d.parts[p1].x_own(n, r1.lo + i as i64));
                rs.push(per_part[p1][i]);
            }
            for i in 0..r0.len() {
                xs.push(d.parts[p0].x_own(n, r0.lo + i as i64));
                rs.push(per_part[p0][i]);
            }
        } else {
            let part = d.parts[0];
            let row = rows[0];
            let mut v: Vec<(f64, f64)> = (0..row.len())
                .map(|i| (part.x_real(n, row.lo + i as i64), per_part[0][i]))
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (x, r) in v {
                xs.push(x);
                rs.push(r);
            }
        }
        RowForces {
            layer: n,
            z: n as f64,
            x: xs,
            r: rs,
        }
    }

    /// Share the force on a shared centre grain equally between its two halves.
    fn balance_centre(&mut self, rows: &[Row]) {
        let d = self.d;
        if !rows[0].centre {
            return;
        }
        let q = d.partner[0];
        if q == 0 && !d.aliased {
            return;
        }
        let a = [self.next[0].fx[0], self.next[0].fz[0]];
        let b = [self.next[q].fx[0], self.next[q].fz[0]];
        let total = [a[0] - b[0], a[1] + b[1]]; // real: part 0 is unmirrored, partner mirrored
        let half = [0.5 * total[0], 0.5 * total[1]];
        if d.aliased {
            // The symmetry wall takes the horizontal component.
            self.next[0].set(0, [0.0, half[1]]);
        } else {
            self.next[0].set(0, half);
            self.next[q].set(0, [-half[0], half[1]]);
            self.next[q].mark(0, 1);
        }
        self.next[0].mark(0, 1);
    }

    /// Real-space profile of the forces arriving on layer `n` (in `self.cur`).
    fn profile(&self, n: usize, rows: &[Row]) -> Profile {
        let d = self.d;
        let mut xs = Vec::new();
        let mut fs: Vec<Force> = Vec::new();
        let get = |p: usize, i: usize| self.scaled([self.cur[p].fx[i], self.cur[p].fz[i]]);
        let spacing = d.parts[0].shape.spacing;
        if d.parts.len() == 2 || d.aliased {
            let (p0, p1) = (0, d.partner[0]);
            let r0 = rows[p0];
            let r1 = rows[p1];
            let part1 = d.parts[p1];
            let skip1 = usize::from(r1.centre);
            for i in (skip1..r1.len()).rev() {
                xs.push(-part1.x_own(n, r1.lo + i as i64));
                let f = get(p1, i);
                fs.push(mirror(f));
            }
            for i in 0..r0.len() {
                xs.push(d.parts[p0].x_own(n, r0.lo + i as i64));
                let mut f = get(p0, i);
                if i == 0 && r0.centre {
                    let g = mirror(get(p1, 0));
                    f = [f[0] + g[0], f[1] + g[1]];
                }
                fs.push(f);
            }
        } else {
            let part = d.parts[0];
            let row = rows[0];
            let v: Vec<(f64, Force)> = (0..row.len())
                .map(|i| (part.x_real(n, row.lo + i as i64), get(0, i)))
                .collect();
            // Positions increase along the row; a periodic row wraps once, so the sorted order
            // is a rotation (O(width) instead of a sort, which weighs on short wide ensembles).
            let start = (1..v.len()).find(|&i| v[i].0 < v[i - 1].0).unwrap_or(0);
            let at = |k: usize| v[(start + k) % v.len()];
            if (1..v.len()).all(|k| at(k - 1).0 <= at(k).0) {
                for k in 0..v.len() {
                    let (x, f) = at(k);
                    xs.push(x);
                    fs.push(f);
                }
            } else {
                let mut v = v;
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                for (x, f) in v {
                    xs.push(x);
                    fs.push(f);
                }
            }
        }
        let m = xs.len();
        let periodic = matches!(d.parts[0].extent, Extent::Periodic { .. });
        let cell = |j: usize| -> f64 {
            if periodic || m < 3 || j == 0 || j + 1 == m {
                spacing
            } else {
                0.5 * (xs[j + 1] - xs[j - 1])
            }
        };
        let cell_width: Vec<f64> = (0..m).map(cell).collect();
        let sigma_zz = (0..m).map(|j| fs[j][1] / cell_width[j]).collect();
        let sigma_xz = (0..m).map(|j| fs[j][0] / cell_width[j]).collect();
        Profile {
            layer: n,
            z: n as f64,
            force_x: fs.iter().map(|f| f[0]).collect(),
            force_z: fs.iter().map(|f| f[1]).collect(),
            x: xs,
            cell_width,
            sigma_zz,
            sigma_xz,
            sigma_zz_mean: None,
            sigma_zz_stderr: None,
            sigma_xz_mean: None,
            sigma_xz_stderr: None,
        }
    }
}

/// The engine's internal force unit, in scenario units: the grain weight when grains have weight.
///
/// Internally every grain then weighs exactly 1, so the weight a column accumulates over the layers
/// is summed without the systematic rounding that adding the same non-dyadic weight (say 0.7) to a
/// large force causes layer after layer (a relative error growing like depth × 1e-16; see "Hard
/// cases" in the README). Loads are divided by the unit on the way in and results multiplied by it
/// on the way out: one rounding each, independent of depth. Falls back to 1 for weightless grains or
/// when a scaled load would not be finite.
pub fn force_unit(sc: &Scenario) -> f64 {
    let w = sc.load.grain_weight;
    if !(w.is_finite() && w > 0.0) {
        return 1.0;
    }
    let ok = |f: f64| (f / w).is_finite();
    let loads_ok = ok(sc.load.overload) && sc.load.point_loads.iter().all(|p| ok(p.fx) && ok(p.fz));
    if loads_ok {
        w
    } else {
        1.0
    }
}

/// Bulk rows at least this wide are split across threads inside the layer (`parallel` feature).
pub const PARALLEL_MIN_WIDTH: usize = 1 << 16;

/// Run the bulk gather over targets `t0 .. t0 + nfx.len()`, split across the current rayon pool's
/// threads when the row is wide. Every target is computed independently, so the result does not
/// depend on the split.
fn bulk_targets<K: Kernel>(
    isa: Isa,
    k: &K,
    src: &bulk::Sources,
    nfx: &mut [f64],
    nfz: &mut [f64],
    t0: usize,
    scratch: &mut Block,
) -> bulk::Smallest {
    #[cfg(feature = "parallel")]
    {
        let threads = rayon::current_num_threads();
        if threads > 1 && nfx.len() >= PARALLEL_MIN_WIDTH {
            use rayon::prelude::*;
            // a few chunks per thread for load balance, each a whole number of blocks
            let chunk = nfx
                .len()
                .div_ceil(4 * threads)
                .next_multiple_of(crate::rules::BLOCK);
            let parts: Vec<bulk::Smallest> = nfx
                .par_chunks_mut(chunk)
                .zip(nfz.par_chunks_mut(chunk))
                .enumerate()
                .map(|(c, (x, z))| {
                    let mut blk = Block::new();
                    bulk::gather(isa, k, src, x, z, t0 + c * chunk, &mut blk)
                })
                .collect();
            // in chunk order (the smallest value does not depend on it anyway)
            return parts
                .into_iter()
                .fold(bulk::Smallest::default(), bulk::Smallest::merge);
        }
    }
    bulk::gather(isa, k, src, nfx, nfz, t0, scratch)
}

/// Put a point load on the grain nearest `x` in its layer.
///
/// A load equidistant from two grains (within rounding) is shared equally between them, so a load
/// on the centreline of a symmetric lattice stays symmetric. A shared centre grain gets half of the
/// load in each of its two halves. In a half domain the mirror image of each site is a candidate too.
fn place_load(
    d: &Domain,
    index: usize,
    layer: usize,
    x: f64,
    f: Force,
    contacts: bool,
    out: &mut Vec<PlacedLoad>,
) -> Result<(), PropagationError> {
    let spacing = d.parts[0].shape.spacing;
    let periodic = matches!(d.parts[0].extent, Extent::Periodic { .. });
    // (distance, part, site, mirrored image)
    let mut cands: Vec<(f64, usize, i64, bool)> = Vec::new();
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for (p, part) in d.parts.iter().enumerate() {
        let row = part.row(layer);
        for a in row.lo..row.hi {
            let xr = part.x_real(layer, a);
            let images: &[bool] = if d.aliased { &[false, true] } else { &[false] };
            for &m in images {
                let xi = if m { -xr } else { xr };
                min = min.min(xi);
                max = max.max(xi);
                let mut dist = (xi - x).abs();
                if periodic {
                    let l = row.len() as f64 * spacing;
                    dist = dist.min(l - dist);
                }
                cands.push((dist, p, a, m));
            }
        }
    }
    let outside = PropagationError::LoadOutside {
        index,
        x,
        layer,
        min,
        max,
    };
    if cands.is_empty() || (!periodic && (x < min - 0.5 * spacing || x > max + 0.5 * spacing)) {
        return Err(outside);
    }
    let best = cands.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
    let tol = SITE_EPS * spacing;
    let mut chosen: Vec<(usize, i64, bool)> = cands
        .iter()
        .filter(|c| c.0 <= best + tol)
        .map(|c| (c.1, c.2, c.3))
        .collect();
    // A centre grain appears in both parts (and as its own mirror image): keep one entry per grain.
    chosen.sort_by_key(|c| (c.0, c.1, c.2));
    chosen.dedup_by(|a, b| {
        let ca = d.parts[a.0].row(layer);
        let cb = d.parts[b.0].row(layer);
        (ca.centre && a.1 == ca.lo) && (cb.centre && b.1 == cb.lo)
    });
    let share = 1.0 / chosen.len() as f64;
    for (p, a, m) in chosen {
        if m {
            // the mirror image of a half-domain site: its share is carried by the implicit twin
            continue;
        }
        let g = [share * f[0], share * f[1]];
        let part = d.parts[p];
        let row = part.row(layer);
        if row.centre && a == row.lo {
            let half = [0.5 * g[0], 0.5 * g[1]];
            out.push(PlacedLoad {
                layer,
                part: p,
                site: a,
                force: part.to_real(half),
                contacts,
            });
            if !d.aliased {
                let q = d.partner[p];
                let qrow = d.parts[q].row(layer);
                out.push(PlacedLoad {
                    layer,
                    part: q,
                    site: qrow.lo,
                    force: d.parts[q].to_real(half),
                    contacts,
                });
            }
        } else {
            out.push(PlacedLoad {
                layer,
                part: p,
                site: a,
                force: part.to_real(g),
                contacts,
            });
        }
    }
    Ok(())
}
