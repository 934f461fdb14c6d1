//! The remote-API calls, one file per family, as mini-redis keeps one file
//! per command: [`objects`] (handles, poses, joints, robots and their
//! claims), [`sensors`] (the Hokuyo's two views), [`signals`] and
//! [`simulation`] (start, pause, stop, lockstep, digest).
//!
//! This file is the table from a [`Call`] to the function that runs it.

mod objects;
mod sensors;
pub(super) mod signals;
mod simulation;

use simx_protocol::{Call, Value};

use super::Sim;
use crate::error::{Error, Result};

impl Sim {
    /// Run one call for `client`. A trigger is only checked here: the
    /// batch defers the answer of an accepted one until its step.
    pub(super) fn call(&mut self, client: u32, call: &Call) -> Result<Value> {
        match call {
            Call::GetObjectHandle { name } => self.object_handle(name),
            Call::GetObjectPosition {
                object,
                relative_to,
            } => self.object_position(*object, *relative_to),
            Call::GetObjectOrientation {
                object,
                relative_to,
            } => self.object_orientation(*object, *relative_to),
            Call::SetJointTargetVelocity { joint, velocity } => {
                self.set_joint_target_velocity(client, *joint, *velocity)
            }
            Call::GetJointPosition { joint } => self.joint_position(*joint),
            Call::GetObjectVelocity { object } => self.object_velocity(*object),
            Call::GetJointVelocity { joint } => self.joint_velocity(*joint),
            Call::GetCollisionCount { robot } => self.collision_count(*robot),
            Call::ClaimRobot { robot } => self.claim_robot(client, *robot),
            Call::ReleaseRobot { robot } => self.release_robot(client, *robot),
            Call::ReadVisionSensor { sensor } => self.read_vision_sensor(*sensor),
            Call::ReadHokuyo { sensor } => self.read_hokuyo(*sensor),
            Call::GetSignal { kind, name } => self.get_signal(*kind, name),
            Call::SetSignal { name, value } => self.set_signal(client, name, value),
            Call::ClearSignal { kind, name } => self.clear_signal(client, *kind, name),
            Call::StartSimulation => self.start_simulation(),
            Call::PauseSimulation => self.pause_simulation(),
            Call::StopSimulation => self.stop_simulation(client),
            Call::Synchronous { enable } => self.set_synchronous(client, *enable),
            Call::SynchronousTrigger => self
                .trigger_allowed(client)
                .map(|()| Value::None)
                .map_err(Error::NotAllowed),
            Call::Ping => Ok(Value::None),
            Call::GetDigest => self.digest_value(),
        }
    }
}
