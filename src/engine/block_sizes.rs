//! What the engine holds of the blocked path (`blocked.rs`): the block sizes, the tiles' scratch
//! kept across blocks, and how long to wait after a block fell back. `step.rs` (the `Engine`) and
//! `blocked.rs` (which steps a block) both import this file; it imports neither.

use crate::rules::Block;

/// The sizes of the blocked path.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BlockSizes {
    /// Layers per block (at most).
    pub(crate) layers: usize,
    /// Columns per tile (targets of the block's last layer).
    pub(crate) tile: usize,
    /// Rows narrower than this run layer by layer (they fit in L2 anyway).
    pub(crate) min_width: usize,
}

impl Default for BlockSizes {
    fn default() -> Self {
        // 15 layers (an odd number) cut the memory traffic 15-fold; a tile of 8192 columns and its halo take
        // about 300 KB of the 2 MB L2 (measured: 4096 and 16384 are within a few per cent)
        BlockSizes {
            layers: 15,
            tile: 8192,
            min_width: 1 << 15,
        }
    }
}

#[cfg(test)]
thread_local! {
    /// Make every block fall back (tests of the undo path).
    pub(super) static FAIL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Layers run one by one after a block of `t` layers fell back, before the next block is tried
/// (a pulling stretch of layers then costs at most a quarter more; tests that make every block
/// fall back try again at the next layer).
pub(super) fn backoff(t: usize) -> usize {
    #[cfg(test)]
    if FAIL.with(|f| f.get()) {
        return 1;
    }
    4 * t
}

/// One tile's ping-pong rows and block scratch (kept across blocks by the engine).
pub(crate) struct TileScratch {
    /// The rows a tile reads (`fx`, `fz`).
    pub(super) a: [Vec<f64>; 2],
    /// The rows a tile writes (`fx`, `fz`).
    pub(super) b: [Vec<f64>; 2],
    /// The bulk loop's scratch block.
    pub(super) blk: Box<Block>,
}

impl TileScratch {
    /// Empty rows (they grow to the widest tile on first use).
    pub(super) fn new() -> TileScratch {
        TileScratch {
            a: [Vec::new(), Vec::new()],
            b: [Vec::new(), Vec::new()],
            blk: Box::new(Block::new()),
        }
    }
}
