//! One synchronous native client driving one youBot on a fixed wheel
//! schedule, printing the step number after every step: the native side
//! of `pytests_zmq/test_mixed_protocols.py`, which drives the other robots
//! through the ZMQ and legacy clients with the same schedule.
//!
//! ```sh
//! cargo run --release -p simx-client --example lockstep_drive -- 127.0.0.1:19998 '#0' 1 100
//! ```
//!
//! Arguments: the server's native address, the robot's name suffix (`""`,
//! `#0`, …), its index in the schedule, and the steps to take. Each line of
//! stdout is the number of the step just taken (1, 2, …); exit 1 on any
//! failed call.

use std::time::Duration;

use simx_client::{OpMode, ReturnCode, Simx};

/// The wheel targets (fl, rl, rr, fr), rad/s, of robot `index` before step
/// `k`: a speed and a turn that change every 10 and 25 steps. Multiples of
/// 0.25, so that the legacy client's 32-bit floats carry them exactly.
/// `pytests_zmq/test_mixed_protocols.py` has the same function.
fn wheels(k: u64, index: u64) -> [f64; 4] {
    let forward = 1.0 + 0.25 * ((k / 10 + index) % 4) as f64;
    let turn = if (k / 25 + index) % 2 == 0 { 0.5 } else { -0.5 };
    [
        -forward + turn,
        -forward + turn,
        -forward - turn,
        -forward - turn,
    ]
}

fn check(rc: ReturnCode, what: &str) {
    if rc != ReturnCode::OK {
        eprintln!("lockstep_drive: {what} returned {rc:?}");
        std::process::exit(1);
    }
}

fn handle(simx: &mut Simx, name: &str) -> i32 {
    let (rc, h) = simx.get_object_handle(name, OpMode::OneshotWait);
    check(rc, name);
    h
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [addr, suffix, index, steps] = &args[..] else {
        eprintln!("usage: lockstep_drive ADDR SUFFIX INDEX STEPS");
        std::process::exit(2);
    };
    let (Ok(index), Ok(steps)) = (index.parse::<u64>(), steps.parse::<u64>()) else {
        eprintln!("lockstep_drive: INDEX and STEPS are integers");
        std::process::exit(2);
    };
    let mut simx = match Simx::start(addr, true, Duration::from_secs(30), "lockstep_drive") {
        Ok(s) => s,
        Err(e) => {
            eprintln!("lockstep_drive: {e}");
            std::process::exit(1);
        }
    };
    let joints =
        ["fl", "rl", "rr", "fr"].map(|w| handle(&mut simx, &format!("rollingJoint_{w}{suffix}")));
    check(simx.synchronous(true), "synchronous");
    check(
        simx.start_simulation(OpMode::OneshotWait),
        "start_simulation",
    );
    for k in 0..steps {
        for (joint, v) in joints.iter().zip(wheels(k, index)) {
            check(
                simx.set_joint_target_velocity(*joint, v, OpMode::OneshotWait),
                "set_joint_target_velocity",
            );
        }
        check(simx.synchronous_trigger(), "synchronous_trigger");
        let step = simx.get_in_message_info().map(|info| info.step);
        println!("{}", step.unwrap_or(0));
    }
    simx.finish();
}
