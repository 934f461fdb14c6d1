//! A real-time (non-synchronous) loop, as most TRS scripts run: the server
//! steps on its own clock, the script streams the pose and the Hokuyo and
//! reads them in buffer mode every 50 ms of wall-clock time.
//!
//! ```sh
//! cargo run --release --bin simx-server -- --scene empty_room --mode realtime &
//! cargo run --release -p simx-client --example realtime_stream -- 127.0.0.1:19998
//! ```

use std::io::Write;
use std::time::{Duration, Instant};

use simx_client::trs::{cleanup_vrep, vrchk, youbot_drive, youbot_hokuyo, youbot_stop};
use simx_client::{OpMode, Simx};

mod common;

/// What the loop saw.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamRun {
    /// Iterations of the loop.
    pub iterations: usize,
    /// Simulation time of the first and last values read, milliseconds.
    pub sim_time_ms: (u64, u64),
    /// Position at the start and at the end, metres.
    pub start: [f64; 2],
    /// Position at the end.
    pub end: [f64; 2],
    /// Iterations whose scan had points.
    pub scans: usize,
}

fn main() -> std::process::ExitCode {
    common::run_main("realtime_stream", |addr, out| {
        run(addr, Duration::from_secs(3), out)
    })
}

/// Drive slowly along a curve for `duration` of wall-clock time against
/// the server at `addr` ("ip:port"), reporting on `out`.
pub fn run(
    addr: &str,
    duration: Duration,
    out: &mut dyn Write,
) -> Result<StreamRun, Box<dyn std::error::Error>> {
    let mut simx = Simx::start(addr, true, Duration::from_secs(5), "realtime_stream")?;
    let mut h = simx_client::trs::start_youbot_with_hokuyo(&mut simx, "")?;
    // A signal nobody set: the failure and the server's reason, without vrchk.
    let (rc, _) = simx.get_integer_signal("no_such_signal", OpMode::OneshotWait);
    if !rc.is_ok() {
        if let Some(failure) = simx.last_failure() {
            writeln!(out, "expected failure: {failure}")?;
        }
    }
    let mut report = StreamRun {
        iterations: 0,
        sim_time_ms: (simx.get_last_cmd_time(), 0),
        start: [0.0; 2],
        end: [0.0; 2],
        scans: 0,
    };
    let (_, p) = simx.get_object_position(h.reference, -1, OpMode::Buffer);
    report.start = [p[0], p[1]];
    let began = Instant::now();
    while began.elapsed() < duration {
        if simx.get_connection_id() == -1 {
            return Err(format!("connection lost: {:?}", simx.lost_reason()).into());
        }
        h = youbot_drive(&mut simx, h, -0.2, 0.0, 0.3)?;
        let (rc, p) = simx.get_object_position(h.reference, -1, OpMode::Buffer);
        vrchk(rc, true, "simxGetObjectPosition")?;
        report.end = [p[0], p[1]];
        let (points, _) = youbot_hokuyo(&mut simx, &h, OpMode::Buffer, None);
        report.scans += usize::from(!points.is_empty());
        report.iterations += 1;
        // The TRS loops' `timestep = .05`: the streams refresh meanwhile.
        std::thread::sleep(Duration::from_millis(50));
    }
    report.sim_time_ms.1 = simx.get_last_cmd_time();
    writeln!(
        out,
        "{} iterations, simulation time {} ms to {} ms, from ({:.3}, {:.3}) to ({:.3}, {:.3})",
        report.iterations,
        report.sim_time_ms.0,
        report.sim_time_ms.1,
        report.start[0],
        report.start[1],
        report.end[0],
        report.end[1]
    )?;
    let _ = youbot_stop(&mut simx, h);
    cleanup_vrep(&mut simx);
    Ok(report)
}
