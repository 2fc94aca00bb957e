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

/// Row buffers and kernels kept from one run for the next: an ensemble worker's realisations
/// reuse them instead of allocating and zero-filling fresh pages each time. A buffer taken back
/// is zeroed (`cur`) or marked as wholly stale (`next`: the bulk overwrites it without reading),
/// so a run from the pool gives the bits of a run from fresh buffers.
#[derive(Default)]
pub(crate) struct EnginePool {
    bufs: Vec<Buf>,
    rows: Vec<Vec<f64>>,
    kernels: Option<Box<dyn std::any::Any + Send>>,
}

impl EnginePool {
    /// A buffer of at least `cap` sites, logically zero: all zero (`zero`, for the forces read
    /// first) or all stale (the forces written first).
    pub(super) fn take(&mut self, cap: usize, zero: bool) -> Result<Buf, super::PropagationError> {
        let Some(mut b) = self.bufs.pop() else {
            return Buf::new(cap);
        };
        if b.fx.len() < cap {
            let grow = |v: &mut Vec<f64>| {
                v.try_reserve_exact(cap - v.len())
                    .map_err(|_| super::PropagationError::OutOfMemory {
                        what: "the engine's row buffers",
                        bytes: cap.saturating_mul(8),
                    })
                    .map(|()| v.resize(cap, 0.0))
            };
            grow(&mut b.fx)?;
            grow(&mut b.fz)?;
        }
        if zero {
            b.fx.fill(0.0);
            b.fz.fill(0.0);
            b.dirty = (0, 0);
            b.fx_zero = true;
        } else {
            // whatever it holds may be non-zero: the first `clear` makes it all stale (`fx_zero`
            // describes the contents, which do not change)
            b.dirty = (0, b.fx.len());
        }
        b.stale = (0, 0);
        Ok(b)
    }

    /// `n` zeros (Trollope's per-grain row forces).
    pub(super) fn take_row(&mut self, n: usize) -> Result<Vec<f64>, super::PropagationError> {
        match self.rows.pop() {
            Some(mut v) if v.len() >= n => {
                v.truncate(n);
                v.fill(0.0);
                Ok(v)
            }
            _ => zeroed(n),
        }
    }

    /// Keep a run's buffers.
    pub(super) fn put(&mut self, bufs: impl IntoIterator<Item = Buf>, rows: Vec<Vec<f64>>) {
        self.bufs.extend(bufs);
        self.rows.extend(rows);
    }

    /// The kernels a run of the same rule left (their per-grain arrays already allocated; every
    /// coefficient a kernel reads is drawn again in `Kernel::begin_layer`), if of type `K`.
    pub(super) fn take_kernels<K: crate::rules::Kernel>(&mut self) -> Option<[K; 2]> {
        self.kernels
            .take()
            .and_then(|b| b.downcast::<[K; 2]>().ok())
            .map(|b| *b)
    }

    /// Keep a run's kernels.
    pub(super) fn put_kernels<K: crate::rules::Kernel>(&mut self, k: [K; 2]) {
        self.kernels = Some(Box::new(k));
    }
}
