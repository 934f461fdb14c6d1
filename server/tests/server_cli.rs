//! The `simx-server` binary as users run it: its help, its errors, and a
//! real listening server on port 0.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::Duration;

use simx_protocol::{ClientFrame, ServerFrame, PROTOCOL_NAME, PROTOCOL_VERSION};

fn server() -> Command {
    Command::new(env!("CARGO_BIN_EXE_simx-server"))
}

#[test]
fn help_and_bad_arguments() {
    let out = server().arg("--help").output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--scene",
        "--port",
        "--bind",
        "--mode",
        "--sync",
        "--sync-clients",
        "--seed",
        "--client-timeout",
        "--autostart",
        "--record",
        "--replay",
    ] {
        assert!(
            help.contains(&format!("\n  {flag} ")),
            "{flag} is not described:\n{help}"
        );
    }

    for (args, expect) in [
        (&["--mode", "warp"][..], "warp"),
        (&["--port", "70000"][..], "--port"),
        (&["--scene", "no_such_scene"][..], "no_such_scene"),
        (&["--client-timeout", "NaN"][..], "--client-timeout"),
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

#[test]
fn listens_on_port_zero_and_says_where() {
    let mut child = server()
        .args(["--port", "0", "--scene", "empty_room", "--mode", "fast"])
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
    let result = std::panic::catch_unwind(|| {
        let mut s = std::net::TcpStream::connect(&addr).unwrap();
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
                assert_eq!(scene, "empty_room");
                assert_eq!(version, PROTOCOL_VERSION);
            }
            other => panic!("expected Welcome, got {other:?}"),
        }
    });
    child.kill().unwrap();
    child.wait().unwrap();
    result.unwrap();
}
