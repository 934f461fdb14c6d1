//! The TRS helpers in the orders users call them, and the reasons a failed
//! call gives, against a real server on port 0.

use std::sync::Arc;
use std::time::Duration;

use simx_client::trs::{
    vrchk, youbot_drive, youbot_hokuyo, youbot_hokuyo_init, youbot_init, YoubotHandles,
};
use simx_client::{Call, OpMode, ReturnCode, Simx};
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

fn sync_server(scene: &str) -> EmbeddedServer {
    let scene = Arc::new(simx_scenes::builtin(scene).expect("shipped scene"));
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    EmbeddedServer::start(config).expect("server starts")
}

fn connect(server: &EmbeddedServer) -> Simx {
    let mut simx = Simx::start(
        &server.addr().to_string(),
        true,
        Duration::from_secs(5),
        "t",
    )
    .expect("connects");
    assert_eq!(simx.synchronous(true), ReturnCode::OK);
    assert_eq!(simx.start_simulation(OpMode::OneshotWait), ReturnCode::OK);
    simx
}

fn position(simx: &mut Simx, object: i32) -> [f64; 3] {
    let (rc, p) = simx.get_object_position(object, -1, OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::OK);
    p
}

#[test]
fn youbot_drive_works_on_its_first_call_with_handles_from_anywhere() {
    let server = sync_server("empty_room");
    let mut simx = connect(&server);
    let mut h = YoubotHandles::default();
    for (k, wheel) in ["fl", "rl", "rr", "fr"].iter().enumerate() {
        let (rc, handle) =
            simx.get_object_handle(&format!("rollingJoint_{wheel}"), OpMode::OneshotWait);
        assert_eq!(rc, ReturnCode::OK);
        h.wheel_joints[k] = handle;
    }
    let (_, center) = simx.get_object_handle("youBot_center", OpMode::OneshotWait);
    let before = position(&mut simx, center);
    for _ in 0..20 {
        h = youbot_drive(&mut simx, h, -0.3, 0.0, 0.0)
            .expect("youbot_drive before any other drive command");
        assert_eq!(simx.synchronous_trigger(), ReturnCode::OK);
    }
    let after = position(&mut simx, center);
    // Negative forwBackVel at yaw 0 drives along world −y.
    assert!(
        after[1] < before[1] - 0.05 && (after[0] - before[0]).abs() < 1e-6,
        "{before:?} → {after:?}"
    );
}

#[test]
fn a_failing_helper_names_itself_and_gives_the_servers_reason() {
    let server = sync_server("empty_room");
    let mut simx = connect(&server);
    let e = youbot_init(&mut simx, "#7").unwrap_err().to_string();
    assert!(e.contains("youbot_init failed with return code 8"), "{e}");
    assert!(e.contains("no object named \"rollingJoint_fl#7\""), "{e}");

    let (_, center) = simx.get_object_handle("youBot_center", OpMode::OneshotWait);
    let h = YoubotHandles {
        wheel_joints: [center; 4],
        ..Default::default()
    };
    // The oneshot's error comes back with its reply: the next call reports it.
    let h = youbot_drive(&mut simx, h, -0.1, 0.0, 0.0).expect("no reply yet");
    assert_eq!(simx.synchronous_trigger(), ReturnCode::OK);
    let e = youbot_drive(&mut simx, h, -0.1, 0.0, 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("youbot_drive failed with return code 8"), "{e}");
    assert!(
        e.contains("\"youBot_center\"") && e.contains("is not a joint"),
        "{e}"
    );
}

#[test]
fn reasons_reach_the_caller_of_blocking_and_non_blocking_calls() {
    let server = sync_server("empty_room");
    let mut simx = Simx::start(
        &server.addr().to_string(),
        true,
        Duration::from_secs(5),
        "t",
    )
    .unwrap();
    // Blocking: the reply is taken out of the inbox, its reason is kept.
    assert_eq!(simx.synchronous_trigger(), ReturnCode::REMOTE_ERROR);
    let failure = simx.last_failure().expect("a failure");
    assert_eq!(failure.call, "simxSynchronousTrigger");
    assert!(
        failure.reason.contains("call synchronous(true) first"),
        "{failure}"
    );
    let (rc, _) = simx.get_object_handle("youbot_center", OpMode::OneshotWait);
    assert_eq!(rc, ReturnCode::REMOTE_ERROR);
    let call = Call::GetObjectHandle {
        name: "youbot_center".into(),
    };
    assert_eq!(
        simx.remote_error_text(&call).as_deref(),
        Some("no object named \"youbot_center\"")
    );
    let e = vrchk(rc, false, "simxGetObjectHandle")
        .unwrap_err()
        .to_string();
    assert!(e.ends_with(": no object named \"youbot_center\""), "{e}");
    // Non-blocking: the reason arrives with the reply, for the next read.
    let (_, s1) = simx.get_object_handle("fastHokuyo_sensor1", OpMode::OneshotWait);
    assert!(!simx.read_vision_sensor(s1, OpMode::Streaming).0.is_ok());
    simx.get_ping_time();
    assert_eq!(
        simx.read_vision_sensor(s1, OpMode::Buffer).0,
        ReturnCode::REMOTE_ERROR
    );
    let failure = simx.last_failure().unwrap();
    assert_eq!(failure.call, "simxReadVisionSensor");
    // The sensor is named, not its robot, and the remedy is given.
    assert!(
        failure.reason.contains("\"fastHokuyo_sensor1\"")
            && failure.reason.contains("handle_xy_sensor"),
        "{failure}"
    );
}

#[test]
fn buffer_reads_are_post_step_as_soon_as_the_trigger_returns() {
    let server = sync_server("empty_room");
    let mut simx = connect(&server);
    let h = youbot_init(&mut simx, "").unwrap();
    let mut h = youbot_hokuyo_init(&mut simx, h).unwrap();
    for step in 1..=30u64 {
        h = youbot_drive(&mut simx, h, -0.4, 0.0, 0.2).unwrap();
        assert_eq!(simx.synchronous_trigger(), ReturnCode::OK);
        // No ping: the trigger's own reply carried this step's streams.
        let (rc, streamed) = simx.get_object_position(h.reference, -1, OpMode::Buffer);
        assert_eq!(rc, ReturnCode::OK);
        let info = simx.get_in_message_info().unwrap();
        assert_eq!(simx.get_last_cmd_time(), info.sim_time_ms);
        let (points, _) = youbot_hokuyo(&mut simx, &h, OpMode::Buffer, None);
        assert_eq!(points.len(), 684, "step {step}");
        assert_eq!(position(&mut simx, h.reference), streamed, "step {step}");
        assert_eq!(simx.get_in_message_info().unwrap().step, info.step);
    }
}
