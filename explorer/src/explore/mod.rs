//! The thesis control loop of section 6.6, ported: scan, target, pathfind,
//! path_check, rotate, forward, until no reachable frontier is left.
//!
//! Every stage and decision of the MATLAB code is kept, including its
//! quirks: a target is a free sample next to an unknown one in the
//! flattened meshgrid list, a path is followed up to its second-to-last
//! roadmap node, and more than 10 failed plans end the run. Deviations are
//! options, the thesis behaviour being the default, except where noted on
//! [`ExploreConfig`]. Two guards are not in the thesis: a turn or drive
//! that a contact blocks backs away first ([`escape`]), and a move that
//! makes no progress is given up ([`stall`]).
//!
//! An [`Explorer`] is the loop's state; [`Explorer::tick`] runs one step of
//! it ([`stage`] says which stage runs when). [`explore`] runs it to the end.

mod clearance;
mod config;
mod drive;
mod escape;
mod estimator;
mod grid_planner;
mod live_map;
mod picture;
mod plan;
mod plan_map;
mod pose_error;
mod pose_source;
mod report;
mod scan;
mod score;
mod stage;
mod stall;
mod target;
mod teammates;
mod turn_guard;
mod walls;

use std::time::Instant;

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use simx_client::trs::{start_youbot_with_hokuyo, vrchk, youbot_drive, youbot_stop, YoubotHandles};
use simx_client::{ClientError, OpMode, Simx};
use simx_geometry::{dist, Vec2};

use crate::error::{ExploreError, Result};
use crate::mapping::OccupancyGrid;
use crate::planning::thesis_mesh;

pub use config::{ExploreConfig, FrontierRule};
pub use estimator::{Estimate, PoseChoice, PoseEstimator, Scan};
pub use grid_planner::{grid_path, planner_grid, prune, PlannerChoice};
pub use pose_error::TrajectoryError;
pub use report::{Exploration, FinishReason, Observer, PlanTime, StepView, TrajectoryPoint};
pub use score::{coverage, ground_truth, map_error, time_to};
pub use stage::StageName;

use escape::MotionWatch;
use pose_source::PoseSource;
use stage::{Stage, Sweep};
use stall::ProgressWatch;
use teammates::Teammates;

/// Run the thesis loop on `simx` (already connected) until it ends.
pub fn explore(simx: &mut Simx, cfg: &ExploreConfig) -> Result<Exploration> {
    Explorer::start(simx, cfg)?.run(&mut ())
}

/// [`explore`], with `observer` told of every step.
pub fn explore_observed(
    simx: &mut Simx,
    cfg: &ExploreConfig,
    observer: &mut dyn Observer,
) -> Result<Exploration> {
    Explorer::start(simx, cfg)?.run(observer)
}

/// The planar pose the loop last read (see [`pose_source`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Pose {
    /// `youBot_center`'s x and y, world metres.
    pos: Vec2,
    /// Its yaw, radians.
    yaw: f64,
}

/// What the loop sends `youbot_drive` every step (the TRS toolbox's
/// `forwBackVel`, `leftRightVel`, `rotVel`). The values persist from step to
/// step: the thesis keeps the last `forwBackVel` while it turns.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Command {
    forw_back_vel: f64,
    left_right_vel: f64,
    rot_vel: f64,
}

/// What the run has done so far.
#[derive(Debug, Clone, Default)]
struct Record {
    steps: u64,
    scans: u64,
    plans: u64,
    plan_failures: u64,
    plan_time: PlanTime,
    path_length_m: f64,
    stalls: u64,
    escapes: u64,
    trajectory: Vec<TrajectoryPoint>,
    coverage_curve: Vec<(f64, f64)>,
}

/// The thesis loop's state, driving one robot.
pub struct Explorer<'a> {
    simx: &'a mut Simx,
    cfg: &'a ExploreConfig,
    wall: Instant,
    robot: i32,
    handles: YoubotHandles,
    team: Teammates,
    rng: ChaCha8Rng,
    /// The map, with the scan whose mapping waits for the next step.
    map: live_map::LiveMap,
    /// The thesis's meshgrid of candidate targets.
    mesh: Vec<Vec2>,
    /// The simulation's time step, seconds.
    dt: f64,
    stage: Stage,
    /// Where the pose comes from (`--pose`).
    source: PoseSource,
    pose: Pose,
    command: Command,
    /// The yaw of the previous turning step (MATLAB's `prev_ori`).
    previous_yaw: f64,
    /// Failed plans since the last success (MATLAB's `finish`).
    failures: usize,
    /// Grid mode: targets visited or failed, not chosen again.
    visited: Vec<Vec2>,
    motion: MotionWatch,
    progress: ProgressWatch,
    /// Escapes since the loop last ended a step choosing a target.
    target_escapes: u32,
    /// What the live view is shown besides the map (see [`picture`]).
    picture: picture::Picture,
    /// The last plan's D*, replanned when the next plan has its goal.
    dstar: grid_planner::KeptDstar,
    record: Record,
}

impl<'a> Explorer<'a> {
    /// Find the robot, start the simulation, initialise the youBot and its
    /// laser as the TRS toolbox does, find the teammates, and go synchronous.
    pub fn start(simx: &'a mut Simx, cfg: &'a ExploreConfig) -> Result<Explorer<'a>> {
        let wall = Instant::now();
        let suffix = cfg.robot.find('#').map_or("", |i| &cfg.robot[i..]);
        let (rc, robot) = simx.get_object_handle(&cfg.robot, OpMode::OneshotWait);
        if !rc.is_ok() {
            return Err(ExploreError::UnknownRobot {
                robot: cfg.robot.clone(),
                scene: simx.scene_name().into(),
            });
        }
        let handles = start_youbot_with_hokuyo(simx, suffix)?;
        let team = if cfg.avoid_peers {
            Teammates::find(simx, &cfg.robot, cfg.pose != PoseChoice::Truth)?
        } else {
            Teammates::default()
        };
        vrchk(simx.synchronous(true), false, "simxSynchronous")?;
        let dt = simx.time_step();
        Ok(Explorer {
            simx,
            cfg,
            wall,
            robot,
            handles,
            team,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            map: live_map::LiveMap::new(OccupancyGrid::new(cfg.grid), cfg.keep_hits),
            mesh: thesis_mesh(&cfg.grid, cfg.mesh_step),
            dt,
            stage: Stage::Scan(Sweep::Start),
            source: PoseSource::default(),
            pose: Pose::default(),
            command: Command::default(),
            previous_yaw: 0.0,
            failures: 0,
            visited: Vec::new(),
            motion: MotionWatch::default(),
            progress: ProgressWatch::default(),
            target_escapes: 0,
            picture: picture::Picture::default(),
            dstar: grid_planner::KeptDstar::default(),
            record: Record::default(),
        })
    }

    /// Tick until the loop ends, telling `observer` of every step; then
    /// stop the robot and report. On an error the robot is stopped too, if
    /// the server can still be told.
    pub fn run(mut self, observer: &mut dyn Observer) -> Result<Exploration> {
        let finished = loop {
            match self.tick() {
                Ok(Some(reason)) => break reason,
                Ok(None) => observer.step(&self.view()),
                Err(e) => {
                    // Leave the robot at rest for whoever steps the world on.
                    let handles = std::mem::take(&mut self.handles);
                    let _ = youbot_stop(self.simx, handles);
                    return Err(e);
                }
            }
        };
        observer.finished();
        Ok(self.finish(finished))
    }

    /// One step of the loop: the stages due (see [`stage`]), the guards,
    /// then `youbot_drive` and a synchronous trigger. `Some` once the loop
    /// has ended (then nothing is sent).
    pub fn tick(&mut self) -> Result<Option<FinishReason>> {
        self.check_connection()?;
        let now = self.sim_time();
        if now >= self.cfg.max_sim_time {
            self.stage = Stage::End(FinishReason::MaxSimTime);
        }
        self.run_stages(now)?;
        if let Stage::End(reason) = self.stage {
            return Ok(Some(reason));
        }
        self.escape_guard(now)?;
        self.stall_guard(now);
        self.drive_and_step()?;
        Ok(None)
    }

    /// What an observer sees now.
    pub fn view(&self) -> StepView<'_> {
        StepView {
            robot: &self.cfg.robot,
            stage: self.stage.name(),
            steps: self.record.steps,
            sim_time_s: self.sim_time(),
            map: self.map.settled(),
            reachable: self.cfg.truth.as_ref().map(|(_, r)| r.as_slice()),
        }
    }

    /// Simulation time, seconds: the steps taken so far.
    fn sim_time(&self) -> f64 {
        self.record.steps as f64 * self.dt
    }

    /// Run the current stage, and the ones it hands over to later in the
    /// thesis's order.
    fn run_stages(&mut self, now: f64) -> Result<()> {
        let mut next_order = 0;
        while self.stage.order() >= next_order && !matches!(self.stage, Stage::End(_)) {
            next_order = self.stage.order() + 1;
            let stage = std::mem::replace(&mut self.stage, Stage::Scan(Sweep::Start));
            self.stage = match stage {
                Stage::Scan(sweep) => self.scan(sweep)?,
                Stage::Target(wait) => self.target(wait, now),
                Stage::Pathfind { target, chosen_on } => self.pathfind(target, chosen_on)?,
                Stage::PathCheck(route) => self.path_check(route, now)?,
                Stage::Rotate { route, heading } => self.rotate(route, heading)?,
                Stage::Forward {
                    route,
                    blocked_since,
                } => self.forward(route, blocked_since, now)?,
                Stage::Escape { escape, resume } => self.escape(escape, resume, now)?,
                end @ Stage::End(_) => end,
            };
        }
        Ok(())
    }

    fn check_connection(&self) -> Result<()> {
        if self.simx.get_connection_id() == -1 {
            let reason = self.simx.lost_reason().unwrap_or_else(|| "lost".into());
            return Err(ClientError::Disconnected(reason).into());
        }
        Ok(())
    }

    /// `youBot_center`'s streamed position and Euler angles: the truth,
    /// which only `--pose truth` drives on (else it is only scored).
    fn true_pose_reading(&mut self) -> Result<([f64; 3], [f64; 3])> {
        let reference = self.handles.reference;
        let (rc, p) = self.simx.get_object_position(reference, -1, OpMode::Buffer);
        vrchk(rc, true, "simxGetObjectPosition")?;
        let (rc, e) = self
            .simx
            .get_object_orientation(reference, -1, OpMode::Buffer);
        vrchk(rc, true, "simxGetObjectOrientation")?;
        Ok((p, e))
    }

    /// [`Explorer::pose_reading`], kept as the robot's pose.
    fn read_pose(&mut self) -> Result<([f64; 3], [f64; 3])> {
        let (p, e) = self.pose_reading()?;
        self.pose = Pose {
            pos: [p[0], p[1]],
            yaw: e[2],
        };
        Ok((p, e))
    }

    /// Send the command, trigger the step, and record the pose it led to.
    fn drive_and_step(&mut self) -> Result<()> {
        let Command {
            forw_back_vel,
            left_right_vel,
            rot_vel,
        } = self.command;
        let handles = std::mem::take(&mut self.handles);
        self.handles = youbot_drive(self.simx, handles, forw_back_vel, left_right_vel, rot_vel)?;
        // The scan's mapping and the score run while the server steps.
        let mut rc = self.simx.send_synchronous_trigger();
        if rc.is_ok() {
            self.map.settle();
            self.score_coverage(self.record.steps + 1);
            rc = self.simx.await_synchronous_trigger();
        }
        self.check_connection()?;
        vrchk(rc, false, "simxSynchronousTrigger")?;
        self.record.steps += 1;
        let t = self.sim_time();
        self.update_estimate()?;
        let estimate = self.current_estimate()?;
        if let Some(e) = estimate.filter(|_| !self.team.is_empty()) {
            self.publish_pose(&e);
        }
        if let Ok((p, e)) = self.true_pose_reading() {
            if let Some(last) = self.record.trajectory.last() {
                self.record.path_length_m += dist([last.x, last.y], [p[0], p[1]]);
            }
            self.record.trajectory.push(TrajectoryPoint {
                t,
                x: p[0],
                y: p[1],
                yaw: e[2],
                estimate,
            });
        }
        Ok(())
    }

    /// Tell the teammates the robot's estimated pose (see [`teammates`]);
    /// it goes out with the next step's commands.
    fn publish_pose(&mut self, estimate: &Estimate) {
        let [x, y, yaw] = estimate.pose;
        let bytes = teammates::pose_bytes([x, y], yaw);
        let name = teammates::pose_signal(&self.cfg.robot);
        self.simx.set_string_signal(&name, &bytes, OpMode::Oneshot);
    }

    /// Every 20th step, the coverage after step `step` (scored against the
    /// ground truth, when the run has one), on the map as it is now.
    fn score_coverage(&mut self, step: u64) {
        if let Some((_, reach)) = &self.cfg.truth {
            if step % 20 == 0 {
                let t = step as f64 * self.dt;
                let covered = coverage(self.map.grid(), reach);
                self.record.coverage_curve.push((t, covered));
            }
        }
    }

    /// Stop the robot, read the world's digest and contacts, and report.
    fn finish(mut self, finished: FinishReason) -> Exploration {
        let handles = std::mem::take(&mut self.handles);
        let _ = youbot_stop(self.simx, handles);
        let (_, _, world_digest) = self.simx.get_digest(OpMode::OneshotWait);
        let collisions = self.simx.get_collision_count(self.robot).1;
        let sim_time_s = self.sim_time();
        let mut record = self.record;
        if let Some((_, reach)) = &self.cfg.truth {
            record
                .coverage_curve
                .push((sim_time_s, coverage(self.map.grid(), reach)));
        }
        Exploration {
            map: self.map.into_grid(),
            finished,
            sim_time_s,
            wall_time_s: self.wall.elapsed().as_secs_f64(),
            steps: record.steps,
            scans: record.scans,
            plans: record.plans,
            plan_failures: record.plan_failures,
            plan_reuses: self.dstar.reuses,
            plan_time: record.plan_time,
            path_length_m: record.path_length_m,
            collisions,
            stalls: record.stalls,
            escapes: record.escapes,
            trajectory: record.trajectory,
            coverage_curve: record.coverage_curve,
            world_digest,
        }
    }
}

/// Maps the unit tests of several stages share.
#[cfg(test)]
pub(crate) mod test_maps {
    use simx_scenes::GridSpec;

    use crate::mapping::{Cell, OccupancyGrid};

    /// A 6 m × 4 m map, known free for x < 0 (walls along y = ±1.9), unknown beyond.
    pub fn half_known() -> OccupancyGrid {
        let mut m = OccupancyGrid::new(GridSpec::new([-3.0, -2.0], 6.0, 4.0, 10.0));
        for r in 0..m.spec.rows {
            for c in 0..m.spec.cols {
                let p = m.spec.cell_center(c, r);
                if p[0] < 0.0 {
                    let wall = p[1].abs() > 1.9;
                    m.set_cell(c, r, if wall { Cell::Occupied } else { Cell::Free });
                }
            }
        }
        m
    }
}
