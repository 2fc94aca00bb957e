//! Fuzz the scenario parser, the `--set` overrides and the validator: any bytes, no panic.
//! Scenarios that validate and are tiny are also run, and must conserve their load.
#![no_main]

use forcelattice::limits::estimate;
use forcelattice::engine::propagate;
use forcelattice::scenario::{apply_override, Scenario};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // The first line may be an override, the rest a scenario.
    let (first, rest) = text.split_once('\n').unwrap_or(("", text));
    let mut value: serde_json::Value = match serde_json::from_str(rest) {
        Ok(v) => v,
        Err(_) => {
            let _ = Scenario::from_json_str(text);
            return;
        }
    };
    if first.contains('=') {
        let _ = apply_override(&mut value, first);
    }
    let Ok(sc) = Scenario::from_value(value, "fuzz") else {
        return;
    };
    let Ok(sc) = sc.validate() else {
        return;
    };
    if estimate(&sc).grain_updates > 20_000.0 {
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
