//! `lockstep` and `replay`: synchronous clients over loopback TCP, and a
//! recorded run replayed with every digest checked.

use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use simx_client::Simx;
use simx_protocol::{OpMode, ReturnCode};
use simx_server::world::HOKUYO_SIGNAL;

use crate::args::{LockstepArgs, ReplayArgs};
use crate::view_pages::Pages;
use crate::{arc_targets, sync_server};

/// `simx-bench lockstep`.
pub fn lockstep_bench(a: &LockstepArgs) -> anyhow::Result<serde_json::Value> {
    let steps = a.steps;
    let base = simx_scenes::load(&a.scene.scene)?;
    let scene = Arc::new(base.with_robots(a.clients, a.seed.seed)?);
    let mut lookahead = false;
    let server = sync_server(scene.clone(), |c| {
        c.sim.client_timeout = Duration::from_secs(30);
        c.sim.lookahead &= !a.no_lookahead;
        lookahead = c.sim.lookahead;
        if a.view_pages > 0 {
            c.view_bind = Some(([127, 0, 0, 1], 0).into());
        }
    })?;
    let pages = match server.view_addr() {
        Some(view) => Some(Pages::open(view, a.view_pages)?),
        None => None,
    };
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
            let seed = a.seed.seed.wrapping_add(k as u64);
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
    let seen = pages.map(Pages::close).transpose()?;
    server.stop()?;
    let steps_per_s = steps as f64 / elapsed;
    eprintln!(
        "lockstep {}: {} clients x {steps} steps in {elapsed:.3} s = {steps_per_s:.0} steps/s per client, {:.0} client-steps/s; every client saw every step exactly once",
        scene.name,
        a.clients,
        steps_per_s * a.clients as f64,
    );
    if let Some(seen) = &seen {
        eprintln!(
            "view: {} pages streaming, {:.1} frames/s each on average, {:.1} the slowest",
            a.view_pages, seen.mean_fps, seen.slowest_fps
        );
    }
    Ok(json!({
        "bench": "lockstep",
        "scene": scene.name,
        "clients": a.clients,
        "steps": steps,
        "steps_per_s": steps_per_s,
        "aggregate_steps_per_s": steps_per_s * a.clients as f64,
        "view_pages": a.view_pages,
        "lookahead": lookahead,
        "page_fps_slowest": seen.as_ref().map(|s| s.slowest_fps),
        "page_fps_mean": seen.as_ref().map(|s| s.mean_fps),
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
/// `simx-bench replay`.
pub fn replay_bench(a: &ReplayArgs) -> anyhow::Result<serde_json::Value> {
    let steps = a.steps;
    let scene = Arc::new(simx_scenes::load(&a.scene.scene)?);
    let dir = std::env::temp_dir().join(format!("simx-bench-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("run.simxrec");
    let server = sync_server(scene.clone(), |c| c.sim.record = Some(file.clone()))?;
    let addr = server.addr().to_string();
    let ready = Barrier::new(1);
    let t0 = Instant::now();
    lockstep_client(&addr, "", steps, a.seed.seed, None, &ready)?;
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
