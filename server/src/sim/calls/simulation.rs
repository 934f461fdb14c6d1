//! Simulation control: start, pause, stop (which resets the world),
//! synchronous mode, and the digest.

use std::time::Instant;

use simx_protocol::Value;

use crate::error::{Error, Result};
use crate::record::WorldCommand;
use crate::sim::{RunState, Sim};

impl Sim {
    /// `simxStartSimulation`, also resuming a paused one.
    pub(super) fn start_simulation(&mut self) -> Result<Value> {
        if self.state != RunState::Running {
            self.state = RunState::Running;
            self.next_free_step = Instant::now();
        }
        Ok(Value::None)
    }

    /// `simxPauseSimulation`.
    pub(super) fn pause_simulation(&mut self) -> Result<Value> {
        if self.state == RunState::Stopped {
            return Err(Error::NotAllowed(
                "cannot pause: the simulation is not running".into(),
            ));
        }
        self.state = RunState::Paused;
        // No step runs while paused: the triggers waiting for one are answered now.
        self.fail_pending("the simulation was paused");
        Ok(Value::None)
    }

    /// `simxStopSimulation`: the world returns to the scene's start and seed.
    pub(super) fn stop_simulation(&mut self, client: u32) -> Result<Value> {
        self.state = RunState::Stopped;
        self.started_stepping = false;
        self.epoch += 1;
        self.fail_pending("the simulation was stopped");
        self.apply(client, WorldCommand::Reset)
    }

    /// `simxSynchronous`: whether `client` steps the world by triggering.
    pub(super) fn set_synchronous(&mut self, client: u32, enable: bool) -> Result<Value> {
        if let Some(c) = self.clients.get_mut(&client) {
            c.synchronous = enable;
        }
        Ok(Value::None)
    }

    /// The world's digest after the latest step, with the step count.
    pub(super) fn digest_value(&mut self) -> Result<Value> {
        Ok(Value::Digest {
            step: self.world.steps(),
            digest: self.digest(),
        })
    }
}
