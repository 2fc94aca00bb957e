//! An explicit adaptive Runge–Kutta integrator for small non-stiff systems of ordinary
//! differential equations: Dormand–Prince 5(4) (Dormand & Prince, J. Comput. Appl. Math. 6, 19,
//! 1980; the coefficients and the step-size control of Hairer, Nørsett & Wanner, *Solving
//! Ordinary Differential Equations I*, §II.4–5), with local extrapolation (the 5th-order
//! solution is propagated), a mixed absolute/relative error norm and a bounded number of steps.
//!
//! The state is a fixed-size array `[f64; N]`, so a call allocates nothing. [`integrate`] runs
//! from `t0` to `t1` (either direction) and lands exactly on `t1`; [`integrate_through`] stops
//! exactly at each of a list of ordered points.

/// Why [`integrate`] gave no value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum OdeError {
    /// The right-hand side or the state became NaN or infinite.
    #[error("the ODE's right-hand side is not finite at t = {t:e}")]
    NotFinite {
        /// Where it happened.
        t: f64,
    },
    /// The step size fell below the resolution of `t` (a singularity in the interval).
    #[error("the ODE's step size underflowed at t = {t:e} (a singularity of the system?)")]
    StepUnderflow {
        /// Where it happened.
        t: f64,
    },
    /// More than [`Tolerance::max_steps`] steps (accepted and rejected).
    #[error("the ODE needed more than {max_steps} steps (stopped at t = {t:e})")]
    TooManySteps {
        /// The bound.
        max_steps: usize,
        /// Where it stopped.
        t: f64,
    },
    /// A bound of the interval or a tolerance is not finite (or a tolerance not positive), or
    /// the points of [`integrate_through`] are not ordered in the direction of integration.
    #[error("bad ODE interval, tolerance or output points ({what})")]
    BadInput {
        /// Which input.
        what: &'static str,
    },
}

/// Error control of [`integrate`]: a step is accepted when its local error estimate `e_i`
/// satisfies `sqrt(mean_i (e_i / (atol + rtol max(|y_i|, |y_i'|)))²) ≤ 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Absolute tolerance per component.
    pub atol: f64,
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Most steps (accepted plus rejected) of one call.
    pub max_steps: usize,
}

impl Tolerance {
    /// `atol = rtol = tol`, at most 10⁶ steps.
    pub fn new(tol: f64) -> Self {
        Tolerance {
            atol: tol,
            rtol: tol,
            max_steps: 1_000_000,
        }
    }
}

/// Counters of one integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
}

// Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// 5th-order weights (also the last row of the tableau: first same as last).
const B: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
/// Differences between the 5th- and 4th-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

fn combine<const N: usize>(y: &[f64; N], h: f64, ks: &[[f64; N]], a: &[f64]) -> [f64; N] {
    let mut out = *y;
    for (k, &ai) in ks.iter().zip(a) {
        if ai != 0.0 {
            for (o, &kj) in out.iter_mut().zip(k) {
                *o += h * ai * kj;
            }
        }
    }
    out
}

fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Integrates `y' = f(t, y)` from `(t0, y0)` to `t1` (`t1 < t0` integrates backwards) and
/// returns `y(t1)` with the step counters. The first step is chosen from the size of `f` at
/// `t0`; the step grows or shrinks by the usual factor `0.9 (1/err)^(1/5)`, clamped to
/// `[0.2, 5]`.
pub fn integrate<const N: usize, F>(
    mut f: F,
    t0: f64,
    y0: [f64; N],
    t1: f64,
    tol: Tolerance,
) -> Result<([f64; N], Stats), OdeError>
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    if !(t0.is_finite() && t1.is_finite()) {
        return Err(OdeError::BadInput { what: "interval" });
    }
    if !(tol.atol.is_finite() && tol.rtol.is_finite() && tol.atol > 0.0 && tol.rtol >= 0.0) {
        return Err(OdeError::BadInput { what: "tolerance" });
    }
    if !all_finite(&y0) {
        return Err(OdeError::NotFinite { t: t0 });
    }
    let mut stats = Stats::default();
    if t1 == t0 {
        return Ok((y0, stats));
    }
    let dir = (t1 - t0).signum();
    let span = (t1 - t0).abs();
    let mut t = t0;
    let mut y = y0;
    let mut k1 = f(t, &y);
    if !all_finite(&k1) {
        return Err(OdeError::NotFinite { t });
    }
    let scale = |y: &[f64; N], i: usize| tol.atol + tol.rtol * y[i].abs();
    // Initial step (Hairer's heuristic, simplified): h = 0.01 |y|/|f|, at most the span.
    let (mut ny, mut nf) = (0.0f64, 0.0f64);
    for i in 0..N {
        let s = scale(&y, i);
        ny += (y[i] / s).powi(2);
        nf += (k1[i] / s).powi(2);
    }
    let mut h = if ny < 1e-10 || nf < 1e-10 {
        1e-6 * span.max(1e-6)
    } else {
        0.01 * (ny / nf).sqrt()
    }
    .min(span);
    loop {
        let remaining = (t1 - t).abs();
        if remaining <= 0.0 {
            return Ok((y, stats));
        }
        if stats.accepted + stats.rejected >= tol.max_steps {
            return Err(OdeError::TooManySteps {
                max_steps: tol.max_steps,
                t,
            });
        }
        let last = h >= remaining;
        let step = if last { remaining } else { h };
        if step <= 4.0 * f64::EPSILON * t.abs().max(span) {
            if last {
                // A remainder below the resolution of t: finish with one Euler step.
                let hs = dir * step;
                for (yi, ki) in y.iter_mut().zip(&k1) {
                    *yi += hs * ki;
                }
                return Ok((y, stats));
            }
            return Err(OdeError::StepUnderflow { t });
        }
        let hs = dir * step;
        let mut ks = [[0.0; N]; 7];
        ks[0] = k1;
        let rows: [&[f64]; 5] = [&A2, &A3, &A4, &A5, &A6];
        for (s, a) in rows.iter().enumerate() {
            let ys = combine(&y, hs, &ks[..=s], a);
            ks[s + 1] = f(t + C[s + 1] * hs, &ys);
        }
        let y5 = combine(&y, hs, &ks[..6], &B[..6]);
        ks[6] = f(t + hs, &y5);
        let mut err = 0.0;
        for i in 0..N {
            let e: f64 = hs * (0..7).map(|s| E[s] * ks[s][i]).sum::<f64>();
            let sc = tol.atol + tol.rtol * y[i].abs().max(y5[i].abs());
            err += (e / sc).powi(2);
        }
        let err = (err / N as f64).sqrt();
        if !err.is_finite() || !all_finite(&y5) || !all_finite(&ks[6]) {
            // Retry with a much smaller step; a persistent non-finite value ends in underflow.
            stats.rejected += 1;
            if step <= 1e-300 {
                return Err(OdeError::NotFinite { t });
            }
            h = 0.1 * step;
            continue;
        }
        if err <= 1.0 {
            stats.accepted += 1;
            t = if last { t1 } else { t + hs };
            y = y5;
            k1 = ks[6];
            let fac = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            h = step * fac;
            if last {
                return Ok((y, stats));
            }
        } else {
            stats.rejected += 1;
            h = step * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
        }
    }
}

/// Integrates `y' = f(t, y)` from `(t0, y0)` through the points `ts` (ordered in the direction
/// of integration, none before `t0`), stopping exactly at each: returns `y(ts[i])` for each `i`
/// and the summed step counters.
pub fn integrate_through<const N: usize, F>(
    mut f: F,
    t0: f64,
    y0: [f64; N],
    ts: &[f64],
    tol: Tolerance,
) -> Result<(Vec<[f64; N]>, Stats), OdeError>
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
{
    let dir = match ts.last() {
        Some(&last) => (last - t0).signum(),
        None => return Ok((Vec::new(), Stats::default())),
    };
    let mut out = Vec::with_capacity(ts.len());
    let mut stats = Stats::default();
    let (mut t, mut y) = (t0, y0);
    for &tn in ts {
        if !tn.is_finite() || (tn - t) * dir < 0.0 {
            return Err(OdeError::BadInput {
                what: "output points",
            });
        }
        let (yn, s) = integrate(&mut f, t, y, tn, tol)?;
        stats.accepted += s.accepted;
        stats.rejected += s.rejected;
        out.push(yn);
        (t, y) = (tn, yn);
    }
    Ok((out, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::assert_rel;

    #[test]
    fn exponential_decay_and_growth_to_tolerance() {
        for (k, t1) in [(-1.0, 5.0), (2.0, 3.0), (-3.0, -2.0)] {
            let (y, st) = integrate(
                |_, y: &[f64; 1]| [k * y[0]],
                0.0,
                [1.0],
                t1,
                Tolerance::new(1e-12),
            )
            .unwrap();
            assert_rel(y[0], (k * t1).exp(), 1e-10);
            assert!(st.accepted > 10);
        }
    }

    #[test]
    fn harmonic_oscillator_over_ten_periods() {
        let tau = 2.0 * std::f64::consts::PI;
        let f = |_: f64, y: &[f64; 2]| [y[1], -y[0]];
        let (y, _) =
            integrate(f, 0.0, [0.0, 1.0], 10.0 * tau + 0.3, Tolerance::new(1e-13)).unwrap();
        assert!((y[0] - 0.3f64.sin()).abs() < 1e-10, "{}", y[0]);
        assert!((y[1] - 0.3f64.cos()).abs() < 1e-10, "{}", y[1]);
    }

    #[test]
    fn global_error_falls_with_the_tolerance_at_fifth_order_rate() {
        // y' = y cos t, y = exp(sin t): error ∝ tol roughly (tolerance proportionality).
        let f = |t: f64, y: &[f64; 1]| [y[0] * t.cos()];
        let exact = 4.0f64.sin().exp();
        let err = |tol: f64| {
            let (y, st) = integrate(f, 0.0, [1.0], 4.0, Tolerance::new(tol)).unwrap();
            ((y[0] - exact).abs(), st.accepted)
        };
        let (e6, n6) = err(1e-6);
        let (e11, n11) = err(1e-11);
        assert!(e6 < 1e-5 && e11 < 1e-10, "{e6} {e11}");
        assert!(e11 < e6 * 1e-3);
        // Fifth order: 1e5 in accuracy costs about 1e5^(1/5) = 10 times the steps.
        let ratio = n11 as f64 / n6 as f64;
        assert!((5.0..20.0).contains(&ratio), "steps {n6} -> {n11}");
    }

    #[test]
    fn polynomial_of_degree_four_is_integrated_exactly() {
        // y' = 5 t⁴: every 5th-order step is exact, whatever its size.
        let (y, _) = integrate(
            |t, _: &[f64; 1]| [5.0 * t.powi(4)],
            1.0,
            [1.0],
            2.0,
            Tolerance::new(1e-3),
        )
        .unwrap();
        assert_rel(y[0], 32.0, 1e-14);
    }

    #[test]
    fn stops_exactly_at_each_point_in_either_direction() {
        let ts = [0.5, 1.0, 1.0, 2.5, 4.0];
        let (ys, _) = integrate_through(
            |_, y: &[f64; 1]| [-y[0]],
            0.0,
            [1.0],
            &ts,
            Tolerance::new(1e-12),
        )
        .unwrap();
        for (t, y) in ts.iter().zip(&ys) {
            assert_rel(y[0], (-t).exp(), 1e-10);
        }
        let back = [-0.5, -1.0];
        let (ys, _) = integrate_through(
            |_, y: &[f64; 1]| [-y[0]],
            0.0,
            [1.0],
            &back,
            Tolerance::new(1e-12),
        )
        .unwrap();
        assert_rel(ys[1][0], 1.0f64.exp(), 1e-10);
        assert!(matches!(
            integrate_through(
                |_, y: &[f64; 1]| [-y[0]],
                0.0,
                [1.0],
                &[1.0, 0.5],
                Tolerance::new(1e-9)
            ),
            Err(OdeError::BadInput { .. })
        ));
    }

    #[test]
    fn singularities_and_bad_input_are_errors() {
        // y' = y², y(0) = 1 blows up at t = 1.
        let r = integrate(
            |_, y: &[f64; 1]| [y[0] * y[0]],
            0.0,
            [1.0],
            2.0,
            Tolerance::new(1e-10),
        );
        assert!(r.is_err(), "{r:?}");
        let nan = integrate(
            |_, _: &[f64; 1]| [f64::NAN],
            0.0,
            [1.0],
            1.0,
            Tolerance::new(1e-10),
        );
        assert!(matches!(nan, Err(OdeError::NotFinite { .. })));
        let bad = integrate(
            |_, y: &[f64; 1]| [y[0]],
            0.0,
            [1.0],
            f64::INFINITY,
            Tolerance::new(1e-10),
        );
        assert!(matches!(bad, Err(OdeError::BadInput { .. })));
        let few = Tolerance {
            max_steps: 3,
            ..Tolerance::new(1e-12)
        };
        let capped = integrate(|t, _: &[f64; 1]| [t.cos()], 0.0, [0.0], 100.0, few);
        assert!(matches!(capped, Err(OdeError::TooManySteps { .. })));
    }
}
