//! The examples in `client/examples/`, run against real servers on port 0,
//! so that they stay correct: each one's logic, and its failing call's
//! reason in its output.

// Each example brings its own copy of `examples/common/mod.rs`, as it has
// when Cargo builds it alone.
#![allow(clippy::duplicate_mod)]

use std::sync::Arc;
use std::time::Duration;

use simx_server::{EmbeddedServer, Pacing, ServerConfig};

#[allow(dead_code)]
#[path = "../examples/drive_square.rs"]
mod drive_square;
#[allow(dead_code)]
#[path = "../examples/lockstep_pair.rs"]
mod lockstep_pair;
#[allow(dead_code)]
#[path = "../examples/realtime_stream.rs"]
mod realtime_stream;

fn server(scene: &str, tweak: impl FnOnce(&mut ServerConfig)) -> EmbeddedServer {
    let scene = Arc::new(simx_scenes::builtin(scene).expect("shipped scene"));
    let mut config = ServerConfig::new(scene);
    config.sim.client_timeout = Duration::from_secs(5);
    tweak(&mut config);
    EmbeddedServer::start(config).expect("server starts")
}

fn text(out: Vec<u8>) -> String {
    String::from_utf8(out).expect("UTF-8 output")
}

#[test]
fn drive_square_closes_the_square_and_scans_the_walls() {
    let server = server("empty_room", |c| c.sim.pacing = Pacing::Sync);
    let mut out = Vec::new();
    let run = drive_square::run(&server.addr().to_string(), &mut out).expect("the example runs");
    let out = text(out);
    assert!(
        out.contains(
            "expected failure: remote API function simxGetObjectHandle failed with return code 8"
        ) && out.contains("no object named \"youbot_center\""),
        "{out}"
    );
    assert_eq!(run.corners.len(), 4, "{out}");
    // Negative forwBackVel at yaw 0 drives along world −y; then the turns
    // are counter-clockwise: (0, −1), (1, −1), (1, 0), back to (0, 0).
    let want = [[0.0, -1.0], [1.0, -1.0], [1.0, 0.0], [0.0, 0.0]];
    for (got, want) in run.corners.iter().zip(want) {
        let off = libm::hypot(got[0] - want[0], got[1] - want[1]);
        assert!(off < 0.05, "corner {got:?}, expected {want:?}\n{out}");
    }
    assert!(libm::hypot(run.end[0] - run.start[0], run.end[1] - run.start[1]) < 0.08);
    // Every scan sees the room's walls: most of its 684 beams end on them
    // (the diagonals of the 7.9 m room are longer than the 5 m range).
    assert!(
        run.hits > 400 * run.steps,
        "{} hits in {} steps",
        run.hits,
        run.steps
    );
}

#[test]
fn realtime_stream_sees_the_simulation_advance_in_buffer_reads() {
    let server = server("empty_room", |c| c.sim.pacing = Pacing::RealTime);
    let mut out = Vec::new();
    let run = realtime_stream::run(
        &server.addr().to_string(),
        Duration::from_millis(1500),
        &mut out,
    )
    .expect("the example runs");
    let out = text(out);
    assert!(
        out.contains("expected failure: simxGetIntegerSignal returned 8: no integer signal named \"no_such_signal\""),
        "{out}"
    );
    let (first, last) = run.sim_time_ms;
    assert!(
        last >= first + 500,
        "simulation time {first}..{last} ms\n{out}"
    );
    assert!(run.iterations >= 10, "{out}");
    assert!(run.scans >= run.iterations / 2, "{out}");
    let moved = libm::hypot(run.end[0] - run.start[0], run.end[1] - run.start[1]);
    assert!(moved > 0.05, "moved {moved} m\n{out}");
}

#[test]
fn lockstep_pair_sees_the_same_steps_and_digests() {
    let server = server("multi_robot", |c| {
        c.sim.pacing = Pacing::Sync;
        c.sim.sync_clients = 2;
    });
    let mut out = Vec::new();
    let [a, b] =
        lockstep_pair::run(&server.addr().to_string(), &mut out).expect("the example runs");
    let out = text(out);
    assert_eq!(a.len(), lockstep_pair::STEPS);
    assert_eq!(a, b, "{out}");
    let steps: Vec<u64> = a.iter().map(|(step, _)| *step).collect();
    assert_eq!(steps, (1..=lockstep_pair::STEPS as u64).collect::<Vec<_>>());
    assert!(out.contains("the same steps and digests: true"), "{out}");
    for robot in ["youBot:", "youBot#0:"] {
        let line = out
            .lines()
            .find(|l| l.starts_with(robot) && l.contains("expected failure"))
            .unwrap_or_else(|| panic!("no failure line for {robot}\n{out}"));
        assert!(line.contains("is claimed by client"), "{line}");
    }
}
