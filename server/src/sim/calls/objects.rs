//! Objects and joints: handles by name, positions and orientations between
//! frames, joint velocities and positions, and robots (contact counts and
//! claims, which keep other clients off a robot's joints).

use simx_protocol::Value;

use crate::error::{Error, Result};
use crate::record::WorldCommand;
use crate::sim::Sim;
use crate::world::frames::{euler_of, position_of};

impl Sim {
    /// `simxGetObjectHandle`.
    pub(super) fn object_handle(&self, name: &str) -> Result<Value> {
        Ok(Value::Handle(self.world.handle_of(name)?))
    }

    /// `simxGetObjectPosition`, metres.
    pub(super) fn object_position(&self, object: i32, relative_to: i32) -> Result<Value> {
        let frame = self.world.relative_frame(object, relative_to)?;
        Ok(Value::Vec3(position_of(&frame)))
    }

    /// `simxGetObjectOrientation`: V-REP Euler angles, radians.
    pub(super) fn object_orientation(&self, object: i32, relative_to: i32) -> Result<Value> {
        let frame = self.world.relative_frame(object, relative_to)?;
        Ok(Value::Vec3(euler_of(&frame)))
    }

    /// `simxSetJointTargetVelocity`, rad/s, unless another client claims the robot.
    pub(super) fn set_joint_target_velocity(
        &mut self,
        client: u32,
        joint: i32,
        velocity: f64,
    ) -> Result<Value> {
        self.check_claim(client, joint)?;
        self.apply(
            client,
            WorldCommand::SetJointTargetVelocity { joint, velocity },
        )
    }

    /// `simxGetJointPosition`, radians.
    pub(super) fn joint_position(&self, joint: i32) -> Result<Value> {
        Ok(Value::Float(self.world.joint_position(joint)?))
    }

    /// `simxGetObjectVelocity`: linear (m/s) and angular (rad/s), world frame.
    pub(super) fn object_velocity(&self, object: i32) -> Result<Value> {
        let (linear, angular) = self.world.object_velocity(object)?;
        Ok(Value::Velocity { linear, angular })
    }

    /// A joint's velocity, rad/s.
    pub(super) fn joint_velocity(&self, joint: i32) -> Result<Value> {
        Ok(Value::Float(self.world.joint_velocity(joint)?))
    }

    /// How many contacts the robot that `robot` belongs to has had.
    pub(super) fn collision_count(&self, robot: i32) -> Result<Value> {
        let r = self.robot_for(robot)?;
        let count = self.world.robots()[r].collisions.min(i32::MAX as u64);
        Ok(Value::Int(count as i32))
    }

    /// Claim the robot for `client`, unless another client has.
    pub(super) fn claim_robot(&mut self, client: u32, robot: i32) -> Result<Value> {
        let r = self.robot_for(robot)?;
        match self.claims.get(&r) {
            Some(&owner) if owner != client => Err(self.claimed(r, owner)),
            _ => {
                self.claims.insert(r, client);
                Ok(Value::None)
            }
        }
    }

    /// Release `client`'s claim on the robot, if it has one.
    pub(super) fn release_robot(&mut self, client: u32, robot: i32) -> Result<Value> {
        let r = self.robot_for(robot)?;
        if self.claims.get(&r) == Some(&client) {
            self.claims.remove(&r);
        }
        Ok(Value::None)
    }

    /// The robot index of a robot or robot part handle.
    pub(super) fn robot_for(&self, handle: i32) -> Result<usize> {
        self.world
            .robot_of(handle)?
            .ok_or_else(|| Error::WrongKind {
                handle,
                name: self.world.objects()[handle as usize].name.clone(),
                expected: "a robot or a robot part",
            })
    }
}
