//! The `simx-server` binary as users run it: its help, its errors, and a
//! real listening server on port 0.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::Duration;

use simx_protocol::{
    Call, CallResult, ClientFrame, Command as Wire, Request, ServerFrame, WireMode, PROTOCOL_NAME,
    PROTOCOL_VERSION,
};

fn server() -> Command {
    Command::new(env!("CARGO_BIN_EXE_simx-server"))
}

#[test]
fn help_names_the_built_in_scenes() {
    let out = server().arg("--help").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8_lossy(&out.stdout);
    let scenes = simx_scenes::builtin_names();
    assert!(
        help.contains(&format!("Built-in scenes: {scenes}.")),
        "{help}"
    );
}

#[test]
fn bad_arguments_are_one_line_and_exit_code_2() {
    for (args, expect) in [
        (&["--mode", "warp"][..], "warp"),
        (&["--sync", "some"][..], "some"),
        (&["--port", "70000"][..], "--port"),
        (&["--sync-clients", "2000"][..], "--sync-clients"),
        (&["--no-such-flag"][..], "--no-such-flag"),
        (&["--scene", "no_such_scene"][..], "no_such_scene"),
        (&["--scene", "/dev/zero"][..], "larger than"),
        (&["--client-timeout", "NaN"][..], "--client-timeout"),
        (&["--client-timeout", "0"][..], "--client-timeout"),
        (&["--slip", "icy"][..], "--slip"),
        (
            &["--replay", "/nonexistent/record"][..],
            "/nonexistent/record",
        ),
    ] {
        let out = server().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expect), "{args:?}: {err}");
        assert_eq!(
            err.lines().count(),
            1,
            "{args:?}: one line, no backtrace: {err}"
        );
    }
}

/// Start `simx-server` with `args` (and no ZMQ listener, whose default
/// port parallel tests would share) and read the address it says it
/// listens on.
fn start_server(args: &[&str]) -> (std::process::Child, String) {
    let mut child = server()
        .args(["--port", "0", "--legacy-port", "0", "--zmq-port", "off"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let addr = line
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("first line: {line:?}"))
        .to_string();
    (child, addr)
}

/// Connect and shake hands; the scene name of the Welcome.
fn handshake(addr: &str) -> (std::net::TcpStream, String) {
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let hello = ClientFrame::Hello {
        protocol: PROTOCOL_NAME.into(),
        version: PROTOCOL_VERSION,
        client_name: "cli-test".into(),
    };
    s.write_all(&simx_protocol::encode_frame(&hello).unwrap())
        .unwrap();
    match simx_protocol::read_frame(&mut s).unwrap() {
        Some(ServerFrame::Welcome { scene, version, .. }) => {
            assert_eq!(version, PROTOCOL_VERSION);
            (s, scene)
        }
        other => panic!("expected Welcome, got {other:?}"),
    }
}

#[test]
fn listens_on_port_zero_and_says_where() {
    let (mut child, addr) = start_server(&["--scene", "empty_room", "--mode", "fast"]);
    let result = std::panic::catch_unwind(|| {
        let (_, scene) = handshake(&addr);
        assert_eq!(scene, "empty_room");
    });
    child.kill().unwrap();
    child.wait().unwrap();
    result.unwrap();
}

#[test]
fn the_zmq_listener_on_port_zero_says_where() {
    let mut child = server()
        .args(["--port", "0", "--legacy-port", "off", "--zmq-port", "0"])
        .args(["--scene", "empty_room"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let native = lines.next().unwrap().unwrap();
    let zmq = lines.next().unwrap().unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(native.starts_with("listening on "), "{native}");
    let addr = zmq
        .strip_prefix("zmq listening on ")
        .unwrap_or_else(|| panic!("second line: {zmq:?}"));
    let port: u16 = addr.rsplit(':').next().unwrap().parse().unwrap();
    assert_ne!(port, 0);
}

#[test]
fn a_bad_zmq_port_is_one_line_and_exit_code_2() {
    let out = server().args(["--zmq-port", "of"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--zmq-port") && err.contains("off"), "{err}");
}

/// A record file in the tests' scratch directory, and a server recording
/// to it (`empty_room`, sync mode, and `extra` flags).
fn recording_server(
    name: &str,
    extra: &[&str],
) -> (std::process::Child, String, std::path::PathBuf) {
    let record = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_file(&record);
    let record_arg = record.to_str().unwrap();
    let mut args = vec![
        "--scene",
        "empty_room",
        "--mode",
        "sync",
        "--record",
        record_arg,
    ];
    args.extend_from_slice(extra);
    let (child, addr) = start_server(&args);
    (child, addr, record)
}

/// Start the simulation and run `steps` synchronous steps over a raw connection.
fn run_steps(addr: &str, steps: u64) {
    let (mut s, _) = handshake(addr);
    let mut ask = |seq: u64, calls: Vec<Call>| {
        let commands = calls
            .into_iter()
            .map(|call| Wire {
                call,
                mode: WireMode::Once,
            })
            .collect();
        let frame = ClientFrame::Request(Request { seq, commands });
        s.write_all(&simx_protocol::encode_frame(&frame).unwrap())
            .unwrap();
        match simx_protocol::read_frame(&mut s).unwrap() {
            Some(ServerFrame::Reply(r)) => {
                assert!(
                    r.results.iter().all(|x| matches!(x, CallResult::Ok(_))),
                    "{r:?}"
                );
            }
            other => panic!("expected a reply, got {other:?}"),
        }
    };
    ask(
        1,
        vec![Call::Synchronous { enable: true }, Call::StartSimulation],
    );
    for k in 0..steps {
        ask(2 + k, vec![Call::SynchronousTrigger]);
    }
}

/// Run `steps` steps on the server `child` at `addr`, then stop it with
/// SIGTERM: how it exited.
fn steps_then_sigterm(
    mut child: std::process::Child,
    addr: &str,
    steps: u64,
) -> std::process::ExitStatus {
    let result = std::panic::catch_unwind(|| run_steps(addr, steps));
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    result.unwrap();
    status
}

/// `simx-server --replay` replays all `steps` steps of `record`.
fn assert_replays(record: &std::path::Path, steps: u64) {
    let said = replay_says(record);
    assert!(
        said.contains(&format!("replay ok: {steps} steps (")),
        "{said}"
    );
}

/// What `simx-server --replay` says of `record`.
fn replay_says(record: &std::path::Path) -> String {
    let out = server()
        .args(["--replay", record.to_str().unwrap()])
        .output()
        .unwrap();
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn sigterm_stops_the_server_cleanly_with_its_record_complete() {
    const STEPS: u64 = 20;
    let (child, addr, record) = recording_server("sigterm.rec", &[]);
    let status = steps_then_sigterm(child, &addr, STEPS);
    assert_eq!(status.code(), Some(0), "a clean exit, not death by signal");
    assert_replays(&record, STEPS);
}

#[test]
fn a_record_reaches_the_disk_soon_after_the_server_goes_idle() {
    const STEPS: u64 = 20;
    let (mut child, addr, record) = recording_server("sigkill.rec", &[]);
    let result = std::panic::catch_unwind(|| {
        run_steps(&addr, STEPS);
        // No shutdown: the server flushes its record within 0.1 s of going idle.
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while !replay_says(&record).contains(&format!("replay ok: {STEPS} steps (")) {
            assert!(
                std::time::Instant::now() < deadline,
                "the record never reached the disk: {}",
                replay_says(&record)
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    // Killed hard, it keeps what it has written.
    child.kill().unwrap();
    child.wait().unwrap();
    result.unwrap();
    assert_replays(&record, STEPS);
    // Cut in the middle of its last entry (killed while writing), it replays up to the cut.
    let mut bytes = std::fs::read(&record).unwrap();
    bytes.truncate(bytes.len() - 3);
    std::fs::write(&record, bytes).unwrap();
    let said = replay_says(&record);
    assert!(
        said.contains(&format!(
            "replay ok: {} steps, then the record ends in the middle of an entry",
            STEPS - 1
        )),
        "{said}"
    );
}

#[test]
fn a_slip_flag_is_kept_in_the_record_and_replays() {
    const STEPS: u64 = 5;
    let (child, addr, record) = recording_server("slip.rec", &["--slip", "realistic"]);
    steps_then_sigterm(child, &addr, STEPS);
    // The digests cover the slip model: a replay without it would diverge at once.
    assert_replays(&record, STEPS);
    let replayer = simx_server::record::Replayer::open(&record).unwrap();
    assert_eq!(
        replayer.world().scene().slip,
        Some(simx_scenes::SlipConfig::realistic())
    );
}
