//! What the TRS-style examples share: their `main` (the server's address
//! from the command line, the run's error on stderr) and a TRS script's
//! opening. Not an example itself: Cargo builds only `examples/*.rs`.

// Each example uses only some of it.
#![allow(dead_code)]

use std::error::Error;
use std::io::Write;
use std::process::ExitCode;

use simx_client::trs::{vrchk, youbot_hokuyo_init, youbot_init, YoubotHandles};
use simx_client::{OpMode, Simx};

/// An example's `main`: `run` against the address of the first argument
/// ("ip:port", default 127.0.0.1:19998, V-REP's remote API port), its
/// report on stdout; exit 1 with `name: error` on stderr if it fails.
pub fn run_main<T>(
    name: &str,
    run: impl FnOnce(&str, &mut dyn Write) -> Result<T, Box<dyn Error>>,
) -> ExitCode {
    let addr = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "127.0.0.1:19998".into());
    match run(&addr, &mut std::io::stdout()) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The opening of a TRS script (ULgRobotics/trs, `youbot/youbot.m`):
/// `simxStartSimulation`, then `youbot_init` for the robot `youBot` and
/// `youbot_hokuyo_init`, which starts both Hokuyos streaming.
pub fn start_youbot_with_hokuyo(simx: &mut Simx) -> simx_client::Result<YoubotHandles> {
    vrchk(
        simx.start_simulation(OpMode::OneshotWait),
        false,
        "simxStartSimulation",
    )?;
    let h = youbot_init(simx, "")?;
    youbot_hokuyo_init(simx, h)
}
