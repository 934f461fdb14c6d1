//! The hub and every served function against a small fake of the native
//! simulation task.

mod rig;

use std::time::Duration;

use proptest::prelude::*;
use simx_protocol::{Call, SignalKind, SignalValue};

use crate::cbor::{decode, encode, CborLimits, Value};
use crate::hub::{NativeAnswer, Outcome};
use crate::session::{ConnectionId, SessionEvent, SessionId};
use rig::{floats, i, t, Rig, DT};

#[test]
fn the_bootstrap_lists_what_is_served() {
    let mut r = Rig::new();
    assert_eq!(r.ret("zmqRemoteApi.require", vec![t("sim")]), vec![]);
    let info = r.ret("zmqRemoteApi.info", vec![t("sim")]).remove(0);
    for name in [
        "getObject",
        "setStepping",
        "step",
        "getSimulationTime",
        "readVisionSensor",
        "getIntProperty",
    ] {
        assert_eq!(
            info.get(name),
            Some(&Value::map([("func", Value::Map(vec![]))])),
            "{name}"
        );
    }
    assert_eq!(
        info.get("simulation_advancing_running"),
        Some(&Value::map([("const", i(17))]))
    );
    assert!(r
        .err("zmqRemoteApi.require", vec![t("simIK")])
        .contains("simIK"));
    assert_eq!(
        r.ret("zmqRemoteApi.info", vec![t("sim.nothing")]),
        vec![Value::Null]
    );
    assert!(matches!(&r.events[..], [SessionEvent::Opened { uuid, .. }] if uuid == "uuid-a"));
}

#[test]
fn every_listed_function_is_dispatched() {
    let mut r = Rig::new();
    let Value::Map(info) = r.ret("zmqRemoteApi.info", vec![t("sim")]).remove(0) else {
        panic!()
    };
    for (name, entry) in info {
        if entry.get("func").is_some() {
            let func = format!("sim.{}", name.as_str().unwrap());
            let reply = r.call(&func, vec![]);
            let text = reply.get("err").and_then(Value::as_str).unwrap_or("");
            assert!(!text.starts_with("No such function"), "{func}: {reply:?}");
        }
    }
}

#[test]
fn unknown_functions_get_coppeliasims_error() {
    let mut r = Rig::new();
    assert_eq!(r.err("sim.foo", vec![]), "No such function: sim.foo");
    assert_eq!(
        r.err("simIK.solve", vec![]),
        "No such function: simIK.solve"
    );
    // And the client goes on.
    assert_eq!(r.ret("sim.getObject", vec![t("/youBot")]), vec![i(0)]);
}

#[test]
fn object_lookup_by_path_alias_and_legacy_name() {
    let mut r = Rig::new();
    assert_eq!(
        r.ret("sim.getObject", vec![t("/youBot[1]/rollingJoint_fl")]),
        vec![i(12)]
    );
    assert_eq!(
        r.ret(
            "sim.getObject",
            vec![t("/fastHokuyo_sensor2"), Value::map([("index", i(1))])]
        ),
        vec![i(14)]
    );
    assert_eq!(
        r.ret(
            "sim.getObject",
            vec![t("/nothing"), Value::map([("noError", Value::Bool(true))])]
        ),
        vec![i(-1)]
    );
    let e = r.err("sim.getObject", vec![t("/nothing")]);
    assert!(
        e.starts_with("in sim.getObject: object does not exist, or alias/path is ill formatted."),
        "{e}"
    );
    assert_eq!(
        r.err("sim.getObject", vec![]),
        "in sim.getObject: the function requires more arguments."
    );
    assert_eq!(
        r.err("sim.getObject", vec![i(3)]),
        "in sim.getObject: one of the function's argument type is not correct."
    );
    assert_eq!(
        r.ret("sim.getObjectHandle", vec![t("rollingJoint_fl#0")]),
        vec![i(12)]
    );
    assert_eq!(
        r.ret("sim.getObjectAlias", vec![i(10), i(2)]),
        vec![t("/youBot[1]")]
    );
    assert_eq!(
        r.ret(
            "sim.getObject",
            vec![t("./rollingJoint_fl"), Value::map([("proxy", i(10))])]
        ),
        vec![i(12)]
    );
}

#[test]
fn positions_orientations_quaternions_and_poses() {
    let mut r = Rig::new();
    assert_eq!(
        floats(&r.ret("sim.getObjectPosition", vec![i(2)])[0]),
        vec![2.0, -1.0, 0.5]
    );
    assert_eq!(
        floats(&r.ret("sim.getObjectPosition", vec![i(2), i(-11)])[0]),
        vec![2.0, 0.0, 0.5],
        "the parent, youBot"
    );
    assert_eq!(
        floats(&r.ret("sim.getObjectPosition", vec![i(0), i(-11)])[0]),
        vec![0.0, -1.0, 0.5],
        "a root's parent is the world"
    );
    assert_eq!(
        floats(&r.ret("sim.getObjectOrientation", vec![i(10), i(-1)])[0]),
        vec![0.0, 0.0, 1.0]
    );
    let q = floats(&r.ret("sim.getObjectQuaternion", vec![i(10)])[0]);
    let (s, c) = libm::sincos(0.5);
    assert!((q[2] - s).abs() < 1e-15 && (q[3] - c).abs() < 1e-15 && q[0] == 0.0 && q[1] == 0.0);
    let qw = floats(&r.ret("sim.getObjectQuaternion", vec![i(10 | 0x0100_0000)])[0]);
    assert_eq!(qw, vec![q[3], q[0], q[1], q[2]]);
    let pose = floats(&r.ret("sim.getObjectPose", vec![i(10), i(20)])[0]);
    assert_eq!(&pose[..3], &[10.0, 20.0, 0.5]);
    assert_eq!(&pose[3..], &q[..]);
    assert_eq!(
        r.err("sim.getObjectPosition", vec![i(99)]),
        "in sim.getObjectPosition: object does not exist."
    );
    assert_eq!(
        r.err("sim.getObjectPosition", vec![i(2), i(99)]),
        "in sim.getObjectPosition: object does not exist."
    );
}

#[test]
fn joints_and_the_hokuyo() {
    let mut r = Rig::new();
    assert_eq!(
        r.ret("sim.setJointTargetVelocity", vec![i(2), i(0)]),
        vec![],
        "an int velocity is fine"
    );
    assert_eq!(
        r.ret(
            "sim.setJointTargetVelocity",
            vec![i(2), Value::Float(-1.5), Value::Array(vec![])]
        ),
        vec![]
    );
    assert!(r
        .err(
            "sim.setJointTargetVelocity",
            vec![i(2), Value::Float(f64::NAN)]
        )
        .contains("not finite"));
    assert_eq!(
        r.ret("sim.getJointPosition", vec![i(12)]),
        vec![Value::Float(0.12)]
    );
    assert_eq!(
        r.ret("sim.getJointVelocity", vec![i(12)]),
        vec![Value::Float(-6.0)]
    );
    for (func, handle) in [
        ("sim.getObjectVelocity", 10),
        ("sim.getVelocity", 10),
        ("sim.getObjectVelocity", 10 | 0x0040_0000),
    ] {
        let v = r.ret(func, vec![i(handle)]);
        assert_eq!(v.len(), 2, "{func}: two lists, as CoppeliaSim returns");
        assert_eq!(floats(&v[0]), vec![10.0, 0.25, 0.0], "{func}");
        assert_eq!(floats(&v[1]), vec![0.0, 0.0, -1.5], "{func}");
    }
    assert_eq!(
        r.err("sim.getObjectVelocity", vec![i(99)]),
        "in sim.getObjectVelocity: object does not exist."
    );
    let scan = r.ret("sim.readVisionSensor", vec![i(13)]);
    assert_eq!(scan.len(), 3);
    assert_eq!(scan[0], i(1));
    assert_eq!(floats(&scan[1]).len(), 15);
    assert_eq!(floats(&scan[2])[..2], [342.0, 1.0]);
    assert_eq!(
        r.ret("sim.readVisionSensor", vec![i(2)]),
        vec![i(-1)],
        "a bare -1, as CoppeliaSim"
    );
    assert_eq!(
        r.err("sim.readVisionSensor", vec![i(99)]),
        "in sim.readVisionSensor: object does not exist."
    );
}

#[test]
fn time_state_and_start_pause_stop() {
    let mut r = Rig::new();
    r.sim.free_steps_per_poll = 0;
    assert_eq!(r.ret("sim.getSimulationState", vec![]), vec![i(0)]);
    assert_eq!(
        r.ret("sim.getSimulationTimeStep", vec![]),
        vec![Value::Float(DT)]
    );
    assert_eq!(
        r.ret("sim.pauseSimulation", vec![]),
        vec![],
        "pausing a stopped simulation does nothing"
    );
    assert_eq!(r.ret("sim.startSimulation", vec![]), vec![]);
    assert_eq!(r.ret("sim.getSimulationState", vec![]), vec![i(17)]);
    r.sim.step = 3;
    assert_eq!(
        r.ret("sim.getSimulationTime", vec![]),
        vec![Value::Float(3.0 * DT)]
    );
    assert_eq!(r.ret("sim.pauseSimulation", vec![]), vec![]);
    assert_eq!(r.ret("sim.getSimulationState", vec![]), vec![i(8)]);
    assert_eq!(
        r.ret("sim.stopSimulation", vec![Value::Bool(false)]),
        vec![]
    );
    assert_eq!(
        r.ret("sim.getSimulationTime", vec![]),
        vec![Value::Float(0.0)]
    );
    assert_eq!(r.ret("sim.getInt32Param", vec![i(1)]), vec![i(40700)]);
    assert_eq!(
        r.ret("sim.getFloatParam", vec![i(1)]),
        vec![Value::Float(DT)]
    );
    assert_eq!(
        r.ret("sim.getBoolParam", vec![i(34)]),
        vec![Value::Bool(true)]
    );
    assert_eq!(r.ret("sim.addLog", vec![i(450), t("hello")]), vec![]);
}

#[test]
fn stepping_nests_like_a_counter_and_step_triggers_the_barrier() {
    let mut r = Rig::new();
    r.ret("sim.startSimulation", vec![]);
    assert_eq!(
        r.ret("sim.setStepping", vec![Value::Bool(true)]),
        vec![i(0)]
    );
    assert_eq!(
        r.ret("sim.setStepping", vec![Value::Bool(true)]),
        vec![i(1)]
    );
    let synchronous_calls = r
        .works
        .iter()
        .filter(|w| w.1.iter().any(|c| matches!(c, Call::Synchronous { .. })))
        .count();
    assert_eq!(
        synchronous_calls, 1,
        "only the 0 → 1 transition reaches the simulation"
    );
    for k in 1..=3 {
        assert_eq!(r.ret("sim.step", vec![]), vec![]);
        assert_eq!(
            r.ret("sim.getSimulationTime", vec![]),
            vec![Value::Float(k as f64 * DT)]
        );
    }
    assert_eq!(
        r.ret("sim.step", vec![Value::Bool(true)]),
        vec![],
        "client.step(wait=True) sends [True]"
    );
    assert_eq!(
        r.ret("sim.setStepping", vec![Value::Bool(false)]),
        vec![i(2)]
    );
    assert!(r.sim.synchronous.contains(&SessionId(0)));
    assert_eq!(
        r.ret("sim.setStepping", vec![Value::Bool(false)]),
        vec![i(1)]
    );
    assert!(r.sim.synchronous.is_empty());
    assert_eq!(
        r.ret("sim.setStepping", vec![Value::Bool(false)]),
        vec![i(0)],
        "never below 0"
    );
}

#[test]
fn step_outside_stepping_mode_waits_for_the_next_step_without_holding_it() {
    let mut r = Rig::new();
    assert_eq!(
        r.ret("sim.step", vec![]),
        vec![],
        "stopped: returns at once"
    );
    r.ret("sim.startSimulation", vec![]);
    r.sim.free_steps_per_poll = 0;
    // The fake steps by itself only after three polls.
    let before = r.works.len();
    r.sim.step = 7;
    let mut rig_steps = 0;
    let conn = ConnectionId(1);
    let body = encode(&Value::map([
        ("func", t("sim.step")),
        ("args", Value::Array(vec![])),
        ("uuid", t("uuid-a")),
    ]));
    let mut outcome = r.hub.handle(conn, &body, r.now);
    let reply = loop {
        match outcome {
            Outcome::Reply(b) => break decode(&b, &CborLimits::default()).unwrap(),
            Outcome::Native(w) => {
                assert!(w.calls.is_empty(), "a poll, not a trigger");
                rig_steps += 1;
                if rig_steps == 3 {
                    r.sim.step += 1;
                }
                let reply = r.sim.answer(w.session, &w.calls);
                outcome = r.hub.resume(w.pending, &NativeAnswer::Reply(reply), r.now);
            }
        }
    };
    assert_eq!(reply, Value::map([("ret", Value::Array(vec![]))]));
    assert_eq!(rig_steps, 3);
    assert!(
        r.sim.synchronous.is_empty(),
        "the client never joined the barrier"
    );
    assert_eq!(r.works.len(), before);
}

#[test]
fn a_remote_stop_switches_stepping_off_for_every_client() {
    let mut r = Rig::new();
    r.call_as(1, "a", "sim.setStepping", vec![Value::Bool(true)]);
    r.call_as(2, "b", "sim.setStepping", vec![Value::Bool(true)]);
    r.call_as(3, "c", "sim.getSimulationTime", vec![]);
    assert_eq!(r.sim.synchronous.len(), 2);
    r.call_as(3, "c", "sim.stopSimulation", vec![]);
    let (_, calls, others, _) = r.works.last().unwrap().clone();
    assert_eq!(calls, vec![Call::StopSimulation]);
    assert_eq!(others.len(), 2);
    assert!(r.sim.synchronous.is_empty());
    let prev = r.call_as(1, "a", "sim.setStepping", vec![Value::Bool(true)]);
    assert_eq!(
        prev,
        Value::map([("ret", Value::Array(vec![i(0)]))]),
        "the level was cleared"
    );
}

#[test]
fn legacy_signals() {
    let mut r = Rig::new();
    r.ret("sim.setInt32Signal", vec![t("handle_xy_sensor"), i(2)]);
    assert_eq!(
        r.ret("sim.getInt32Signal", vec![t("handle_xy_sensor")]),
        vec![i(2)]
    );
    assert_eq!(
        r.ret("sim.getInt32Signal", vec![t("missing")]),
        vec![],
        "None, not an error"
    );
    r.ret("sim.clearInt32Signal", vec![t("handle_xy_sensor")]);
    assert_eq!(
        r.ret("sim.getInt32Signal", vec![t("handle_xy_sensor")]),
        vec![]
    );
    assert!(r
        .err("sim.setInt32Signal", vec![t("x"), Value::Int(1 << 40)])
        .contains("argument type"));
    r.ret("sim.setFloatSignal", vec![t("f"), i(3)]);
    assert_eq!(
        r.ret("sim.getFloatSignal", vec![t("f")]),
        vec![Value::Float(3.0)]
    );
    r.ret("sim.setStringSignal", vec![t("s"), t("héllo")]);
    assert_eq!(r.ret("sim.getStringSignal", vec![t("s")]), vec![t("héllo")]);
    r.ret(
        "sim.setBufferSignal",
        vec![t("b"), Value::Bytes(vec![0, 0xff])],
    );
    assert_eq!(
        r.ret("sim.getBufferSignal", vec![t("b")]),
        vec![Value::Bytes(vec![0, 0xff])]
    );
    assert_eq!(
        r.ret("sim.getStringSignal", vec![t("b")]),
        vec![Value::Bytes(vec![0, 0xff])],
        "never invalid text"
    );
    assert!(r
        .err("sim.setInt32Signal", vec![t(&"n".repeat(1025)), i(1)])
        .contains("at most 1024"));
}

#[test]
fn properties_carry_signals() {
    let mut r = Rig::new();
    let scene = || i(-12);
    r.ret("sim.setIntProperty", vec![scene(), t("signal.count"), i(5)]);
    assert_eq!(
        r.sim
            .signals
            .get(&(SignalKind::Integer, "signal.count".to_string())),
        Some(&SignalValue::Integer(5)),
        "its own name space"
    );
    assert_eq!(
        r.ret("sim.getIntProperty", vec![scene(), t("signal.count")]),
        vec![i(5)]
    );
    r.ret("sim.setInt32Signal", vec![t("legacy"), i(9)]);
    assert_eq!(
        r.ret(
            "sim.getIntProperty",
            vec![scene(), t("signal.ILEGACY.legacy")]
        ),
        vec![i(9)]
    );
    assert_eq!(
        r.err("sim.getIntProperty", vec![scene(), t("signal.none")]),
        "in sim.getIntProperty: property is unknown."
    );
    let no_error = Value::map([("noError", Value::Bool(true))]);
    assert_eq!(
        r.ret(
            "sim.getFloatProperty",
            vec![scene(), t("signal.none"), no_error]
        ),
        vec![Value::Null]
    );
    r.ret(
        "sim.setBufferProperty",
        vec![scene(), t("signal.SLEGACY.buf"), Value::Bytes(vec![1, 2])],
    );
    assert_eq!(
        r.ret("sim.getBufferSignal", vec![t("buf")]),
        vec![Value::Bytes(vec![1, 2])]
    );
    r.ret(
        "sim.setStringProperty",
        vec![scene(), t("signal.name"), t("youBot")],
    );
    assert_eq!(
        r.ret("sim.getStringProperty", vec![scene(), t("signal.name")]),
        vec![t("youBot")]
    );
    assert!(r
        .err(
            "sim.getFloatProperty",
            vec![scene(), t("signal.ILEGACY.legacy")]
        )
        .ends_with("property type mismatch."));
    assert!(r
        .err("sim.getIntProperty", vec![i(3), t("signal.count")])
        .contains("sim.handle_scene"));
    assert!(r
        .err("sim.getIntProperty", vec![scene(), t("objectName")])
        .ends_with("property is unknown."));
    assert!(r
        .err("sim.removeProperty", vec![scene(), t("signal.ILEGACY.")])
        .ends_with("invalid property name."));
    r.ret(
        "sim.removeProperty",
        vec![scene(), t("signal.ILEGACY.legacy")],
    );
    assert_eq!(r.ret("sim.getInt32Signal", vec![t("legacy")]), vec![]);
}

#[test]
fn malformed_requests_and_control_words() {
    let mut r = Rig::new();
    let reply = r.raw(ConnectionId(1), &[0xff, 0x00]);
    assert!(reply
        .get("err")
        .and_then(Value::as_str)
        .unwrap()
        .starts_with("simx: malformed CBOR"));
    let v1 = r.raw(
        ConnectionId(1),
        &encode(&Value::map([
            ("func", t("sim.getObject")),
            ("args", Value::Array(vec![])),
        ])),
    );
    assert_eq!(v1.get("success"), Some(&Value::Bool(false)));
    let eval = r.raw(
        ConnectionId(1),
        &encode(&Value::map([("eval", t("return 1")), ("uuid", t("u"))])),
    );
    assert!(eval.get("err").is_some());
    r.call("sim.getSimulationTime", vec![]);
    assert_eq!(
        r.call("_*executed*_", vec![]),
        Value::map([("ret", Value::Array(vec![]))])
    );
    assert_eq!(r.call("_*end*_", vec![]), Value::Map(vec![]));
    assert!(matches!(
        r.events.last(),
        Some(SessionEvent::Closed {
            why: "it said _*end*_",
            ..
        })
    ));
    assert_eq!(r.hub.session_count(), 0);
}

#[test]
fn a_failed_native_answer_is_an_error_except_for_step() {
    let mut r = Rig::new();
    let body = |f: &str| {
        encode(&Value::map([
            ("func", t(f)),
            ("args", Value::Array(vec![i(2)])),
            ("uuid", t("u")),
        ]))
    };
    for (func, expect_err) in [
        ("sim.getJointPosition", true),
        ("sim.step", false),
        ("sim.readVisionSensor", false),
    ] {
        let Outcome::Native(w) = r.hub.handle(ConnectionId(1), &body(func), r.now) else {
            panic!("{func}")
        };
        let Outcome::Reply(b) = r.hub.resume(
            w.pending,
            &NativeAnswer::Failed("shutting down".into()),
            r.now,
        ) else {
            panic!()
        };
        let reply = decode(&b, &CborLimits::default()).unwrap();
        assert_eq!(reply.get("err").is_some(), expect_err, "{func}: {reply:?}");
    }
}

#[test]
fn one_call_at_a_time_while_a_uuid_waits_in_step() {
    let mut r = Rig::new();
    r.ret("sim.startSimulation", vec![]);
    r.ret("sim.setStepping", vec![Value::Bool(true)]);
    let step = encode(&Value::map([
        ("func", t("sim.step")),
        ("args", Value::Array(vec![])),
        ("uuid", t("uuid-a")),
    ]));
    let Outcome::Native(w) = r.hub.handle(ConnectionId(1), &step, r.now) else {
        panic!()
    };
    let e = r.call_as(2, "uuid-a", "sim.getSimulationTime", vec![]);
    assert!(e
        .get("err")
        .and_then(Value::as_str)
        .unwrap()
        .contains("waiting in sim.step"));
    let other = r.call_as(3, "uuid-b", "sim.getSimulationTime", vec![]);
    assert!(other.get("ret").is_some(), "other clients go on");
    let reply = r.sim.answer(w.session, &w.calls);
    assert!(matches!(
        r.hub.resume(w.pending, &NativeAnswer::Reply(reply), r.now),
        Outcome::Reply(_)
    ));
    assert!(r
        .call_as(2, "uuid-a", "sim.getSimulationTime", vec![])
        .get("ret")
        .is_some());
}

#[test]
fn sessions_end_with_their_last_connection_or_when_idle() {
    let mut r = Rig::new();
    r.call_as(1, "a", "sim.getSimulationTime", vec![]);
    r.call_as(2, "b", "sim.getSimulationTime", vec![]);
    r.hub.disconnect(ConnectionId(1));
    r.events.extend(r.hub.take_events());
    assert!(matches!(
        r.events.last(),
        Some(SessionEvent::Closed {
            id: SessionId(0),
            ..
        })
    ));
    let deadline = r.hub.next_idle_deadline().unwrap();
    r.hub.evict_idle(deadline + Duration::from_millis(1));
    assert_eq!(r.hub.session_count(), 0);
}

proptest! {
    #[test]
    fn any_arguments_to_any_function_get_a_reply(
        which in 0usize..64,
        args in prop::collection::vec(prop_oneof![
            Just(Value::Null),
            any::<bool>().prop_map(Value::Bool),
            (-30i64..30).prop_map(Value::from),
            any::<i64>().prop_map(Value::from),
            any::<f64>().prop_map(Value::Float),
            "[/a-zA-Z_.#\\[\\]{}*?0-9]{0,20}".prop_map(Value::Text),
            prop::collection::vec(any::<u8>(), 0..8).prop_map(Value::Bytes),
            Just(Value::map([("noError", Value::Bool(true)), ("index", Value::from(1))])),
        ], 0..5),
    ) {
        let mut r = Rig::new();
        let names: Vec<&str> = crate::dispatch::function_names().collect();
        let func = format!("sim.{}", names[which % names.len()]);
        r.ret("sim.startSimulation", vec![]);
        let reply = r.call(&func, args);
        prop_assert!(reply.get("ret").is_some() || reply.get("err").is_some(), "{}: {:?}", func, reply);
    }
}
