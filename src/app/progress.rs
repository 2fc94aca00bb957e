//! A terminal progress bar for ensemble runs (indicatif), for front ends that want one.

use crate::ensemble::Progress;
use std::cell::OnceCell;
use std::io::IsTerminal;

/// The realisations-done bar on stderr, drawn only when stderr is a terminal.
#[derive(Default)]
pub struct TerminalBar(OnceCell<indicatif::ProgressBar>);

impl Progress for TerminalBar {
    fn start(&self, len: u64, done: u64) {
        let template = "{bar:40} {pos}/{len} realisations, {per_sec}, ETA {eta}";
        let style = indicatif::ProgressStyle::with_template(template);
        if let (true, Ok(style)) = (std::io::stderr().is_terminal(), style) {
            let pb = (self.0).get_or_init(|| indicatif::ProgressBar::new(len).with_style(style));
            pb.set_position(done);
        }
    }

    fn advance(&self, done: u64) {
        if let Some(pb) = self.0.get() {
            pb.set_position(done);
        }
    }

    fn finish(&self) {
        if let Some(pb) = self.0.get() {
            pb.finish_and_clear();
        }
    }
}
