//! [`replay_in_view`]: a record played on the live view's page, checked as
//! `--replay` checks it, paced by the page's controls (pause, step, speed).

use std::future::Future;
use std::path::Path;
use std::time::{Duration, Instant};

use simx_view::{ReplayControl, ReplayStatus, ViewFrame, ViewHub};

use super::ViewTap;
use crate::error::{Error, Result};
use crate::record::{ReplayOutcome, Replayer};

/// Most steps run between two looks at the controls and the clock.
const STEP_BURST: u64 = 2_000;
/// Longest sleep between two looks at the controls while playing.
const TICK: Duration = Duration::from_millis(10);

/// Where the replay stands: its speed, whether it is paused, and the
/// wall clock from which steps are due.
struct Playback {
    paused: bool,
    /// Simulation seconds per wall-clock second.
    speed: f64,
    /// Wall clock and steps at the last change of speed or pause.
    since: (Instant, u64),
    outcome: Option<ReplayOutcome>,
}

impl Playback {
    fn new(speed: f64) -> Playback {
        Playback {
            paused: false,
            speed,
            since: (Instant::now(), 0),
            outcome: None,
        }
    }

    /// Steps due by `now` at the current speed, counted from `since`.
    fn due(&self, now: Instant, dt: f64) -> u64 {
        let (start, base) = self.since;
        let elapsed = now.saturating_duration_since(start).as_secs_f64();
        base.saturating_add((elapsed * self.speed / dt) as u64)
    }

    fn apply(&mut self, control: ReplayControl, steps: u64) -> bool {
        self.since = (Instant::now(), steps);
        match control {
            ReplayControl::Pause => self.paused = true,
            ReplayControl::Resume => self.paused = false,
            ReplayControl::Speed(s) if control.is_valid() => self.speed = s,
            ReplayControl::Speed(_) => {}
            ReplayControl::Step => return true,
        }
        false
    }
}

/// Replay the record at `path` on `hub`'s pages at `speed` simulation
/// seconds per wall-clock second (logging it to `mcap` too, if given),
/// obeying the page's controls, until `stop` completes. Each step's digest
/// is checked as by [`crate::record::replay`]; at the end of the record,
/// or at a divergence, the last frame stays on the page (paused) until
/// `stop`. `report` is told the outcome as soon as it is known.
pub async fn replay_in_view(
    path: &Path,
    hub: ViewHub,
    mcap: Option<&Path>,
    speed: f64,
    report: impl FnOnce(&ReplayOutcome),
    stop: impl Future<Output = ()>,
) -> Result<Option<ReplayOutcome>> {
    let mut replayer = Replayer::open(path)?;
    let dt = replayer.world().time_step();
    let mut controls = hub
        .take_controls()
        .ok_or_else(|| Error::NotAllowed("the view's controls are already taken".into()))?;
    let mut tap = ViewTap::new(Some(hub), mcap, replayer.world().scene())?;
    let mut play = Playback::new(speed);
    let mut report = Some(report);
    tokio::pin!(stop);
    loop {
        let steps = replayer.world().steps();
        let single = drain(&mut controls, &mut play, steps);
        if play.outcome.is_none() {
            let target = if play.paused {
                steps + u64::from(single)
            } else {
                play.due(Instant::now(), dt).min(steps + STEP_BURST)
            };
            run_until(&mut replayer, &mut tap, &mut play, target)?;
        }
        if let Some(outcome) = &play.outcome {
            if let Some(report) = report.take() {
                report(outcome);
                tap.finish();
            }
        }
        let world = replayer.world();
        tap.idle(world, |frame| fill(frame, &play));
        let wait = if play.paused || play.outcome.is_some() {
            TICK * 3
        } else {
            TICK.min(Duration::from_secs_f64(dt / play.speed))
        };
        tokio::select! {
            _ = &mut stop => break,
            control = controls.recv() => match control {
                Some(c) => {
                    if play.apply(c, replayer.world().steps()) && play.paused {
                        single_step(&mut replayer, &mut tap, &mut play)?;
                    }
                }
                None => break,
            },
            _ = tokio::time::sleep(wait) => {}
        }
    }
    tap.finish();
    Ok(play.outcome)
}

/// Take every waiting control; whether one of them asks for a single step.
fn drain(
    controls: &mut tokio::sync::mpsc::Receiver<ReplayControl>,
    play: &mut Playback,
    steps: u64,
) -> bool {
    let mut single = false;
    while let Ok(control) = controls.try_recv() {
        single |= play.apply(control, steps);
    }
    single
}

fn single_step(replayer: &mut Replayer, tap: &mut ViewTap, play: &mut Playback) -> Result<()> {
    let target = replayer.world().steps() + 1;
    run_until(replayer, tap, play, target)
}

/// Step until `target` steps, the record's end, or a divergence.
fn run_until(
    replayer: &mut Replayer,
    tap: &mut ViewTap,
    play: &mut Playback,
    target: u64,
) -> Result<()> {
    while play.outcome.is_none() && replayer.world().steps() < target {
        play.outcome = replayer.next_step()?;
        tap.after_step(replayer.world(), |frame| fill(frame, play));
    }
    if play.outcome.is_some() {
        play.paused = true;
    }
    Ok(())
}

fn fill(frame: &mut ViewFrame, play: &Playback) {
    frame.pacing = match &play.outcome {
        None => "replay".into(),
        Some(ReplayOutcome::Diverged { step, .. }) => format!("replay diverged at step {step}"),
        Some(_) => "replay ended".into(),
    };
    frame.replay = Some(ReplayStatus {
        paused: play.paused,
        speed: play.speed,
        total_steps: None,
    });
}
