//! `signals`: one batch of integer-signal updates among many signals.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::bail;
use serde_json::json;
use simx_client::Simx;
use simx_protocol::{OpMode, ReturnCode};

use crate::args::SignalsArgs;
use crate::sync_server;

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
pub fn signals_bench(a: &SignalsArgs) -> anyhow::Result<serde_json::Value> {
    let server = sync_server(Arc::new(simx_scenes::load(&a.scene.scene)?), |_| {})?;
    let addr = server.addr().to_string();
    let mut simx = Simx::start(&addr, false, Duration::from_secs(60), "signals")?;
    for start in (0..a.signals).step_by(5000) {
        set_signals(&mut simx, start..(start + 5000).min(a.signals))?;
    }
    let updates = a.updates.min(a.signals);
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
