//! Progress of ensemble runs on stderr: a bar on a terminal (indicatif), plain lines in a log.
//!
//! On a terminal the bar shows the percentage, realisations done, elapsed time, ETA and the
//! rate with three significant digits, and fits the terminal's width (the bar takes what the
//! text leaves; the text alone fits 80 columns for any run). Off a terminal (a Slurm log, a
//! pipe) a plain line is printed every `--progress-every` seconds (and once at the end):
//! `progress: 45.0% (900/2000 realisations), elapsed 12s, ETA 15s, 75.0 realisations/s`.

use crate::ensemble::Progress;
use std::cell::{Cell, OnceCell, RefCell};
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Widest the text beside the bar can be (columns); the bar gets at least 80 minus this.
pub const INFO_MAX_COLUMNS: usize = 62;

/// `v` with three significant digits, with a k/M/G/T suffix from 1000 on, in exponent form
/// below 0.01: `0.0123`, `1.23`, `45.7`, `999`, `1.00k`, `45.7M`.
pub fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return "?".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    // round to three significant digits first, so 999.6 becomes 1.00k, not 1000
    let e = a.log10().floor() as i32;
    let scale = 10f64.powi(e - 2);
    let r = (a / scale).round() * scale;
    let e = r.log10().floor() as i32;
    let sign = if v < 0.0 { "-" } else { "" };
    if e < -2 {
        return format!("{v:.2e}");
    }
    let (k, suffix) = match e {
        i32::MIN..=2 => (0, ""),
        3..=5 => (3, "k"),
        6..=8 => (6, "M"),
        9..=11 => (9, "G"),
        _ if e <= 14 => (12, "T"),
        _ => return format!("{v:.2e}"),
    };
    let m = r / 10f64.powi(k);
    let decimals = (2 - (e - k)).max(0) as usize;
    format!("{sign}{m:.decimals$}{suffix}")
}

/// A duration in at most two units: `0s`, `59s`, `3m05s`, `2h07m`, `3d04h`; `>999d` beyond.
pub fn short_duration(d: Duration) -> String {
    let s = d.as_secs();
    let (m, h, days) = (s / 60, s / 3600, s / 86400);
    if s < 60 {
        format!("{s}s")
    } else if s < 3600 {
        format!("{m}m{:02}s", s % 60)
    } else if s < 86400 {
        format!("{h}h{:02}m", m % 60)
    } else if days <= 999 {
        format!("{days}d{:02}h", h % 24)
    } else {
        ">999d".into()
    }
}

/// How far a run has come: `done` of `total` realisations after `elapsed`, of which
/// `resumed` were done before this process started (they do not count towards the rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Realisations done (including the resumed ones).
    pub done: u64,
    /// Realisations of the run.
    pub total: u64,
    /// Realisations already done when this process started (a resume).
    pub resumed: u64,
    /// Time since this process started the run.
    pub elapsed: Duration,
}

impl Snapshot {
    /// Percent done (100 for an empty run).
    pub fn percent(&self) -> f64 {
        if self.total == 0 {
            return 100.0;
        }
        100.0 * self.done.min(self.total) as f64 / self.total as f64
    }

    /// Realisations per second in this process; `None` before any progress.
    pub fn rate(&self) -> Option<f64> {
        let n = self.done.saturating_sub(self.resumed);
        let t = self.elapsed.as_secs_f64();
        (n > 0 && t > 0.0).then(|| n as f64 / t)
    }

    /// Time left at the current rate (`?` before any progress, `0s` when done).
    pub fn eta(&self) -> String {
        let left = self.total.saturating_sub(self.done);
        if left == 0 {
            return short_duration(Duration::ZERO);
        }
        match self.rate() {
            Some(r) => match Duration::try_from_secs_f64(left as f64 / r) {
                Ok(d) => short_duration(d),
                Err(_) => ">999d".into(),
            },
            None => "?".into(),
        }
    }

    /// The rate as `75.0/s` (`?/s` before any progress).
    fn rate_text(&self) -> String {
        self.rate().map_or("?".into(), sig3) + "/s"
    }

    /// The text beside the terminal bar (at most [`INFO_MAX_COLUMNS`] columns):
    /// ` 45% 900/2000, 12s elapsed, ETA 15s, 75.0/s`.
    pub fn terminal_info(&self) -> String {
        format!(
            "{:>3.0}% {}/{}, {} elapsed, ETA {}, {}",
            self.percent().floor(),
            sig_count(self.done),
            sig_count(self.total),
            short_duration(self.elapsed),
            self.eta(),
            self.rate_text()
        )
    }

    /// The plain log line: `progress: 45.0% (900/2000 realisations), elapsed 12s, ETA 15s,
    /// 75.0 realisations/s`.
    pub fn plain_line(&self) -> String {
        format!(
            "progress: {:.1}% ({}/{} realisations), elapsed {}, ETA {}, {} realisations/s",
            (self.percent() * 10.0).floor() / 10.0,
            self.done,
            self.total,
            short_duration(self.elapsed),
            self.eta(),
            self.rate().map_or("?".into(), sig3)
        )
    }
}

/// A count as it is below a million, else with three significant digits (`1.23M`).
fn sig_count(n: u64) -> String {
    if n < 1_000_000 {
        n.to_string()
    } else {
        sig3(n as f64)
    }
}

/// Plain progress lines, every `every` (and once at the end), to a writer, timed by a clock
/// (the time since some fixed start; a fake one in tests).
pub struct PlainLines<W: Write, C: Fn() -> Duration> {
    every: Duration,
    clock: C,
    out: RefCell<W>,
    /// (total, resumed, start time, time of the last line).
    state: Cell<Option<(u64, u64, Duration, Duration)>>,
    /// The last line printed said every realisation was done.
    ended: Cell<bool>,
}

impl<W: Write, C: Fn() -> Duration> PlainLines<W, C> {
    /// Lines every `every` to `out`, timed by `clock`.
    pub fn new(every: Duration, clock: C, out: W) -> Self {
        PlainLines {
            every,
            clock,
            out: RefCell::new(out),
            state: Cell::new(None),
            ended: Cell::new(false),
        }
    }

    /// The writer back (what was printed, in tests).
    pub fn into_inner(self) -> W {
        self.out.into_inner()
    }

    fn line(&self, done: u64, force: bool) {
        let Some((total, resumed, t0, last)) = self.state.get() else {
            return;
        };
        let now = (self.clock)();
        if !force && now.saturating_sub(last) < self.every {
            return;
        }
        let snap = Snapshot {
            done,
            total,
            resumed,
            elapsed: now.saturating_sub(t0),
        };
        // a log that cannot be written (a closed pipe) does not stop the run
        let _ = writeln!(self.out.borrow_mut(), "{}", snap.plain_line());
        self.state.set(Some((total, resumed, t0, now)));
        self.ended.set(done >= total);
    }
}

impl<W: Write, C: Fn() -> Duration> Progress for PlainLines<W, C> {
    fn start(&self, len: u64, done: u64) {
        let now = (self.clock)();
        self.state.set(Some((len, done, now, now)));
    }

    fn advance(&self, done: u64) {
        self.line(done, false);
    }

    fn finish(&self) {
        // the final line, unless the last one already said 100 %
        if !self.ended.get() {
            if let Some((total, ..)) = self.state.get() {
                self.line(total, true);
            }
        }
    }
}

/// Where [`TerminalBar`] reports.
enum Sink {
    Bar(indicatif::ProgressBar),
    Lines(Box<PlainLines<std::io::Stderr, Box<dyn Fn() -> Duration>>>),
}

/// Progress on stderr: the bar when stderr is a terminal, else a plain line every
/// `plain_every` ([`TerminalBar::default`]: 30 s).
pub struct TerminalBar {
    plain_every: Duration,
    sink: OnceCell<Sink>,
}

impl Default for TerminalBar {
    fn default() -> Self {
        TerminalBar::with_plain_every(Duration::from_secs(30))
    }
}

impl TerminalBar {
    /// The bar on a terminal, plain lines every `every` off one.
    pub fn with_plain_every(every: Duration) -> Self {
        TerminalBar {
            plain_every: every,
            sink: OnceCell::new(),
        }
    }

    fn bar(len: u64, done: u64) -> Option<indicatif::ProgressBar> {
        let style = indicatif::ProgressStyle::with_template("{wide_bar} {info}")
            .ok()?
            .with_key(
                "info",
                move |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let snap = Snapshot {
                        done: s.pos(),
                        total: s.len().unwrap_or(0),
                        resumed: done,
                        elapsed: s.elapsed(),
                    };
                    let _ = w.write_str(&snap.terminal_info());
                },
            );
        let pb = indicatif::ProgressBar::new(len).with_style(style);
        pb.set_position(done);
        // elapsed and ETA move between batches too
        pb.enable_steady_tick(Duration::from_secs(1));
        Some(pb)
    }
}

impl Progress for TerminalBar {
    fn start(&self, len: u64, done: u64) {
        let sink = self.sink.get_or_init(|| {
            if std::io::stderr().is_terminal() {
                if let Some(pb) = TerminalBar::bar(len, done) {
                    return Sink::Bar(pb);
                }
            }
            let t0 = Instant::now();
            let clock: Box<dyn Fn() -> Duration> = Box::new(move || t0.elapsed());
            Sink::Lines(Box::new(PlainLines::new(
                self.plain_every,
                clock,
                std::io::stderr(),
            )))
        });
        if let Sink::Lines(l) = sink {
            l.start(len, done);
        }
    }

    fn advance(&self, done: u64) {
        match self.sink.get() {
            Some(Sink::Bar(pb)) => pb.set_position(done),
            Some(Sink::Lines(l)) => l.advance(done),
            None => {}
        }
    }

    fn finish(&self) {
        match self.sink.get() {
            Some(Sink::Bar(pb)) => pb.finish_and_clear(),
            Some(Sink::Lines(l)) => l.finish(),
            None => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_significant_digits() {
        let cases = [
            (0.0, "0"),
            (0.012345, "0.0123"),
            (0.0012345, "1.23e-3"),
            (1.0, "1.00"),
            (1.2345, "1.23"),
            (45.678, "45.7"),
            (999.4, "999"),
            (999.6, "1.00k"),
            (1234.0, "1.23k"),
            (45678.0, "45.7k"),
            (123456.0, "123k"),
            (4.2876e7, "42.9M"),
            (9.996e8, "1.00G"),
            (3.0e13, "30.0T"),
            (2.0e16, "2.00e16"),
        ];
        for (v, want) in cases {
            assert_eq!(sig3(v), want, "{v}");
        }
        assert_eq!(sig3(f64::NAN), "?");
    }

    #[test]
    fn durations_use_two_units() {
        let d = Duration::from_secs;
        assert_eq!(short_duration(d(0)), "0s");
        assert_eq!(short_duration(d(59)), "59s");
        assert_eq!(short_duration(d(185)), "3m05s");
        assert_eq!(short_duration(d(7620)), "2h07m");
        assert_eq!(short_duration(d(3 * 86400 + 4 * 3600 + 59)), "3d04h");
        assert_eq!(short_duration(d(1000 * 86400)), ">999d");
    }

    #[test]
    fn terminal_text_fits_80_columns_with_a_bar() {
        let worst = [
            Snapshot {
                done: 0,
                total: u64::MAX,
                resumed: 0,
                elapsed: Duration::from_secs(999 * 86400),
            },
            Snapshot {
                done: 999_999,
                total: 999_999_999_999,
                resumed: 0,
                elapsed: Duration::from_secs(998 * 86400 + 23 * 3600),
            },
            Snapshot {
                done: 1,
                total: 999_999,
                resumed: 0,
                elapsed: Duration::from_secs(86400 * 500),
            },
            Snapshot {
                done: 999_998,
                total: 999_999,
                resumed: 0,
                elapsed: Duration::from_nanos(1),
            },
        ];
        for s in worst {
            let t = s.terminal_info();
            assert!(t.chars().count() <= INFO_MAX_COLUMNS, "{t:?}");
        }
    }

    #[test]
    fn terminal_text_reads_percent_elapsed_eta_and_rate() {
        let s = Snapshot {
            done: 900,
            total: 2000,
            resumed: 0,
            elapsed: Duration::from_secs(12),
        };
        assert_eq!(
            s.terminal_info(),
            " 45% 900/2000, 12s elapsed, ETA 14s, 75.0/s"
        );
        // a resume: the realisations done before do not count towards the rate
        let r = Snapshot { resumed: 600, ..s };
        assert_eq!(r.rate(), Some(25.0));
        assert_eq!(r.eta(), "44s");
        let fresh = Snapshot { done: 0, ..s };
        assert_eq!(
            fresh.terminal_info(),
            "  0% 0/2000, 12s elapsed, ETA ?, ?/s"
        );
    }

    #[test]
    fn plain_lines_come_every_period_and_at_the_end() {
        // a fake clock: each call advances 10 s
        let t = Cell::new(0u64);
        let clock = || {
            t.set(t.get() + 10);
            Duration::from_secs(t.get())
        };
        let p = PlainLines::new(Duration::from_secs(25), clock, Vec::new());
        p.start(100, 0); // t = 10
        p.advance(10); // t = 20: 10 s since the start, no line
        p.advance(20); // t = 30: 20 s, no line
        p.advance(30); // t = 40: 30 s, a line
        p.advance(40); // t = 50: 10 s since it, no line
        p.finish(); // t = 60: the final line
        p.finish(); // said once
        let text = String::from_utf8(p.into_inner()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines,
            [
                "progress: 30.0% (30/100 realisations), elapsed 30s, ETA 1m10s, 1.00 realisations/s",
                "progress: 100.0% (100/100 realisations), elapsed 50s, ETA 0s, 2.00 realisations/s",
            ]
        );
    }

    #[test]
    fn percent_is_never_rounded_up_to_done() {
        let s = Snapshot {
            done: 1999,
            total: 2000,
            resumed: 0,
            elapsed: Duration::from_secs(1),
        };
        assert!(s.plain_line().starts_with("progress: 99.9% "));
        assert!(s.terminal_info().starts_with(" 99% "));
    }
}
