//! What a run produces: the [`Outcome`] with its [`Profile`]s (forces crossing a horizontal cut),
//! wall forces, Trollope's row forces and balance, the [`Diagnostics`] of the contact checks; the
//! compensated sums the engine totals with; and how a profile is read off the engine's buffers.

use super::buffers::Buf;
use crate::coarse_graining::StressField;
use crate::lattice::{mirror, Domain, Extent, Row};
use crate::rules::Force;
use serde::Serialize;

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
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub x: Vec<f64>,
    /// Vertical force per unit horizontal length (σzz on the cut).
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub sigma_zz: Vec<f64>,
    /// Horizontal force per unit horizontal length (σxz on the cut).
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub sigma_xz: Vec<f64>,
    /// Vertical force received by each site.
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub force_z: Vec<f64>,
    /// Horizontal force received by each site.
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub force_x: Vec<f64>,
    /// Width of the cut each site stands for (σ = force / cell width): the grain spacing, or
    /// half the distance between its neighbours where the spacing is irregular (wedge centreline).
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub cell_width: Vec<f64>,
    /// Ensemble runs: mean σzz over the realisations (equal to `sigma_zz`).
    #[serde(skip_serializing_if = "crate::arrays::none_or_in_files")]
    pub sigma_zz_mean: Option<Vec<f64>>,
    /// Ensemble runs: standard error of the mean σzz.
    #[serde(skip_serializing_if = "crate::arrays::none_or_in_files")]
    pub sigma_zz_stderr: Option<Vec<f64>>,
    /// Ensemble runs: mean σxz over the realisations (equal to `sigma_xz`).
    #[serde(skip_serializing_if = "crate::arrays::none_or_in_files")]
    pub sigma_xz_mean: Option<Vec<f64>>,
    /// Ensemble runs: standard error of the mean σxz.
    #[serde(skip_serializing_if = "crate::arrays::none_or_in_files")]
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
    /// Frictional walls (`lattice.wall_friction_deg`): `tan φw`, the ratio `fz/|fx|` of every
    /// wall contact (and so of each total). Absent for rigid walls.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wall_friction_tan: Option<f64>,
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
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub x: Vec<f64>,
    /// Compressive row force in each grain's inner contact.
    #[serde(skip_serializing_if = "crate::arrays::in_files")]
    pub r: Vec<f64>,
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
    /// A stratified run (`lattice.strata`): its interfaces (None for one rule).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strata: Option<crate::lattice::strata::StrataRun>,
}

/// Real-space profile of the forces arriving on layer `n` (in `cur`, rows `rows`), in scenario
/// units (`unit`: the engine's force unit).
pub(super) fn read_profile(d: &Domain, cur: &[Buf], rows: &[Row], unit: f64, n: usize) -> Profile {
    let get = |p: usize, i: usize| [unit * cur[p].fx[i], unit * cur[p].fz[i]];
    let spacing = d.parts[0].shape.spacing;
    // positions, horizontal and vertical forces, in the order of the positions
    let (xs, force_x, force_z): (Vec<f64>, Vec<f64>, Vec<f64>);
    if d.parts.len() == 2 || d.aliased {
        let mut x = Vec::new();
        let mut fs: Vec<Force> = Vec::new();
        let (p0, p1) = (0, d.partner[0]);
        let r0 = rows[p0];
        let r1 = rows[p1];
        let part1 = d.parts[p1];
        let skip1 = usize::from(r1.centre);
        for i in (skip1..r1.len()).rev() {
            x.push(-part1.x_own(n, r1.lo + i as i64));
            let f = get(p1, i);
            fs.push(mirror(f));
        }
        for i in 0..r0.len() {
            x.push(d.parts[p0].x_own(n, r0.lo + i as i64));
            let mut f = get(p0, i);
            if i == 0 && r0.centre {
                let g = mirror(get(p1, 0));
                f = [f[0] + g[0], f[1] + g[1]];
            }
            fs.push(f);
        }
        xs = x;
        force_x = fs.iter().map(|f| f[0]).collect();
        force_z = fs.iter().map(|f| f[1]).collect();
    } else {
        let part = d.parts[0];
        let row = rows[0];
        let len = row.len();
        let x: Vec<f64> = (0..len)
            .map(|i| part.x_real(n, row.lo + i as i64))
            .collect();
        // Positions increase along the row; a periodic row wraps once, so the sorted order
        // is a rotation (O(width) instead of a sort, which weighs on short wide ensembles).
        let start = (1..len).find(|&i| x[i] < x[i - 1]).unwrap_or(0);
        let rotated = x[start..].iter().chain(&x[..start]);
        let (cfx, cfz) = (&cur[0].fx[..len], &cur[0].fz[..len]);
        if rotated.clone().zip(rotated.skip(1)).all(|(a, b)| a <= b) {
            let turn = |v: &[f64]| -> Vec<f64> {
                v[start..]
                    .iter()
                    .chain(&v[..start])
                    .map(|f| unit * f)
                    .collect()
            };
            xs = [&x[start..], &x[..start]].concat();
            force_x = turn(cfx);
            force_z = turn(cfz);
        } else {
            let mut order: Vec<usize> = (0..len).collect();
            order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
            xs = order.iter().map(|&i| x[i]).collect();
            force_x = order.iter().map(|&i| unit * cfx[i]).collect();
            force_z = order.iter().map(|&i| unit * cfz[i]).collect();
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
    let sigma = |f: &[f64]| -> Vec<f64> { f.iter().zip(&cell_width).map(|(f, c)| f / c).collect() };
    let sigma_zz = sigma(&force_z);
    let sigma_xz = sigma(&force_x);
    Profile {
        layer: n,
        z: n as f64,
        force_x,
        force_z,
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
