//! One world, three ways in: the same scene, seed and per-step commands
//! give the same digest after every step whether a legacy client sent
//! them, a native client did, or a `--replay` of the legacy client's
//! record re-ran them; and with `--sync any` a synchronous client of
//! either protocol steps the world on its own (V-REP's rule).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use simx_client::{OpMode as NativeMode, ReturnCode, Simx};
use simx_legacy::client::{int_data, string_data, ClientCommand};
use simx_legacy::ids::{
    GET_INTEGER_PARAMETER, GET_OBJECT_POSITION, INTPARAM_PROGRAM_VERSION, SET_INTEGER_SIGNAL,
    SET_JOINT_TARGET_VELOCITY, SYNCHRONOUS_TRIGGER,
};
use simx_legacy::OpMode;
use simx_server::record::{replay, RecordEntry, RecordHeader, ReplayOutcome, WorldCommand};
use simx_server::world::HOKUYO_SIGNAL;
use simx_server::{EmbeddedServer, Pacing, ServerConfig, SyncRule};
use simx_tests::legacy::LegacyClient;

const WHEELS: [&str; 4] = ["fl", "rl", "rr", "fr"];
const STEPS: usize = 150;

/// A server of `thesis_room` with seed 11 (laser noise on), stepping only
/// on triggers, recording to `record` if given.
fn server(record: Option<PathBuf>, rule: SyncRule, timeout: Duration) -> EmbeddedServer {
    let scene = Arc::new(simx_scenes::builtin("thesis_room").expect("shipped scene"));
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    config.sim.seed = 11;
    config.sim.record = record;
    config.sim.sync_rule = rule;
    config.sim.client_timeout = timeout;
    EmbeddedServer::start_with_legacy(config).expect("server starts")
}

/// Per step, the four wheel velocities (rad/s): seeded, and multiples of
/// 1/8 so that the legacy wire's f32 carries them exactly.
fn commands() -> Vec<[f64; 4]> {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    (0..STEPS)
        .map(|_| std::array::from_fn(|_| f64::from(rng.random_range(-40i32..=40)) / 8.0))
        .collect()
}

/// The legacy client's run: the TRS sequence, per step the wheels with
/// the trigger in one message, then the ping.
fn legacy_run(server: &EmbeddedServer, commands: &[[f64; 4]]) {
    let mut c = LegacyClient::connect(server.legacy_addr().unwrap());
    let wheels = WHEELS.map(|w| int_data(c.handle(&format!("rollingJoint_{w}"))));
    c.call_ok(
        SET_INTEGER_SIGNAL,
        &string_data(HOKUYO_SIGNAL),
        &2i32.to_le_bytes(),
    );
    c.synchronous();
    c.start_simulation();
    let version = int_data(INTPARAM_PROGRAM_VERSION);
    for velocities in commands {
        let pure = velocities.map(|v| (v as f32).to_le_bytes());
        let mut message: Vec<ClientCommand<'_>> = (0..4)
            .map(|i| {
                ClientCommand::new(
                    SET_JOINT_TARGET_VELOCITY,
                    OpMode::Oneshot,
                    &wheels[i],
                    &pure[i],
                )
            })
            .collect();
        message.push(ClientCommand::new(
            SYNCHRONOUS_TRIGGER,
            OpMode::Blocking,
            &[],
            &[],
        ));
        let reply = c.call(&message);
        assert!(reply.commands.iter().all(|r| r.ok), "{reply:?}");
        c.call_ok(GET_INTEGER_PARAMETER, &version, &[]);
    }
}

/// The native client's run of the same commands; the digest after each
/// step, as its trigger's reply header carries it.
fn native_run(server: &EmbeddedServer, commands: &[[f64; 4]]) -> Vec<u64> {
    let mut c = simx_tests::connect(server, "native");
    let wheels = WHEELS.map(|w| {
        let (rc, h) = c.get_object_handle(&format!("rollingJoint_{w}"), NativeMode::OneshotWait);
        assert_eq!(rc, ReturnCode::OK);
        h
    });
    let ok = |rc: ReturnCode| assert_eq!(rc, ReturnCode::OK);
    ok(c.set_integer_signal(HOKUYO_SIGNAL, 2, NativeMode::OneshotWait));
    ok(c.synchronous(true));
    ok(c.start_simulation(NativeMode::OneshotWait));
    commands
        .iter()
        .map(|velocities| {
            c.pause_communication(true);
            for (w, v) in wheels.iter().zip(velocities) {
                c.set_joint_target_velocity(*w, *v, NativeMode::Oneshot);
            }
            ok(c.synchronous_trigger());
            c.pause_communication(false);
            c.get_in_message_info().expect("a reply header").digest
        })
        .collect()
}

/// A record's entries: the commands applied (with the step they came
/// before, the client left out) and the digest after each step.
fn read_record(path: &Path) -> (Vec<(u64, WorldCommand)>, Vec<u64>) {
    let mut input = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let _: RecordHeader = simx_protocol::read_frame(&mut input).unwrap().unwrap();
    let (mut applied, mut digests) = (Vec::new(), Vec::new());
    while let Some(entry) = simx_protocol::read_frame::<RecordEntry, _>(&mut input).unwrap() {
        match entry {
            RecordEntry::Apply { step, command, .. } => applied.push((step, command)),
            RecordEntry::Step { step, digest } => {
                assert_eq!(step, digests.len() as u64 + 1, "steps in order");
                digests.push(digest);
            }
        }
    }
    (applied, digests)
}

#[test]
fn legacy_native_and_replay_give_the_same_digest_after_every_step() {
    let dir = std::env::temp_dir().join(format!("simx-cross-protocol-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (legacy_file, native_file) = (dir.join("legacy.simxrec"), dir.join("native.simxrec"));
    let commands = commands();
    let timeout = Duration::from_secs(5);

    let s = server(Some(legacy_file.clone()), SyncRule::All, timeout);
    legacy_run(&s, &commands);
    s.stop().unwrap();
    let s = server(Some(native_file.clone()), SyncRule::All, timeout);
    let live = native_run(&s, &commands);
    s.stop().unwrap();

    let (legacy_applied, legacy_digests) = read_record(&legacy_file);
    let (native_applied, native_digests) = read_record(&native_file);
    assert_eq!(live.len(), STEPS);
    assert_eq!(
        native_digests, live,
        "the native record holds the live digests"
    );
    assert_eq!(
        legacy_applied, native_applied,
        "the same commands before the same steps"
    );
    for (k, (l, n)) in legacy_digests.iter().zip(&native_digests).enumerate() {
        assert_eq!(l, n, "step {}: legacy and native digests differ", k + 1);
    }
    assert_eq!(legacy_digests.len(), STEPS);
    // The digests change: the robot drives and the laser's noise is drawn.
    let distinct: std::collections::BTreeSet<u64> = live.iter().copied().collect();
    assert_eq!(distinct.len(), STEPS, "every step has its own digest");
    // The replay re-runs the legacy record and checks every step's digest.
    assert_eq!(
        replay(&legacy_file).unwrap(),
        ReplayOutcome::Ok {
            steps: STEPS as u64
        }
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The legacy client's trigger and a ping; the simulation time (ms) of
/// the position read in the ping's message.
fn legacy_step(c: &mut LegacyClient, position: &[u8]) -> i32 {
    c.call_ok(SYNCHRONOUS_TRIGGER, &[], &[]);
    let reply = c.call_ok(GET_OBJECT_POSITION, position, &[]);
    reply.find(GET_OBJECT_POSITION).unwrap().sim_time
}

fn native_step(c: &mut Simx) -> u64 {
    assert_eq!(c.synchronous_trigger(), ReturnCode::OK);
    c.get_in_message_info().expect("a reply header").step
}

/// A legacy and a native client, both synchronous, the simulation started;
/// with the legacy command data of the youBot's world position.
fn synchronous_pair(s: &EmbeddedServer) -> (LegacyClient, Simx, Vec<u8>) {
    let mut legacy = LegacyClient::connect(s.legacy_addr().unwrap());
    let mut native = simx_tests::connect(s, "native");
    let robot = legacy.handle("youBot");
    let position = [robot.to_le_bytes(), (-1i32).to_le_bytes()].concat();
    legacy.synchronous();
    assert_eq!(native.synchronous(true), ReturnCode::OK);
    legacy.start_simulation();
    (legacy, native, position)
}

/// With `--sync any`, a step runs on any synchronous client's trigger:
/// the legacy client steps while the native one, synchronous too, sends
/// nothing for longer than the client time-out (it is not dropped: under
/// this rule nobody waits for it), and then the native client steps alone
/// while the legacy one is silent. Every trigger is one step.
#[test]
fn with_sync_any_a_legacy_or_a_native_trigger_steps_the_world_alone() {
    let timeout = Duration::from_millis(300);
    let s = server(None, SyncRule::Any, timeout);
    let (mut legacy, mut native, position) = synchronous_pair(&s);
    let step_ms = 50;
    let mut steps = 0;
    // Past twice the time-out of silence from the native client.
    let started = Instant::now();
    while started.elapsed() < 2 * timeout || steps < 10 {
        steps += 1;
        assert_eq!(legacy_step(&mut legacy, &position), steps * step_ms);
    }
    for _ in 0..10 {
        steps += 1;
        assert_eq!(
            native_step(&mut native),
            steps as u64,
            "the native client is still served"
        );
    }
    assert_eq!(legacy_step(&mut legacy, &position), (steps + 1) * step_ms);
    s.stop().unwrap();
}

/// The contrast, with `--sync all` (the barrier): a legacy trigger waits
/// for the native client's, and the two make one step.
#[test]
fn with_sync_all_a_legacy_and_a_native_trigger_make_one_step() {
    let s = server(None, SyncRule::All, Duration::from_secs(5));
    let (mut legacy, mut native, position) = synchronous_pair(&s);
    for k in 1..=5u64 {
        legacy.send(&[ClientCommand::new(
            SYNCHRONOUS_TRIGGER,
            OpMode::Blocking,
            &[],
            &[],
        )]);
        assert_eq!(native_step(&mut native), k, "one step for both triggers");
        let trigger = legacy.receive();
        assert!(trigger.find(SYNCHRONOUS_TRIGGER).unwrap().ok);
        let reply = legacy.call_ok(GET_OBJECT_POSITION, &position, &[]);
        assert_eq!(
            reply.find(GET_OBJECT_POSITION).unwrap().sim_time,
            k as i32 * 50
        );
    }
    s.stop().unwrap();
}
