//! The thesis loop end to end over TCP.

use simx_client::{OpMode, ReturnCode};
use simx_explorer::explore::{coverage, explore, ground_truth, ExploreConfig, PoseChoice};
use simx_scenes::GridSpec;
use simx_tests::{connect, spawn_server};

fn run(scene: &str, seed: u64) -> simx_explorer::explore::Exploration {
    let server = spawn_server(scene);
    let mut simx = connect(&server, "explore");
    let mut cfg = ExploreConfig::thesis("youBot", seed);
    cfg.max_sim_time = 3000.0;
    explore(&mut simx, &cfg).expect("exploration runs")
}

#[test]
fn thesis_room_end_to_end() {
    let scene = simx_scenes::builtin("thesis_room").unwrap();
    let out = run("thesis_room", 1);
    assert!(out.finished.is_thesis_end(), "{:?}", out.finished);
    let (_, reach) = ground_truth(&scene, "youBot", GridSpec::thesis()).unwrap();
    let cov = coverage(&out.map, &reach);
    assert!(cov >= 0.95, "coverage {cov}");
    assert_eq!(out.collisions, 0);
    assert!(out.scans >= 2);
    // Same seed, same map and path.
    let again = run("thesis_room", 1);
    assert_eq!(out.map.digest(), again.map.digest());
    assert_eq!(out.path_length_m, again.path_length_m);
    let other = run("thesis_room", 2);
    assert_ne!(out.map.digest(), other.map.digest());
}

/// An exploration that ends mid-turn leaves its robot at rest: a client
/// that steps the world on after it sees the youBot where it was, once the
/// wheels' deceleration (one or two steps) is over.
#[test]
fn an_ended_exploration_leaves_its_robot_at_rest() {
    let server = spawn_server("thesis_room");
    {
        let mut simx = connect(&server, "explore");
        let mut cfg = ExploreConfig::thesis("youBot", 1);
        cfg.max_sim_time = 20.0;
        let out = explore(&mut simx, &cfg).expect("exploration runs");
        let last = out.trajectory.last().expect("a trajectory");
        let before = &out.trajectory[out.trajectory.len() - 2];
        // One ramped youbot_drive(0, 0, 0) would already stop wheels at
        // or under its ramp's step (0.2 turning, 0.6 driving, in wheel
        // rad/s): faster than that in the last 50 ms step, or this test
        // shows nothing. Wheel radius 0.05 m, a + b = 0.3865 m.
        let turn_step = 0.05 * 0.2 / 0.3865 * 0.05;
        let drive_step = 0.05 * 0.6 * 0.05 * std::f64::consts::SQRT_2;
        let turned = libm::remainder(last.yaw - before.yaw, std::f64::consts::TAU).abs();
        let driven = libm::hypot(last.x - before.x, last.y - before.y);
        assert!(
            turned > turn_step || driven > drive_step,
            "the robot ends at rest or nearly: turned {turned} rad, drove {driven} m"
        );
    }
    let mut c = connect(&server, "after");
    assert_eq!(c.synchronous(true), ReturnCode::OK);
    let (rc, center) = c.get_object_handle("youBot_center", OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    let pose = |c: &mut simx_client::Simx| {
        let (rc_p, p) = c.get_object_position(center, -1, OpMode::OneshotWait);
        let (rc_e, e) = c.get_object_orientation(center, -1, OpMode::OneshotWait);
        assert_eq!((rc_p, rc_e), (ReturnCode::OK, ReturnCode::OK));
        (p, e)
    };
    let settle = |steps: usize, c: &mut simx_client::Simx| {
        for _ in 0..steps {
            assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
        }
    };
    settle(3, &mut c);
    let stopped = pose(&mut c);
    settle(20, &mut c);
    assert_eq!(pose(&mut c), stopped, "the robot still moves");
}

/// Two explorers on their own estimates share them as pose signals, and
/// with the simulator's pose they share nothing.
#[test]
fn explorers_on_estimates_share_their_poses_as_signals() {
    for pose in [PoseChoice::Odometry, PoseChoice::Truth] {
        let server = spawn_server("multi_robot");
        let robots = ["youBot", "youBot#0"];
        std::thread::scope(|s| {
            for robot in robots {
                let server = &server;
                s.spawn(move || {
                    let mut simx = connect(server, robot);
                    let mut cfg = ExploreConfig::thesis(robot, 1);
                    cfg.pose = pose;
                    cfg.max_sim_time = 20.0;
                    explore(&mut simx, &cfg).expect("exploration runs");
                });
            }
        });
        let mut c = connect(&server, "observer");
        for robot in robots {
            let signal = format!("simx.pose.{robot}");
            let (rc, bytes) = c.get_string_signal(&signal, OpMode::OneshotWait);
            if pose == PoseChoice::Truth {
                assert_ne!(rc, ReturnCode::OK, "{robot} shares nothing with the truth");
                continue;
            }
            assert_eq!((rc, bytes.len()), (ReturnCode::OK, 24), "{robot}");
            let v: Vec<f64> = bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                .collect();
            let suffix = robot.strip_prefix("youBot").unwrap();
            let (_, center) =
                c.get_object_handle(&format!("youBot_center{suffix}"), OpMode::OneshotWait);
            let (_, p) = c.get_object_position(center, -1, OpMode::OneshotWait);
            let (_, e) = c.get_object_orientation(center, -1, OpMode::OneshotWait);
            // Exact odometry without slip; the robot stopped after its last estimate.
            let off = ((v[0] - p[0]) * (v[0] - p[0]) + (v[1] - p[1]) * (v[1] - p[1])).sqrt();
            assert!(off < 0.05, "{robot}: shared {v:?}, true {p:?}");
            assert!(
                (v[2] - e[2]).abs() < 0.05,
                "{robot}: yaw {} vs {}",
                v[2],
                e[2]
            );
        }
    }
}
