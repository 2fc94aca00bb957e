//! Hard cases: when a scenario is refused before it runs, and why.
//!
//! Two checks, both decided up front from the scenario alone:
//!
//! - **Conditioning** ([`condition_number`]): how much a rule's decomposition can amplify a grain's
//!   force into its bond forces. Rounding errors grow by the same factor, so a rule whose condition
//!   number exceeds [`CONDITION_MAX`] is refused by [`crate::scenario::Scenario::validate`] with the
//!   parameter, its value and the admissible interval. Each rule computes its own κ
//!   (`Rule::condition_number`; the table is in [`crate::rules::conditioning`]).
//!
//!   Distributed parameters are judged at the worst value they can take (the ends of a uniform or
//!   beta support, mean ± 5 std for a normal, clipped to the valid range).
//!
//! - **Cost** ([`estimate`], [`check_cost`]): grains, grain updates, peak memory and output size, in
//!   closed form (no loop over layers). The CLI refuses a run above [`MAX_SECONDS`],
//!   [`MAX_MEMORY_BYTES`] or [`MAX_OUTPUT_BYTES`] unless given `--force`.

use crate::coarse_graining::FieldSize;
pub use crate::rules::conditioning::CONDITION_MAX;
use crate::rules::{RuleError, RuleSpec};
use crate::scenario::{LatticeSpec, Symmetry, Valid};
use serde::Serialize;
use thiserror::Error;

/// Largest estimated run time without `--force`, seconds.
pub const MAX_SECONDS: f64 = 1800.0;
/// Largest estimated peak memory without `--force`.
pub const MAX_MEMORY_BYTES: f64 = 8.0 * (1u64 << 30) as f64;
/// Largest estimated size of the files written without `--force`.
pub const MAX_OUTPUT_BYTES: f64 = 2.0 * (1u64 << 30) as f64;
/// Fixed cost of one layer, in grain updates (row bookkeeping; matters for deep narrow slabs).
pub const LAYER_OVERHEAD: f64 = 40.0;
/// Grain updates per second assumed for the time estimate (one core, diagnostics included).
pub const ASSUMED_UPDATES_PER_SECOND: f64 = 5e7;

/// A run refused for its size.
#[derive(Debug, Error)]
pub enum LimitsError {
    /// The estimate exceeds a limit.
    #[error("run refused: {what} (estimated {grains:.3e} grains, {updates:.3e} grain updates ≈ {seconds:.0} s at {rate:.0e} updates/s, peak memory ≈ {memory}, output ≈ {output}); reduce lattice.layers or lattice.width (or the number of profiles), or pass --force to run it anyway")]
    TooLarge {
        /// Which limit, and by how much.
        what: String,
        /// Estimated grains.
        grains: f64,
        /// Estimated grain updates.
        updates: f64,
        /// Estimated seconds.
        seconds: f64,
        /// Assumed rate.
        rate: f64,
        /// Estimated peak memory, human readable.
        memory: String,
        /// Estimated output size, human readable.
        output: String,
    },
    /// The estimate exceeds the memory this machine has free (checked even with `--force`).
    #[error("run refused even with --force: estimated peak memory ≈ {needed} exceeds the memory available on this machine ≈ {available} (MemAvailable + SwapFree in /proc/meminfo); reduce lattice.layers or lattice.width, or the outputs it records")]
    BeyondMemory {
        /// Estimated peak memory, human readable.
        needed: String,
        /// Available memory, human readable.
        available: String,
    },
    /// A command that only computes the continuum predictions would need too much memory.
    #[error("{command} refused: it would hold ≈ {needed} (limit {limit}) for the {sites:.3e} base sites; reduce lattice.width or lattice.layers")]
    TheoryTooLarge {
        /// The command.
        command: &'static str,
        /// Estimated memory, human readable.
        needed: String,
        /// The limit, human readable.
        limit: String,
        /// Sites of the base.
        sites: f64,
    },
}

/// What a run will cost, estimated from the scenario alone.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct CostEstimate {
    /// Grains in the full domain.
    pub grains: f64,
    /// Grain updates the engine performs (fewer for weightless point-load responses).
    pub grain_updates: f64,
    /// Grains in the widest layer.
    pub widest_row: f64,
    /// Peak memory, bytes.
    pub memory_bytes: f64,
    /// Size of the files a run writes (result.json, the `.npy` tables and their CSV twins,
    /// field.vti, partial.json, the pictures), bytes.
    pub output_bytes: f64,
    /// Seconds at [`ASSUMED_UPDATES_PER_SECOND`], with [`LAYER_OVERHEAD`] per layer.
    pub seconds: f64,
}

/// Condition number of a rule's decomposition (see the module documentation; each rule computes
/// its own, [`crate::rules::Rule::condition_number`]).
pub fn condition_number(rule: &RuleSpec) -> f64 {
    rule.condition_number()
}

/// [`condition_number`] if it is at most [`CONDITION_MAX`], else the error that says which
/// parameters to change and their admissible interval.
pub fn check_conditioning(rule: &RuleSpec) -> Result<f64, RuleError> {
    rule.check_conditioning()
}

/// Fixed memory of the process before any scenario-sized buffer: the binary, the thread stacks,
/// the allocator's arenas (measured: 6-7 MiB peak RSS for a 10 × 10 slab).
pub const PROCESS_BYTES: f64 = 16.0 * (1u64 << 20) as f64;
/// Bytes held per recorded profile site of a propagation: five `f64` in the outcome, again in
/// the result document, the continuum comparison's columns.
pub const PROFILE_SITE_BYTES: f64 = 200.0;
/// Bytes per recorded profile site of an ensemble, per set of sums: four exact `i128`
/// accumulators (a set per worker thread, one for the total and one for a checkpoint).
pub const ENSEMBLE_SITE_BYTES: f64 = 4.0 * 16.0;
/// Bytes per recorded site of an ensemble while its sums are turned into text (each exact sum
/// becomes a `String` before partial.json or checkpoint.json is written).
pub const ENSEMBLE_TEXT_SITE_BYTES: f64 = 300.0;
/// Bytes held in memory per recorded site while small outputs are built as text (result.json's
/// inline lists, the CSV twins; for an ensemble partial.json's decimal sums).
pub const TEXT_SITE_BYTES: f64 = 240.0;
/// Extra bytes held per recorded site of an ensemble while partial.json and checkpoint.json are
/// built.
pub const TEXT_ENSEMBLE_SITE_BYTES: f64 = 240.0;
/// Most numbers the document's tables may hold together for result.json to hold them inline
/// too (a 400-layer poured wedge holds 18,300: a 485 kB result.json).
pub const INLINE_MAX_VALUES: usize = 25_000;
/// Most rows a table may have for its CSV twin to be written (the `.npy` file is always).
pub const CSV_MAX_ROWS: usize = 200_000;
/// Bytes of a number in result.json's inline lists (pretty JSON, 17 significant digits).
const INLINE_NUMBER_BYTES: f64 = 22.0;
/// Bytes of the fixed part of result.json (scenario, theory constants, summary blocks).
const RESULT_JSON_BYTES: f64 = 16.0 * 1024.0;
/// Bytes per row of a profile's CSV twin (six columns; measured 57 B on a 1000-wide slab).
const CSV_PROFILE_ROW_BYTES: f64 = 64.0;
/// Bytes per row of an ensemble profile's CSV twin (means and standard errors; measured 140 B).
const CSV_ENSEMBLE_ROW_BYTES: f64 = 150.0;
/// Bytes per recorded site in an ensemble's partial.json (exact sums as decimals; measured 118 B).
const PARTIAL_SITE_BYTES: f64 = 130.0;
/// Columns of a profile table (`.npy`): x, σzz, σxz and the forces; an ensemble's adds errors.
const PROFILE_COLUMNS: f64 = 6.0;
/// Columns of an ensemble's profile table.
const ENSEMBLE_PROFILE_COLUMNS: f64 = 8.0;
/// Bytes per site a base or profile picture draws (measured 7-24 B on slabs, ~100 B on wedges,
/// whose pictures add the theory and the binned curve), and per picture.
const PICTURE_SITE_BYTES: f64 = 40.0;
/// Bytes of a picture's frame, axes, legend and theory curves (measured 12 kB for a small
/// slab's base.svg, 60 kB for a wedge's coulomb.svg, 150 kB for a response heat map).
const PICTURE_BYTES: f64 = 20.0 * 1024.0;
/// Bytes per field bin in `.npy` (seven columns), field.vti (base64) and its CSV twin.
const FIELD_NPY_BIN_BYTES: f64 = 56.0;
/// Bytes per field bin in field.vti (measured 54 B).
const FIELD_VTI_BIN_BYTES: f64 = 60.0;
/// Bytes per row of field.csv (measured 80 B).
const FIELD_CSV_ROW_BYTES: f64 = 90.0;
/// Bytes per cell of the point response's heat map: `.npy` and its CSV twin (measured 8 + 8.3).
const HEATMAP_CELL_BYTES: f64 = 18.0;
/// Bytes per base site of a wedge's `theory_base_profile.npy` (four columns).
const THEORY_SITE_BYTES: f64 = 32.0;
/// Bytes per row of Trollope's row-force tables (`.npy`, two columns, and the CSV twin).
const ROW_FORCE_SITE_BYTES: f64 = 16.0 + 40.0;

/// Bytes of one table of `rows` rows and `columns` columns on disk: its `.npy` file and, while
/// it has at most [`CSV_MAX_ROWS`] rows, its CSV twin of `csv_row` bytes a row.
fn table_bytes(rows: f64, columns: f64, csv_row: f64) -> f64 {
    let csv = if rows <= CSV_MAX_ROWS as f64 {
        rows * csv_row
    } else {
        0.0
    };
    128.0 + rows * columns * 8.0 + csv
}

/// Bytes per field bin held: six `f64`.
pub const FIELD_BIN_BYTES: f64 = 48.0;
/// Grain updates a Gaussian field kernel costs per weight it books (per grain and tap).
pub const FIELD_TAP_UPDATES: f64 = 0.5;
/// Bytes per site of a point-load response's heat-map layers: the recorded profile (five `f64`)
/// and the σzz grid drawn from it (measured: ~ 60 bytes per site for a 20000 × 400 slab).
pub const HEATMAP_SITE_BYTES: f64 = 120.0;

/// Rows of a point-load response's heat map ([`crate::pictures::HEATMAP_LAYERS`]; not imported,
/// so that this module stays below the engine and the pictures).
pub const HEATMAP_ROWS: f64 = 200.0;

/// Estimate a valid scenario's cost in closed form: an upper bound of the peak memory of
/// `run` (with pictures, with every output option it asks for), of `theory` and of `validate`,
/// and of the run time at [`ASSUMED_UPDATES_PER_SECOND`].
///
/// An ensemble is estimated with every core as a worker thread (the default `--threads 0`).
pub fn estimate(sc: &Valid) -> CostEstimate {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    estimate_with_threads(sc, threads)
}

/// [`estimate`] for an ensemble run with `threads` workers.
pub fn estimate_with_threads(sc: &Valid, threads: usize) -> CostEstimate {
    let layers = sc.lattice.layers() as f64;
    let s = sc.shape().spacing;
    let half = sc.lattice.symmetry() == Symmetry::Half;
    // grains in layer n, as a function of n
    let row = |n: f64| -> f64 {
        match &sc.lattice {
            LatticeSpec::Slab { width, .. } => *width as f64,
            LatticeSpec::Wedge { surface_slope, .. } => 2.0 * surface_slope * n / s + 1.0,
        }
    };
    let grains = match &sc.lattice {
        LatticeSpec::Slab { width, .. } => *width as f64 * layers,
        LatticeSpec::Wedge { surface_slope, .. } => {
            surface_slope * layers * (layers - 1.0) / s + layers
        }
    };
    let share = if half { 0.5 } else { 1.0 };
    let noisy = sc.rule.is_noisy();
    let runs = if noisy { sc.samples as f64 } else { 1.0 };
    let workers = if noisy {
        (threads.max(1) as f64).min(runs)
    } else {
        1.0
    };
    let grain_updates = grains * share * runs;
    // every layer also costs a fixed overhead of about LAYER_OVERHEAD grain updates
    let mut work = grain_updates + LAYER_OVERHEAD * layers * runs;
    let widest_row = row(layers);
    // Engine, per worker: two buffers of two f64 arrays per part, the diagnostics scratch (four
    // per grain) and Trollope's row forces (one per grain).
    let engine = widest_row * share * 8.0 * (4.0 + 4.0 + 1.0) * workers;
    // Recorded profiles: the base, `output.profiles`, and the heat map's layers of a point-load
    // response (pictures). Ensembles hold exact sums per worker, for the total and a checkpoint.
    let mut sites = row(layers);
    let mut profile_rows = vec![row(layers)];
    for &p in &sc.output.profiles {
        sites += row(p as f64);
        profile_rows.push(row(p as f64));
    }
    let heat = if sc.is_point_response() {
        HEATMAP_ROWS.min(layers) * widest_row
    } else {
        0.0
    };
    let mut memory = engine + sites * PROFILE_SITE_BYTES + heat * HEATMAP_SITE_BYTES;
    // what is built as text in memory before it is written (CSV twins, inline lists)
    let mut text = sites.min(CSV_MAX_ROWS as f64 * profile_rows.len() as f64) * TEXT_SITE_BYTES;
    // On disk: one table per profile (.npy, the CSV twin while small), its pictures, an
    // ensemble's partial.json; result.json's inline lists while every table is small.
    let (columns, csv_row) = if noisy {
        (ENSEMBLE_PROFILE_COLUMNS, CSV_ENSEMBLE_ROW_BYTES)
    } else {
        (PROFILE_COLUMNS, CSV_PROFILE_ROW_BYTES)
    };
    // pictures: the base, the profiles if any, the Coulomb map with a field, the heat map
    let pictures = 1.0
        + f64::from(u8::from(!sc.output.profiles.is_empty()))
        + f64::from(u8::from(sc.output.field.is_some()))
        + f64::from(u8::from(heat > 0.0)) * 7.0;
    let mut output_bytes =
        RESULT_JSON_BYTES + pictures * PICTURE_BYTES + sites * PICTURE_SITE_BYTES;
    let mut numbers = 0.0;
    for &rows in &profile_rows {
        output_bytes += table_bytes(rows, columns, csv_row);
        numbers += rows * columns;
    }
    if noisy {
        memory += sites * (ENSEMBLE_SITE_BYTES * (workers + 2.0) + ENSEMBLE_TEXT_SITE_BYTES);
        text += sites * TEXT_ENSEMBLE_SITE_BYTES;
        output_bytes += sites * PARTIAL_SITE_BYTES;
    }
    if matches!(sc.lattice, LatticeSpec::Wedge { .. }) {
        output_bytes += row(layers) * THEORY_SITE_BYTES;
    }
    if heat > 0.0 {
        output_bytes += heat * HEATMAP_CELL_BYTES;
        numbers += heat;
    }
    // Trollope's row forces: x and r per grain of each requested layer, held and written.
    let row_sites: f64 = sc.output.row_forces.iter().map(|&n| row(n as f64)).sum();
    memory += row_sites * 16.0 * (workers + 2.0);
    output_bytes += row_sites * ROW_FORCE_SITE_BYTES;
    numbers += row_sites * 2.0;
    // Force histogram: counts per worker and in the total; a line of text per bin.
    if let Some(h) = &sc.output.force_histogram {
        memory += h.bins as f64 * 8.0 * (workers + 2.0);
        output_bytes += h.bins as f64 * 60.0;
    }
    // Coarse-grained field: its bins, one row of sums per worker, the Gaussian weight table,
    // and the Gaussian kernel's taps per grain; written as .npy, field.vti and the CSV twin.
    if let Some(f) = &sc.output.field {
        let fs = FieldSize::of(f, sc.lattice.layers(), sat(row(0.0)), sat(widest_row));
        memory += fs.bins * FIELD_BIN_BYTES * (workers + 1.0)
            + (fs.row_bins * 32.0 + fs.table * 8.0) * workers;
        output_bytes += table_bytes(fs.bins, 0.0, FIELD_CSV_ROW_BYTES)
            + fs.bins * (FIELD_NPY_BIN_BYTES + FIELD_VTI_BIN_BYTES);
        numbers += fs.bins * 7.0;
        // field.vti's base64 text and the `.npy` columns are built whole before they are
        // written (measured: 200 MB peak for 1e6 bins)
        text += fs.bins * (FIELD_NPY_BIN_BYTES + FIELD_VTI_BIN_BYTES);
        if fs.bins <= CSV_MAX_ROWS as f64 {
            text += fs.bins * FIELD_CSV_ROW_BYTES;
        }
        if fs.taps > 1.0 {
            work += grains * share * runs * fs.taps * FIELD_TAP_UPDATES;
        }
    }
    if numbers <= INLINE_MAX_VALUES as f64 {
        output_bytes += numbers * INLINE_NUMBER_BYTES;
    }
    // the small outputs' text is built in memory before it is written
    let memory_bytes = PROCESS_BYTES + memory + text;
    CostEstimate {
        grains,
        grain_updates,
        widest_row,
        memory_bytes,
        output_bytes,
        seconds: work / ASSUMED_UPDATES_PER_SECOND,
    }
}

/// `x` as a count (saturating; NaN as 0).
fn sat(x: f64) -> usize {
    if x >= usize::MAX as f64 {
        usize::MAX
    } else if x > 0.0 {
        x as usize
    } else {
        0
    }
}

/// `x > limit`, or `x` is NaN.
fn exceeds(x: f64, limit: f64) -> bool {
    x.is_nan() || x > limit
}

/// Refuse a run whose estimate exceeds a limit (the CLI skips this with `--force`).
pub fn check_cost(sc: &Valid) -> Result<CostEstimate, LimitsError> {
    let e = estimate(sc);
    let what = if exceeds(e.seconds, MAX_SECONDS) {
        format!(
            "the estimated run time ≈ {:.3e} s exceeds the limit {MAX_SECONDS} s",
            e.seconds
        )
    } else if exceeds(e.memory_bytes, MAX_MEMORY_BYTES) {
        format!(
            "peak memory ≈ {} exceeds the limit {}",
            bytes(e.memory_bytes),
            bytes(MAX_MEMORY_BYTES)
        )
    } else if exceeds(e.output_bytes, MAX_OUTPUT_BYTES) {
        format!(
            "output ≈ {} exceeds the limit {}",
            bytes(e.output_bytes),
            bytes(MAX_OUTPUT_BYTES)
        )
    } else {
        return Ok(e);
    };
    Err(LimitsError::TooLarge {
        what,
        grains: e.grains,
        updates: e.grain_updates,
        seconds: e.seconds,
        rate: ASSUMED_UPDATES_PER_SECOND,
        memory: bytes(e.memory_bytes),
        output: bytes(e.output_bytes),
    })
}

/// Memory this machine can give a process now: `MemAvailable + SwapFree` from /proc/meminfo, in
/// bytes. `None` where /proc/meminfo does not exist or does not say (then nothing is checked).
pub fn available_memory() -> Option<f64> {
    let text = read_capped(std::path::Path::new("/proc/meminfo"), 1 << 20).ok()?;
    let field = |name: &str| -> Option<f64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024.0)
    };
    Some(field("MemAvailable:")? + field("SwapFree:").unwrap_or(0.0))
}

/// Refuse a run whose estimated peak memory exceeds what the machine has available
/// ([`available_memory`]): the check a forced run still gets, so that `--force` never ends in an
/// allocation abort. `FORCELATTICE_MEMORY_AVAILABLE` (bytes) replaces the measured value (for
/// tests and for batch systems whose limit /proc does not show).
pub fn check_available(e: &CostEstimate) -> Result<(), LimitsError> {
    let available = std::env::var("FORCELATTICE_MEMORY_AVAILABLE")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .or_else(available_memory);
    match available {
        Some(a) if exceeds(e.memory_bytes, a) => Err(LimitsError::BeyondMemory {
            needed: bytes(e.memory_bytes),
            available: bytes(a),
        }),
        _ => Ok(()),
    }
}

/// Bytes `theory` holds for a scenario: the base sites' positions and every predicted profile
/// (about ten `f64` per site), and the pretty JSON printed (about 300 bytes per site).
pub fn theory_memory(sc: &Valid) -> (f64, f64) {
    let sites = estimate(sc).widest_row;
    (PROCESS_BYTES + sites * (10.0 * 8.0 + 300.0), sites)
}

/// Refuse `theory` on a base too wide to hold ([`theory_memory`] above [`MAX_MEMORY_BYTES`], or
/// above the memory available).
pub fn check_theory(sc: &Valid) -> Result<(), LimitsError> {
    let (m, sites) = theory_memory(sc);
    let limit = available_memory().map_or(MAX_MEMORY_BYTES, |a| a.min(MAX_MEMORY_BYTES));
    if exceeds(m, limit) {
        return Err(LimitsError::TheoryTooLarge {
            command: "theory",
            needed: bytes(m),
            limit: bytes(limit),
            sites,
        });
    }
    Ok(())
}

pub use crate::input::{bytes, read_capped, MAX_PARTIAL_BYTES, MAX_SCENARIO_BYTES};
