//! Fuzz the whole pipeline on any bytes: strict parse → `--set` override → validate →
//! preflight (point loads, field size, cost) → estimate → a tiny run in memory
//! (`forcelattice::app::probe::probe`). No input may panic, abort or hang. Tiny deterministic
//! scenarios are also propagated directly and must conserve their load.
#![no_main]

use forcelattice::app::probe::{probe, PROBE_MAX_UPDATES};
use forcelattice::engine::propagate;
use forcelattice::limits::estimate_with_threads;
use forcelattice::scenario::{apply_override, strict, Scenario};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = probe(data);
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (first, rest) = text.split_once('\n').unwrap_or(("", text));
    let Ok(mut value) = strict::parse(rest) else {
        return;
    };
    if first.contains('=') {
        let _ = apply_override(&mut value, first);
    }
    let Ok(sc) = Scenario::from_value(value, "fuzz").and_then(Scenario::validate) else {
        return;
    };
    if sc.rule.is_noisy() || estimate_with_threads(&sc, 1).grain_updates > PROBE_MAX_UPDATES {
        return;
    }
    if let Ok(o) = propagate(&sc) {
        // every force finite, and the load conserved relative to the loads' size
        assert!(o
            .base
            .force_z
            .iter()
            .chain(&o.base.force_x)
            .all(|f| f.is_finite()));
        let b = o.base.total();
        let (mut fx, mut fz) = (b[0], b[1]);
        if let Some(w) = &o.walls {
            fx += w.left.fx + w.right.fx;
            fz += w.left.fz + w.right.fz;
        }
        let size: f64 = sc
            .load
            .point_loads
            .iter()
            .map(|p| p.fx.abs() + p.fz.abs())
            .sum::<f64>()
            + o.grains * (sc.load.grain_weight.abs() + sc.load.overload.abs());
        let residual = (fx - o.total_load.fx).hypot(fz - o.total_load.fz);
        assert!(
            residual <= 1e-12 * size.max(f64::MIN_POSITIVE),
            "residual {residual:e}"
        );
    }
});
