//! The task's side of the live view and the MCAP log ([`crate::view`]):
//! a frame after a step or while idle, and the map signals
//! `simx.view.map.<robot>` (`simx_view::map_signal`), which go to the view
//! and the log and never into the world, so that publishing a map changes
//! no digest and no record.

use std::collections::BTreeMap;

use simx_protocol::{SignalKind, Value};
use simx_view::ViewFrame;

use super::clients::ClientState;
use super::{Pacing, RunState, Sim};
use crate::error::{Error, Result};

/// The pacing as the page shows it: the mode, or lockstep with
/// synchronous clients, and the run state when it is not running.
fn pacing_name(pacing: Pacing, state: RunState, clients: &BTreeMap<u32, ClientState>) -> String {
    let synchronous = clients.values().filter(|c| c.synchronous).count();
    let mode = match pacing {
        _ if synchronous > 0 => format!("lockstep ({synchronous} synchronous)"),
        Pacing::RealTime => "realtime".into(),
        Pacing::Fast => "fast".into(),
        Pacing::Sync => "sync".into(),
    };
    match state {
        RunState::Running => mode,
        RunState::Paused => format!("{mode}, paused"),
        RunState::Stopped => format!("{mode}, stopped"),
    }
}

/// Reading a map signal back: it is not kept, so there is none.
pub(super) fn no_map_signal(name: &str) -> Error {
    Error::NoSignal {
        kind: SignalKind::String.name(),
        name: format!("{name} (map signals go to the view only and are not kept)"),
    }
}

fn fill(
    frame: &mut ViewFrame,
    pacing: Pacing,
    state: RunState,
    clients: &BTreeMap<u32, ClientState>,
) {
    frame.pacing = pacing_name(pacing, state, clients);
    frame.clients = clients.values().map(|c| c.name.clone()).collect();
}

impl Sim {
    /// After a step: a frame for the pages and the log, when due.
    pub(super) fn view_after_step(&mut self) {
        let (pacing, state, clients) = (self.config.pacing, self.state, &self.clients);
        self.view
            .after_step(&self.world, |frame| fill(frame, pacing, state, clients));
    }

    /// Between steps: a frame for the pages, when due.
    pub(super) fn view_idle(&mut self) {
        let (pacing, state, clients) = (self.config.pacing, self.state, &self.clients);
        self.view
            .idle(&self.world, |frame| fill(frame, pacing, state, clients));
    }

    /// `simxSetStringSignal` of `simx.view.map.<robot>`: a map picture for
    /// the view and the log; `robot` must be one of the scene's (which
    /// bounds what the view holds) and the bytes in the documented layout.
    pub(super) fn set_map_signal(&mut self, robot: &str, bytes: &[u8]) -> Result<Value> {
        self.check_map_robot(robot)?;
        self.view.set_map(self.world.time(), robot, bytes)?;
        Ok(Value::None)
    }

    /// `simxClearStringSignal` of a map signal: the page stops drawing it.
    pub(super) fn clear_map_signal(&mut self, robot: &str) -> Result<Value> {
        self.check_map_robot(robot)?;
        self.view.clear_map(robot);
        Ok(Value::None)
    }

    fn check_map_robot(&self, robot: &str) -> Result<()> {
        if self.world.scene().robots.iter().any(|r| r.name == robot) {
            return Ok(());
        }
        Err(Error::NotAllowed(format!(
            "map signal for {robot:?}, which is not a robot of scene {:?}",
            self.world.scene().name
        )))
    }
}
