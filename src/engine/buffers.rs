//! The double buffers of the engine: the incident forces of one part's row, struct-of-arrays,
//! with deferred clearing (the bulk loop overwrites stale sites without reading them).

use crate::rules::Force;

/// One buffer of incident forces for a part's row.
///
/// Clearing is deferred: [`Buf::clear`] only marks the old values *stale*. The bulk loop then
/// writes its interior targets without reading them (saving a zeroing pass and a read per site),
/// and everything else is zeroed on demand: [`Buf::settle_except`] before a part's bulk, and any
/// single deposit that lands on a stale site zeroes the whole stale range first. Invariant: every
/// site outside `stale` holds its true value (zero or accumulated forces), and no buffer is stale
/// once every part of the layer has been stepped.
#[derive(Clone, Debug, Default)]
pub(super) struct Buf {
    pub(super) fx: Vec<f64>,
    pub(super) fz: Vec<f64>,
    /// Local index range that may hold non-zero values.
    pub(super) dirty: (usize, usize),
    /// Local index range holding values of an earlier layer, to be treated as zero.
    pub(super) stale: (usize, usize),
    /// Every `fx` is +0 (rules without horizontal forces keep it so; the bulk then need not
    /// zero the `fx` of the stale sites it overwrites).
    pub(super) fx_zero: bool,
}

impl Buf {
    /// A zeroed buffer of `cap` sites; a failed allocation is an error
    /// ([`super::PropagationError::OutOfMemory`]), not an abort.
    pub(super) fn new(cap: usize) -> Result<Buf, super::PropagationError> {
        Ok(Buf {
            fx: zeroed(cap)?,
            fz: zeroed(cap)?,
            dirty: (0, 0),
            stale: (0, 0),
            fx_zero: true,
        })
    }
    /// Make the buffer logically zero (its old values become stale).
    pub(super) fn clear(&mut self) {
        self.settle();
        self.stale = self.dirty;
        self.dirty = (0, 0);
    }
    pub(super) fn zero(&mut self, a: usize, b: usize) {
        if a < b {
            self.fx[a..b].fill(0.0);
            self.fz[a..b].fill(0.0);
        }
    }
    /// Zero every stale site outside `[a, b)`; the stale range shrinks to its part inside.
    pub(super) fn settle_except(&mut self, a: usize, b: usize) {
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
    pub(super) fn settle(&mut self) {
        self.settle_except(0, 0);
    }
    /// Set site `i` (which must not be stale) to `f`.
    pub(super) fn set(&mut self, i: usize, f: Force) {
        debug_assert!(i < self.stale.0 || i >= self.stale.1);
        if f[0].to_bits() != 0 {
            self.fx_zero = false;
        }
        self.fx[i] = f[0];
        self.fz[i] = f[1];
    }
    #[inline]
    pub(super) fn mark(&mut self, a: usize, b: usize) {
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
    pub(super) fn add(&mut self, i: usize, f: Force) {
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

/// `vec![0.0; n]`, with a failed allocation reported as an error naming its size.
pub(super) fn zeroed(n: usize) -> Result<Vec<f64>, super::PropagationError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| super::PropagationError::OutOfMemory {
            what: "the engine's row buffers",
            bytes: n.saturating_mul(8),
        })?;
    v.resize(n, 0.0);
    Ok(v)
}
