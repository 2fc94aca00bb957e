//! The sites of one layer of a part: an index range, and whether its first site is a shared
//! centre grain.

/// Index range `[lo, hi)` of a part's sites in one layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Row {
    /// First lattice index.
    pub lo: i64,
    /// One past the last lattice index.
    pub hi: i64,
    /// Whether site `lo` sits exactly on the centreline (a shared centre grain).
    pub centre: bool,
}

impl Row {
    /// Number of sites.
    pub fn len(&self) -> usize {
        (self.hi - self.lo).max(0) as usize
    }
    /// True when the row has no site.
    pub fn is_empty(&self) -> bool {
        self.hi <= self.lo
    }
}
