//! Object and joint velocities, as V-REP measures them for objects that are
//! not dynamically enabled: the change of the object's pose over the latest
//! step divided by the step's length (`simxGetObjectVelocity`,
//! `sim.getObjectVelocity`).

use simx_geometry::wrap_to_pi;
use simx_scenes::Pose2;

use super::frames::{planar_frame, position_of};
use super::objects::{ObjectKind, PartRole, CENTER_HEIGHT};
use super::World;
use crate::error::Result;

/// A velocity in the world frame: linear (x, y, z) in m/s and angular
/// (about x, y, z) in rad/s.
pub type Velocity = ([f64; 3], [f64; 3]);

impl World {
    /// The velocity of `handle` over the latest step, in the world frame. A
    /// robot part's follows from its robot's pose before and after the step
    /// (a blocked step's shortened motion included); obstacles and dummies
    /// are still. Zero before the first step and after a stop.
    pub fn object_velocity(&self, handle: i32) -> Result<Velocity> {
        let ObjectKind::RobotPart { robot, local, .. } = self.object(handle)?.kind else {
            return Ok(([0.0; 3], [0.0; 3]));
        };
        let r = &self.robots[robot];
        let dt = self.scene.time_step;
        let at = |p: Pose2| position_of(&(planar_frame(p.x, p.y, CENTER_HEIGHT, p.yaw) * local));
        let (now, before) = (at(r.pose), at(r.previous_pose));
        let linear = [0, 1, 2].map(|k| (now[k] - before[k]) / dt);
        let omega = wrap_to_pi(r.pose.yaw - r.previous_pose.yaw) / dt;
        Ok((linear, [0.0, 0.0, omega]))
    }

    /// A joint's velocity, rad/s: a wheel's actual speed (which follows its
    /// target within the acceleration limit); the arm and the Hokuyo
    /// joints hold still.
    pub fn joint_velocity(&self, handle: i32) -> Result<f64> {
        let (robot, role) = self.joint(handle)?;
        Ok(match role {
            PartRole::Wheel(k) => self.robots[robot].wheel_speeds[k],
            _ => 0.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;

    fn driving_world(forward: f64) -> World {
        let scene = Arc::new(simx_scenes::builtin("empty_room").unwrap());
        let mut world = World::new(scene, 1);
        for wheel in ["fl", "rl", "rr", "fr"] {
            let h = world.handle_of(&format!("rollingJoint_{wheel}")).unwrap();
            world.set_joint_target_velocity(h, -forward).unwrap();
        }
        world
    }

    #[test]
    fn still_before_the_first_step_and_for_obstacles() {
        let world = driving_world(3.0);
        let center = world.handle_of("youBot_center").unwrap();
        assert_eq!(world.object_velocity(center).unwrap(), ([0.0; 3], [0.0; 3]));
        let map = world.handle_of("map").unwrap();
        assert_eq!(world.object_velocity(map).unwrap(), ([0.0; 3], [0.0; 3]));
    }

    #[test]
    fn the_centre_moves_by_its_velocity_times_the_step() {
        let mut world = driving_world(3.0);
        let center = world.handle_of("youBot_center").unwrap();
        for _ in 0..40 {
            world.step();
        }
        let before = world.robots()[0].pose;
        world.step();
        let after = world.robots()[0].pose;
        let (linear, angular) = world.object_velocity(center).unwrap();
        let dt = world.scene().time_step;
        assert!((linear[0] * dt - (after.x - before.x)).abs() < 1e-12);
        assert!((linear[1] * dt - (after.y - before.y)).abs() < 1e-12);
        assert!(linear[0].abs() + linear[1].abs() > 0.1, "{linear:?}");
        assert_eq!(angular, [0.0; 3]);
        let fl = world.handle_of("rollingJoint_fl").unwrap();
        assert_eq!(world.joint_velocity(fl).unwrap(), -3.0);
    }

    #[test]
    fn a_turning_robot_has_an_angular_velocity_and_its_parts_swing() {
        let scene = Arc::new(simx_scenes::builtin("empty_room").unwrap());
        let mut world = World::new(scene, 1);
        for (wheel, v) in [("fl", 2.0), ("rl", 2.0), ("rr", -2.0), ("fr", -2.0)] {
            let h = world.handle_of(&format!("rollingJoint_{wheel}")).unwrap();
            world.set_joint_target_velocity(h, v).unwrap();
        }
        for _ in 0..40 {
            world.step();
        }
        let center = world.handle_of("youBot_center").unwrap();
        let (c_lin, c_ang) = world.object_velocity(center).unwrap();
        let sensor = world.handle_of("fastHokuyo_sensor1").unwrap();
        let (s_lin, s_ang) = world.object_velocity(sensor).unwrap();
        assert!(c_ang[2].abs() > 0.1, "{c_ang:?}");
        assert_eq!(c_ang, s_ang);
        assert!(
            c_lin[0] * c_lin[0] + c_lin[1] * c_lin[1] < 1e-18,
            "{c_lin:?}"
        );
        assert!(
            s_lin[0] * s_lin[0] + s_lin[1] * s_lin[1] > 1e-6,
            "{s_lin:?}"
        );
    }
}
