//! One start: a fresh embedded server on the scene with the robot's start
//! replaced, the robot turning on the spot and driving a little
//! ([`crate::motion`]), and the particle filter fed
//! each step with the wheel encoders' increment and every k-th step with
//! the laser scan, through the remote API as `simx-explore --pose` reads
//! them. The simulator's pose only scores the estimate.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use simx_client::trs::{
    start_youbot_with_hokuyo, vrchk, youbot_drive, youbot_hokuyo, youbot_stop, YoubotHandles,
};
use simx_client::{OpMode, ReturnCode, Simx};
use simx_estimation::kinematics::{Mecanum, WheelEncoders};
use simx_estimation::likelihood::{LikelihoodField, OccupancyMap};
use simx_estimation::mcl::{Mcl, MclConfig};
use simx_estimation::Pose;
use simx_geometry::angdiff;
use simx_scenes::{Pose2, Scene};
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

use crate::convergence::{is_converged, ConvergenceClock};
use crate::motion::{ahead, Phase, Schedule, TURN_COMMAND};

/// What every start shares.
#[derive(Debug, Clone)]
pub struct Setup<'a> {
    /// The scene (with the slip asked for) whose first robot is placed.
    pub scene: &'a Scene,
    /// Where the global filter draws its particles.
    pub prior: &'a OccupancyMap,
    /// The known map's likelihood field.
    pub field: &'a LikelihoodField,
    /// The filter's settings.
    pub config: MclConfig,
    /// Simulated seconds per start.
    pub max_sim_time: f64,
    /// Scans are weighed every this many steps.
    pub update_every: u64,
    /// The turn, and the drive after it.
    pub schedule: Schedule,
}

/// How one start went.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The pose the robot started at (the truth, never told the filter).
    pub start: Pose2,
    /// First simulated time from which the estimate stayed converged to the end.
    pub t_converge_s: Option<f64>,
    /// The estimate at the end.
    pub estimate: Pose,
    /// Its position error, metres.
    pub error_m: f64,
    /// Its heading error, degrees (signed, estimate − truth).
    pub error_deg: f64,
    /// The particles' RMS distance from the estimate at the end, metres.
    pub spread_m: f64,
    /// Simulated seconds run.
    pub sim_time_s: f64,
    /// Contacts of the robot with the scene (the drive stops short of them).
    pub collisions: u32,
    /// Wall-clock seconds for the start, server included.
    pub wall_time_s: f64,
}

/// Runs one start with the filter's random draws seeded by `seed`.
pub fn run_start(setup: &Setup<'_>, start: Pose2, seed: u64) -> anyhow::Result<Outcome> {
    let wall = Instant::now();
    let mut scene = setup.scene.clone();
    let robot = scene.robots.first_mut().context("the scene has no robot")?;
    // The server has no simxSetObjectPosition: the scene's start is the robot's.
    robot.start = start;
    let name = robot.name.clone();
    let server = embedded_server(Arc::new(scene))?;
    let mut simx = Simx::start(
        &server.addr().to_string(),
        true,
        Duration::from_secs(10),
        "simx-localise",
    )
    .context("connecting to the embedded server")?;
    let outcome = localise(&mut simx, setup, &name, seed);
    simx.finish();
    server.stop().context("stopping the embedded server")?;
    let mut outcome = outcome?;
    outcome.start = start;
    outcome.wall_time_s = wall.elapsed().as_secs_f64();
    Ok(outcome)
}

/// A lockstep server for one client.
fn embedded_server(scene: Arc<Scene>) -> anyhow::Result<EmbeddedServer> {
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    config.sim.client_timeout = Duration::from_secs(60);
    config.sim.sync_clients = 1;
    EmbeddedServer::start(config).context("starting the embedded server")
}

/// The robot's handle, then the TRS start-up (as `simx-explore`'s) in
/// synchronous mode.
fn start_robot(simx: &mut Simx, robot: &str) -> anyhow::Result<(i32, YoubotHandles)> {
    let (rc, body) = simx.get_object_handle(robot, OpMode::OneshotWait);
    vrchk(rc, false, "simxGetObjectHandle")?;
    let suffix = robot.find('#').map_or("", |i| &robot[i..]);
    let handles = start_youbot_with_hokuyo(simx, suffix)?;
    vrchk(simx.synchronous(true), false, "simxSynchronous")?;
    Ok((body, handles))
}

/// The motion of [`Schedule`], with the filter following it.
fn localise(simx: &mut Simx, setup: &Setup<'_>, robot: &str, seed: u64) -> anyhow::Result<Outcome> {
    let (body, mut handles) = start_robot(simx, robot)?;
    let dt = simx.time_step();
    let steps = (setup.max_sim_time / dt).round().max(1.0) as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut mcl = Mcl::global(setup.prior, setup.field.clone(), setup.config, &mut rng)?;
    let (mut encoders, base) = (WheelEncoders::new(), Mecanum::default());
    let mut clock = ConvergenceClock::default();
    let mut last = (Pose::default(), 0.0, 0.0);
    let (way, mut phase, mut command) = (ahead(&base), Phase::Turning, (0.0, TURN_COMMAND));
    for step in 1..=steps {
        handles = youbot_drive(simx, handles, command.0, 0.0, command.1)?;
        vrchk(simx.synchronous_trigger(), false, "simxSynchronousTrigger")?;
        let mut travel = 0.0;
        if let Some(wheels) = wheel_angles(simx, &handles)? {
            let inc = base.body_motion(encoders.increments(wheels)?);
            travel = libm::hypot(inc[0], inc[1]);
            mcl.predict(inc, &mut rng)?;
        }
        let (points, hits) = robot_frame_scan(simx, &handles);
        if step % setup.update_every == 0 {
            mcl.update(&points, &hits, &mut rng)?;
        }
        let t = step as f64 * dt;
        let (next, forw_back_vel, rot_vel) =
            setup.schedule.step(phase, t, (&points, &hits), travel, way);
        (phase, command) = (next, (forw_back_vel, rot_vel));
        let estimate = mcl.estimate().pose;
        let truth = true_pose(simx, &handles)?;
        let error_m = libm::hypot(estimate[0] - truth[0], estimate[1] - truth[1]);
        let error_deg = angdiff(estimate[2], truth[2]).to_degrees();
        clock.observe(t, is_converged(error_m, error_deg));
        last = (estimate, error_m, error_deg);
    }
    let _ = youbot_stop(simx, handles);
    let (rc, collisions) = simx.get_collision_count(body);
    vrchk(rc, false, "simxGetCollisionCount")?;
    let (estimate, error_m, error_deg) = last;
    Ok(Outcome {
        start: Pose2::default(),
        t_converge_s: clock.converged_since(),
        estimate,
        error_m,
        error_deg,
        spread_m: mcl.estimate().spread,
        sim_time_s: steps as f64 * dt,
        collisions: collisions.max(0) as u32,
        wall_time_s: 0.0,
    })
}

/// The four wheel joint angles (fl, rl, rr, fr); `None` while a stream has
/// not delivered its first value.
fn wheel_angles(simx: &mut Simx, h: &YoubotHandles) -> anyhow::Result<Option<[f64; 4]>> {
    let mut angles = [0.0; 4];
    for (angle, joint) in angles.iter_mut().zip(h.wheel_joints) {
        let (rc, q) = simx.get_joint_position(joint, OpMode::Buffer);
        if rc == ReturnCode::NOVALUE {
            return Ok(None);
        }
        vrchk(rc, false, "simxGetJointPosition")?;
        *angle = q;
    }
    Ok(Some(angles))
}

/// This step's scan in the `youBot_center` frame.
fn robot_frame_scan(simx: &mut Simx, h: &YoubotHandles) -> (Vec<[f64; 2]>, Vec<bool>) {
    let (pts, hits) = youbot_hokuyo(simx, h, OpMode::Buffer, None);
    (pts.iter().map(|q| [q[0], q[1]]).collect(), hits)
}

/// `youBot_center`'s true planar pose (streamed since `youbot_init`): only
/// to score the estimate.
fn true_pose(simx: &mut Simx, h: &YoubotHandles) -> anyhow::Result<Pose> {
    let (rc, p) = simx.get_object_position(h.reference, -1, OpMode::Buffer);
    vrchk(rc, false, "simxGetObjectPosition")?;
    let (rc, e) = simx.get_object_orientation(h.reference, -1, OpMode::Buffer);
    vrchk(rc, false, "simxGetObjectOrientation")?;
    Ok([p[0], p[1], e[2]])
}
