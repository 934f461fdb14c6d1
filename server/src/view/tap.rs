//! [`ViewTap`]: what the simulation task hands the live view and the MCAP log.
//!
//! It never blocks and never touches the world: after a step the task
//! lends it the world to read. A frame for the pages is built only while a
//! page is streaming and at most [`simx_view::DEFAULT_FPS`] times per
//! second of wall clock ([`FramePacer`]), whatever the stepping rate; the
//! MCAP log gets one every `1 / `[`MCAP_RATE`] seconds of simulated time,
//! so a log is the same file for the same run.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::time::Instant;

use simx_view::mcap_log::McapLog;
use simx_view::{FramePacer, MapPicture, SceneView, ViewFrame, ViewHub};
use tracing::warn;

use super::world_frame;
use crate::error::Result;
use crate::world::World;

/// Frames per second of simulated time in an MCAP log (every other step at V-REP's 50 ms).
pub const MCAP_RATE: f64 = 10.0;

/// How often the task looks for a new page while none is streaming.
pub const VIEWER_POLL: std::time::Duration = std::time::Duration::from_millis(100);

/// The publisher's side of the view and of the MCAP log.
pub struct ViewTap {
    hub: Option<ViewHub>,
    pacer: FramePacer,
    /// Wall clock and simulation time of the last page frame, for the real-time factor.
    last_sample: Option<(Instant, f64)>,
    mcap: Option<McapLog<BufWriter<File>>>,
    /// An MCAP frame every this many steps.
    mcap_every: u64,
}

impl std::fmt::Debug for ViewTap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ViewTap")
            .field("hub", &self.hub)
            .field("mcap", &self.mcap.is_some())
            .finish_non_exhaustive()
    }
}

impl ViewTap {
    /// A tap publishing to `hub` (if any) and logging to a new MCAP file at `mcap` (if any).
    pub fn new(
        hub: Option<ViewHub>,
        mcap: Option<&Path>,
        scene: &simx_scenes::Scene,
    ) -> Result<Self> {
        let mcap = match mcap {
            Some(path) => Some(McapLog::create(path, &SceneView::from(scene))?),
            None => None,
        };
        let mcap_every = libm::round(1.0 / (MCAP_RATE * scene.time_step)).max(1.0) as u64;
        Ok(ViewTap {
            hub,
            pacer: FramePacer::default(),
            last_sample: None,
            mcap,
            mcap_every,
        })
    }

    /// Whether a page is streaming now (then frames are built).
    pub fn has_viewers(&self) -> bool {
        self.hub.as_ref().is_some_and(ViewHub::has_viewers)
    }

    /// After a step: a frame for the pages if one is due, and one for the
    /// MCAP log on every `mcap_every`-th step. `fill` adds what the world
    /// does not know (pacing, clients, replay state).
    pub fn after_step(&mut self, world: &World, fill: impl FnOnce(&mut ViewFrame)) {
        let log_due = self.mcap.is_some() && world.steps() % self.mcap_every == 0;
        let page_due = self.page_due();
        if !log_due && !page_due {
            return;
        }
        let mut frame = world_frame(world);
        if log_due {
            self.log(|log| log.write_frame(&frame));
        }
        if page_due {
            fill(&mut frame);
            self.publish(frame);
        }
    }

    /// Without a step (stopped, paused, waiting at the barrier): a frame for
    /// the pages if one is due, so that they see clients come and go.
    pub fn idle(&mut self, world: &World, fill: impl FnOnce(&mut ViewFrame)) {
        if self.page_due() {
            let mut frame = world_frame(world);
            fill(&mut frame);
            self.publish(frame);
        }
    }

    /// When the task should look at the view again without a message: the
    /// next page frame while a page is streaming, else within
    /// [`VIEWER_POLL`] (so that a page opened while the world waits gets
    /// its first frame); `None` without a view.
    pub fn next_due(&self) -> Option<Instant> {
        let hub = self.hub.as_ref()?;
        Some(match self.pacer.next_due() {
            Some(due) if hub.has_viewers() => due,
            _ if hub.has_viewers() => Instant::now(),
            _ => Instant::now() + VIEWER_POLL,
        })
    }

    /// A map signal's bytes for `robot` at simulation time `time`: checked,
    /// then shown on the pages and logged.
    pub fn set_map(&mut self, time: f64, robot: &str, bytes: &[u8]) -> Result<()> {
        let picture = MapPicture::decode(bytes)?;
        if let Some(hub) = &self.hub {
            hub.set_map(robot, bytes)?;
        }
        self.log(|log| log.write_map(time, robot, &picture));
        Ok(())
    }

    /// `robot`'s map signal was cleared.
    pub fn clear_map(&mut self, robot: &str) {
        if let Some(hub) = &self.hub {
            hub.clear_map(robot);
        }
    }

    /// Completes the MCAP file (its summary and index); later frames are not logged.
    pub fn finish(&mut self) {
        if let Some(log) = self.mcap.take() {
            if let Err(e) = log.finish() {
                warn!(error = %e, "could not complete the MCAP file");
            }
        }
    }

    fn page_due(&mut self) -> bool {
        self.has_viewers() && self.pacer.due(Instant::now())
    }

    fn publish(&mut self, mut frame: ViewFrame) {
        let now = Instant::now();
        if let Some((wall, time)) = self.last_sample {
            let elapsed = now.saturating_duration_since(wall).as_secs_f64();
            if elapsed > 0.0 {
                frame.real_time_factor = (frame.time - time).max(0.0) / elapsed;
            }
        }
        self.last_sample = Some((now, frame.time));
        if let Some(hub) = &self.hub {
            hub.publish(&frame);
        }
    }

    fn log(
        &mut self,
        write: impl FnOnce(&mut McapLog<BufWriter<File>>) -> Result<(), simx_view::ViewError>,
    ) {
        if let Some(log) = &mut self.mcap {
            if let Err(e) = write(log) {
                warn!(error = %e, "MCAP logging failed; logging stops");
                self.mcap = None;
            }
        }
    }
}
