//! `zmq`: one client of CoppeliaSim's ZMQ remote API in stepping mode over
//! loopback, framing its requests as the Python client does
//! ([`simx_zmq::client`]): per step `sim.step`, `sim.getObjectPose` of the
//! youBot and `sim.readVisionSensor` of one or both fastHokuyo sensors.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Args;
use serde_json::json;
use simx_zmq::cbor::Value;
use simx_zmq::client::ReqClient;

use crate::args::SceneArg;
use crate::{median_us, sync_server};

/// `simx-bench zmq`.
#[derive(Debug, Args)]
pub struct ZmqArgs {
    #[command(flatten)]
    pub scene: SceneArg,
    /// Steps taken.
    #[arg(long, value_name = "K", default_value_t = 10_000,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    /// Hokuyo sensors read per step (1: fastHokuyo_sensor1; 2: both).
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u8).range(1..=2))]
    pub sensors: u8,
    /// How long the client polls for a reply before it sleeps on it,
    /// microseconds (0: always sleep). Polling saves a thread's wake-up,
    /// which on an idle machine costs more than the server's answer; on a
    /// loaded one it takes the core the server needs.
    #[arg(long, value_name = "U", default_value_t = 100)]
    pub spin_us: u64,
}

/// Per-call latencies of one run, seconds.
#[derive(Default)]
struct Samples {
    step: Vec<f64>,
    pose: Vec<f64>,
    read: Vec<f64>,
    whole: Vec<f64>,
    /// CPU time of the whole process (client and server), if known.
    cpu_s: Option<f64>,
}

/// `simx-bench zmq`.
pub fn zmq_bench(a: &ZmqArgs) -> anyhow::Result<serde_json::Value> {
    let scene = Arc::new(simx_scenes::load(&a.scene.scene)?);
    let server = sync_server(scene.clone(), |c| c.zmq_port = Some(0))?;
    let addr = server.zmq_addr().context("the ZMQ listener is off")?;
    let uuid = format!("simx-bench-{}", std::process::id());
    let mut client = ReqClient::connect(addr, uuid, Duration::from_secs(30))?;
    client.set_spin(Duration::from_micros(a.spin_us));
    let (robot, sensors) = prepare(&mut client, a.sensors)?;
    let mut samples = Samples::default();
    let (t0, cpu0) = (Instant::now(), process_cpu_s());
    for _ in 0..a.steps {
        one_step(&mut client, &robot, &sensors, &mut samples)?;
    }
    let elapsed = t0.elapsed().as_secs_f64();
    samples.cpu_s = process_cpu_s().zip(cpu0).map(|(b, a)| b - a);
    let time = number(&call(&mut client, "sim.getSimulationTime", vec![])?)?;
    let dt = number(&call(&mut client, "sim.getSimulationTimeStep", vec![])?)?;
    if (time / dt - a.steps as f64).abs() > 1e-6 {
        bail!(
            "{} steps took the simulation to {time} s, not {} steps of {dt} s",
            a.steps,
            a.steps
        );
    }
    call(&mut client, "sim.stopSimulation", vec![])?;
    drop(client);
    server.stop()?;
    Ok(report(&scene.name, a, elapsed, samples))
}

/// Look up the youBot and its sensors, fill the Hokuyo's packets (the
/// thesis scene script's `handle_xy_sensor` signal), step and start.
fn prepare(client: &mut ReqClient, sensors: u8) -> anyhow::Result<(Value, Vec<Value>)> {
    call(client, "zmqRemoteApi.require", vec![Value::text("sim")])?;
    let object = |client: &mut ReqClient, path: &str| -> anyhow::Result<Value> {
        let ret = call(client, "sim.getObject", vec![Value::text(path)])?;
        ret.into_iter()
            .next()
            .context("sim.getObject returned nothing")
    };
    let robot = object(client, "/youBot")?;
    let mut handles = Vec::new();
    for k in 1..=sensors {
        handles.push(object(client, &format!("/youBot/fastHokuyo_sensor{k}"))?);
    }
    let signal = vec![Value::text("handle_xy_sensor"), Value::from(2)];
    call(client, "sim.setInt32Signal", signal)?;
    call(client, "sim.setStepping", vec![Value::Bool(true)])?;
    call(client, "sim.startSimulation", vec![])?;
    Ok((robot, handles))
}

/// One step: trigger it, read the pose and the scan, each call timed.
fn one_step(
    client: &mut ReqClient,
    robot: &Value,
    sensors: &[Value],
    samples: &mut Samples,
) -> anyhow::Result<()> {
    let t0 = Instant::now();
    call(client, "sim.step", vec![])?;
    let t1 = Instant::now();
    let pose = call(
        client,
        "sim.getObjectPose",
        vec![robot.clone(), Value::from(-1)],
    )?;
    let t2 = Instant::now();
    match pose.first() {
        Some(Value::Array(p)) if p.len() == 7 => {}
        other => bail!("sim.getObjectPose returned {other:?}"),
    }
    for sensor in sensors {
        let scan = call(client, "sim.readVisionSensor", vec![sensor.clone()])?;
        match scan.get(2) {
            Some(Value::Array(packet)) if packet.len() > 2 => {}
            _ => bail!("sim.readVisionSensor returned no fastHokuyo packet"),
        }
    }
    let t3 = Instant::now();
    samples.step.push((t1 - t0).as_secs_f64());
    samples.pose.push((t2 - t1).as_secs_f64());
    samples
        .read
        .push((t3 - t2).as_secs_f64() / sensors.len() as f64);
    samples.whole.push((t3 - t0).as_secs_f64());
    Ok(())
}

fn call(client: &mut ReqClient, func: &str, args: Vec<Value>) -> anyhow::Result<Vec<Value>> {
    client.call(func, args).with_context(|| func.to_string())
}

fn number(ret: &[Value]) -> anyhow::Result<f64> {
    match ret.first() {
        Some(Value::Float(x)) => Ok(*x),
        Some(Value::Int(i)) => Ok(*i as f64),
        other => bail!("expected a number, got {other:?}"),
    }
}

/// User and system CPU time of this process so far, seconds (Linux's
/// `/proc/self/stat`, fields 14 and 15, in ticks of 1/100 s); `None` elsewhere.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name, which is in parentheses and may hold spaces.
    let mut rest = stat.rsplit_once(')')?.1.split_whitespace().skip(11);
    let utime: f64 = rest.next()?.parse().ok()?;
    let stime: f64 = rest.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// The 99th percentile of `samples` (seconds), in microseconds.
fn p99_us(mut samples: Vec<f64>) -> f64 {
    samples.sort_by(f64::total_cmp);
    samples
        .get(samples.len() * 99 / 100)
        .map_or(f64::NAN, |s| s * 1e6)
}

fn report(scene: &str, a: &ZmqArgs, elapsed: f64, s: Samples) -> serde_json::Value {
    let steps_per_s = a.steps as f64 / elapsed;
    let cpu_us = s.cpu_s.map(|c| c / a.steps as f64 * 1e6);
    let (step, pose, read) = (median_us(s.step), median_us(s.pose), median_us(s.read));
    let (median, p99) = (median_us(s.whole.clone()), p99_us(s.whole));
    eprintln!(
        "zmq {scene}: {} steps (step + pose + {} Hokuyo read(s)) in {elapsed:.3} s = {steps_per_s:.0} steps/s; per step median {median:.1} us, p99 {p99:.1} us; per call median: step {step:.1} us, pose {pose:.1} us, read {read:.1} us; CPU (client + server) {} us per step",
        a.steps,
        a.sensors,
        cpu_us.map_or("?".into(), |c| format!("{c:.1}")),
    );
    json!({
        "bench": "zmq",
        "scene": scene,
        "steps": a.steps,
        "sensors": a.sensors,
        "steps_per_s": steps_per_s,
        "step_median_us": median,
        "step_p99_us": p99,
        "call_median_us": { "step": step, "pose": pose, "read": read },
        "cpu_us_per_step": cpu_us,
    })
}
