//! Tick positions and labels: 1-2-5 steps on linear axes, decades with minor ticks on
//! logarithmic ones, labels such as `10⁻³` written with Unicode superscripts.

/// A tick label: plain text or a power of ten.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Label {
    /// Written as is.
    Plain(String),
    /// `10^k`, written with Unicode superscripts.
    Pow10(i32),
}

impl Label {
    /// The label as text; powers of ten with Unicode superscripts (`10⁻³`).
    pub(crate) fn text(&self) -> String {
        match self {
            Label::Plain(s) => s.clone(),
            Label::Pow10(k) => {
                let sup: String = k
                    .to_string()
                    .chars()
                    .map(|c| match c {
                        '-' => '⁻',
                        '0' => '⁰',
                        '1' => '¹',
                        '2' => '²',
                        '3' => '³',
                        '4' => '⁴',
                        '5' => '⁵',
                        '6' => '⁶',
                        '7' => '⁷',
                        '8' => '⁸',
                        _ => '⁹',
                    })
                    .collect();
                format!("10{sup}")
            }
        }
    }

    /// Length of [`Label::text`] in characters (for layout).
    pub(crate) fn chars(&self) -> usize {
        match self {
            Label::Plain(s) => s.chars().count(),
            Label::Pow10(k) => 2 + k.to_string().len(),
        }
    }
}

/// A tick: its position (in data units) and its label, `None` for a minor tick.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    /// Position, data units.
    pub(crate) value: f64,
    /// Label of a major tick.
    pub(crate) label: Option<Label>,
}

/// The 1-2-5 step (times a power of ten) at or just above `raw`.
fn nice_step(raw: f64) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

/// A linear tick label with as many decimals as the step needs (scientific for very small
/// or large steps).
fn fmt_tick(v: f64, step: f64) -> String {
    let step_exp = step.log10().floor();
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    if !(1e-4..1e5).contains(&step) {
        if v == 0.0 {
            return "0".into();
        }
        let e = v.abs().log10().floor();
        let prec = (e - step_exp).clamp(0.0, 4.0) as usize;
        format!("{v:.prec$e}")
    } else {
        let decimals = (-step_exp).max(0.0) as usize;
        format!("{v:.decimals$}")
    }
}

/// Ticks at multiples of a 1-2-5 step, about `target` of them over `lo..=hi`.
pub(crate) fn linear_ticks(lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    let step = nice_step((hi - lo) / target.max(1) as f64);
    if !(step.is_finite() && step > 0.0) {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|i| {
            let v = i as f64 * step;
            Tick {
                value: v,
                label: Some(Label::Plain(fmt_tick(v, step))),
            }
        })
        .collect()
}

/// Ticks of a logarithmic axis over `lo..=hi`: labelled decades (at most about 8) with
/// minor ticks at 2..9, or 1-2-5 labels when the range spans less than two decades.
pub(crate) fn log_ticks(lo: f64, hi: f64) -> Vec<Tick> {
    let (a, b) = (lo.log10(), hi.log10());
    let kmin = (a - 1e-9).ceil() as i32;
    let kmax = (b + 1e-9).floor() as i32;
    let in_range = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let mut ticks = Vec::new();
    if kmax - kmin >= 1 {
        let count = (kmax - kmin + 1) as usize;
        let stride = count.div_ceil(8).max(1) as i32;
        for k in (kmin - 1)..=kmax {
            let v = 10f64.powi(k);
            if in_range(v) {
                let labelled = (k - kmin).rem_euclid(stride) == 0;
                ticks.push(Tick {
                    value: v,
                    label: labelled.then_some(Label::Pow10(k)),
                });
            }
            if b - a <= 12.0 {
                for m in 2..=9 {
                    let w = m as f64 * v;
                    if in_range(w) {
                        ticks.push(Tick {
                            value: w,
                            label: None,
                        });
                    }
                }
            }
        }
        return ticks;
    }
    // Less than two decades: label 1, 2, 5 × 10^k.
    for k in (kmin - 1)..=(kmax + 1) {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if in_range(v) {
                ticks.push(Tick {
                    value: v,
                    label: Some(Label::Plain(fmt_sig(v))),
                });
            }
        }
    }
    if ticks.len() < 3 {
        // Very narrow range: linear ticks placed on the log scale.
        ticks = linear_ticks(lo, hi, 4)
            .into_iter()
            .filter(|t| t.value > 0.0)
            .collect();
    }
    ticks
}

/// A value with up to four decimals, or three significant digits in scientific notation.
pub(crate) fn fmt_sig(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        let s = format!("{v:.2e}");
        // Trim trailing zeros of the mantissa.
        if let Some((m, e)) = s.split_once('e') {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            return format!("{m}e{e}");
        }
        s
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

/// Ticks of a linear or logarithmic axis.
pub(crate) fn axis_ticks(log: bool, lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    if log {
        log_ticks(lo, hi)
    } else {
        linear_ticks(lo, hi, target)
    }
}

/// The longest tick label, in characters (at least 1).
pub(crate) fn max_label_chars(ticks: &[Tick]) -> usize {
    ticks
        .iter()
        .filter_map(|t| t.label.as_ref().map(Label::chars))
        .max()
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_and_labels() {
        let t = linear_ticks(0.0, 1.0, 5);
        let labels: Vec<_> = t
            .iter()
            .map(|t| match &t.label {
                Some(Label::Plain(s)) => s.clone(),
                _ => String::new(),
            })
            .collect();
        assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let t = linear_ticks(-1e-6, 1e-6, 4);
        assert!(t.iter().any(|t| t.label == Some(Label::Plain("0".into()))));
        let t = linear_ticks(-0.5, 0.5, 4);
        assert!(t
            .iter()
            .all(|t| t.label != Some(Label::Plain("-0.0".into()))));
        let t = log_ticks(1e-3, 1e2);
        let majors: Vec<_> = t.iter().filter_map(|t| t.label.clone()).collect();
        assert_eq!(majors.first(), Some(&Label::Pow10(-3)));
        assert_eq!(majors.last(), Some(&Label::Pow10(2)));
        let t = log_ticks(3.0, 7.0);
        assert!(t.len() >= 3);
    }

    #[test]
    fn linear_ticks_sit_on_1_2_5_steps() {
        let t = linear_ticks(0.0, 7.3, 7);
        let values: Vec<f64> = t.iter().map(|t| t.value).collect();
        assert_eq!(values, [0.0, 2.0, 4.0, 6.0]);
        let labels: Vec<String> = t
            .iter()
            .filter_map(|t| t.label.as_ref().map(Label::text))
            .collect();
        assert_eq!(labels, ["0", "2", "4", "6"]);
        let labels: Vec<String> = linear_ticks(-0.35, 0.35, 6)
            .iter()
            .filter_map(|t| t.label.as_ref().map(Label::text))
            .collect();
        assert_eq!(labels, ["-0.2", "0.0", "0.2"]);
        assert_eq!(nice_step(0.3), 0.5);
        assert_eq!(nice_step(7.0), 10.0);
        assert!(linear_ticks(1.0, 1.0, 5).len() <= 1);
    }

    #[test]
    fn log_ticks_label_decades_with_minor_ticks_between() {
        let t = log_ticks(1.0, 100.0);
        assert_eq!(t.len(), 19, "1, 2..9, 10, 20..90, 100");
        let majors: Vec<String> = t
            .iter()
            .filter_map(|t| t.label.as_ref().map(Label::text))
            .collect();
        assert_eq!(majors, ["10⁰", "10¹", "10²"]);
        assert_eq!(t[1].value, 2.0);
        assert!(t[1].label.is_none());
        // Twenty decades: every third labelled, no minor ticks.
        let t = log_ticks(1e-10, 1e10);
        assert_eq!(t.len(), 21);
        assert_eq!(t.iter().filter(|t| t.label.is_some()).count(), 7);
        assert_eq!(Label::Pow10(-12).text(), "10⁻¹²");
        assert_eq!(Label::Pow10(-12).chars(), 5);
        assert_eq!(max_label_chars(&log_ticks(1e-12, 1.0)), 5);
    }

    #[test]
    fn value_labels() {
        assert_eq!(fmt_sig(0.25), "0.25");
        assert_eq!(fmt_sig(1000.0), "1000");
        assert_eq!(fmt_sig(1.5e-5), "1.5e-5");
        assert_eq!(fmt_sig(2e6), "2e6");
        assert_eq!(fmt_tick(0.1 + 0.2, 0.1), "0.3");
        assert_eq!(fmt_tick(1e-12, 1.0), "0");
    }
}
