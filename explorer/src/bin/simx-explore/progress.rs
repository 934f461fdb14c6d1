//! The progress line on stderr: on a terminal, one line redrawn five times
//! a second; elsewhere (a log, CI), one line per stage change.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use simx_explorer::explore::{Observer, StageName, StepView};

/// How often a terminal's line is redrawn.
const REDRAW: Duration = Duration::from_millis(200);

/// Prints an explorer's progress on stderr.
pub struct ProgressLine {
    tty: bool,
    started: Instant,
    last_print: Instant,
    last_stage: Option<StageName>,
}

impl ProgressLine {
    /// Progress on stderr, redrawn in place if stderr is a terminal.
    pub fn on_stderr() -> ProgressLine {
        let now = Instant::now();
        ProgressLine {
            tty: std::io::stderr().is_terminal(),
            started: now,
            last_print: now,
            last_stage: None,
        }
    }
}

impl Observer for ProgressLine {
    fn step(&mut self, view: &StepView<'_>) {
        let changed = self.last_stage != Some(view.stage);
        self.last_stage = Some(view.stage);
        if !(self.tty && self.last_print.elapsed() >= REDRAW || !self.tty && changed) {
            return;
        }
        let cov = view
            .coverage()
            .map_or("-".to_string(), |c| format!("{:.1}%", 100.0 * c));
        let t = view.sim_time_s;
        let rtf = t / self.started.elapsed().as_secs_f64().max(1e-9);
        let (robot, stage) = (view.robot, view.stage.as_str());
        if self.tty {
            eprint!("\r{robot}: explored {cov} | sim {t:.1} s | {rtf:.0}x real time | {stage:<10}");
        } else {
            eprintln!(
                "{robot}: stage {stage} | explored {cov} | sim {t:.1} s | {rtf:.0}x real time"
            );
        }
        self.last_print = Instant::now();
    }

    fn finished(&mut self) {
        if self.tty {
            eprintln!();
        }
    }
}
