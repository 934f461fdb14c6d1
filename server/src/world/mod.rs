//! The pure, deterministic world: static geometry, youBots and their Hokuyos.
//!
//! No networking, no clock, no protocol types. [`World::step`] advances
//! exactly one fixed time step through the stages wheels → twist → collision
//! → integrate → time → sensors. The same scene, seed and inputs give
//! bit-identical states, which [`World::digest`] makes checkable.
//!
//! This file holds the state and the step; beside it, `collision.rs` (is a
//! footprint free), `scanning.rs` (the Hokuyo's beams and points) and
//! `digest.rs` (the state in one word) each add their part of `World`'s
//! methods.

mod collision;
mod digest;
pub mod frames;
pub mod grid;
pub mod objects;
pub mod raycast;
pub mod reference;
mod scanning;
pub mod signals;
pub mod slip;
mod velocity;
pub mod youbot;

pub use digest::StateWords;
pub use scanning::{sensor_point, SensorBeams};
pub use signals::Signals;

use std::collections::BTreeMap;
use std::sync::Arc;

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
pub use simx_geometry::wrap_yaw;
use simx_geometry::Rotation;
use simx_scenes::{Pose2, RobotModel, Scene, Shape, Vec2};

use crate::error::{Error, Result};
use frames::{planar_frame, Frame};
use grid::{Dedup, SpatialGrid};
use objects::{object_table, Object, ObjectKind, PartRole, ARM_REST, CENTER_HEIGHT};
use raycast::{BeamFan, CastScratch, Primitive, RayCaster};
use slip::SlipNoise;
use youbot::{approach, twist_from_wheels, BodyTwist, WheelSpeeds, MAX_WHEEL_ACCELERATION};

/// The integer signal that switches the Hokuyo: 0 off, 1 one scan, 2 continuous.
pub const HOKUYO_SIGNAL: &str = "handle_xy_sensor";

/// One robot's dynamic state.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Model.
    pub model: RobotModel,
    /// Pose of `youBot_center` in the world.
    pub pose: Pose2,
    /// Pose of `youBot_center` before the latest step (velocities are the
    /// difference over the step).
    pub previous_pose: Pose2,
    /// Target joint speeds of the wheels (fl, rl, rr, fr), rad/s.
    pub wheel_targets: WheelSpeeds,
    /// Actual joint speeds of the wheels, rad/s.
    pub wheel_speeds: WheelSpeeds,
    /// Wheel joint angles, wrapped to (−π, π], radians (the encoders: the
    /// rotation the wheels were driven through, slip or not).
    pub wheel_angles: WheelSpeeds,
    /// Target velocities sent to the arm joints, rad/s (stored; the arm holds its pose).
    pub arm_targets: [f64; 5],
    /// Body twist applied in the last step (with slip, the perturbed one
    /// that moved the body, not the wheels' kinematics).
    pub twist: BodyTwist,
    /// Number of contacts: steps where motion was blocked after a free step.
    pub collisions: u64,
    /// Whether the last step's motion was blocked.
    pub in_contact: bool,
    /// The latest scan, if the Hokuyo has been handled.
    pub scan: Option<Scan>,
}

/// One Hokuyo scan.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// Step after which it was taken.
    pub step: u64,
    /// World position of the sensor origin, metres.
    pub origin: Vec2,
    /// Robot yaw when taken, radians.
    pub yaw: f64,
    /// Distance from the sensor origin per beam, metres; the maximum range where nothing was hit.
    pub ranges: Vec<f64>,
}

/// The simulated world.
#[derive(Debug, Clone)]
pub struct World {
    scene: Arc<Scene>,
    seed: u64,
    objects: Vec<Object>,
    names: BTreeMap<String, usize>,
    caster: RayCaster,
    statics: Vec<Shape>,
    static_grid: SpatialGrid,
    fan: BeamFan,
    robots: Vec<Robot>,
    steps: u64,
    rng: ChaCha8Rng,
    /// Wheel slip, if the scene has any (its own random stream).
    slip: Option<SlipNoise>,
    /// Signals set by clients.
    pub signals: Signals,
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    cast: CastScratch,
    dynamic: Vec<Primitive>,
    dedup: Dedup,
    near: Vec<u32>,
}

impl World {
    /// A fresh world for `scene`, with its random number generator seeded by `seed`.
    pub fn new(scene: Arc<Scene>, seed: u64) -> World {
        let objects = object_table(&scene);
        let mut names = BTreeMap::new();
        for (i, o) in objects.iter().enumerate() {
            names.entry(o.name.clone()).or_insert(i);
        }
        let statics: Vec<Shape> = scene.shapes().copied().collect();
        let boxes: Vec<_> = statics.iter().map(Shape::aabb).collect();
        let robots = scene
            .robots
            .iter()
            .map(|r| Robot {
                model: r.model,
                pose: r.start,
                previous_pose: r.start,
                wheel_targets: [0.0; 4],
                wheel_speeds: [0.0; 4],
                wheel_angles: [0.0; 4],
                arm_targets: [0.0; 5],
                twist: BodyTwist::default(),
                collisions: 0,
                in_contact: false,
                scan: None,
            })
            .collect();
        let laser = scene.laser;
        World {
            caster: RayCaster::new(&statics),
            static_grid: SpatialGrid::new(&boxes),
            statics,
            fan: BeamFan::new(laser.beams as usize, laser.field_of_view, laser.range),
            objects,
            names,
            robots,
            steps: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            slip: scene.slip.map(|c| SlipNoise::new(c, seed)),
            seed,
            signals: Signals::default(),
            scratch: Scratch::default(),
            scene,
        }
    }

    /// The scene this world was built from.
    pub fn scene(&self) -> &Arc<Scene> {
        &self.scene
    }

    /// The seed the world was created with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Fixed time step, seconds.
    pub fn time_step(&self) -> f64 {
        self.scene.time_step
    }

    /// Number of steps taken since creation.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulation time, seconds (steps × time step).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.scene.time_step
    }

    /// The robots, in scene order.
    pub fn robots(&self) -> &[Robot] {
        &self.robots
    }

    /// The beam layout of every robot's Hokuyo.
    pub fn beam_fan(&self) -> &BeamFan {
        &self.fan
    }

    /// All named objects; a handle is an index into this list.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The handle of the object with this V-REP name. Accepts a leading path
    /// separator (`/youBot`) as newer CoppeliaSim clients send.
    pub fn handle_of(&self, name: &str) -> Result<i32> {
        let plain = name.rsplit('/').next().unwrap_or(name);
        self.names
            .get(plain)
            .map(|i| *i as i32)
            .ok_or_else(|| Error::UnknownName(name.to_string()))
    }

    /// The object behind `handle`.
    pub fn object(&self, handle: i32) -> Result<&Object> {
        usize::try_from(handle)
            .ok()
            .and_then(|i| self.objects.get(i))
            .ok_or(Error::UnknownHandle(handle))
    }

    /// The robot index a handle belongs to, if it is a robot part.
    pub fn robot_of(&self, handle: i32) -> Result<Option<usize>> {
        Ok(match self.object(handle)?.kind {
            ObjectKind::RobotPart { robot, .. } => Some(robot),
            _ => None,
        })
    }

    /// World frame of an object.
    pub fn frame_of(&self, handle: i32) -> Result<Frame> {
        Ok(match self.object(handle)?.kind {
            ObjectKind::RobotPart { robot, local, .. } => {
                let p = self.robots[robot].pose;
                planar_frame(p.x, p.y, CENTER_HEIGHT, p.yaw) * local
            }
            ObjectKind::Obstacle { frame, .. } => frame,
            ObjectKind::Dummy => Frame::identity(),
        })
    }

    /// Frame of `handle` relative to `relative_to` (−1 = the world).
    pub fn relative_frame(&self, handle: i32, relative_to: i32) -> Result<Frame> {
        let f = self.frame_of(handle)?;
        if relative_to == -1 {
            return Ok(f);
        }
        Ok(self.frame_of(relative_to)?.inverse() * f)
    }

    fn joint(&self, handle: i32) -> Result<(usize, PartRole)> {
        let o = self.object(handle)?;
        match o.kind {
            ObjectKind::RobotPart {
                robot,
                role: role @ (PartRole::Wheel(_) | PartRole::Arm(_) | PartRole::HokuyoJoint(_)),
                ..
            } => Ok((robot, role)),
            _ => Err(Error::WrongKind {
                handle,
                name: o.name.clone(),
                expected: "a joint",
            }),
        }
    }

    /// Set a joint's target velocity, rad/s. Wheels follow it within the
    /// acceleration limit; the arm and the Hokuyo joints store it and hold their pose.
    pub fn set_joint_target_velocity(&mut self, handle: i32, velocity: f64) -> Result<()> {
        if !velocity.is_finite() {
            return Err(Error::NotFinite {
                what: "joint target velocity",
                value: velocity,
            });
        }
        let (robot, role) = self.joint(handle)?;
        let r = &mut self.robots[robot];
        match role {
            PartRole::Wheel(k) => r.wheel_targets[k] = velocity,
            PartRole::Arm(k) => r.arm_targets[k] = velocity,
            _ => {}
        }
        Ok(())
    }

    /// A joint's position, radians (wheels wrap to (−π, π]).
    pub fn joint_position(&self, handle: i32) -> Result<f64> {
        let (robot, role) = self.joint(handle)?;
        Ok(match role {
            PartRole::Wheel(k) => self.robots[robot].wheel_angles[k],
            PartRole::Arm(k) => ARM_REST[k],
            PartRole::HokuyoJoint(k) => self.fan_half_angle() * if k == 0 { -1.0 } else { 1.0 },
            _ => unreachable!("joint() only returns joints"),
        })
    }

    fn fan_half_angle(&self) -> f64 {
        self.scene.laser.field_of_view / 4.0
    }

    /// The robot and sensor index (0 or 1) of a Hokuyo vision sensor handle.
    pub fn hokuyo_sensor(&self, handle: i32) -> Result<(usize, usize)> {
        let o = self.object(handle)?;
        match o.kind {
            ObjectKind::RobotPart {
                robot,
                role: PartRole::Hokuyo(k),
                ..
            } => Ok((robot, k)),
            _ => Err(Error::WrongKind {
                handle,
                name: o.name.clone(),
                expected: "a vision sensor",
            }),
        }
    }

    /// Become a copy of `other`, stepping as it would. Of a world of the
    /// same scene ([`World::same_scene`]) only the dynamic state is taken
    /// (the robots, the step count, the generators, the signals), and this
    /// world's static geometry and scratch buffers are kept.
    pub fn copy_state_from(&mut self, other: &World) {
        if !self.same_scene(other) {
            *self = other.clone();
            return;
        }
        self.seed = other.seed;
        self.robots.clone_from(&other.robots);
        self.steps = other.steps;
        self.rng.clone_from(&other.rng);
        self.slip.clone_from(&other.slip);
        self.signals.clone_from(&other.signals);
    }

    /// Whether both worlds were made for the same scene (the same
    /// [`Arc`]), and so share their static geometry.
    pub fn same_scene(&self, other: &World) -> bool {
        Arc::ptr_eq(&self.scene, &other.scene)
    }

    /// Advance exactly one time step.
    pub fn step(&mut self) {
        let dt = self.scene.time_step;
        for i in 0..self.robots.len() {
            self.move_robot(i, dt);
        }
        self.steps += 1;
        let mode = self.signals.ints().get(HOKUYO_SIGNAL).copied().unwrap_or(0);
        if mode >= 1 {
            for i in 0..self.robots.len() {
                self.scan_robot(i);
            }
            if mode == 1 {
                self.signals.set_int(HOKUYO_SIGNAL, 0);
            }
        }
    }

    fn move_robot(&mut self, i: usize, dt: f64) {
        let r = &self.robots[i];
        let speeds = approach(r.wheel_speeds, r.wheel_targets, MAX_WHEEL_ACCELERATION * dt);
        let start = r.pose;
        let was_in_contact = r.in_contact;
        let twist = twist_from_wheels(speeds);
        let moving = twist.vx != 0.0 || twist.vy != 0.0 || twist.omega != 0.0;
        let twist = match &mut self.slip {
            Some(slip) if moving => slip.perturb(twist, dt),
            _ => twist,
        };
        let mut pose = start;
        let mut blocked = false;
        if moving {
            let full = integrate(start, twist, dt);
            if self.footprint_free(i, full) {
                pose = full;
            } else {
                blocked = true;
                // Largest free fraction of the step, by bisection (start is free).
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..12 {
                    let mid = 0.5 * (lo + hi);
                    if self.footprint_free(i, integrate(start, twist, dt * mid)) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                pose = integrate(start, twist, dt * lo);
            }
        }
        let r = &mut self.robots[i];
        r.wheel_speeds = speeds;
        for (angle, speed) in r.wheel_angles.iter_mut().zip(speeds) {
            *angle = wrap_joint(*angle + speed * dt);
        }
        r.twist = twist;
        r.previous_pose = start;
        r.pose = Pose2 {
            yaw: wrap_yaw(pose.yaw),
            ..pose
        };
        if blocked && !was_in_contact {
            r.collisions += 1;
        }
        r.in_contact = blocked;
    }
}

/// Pose after moving with a constant body twist for `dt` seconds (midpoint rule).
pub fn integrate(p: Pose2, t: BodyTwist, dt: f64) -> Pose2 {
    let v = Rotation::from_angle(p.yaw + 0.5 * t.omega * dt).apply([t.vx, t.vy]);
    Pose2 {
        x: p.x + v[0] * dt,
        y: p.y + v[1] * dt,
        yaw: p.yaw + t.omega * dt,
    }
}

fn wrap_joint(a: f64) -> f64 {
    wrap_yaw(a)
}

#[cfg(test)]
mod tests;
