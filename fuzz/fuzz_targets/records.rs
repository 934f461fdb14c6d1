//! Any bytes as a record file for `simx-server --replay`: a clear error or
//! an outcome (every digest matched, or the first step that differs),
//! never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use simx_server::record::replay;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("simx-fuzz-record-{}", std::process::id()));
    std::fs::write(&path, data).unwrap();
    let _ = replay(&path);
});
