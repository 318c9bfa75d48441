//! A one-line progress display on a terminal; silent otherwise or with `--json`.

use std::io::{IsTerminal, Write};

/// Counts finished units of work and redraws one stderr line.
pub struct Progress {
    total: usize,
    done: usize,
    visible: bool,
}

impl Progress {
    /// Progress over `total` units; hidden when `quiet` or stderr is not a terminal.
    pub fn new(total: usize, quiet: bool) -> Self {
        Progress {
            total,
            done: 0,
            visible: !quiet && std::io::stderr().is_terminal(),
        }
    }

    /// Notes that one unit, labelled `what`, is starting.
    pub fn step(&mut self, what: &str) {
        self.done += 1;
        if self.visible {
            let width = 30;
            let filled = width * self.done / self.total.max(1);
            eprint!(
                "\r[{}{}] {}/{} {what:<12}",
                "#".repeat(filled),
                " ".repeat(width - filled),
                self.done,
                self.total
            );
            let _ = std::io::stderr().flush();
        }
    }

    /// Clears the line.
    pub fn finish(&mut self) {
        if self.visible {
            eprintln!();
        }
    }
}
