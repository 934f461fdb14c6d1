//! Two clients in lockstep, one robot each: both synchronous, the world
//! steps when both have triggered, so each sees every step and the same
//! world digest at each.
//!
//! ```sh
//! cargo run --release --bin simx-server -- --scene multi_robot --mode sync --sync-clients 2 &
//! cargo run --release -p simx-client --example lockstep_pair -- 127.0.0.1:19998
//! ```
//!
//! `--sync-clients 2` holds the first step until both are synchronous;
//! without it the first client to trigger would step alone until the
//! second arrives.

use std::io::Write;
use std::sync::Barrier;
use std::time::Duration;

use simx_client::trs::{vrchk, youbot_drive, youbot_init, youbot_stop};
use simx_client::{OpMode, Simx};

mod common;

/// Steps each client drives.
pub const STEPS: usize = 40;

/// What one client saw: per step, the step number and the world digest.
pub type Trace = Vec<(u64, u64)>;

fn main() -> std::process::ExitCode {
    common::run_main("lockstep_pair", run)
}

/// Run both clients against the server at `addr` ("ip:port"), each on its
/// own thread; report on `out` and return both traces.
pub fn run(addr: &str, out: &mut dyn Write) -> Result<[Trace; 2], Box<dyn std::error::Error>> {
    let claimed = Barrier::new(2);
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| client(addr, "", "#0", &claimed));
        let b = s.spawn(|| client(addr, "#0", "", &claimed));
        (a.join(), b.join())
    });
    let mut traces = Vec::new();
    for (name, result) in [("youBot", a), ("youBot#0", b)] {
        match result {
            Ok(Ok((trace, lines))) => {
                for line in lines {
                    writeln!(out, "{name}: {line}")?;
                }
                traces.push(trace);
            }
            Ok(Err(e)) => return Err(format!("{name}: {e}").into()),
            Err(_) => return Err(format!("{name}: its thread panicked").into()),
        }
    }
    let same = traces[0] == traces[1];
    writeln!(
        out,
        "{STEPS} steps each; the same steps and digests: {same}"
    )?;
    let b = traces.pop().unwrap_or_default();
    let a = traces.pop().unwrap_or_default();
    Ok([a, b])
}

/// One client: claim robot `suffix`, show that the teammate's (`other`)
/// wheels are refused, then drive in lockstep. Returns its trace and its
/// output lines.
fn client(
    addr: &str,
    suffix: &str,
    other: &str,
    claimed: &Barrier,
) -> simx_client::Result<(Trace, Vec<String>)> {
    let mut lines = Vec::new();
    let setup = (|| {
        let name = format!("lockstep{suffix}");
        let mut simx = Simx::start(addr, true, Duration::from_secs(5), &name)?;
        let h = youbot_init(&mut simx, suffix)?;
        vrchk(simx.claim_robot(h.reference), false, "simxClaimRobot")?;
        Ok::<_, simx_client::ClientError>((simx, h))
    })();
    // Wait for the teammate's claim even after a failure, so that it does not wait forever.
    claimed.wait();
    let (mut simx, mut h) = setup?;
    let (rc, wheel) =
        simx.get_object_handle(&format!("rollingJoint_fl{other}"), OpMode::OneshotWait);
    vrchk(rc, false, "simxGetObjectHandle")?;
    let rc = simx.set_joint_target_velocity(wheel, 1.0, OpMode::OneshotWait);
    if let Err(e) = vrchk(rc, false, "simxSetJointTargetVelocity") {
        lines.push(format!("expected failure: {e}"));
    }
    vrchk(simx.synchronous(true), false, "simxSynchronous")?;
    vrchk(
        simx.start_simulation(OpMode::OneshotWait),
        false,
        "simxStartSimulation",
    )?;
    let mut trace = Trace::new();
    for _ in 0..STEPS {
        h = youbot_drive(&mut simx, h, -0.2, 0.0, 0.0)?;
        vrchk(simx.synchronous_trigger(), false, "simxSynchronousTrigger")?;
        if let Some(info) = simx.get_in_message_info() {
            trace.push((info.step, info.digest));
        }
    }
    let (_, p) = simx.get_object_position(h.reference, -1, OpMode::OneshotWait);
    lines.push(format!("ended at ({:.3}, {:.3})", p[0], p[1]));
    let _ = youbot_stop(&mut simx, h);
    vrchk(simx.synchronous(false), false, "simxSynchronous")?;
    simx.finish();
    Ok((trace, lines))
}
