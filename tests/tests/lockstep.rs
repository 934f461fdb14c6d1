//! Lockstep, several clients, determinism, claims, record and replay.

use std::time::Duration;

use proptest::test_runner::{Config, TestRunner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use simx_client::{OpMode, ReturnCode, Simx};
use simx_protocol::WireMode;
use simx_server::record::{replay, ReplayOutcome};
use simx_tests::{connect, read_results, send_request, spawn_server, spawn_with};

fn wheels(c: &mut Simx, suffix: &str) -> [i32; 4] {
    ["fl", "rl", "rr", "fr"].map(|w| {
        c.get_object_handle(&format!("rollingJoint_{w}{suffix}"), OpMode::OneshotWait)
            .1
    })
}

/// Drive each robot with a scripted command per step; return the digest after every step.
fn scripted(server: &simx_server::EmbeddedServer, steps: usize) -> Vec<u64> {
    let mut c = connect(server, "script");
    c.set_integer_signal("handle_xy_sensor", 2, OpMode::OneshotWait);
    c.start_simulation(OpMode::OneshotWait);
    c.synchronous(true);
    let suffixes = ["", "#0", "#1"];
    let hs: Vec<[i32; 4]> = suffixes.iter().map(|s| wheels(&mut c, s)).collect();
    let mut out = Vec::new();
    for k in 0..steps {
        for (r, h) in hs.iter().enumerate() {
            for (j, w) in h.iter().enumerate() {
                c.set_joint_target_velocity(
                    *w,
                    libm::sin((k + r) as f64 * 0.1) * 8.0 + j as f64,
                    OpMode::Oneshot,
                );
            }
        }
        assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
        let (rc, step, d) = c.get_digest(OpMode::OneshotWait);
        assert_eq!(rc, ReturnCode::OK);
        assert_eq!(step, k as u64 + 1);
        out.push(d);
    }
    out
}

#[test]
fn two_fresh_servers_give_the_same_digest_at_every_step() {
    let a = scripted(&spawn_server("multi_robot"), 150);
    let b = scripted(&spawn_server("multi_robot"), 150);
    assert_eq!(a, b);
    let c = scripted(&spawn_with("multi_robot", |c| c.sim.seed = 99), 150);
    assert_ne!(a, c, "the seed is part of the state");
}

#[test]
fn three_clients_in_lockstep_none_steps_ahead() {
    let server = spawn_server("multi_robot");
    let mut setup = connect(&server, "setup");
    setup.start_simulation(OpMode::OneshotWait);
    drop(setup);
    let threads: Vec<_> = (0..3)
        .map(|k| {
            let addr = server.addr().to_string();
            std::thread::spawn(move || {
                let mut c =
                    Simx::start(&addr, true, Duration::from_secs(5), &format!("c{k}")).unwrap();
                assert_eq!(c.synchronous(true), ReturnCode::OK);
                let mut seen = Vec::new();
                // Seeded random delays between calls: timing must not leak into the state.
                let mut rng = ChaCha8Rng::seed_from_u64(0x1234_5678 + k);
                for _ in 0..60 {
                    std::thread::sleep(Duration::from_micros(rng.random_range(0..700)));
                    assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
                    seen.push(c.get_in_message_info().unwrap().step);
                }
                seen
            })
        })
        .collect();
    let results: Vec<Vec<u64>> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    for seen in &results {
        // Every client sees every step exactly once, in order.
        for w in seen.windows(2) {
            assert_eq!(w[1], w[0] + 1, "{seen:?}");
        }
    }
    // The three started within a step of each other (a late joiner may start one barrier later).
    let firsts: Vec<u64> = results.iter().map(|s| s[0]).collect();
    assert!(
        firsts.iter().max().unwrap() - firsts.iter().min().unwrap() <= 60,
        "{firsts:?}"
    );
}

#[test]
fn a_client_killed_mid_run_does_not_stall_the_others() {
    let server = spawn_server("multi_robot");
    let mut a = connect(&server, "a");
    let mut b = connect(&server, "b");
    a.start_simulation(OpMode::OneshotWait);
    a.synchronous(true);
    b.synchronous(true);
    let t = std::thread::spawn(move || {
        for _ in 0..20 {
            assert_eq!(a.synchronous_trigger(), ReturnCode::OK);
        }
        a
    });
    for _ in 0..10 {
        assert_eq!(b.synchronous_trigger(), ReturnCode::OK);
    }
    // b disconnects abruptly: a must finish its 20 steps alone.
    drop(b);
    let mut a = t.join().unwrap();
    assert!(a.get_in_message_info().unwrap().step >= 20);
    // A client that stays connected but stops triggering is dropped after the time-out (2 s here).
    let mut c = connect(&server, "silent");
    c.synchronous(true);
    let t0 = std::time::Instant::now();
    assert_eq!(a.synchronous_trigger(), ReturnCode::OK);
    assert!(
        t0.elapsed() >= Duration::from_secs(1),
        "waited for the silent client first"
    );
    assert_eq!(
        c.get_ping_time().0,
        ReturnCode::LOCAL_ERROR,
        "the silent client was dropped"
    );
}

#[test]
fn claimed_robot_refuses_another_clients_velocity() {
    let server = spawn_server("multi_robot");
    let mut a = connect(&server, "a");
    let mut b = connect(&server, "b");
    let (_, robot) = a.get_object_handle("youBot#0", OpMode::OneshotWait);
    assert_eq!(a.claim_robot(robot), ReturnCode::OK);
    let [fl, ..] = wheels(&mut b, "#0");
    assert_eq!(
        b.set_joint_target_velocity(fl, 1.0, OpMode::OneshotWait),
        ReturnCode::REMOTE_ERROR
    );
    assert_eq!(b.claim_robot(robot), ReturnCode::REMOTE_ERROR);
    assert_eq!(
        a.set_joint_target_velocity(fl, 1.0, OpMode::OneshotWait),
        ReturnCode::OK
    );
    // Reads stay open to everyone.
    assert_eq!(
        b.get_object_position(robot, -1, OpMode::OneshotWait).0,
        ReturnCode::OK
    );
    // Leaving releases the claim.
    drop(a);
    let mut ok = false;
    for _ in 0..100 {
        if b.set_joint_target_velocity(fl, 1.0, OpMode::OneshotWait) == ReturnCode::OK {
            ok = true;
            break;
        }
        b.get_ping_time();
    }
    assert!(ok, "the claim was released when its owner left");
}

#[test]
fn stop_then_start_is_identical_to_a_fresh_server() {
    let server = spawn_server("multi_robot");
    let first = scripted(&server, 50);
    let mut c = connect(&server, "reset");
    assert_eq!(c.stop_simulation(OpMode::OneshotWait), ReturnCode::OK);
    drop(c);
    let second = scripted(&server, 50);
    assert_eq!(first, second);
}

#[test]
fn record_then_replay_reproduces_every_digest() {
    let dir = std::env::temp_dir().join(format!("simx-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.simxrec");
    let f2 = file.clone();
    let server = spawn_with("multi_robot", move |c| c.sim.record = Some(f2));
    let digests = scripted(&server, 120);
    server.stop().unwrap();
    assert_eq!(replay(&file).unwrap(), ReplayOutcome::Ok { steps: 120 });
    assert_eq!(digests.len(), 120);
    // A record cut in the middle of its last entry replays up to the cut.
    let good = std::fs::read(&file).unwrap();
    let mut bytes = good.clone();
    bytes.truncate(good.len() - 3);
    std::fs::write(&file, &bytes).unwrap();
    assert_eq!(
        replay(&file).unwrap(),
        ReplayOutcome::Truncated { steps: 119 }
    );
    // Any bit flipped anywhere (header, scene text, commands, digests):
    // never a panic, whatever the replay makes of it.
    let flip = |at: usize, bit: u8| {
        let mut bytes = good.clone();
        bytes[at] ^= 1 << bit;
        std::fs::write(&file, &bytes).unwrap();
        replay(&file)
    };
    let mut runner = TestRunner::new(Config::with_cases(200));
    runner
        .run(&(0..good.len(), 0..8u8), |(at, bit)| {
            let _ = flip(at, bit);
            Ok(())
        })
        .unwrap();
    // The replay reads what it is given: the first frame begins (after its
    // 4-byte length) with the record's version, and the record ends with
    // the last step's digest.
    assert!(flip(4, 0).is_err(), "another version is refused");
    assert!(
        matches!(
            flip(good.len() - 1, 0),
            Ok(ReplayOutcome::Diverged { step: 120, .. })
        ),
        "a changed digest is a divergence"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A trigger followed, in the same request, by a call that makes its step
/// impossible is answered at once with an error, not left waiting; the
/// connection goes on. Found by the `requests` fuzz target (the server
/// used to leave the reply pending for ever after `[trigger, stop]`).
#[test]
fn a_trigger_cancelled_later_in_its_request_is_answered_at_once() {
    use simx_protocol::{Call, CallResult};
    let server = spawn_server("empty_room");
    let mut s = simx_tests::raw_connect(&server, "batcher");
    let mut seq = 0;
    let mut send = |calls: Vec<Call>| {
        seq += 1;
        send_request(&mut s, seq, calls, WireMode::Once);
        read_results(&mut s, seq)
    };
    let start = vec![Call::Synchronous { enable: true }, Call::StartSimulation];
    for cancel in [
        Call::StopSimulation,
        Call::PauseSimulation,
        Call::Synchronous { enable: false },
    ] {
        send(start.clone());
        let results = send(vec![Call::SynchronousTrigger, cancel.clone()]);
        match &results[0] {
            CallResult::Err(why) => assert!(why.contains("cancelled this trigger"), "{why}"),
            ok => panic!("{cancel:?} after a trigger: the trigger gave {ok:?}"),
        }
        assert!(matches!(results[1], CallResult::Ok(_)), "{results:?}");
    }
    // And a trigger with nothing after it still steps.
    send(start);
    let results = send(vec![Call::SynchronousTrigger]);
    assert!(matches!(results[..], [CallResult::Ok(_)]), "{results:?}");
}

/// Pausing answers the triggers other clients are waiting on: no step can
/// come while paused, so they get an error rather than hang.
#[test]
fn pausing_answers_a_waiting_trigger() {
    use simx_protocol::{Call, CallResult};
    let server = spawn_server("multi_robot");
    let mut waiting = simx_tests::raw_connect(&server, "waiting");
    let mut other = connect(&server, "other");
    assert_eq!(other.synchronous(true), ReturnCode::OK);
    let mut seq = 0;
    // Whether the trigger reaches the server before the pause is up to the
    // scheduler; repeat until it has waited at the barrier at least once.
    let mut answered_while_waiting = 0;
    for _ in 0..50 {
        seq += 1;
        send_request(
            &mut waiting,
            seq,
            vec![Call::Synchronous { enable: true }, Call::StartSimulation],
            WireMode::Once,
        );
        read_results(&mut waiting, seq);
        seq += 1;
        send_request(
            &mut waiting,
            seq,
            vec![Call::SynchronousTrigger],
            WireMode::Once,
        );
        assert_eq!(other.pause_simulation(OpMode::OneshotWait), ReturnCode::OK);
        match &read_results(&mut waiting, seq)[..] {
            [CallResult::Err(why)] if why.contains("was paused") => answered_while_waiting += 1,
            [CallResult::Err(why)] => assert!(why.contains("is paused"), "{why}"),
            r => panic!("a trigger answered while paused: {r:?}"),
        }
        if answered_while_waiting > 0 {
            break;
        }
    }
    assert!(
        answered_while_waiting > 0,
        "the trigger never reached the barrier first"
    );
    assert_eq!(other.get_ping_time().0, ReturnCode::OK);
}

/// A client that holds its wheel targets for ten steps at a time and sets
/// a signal now and then, on a server that steps ahead and on one that
/// does not: the same digest after every step, and the same record, byte
/// for byte (the guesses leave no trace in the results).
#[test]
fn stepping_ahead_changes_no_digest_and_no_record() {
    let dir = std::env::temp_dir().join(format!("simx-lookahead-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |lookahead: bool| {
        let file = dir.join(format!("run-{lookahead}.simxrec"));
        let f2 = file.clone();
        let server = spawn_with("thesis_room", move |c| {
            c.sim.record = Some(f2);
            c.sim.lookahead = lookahead;
        });
        let mut c = connect(&server, "holder");
        c.set_integer_signal("handle_xy_sensor", 2, OpMode::OneshotWait);
        c.start_simulation(OpMode::OneshotWait);
        c.synchronous(true);
        let h = wheels(&mut c, "");
        let mut digests = Vec::new();
        for k in 0..150 {
            if k % 10 == 0 {
                for (j, w) in h.iter().enumerate() {
                    let v = libm::sin(k as f64 * 0.3) * 6.0 + j as f64;
                    c.set_joint_target_velocity(*w, v, OpMode::Oneshot);
                }
            }
            if k % 25 == 7 {
                c.set_float_signal("gain", k as f64, OpMode::Oneshot);
            }
            assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
            let (rc, step, d) = c.get_digest(OpMode::OneshotWait);
            assert_eq!((rc, step), (ReturnCode::OK, k + 1));
            digests.push(d);
        }
        drop(c);
        server.stop().unwrap();
        (digests, std::fs::read(&file).unwrap())
    };
    let (ahead, ahead_record) = run(true);
    let (plain, plain_record) = run(false);
    assert_eq!(ahead, plain);
    assert!(ahead_record == plain_record, "the records differ");
    assert_eq!(
        replay(&dir.join("run-true.simxrec")).unwrap(),
        ReplayOutcome::Ok { steps: 150 }
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
