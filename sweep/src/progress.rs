//! The progress line: runs done, failed, rate, time left.
//!
//! On a terminal it is one line redrawn in place; elsewhere (a Slurm or
//! Kubernetes log) a line every 10 s and at the end.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Counts of one shard's runs as they finish.
#[derive(Debug)]
pub struct Progress {
    /// Runs this invocation has to do.
    total: u64,
    /// Runs done before it started (resumed).
    skipped: u64,
    done: u64,
    failed: u64,
    started: Instant,
    last_drawn: Option<Instant>,
    tty: bool,
    quiet: bool,
}

/// Between two progress lines in a log.
const LOG_EVERY: Duration = Duration::from_secs(10);

impl Progress {
    /// Progress of `total` runs to do, `skipped` already done; `quiet`
    /// draws nothing.
    pub fn new(total: u64, skipped: u64, quiet: bool) -> Progress {
        Progress {
            total,
            skipped,
            done: 0,
            failed: 0,
            started: Instant::now(),
            last_drawn: None,
            tty: std::io::stderr().is_terminal(),
            quiet,
        }
    }

    /// One run finished, well or not.
    pub fn finished(&mut self, ok: bool) {
        if ok {
            self.done += 1;
        } else {
            self.failed += 1;
        }
        let due = match self.last_drawn {
            None => true,
            Some(t) => {
                self.tty && t.elapsed() >= Duration::from_millis(100) || t.elapsed() >= LOG_EVERY
            }
        };
        if due || self.done + self.failed == self.total {
            self.draw();
        }
    }

    /// Runs finished this time: (well, failed).
    pub fn counts(&self) -> (u64, u64) {
        (self.done, self.failed)
    }

    /// The progress text, as drawn.
    pub fn line(&self) -> String {
        let finished = self.done + self.failed;
        let elapsed = self.started.elapsed().as_secs_f64();
        let rate = finished as f64 / elapsed.max(1e-9);
        let left = if finished == 0 {
            "-".to_string()
        } else {
            format_duration((self.total - finished) as f64 / rate)
        };
        let width = 24usize;
        let filled = (finished * width as u64)
            .checked_div(self.total)
            .unwrap_or(width as u64) as usize;
        format!(
            "[{}{}] {finished}/{} ({} done, {} failed{}) | {:.2} runs/s | {} left",
            "#".repeat(filled),
            "-".repeat(width - filled),
            self.total,
            self.done,
            self.failed,
            if self.skipped > 0 {
                format!(", {} done before", self.skipped)
            } else {
                String::new()
            },
            rate,
            left
        )
    }

    /// Draw the line now.
    pub fn draw(&mut self) {
        self.last_drawn = Some(Instant::now());
        if self.quiet {
            return;
        }
        let mut err = std::io::stderr().lock();
        if self.tty {
            let _ = write!(err, "\r{}\x1b[K", self.line());
        } else {
            let _ = writeln!(err, "simx-sweep: {}", self.line());
        }
        let _ = err.flush();
    }

    /// Draw the final count (unless just drawn) and end the line.
    pub fn finish(&mut self) {
        let finished = self.done + self.failed;
        if finished != self.total || self.last_drawn.is_none() {
            self.draw();
        }
        if self.tty && !self.quiet {
            eprintln!();
        }
    }
}

/// `1 h 02 min`, `3 min 05 s`, `12 s`.
pub fn format_duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..=59 => format!("{s} s"),
        60..=3599 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_counts_runs() {
        let mut p = Progress::new(4, 2, true);
        p.finished(true);
        p.finished(false);
        let line = p.line();
        assert!(
            line.starts_with("[############------------] 2/4 (1 done, 1 failed, 2 done before)"),
            "{line}"
        );
        assert_eq!(p.counts(), (1, 1));
    }

    #[test]
    fn durations_read_well() {
        assert_eq!(format_duration(12.4), "12 s");
        assert_eq!(format_duration(185.0), "3 min 05 s");
        assert_eq!(format_duration(3720.0), "1 h 02 min");
    }
}
