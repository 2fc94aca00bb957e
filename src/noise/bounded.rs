//! Bounded rejection: every redraw loop of the samplers stops after [`MAX_DRAWS`] tries, and a law
//! whose draws would be rejected too often is refused when its sampler is built, by a probe of
//! [`PROBE_DRAWS`] draws from a fixed generator ([`probe_acceptance`]).
//!
//! The two together make the bound unreachable in practice: a sampler that passed the probe accepts
//! a fraction of at least about [`super::MIN_ACCEPTANCE`] of its draws, so the chance that one
//! sample needs more than `MAX_DRAWS` tries is below (1 − 10⁻³)^(2²⁰) ≈ 10⁻⁴⁵⁵. Should it happen,
//! the sample is the last draw moved to the nearest admissible value, so the loop ends whatever the
//! law.

use super::ValidRange;
use crate::rng::stream;

/// Most draws one sample may take before the loop stops.
pub const MAX_DRAWS: u32 = 1 << 20;

/// Draws of the acceptance probe made when a sampler is built.
pub const PROBE_DRAWS: u32 = 4096;

/// Fewest accepted probe draws a law needs (16 of 4096: an observed acceptance of 0.4 %, so a
/// law refused by it accepts well under 1 % of its draws).
pub const PROBE_MIN_ACCEPTED: u32 = 16;

/// Seed of the probe's generator (fixed: the verdict on a law is the same on every run).
const PROBE_SEED: u64 = 0x005E_ED0F_0BE5;

/// Closed acceptance bounds; `needed` is false when no draw can fall outside.
#[derive(Debug, Clone, Copy)]
pub(super) struct Accept {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) needed: bool,
}

impl Accept {
    /// Acceptance for a law with support `[a, b]` inside the closure of
    /// `range`: a check is needed only where the support touches an open end.
    pub(super) fn new(range: ValidRange, a: f64, b: f64) -> Accept {
        let (lo, hi) = range.closed_bounds();
        Accept {
            lo,
            hi,
            needed: (range.lo_open() && a <= range.lo()) || (range.hi_open() && b >= range.hi()),
        }
    }
    #[inline(always)]
    pub(super) fn ok(&self, x: f64) -> bool {
        x >= self.lo && x <= self.hi
    }
    /// The admissible value nearest `x` (the lower bound for NaN): the last resort of a bounded
    /// rejection loop ([`draw_accepted`]).
    pub(super) fn nearest(&self, x: f64) -> f64 {
        if x.is_nan() {
            self.lo.max(-f64::MAX)
        } else {
            x.clamp(self.lo.max(-f64::MAX), self.hi.min(f64::MAX))
        }
    }
}

/// Draws from `draw` until `accept` holds, at most [`MAX_DRAWS`] times (a plain draw when no check
/// is needed).
#[inline(always)]
pub(super) fn draw_accepted(accept: Accept, mut draw: impl FnMut() -> f64) -> f64 {
    let mut x = draw();
    let mut tries = 1;
    while !accept.ok(x) {
        if tries >= MAX_DRAWS {
            return accept.nearest(x);
        }
        x = draw();
        tries += 1;
    }
    x
}

/// How many of [`PROBE_DRAWS`] draws of `draw` (fed by a fixed generator) `ok` accepts.
pub(super) fn probe_acceptance(
    mut draw: impl FnMut(&mut crate::rng::LatticeRng) -> f64,
    ok: impl Fn(f64) -> bool,
) -> u32 {
    let mut rng = stream(PROBE_SEED, 0);
    (0..PROBE_DRAWS).filter(|_| ok(draw(&mut rng))).count() as u32
}
