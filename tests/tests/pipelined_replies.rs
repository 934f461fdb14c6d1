//! Pipelined requests for large values: the server answers each as it
//! goes instead of piling the replies up. Its own test binary, so that the
//! process's resident memory is this test's alone.

use std::io::Write;

use simx_protocol::{
    encode_frame, Call, ClientFrame, Command, Request, SignalKind, SignalValue, WireMode,
};
use simx_tests::{raw_connect, read_results, send_request, spawn_server};

/// Resident memory of this process (which runs the server too), KiB.
fn resident_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("Linux /proc");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .expect("a VmRSS line")
}

#[test]
fn pipelined_requests_for_large_values_do_not_pile_up_replies() {
    const VALUE: usize = 4 << 20;
    const REQUESTS: u64 = 40;
    let server = spawn_server("empty_room");
    let mut s = raw_connect(&server, "pipeliner");
    s.set_read_timeout(Some(std::time::Duration::from_secs(60)))
        .unwrap();
    let set = Call::SetSignal {
        name: "big".into(),
        value: SignalValue::String(vec![1; VALUE]),
    };
    send_request(&mut s, 1, vec![set], WireMode::Once);
    read_results(&mut s, 1);

    // 40 requests in one write: 160 MiB of replies asked for with 2 KiB.
    let mut bytes = Vec::new();
    for seq in 2..2 + REQUESTS {
        let get = Command {
            call: Call::GetSignal {
                kind: SignalKind::String,
                name: "big".into(),
            },
            mode: WireMode::Once,
        };
        let frame = ClientFrame::Request(Request {
            seq,
            commands: vec![get],
        });
        bytes.extend(encode_frame(&frame).unwrap());
    }
    let before = resident_kib();
    s.write_all(&bytes).unwrap();
    let mut peak = before;
    for seq in 2..2 + REQUESTS {
        let results = read_results(&mut s, seq);
        assert!(matches!(&results[..], [simx_protocol::CallResult::Ok(_)]));
        peak = peak.max(resident_kib());
    }
    // Piled up, the replies would take 160 MiB at once; answered one by
    // one, a few of them at most are in memory.
    let growth_mib = (peak.saturating_sub(before)) / 1024;
    assert!(
        growth_mib < 64,
        "resident memory grew by {growth_mib} MiB while answering"
    );
}
