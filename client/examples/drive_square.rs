//! A TRS youBot script, ported: drive a 1 m square in synchronous mode,
//! with the pose read by streaming then buffer and a Hokuyo scan each step.
//!
//! ```sh
//! cargo run --release --bin simx-server -- --scene empty_room --mode sync &
//! cargo run --release -p simx-client --example drive_square -- 127.0.0.1:19998
//! ```
//!
//! The MATLAB it ports (ULgRobotics/trs, `youbot/youbot.m`, cut down):
//! `simxStart`, `simxSynchronous`, `simxStartSimulation`, `youbot_init`,
//! `youbot_hokuyo_init`, then per step `youbot_drive`,
//! `simxSynchronousTrigger`, `simxGetObjectPosition`/`Orientation` in
//! buffer mode, `youbot_hokuyo`; `cleanup_vrep` at the end.

use std::f64::consts::FRAC_PI_2;
use std::io::Write;
use std::time::Duration;

use simx_client::trs::{
    cleanup_vrep, vrchk, youbot_drive, youbot_hokuyo, youbot_stop, YoubotHandles,
};
use simx_client::{angdiff, OpMode, Simx};

mod common;

/// Length of a side, metres.
const SIDE: f64 = 1.0;

/// Give up after this many steps (50 ms each).
const MAX_STEPS: usize = 2000;

/// What the drive did.
#[derive(Debug, Clone, PartialEq)]
pub struct SquareRun {
    /// Start and end position in the world, metres.
    pub start: [f64; 2],
    /// Where it ended.
    pub end: [f64; 2],
    /// Corners reached, in order.
    pub corners: Vec<[f64; 2]>,
    /// Steps taken.
    pub steps: usize,
    /// Laser points that hit something, summed over every scan.
    pub hits: usize,
}

fn main() -> std::process::ExitCode {
    common::run_main("drive_square", run)
}

/// The robot's world pose (x, y, yaw) from the streams, read in buffer mode.
fn pose(simx: &mut Simx, h: &YoubotHandles) -> simx_client::Result<[f64; 3]> {
    let (rc, p) = simx.get_object_position(h.reference, -1, OpMode::Buffer);
    vrchk(rc, true, "simxGetObjectPosition")?;
    let (rc, e) = simx.get_object_orientation(h.reference, -1, OpMode::Buffer);
    vrchk(rc, true, "simxGetObjectOrientation")?;
    Ok([p[0], p[1], e[2]])
}

/// Connect to the simx server at `addr` ("ip:port"), drive the square and
/// report on `out`.
pub fn run(addr: &str, out: &mut dyn Write) -> Result<SquareRun, Box<dyn std::error::Error>> {
    let mut simx = Simx::start(addr, true, Duration::from_secs(5), "drive_square")?;
    // A typo in a name fails with the server's reason, as a user would see it.
    let (rc, _) = simx.get_object_handle("youbot_center", OpMode::OneshotWait);
    if let Err(e) = vrchk(rc, false, "simxGetObjectHandle") {
        writeln!(out, "expected failure: {e}")?;
    }
    vrchk(simx.synchronous(true), false, "simxSynchronous")?;
    let mut h = simx_client::trs::start_youbot_with_hokuyo(&mut simx, "")?;
    // One step so that the streams (and the first scan) have values.
    vrchk(simx.synchronous_trigger(), false, "simxSynchronousTrigger")?;
    let first = pose(&mut simx, &h)?;
    let mut report = SquareRun {
        start: [first[0], first[1]],
        end: [first[0], first[1]],
        corners: Vec::new(),
        steps: 0,
        hits: 0,
    };
    let mut leg_start = first;
    let mut turning = false;
    while report.corners.len() < 4 && report.steps < MAX_STEPS {
        let now = pose(&mut simx, &h)?;
        if control(leg_start, now, turning).2 {
            if !turning {
                report.corners.push([now[0], now[1]]);
                writeln!(
                    out,
                    "corner {} at ({:.3}, {:.3})",
                    report.corners.len(),
                    now[0],
                    now[1]
                )?;
            }
            turning = !turning;
            leg_start = now;
        }
        let (forw, rot, _) = control(leg_start, now, turning);
        h = youbot_drive(&mut simx, h, forw, 0.0, rot)?;
        vrchk(simx.synchronous_trigger(), false, "simxSynchronousTrigger")?;
        // Buffer reads are post-step once the trigger returns.
        let (_, contacts) = youbot_hokuyo(&mut simx, &h, OpMode::Buffer, None);
        report.hits += contacts.iter().filter(|c| **c).count();
        report.steps += 1;
    }
    let last = pose(&mut simx, &h)?;
    report.end = [last[0], last[1]];
    writeln!(
        out,
        "square done in {} steps: from ({:.3}, {:.3}) back to ({:.3}, {:.3}); {} laser hits",
        report.steps, report.start[0], report.start[1], report.end[0], report.end[1], report.hits
    )?;
    let _ = youbot_stop(&mut simx, h);
    cleanup_vrep(&mut simx);
    Ok(report)
}

/// `(forwBackVel, rotVel, leg done)` for a leg that began at `start`: drive
/// `SIDE` metres along the start heading, or, when `turning`, turn 90°
/// counter-clockwise on the spot.
fn control(start: [f64; 3], now: [f64; 3], turning: bool) -> (f64, f64, bool) {
    if turning {
        // rotVel > 0 turns counter-clockwise; angdiff(target, current) converges.
        let error = angdiff(start[2] + FRAC_PI_2, now[2]);
        return (0.0, 1.5 * error, error.abs() < 0.005);
    }
    let travelled = libm::hypot(now[0] - start[0], now[1] - start[1]);
    let left = SIDE - travelled;
    // Negative forwBackVel drives towards the Hokuyo, the robot's TRS "forward".
    let forw = -(1.2 * left).clamp(0.02, 0.4);
    let heading = angdiff(start[2], now[2]);
    (forw, 1.5 * heading, left < 0.005)
}
