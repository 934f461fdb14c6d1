//! `churn`: many connections one after the other, then idle ones that sent
//! large frames: the server's memory and descriptors.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::bail;
use serde_json::json;
use simx_client::Simx;
use simx_protocol::{OpMode, ReturnCode};

use crate::args::ChurnArgs;
use crate::sync_server;

/// Connect and disconnect `--connections` times, printing the server
/// process's resident memory along the way (the server runs in-process).
pub fn churn_bench(a: &ChurnArgs) -> anyhow::Result<serde_json::Value> {
    let server = sync_server(Arc::new(simx_scenes::load(&a.scene.scene)?), |_| {})?;
    let addr = server.addr().to_string();
    let mut samples = Vec::new();
    let t0 = Instant::now();
    for k in 0..a.connections {
        // Each connection leaves state on the server (a stream, a claim),
        // all of which must go with it; signals are the world's and stay.
        let mut simx = Simx::start(&addr, false, Duration::from_secs(10), "churn")?;
        let (rc, robot) = simx.get_object_handle("youBot", OpMode::OneshotWait);
        if rc != ReturnCode::OK {
            bail!("the scene {:?} has no youBot", a.scene.scene);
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
