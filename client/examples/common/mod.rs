//! What the TRS-style examples share: their `main` (the server's address
//! from the command line, the run's error on stderr). Not an example
//! itself: Cargo builds only `examples/*.rs`.

// Each example uses only some of it.
#![allow(dead_code)]

use std::error::Error;
use std::io::Write;
use std::process::ExitCode;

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
