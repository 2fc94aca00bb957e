//! Memory and work bounds: base-only runs hold O(width) memory whatever the depth, and a
//! point-load response does O(depth²) grain updates (its light cone), not O(width × depth).

mod common;
use common::*;
use serde_json::json;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The system allocator, counting live and peak bytes.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// Tests measuring the peak run one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Peak bytes allocated (above what was live before) while `f` runs.
fn peak_during(f: impl FnOnce()) -> usize {
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    f();
    PEAK.load(Ordering::Relaxed) - before
}

#[test]
fn base_only_memory_does_not_grow_with_depth() {
    let _g = SERIAL.lock().unwrap();
    for rule in rules() {
        let walls = rule["kind"] == "trollope" || rule["kind"] == "trollope_rectified";
        let sides = if walls { "walls" } else { "periodic" };
        let mut peaks = Vec::new();
        // both depths sample the internal field at its full 32 layers (a run of fewer than
        // 2048 layers samples fewer: one in 64), so only the row buffers could grow
        for layers in [2048, 4096] {
            peaks.push(peak_during(|| {
                run(
                    json!({"kind": "slab", "width": 20000, "layers": layers, "sides": sides}),
                    rule.clone(),
                    json!({"grain_weight": 1.0}),
                );
            }));
        }
        // a few row buffers and the base profile: tens of bytes per grain of one row
        let per_grain = peaks[1] as f64 / 20000.0;
        assert!(
            peaks[1] as f64 <= 1.05 * peaks[0] as f64 + 4096.0,
            "{rule}: peak {} bytes at 4096 layers vs {} at 2048",
            peaks[1],
            peaks[0]
        );
        assert!(
            per_grain < 200.0,
            "{rule}: {per_grain} bytes per grain of a row"
        );
    }
}

#[test]
fn point_load_response_work_stays_in_the_light_cone() {
    let _g = SERIAL.lock().unwrap();
    for rule in all_rules() {
        if rule["kind"] == "trollope" {
            continue; // Trollope's row force runs the whole row (see `window`)
        }
        let depth = 300usize;
        let mut updates = Vec::new();
        for width in [1_000_001usize, 10_001] {
            let o = run(
                json!({"kind": "slab", "width": width, "layers": depth, "sides": "periodic"}),
                rule.clone(),
                json!({"grain_weight": 0.0, "point_loads": [{"x": 0.0, "layer": 0, "fz": 1.0}]}),
            );
            // the cone widens by at most one site on each side per layer
            let bound = ((2 * depth + 3) * depth) as u64;
            assert!(
                o.grain_updates <= bound,
                "{rule}: {} grain updates, light cone bound {bound} (width × depth = {})",
                o.grain_updates,
                width * depth
            );
            // and at least one site per layer more on one side (a two-neighbour cone): the cost is
            // quadratic in the depth
            let lower = (depth * (depth + 1) / 2) as u64;
            assert!(
                o.grain_updates >= lower,
                "{rule}: {} grain updates, below {lower}",
                o.grain_updates
            );
            updates.push(o.grain_updates);
        }
        // a cone narrower than both rows: the work does not depend on the width at all
        assert_eq!(
            updates[0], updates[1],
            "{rule}: grain updates depend on the width"
        );
    }
}

/// Every deterministic rule of `all_rules`, plus the rectified Trollope rule.
fn rules() -> Vec<serde_json::Value> {
    let mut v = all_rules();
    v.push(json!({"kind": "trollope_rectified", "theta_deg": 30, "k": 0.4}));
    v
}
