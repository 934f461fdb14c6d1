//! The thesis control loop of section 6.6, ported: scan, target, pathfind,
//! path_check, rotate, forward, until no reachable frontier is left.
//!
//! Every stage and decision of the MATLAB code is kept, including its
//! quirks (algorithms.md §6): a target is a free sample next to an unknown
//! one in the flattened meshgrid list, a path is followed up to its
//! second-to-last roadmap node, and more than 10 failed plans end the run.
//! Deviations are options, the thesis behaviour being the default, except
//! where noted on [`ExploreConfig`].

use std::io::IsTerminal;
use std::time::Instant;

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use simx_client::{ClientError, OpMode};
use simx_geometry::{bearing, Frame, Rotation};
use simx_scenes::{GridSpec, GroundTruth, Scene, Vec2};

use crate::error::{ExploreError, Result};
use crate::mapping::{Cell, OccupancyGrid};
// MATLAB's name for it, as in the thesis code.
use crate::planning::dist as pdist;
use crate::planning::{grid_frontiers, randi, thesis_candidates, thesis_mesh, Prm};
use simx_client::trs::{
    transform, vrchk, youbot_drive, youbot_hokuyo, youbot_hokuyo_init, youbot_init, YoubotHandles,
};
use simx_client::Simx;

/// How targets are chosen (`simx-explore --frontier`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FrontierRule {
    /// The thesis loop as written: the flattened-list rule on the 0.08 m meshgrid.
    Thesis,
    /// The fixed loop: 8-neighbour frontier clusters, the path-nearest reachable one.
    Grid,
}

impl FrontierRule {
    /// The rule's name, as `--frontier` takes it and summaries give it.
    pub fn as_str(self) -> &'static str {
        match self {
            FrontierRule::Thesis => "thesis",
            FrontierRule::Grid => "grid",
        }
    }
}

/// The thesis's constants (the defaults) and the options around them.
#[derive(Debug, Clone)]
pub struct ExploreConfig {
    /// V-REP name of the robot to drive.
    pub robot: String,
    /// Seed of the explorer's RNG (target draws, PRM samples).
    pub seed: u64,
    /// The map: 16 m × 16 m at 10 cells/m from (−8, −8) in the thesis.
    pub grid: GridSpec,
    /// Target rule.
    pub frontier: FrontierRule,
    /// Stop with an error after this much simulated time, seconds.
    pub max_sim_time: f64,
    /// Inflation of the copy used for targets, metres (thesis 0.2).
    pub target_inflation: f64,
    /// Inflation of the copy the PRM plans on, metres (thesis 0.4).
    pub plan_inflation: f64,
    /// PRM nodes (thesis 400).
    pub prm_nodes: usize,
    /// PRM connection distance, metres (thesis 1.5).
    pub prm_connection_distance: f64,
    /// Meshgrid step for the thesis frontier rule, metres (thesis 0.08).
    pub mesh_step: f64,
    /// Random candidates drawn per target (thesis 10).
    pub random_candidates: usize,
    /// From this many failures on, a random candidate is taken (thesis: finish < 6 draws the nearest).
    pub random_after_failures: usize,
    /// More failures than this end the run (thesis 10).
    pub max_failures: usize,
    /// Rotation is done when the heading error is below this, radians (thesis 0.1°).
    pub heading_tolerance: f64,
    /// …and the yaw changed less than this in the last step, radians (thesis 0.01°).
    pub settle_tolerance: f64,
    /// forwBackVel = −gain × distance (thesis 0.6).
    pub forward_gain: f64,
    /// An intermediate waypoint is reached within this distance, metres (thesis 0.05).
    pub waypoint_tolerance: f64,
    /// The thesis moves only if `100·rotVel < 0.6·distance`, which lets any
    /// clockwise error pass; with `true` (the default) the test uses |rotVel|,
    /// so the robot never drives while turning hard either way.
    pub heading_check_abs: bool,
    /// The thesis keeps the last `forwBackVel` while it turns towards the
    /// next waypoint, so the robot creeps (about 3 cm/s) during every turn;
    /// with `true` it stops driving while it turns (grid mode sets this).
    pub stop_while_turning: bool,
    /// The thesis follows a path only up to its second-to-last roadmap node
    /// (so a three-point path does not move the robot at all); with `true`
    /// the robot drives on to the goal (grid mode sets this).
    pub follow_to_goal: bool,
    /// Keep clear of the other youBots of the scene (found by their V-REP
    /// names `youBot`, `youBot#0`, …): their positions are streamed; the
    /// robot does not drive towards one closer than
    /// [`ExploreConfig::peer_distance`]; laser hits on them are not mapped;
    /// plans go around them. Not in the thesis, which drove one robot.
    pub avoid_peers: bool,
    /// Centre-to-centre distance below which the robot does not drive
    /// towards a peer that stands in its way, metres.
    pub peer_distance: f64,
    /// A robot stopped by a teammate in its way plans again, around the
    /// teammate where it stands, after waiting this long (seconds of
    /// simulated time) times one plus its rank in the team (`youBot` 0,
    /// `youBot#0` 1, …): of two robots that block each other, the first
    /// gives way first.
    pub peer_wait: f64,
    /// A rotation or drive that makes no progress for this long (seconds of
    /// simulated time) is given up: the path counts as failed and the robot
    /// scans again. Not in the thesis, where the loop would wait forever;
    /// it fires only for a robot that is stuck against something or has
    /// waited that long for a teammate to clear its way.
    pub stall_timeout: f64,
    /// Grid mode plans only where the disc of this radius (metres) stays
    /// clear of unknown cells, so the robot never drives or turns into an
    /// obstacle it has not seen (default: the youBot's 0.353 m footprint
    /// radius plus one 0.1 m cell for the map's quantisation).
    pub unknown_clearance: f64,
    /// Draw one `plan_NNN.png` per plan into this directory.
    pub plot_dir: Option<std::path::PathBuf>,
    /// Print progress on stderr.
    pub progress: bool,
    /// Scene ground truth for live coverage (progress line, t90/t99).
    pub truth: Option<(GroundTruth, Vec<bool>)>,
}

impl ExploreConfig {
    /// The thesis defaults for `robot`.
    pub fn thesis(robot: &str, seed: u64) -> ExploreConfig {
        ExploreConfig {
            robot: robot.into(),
            seed,
            grid: GridSpec::thesis(),
            frontier: FrontierRule::Thesis,
            max_sim_time: 7200.0,
            target_inflation: 0.2,
            plan_inflation: 0.4,
            prm_nodes: 400,
            prm_connection_distance: 1.5,
            mesh_step: 0.08,
            random_candidates: 10,
            random_after_failures: 6,
            max_failures: 10,
            heading_tolerance: 0.1f64.to_radians(),
            settle_tolerance: 0.01f64.to_radians(),
            forward_gain: 0.6,
            waypoint_tolerance: 0.05,
            heading_check_abs: true,
            stop_while_turning: false,
            follow_to_goal: false,
            avoid_peers: true,
            peer_distance: 1.1,
            peer_wait: 3.0,
            stall_timeout: 20.0,
            unknown_clearance: simx_scenes::RobotModel::YouBot.footprint_radius() + 0.1,
            plot_dir: None,
            progress: false,
            truth: None,
        }
    }
}

/// Why the exploration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FinishReason {
    /// No candidate left (thesis: "Unable to find target, mapping ended").
    NoCandidates,
    /// More than `max_failures` failed plans in a row (thesis: "Map finished").
    Failures,
    /// `max_sim_time` was reached.
    MaxSimTime,
}

impl FinishReason {
    /// Text for summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            FinishReason::NoCandidates => "no_candidates",
            FinishReason::Failures => "plan_failures",
            FinishReason::MaxSimTime => "max_sim_time",
        }
    }

    /// True for the thesis's own ends.
    pub fn is_thesis_end(self) -> bool {
        self != FinishReason::MaxSimTime
    }
}

/// One pose sample of the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryPoint {
    /// Simulation time, seconds.
    pub t: f64,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Yaw, radians.
    pub yaw: f64,
}

/// What an exploration produced.
#[derive(Debug, Clone)]
pub struct Exploration {
    /// The final map.
    pub map: OccupancyGrid,
    /// Why it ended.
    pub finished: FinishReason,
    /// Simulation time, seconds.
    pub sim_time_s: f64,
    /// Wall time, seconds.
    pub wall_time_s: f64,
    /// Steps triggered.
    pub steps: u64,
    /// Completed 360° scans.
    pub scans: u64,
    /// Plans attempted.
    pub plans: u64,
    /// Distance driven, metres.
    pub path_length_m: f64,
    /// Contacts reported by the server.
    pub collisions: i32,
    /// Moves given up after [`ExploreConfig::stall_timeout`] without progress.
    pub stalls: u64,
    /// Times a turn or drive was blocked by a contact and the robot backed away first.
    pub escapes: u64,
    /// Pose after every step.
    pub trajectory: Vec<TrajectoryPoint>,
    /// Coverage over time, (sim time, coverage), when ground truth was given.
    pub coverage_curve: Vec<(f64, f64)>,
    /// World digest after the last step.
    pub world_digest: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Scan,
    Target,
    Pathfind,
    PathCheck,
    Rotate,
    Forward,
    /// Backing away from a contact that blocks a turn (then the turn again)
    /// or a drive (then a new plan).
    Escape,
}

impl Stage {
    fn name(self) -> &'static str {
        match self {
            Stage::Scan => "scan",
            Stage::Target => "target",
            Stage::Pathfind => "pathfind",
            Stage::PathCheck => "path_check",
            Stage::Rotate => "rotate",
            Stage::Forward => "forward",
            Stage::Escape => "escape",
        }
    }
}

/// Corke's `angdiff(a, b)`: a − b wrapped to [−π, π).
pub fn angdiff(a: f64, b: f64) -> f64 {
    use std::f64::consts::PI;
    (a - b + PI).rem_euclid(2.0 * PI) - PI
}

/// Share of `reachable` cells the map marks free.
pub fn coverage(map: &OccupancyGrid, reachable: &[bool]) -> f64 {
    let total = reachable.iter().filter(|r| **r).count();
    if total == 0 {
        return 0.0;
    }
    let covered = map
        .cells()
        .iter()
        .zip(reachable)
        .filter(|(c, r)| **r && **c == Cell::Free)
        .count();
    covered as f64 / total as f64
}

/// Share of the map's known cells, farther than 0.1 m from every obstacle
/// boundary (by their centre), that disagree with the ground truth.
pub fn map_error(map: &OccupancyGrid, truth: &GroundTruth) -> f64 {
    let spec = map.spec;
    let (mut known, mut wrong) = (0usize, 0usize);
    for r in 0..spec.rows {
        for c in 0..spec.cols {
            let cell = map.get(c, r);
            if cell == Cell::Unknown {
                continue;
            }
            let p = spec.cell_center(c, r);
            if truth.distance_to_boundary(p) < 0.1 {
                continue;
            }
            known += 1;
            let occupied =
                truth.spec == spec && truth.occupied[spec.index(c, r)] || truth.clearance(p) <= 0.0;
            if occupied != (cell == Cell::Occupied) {
                wrong += 1;
            }
        }
    }
    if known == 0 {
        0.0
    } else {
        wrong as f64 / known as f64
    }
}

/// Ground truth and reachable free cells of `scene` for robot `robot` on `spec`.
pub fn ground_truth(
    scene: &Scene,
    robot: &str,
    spec: GridSpec,
) -> Option<(GroundTruth, Vec<bool>)> {
    let r = scene.robots.iter().find(|r| r.name == robot)?;
    let truth = GroundTruth::rasterise(scene, spec);
    let reach = truth.reachable_free([r.start.x, r.start.y]);
    Some((truth, reach))
}

/// Run the thesis loop on `simx` (already connected) until it ends.
pub fn explore(simx: &mut Simx, cfg: &ExploreConfig) -> Result<Exploration> {
    let wall = Instant::now();
    let suffix = cfg
        .robot
        .find('#')
        .map_or("", |i| &cfg.robot[i..])
        .to_string();
    let (rc, robot_handle) = simx.get_object_handle(&cfg.robot, OpMode::OneshotWait);
    if !rc.is_ok() {
        return Err(ExploreError::UnknownRobot {
            robot: cfg.robot.clone(),
            scene: simx.scene_name().into(),
        });
    }
    vrchk(
        simx.start_simulation(OpMode::OneshotWait),
        false,
        "simxStartSimulation",
    )?;
    let mut h: YoubotHandles = youbot_init(simx, &suffix)?;
    h = youbot_hokuyo_init(simx, h)?;
    let (peers, rank) = if cfg.avoid_peers {
        find_peers(simx, &cfg.robot)?
    } else {
        (Vec::new(), 0)
    };
    vrchk(simx.synchronous(true), false, "simxSynchronous")?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut map = OccupancyGrid::new(cfg.grid);
    let mesh = thesis_mesh(&cfg.grid, cfg.mesh_step);
    let dt = simx.time_step();
    let tty = std::io::stderr().is_terminal();

    let (mut forw_back_vel, mut left_right_vel, mut rot_vel) = (0.0, 0.0, 0.0);
    let mut prev_ori = 0.0;
    let mut stage = Stage::Scan;
    let mut scan_stage = 0;
    let (mut temp_angle1, mut temp_angle2) = (0.0, 0.0);
    let mut path: Vec<Vec2> = Vec::new();
    let mut path_stage = 1usize;
    let mut finish = 0usize;
    let mut target: Vec2 = [0.0, 0.0];
    let mut theta = 0.0;
    let mut pos: Vec2 = [0.0, 0.0];
    let mut yaw: f64 = 0.0;
    // (sim time, position, yaw) when the robot last moved noticeably.
    let mut progress: (f64, Vec2, f64) = (0.0, pos, 0.0);
    let mut blacklist: Vec<Vec2> = Vec::new();
    // Grid mode: the planning map a target was chosen on (teammates blocked), for its plan.
    let mut grid_plan: Option<OccupancyGrid> = None;
    // Grid mode: whether teammates cut off every frontier left; since when the
    // robot has waited for them, and when it looks again (sim time, seconds).
    let mut blocked_by_team = false;
    let mut waiting_since: Option<f64> = None;
    let mut retry_at = 0.0;
    // Sim time since which a teammate has stood in the robot's way.
    let mut blocked_since: Option<f64> = None;
    // (sim time, position, yaw) since which a commanded turn or drive has not moved the robot.
    let mut motion_check: Option<(f64, Vec2, f64)> = None;
    // While backing away from a contact that blocks a move; how many times since the last target.
    let mut escape: Option<Escape> = None;
    let mut target_escapes = 0u32;

    let mut out = Exploration {
        map: map.clone(),
        finished: FinishReason::MaxSimTime,
        sim_time_s: 0.0,
        wall_time_s: 0.0,
        steps: 0,
        scans: 0,
        plans: 0,
        path_length_m: 0.0,
        collisions: 0,
        stalls: 0,
        escapes: 0,
        trajectory: Vec::new(),
        coverage_curve: Vec::new(),
        world_digest: 0,
    };
    let mut last_progress = Instant::now();
    let mut last_stage = None;

    let reference = h.reference;
    let read_pose = |simx: &mut Simx| -> Result<([f64; 3], [f64; 3])> {
        let (rc, p) = simx.get_object_position(reference, -1, OpMode::Buffer);
        vrchk(rc, true, "simxGetObjectPosition")?;
        let (rc, e) = simx.get_object_orientation(reference, -1, OpMode::Buffer);
        vrchk(rc, true, "simxGetObjectOrientation")?;
        Ok((p, e))
    };
    // Nodes left unvisited at the end of a path: the thesis stops two short
    // of its end (MATLAB: `path_stage <= path_stages - 2`, 1-based).
    let skip_last = if cfg.follow_to_goal { 0 } else { 2 };
    let finished = 'run: loop {
        if simx.get_connection_id() == -1 {
            return Err(ClientError::Disconnected(
                simx.lost_reason().unwrap_or_else(|| "lost".into()),
            )
            .into());
        }
        // Simulation time, seconds: the steps taken so far.
        let now = out.steps as f64 * dt;
        if now >= cfg.max_sim_time {
            break 'run FinishReason::MaxSimTime;
        }

        if stage == Stage::Scan {
            let (p, e) = read_pose(simx)?;
            pos = [p[0], p[1]];
            yaw = e[2];
            let trf = transform(p, e);
            let (pts, contacts) = youbot_hokuyo(simx, &h, OpMode::Buffer, Some(&trf));
            let mut poly = Vec::with_capacity(pts.len() + 2);
            poly.push(pos);
            poly.extend(pts.iter().map(|q| [q[0], q[1]]));
            poly.push(pos);
            map.fill_polygon_free(&poly);
            let peer_poses = peer_poses(simx, &peers);
            for (q, hit) in pts.iter().zip(&contacts) {
                // A hit on a teammate is not a wall.
                let on_peer = peer_poses.iter().any(|p| on_footprint(*p, [q[0], q[1]]));
                if *hit && !on_peer {
                    map.set([q[0], q[1]], Cell::Occupied);
                }
            }
            if scan_stage == 0 {
                temp_angle1 = yaw + std::f64::consts::PI;
                scan_stage = 1;
            }
            if scan_stage == 1 {
                rot_vel = angdiff(temp_angle1, yaw);
                if angdiff(temp_angle1, yaw).abs() < cfg.heading_tolerance
                    && angdiff(prev_ori, yaw).abs() < cfg.settle_tolerance
                {
                    rot_vel = 0.0;
                    temp_angle2 = yaw + std::f64::consts::PI;
                    scan_stage = 2;
                }
                prev_ori = yaw;
            }
            if scan_stage == 2 {
                rot_vel = angdiff(temp_angle2, yaw);
                if angdiff(temp_angle2, yaw).abs() < cfg.heading_tolerance
                    && angdiff(prev_ori, yaw).abs() < cfg.settle_tolerance
                {
                    rot_vel = 0.0;
                    stage = Stage::Target;
                    scan_stage = 3;
                    out.scans += 1;
                }
                prev_ori = yaw;
            }
        }

        if stage == Stage::Target && now >= retry_at {
            let inflated = map.inflated(cfg.target_inflation);
            let chosen = match cfg.frontier {
                FrontierRule::Thesis => {
                    let candidate = thesis_candidates(&inflated, &mesh);
                    if candidate.is_empty() {
                        None
                    } else if finish < cfg.random_after_failures {
                        let mut best = candidate[0];
                        let mut best_d = pdist(pos, best);
                        for _ in 0..cfg.random_candidates {
                            let c = candidate[randi(&mut rng, candidate.len())];
                            let d = pdist(pos, c);
                            if best_d > d {
                                best = c;
                                best_d = d;
                            }
                        }
                        Some(best)
                    } else {
                        Some(candidate[randi(&mut rng, candidate.len())])
                    }
                }
                FrontierRule::Grid => {
                    let mut plan = grid_plan_map(&map, cfg, pos);
                    let teammates = peer_positions(simx, &peers);
                    let unblocked = (!teammates.is_empty()).then(|| plan.clone());
                    block_peers(&mut plan, &teammates, pos, cfg);
                    let t = grid_target(&inflated, &plan, pos, &blacklist);
                    // Frontiers that only teammates cut off are waited for, not given up.
                    blocked_by_team = t.is_none()
                        && unblocked.is_some_and(|free| {
                            grid_target(&inflated, &free, pos, &blacklist).is_some()
                        });
                    grid_plan = Some(plan);
                    t
                }
            };
            match chosen {
                Some(t) => {
                    target = t;
                    stage = Stage::Pathfind;
                    waiting_since = None;
                }
                None if blocked_by_team
                    && now - *waiting_since.get_or_insert(now) < cfg.stall_timeout =>
                {
                    forw_back_vel = 0.0;
                    rot_vel = 0.0;
                    retry_at = now + TEAM_RETRY_PERIOD;
                }
                None => {
                    if waiting_since.is_some() {
                        out.stalls += 1;
                    }
                    break 'run FinishReason::NoCandidates;
                }
            }
        }

        if stage == Stage::Pathfind {
            out.plans += 1;
            // Grid mode plans on the map its target was chosen on (same map,
            // same position, teammates already blocked); a new plan for the
            // same target, after a teammate or a contact stopped the robot,
            // builds its own.
            let plan_map = match grid_plan.take() {
                Some(chosen_on) if cfg.frontier == FrontierRule::Grid => chosen_on,
                _ => {
                    let mut fresh = match cfg.frontier {
                        FrontierRule::Thesis => map.inflated(cfg.plan_inflation),
                        FrontierRule::Grid => grid_plan_map(&map, cfg, pos),
                    };
                    block_peers(&mut fresh, &peer_positions(simx, &peers), pos, cfg);
                    fresh
                }
            };
            let prm = Prm::build(
                &plan_map,
                cfg.prm_nodes,
                cfg.prm_connection_distance,
                &mut rng,
            );
            let found = prm.find_path(&plan_map, pos, target);
            if let Some(dir) = &cfg.plot_dir {
                crate::output::plot_plan(
                    dir,
                    out.plans,
                    &map,
                    &prm,
                    found.as_ref().ok().and_then(|p| p.as_deref()),
                    pos,
                    target,
                )?;
            }
            match found {
                Ok(Some(p)) => {
                    if cfg.frontier == FrontierRule::Grid {
                        // Once visited, a target is not chosen again.
                        blacklist.push(target);
                    }
                    path = p;
                    path_stage = 1;
                    scan_stage = 0;
                    stage = Stage::PathCheck;
                    finish = 0;
                }
                _ => {
                    stage = Stage::Target;
                    finish += 1;
                    if cfg.frontier == FrontierRule::Grid {
                        blacklist.push(target);
                    }
                    if finish > cfg.max_failures {
                        break 'run FinishReason::Failures;
                    }
                }
            }
        }

        if stage == Stage::PathCheck {
            // MATLAB: if path_stage <= path_stages - 2 (1-based), i.e. up to the second-to-last node.
            if path_stage + skip_last < path.len() {
                let w = path[path_stage];
                theta = bearing(pos, w) + std::f64::consts::FRAC_PI_2;
                stage = Stage::Rotate;
            } else {
                stage = Stage::Scan;
            }
        }

        if stage == Stage::Rotate {
            let (p, e) = read_pose(simx)?;
            pos = [p[0], p[1]];
            yaw = e[2];
            rot_vel = angdiff(theta, yaw);
            if cfg.stop_while_turning {
                forw_back_vel = 0.0;
            }
            if angdiff(theta, yaw).abs() < cfg.heading_tolerance
                && angdiff(prev_ori, yaw).abs() < cfg.settle_tolerance
            {
                rot_vel = 0.0;
                stage = Stage::Forward;
            }
            prev_ori = yaw;
        }

        if stage == Stage::Forward {
            let (p, e) = read_pose(simx)?;
            pos = [p[0], p[1]];
            yaw = e[2];
            let w = path[path_stage];
            theta = bearing(pos, w) + std::f64::consts::FRAC_PI_2;
            rot_vel = angdiff(theta, yaw);
            let d = pdist(pos, w);
            let turn = if cfg.heading_check_abs {
                rot_vel.abs()
            } else {
                rot_vel
            };
            forw_back_vel = if 100.0 * turn < cfg.forward_gain * d {
                -cfg.forward_gain * d
            } else {
                0.0
            };
            let heading = [w[0] - pos[0], w[1] - pos[1]];
            // In the way: near, ahead, and its keep-out disc across the leg to the waypoint.
            let keep_out = PEER_RADIUS + simx_scenes::RobotModel::YouBot.footprint_radius();
            let blocked = peer_positions(simx, &peers).iter().any(|p| {
                let to = [p[0] - pos[0], p[1] - pos[1]];
                let along = to[0] * heading[0] + to[1] * heading[1];
                pdist(*p, pos) < cfg.peer_distance
                    && along > 0.0
                    && segment_distance(*p, pos, w) < keep_out
            });
            if blocked {
                forw_back_vel = 0.0;
            }
            if path_stage + skip_last + 1 == path.len() {
                if forw_back_vel.abs() < 0.001 {
                    forw_back_vel = 0.0;
                    rot_vel = 0.0;
                    path_stage += 1;
                    stage = Stage::PathCheck;
                }
            } else if d < cfg.waypoint_tolerance {
                path_stage += 1;
                stage = Stage::PathCheck;
            }
            if blocked && stage == Stage::Forward {
                let since = *blocked_since.get_or_insert(now);
                if now - since > cfg.peer_wait * (1 + rank) as f64 {
                    // Same target, a new plan around the teammate where it stands.
                    blocked_since = None;
                    stage = Stage::Pathfind;
                }
            } else {
                blocked_since = None;
            }
        }

        if let (Stage::Escape, Some(esc)) = (stage, escape.as_mut()) {
            let (p, e) = read_pose(simx)?;
            pos = [p[0], p[1]];
            yaw = e[2];
            match esc.next_direction(now, pos, yaw) {
                Some(u) => {
                    // World direction to the body frame: forwBackVel is +y, leftRightVel +x.
                    let body = Rotation::from_angle(yaw).apply_inverse(u);
                    left_right_vel = ESCAPE_SPEED * body[0];
                    forw_back_vel = ESCAPE_SPEED * body[1];
                    rot_vel = 0.0;
                }
                None => {
                    forw_back_vel = 0.0;
                    left_right_vel = 0.0;
                    stage = esc.resume;
                    escape = None;
                }
            }
        }

        // A turn that does not turn, or a drive that does not drive: the
        // footprint touches something, and would until the stall guard gives
        // the move up. Back away first.
        let turning = (stage == Stage::Rotate
            || (stage == Stage::Scan && matches!(scan_stage, 1 | 2)))
            && rot_vel.abs() >= 0.05;
        let driving = stage == Stage::Forward && forw_back_vel.abs() >= 0.02;
        if stage == Stage::Target {
            target_escapes = 0;
        }
        // Past a few tries the stall guard gives the move up instead.
        if (turning || driving) && target_escapes < MAX_ESCAPES {
            let (t0, pos0, yaw0) = *motion_check.get_or_insert((now, pos, yaw));
            if angdiff(yaw, yaw0).abs() > 0.5f64.to_radians() || pdist(pos, pos0) > 0.005 {
                motion_check = Some((now, pos, yaw));
            } else if now - t0 >= BLOCKED_AFTER {
                let (p, e) = read_pose(simx)?;
                let trf = transform(p, e);
                let (pts, contacts) = youbot_hokuyo(simx, &h, OpMode::Buffer, Some(&trf));
                let mut near: Vec<Vec2> = pts
                    .iter()
                    .zip(&contacts)
                    .filter(|(_, hit)| **hit)
                    .map(|(q, _)| [q[0], q[1]])
                    .collect();
                near.extend(peer_positions(simx, &peers));
                let away = away_from_nearest(&map, &near, pos);
                tracing::debug!(robot = %cfg.robot, ?stage, x = pos[0], y = pos[1], ?away, "move blocked: backing away");
                motion_check = None;
                out.escapes += 1;
                target_escapes += 1;
                // A blocked turn is tried again; a blocked drive plans anew from where it backed to.
                let resume = if driving { Stage::Pathfind } else { stage };
                escape = Some(Escape::new(resume, now, pos, away));
                stage = Stage::Escape;
                rot_vel = 0.0;
            }
        } else {
            motion_check = None;
        }

        // Stall guard: a move that makes no progress is given up (see ExploreConfig::stall_timeout).
        let moving = matches!(stage, Stage::Rotate | Stage::Forward | Stage::Escape)
            || (stage == Stage::Scan && matches!(scan_stage, 1 | 2));
        if !moving
            || pdist(pos, progress.1) > 0.01
            || angdiff(yaw, progress.2).abs() > 1f64.to_radians()
        {
            progress = (now, pos, yaw);
        } else if now - progress.0 > cfg.stall_timeout {
            tracing::warn!(robot = %cfg.robot, ?stage, x = pos[0], y = pos[1], "no progress: giving the move up");
            out.stalls += 1;
            forw_back_vel = 0.0;
            rot_vel = 0.0;
            progress = (now, pos, yaw);
            if let (Stage::Escape, Some(esc)) = (stage, escape.take()) {
                stage = esc.resume;
                left_right_vel = 0.0;
            }
            if stage == Stage::Scan {
                stage = Stage::Target;
                scan_stage = 3;
                out.scans += 1;
            } else {
                finish += 1;
                if cfg.frontier == FrontierRule::Grid {
                    blacklist.push(target);
                }
                stage = Stage::Scan;
                scan_stage = 0;
            }
        }
        h = youbot_drive(simx, h, forw_back_vel, left_right_vel, rot_vel)?;
        let rc = simx.synchronous_trigger();
        if simx.get_connection_id() == -1 {
            return Err(ClientError::Disconnected(
                simx.lost_reason().unwrap_or_else(|| "lost".into()),
            )
            .into());
        }
        vrchk(rc, false, "simxSynchronousTrigger")?;
        out.steps += 1;
        if let Ok((p, e)) = read_pose(simx) {
            let last = out.trajectory.last().map(|t| [t.x, t.y]);
            if let Some(l) = last {
                out.path_length_m += pdist(l, [p[0], p[1]]);
            }
            out.trajectory.push(TrajectoryPoint {
                t: out.steps as f64 * dt,
                x: p[0],
                y: p[1],
                yaw: e[2],
            });
        }
        if let Some((_, reach)) = &cfg.truth {
            if out.steps % 20 == 0 {
                out.coverage_curve
                    .push((out.steps as f64 * dt, coverage(&map, reach)));
            }
        }
        if cfg.progress {
            let changed = last_stage != Some(stage);
            if (tty && last_progress.elapsed().as_millis() >= 200) || (!tty && changed) {
                let cov = cfg.truth.as_ref().map(|(_, r)| coverage(&map, r));
                let t = out.steps as f64 * dt;
                let rtf = t / wall.elapsed().as_secs_f64().max(1e-9);
                let cov_text = cov.map_or("-".to_string(), |c| format!("{:.1}%", 100.0 * c));
                if tty {
                    eprint!(
                        "\r{}: explored {cov_text} | sim {t:.1} s | {rtf:.0}x real time | {:<10}",
                        cfg.robot,
                        stage.name()
                    );
                } else {
                    eprintln!(
                        "{}: stage {} | explored {cov_text} | sim {t:.1} s | {rtf:.0}x real time",
                        cfg.robot,
                        stage.name()
                    );
                }
                last_progress = Instant::now();
            }
            last_stage = Some(stage);
        }
    };
    if cfg.progress && tty {
        eprintln!();
    }
    let _ = youbot_drive(simx, h, 0.0, 0.0, 0.0);
    let (_, _, digest) = simx.get_digest(OpMode::OneshotWait);
    out.world_digest = digest;
    out.collisions = simx.get_collision_count(robot_handle).1;
    out.finished = finished;
    out.map = map;
    out.sim_time_s = out.steps as f64 * dt;
    out.wall_time_s = wall.elapsed().as_secs_f64();
    if let Some((_, reach)) = &cfg.truth {
        out.coverage_curve
            .push((out.sim_time_s, coverage(&out.map, reach)));
    }
    Ok(out)
}

/// Radius around a teammate's centre that plans keep clear of (before the
/// planning inflation), metres: the youBot's footprint radius of 0.353 m
/// plus a margin.
const PEER_RADIUS: f64 = 0.45;

/// Handles of the `youBot_center` of every other youBot in the scene,
/// found by V-REP's copy names (`youBot`, `youBot#0`, `youBot#1`, … up to
/// the first missing copy), with their poses streaming; and the rank of
/// `me` in that order (how many teammates come before it).
fn find_peers(simx: &mut Simx, me: &str) -> Result<(Vec<i32>, usize)> {
    let mut peers = Vec::new();
    let mut rank = None;
    for k in -1i32.. {
        let suffix = if k < 0 {
            String::new()
        } else {
            format!("#{k}")
        };
        let name = format!("youBot{suffix}");
        let (rc, _) = simx.get_object_handle(&name, OpMode::OneshotWait);
        if !rc.is_ok() {
            if k < 0 {
                continue; // the original may be absent while copies exist
            }
            break;
        }
        if name == me {
            rank = Some(peers.len());
            continue;
        }
        let (rc, center) =
            simx.get_object_handle(&format!("youBot_center{suffix}"), OpMode::OneshotWait);
        vrchk(rc, false, "simxGetObjectHandle(youBot_center)")?;
        vrchk(
            simx.get_object_position(center, -1, OpMode::Streaming).0,
            true,
            "simxGetObjectPosition(peer)",
        )?;
        vrchk(
            simx.get_object_orientation(center, -1, OpMode::Streaming).0,
            true,
            "simxGetObjectOrientation(peer)",
        )?;
        peers.push(center);
    }
    let rank = rank.unwrap_or(peers.len());
    Ok((peers, rank))
}

/// Distance from `p` to the segment from `a` to `b`, metres.
fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let u = if len2 > 0.0 {
        (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    pdist(p, [a[0] + u * ab[0], a[1] + u * ab[1]])
}

/// Latest streamed (x, y) of each peer.
fn peer_positions(simx: &mut Simx, peers: &[i32]) -> Vec<Vec2> {
    peers
        .iter()
        .filter_map(|&h| match simx.get_object_position(h, -1, OpMode::Buffer) {
            (rc, p) if rc.is_ok() => Some([p[0], p[1]]),
            _ => None,
        })
        .collect()
}

/// Latest streamed (x, y, yaw) of each peer.
fn peer_poses(simx: &mut Simx, peers: &[i32]) -> Vec<[f64; 3]> {
    peers
        .iter()
        .filter_map(|&h| {
            let (rc, p) = simx.get_object_position(h, -1, OpMode::Buffer);
            let (rc2, e) = simx.get_object_orientation(h, -1, OpMode::Buffer);
            (rc.is_ok() && rc2.is_ok()).then_some([p[0], p[1], e[2]])
        })
        .collect()
}

/// True if `q` lies on the footprint of a youBot at `pose` (3 cm margin for
/// the laser's point quantisation).
fn on_footprint(pose: [f64; 3], q: Vec2) -> bool {
    let half = simx_scenes::RobotModel::YouBot.footprint_half_extents();
    let [lx, ly] = Frame::new([pose[0], pose[1]], pose[2]).to_local(q);
    lx.abs() <= half[0] + 0.03 && ly.abs() <= half[1] + 0.03
}

/// The cells of `spec` whose centres lie within `radius` metres of `center`
/// (none if `center` is off the grid).
fn cells_in_disc(spec: &GridSpec, center: Vec2, radius: f64) -> Vec<(usize, usize)> {
    let Some((c0, r0)) = spec.cell_of(center) else {
        return Vec::new();
    };
    let n = (radius * spec.resolution).ceil() as i64 + 1;
    let mut cells = Vec::new();
    for dr in -n..=n {
        for dc in -n..=n {
            let (c, r) = (c0 as i64 + dc, r0 as i64 + dr);
            if c < 0 || r < 0 || c as usize >= spec.cols || r as usize >= spec.rows {
                continue;
            }
            let (c, r) = (c as usize, r as usize);
            if pdist(spec.cell_center(c, r), center) <= radius {
                cells.push((c, r));
            }
        }
    }
    cells
}

/// A commanded turn or drive that has not moved the robot for this long
/// (seconds of simulated time) is blocked by a contact.
const BLOCKED_AFTER: f64 = 1.0;
/// Escapes tried per target before the stall guard is left to give the move up.
const MAX_ESCAPES: u32 = 3;
/// Speed of backing away, metres per second (`youbot_drive` units: m/s of
/// the body, before its ramp).
const ESCAPE_SPEED: f64 = 0.1;
/// Backing away is done once the robot is this far from where it began, metres.
const ESCAPE_DISTANCE: f64 = 0.12;
/// A direction that has not moved the robot 1 cm in this long (seconds) is
/// blocked too: the next one is tried.
const PROBE_TIME: f64 = 0.5;
/// Distance from the robot's centre to the nearest occupied cell centre
/// at which it can turn on the spot, metres: the footprint's circumradius
/// (0.353 m), half a cell (the wall's face may lie that much nearer) and a margin.
const TURN_CLEARANCE: f64 = 0.44;

/// Backing away from a contact that blocks a turn or a drive ([`Stage::Escape`]).
///
/// The laser sees 240°, so the contact may be out of sight, behind the
/// robot. Directions are tried in turn until one moves the robot
/// [`ESCAPE_DISTANCE`]: straight away from the nearest obstacle known
/// within reach of the turn (if any), then, in the body frame, ahead
/// (body −y, the laser's view axis), ahead and to each side, and to each side.
#[derive(Debug, Clone, Copy)]
struct Escape {
    /// The stage to go back to.
    resume: Stage,
    /// Where the robot began, world metres.
    start: Vec2,
    /// World direction away from the nearest known obstacle.
    away: Option<Vec2>,
    /// The direction being tried, and when and where its try began.
    probe: usize,
    probe_since: f64,
    probe_from: Vec2,
}

/// Body-frame directions an [`Escape`] tries after the known way out.
const ESCAPE_PROBES: [Vec2; 5] = [
    [0.0, -1.0],
    [
        std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
    ],
    [
        -std::f64::consts::FRAC_1_SQRT_2,
        -std::f64::consts::FRAC_1_SQRT_2,
    ],
    [1.0, 0.0],
    [-1.0, 0.0],
];

impl Escape {
    fn new(resume: Stage, now: f64, pos: Vec2, away: Option<Vec2>) -> Escape {
        Escape {
            resume,
            start: pos,
            away,
            probe: if away.is_some() { 0 } else { 1 },
            probe_since: now,
            probe_from: pos,
        }
    }

    /// The world direction to move in now, or `None` when done (far enough
    /// away, or every direction tried).
    fn next_direction(&mut self, now: f64, pos: Vec2, yaw: f64) -> Option<Vec2> {
        if pdist(pos, self.start) >= ESCAPE_DISTANCE {
            return None;
        }
        if now - self.probe_since >= PROBE_TIME {
            if pdist(pos, self.probe_from) < 0.01 {
                self.probe += 1;
            }
            self.probe_since = now;
            self.probe_from = pos;
        }
        if self.probe == 0 {
            return self.away;
        }
        let b = ESCAPE_PROBES.get(self.probe - 1)?;
        Some(Rotation::from_angle(yaw).apply(*b))
    }
}

/// The unit world direction straight away from the nearest of the occupied
/// cells of `map` and the points `near` (laser hits, teammates' centres)
/// that can keep the robot at `pos` from turning on the spot, if any.
fn away_from_nearest(map: &OccupancyGrid, near: &[Vec2], pos: Vec2) -> Option<Vec2> {
    // A teammate's centre counts from two circumradii: two footprints turning.
    let teammate_reach = 2.0 * simx_scenes::RobotModel::YouBot.footprint_radius() + 0.03;
    let points = near
        .iter()
        .copied()
        .filter(|q| pdist(pos, *q) < TURN_CLEARANCE.max(teammate_reach));
    let (d, q) = occupied_near(map, pos, TURN_CLEARANCE)
        .chain(points)
        .map(|q| (pdist(pos, q), q))
        .filter(|(d, _)| *d > 1e-6)
        .min_by(|a, b| a.0.total_cmp(&b.0))?;
    Some([(pos[0] - q[0]) / d, (pos[1] - q[1]) / d])
}

/// While teammates cut off every frontier left, look again this often,
/// seconds of simulated time.
const TEAM_RETRY_PERIOD: f64 = 1.0;

/// Block a disc around each teammate in `plan`: [`PEER_RADIUS`] plus the
/// planning inflation, but never over the robot's own position (or every
/// plan would fail at its start).
fn block_peers(plan: &mut OccupancyGrid, teammates: &[Vec2], pos: Vec2, cfg: &ExploreConfig) {
    for &p in teammates {
        let radius = (PEER_RADIUS + cfg.plan_inflation).min(pdist(p, pos) - 0.15);
        block_disc(plan, p, radius);
    }
}

/// Mark every free cell within `radius` of `center` occupied.
fn block_disc(map: &mut OccupancyGrid, center: Vec2, radius: f64) {
    for (c, r) in cells_in_disc(&map.spec, center, radius) {
        if map.get(c, r) == Cell::Free {
            map.set_cell(c, r, Cell::Occupied);
        }
    }
}

/// The grid mode's planning map: the thesis's inflated copy, minus the cells
/// where the footprint would overlap unknown space, plus the known-free
/// cells right around the robot (so that it can always leave where it is).
fn grid_plan_map(map: &OccupancyGrid, cfg: &ExploreConfig, pos: Vec2) -> OccupancyGrid {
    let mut plan = map.inflated(cfg.plan_inflation);
    let spec = map.spec;
    let n = (cfg.unknown_clearance * spec.resolution).ceil() as i64;
    let reach = cfg.unknown_clearance * spec.resolution;
    let lim = reach * reach;
    let disk: Vec<(i64, i64)> = (-n..=n)
        .flat_map(|dy| (-n..=n).map(move |dx| (dx, dy)))
        .filter(|(dx, dy)| ((dx * dx + dy * dy) as f64) <= lim)
        .collect();
    let (cols, rows) = (spec.cols as i64, spec.rows as i64);
    let inside = |c: i64, r: i64| c >= 0 && r >= 0 && c < cols && r < rows;
    for r in 0..rows {
        for c in 0..cols {
            if map.get(c as usize, r as usize) != Cell::Unknown {
                continue;
            }
            // Only the rim of the unknown region can reach free space.
            let rim = [(1, 0), (-1, 0), (0, 1), (0, -1)].iter().any(|(dc, dr)| {
                inside(c + dc, r + dr)
                    && map.get((c + dc) as usize, (r + dr) as usize) == Cell::Free
            });
            if !rim {
                continue;
            }
            for (dc, dr) in &disk {
                let (x, y) = (c + dc, r + dr);
                if inside(x, y) && plan.get(x as usize, y as usize) == Cell::Free {
                    plan.set_cell(x as usize, y as usize, Cell::Occupied);
                }
            }
        }
    }
    clear_around(&mut plan, map, pos, cfg.plan_inflation);
    plan
}

/// Cells within `radius` of the robot that the raw map knows to be free, and
/// that are no nearer an occupied cell than the robot itself, are made free
/// in the plan map: a robot that ended up inside the inflated band can still
/// plan its way out, but never further in (grid mode only).
fn clear_around(plan: &mut OccupancyGrid, raw: &OccupancyGrid, pos: Vec2, radius: f64) {
    let disc = radius * 0.5 + 0.1;
    // Clearances beyond the band need no clearing; looking that far is enough.
    let horizon = radius + disc;
    let own = obstacle_clearance(raw, pos, horizon).min(radius);
    for (c, r) in cells_in_disc(&plan.spec, pos, disc) {
        if raw.get(c, r) == Cell::Free
            && obstacle_clearance(raw, plan.spec.cell_center(c, r), horizon) >= own
        {
            plan.set_cell(c, r, Cell::Free);
        }
    }
}

/// Distance from `p` to the centre of the nearest occupied cell of `map`,
/// metres, or `horizon` if none is nearer.
fn obstacle_clearance(map: &OccupancyGrid, p: Vec2, horizon: f64) -> f64 {
    occupied_near(map, p, horizon)
        .map(|q| pdist(q, p))
        .fold(horizon, f64::min)
}

/// Centres of the occupied cells of `map` within `radius` metres of `p`.
fn occupied_near(map: &OccupancyGrid, p: Vec2, radius: f64) -> impl Iterator<Item = Vec2> + '_ {
    cells_in_disc(&map.spec, p, radius)
        .into_iter()
        .filter(|&(c, r)| map.get(c, r) == Cell::Occupied)
        .map(|(c, r)| map.spec.cell_center(c, r))
}

/// Grid mode: breadth-first over cells free in `plan` (the planning map of
/// [`grid_plan_map`]), from the robot, to the first cell within 0.8 m of a
/// frontier cluster of `target_map` that is not near an earlier failed or
/// visited target.
fn grid_target(
    target_map: &OccupancyGrid,
    plan: &OccupancyGrid,
    pos: Vec2,
    blacklist: &[Vec2],
) -> Option<Vec2> {
    let spec = plan.spec;
    // Frontiers of the target-inflated copy, as the thesis takes its
    // candidates: the unknown inside and behind obstacles is walled off by
    // the inflated faces, so it never counts as a frontier.
    let clusters = grid_frontiers(target_map, 3);
    if clusters.is_empty() {
        return None;
    }
    // Targets sit in safe space (clear of unknown by the footprint radius)
    // within this distance of a frontier cell.
    let reach_cells = (0.8 * spec.resolution).round() as i64;
    let mut near = vec![false; spec.len()];
    for cluster in &clusters {
        for &(c, r) in cluster {
            for dr in -reach_cells..=reach_cells {
                for dc in -reach_cells..=reach_cells {
                    if dr * dr + dc * dc > reach_cells * reach_cells {
                        continue;
                    }
                    let (x, y) = (c as i64 + dc, r as i64 + dr);
                    if x >= 0 && y >= 0 && (x as usize) < spec.cols && (y as usize) < spec.rows {
                        near[spec.index(x as usize, y as usize)] = true;
                    }
                }
            }
        }
    }
    let (c0, r0) = spec.cell_of(pos)?;
    let mut seen = vec![false; spec.len()];
    let mut queue = std::collections::VecDeque::from([(c0, r0)]);
    seen[spec.index(c0, r0)] = true;
    while let Some((c, r)) = queue.pop_front() {
        let p = spec.cell_center(c, r);
        if near[spec.index(c, r)]
            && pdist(p, pos) > 0.3
            && !blacklist.iter().any(|b| pdist(*b, p) < 0.5)
        {
            return Some(p);
        }
        for (dc, dr) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            let (x, y) = (c as i64 + dc, r as i64 + dr);
            if x < 0 || y < 0 || x as usize >= spec.cols || y as usize >= spec.rows {
                continue;
            }
            let (x, y) = (x as usize, y as usize);
            let i = spec.index(x, y);
            if !seen[i] && plan.get(x, y) == Cell::Free {
                seen[i] = true;
                queue.push_back((x, y));
            }
        }
    }
    None
}

/// Sim time at which the coverage curve first reaches `level`.
pub fn time_to(curve: &[(f64, f64)], level: f64) -> Option<f64> {
    curve.iter().find(|(_, c)| *c >= level).map(|(t, _)| *t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angdiff_is_corkes() {
        use std::f64::consts::PI;
        assert!((angdiff(1.0, 0.5) - 0.5).abs() < 1e-12);
        assert!((angdiff(PI, 0.0) + PI).abs() < 1e-12, "+π wraps to −π");
        assert!((angdiff(-3.0, 3.0) - (2.0 * PI - 6.0)).abs() < 1e-12);
    }

    /// A 6 m × 4 m map, known free for x < 0 (walls along y = ±1.9), unknown beyond.
    fn half_known() -> OccupancyGrid {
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

    #[test]
    fn an_escape_tries_the_known_way_out_then_each_direction_until_one_moves() {
        let yaw = 0.0; // body −y (ahead) is world −y
        let mut e = Escape::new(Stage::Rotate, 10.0, [0.0, 0.0], Some([1.0, 0.0]));
        assert_eq!(e.next_direction(10.0, [0.0, 0.0], yaw), Some([1.0, 0.0]));
        // Not moved within PROBE_TIME: the next direction, ahead.
        let ahead = e
            .next_direction(10.0 + PROBE_TIME, [0.0, 0.0], yaw)
            .unwrap();
        assert!(pdist(ahead, [0.0, -1.0]) < 1e-12, "{ahead:?}");
        // Moving, though not yet far enough: the same direction.
        let t = 10.0 + 2.0 * PROBE_TIME;
        assert_eq!(e.next_direction(t, [0.0, -0.05], yaw), Some(ahead));
        // Far enough: done, and the caller resumes `e.resume`.
        assert_eq!(
            e.next_direction(t + 0.05, [0.0, -ESCAPE_DISTANCE], yaw),
            None
        );
        assert_eq!(e.resume, Stage::Rotate);

        // Nothing known nearby: starts ahead; every direction blocked: gives up.
        let mut e = Escape::new(Stage::Scan, 0.0, [0.0, 0.0], None);
        let mut tries = 0;
        let mut t = 0.0;
        while e.next_direction(t, [0.0, 0.0], yaw).is_some() {
            tries += 1;
            t += PROBE_TIME;
            assert!(tries <= ESCAPE_PROBES.len(), "never gives up");
        }
        assert_eq!(tries, ESCAPE_PROBES.len());
    }

    #[test]
    fn the_way_out_is_away_from_the_nearest_obstacle() {
        let map = half_known();
        // Wall cell centres at y = 1.95: nearest straight above a robot at y = 1.6.
        let away = away_from_nearest(&map, &[], [-1.05, 1.6]).unwrap();
        assert!(pdist(away, [0.0, -1.0]) < 1e-9, "{away:?}");
        // Nothing within reach of a turn in the open; a teammate 0.7 m away is.
        assert_eq!(away_from_nearest(&map, &[], [-1.05, 0.0]), None);
        let away = away_from_nearest(&map, &[[-1.75, 0.0]], [-1.05, 0.0]).unwrap();
        assert!(pdist(away, [1.0, 0.0]) < 1e-9, "{away:?}");
    }

    #[test]
    fn segment_distance_clamps_to_the_ends() {
        let (a, b) = ([0.0, 0.0], [2.0, 0.0]);
        assert!((segment_distance([1.0, 0.5], a, b) - 0.5).abs() < 1e-12);
        assert!((segment_distance([3.0, 0.0], a, b) - 1.0).abs() < 1e-12);
        assert!((segment_distance([-0.3, -0.4], a, b) - 0.5).abs() < 1e-12);
        assert!((segment_distance([1.0, 1.0], a, a) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn teammate_footprint_follows_its_yaw() {
        let pose = [1.0, 2.0, std::f64::consts::FRAC_PI_2];
        // Turned by 90°: the 0.285 m half-length lies along world x.
        assert!(on_footprint(pose, [1.3, 2.0]));
        assert!(!on_footprint(pose, [1.0, 2.3]));
        assert!(on_footprint(pose, [1.0, 2.2]));
        assert!(!on_footprint(pose, [1.5, 2.0]));
    }

    #[test]
    fn grid_plans_keep_a_footprint_away_from_unknown_space() {
        let map = half_known();
        let cfg = ExploreConfig::thesis("youBot", 1);
        let robot = [-2.0, 0.0];
        let plan = grid_plan_map(&map, &cfg, robot);
        // 0.2 m from the unknown edge at x = 0: not plannable; 1 m away: plannable.
        assert_eq!(plan.check([-0.2, 0.0]), Some(Cell::Occupied));
        assert_eq!(plan.check([-1.0, 0.0]), Some(Cell::Free));
        // The walls' inflation (0.4 m) is there too.
        assert_eq!(plan.check([-1.0, 1.6]), Some(Cell::Occupied));
        // A robot standing in a band can still leave it.
        let cornered = [-0.15, 0.0];
        let plan = grid_plan_map(&map, &cfg, cornered);
        assert_eq!(plan.check(cornered), Some(Cell::Free));
    }

    #[test]
    fn a_robot_in_the_wall_band_may_leave_it_but_not_go_deeper() {
        let map = half_known();
        let cfg = ExploreConfig::thesis("youBot", 1);
        // 0.29 m from the nearest wall cell centre (y = 1.95), inside the 0.4 m band.
        let robot = [-1.05, 1.66];
        let plan = grid_plan_map(&map, &cfg, robot);
        assert_eq!(plan.check(robot), Some(Cell::Free));
        assert_eq!(
            plan.check([-1.05, 1.55]),
            Some(Cell::Free),
            "away from the wall"
        );
        assert_eq!(
            plan.check([-1.25, 1.65]),
            Some(Cell::Free),
            "along it, no nearer"
        );
        assert_eq!(
            plan.check([-1.05, 1.75]),
            Some(Cell::Occupied),
            "towards it"
        );
        assert_eq!(
            plan.check([-0.85, 1.85]),
            Some(Cell::Occupied),
            "towards it"
        );
    }

    #[test]
    fn grid_target_is_safe_near_the_frontier_and_skips_the_blacklist() {
        let map = half_known();
        let cfg = ExploreConfig::thesis("youBot", 1);
        let robot = [-2.0, 0.0];
        let inflated = map.inflated(cfg.target_inflation);
        let plan = grid_plan_map(&map, &cfg, robot);
        let t = grid_target(&inflated, &plan, robot, &[]).expect("a frontier target");
        assert_eq!(plan.check(t), Some(Cell::Free), "target {t:?} is plannable");
        assert!(
            t[0] > -0.9 && t[0] < 0.0,
            "within 0.8 m of the frontier: {t:?}"
        );
        let other = grid_target(&inflated, &plan, robot, &[t]).expect("another target");
        assert!(
            pdist(other, t) >= 0.5,
            "{other:?} is not near the blacklisted {t:?}"
        );
        // A fully known room has no frontier.
        let mut known = map.clone();
        for r in 0..known.spec.rows {
            for c in 0..known.spec.cols {
                if known.get(c, r) == Cell::Unknown {
                    known.set_cell(c, r, Cell::Occupied);
                }
            }
        }
        let inflated = known.inflated(cfg.target_inflation);
        let plan = grid_plan_map(&known, &cfg, robot);
        assert_eq!(grid_target(&inflated, &plan, robot, &[]), None);
    }

    #[test]
    fn coverage_and_error_on_a_hand_made_map() {
        let scene = simx_scenes::builtin("empty_room").unwrap();
        let (truth, reach) = ground_truth(&scene, "youBot", GridSpec::thesis()).unwrap();
        let mut map = OccupancyGrid::new(GridSpec::thesis());
        assert_eq!(coverage(&map, &reach), 0.0);
        // Mark the left half of the room free.
        for (i, r) in reach.iter().enumerate() {
            let (c, row) = (i % map.spec.cols, i / map.spec.cols);
            if *r && map.spec.cell_center(c, row)[0] < 0.0 {
                map.set_cell(c, row, Cell::Free);
            }
        }
        assert!((coverage(&map, &reach) - 0.5).abs() < 0.01);
        assert_eq!(map_error(&map, &truth), 0.0);
        // A wrong "occupied" cell in the open counts as an error.
        map.set([-1.0, -1.0], Cell::Occupied);
        assert!(map_error(&map, &truth) > 0.0);
        assert_eq!(time_to(&[(1.0, 0.5), (2.0, 0.95)], 0.9), Some(2.0));
    }
}
