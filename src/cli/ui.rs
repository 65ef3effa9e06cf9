//! Progress bars and quiet mode shared by every subcommand.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// How much the command shows on stderr.
#[derive(Debug, Clone, Copy)]
pub struct Ui {
    /// No progress bars and no summary lines.
    pub quiet: bool,
}

impl Ui {
    /// A progress bar over `len` steps, hidden when quiet or when stderr is not a terminal.
    pub fn progress(&self, len: u64, message: &str) -> ProgressBar {
        let bar = ProgressBar::new(len);
        if self.quiet || !std::io::stderr().is_terminal() {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        bar.set_style(
            ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise}")
                .expect("static template")
                .progress_chars("=> "),
        );
        bar.set_message(message.to_string());
        bar
    }

    /// A summary line on stderr unless quiet.
    pub fn say(&self, line: &str) {
        if !self.quiet {
            eprintln!("{line}");
        }
    }

    /// Runs `work` with a bar titled `message` that it moves through `(done, total)`; the bar
    /// is cleared afterwards.
    pub fn with_progress<T>(&self, message: &str, work: impl FnOnce(&dyn Fn(u64, u64)) -> T) -> T {
        let bar = self.progress(0, message);
        let progress = |done: u64, total: u64| {
            bar.set_length(total);
            bar.set_position(done);
        };
        let out = work(&progress);
        bar.finish_and_clear();
        out
    }

    /// Like [`Ui::with_progress`] for work of several steps: `work` moves one bar through
    /// `(label, done, total)`, the label titling it.
    pub fn with_labelled_progress<T>(&self, work: impl FnOnce(&dyn Fn(&str, u64, u64)) -> T) -> T {
        let bar = self.progress(0, "");
        let progress = |label: &str, done: u64, total: u64| {
            if bar.message() != label {
                bar.set_message(label.to_string());
            }
            bar.set_length(total);
            bar.set_position(done);
        };
        let out = work(&progress);
        bar.finish_and_clear();
        out
    }
}
