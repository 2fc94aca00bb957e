//! Stepping: the [`Engine`] of one run, its layer loop, and the step of one part of a layer
//! (the bulk through the gather loop, the few grains at the row's ends through the boundary
//! code). Trollope's row forces, the checks, the loads and the observer are in their own files.

use super::block_sizes::{backoff, BlockSizes, TileScratch};
use super::boundary::{balance_centre, walls_out, Sink};
use super::buffers::{Buf, EnginePool};
use super::bulk::{self, Smallest, Sources};
use super::centreline::Held;
use super::error::PropagationError;

use super::loads::{self, apply_contact_loads, force_unit};
use super::observer::LayerObserver;
use super::outcome::{
    read_profile, Accumulator, Diagnostics, ForceSum, Outcome, Profile, RowBalance, RowForces,
};
use crate::arch::Isa;
use crate::coarse_graining::LayerState;
use crate::lattice::{mirror, Domain, PlacedLoad, Row};
use crate::rng::BlockRng;
use crate::rules::{Block, Kernel};
use crate::scenario::{TensionMode, Valid};

/// The state of one run: the domain, the kernels, the double buffers and what is recorded.
pub(super) struct Engine<'a, K: Kernel, O: LayerObserver> {
    /// The domain: its parts and how they connect.
    pub(super) d: &'a Domain,
    /// The kernels of the right part (or only part) and of the left, mirrored part.
    pub(super) kernels: [K; 2],
    /// Weight of a grain in engine units: 1, or 0 for weightless grains.
    pub(super) weight: f64,
    /// The engine's force unit in scenario units (see [`force_unit`]); results are
    /// scaled by it.
    pub(super) unit: f64,
    /// Weightless grains and no overload: only grains holding force are visited.
    pub(super) light_cone: bool,
    /// Point loads and overload on grains, sorted by layer, part and site.
    pub(super) loads: Vec<PlacedLoad>,
    /// Layers whose profile is recorded (`output.profiles`), ascending.
    pub(super) profile_layers: Vec<usize>,
    /// Layers whose row forces are recorded (`output.row_forces`, Trollope's rules), ascending.
    pub(super) row_layers: Vec<usize>,
    /// Per-part scratch: the row force of each grain of the layer being recorded (ROW_IN_SUM
    /// rules).
    pub(super) row_r: Vec<Vec<f64>>,
    /// Whether the layer being stepped is one of `row_layers`.
    pub(super) recording: bool,
    /// Whether the row sweep of the layer being stepped stores each grain's row force in
    /// `row_r` (ROW_IN_SUM rules, on a recorded layer or one the observer wants).
    pub(super) store_r: bool,
    /// Per part: the forces arriving on the layer being stepped (read).
    pub(super) cur: Vec<Buf>,
    /// Per part: the forces arriving on the next layer (written).
    pub(super) next: Vec<Buf>,
    /// Per part: the forces taken by its low-end and high-end walls.
    pub(super) walls: Vec<[ForceSum; 2]>,
    /// Every load applied so far (real coordinates).
    pub(super) total: ForceSum,
    /// Trollope's rules: rows whose meeting row forces differed.
    pub(super) row_balance: RowBalance,
    /// Grain updates so far.
    pub(super) updates: u64,
    /// The layer observer (the stress-field accumulator), if any.
    pub(super) observer: Option<O>,
    /// How pulling contacts are treated (`unchecked`: no per-layer checks).
    pub(super) tension: TensionMode,
    /// What the checks found so far.
    pub(super) diag: Diagnostics,
    /// Per part: the source window of the layer being diagnosed.
    pub(super) windows: Vec<(usize, usize)>,
    /// Per part: the horizontal correction applied to the innermost grain this layer (Trollope).
    pub(super) centre_hx: [f64; 2],
    /// Instruction-set level of the bulk loop.
    pub(super) isa: Isa,
    /// Scratch block of the bulk loop.
    pub(super) scratch: Box<Block>,
    /// Per part: the bulk source range of this layer whose smallest contact the bulk found
    /// (the first pass of the checks, fused into the bulk).
    pub(super) fused: Vec<Option<(usize, usize, Smallest)>>,
    /// Whether the last layer checked had pulling contacts (then the bulk counts them too).
    pub(super) tensile: bool,
    /// Temporal blocking of wide rows (`blocked.rs`): its sizes, or `None` where it does not
    /// apply (noisy and row-force rules, several parts).
    pub(super) blocking: Option<BlockSizes>,
    /// No block starts before this layer (set after a block fell back to layer by layer).
    pub(super) block_backoff: usize,
    /// A layer the observer has seen already (the first layer of a block that fell back).
    pub(super) observed: Option<usize>,
    /// The tiles' scratch of the blocked path, kept across blocks.
    pub(super) block_scratch: Option<TileScratch>,
    /// The first layer stepped when the run continues a stratum above (`stage.rs`: its
    /// incident forces are seeded into `cur`); 0 otherwise.
    pub(super) begin: usize,
    /// Forces the centre-grain junction holds for outward lines not started yet.
    pub(super) held: Held,
    /// Deposits of this layer across a core's edge (banded parts only; `region.rs`).
    pub(super) spill: Vec<(f64, crate::rules::Force)>,
}

impl<'a, K: Kernel, O: LayerObserver> Engine<'a, K, O> {
    /// Set up a run of a valid scenario on domain `d` with `kernels` (right part, left part),
    /// without an observer (see [`Engine::observed_by`]).
    pub(super) fn new(
        d: &'a Domain,
        sc: &Valid,
        kernels: [K; 2],
    ) -> Result<Self, PropagationError> {
        Self::new_in(d, sc, kernels, &mut EnginePool::default())
    }

    /// [`Engine::new`] with the row buffers taken from `pool` (see [`EnginePool`]).
    pub(super) fn new_in(
        d: &'a Domain,
        sc: &Valid,
        kernels: [K; 2],
        pool: &mut EnginePool,
    ) -> Result<Self, PropagationError> {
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
        let overload = sc.load.overload / unit;
        let loads = loads::place_all(d, sc, unit, overload)?;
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
        // ROW_IN_SUM rules keep each grain's row force of a recorded or observed layer (the
        // stress-field observer books the row contacts from it)
        let row_cap = if K::ROW_IN_SUM { cap } else { 0 };
        Ok(Engine {
            d,
            kernels,
            weight: if sc.load.grain_weight > 0.0 { 1.0 } else { 0.0 },
            unit,
            light_cone: sc.load.grain_weight == 0.0 && overload == 0.0,
            loads,
            profile_layers,
            row_layers,
            row_r: (0..np)
                .map(|_| pool.take_row(row_cap))
                .collect::<Result<_, _>>()?,
            recording: false,
            store_r: false,
            cur: (0..np)
                .map(|_| pool.take(cap, true))
                .collect::<Result<_, _>>()?,
            next: (0..np)
                .map(|_| pool.take(cap, false))
                .collect::<Result<_, _>>()?,
            walls: vec![[ForceSum::default(); 2]; np],
            total: ForceSum::default(),
            row_balance: RowBalance::default(),
            updates: 0,
            observer: None,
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
            blocking: (!K::ROW && !K::ROW_IN_SUM && np == 1 && !d.aliased)
                .then(BlockSizes::default),
            block_backoff: 0,
            block_scratch: None,
            observed: None,
            begin: 0,
            held: Held::new(np),
            spill: Vec::new(),
        })
    }

    /// Use instruction-set level `isa` for the bulk loop (same bits at every level).
    pub(super) fn on(mut self, isa: Isa) -> Self {
        self.isa = isa;
        self
    }

    /// Hand every layer to `observer` (see [`LayerObserver`]).
    pub(super) fn observed_by(mut self, observer: O) -> Self {
        self.observer = Some(observer);
        self
    }

    /// Run every layer; the outcome (without a field) and the observer, to be finished by the
    /// caller.
    pub(super) fn run(
        self,
        rng: Option<&mut BlockRng>,
    ) -> Result<(Outcome, Option<O>), PropagationError> {
        self.run_in(rng, &mut EnginePool::default())
    }

    /// [`Engine::run`], then the row buffers and the kernels go to `pool` for the next run.
    pub(super) fn run_in(
        mut self,
        rng: Option<&mut BlockRng>,
        pool: &mut EnginePool,
    ) -> Result<(Outcome, Option<O>), PropagationError> {
        let r = self.steps(rng);
        let Engine {
            kernels,
            cur,
            next,
            row_r,
            ..
        } = self;
        pool.put(cur.into_iter().chain(next), row_r);
        pool.put_kernels(kernels);
        r
    }

    /// The layer loop of [`Engine::run`].
    pub(super) fn steps(
        &mut self,
        mut rng: Option<&mut BlockRng>,
    ) -> Result<(Outcome, Option<O>), PropagationError> {
        let d = self.d;
        let mut profiles = Vec::new();
        let mut row_forces = Vec::new();
        let mut load_cursor = 0;
        let first_load_layer = self.loads.first().map(|l| l.layer).unwrap_or(d.layers);
        // Layers above the first load carry nothing when grains are weightless.
        let start = if self.begin > 0 {
            self.begin // a stratum below another (`stage.rs`): its top layer is seeded
        } else if self.light_cone {
            first_load_layer
        } else {
            0
        };
        self.record_above(start, &mut profiles, &mut row_forces);
        let mut rows = rows_of(d, start);
        let mut n = start;
        let mut poll_at = start;
        while n < d.layers {
            // a front end's stop flag (Ctrl-C in Python), polled about every 32 layers
            if n >= poll_at {
                if crate::interrupt::requested() {
                    return Err(PropagationError::Interrupted { layer: n });
                }
                poll_at = n + 32;
            }
            // deterministic wide rows: several layers per L2-sized tile (`blocked.rs`)
            if rng.is_none() {
                if let Some(geo) = self.block_plan(n, load_cursor) {
                    let t = geo.layers();
                    if self.step_block(n, &geo)? {
                        n += t;
                        rows = rows_of(d, n);
                        if self.profile_layers.binary_search(&n).is_ok() {
                            profiles.push(self.profile(n, &rows));
                        }
                        continue;
                    }
                    // a layer of the block pulled or was not finite: the same layers one by one
                    self.block_backoff = n + backoff(t);
                }
            }
            let mut out = (&mut profiles, &mut row_forces, &mut load_cursor);
            rows = self.layer(n, rows, &mut out, rng.as_deref_mut())?;
            n += 1;
        }
        self.finish(&rows, profiles, row_forces)
    }

    /// Step layer `n` (rows `rows`) onto layer `n + 1`: propagation, row forces, the observer,
    /// the checks; records the outputs asked for; returns the rows of layer `n + 1`.
    fn layer(
        &mut self,
        n: usize,
        rows: Vec<Row>,
        (profiles, row_forces, load_cursor): &mut (
            &mut Vec<Profile>,
            &mut Vec<RowForces>,
            &mut usize,
        ),
        rng: Option<&mut BlockRng>,
    ) -> Result<Vec<Row>, PropagationError> {
        let rows_next = rows_of(self.d, n + 1);
        let loads = self.loads_of(n, load_cursor);
        let row_push = self.step_layer(n, &rows, &rows_next, &loads, rng)?;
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
        self.held
            .release(&mut self.next, &rows_next, n + 1 == self.d.layers);
        balance_centre(self.d, &mut self.next, &rows_next);
        std::mem::swap(&mut self.cur, &mut self.next);
        if self.profile_layers.binary_search(&(n + 1)).is_ok() {
            profiles.push(self.profile(n + 1, &rows_next));
        }
        Ok(rows_next)
    }

    /// Outputs requested above the first layer stepped (`start`: the first load of a response)
    /// are zero: record them too.
    fn record_above(
        &self,
        start: usize,
        profiles: &mut Vec<Profile>,
        row_forces: &mut Vec<RowForces>,
    ) {
        for m in 0..=start {
            let rows_m = rows_of(self.d, m);
            if m > 0 && self.profile_layers.binary_search(&m).is_ok() {
                profiles.push(self.profile(m, &rows_m));
            }
            if m < start && self.row_layers.binary_search(&m).is_ok() {
                let zero = vec![Accumulator::default(); self.d.parts.len()];
                row_forces.push(self.row_forces(m, &rows_m, &[], &zero));
            }
        }
    }

    /// The loads on layer `n` (the loads are sorted by layer; `cursor` is the first not taken).
    fn loads_of(&self, n: usize, cursor: &mut usize) -> Vec<PlacedLoad> {
        let end = self.loads[*cursor..]
            .iter()
            .position(|l| l.layer != n)
            .map(|k| *cursor + k)
            .unwrap_or(self.loads.len());
        let loads = self.loads[*cursor..end].to_vec();
        *cursor = end;
        loads
    }

    /// Push the forces arriving on layer `n` (in `cur`) onto layer `n + 1` (in `next`), part by
    /// part; the row force each part's row pushes toward its low end (Trollope's rules).
    pub(super) fn step_layer(
        &mut self,
        n: usize,
        rows: &[Row],
        rows_next: &[Row],
        loads: &[PlacedLoad],
        mut rng: Option<&mut BlockRng>,
    ) -> Result<Vec<Accumulator>, PropagationError> {
        let d = self.d;
        let np = d.parts.len();
        for b in &mut self.next {
            b.clear();
        }
        // uniform weights
        if self.weight != 0.0 {
            let g = d.layer_grains(n);
            self.total.add([0.0, self.weight * g]);
        }
        let mut row_push = vec![Accumulator::default(); np];
        self.recording = self.row_layers.binary_search(&n).is_ok();
        self.store_r =
            K::ROW_IN_SUM && (self.recording || self.observer.as_ref().is_some_and(|o| o.wants(n)));
        if self.store_r {
            for v in &mut self.row_r {
                v.fill(0.0);
            }
        }
        for p in 0..np {
            apply_contact_loads::<K>(&mut self.cur[p], p, rows[p], loads);
            let win = self.window(p, rows[p], loads);
            if win.0 < win.1 {
                if let Some(rng) = rng.as_deref_mut() {
                    bulk::begin_layer(self.isa, &mut self.kernels[p.min(1)], rng, win);
                }
            }
            self.step_part(p, n, rows[p], rows_next, loads, win, &mut row_push[p])?;
        }
        Ok(row_push)
    }

    /// The outcome after the last layer (`rows`: the base), checked for NaN and infinity.
    pub(super) fn finish(
        &mut self,
        rows: &[Row],
        profiles: Vec<Profile>,
        row_forces: Vec<RowForces>,
    ) -> Result<(Outcome, Option<O>), PropagationError> {
        let d = self.d;
        // the base profile was recorded already if it was asked for
        let base = match profiles.last() {
            Some(p) if self.profile_layers.last() == Some(&d.layers) => p.clone(),
            _ => self.profile(d.layers, rows),
        };
        self.check_base(rows)?;
        let walls = walls_out(d, &self.walls, self.unit);
        let row_balance = K::ROW.then_some(RowBalance {
            max_mismatch: self.unit * self.row_balance.max_mismatch,
            ..self.row_balance
        });
        let outcome = Outcome {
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
            field: None,
            diagnostics: self.diag.clone(),
            strata: None,
        };
        Ok((outcome, self.observer.take()))
    }

    /// The grains of part `p`'s row that may carry force: all of them, or (weightless grains) the
    /// ones holding force or a load.
    pub(super) fn source_window(&self, p: usize, row: Row, loads: &[PlacedLoad]) -> (usize, usize) {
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

    /// Grains of part `p`'s row `row` that can carry force this layer (local indices).
    fn window(&self, p: usize, row: Row, loads: &[PlacedLoad]) -> (usize, usize) {
        let (mut w0, w1) = self.source_window(p, row, loads);
        if (K::ROW || K::ROW_IN_SUM) && w0 < w1 {
            // the row force runs to the low end of the row, whose grain may need balancing
            w0 = 0;
        }
        (w0, w1)
    }

    /// The profile of the forces arriving on layer `n` (in `cur`, rows `rows`).
    pub(super) fn profile(&self, n: usize, rows: &[Row]) -> Profile {
        if self.held.is_empty() {
            return read_profile(self.d, &self.cur, rows, self.unit, n);
        }
        // forces in flight at the centreline (centre-grain junction) are part of the cut
        let mut cur = self.cur.clone();
        self.held.book(&mut cur, rows);
        read_profile(self.d, &cur, rows, self.unit, n)
    }

    /// A force in scenario units.
    pub(super) fn scaled(&self, f: crate::rules::Force) -> crate::rules::Force {
        [self.unit * f[0], self.unit * f[1]]
    }

    /// Propagate part `p` from layer `n` to layer `n + 1`, over the source window `(w0, w1)`:
    /// Trollope's row sweep (rules that fold it into the incident force), the bulk, the edge
    /// grains, then the point loads on single grains.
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
        self.fused[p] = None;
        if w0 >= w1 {
            self.next[p].settle();
            return Ok(());
        }
        if K::ROW_IN_SUM {
            self.sweep_row(p, row, w1, row_push);
        }
        self.updates += (w1 - w0) as u64;
        let (b0, b1) = self.step_bulk(p, row, rows_next[p], loads, (w0, w1), row_push);
        // Edges: the grains of the window outside the bulk.
        let (e0, e1) = if b0 < b1 { (b0, b1) } else { (w1, w1) };
        self.step_edges(p, n, row, rows_next, (w0..e0).chain(e1..w1), row_push)?;
        self.push_point_loads(p, n, row, rows_next, loads, row_push)
    }

    /// The bulk of part `p`'s row: every grain of the window whose bonds all end inside the next
    /// row `rn` (no centre grain), through the gather loop. Returns the bulk range `(b0, b1)`
    /// (empty if none).
    fn step_bulk(
        &mut self,
        p: usize,
        row: Row,
        rn: Row,
        loads: &[PlacedLoad],
        (w0, w1): (usize, usize),
        row_push: &mut Accumulator,
    ) -> (usize, usize) {
        let offs = &K::OFFSETS[..K::BONDS];
        let min_off = offs.iter().copied().min().unwrap_or(0);
        let max_off = offs.iter().copied().max().unwrap_or(0);
        let shift = row.lo - rn.lo;
        let b0 = (-(shift + min_off)).max(0) as usize;
        let b0 = b0.max(usize::from(row.centre));
        let b1 = (rn.len() as i64 - shift - max_off).max(0) as usize;
        let (b0, b1) = (b0.max(w0), b1.min(w1));
        if b0 >= b1 {
            return (b0, b1);
        }
        let k = &self.kernels[p.min(1)];
        let own = [0.0, self.weight];
        // Sites the bulk overwrites whole (all their sources are bulk grains) may stay stale;
        // every other stale site is zeroed before the bulk adds to it.
        let interior = (
            (b0 as i64 + shift + max_off) as usize,
            (b1 as i64 + shift + min_off).max(0) as usize,
        );
        let nb = &mut self.next[p];
        nb.settle_except(interior.0, interior.1);
        let c = &self.cur[p];
        // The first pass of the contact checks runs inside the bulk, unless a grain of the bulk
        // has extra weight (its contacts are not the bulk's: the separate pass takes them). For
        // a row-force rule the bulk folds the diagonals; the row forces stay with the checks.
        let check = self.tension != TensionMode::Unchecked
            && !loads
                .iter()
                .any(|l| l.part == p && !(l.contacts || K::ROW_IN_SUM));
        let len = row.len();
        let src = Sources {
            cfx: &c.fx[..len],
            cfz: &c.fz[..len],
            shift,
            b0,
            b1,
            own,
            fresh: nb.stale,
            fx_zero: nb.fx_zero,
            check,
            count: self.tensile,
        };
        if K::X_BONDS.iter().take(K::BONDS).any(|&x| x) {
            nb.fx_zero = false;
        }
        nb.stale = (0, 0); // the bulk writes every stale site
        let (t0, t1) = src.targets::<K>();
        let (nfx, nfz) = (&mut nb.fx[t0..t1], &mut nb.fz[t0..t1]);
        let small = bulk::gather_targets(self.isa, k, &src, nfx, nfz, t0, &mut self.scratch);
        self.fused[p] = check.then_some((b0, b1, small));
        nb.mark(t0, t1);
        if K::ROW && !K::ROW_IN_SUM {
            // every bulk grain adds the same push to its row
            for i in b0..b1 {
                row_push.add(k.row_push(i, own));
            }
        }
        (b0, b1)
    }

    /// The grains `edge` of part `p`'s row, one by one through the boundary code ([`Sink`]).
    pub(super) fn step_edges(
        &mut self,
        p: usize,
        n: usize,
        row: Row,
        rows_next: &[Row],
        edge: impl Iterator<Item = usize>,
        row_push: &mut Accumulator,
    ) -> Result<(), PropagationError> {
        let k = &self.kernels[p.min(1)];
        let own = [0.0, self.weight];
        let centre_own = [0.0, 0.5 * self.weight];
        let c = &self.cur[p];
        let mut sink = Sink {
            d: self.d,
            rows: rows_next,
            layer: n + 1,
            next: &mut self.next[..],
            walls: &mut self.walls[..],
            held: &mut self.held,
            spill: &mut self.spill,
        };
        for i in edge {
            let a = row.lo + i as i64;
            let o = if row.centre && i == 0 {
                centre_own
            } else {
                own
            };
            let mut out = k.split(i, [c.fx[i], c.fz[i]], o);
            let dest = sink.resolve::<K>(p, a, &mut out);
            for b in 0..K::BONDS {
                sink.send(p, a + K::OFFSETS[b], out[b], dest[b])?;
            }
            if K::ROW && !K::ROW_IN_SUM {
                row_push.add(k.row_push(i, o));
            }
        }
        Ok(())
    }

    /// Extra weight on single grains of part `p`, by linearity (loads through the contacts, and
    /// every load of a ROW_IN_SUM rule, are already in the incident force); every load of the
    /// part joins the total.
    fn push_point_loads(
        &mut self,
        p: usize,
        n: usize,
        row: Row,
        rows_next: &[Row],
        loads: &[PlacedLoad],
        row_push: &mut Accumulator,
    ) -> Result<(), PropagationError> {
        let d = self.d;
        let part = d.parts[p];
        let k = &self.kernels[p.min(1)];
        let mut sink = Sink {
            d,
            rows: rows_next,
            layer: n + 1,
            next: &mut self.next[..],
            walls: &mut self.walls[..],
            held: &mut self.held,
            spill: &mut self.spill,
        };
        for l in loads.iter().filter(|l| l.part == p) {
            if !(l.contacts || K::ROW_IN_SUM) {
                let li = (l.site - row.lo) as usize;
                let mut out = k.split(li, [0.0, 0.0], l.force);
                let dest = sink.resolve::<K>(p, l.site, &mut out);
                for b in 0..K::BONDS {
                    sink.send(p, l.site + K::OFFSETS[b], out[b], dest[b])?;
                }
                if K::ROW {
                    row_push.add(k.row_push(li, l.force));
                }
            }
            let real = part.to_real(l.force);
            self.total.add(real);
            if d.aliased {
                self.total.add(mirror(real));
            }
        }
        Ok(())
    }

    /// Hand the incident forces of layer `n` to the observer, if it wants that layer.
    pub(super) fn observe_layer(&mut self, n: usize, rows: &[Row], loads: &[PlacedLoad]) {
        if self.observed.take_if(|m| *m == n).is_some() {
            return;
        }
        let Some(mut field) = self.observer.take() else {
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
                row_r: K::ROW_IN_SUM.then(|| [&self.row_r[0][..], &self.row_r[last][..]]),
            };
            field.observe(self.d, &self.kernels, &st);
        }
        self.observer = Some(field);
    }
}

/// The rows of layer `n`, per part.
pub(super) fn rows_of(d: &Domain, n: usize) -> Vec<Row> {
    d.parts.iter().map(|p| p.row(n)).collect()
}
