//! `requests`: the largest requests of each kind, while another client pings.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::bail;
use serde_json::json;
use simx_client::Simx;
use simx_protocol::{
    Call, Command, ReturnCode, SignalKind, SignalValue, WireMode, MAX_COMMANDS_PER_REQUEST as MAX,
    MAX_NAME_LEN,
};
use simx_server::world::HOKUYO_SIGNAL;

use crate::args::RequestsArgs;
use crate::{median_us, sync_server};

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

/// A kind of call, and how to make the `k`-th of a request of them.
type Kind = (&'static str, Box<dyn Fn(usize) -> Command>);

fn once(call: Call) -> Command {
    Command {
        call,
        mode: WireMode::Once,
    }
}

/// Start the world, with the lasers on, and take one step, so that scans
/// exist to read; returns the handle of `youBot`.
fn start_world(s: &mut std::net::TcpStream, scene: &str) -> anyhow::Result<i32> {
    let start = [
        Call::SetSignal {
            name: HOKUYO_SIGNAL.into(),
            value: SignalValue::Integer(2),
        },
        Call::Synchronous { enable: true },
        Call::StartSimulation,
        Call::SynchronousTrigger,
    ];
    raw_request(s, 1, start.into_iter().map(once).collect())?;
    let handle = once(Call::GetObjectHandle {
        name: "youBot".into(),
    });
    match raw_request(s, 2, vec![handle])?.results.first() {
        Some(simx_protocol::CallResult::Ok(simx_protocol::Value::Handle(h))) => Ok(*h),
        other => bail!("the scene {scene:?} has no youBot: {other:?}"),
    }
}

/// The kinds of call timed, on `robot`.
fn kinds(robot: i32) -> Vec<Kind> {
    let long = |k: usize| format!("{}{k:05}", "n".repeat(MAX_NAME_LEN - 5));
    vec![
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
    ]
}

/// A client that pings the server until `stop`; returns how long each ping waited.
fn spawn_pinger(
    addr: String,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<anyhow::Result<Vec<f64>>> {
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
}

/// `repeats` requests of `MAX` calls of one kind, each on a new connection
/// (so streams start from none); returns (median, longest) in milliseconds.
fn time_kind(
    addr: &str,
    seq: &mut u64,
    (name, make): &Kind,
    repeats: usize,
) -> anyhow::Result<(f64, f64)> {
    let mut times = Vec::new();
    for _ in 0..repeats {
        let mut s = raw_connect(addr)?;
        *seq += 1;
        let commands: Vec<Command> = (0..MAX).map(make).collect();
        let t = Instant::now();
        let reply = raw_request(&mut s, *seq, commands)?;
        times.push(t.elapsed().as_secs_f64());
        if reply.results.len() != MAX {
            bail!("{name}: {} results for {MAX} calls", reply.results.len());
        }
    }
    let max_ms = times.iter().copied().fold(0.0, f64::max) * 1e3;
    Ok((median_us(times) / 1e3, max_ms))
}

/// `simx-bench requests`: the largest requests of several kinds, each
/// answered while another client pings the server: what one client can
/// make the others wait.
pub fn requests_bench(a: &RequestsArgs) -> anyhow::Result<serde_json::Value> {
    let server = sync_server(Arc::new(simx_scenes::load(&a.scene.scene)?), |_| {})?;
    let addr = server.addr().to_string();
    // Kept open to the end: the connection that started the world.
    let mut control = raw_connect(&addr)?;
    let robot = start_world(&mut control, &a.scene.scene)?;
    let stop = Arc::new(AtomicBool::new(false));
    let pinger = spawn_pinger(addr.clone(), stop.clone());
    let mut seq = 2;
    let mut figures = Vec::new();
    for kind in &kinds(robot) {
        let (median_ms, max_ms) = time_kind(&addr, &mut seq, kind, a.repeats)?;
        let name = kind.0;
        eprintln!("requests: {MAX} x {name}: median {median_ms:.2} ms, at most {max_ms:.2} ms");
        figures.push(json!({"kind": name, "median_ms": median_ms, "max_ms": max_ms}));
    }
    stop.store(true, Ordering::Relaxed);
    let waits = pinger
        .join()
        .map_err(|_| anyhow::anyhow!("the pinger panicked"))??;
    drop(control);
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
