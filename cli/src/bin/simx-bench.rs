//! `simx-bench`: throughput figures of the world, the laser and the lockstep
//! protocol. Human-readable lines go to stderr; the last line of stdout is
//! one JSON object.
//!
//! ```text
//! simx-bench world    [--scene NAME|FILE] [--robots N] [--steps K] [--seed S]
//! simx-bench scan     [--obstacles N] [--field M] [--scans K] [--seed S]
//! simx-bench lockstep [--scene NAME|FILE] [--clients N] [--steps K] [--seed S] [--spin-us U]
//! simx-bench churn    [--connections N]
//! simx-bench signals  [--signals N] [--updates K]
//! simx-bench requests [--scene NAME|FILE] [--repeats R]
//! simx-bench replay   [--scene NAME|FILE] [--steps K]
//! ```

use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use simx_cli::parse;
use simx_client::Simx;
use simx_protocol::{OpMode, ReturnCode};
use simx_scenes::{Bounds, Obstacle, ObstacleKind, Scene, Shape};
use simx_server::world::raycast::{BeamFan, Primitive};
use simx_server::world::reference::ParryCaster;
use simx_server::world::{Scan, World, HOKUYO_SIGNAL};
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

const USAGE: &str =
    "usage: simx-bench world    [--scene NAME|FILE] [--robots N] [--steps K] [--seed S]
       simx-bench scan     [--obstacles N] [--field M] [--scans K] [--seed S]
       simx-bench lockstep [--scene NAME|FILE] [--clients N] [--steps K] [--seed S] [--spin-us U]
       simx-bench churn    [--connections N]
       simx-bench signals  [--signals N] [--updates K]
       simx-bench requests [--scene NAME|FILE] [--repeats R]
       simx-bench replay   [--scene NAME|FILE] [--steps K]";

const HELP: &str = "
Throughput figures; human-readable lines on stderr, one JSON object as the
last line of stdout.

  world     steps of a scene's world with N robots, each scanning every step
            [--scene thesis_room --robots 1 --steps 2000]
  scan      684-ray scans among N seeded random obstacles in an M x M field,
            with parry2d's per-ray BVH measured beside them as a yardstick,
            and the floor of any exact caster (each beam already told what
            it hits) [--obstacles 10 --field 100 --scans 2000]
  lockstep  N synchronous clients over loopback TCP, each checking that it
            sees every step [--clients 1 --steps 10000]
  churn     N connects and disconnects; server memory and open descriptors;
            then the memory of 100 idle connections that each sent one
            10 MiB frame [--connections 10000]
  replay    record a run, then replay it checking every digest [--steps 10000]
  signals   a server holding N integer signals answers a batch of K
            updates to them [--signals 65000 --updates 10000]
  requests  the largest requests a client may send (8,192 calls of one
            kind each), R times per kind, while another client pings:
            how long each takes, and how long the pinger waits at worst
            [--repeats 20]

--seed S seeds every bench [1]; --spin-us U sets how long a lockstep client
spins before it sleeps on a reply [100, or 0 on one core].
";

struct Args {
    scene: String,
    robots: usize,
    steps: u64,
    obstacles: usize,
    /// Side of the square obstacle field, metres.
    field: f64,
    scans: usize,
    clients: usize,
    connections: usize,
    signals: usize,
    updates: usize,
    repeats: usize,
    seed: u64,
    spin_us: Option<u64>,
}

fn main() {
    if let Err(e) = run() {
        eprintln!("simx-bench: {e:#}");
        std::process::exit(2);
    }
}

fn run() -> anyhow::Result<()> {
    simx_cli::init_tracing();
    let mut it = std::env::args().skip(1);
    let Some(bench) = it.next() else {
        bail!("which bench?\n{USAGE}");
    };
    let mut a = Args {
        scene: simx_scenes::DEFAULT_SCENE.into(),
        robots: 1,
        steps: 0,
        obstacles: 10,
        field: 100.0,
        scans: 2000,
        clients: 1,
        connections: 10_000,
        signals: 65_000,
        updates: 10_000,
        repeats: 20,
        seed: 1,
        spin_us: None,
    };
    while let Some(flag) = it.next() {
        match flag.as_str() {
            "--scene" => a.scene = parse(&flag, it.next())?,
            "--robots" => a.robots = parse(&flag, it.next())?,
            "--steps" => a.steps = parse(&flag, it.next())?,
            "--obstacles" => a.obstacles = parse(&flag, it.next())?,
            "--field" => a.field = parse(&flag, it.next())?,
            "--scans" => a.scans = parse(&flag, it.next())?,
            "--clients" => a.clients = parse(&flag, it.next())?,
            "--connections" => a.connections = parse(&flag, it.next())?,
            "--signals" => a.signals = parse(&flag, it.next())?,
            "--updates" => a.updates = parse(&flag, it.next())?,
            "--repeats" => a.repeats = parse(&flag, it.next())?,
            "--seed" => a.seed = parse(&flag, it.next())?,
            "--spin-us" => a.spin_us = Some(parse(&flag, it.next())?),
            "-h" | "--help" => {
                println!("{USAGE}\n{HELP}");
                return Ok(());
            }
            f => bail!("unknown argument {f:?}\n{USAGE}"),
        }
    }
    let report = match bench.as_str() {
        "world" => world_bench(&a)?,
        "scan" => scan_bench(&a)?,
        "lockstep" => lockstep_bench(&a)?,
        "churn" => churn_bench(&a)?,
        "replay" => replay_bench(&a)?,
        "signals" => signals_bench(&a)?,
        "requests" => requests_bench(&a)?,
        "-h" | "--help" => {
            println!("{USAGE}\n{HELP}");
            return Ok(());
        }
        b => bail!("unknown bench {b:?}\n{USAGE}"),
    };
    println!("{report}");
    Ok(())
}

/// A server for `scene` that steps only on triggers, with `tweak` applied to its settings.
fn sync_server(
    scene: Arc<Scene>,
    tweak: impl FnOnce(&mut ServerConfig),
) -> anyhow::Result<EmbeddedServer> {
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    tweak(&mut config);
    Ok(EmbeddedServer::start(config)?)
}

fn median_us(mut samples: Vec<f64>) -> f64 {
    if samples.is_empty() {
        return f64::NAN;
    }
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2] * 1e6
}

/// A wheel target set that makes a youBot drive a slow arc, seeded per robot.
fn arc_targets(rng: &mut ChaCha8Rng) -> [f64; 4] {
    let f = 2.0 + (rng.next_u32() % 400) as f64 / 100.0;
    let r = (rng.next_u32() % 200) as f64 / 100.0 - 1.0;
    [-f + r, -f + r, -f - r, -f - r]
}

fn world_bench(a: &Args) -> anyhow::Result<serde_json::Value> {
    let steps = if a.steps == 0 { 2000 } else { a.steps };
    let base = simx_scenes::load(&a.scene)?;
    let scene = Arc::new(base.with_robots(a.robots, a.seed)?);
    let mut world = World::new(scene.clone(), a.seed);
    world.signals.set_int(HOKUYO_SIGNAL, 2);
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    for r in &scene.robots {
        let suffix = r.name_suffix();
        let targets = arc_targets(&mut rng);
        for (w, t) in ["fl", "rl", "rr", "fr"].iter().zip(targets) {
            let joint = world.handle_of(&format!("rollingJoint_{w}{suffix}"))?;
            world.set_joint_target_velocity(joint, t)?;
        }
    }
    let t0 = Instant::now();
    for _ in 0..steps {
        world.step();
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let steps_per_s = steps as f64 / elapsed;
    let samples: Vec<f64> = (0..a.scans.max(1))
        .map(|k| {
            let t = Instant::now();
            world.scan_robot(k % scene.robots.len());
            t.elapsed().as_secs_f64()
        })
        .collect();
    let scan_us = median_us(samples);
    let collisions: u64 = world.robots().iter().map(|r| r.collisions).sum();
    eprintln!(
        "world {}: {} robots, {steps} steps in {elapsed:.3} s = {steps_per_s:.0} steps/s ({:.1}x real time), scan median {scan_us:.2} us, {collisions} contacts",
        scene.name,
        scene.robots.len(),
        steps_per_s * scene.time_step,
    );
    Ok(json!({
        "bench": "world",
        "scene": scene.name,
        "robots": scene.robots.len(),
        "steps": steps,
        "steps_per_s": steps_per_s,
        "real_time_factor": steps_per_s * scene.time_step,
        "scan_us_median": scan_us,
    }))
}

/// `n` seeded random boxes and cylinders in a `side` × `side` field
/// (metres), with 16 robots placed in free space as viewpoints.
fn obstacle_field(n: usize, side: f64, seed: u64) -> anyhow::Result<Scene> {
    if !(side.is_finite() && side >= 4.0) {
        bail!("--field must be at least 4 m, not {side}");
    }
    let mut scene = simx_scenes::builtin("empty_room")?;
    scene.name = format!("field_{n}");
    let h = side / 2.0;
    scene.bounds = Bounds {
        min: [-h, -h],
        max: [h, h],
    };
    scene.obstacles.clear();
    scene.robots.clear();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    for k in 0..n {
        let center = [unit() * side - h, unit() * side - h];
        let shape = if k % 4 == 3 {
            Shape::Circle {
                center,
                radius: 0.1 + 0.3 * unit(),
            }
        } else {
            Shape::Rect {
                center,
                half_extents: [0.1 + 0.4 * unit(), 0.1 + 0.4 * unit()],
                yaw: unit() * std::f64::consts::PI,
            }
        };
        scene.obstacles.push(Obstacle {
            name: format!("Obstacle{k}"),
            kind: if k % 4 == 3 {
                ObstacleKind::Cylinder
            } else {
                ObstacleKind::Box
            },
            shapes: vec![shape],
        });
    }
    Ok(scene.with_robots(16, seed)?)
}

fn scan_bench(a: &Args) -> anyhow::Result<serde_json::Value> {
    let scene = Arc::new(obstacle_field(a.obstacles, a.field, a.seed)?);
    let mut world = World::new(scene.clone(), a.seed);
    let robots = scene.robots.len();
    for k in 0..robots * 4 {
        world.scan_robot(k % robots); // warm the caches and scratch buffers
    }
    let samples: Vec<f64> = (0..a.scans.max(1))
        .map(|k| {
            let t = Instant::now();
            world.scan_robot(k % robots);
            t.elapsed().as_secs_f64()
        })
        .collect();
    let scan_us = median_us(samples);
    let fan = world.beam_fan();
    let scans: Vec<&Scan> = world
        .robots()
        .iter()
        .filter_map(|r| r.scan.as_ref())
        .collect();
    let hits: usize = scans
        .iter()
        .map(|s| s.ranges.iter().filter(|d| **d < fan.range).count())
        .sum();

    // The yardstick: one ray at a time through parry's BVH, from the same
    // viewpoints. It sees no robots, so beams that hit one may differ.
    let shapes: Vec<Shape> = scene.shapes().copied().collect();
    let parry = ParryCaster::new(&shapes);
    let mut ranges = vec![0.0; fan.len()];
    let mut differing = 0;
    for s in &scans {
        parry.cast_fan(fan, s.origin, s.yaw, &mut ranges);
        differing += ranges
            .iter()
            .zip(&s.ranges)
            .filter(|(p, w)| (*p - *w).abs() > 1e-9)
            .count();
    }
    let parry_samples: Vec<f64> = (0..(a.scans / 10).max(1))
        .map(|k| {
            let s = scans[k % scans.len()];
            let t = Instant::now();
            parry.cast_fan(fan, s.origin, s.yaw, &mut ranges);
            t.elapsed().as_secs_f64()
        })
        .collect();
    let parry_us = median_us(parry_samples);
    let floor_us = oracle_floor_us(&scene, fan, &scans, a.scans);
    let all_beams = scans.len() * fan.len();
    eprintln!(
        "scan: {} obstacles in {f} m x {f} m, {robots} viewpoints, median {scan_us:.2} us per {}-ray scan ({:.0} % of rays hit)",
        a.obstacles,
        fan.len(),
        100.0 * hits as f64 / all_beams as f64,
        f = a.field,
    );
    eprintln!(
        "  parry2d BVH, one ray at a time: median {parry_us:.2} us per scan; {differing} of {all_beams} beams differ (by robots in view)",
    );
    eprintln!(
        "  floor of any exact caster (each beam told what it hits, one intersection each): median {floor_us:.2} us per scan",
    );
    Ok(json!({
        "bench": "scan",
        "obstacles": a.obstacles,
        "field_m": a.field,
        "scan_us_median": scan_us,
        "parry_bvh_scan_us_median": parry_us,
        "oracle_floor_us_median": floor_us,
    }))
}

/// What a scan costs at the least when an oracle has already said which
/// static primitive each beam hits: fill the ranges, turn each hitting beam
/// into the world frame and intersect it with that one primitive. No exact
/// caster can do less work, so this bounds every caster from below. The
/// result is checked against the world's scans (beams that hit a robot are
/// left out, which only lowers the floor).
fn oracle_floor_us(scene: &Scene, fan: &BeamFan, scans: &[&Scan], samples: usize) -> f64 {
    let mut statics = Vec::new();
    for shape in scene.shapes() {
        Primitive::push_shape(shape, &mut statics);
    }
    let world_dir = |(s, c): (f64, f64), j: usize| {
        let d = fan.direction(j);
        [c * d[0] - s * d[1], s * d[0] + c * d[1]]
    };
    // Per viewpoint, (beam, the primitive it hits first).
    let plans: Vec<Vec<(usize, Primitive)>> = scans
        .iter()
        .map(|scan| {
            let (ox, oy) = (scan.origin[0], scan.origin[1]);
            let near: Vec<&Primitive> = statics
                .iter()
                .filter(|p| {
                    let (lo, hi) = p.bounds();
                    let dx = (lo[0] - ox).max(ox - hi[0]).max(0.0);
                    let dy = (lo[1] - oy).max(oy - hi[1]).max(0.0);
                    dx * dx + dy * dy <= fan.range * fan.range
                })
                .collect();
            (0..fan.len())
                .filter(|&j| scan.ranges[j] < fan.range)
                .filter_map(|j| {
                    let w = world_dir(libm::sincos(scan.yaw), j);
                    near.iter()
                        .find(|p| p.ray_hit(scan.origin, w) == Some(scan.ranges[j]))
                        .map(|p| (j, **p))
                })
                .collect()
        })
        .collect();
    let mut ranges = vec![0.0; fan.len()];
    let times: Vec<f64> = (0..samples.max(1))
        .map(|k| {
            let (scan, plan) = (scans[k % scans.len()], &plans[k % scans.len()]);
            let t = Instant::now();
            let rot = libm::sincos(scan.yaw);
            ranges.iter_mut().for_each(|d| *d = fan.range);
            for &(j, p) in plan {
                ranges[j] = p
                    .ray_hit(scan.origin, world_dir(rot, j))
                    .unwrap_or(fan.range);
            }
            std::hint::black_box(&mut ranges);
            let dt = t.elapsed().as_secs_f64();
            for &(j, _) in plan {
                assert_eq!(ranges[j], scan.ranges[j], "the floor reproduces beam {j}");
            }
            dt
        })
        .collect();
    median_us(times)
}

fn lockstep_bench(a: &Args) -> anyhow::Result<serde_json::Value> {
    let steps = if a.steps == 0 { 10_000 } else { a.steps };
    if a.clients == 0 {
        bail!("--clients must be at least 1");
    }
    let base = simx_scenes::load(&a.scene)?;
    let scene = Arc::new(base.with_robots(a.clients, a.seed)?);
    let server = sync_server(scene.clone(), |c| {
        c.sim.client_timeout = Duration::from_secs(30)
    })?;
    let addr = server.addr().to_string();
    let ready = Arc::new(Barrier::new(a.clients + 1));
    let workers: Vec<_> = scene
        .robots
        .iter()
        .enumerate()
        .map(|(k, robot)| {
            let addr = addr.clone();
            let suffix = robot.name_suffix().to_string();
            let ready = ready.clone();
            let seed = a.seed.wrapping_add(k as u64);
            let spin = a.spin_us.map(Duration::from_micros);
            std::thread::spawn(move || lockstep_client(&addr, &suffix, steps, seed, spin, &ready))
        })
        .collect();
    ready.wait();
    let t0 = Instant::now();
    let mut last_steps = Vec::new();
    for w in workers {
        last_steps.push(
            w.join()
                .map_err(|_| anyhow::anyhow!("a client thread panicked"))??,
        );
    }
    let elapsed = t0.elapsed().as_secs_f64();
    server.stop()?;
    let steps_per_s = steps as f64 / elapsed;
    eprintln!(
        "lockstep {}: {} clients x {steps} steps in {elapsed:.3} s = {steps_per_s:.0} steps/s per client, {:.0} client-steps/s; every client saw every step exactly once",
        scene.name,
        a.clients,
        steps_per_s * a.clients as f64,
    );
    Ok(json!({
        "bench": "lockstep",
        "scene": scene.name,
        "clients": a.clients,
        "steps": steps,
        "steps_per_s": steps_per_s,
        "aggregate_steps_per_s": steps_per_s * a.clients as f64,
    }))
}

/// One lockstep client: per step, set its wheels, trigger, and read the
/// pose and a full scan from the buffer. Fails if a step is ever missed or
/// repeated. Returns the last step number it saw.
fn lockstep_client(
    addr: &str,
    suffix: &str,
    steps: u64,
    seed: u64,
    spin: Option<Duration>,
    ready: &Barrier,
) -> anyhow::Result<u64> {
    let check = |rc: ReturnCode, what: &str| -> anyhow::Result<()> {
        if rc != ReturnCode::OK {
            bail!("{what} returned {rc:?}");
        }
        Ok(())
    };
    let mut simx = Simx::start(addr, true, Duration::from_secs(30), "simx-bench")?;
    if let Some(spin) = spin {
        simx.set_spin(spin);
    }
    let handle = |simx: &mut Simx, name: String| -> anyhow::Result<i32> {
        let (rc, h) = simx.get_object_handle(&name, OpMode::OneshotWait);
        check(rc, &name)?;
        Ok(h)
    };
    let reference = handle(&mut simx, format!("youBot_center{suffix}"))?;
    let sensor = handle(&mut simx, format!("fastHokuyo_sensor1{suffix}"))?;
    let mut wheels = [0; 4];
    for (w, name) in wheels.iter_mut().zip(["fl", "rl", "rr", "fr"]) {
        *w = handle(&mut simx, format!("rollingJoint_{name}{suffix}"))?;
    }
    let robot = handle(&mut simx, format!("youBot{suffix}"))?;
    check(simx.claim_robot(robot), "claim_robot")?;
    check(simx.synchronous(true), "synchronous")?;
    check(
        simx.set_integer_signal(HOKUYO_SIGNAL, 2, OpMode::OneshotWait),
        "set_integer_signal",
    )?;
    simx.get_object_position(reference, -1, OpMode::Streaming);
    simx.read_hokuyo(sensor, OpMode::Streaming);
    check(
        simx.start_simulation(OpMode::OneshotWait),
        "start_simulation",
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    ready.wait();
    let mut previous: Option<u64> = None;
    for k in 0..steps {
        // Batch the wheel targets with the trigger: one message, one round trip per step.
        if k % 100 == 0 {
            simx.pause_communication(true);
            for (w, t) in wheels.iter().zip(arc_targets(&mut rng)) {
                simx.set_joint_target_velocity(*w, t * 0.2, OpMode::Oneshot);
            }
        }
        check(simx.synchronous_trigger(), "synchronous_trigger")?;
        simx.pause_communication(false);
        let step = simx
            .get_in_message_info()
            .context("no reply header after a trigger")?
            .step;
        if let Some(p) = previous {
            if step != p + 1 {
                bail!("client {suffix:?} saw step {step} after step {p}");
            }
        }
        previous = Some(step);
        let (rc, _pose) = simx.get_object_position(reference, -1, OpMode::Buffer);
        check(rc, "get_object_position(buffer)")?;
        let (rc, scan) = simx.read_hokuyo(sensor, OpMode::Buffer);
        check(rc, "read_hokuyo(buffer)")?;
        let scan = scan.context("empty scan")?;
        if scan.step != step {
            bail!("scan of step {} read after step {step}", scan.step);
        }
    }
    simx.finish();
    Ok(previous.unwrap_or(0))
}

/// Record a lockstep run of `--steps` steps (one client driving and
/// scanning), then replay the record headless, checking every digest.
fn replay_bench(a: &Args) -> anyhow::Result<serde_json::Value> {
    let steps = if a.steps == 0 { 10_000 } else { a.steps };
    let scene = Arc::new(simx_scenes::load(&a.scene)?);
    let dir = std::env::temp_dir().join(format!("simx-bench-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("run.simxrec");
    let server = sync_server(scene.clone(), |c| c.sim.record = Some(file.clone()))?;
    let addr = server.addr().to_string();
    let ready = Barrier::new(1);
    let t0 = Instant::now();
    lockstep_client(&addr, "", steps, a.seed, None, &ready)?;
    let record_s = t0.elapsed().as_secs_f64();
    server.stop()?;
    let bytes = std::fs::metadata(&file)?.len();
    let t1 = Instant::now();
    let outcome = simx_server::record::replay(&file)?;
    let replay_s = t1.elapsed().as_secs_f64();
    std::fs::remove_dir_all(&dir)?;
    let simx_server::record::ReplayOutcome::Ok { steps: replayed } = outcome else {
        bail!("the replay diverged: {outcome:?}");
    };
    eprintln!(
        "replay {}: recorded {steps} steps in {record_s:.3} s ({} KiB), replayed {replayed} steps with every digest checked in {replay_s:.3} s",
        scene.name,
        bytes / 1024
    );
    Ok(json!({
        "bench": "replay",
        "scene": scene.name,
        "steps": replayed,
        "record_bytes": bytes,
        "replay_s": replay_s,
        "replay_steps_per_s": replayed as f64 / replay_s,
    }))
}

/// Set the integer signals `range` in one request, each to its index, and
/// wait for the answer; returns how long that took.
fn set_signals(simx: &mut Simx, range: std::ops::Range<usize>) -> anyhow::Result<Duration> {
    simx.pause_communication(true);
    for k in range {
        simx.set_integer_signal(&format!("signal{k:07}"), k as i32, OpMode::Oneshot);
    }
    let t = Instant::now();
    simx.pause_communication(false);
    // Answered after the batch, which the server takes first.
    let (rc, _) = simx.get_ping_time();
    if rc != ReturnCode::OK {
        bail!("ping after a batch of signals: {rc:?}");
    }
    Ok(t.elapsed())
}

/// Fill a server with `--signals` integer signals, then time one batch
/// of `--updates` updates to them.
fn signals_bench(a: &Args) -> anyhow::Result<serde_json::Value> {
    let server = sync_server(Arc::new(simx_scenes::load(&a.scene)?), |_| {})?;
    let addr = server.addr().to_string();
    let mut simx = Simx::start(&addr, false, Duration::from_secs(60), "signals")?;
    for start in (0..a.signals).step_by(5000) {
        set_signals(&mut simx, start..(start + 5000).min(a.signals))?;
    }
    let updates = a.updates.min(a.signals).max(1);
    let elapsed = set_signals(&mut simx, 0..updates)?;
    let last = updates - 1;
    let (rc, value) = simx.get_integer_signal(&format!("signal{last:07}"), OpMode::OneshotWait);
    if rc != ReturnCode::OK || value != last as i32 {
        bail!("signal {last} reads {value} ({rc:?})");
    }
    simx.finish();
    server.stop()?;
    let per_update_us = elapsed.as_secs_f64() * 1e6 / updates as f64;
    eprintln!(
        "signals: a batch of {updates} updates among {} signals answered in {:.2} ms ({per_update_us:.2} us per update)",
        a.signals,
        elapsed.as_secs_f64() * 1e3
    );
    Ok(json!({
        "bench": "signals",
        "signals": a.signals,
        "updates": updates,
        "request_ms": elapsed.as_secs_f64() * 1e3,
        "update_us": per_update_us,
    }))
}

/// A raw connection that has shaken hands, for requests no `Simx` would send.
fn raw_connect(addr: &str) -> anyhow::Result<std::net::TcpStream> {
    use simx_protocol::{read_frame, write_frame, ClientFrame, ServerFrame};
    let mut s = std::net::TcpStream::connect(addr)?;
    s.set_nodelay(true)?;
    s.set_read_timeout(Some(Duration::from_secs(60)))?;
    let hello = ClientFrame::Hello {
        protocol: simx_protocol::PROTOCOL_NAME.into(),
        version: simx_protocol::PROTOCOL_VERSION,
        client_name: "requests".into(),
    };
    write_frame(&mut s, &hello)?;
    match read_frame(&mut s)? {
        Some(ServerFrame::Welcome { .. }) => Ok(s),
        other => bail!("expected a Welcome, got {other:?}"),
    }
}

/// Send one request on a raw connection and wait for its reply.
fn raw_request(
    s: &mut std::net::TcpStream,
    seq: u64,
    commands: Vec<simx_protocol::Command>,
) -> anyhow::Result<simx_protocol::Reply> {
    use simx_protocol::{read_frame, write_frame, ClientFrame, Request, ServerFrame};
    write_frame(s, &ClientFrame::Request(Request { seq, commands }))?;
    match read_frame(s)? {
        Some(ServerFrame::Reply(r)) if r.seq == seq => Ok(r),
        other => bail!("request {seq}: expected its reply, got {other:?}"),
    }
}

/// The largest requests of several kinds, each answered while another
/// client pings the server: what one client can make the others wait.
fn requests_bench(a: &Args) -> anyhow::Result<serde_json::Value> {
    use simx_protocol::{
        Call, Command, SignalKind, SignalValue, WireMode, MAX_COMMANDS_PER_REQUEST as MAX,
        MAX_NAME_LEN,
    };
    use std::sync::atomic::{AtomicBool, Ordering};
    let server = sync_server(Arc::new(simx_scenes::load(&a.scene)?), |_| {})?;
    let addr = server.addr().to_string();
    let mut s = raw_connect(&addr)?;
    fn once(call: Call) -> Command {
        Command {
            call,
            mode: WireMode::Once,
        }
    }
    // One step with the lasers on, so that scans exist to read.
    let start = [
        Call::SetSignal {
            name: HOKUYO_SIGNAL.into(),
            value: SignalValue::Integer(2),
        },
        Call::Synchronous { enable: true },
        Call::StartSimulation,
        Call::SynchronousTrigger,
    ];
    raw_request(&mut s, 1, start.into_iter().map(once).collect())?;
    let robot = match raw_request(
        &mut s,
        2,
        vec![once(Call::GetObjectHandle {
            name: "youBot".into(),
        })],
    )?
    .results
    .first()
    {
        Some(simx_protocol::CallResult::Ok(simx_protocol::Value::Handle(h))) => *h,
        other => bail!("the scene {:?} has no youBot: {other:?}", a.scene),
    };
    let long = |k: usize| format!("{}{k:05}", "n".repeat(MAX_NAME_LEN - 5));
    type Kind = (&'static str, Box<dyn Fn(usize) -> Command>);
    let kinds: Vec<Kind> = vec![
        ("ping", Box::new(|_| once(Call::Ping))),
        (
            "get_object_position",
            Box::new(move |_| {
                once(Call::GetObjectPosition {
                    object: robot,
                    relative_to: -1,
                })
            }),
        ),
        (
            "read_hokuyo",
            Box::new(move |_| once(Call::ReadHokuyo { sensor: robot })),
        ),
        (
            "get_object_handle, unknown 1 KiB names",
            Box::new(move |k| once(Call::GetObjectHandle { name: long(k) })),
        ),
        (
            "set_integer_signal, 1 KiB names",
            Box::new(move |k| {
                once(Call::SetSignal {
                    name: long(k),
                    value: SignalValue::Integer(k as i32),
                })
            }),
        ),
        (
            "streaming get_integer_signal, 1 KiB names",
            Box::new(move |k| Command {
                call: Call::GetSignal {
                    kind: SignalKind::Integer,
                    name: long(k),
                },
                mode: WireMode::Stream,
            }),
        ),
    ];

    let stop = Arc::new(AtomicBool::new(false));
    let pinger = {
        let (stop, addr) = (stop.clone(), addr.clone());
        std::thread::spawn(move || -> anyhow::Result<Vec<f64>> {
            let mut simx = Simx::start(&addr, false, Duration::from_secs(60), "pinger")?;
            let mut waits = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                let t = Instant::now();
                let (rc, _) = simx.get_ping_time();
                if rc != ReturnCode::OK {
                    bail!("the pinger's ping failed: {rc:?}");
                }
                waits.push(t.elapsed().as_secs_f64());
            }
            simx.finish();
            Ok(waits)
        })
    };
    let mut seq = 2;
    let mut figures = Vec::new();
    for (name, make) in &kinds {
        let mut times = Vec::new();
        for _ in 0..a.repeats.max(1) {
            // A new connection each time, so streams start from none.
            let mut s = raw_connect(&addr)?;
            seq += 1;
            let commands: Vec<Command> = (0..MAX).map(make).collect();
            let t = Instant::now();
            let reply = raw_request(&mut s, seq, commands)?;
            times.push(t.elapsed().as_secs_f64());
            if reply.results.len() != MAX {
                bail!("{name}: {} results for {MAX} calls", reply.results.len());
            }
        }
        let max_ms = times.iter().copied().fold(0.0, f64::max) * 1e3;
        let median_ms = median_us(times) / 1e3;
        eprintln!("requests: {MAX} x {name}: median {median_ms:.2} ms, at most {max_ms:.2} ms");
        figures.push(json!({"kind": name, "median_ms": median_ms, "max_ms": max_ms}));
    }
    stop.store(true, Ordering::Relaxed);
    let waits = pinger
        .join()
        .map_err(|_| anyhow::anyhow!("the pinger panicked"))??;
    server.stop()?;
    let ping_max_ms = waits.iter().copied().fold(0.0, f64::max) * 1e3;
    let ping_median_us = median_us(waits.clone());
    eprintln!(
        "requests: meanwhile {} pings by another client, median {ping_median_us:.0} us, at most {ping_max_ms:.2} ms",
        waits.len()
    );
    Ok(json!({
        "bench": "requests",
        "calls_per_request": MAX,
        "kinds": figures,
        "bystander_pings": waits.len(),
        "bystander_ping_median_us": ping_median_us,
        "bystander_ping_max_ms": ping_max_ms,
    }))
}

/// Connect and disconnect `--connections` times, printing the server
/// process's resident memory along the way (the server runs in-process).
fn churn_bench(a: &Args) -> anyhow::Result<serde_json::Value> {
    let server = sync_server(Arc::new(simx_scenes::load(&a.scene)?), |_| {})?;
    let addr = server.addr().to_string();
    let mut samples = Vec::new();
    let t0 = Instant::now();
    for k in 0..a.connections {
        // Each connection leaves state on the server (a stream, a claim),
        // all of which must go with it; signals are the world's and stay.
        let mut simx = Simx::start(&addr, false, Duration::from_secs(10), "churn")?;
        let (rc, robot) = simx.get_object_handle("youBot", OpMode::OneshotWait);
        if rc != ReturnCode::OK {
            bail!("the scene {:?} has no youBot", a.scene);
        }
        simx.get_object_position(robot, -1, OpMode::Streaming);
        simx.set_string_signal(&format!("churn{}", k % 8), b"x", OpMode::Oneshot);
        // The previous client's claim may not be released yet (its
        // disconnect races this connect), so the result is not checked.
        simx.claim_robot(robot);
        let (rc, _) = simx.get_ping_time();
        if rc != ReturnCode::OK {
            bail!("ping failed on connection {k}: {rc:?}");
        }
        simx.finish();
        if k % (a.connections / 10).max(1) == 0 || k + 1 == a.connections {
            let rss = resident_kib();
            let fds = open_fds();
            eprintln!(
                "after {:>6} connections: resident {rss} KiB, {fds} open descriptors",
                k + 1
            );
            samples.push(json!({"connections": k + 1, "rss_kib": rss, "open_fds": fds}));
        }
    }
    let elapsed = t0.elapsed().as_secs_f64();

    // Connections that each sent one large frame and then stay idle keep
    // only small buffers.
    const IDLE: usize = 100;
    let before = resident_kib();
    let big = vec![7u8; 10 << 20];
    let mut idle = Vec::with_capacity(IDLE);
    for _ in 0..IDLE {
        let mut simx = Simx::start(&addr, false, Duration::from_secs(60), "burst")?;
        // The same signal each time, so the signals hold 10 MiB in all.
        if simx.set_string_signal("burst", &big, OpMode::OneshotWait) != ReturnCode::OK {
            bail!("setting a 10 MiB signal failed");
        }
        idle.push(simx);
    }
    let after = resident_kib();
    eprintln!(
        "{IDLE} idle connections that each sent a 10 MiB frame: resident {before} KiB -> {after} KiB"
    );
    drop(idle);
    server.stop()?;
    Ok(json!({
        "bench": "churn",
        "connections": a.connections,
        "connections_per_s": a.connections as f64 / elapsed,
        "rss_kib": samples,
        "idle_after_10mib_frames": {"connections": IDLE, "rss_kib_before": before, "rss_kib_after": after},
    }))
}

/// Open file descriptors of this process (Linux; 0 elsewhere).
fn open_fds() -> usize {
    std::fs::read_dir("/proc/self/fd").map_or(0, |d| d.count())
}

/// Resident set size of this process, KiB (Linux; 0 elsewhere).
fn resident_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}
