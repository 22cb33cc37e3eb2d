//! Progress of the long commands (`ssm bench` in all its modes, the bundle build of `ssm
//! serve`): on a terminal an indicatif bar (the ecosystem's standard) with the item being run,
//! the counts and the time left; where stderr is not a terminal (a CI log, `2>log`) plain
//! lines, at most one every [`LINE_EVERY`] plus the first and the last, each with the counts,
//! the elapsed time and the time left; nothing with `--quiet`.
//!
//! The time left is the elapsed time per finished item times the items left: the items of a
//! sweep differ in cost (a 4M-triangle scene against a 100k one), so it is an estimate, and
//! said to be one ("about").

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// The least time between two plain lines.
pub const LINE_EVERY: Duration = Duration::from_secs(5);

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A bar redrawn in place (stderr is a terminal).
    Bar,
    /// One line at a time (stderr is a file or a pipe).
    Lines,
    /// Nothing (`--quiet`).
    Quiet,
}

impl Style {
    /// The style for stderr: quiet when asked, a bar on a terminal, lines elsewhere.
    pub fn for_stderr(quiet: bool) -> Self {
        if quiet {
            Self::Quiet
        } else if std::io::stderr().is_terminal() {
            Self::Bar
        } else {
            Self::Lines
        }
    }
}

/// The progress of `total` items of one task.
pub struct Progress {
    task: String,
    total: u64,
    done: u64,
    start: Instant,
    last_line: Option<Instant>,
    style: Style,
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    /// Starts the progress of `task` (e.g. "bench") over `total` items.
    pub fn new(task: &str, total: u64, style: Style) -> Self {
        let bar = (style == Style::Bar).then(|| {
            let bar = indicatif::ProgressBar::new(total);
            let template =
                "{prefix} [{bar:30}] {pos}/{len} {elapsed_precise}, about {eta} left: {msg}";
            if let Ok(s) = indicatif::ProgressStyle::with_template(template) {
                bar.set_style(s.progress_chars("=> "));
            }
            bar.set_prefix(task.to_string());
            bar
        });
        Self {
            task: task.to_string(),
            total: total.max(1),
            done: 0,
            start: Instant::now(),
            last_line: None,
            style,
            bar,
        }
    }

    /// Item `what` starts (shown beside the counts).
    pub fn start(&mut self, what: &str) {
        if let Some(bar) = &self.bar {
            bar.set_message(what.to_string());
        } else if self.style == Style::Lines {
            let due = self.last_line.is_none_or(|t| t.elapsed() >= LINE_EVERY);
            if due {
                self.line(what);
            }
        }
    }

    /// The item finished.
    pub fn finish_one(&mut self) {
        self.done = (self.done + 1).min(self.total);
        if let Some(bar) = &self.bar {
            bar.set_position(self.done);
        }
    }

    /// All items finished: the bar is cleared, the last line says so.
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        } else if self.style == Style::Lines {
            self.line("done");
        }
    }

    fn line(&mut self, what: &str) {
        self.last_line = Some(Instant::now());
        let text = line_text(
            &self.task,
            self.done,
            self.total,
            self.start.elapsed(),
            what,
        );
        let _ = writeln!(std::io::stderr(), "{text}");
    }
}

/// One plain progress line: `task: done/total (p%), elapsed, about T left: what`.
pub fn line_text(task: &str, done: u64, total: u64, elapsed: Duration, what: &str) -> String {
    let total = total.max(1);
    let pct = 100 * done / total;
    let left = (done > 0).then(|| elapsed.mul_f64((total - done.min(total)) as f64 / done as f64));
    let left = left.map_or_else(
        || "time left unknown yet".to_string(),
        |d| format!("about {} left", duration_text(d)),
    );
    format!(
        "{task}: {done}/{total} ({pct}%), {} elapsed, {left}: {what}",
        duration_text(elapsed)
    )
}

/// `42 s`, `3 min 20 s`, `1 h 05 min`.
pub fn duration_text(d: Duration) -> String {
    let s = d.as_secs();
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, s % 3600 / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_gives_counts_elapsed_and_time_left() {
        let l = line_text("bench", 10, 40, Duration::from_secs(20), "city 45 deg ssm");
        assert_eq!(
            l,
            "bench: 10/40 (25%), 20 s elapsed, about 1 min 00 s left: city 45 deg ssm"
        );
        let l = line_text("bench", 0, 40, Duration::from_secs(3), "boxes");
        assert!(l.contains("time left unknown yet"), "{l}");
        assert_eq!(duration_text(Duration::from_secs(3900)), "1 h 05 min");
        // More done than planned (a count that was an estimate) never underflows.
        assert!(line_text("x", 50, 40, Duration::from_secs(1), "y").contains("about 0 s left"));
    }
}
