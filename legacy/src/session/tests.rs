//! The session against a fake world that answers simx calls the way the
//! simulation task does (trigger answered after the step it releases).

use std::collections::BTreeMap;

use simx_protocol::{Reply, ReplyHeader, SignalValue, Value};

use super::*;
use crate::command::{encode_chunk, Block, OPTION_NO_MERGE};
use crate::ids::*;
use crate::native::DEFAULT_PROGRAM_VERSION;
use crate::opmode::{id_of_word, word};
use crate::test_bytes::{hex, GET_HANDLE_YOUBOT};

/// A world of a youBot (handle 10), a joint (11) whose position is the
/// step count, and integer signals.
#[derive(Default)]
struct FakeWorld {
    step: u64,
    running: bool,
    synchronous: bool,
    ints: BTreeMap<String, i32>,
    strings: BTreeMap<String, Vec<u8>>,
    requests: usize,
}

impl FakeWorld {
    fn run(&mut self, request: Request) -> Reply {
        self.requests += 1;
        let mut trigger = false;
        let results = request
            .commands
            .into_iter()
            .map(|c| {
                trigger |= matches!(c.call, Call::SynchronousTrigger);
                self.call(c.call)
            })
            .collect();
        if trigger && self.synchronous && self.running {
            self.step += 1;
        }
        Reply {
            seq: request.seq,
            header: ReplyHeader {
                step: self.step,
                sim_time_ms: self.step * 50,
                server_state: u8::from(self.running),
                digest: 0,
            },
            results,
            streams: vec![],
        }
    }

    fn call(&mut self, call: Call) -> CallResult {
        let err = |why: &str| CallResult::Err(why.into());
        CallResult::Ok(match call {
            Call::GetObjectHandle { name } if name == "youBot" => Value::Handle(10),
            Call::GetObjectHandle { .. } => return err("no such object"),
            Call::GetObjectPosition { .. } => Value::Vec3([1.0, 2.0, 0.5]),
            Call::GetObjectOrientation { .. } => Value::Vec3([0.0, 0.0, 1.0]),
            Call::GetJointPosition { joint: 11 } => Value::Float(self.step as f64),
            Call::GetJointVelocity { joint: 11 } => Value::Float(-2.5),
            Call::SetJointTargetVelocity { .. } | Call::Ping => Value::None,
            Call::StartSimulation => {
                self.running = true;
                Value::None
            }
            Call::Synchronous { enable } => {
                self.synchronous = enable;
                Value::None
            }
            Call::SynchronousTrigger if self.synchronous && self.running => Value::None,
            Call::SynchronousTrigger => return err("not stepping"),
            Call::SetSignal {
                name,
                value: SignalValue::Integer(value),
            } => {
                self.ints.insert(name, value);
                Value::None
            }
            Call::GetSignal {
                kind: simx_protocol::SignalKind::Integer,
                name,
            } => match self.ints.get(&name) {
                Some(v) => Value::Int(*v),
                None => return err("no signal"),
            },
            Call::SetSignal {
                name,
                value: SignalValue::String(value),
            } => {
                self.strings.insert(name, value);
                Value::None
            }
            Call::ReadVisionSensor { .. } => Value::Vision {
                detection: false,
                packets: vec![vec![0.0; 15].into(), vec![0.5; 6].into()],
            },
            other => return CallResult::Err(format!("fake world: {other:?}")),
        })
    }
}

/// A client: numbers its messages and cuts them into packets.
struct Client {
    next_id: i32,
}

/// One reply command: word, command data, pure data, status, sim_time.
type Got = (i32, Vec<u8>, Vec<u8>, u8, i32);

fn block(id: u16, mode: OpMode, data: &[u8], pure: &[u8], delay: u16, options: u8) -> Vec<u8> {
    let mut out = Vec::new();
    Block {
        word: word(id, mode),
        data,
        pure,
        delay_or_split: delay,
        sim_time: 0,
        status: options,
    }
    .encode(&mut out);
    out
}

fn int(v: i32) -> Vec<u8> {
    v.to_le_bytes().to_vec()
}

fn ints(a: i32, b: i32) -> Vec<u8> {
    [a.to_le_bytes(), b.to_le_bytes()].concat()
}

impl Client {
    fn new() -> Client {
        Client { next_id: 0 }
    }

    fn message(&mut self, blocks: &[Vec<u8>]) -> Vec<u8> {
        let mut m = Vec::new();
        MessageHeader {
            version: SIMX_VERSION,
            message_id: self.next_id,
            client_time: 1000 + self.next_id,
            ..MessageHeader::default()
        }
        .encode(&mut m);
        self.next_id += 1;
        for b in blocks {
            m.extend_from_slice(b);
        }
        encode_packets(&m, 1300).unwrap()
    }
}

/// Send `bytes` through `session` and `world`: the reply's header and commands.
fn exchange(
    session: &mut Session,
    world: &mut FakeWorld,
    bytes: &[u8],
    now_ms: u64,
) -> (MessageHeader, Vec<Got>, bool) {
    let mut input = bytes;
    let mut pass = session
        .feed(&mut input, now_ms)
        .unwrap()
        .expect("a whole message");
    assert!(input.is_empty());
    let reply = pass.take_request(7).map(|r| world.run(r));
    let answer = session.answer(pass, reply.as_ref()).unwrap();
    let (header, got) = read_reply(&answer.bytes);
    (header, got, answer.close)
}

fn read_reply(bytes: &[u8]) -> (MessageHeader, Vec<Got>) {
    let mut input = bytes;
    let message = PacketReader::new(usize::MAX, 32767)
        .push(&mut input)
        .unwrap()
        .unwrap();
    let m = decode_message(&message, usize::MAX).unwrap();
    let got = m
        .commands
        .iter()
        .map(|c| {
            assert!(!c.is_chunk(), "replies are whole");
            (
                c.header.word,
                c.data.to_vec(),
                c.pure.to_vec(),
                c.header.status,
                c.header.sim_time,
            )
        })
        .collect();
    (m.header, got)
}

fn setup() -> (Session, FakeWorld, Client) {
    (
        Session::new(SessionConfig::default()),
        FakeWorld::default(),
        Client::new(),
    )
}

#[test]
fn the_captured_get_object_handle_gets_the_reply_the_client_expects() {
    let (mut session, mut world, _) = setup();
    let bytes = encode_packets(&hex(GET_HANDLE_YOUBOT), 1300).unwrap();
    let mut input = &bytes[..];
    let mut pass = session.feed(&mut input, 5).unwrap().unwrap();
    assert_eq!(
        pass.calls(),
        [Call::GetObjectHandle {
            name: "youBot".into()
        }]
    );
    let reply = world.run(pass.take_request(1).unwrap());
    let answer = session.answer(pass, Some(&reply)).unwrap();
    // One packet: marker 1, 18 + 37 bytes, none to follow.
    assert_eq!(answer.bytes[..6], hex("0100 3700 0000"));
    let message = &answer.bytes[6..];
    assert_eq!(message[..11], hex("0000 0b 00000000 a46d8403"));
    assert_eq!(
        message[18..],
        hex("25000000 25000000 0700 00000000 01300100 0000 00000000 00 00 796f75426f7400 0a000000")
    );
    assert!(!answer.close);
}

#[test]
fn a_header_only_message_gets_a_header_only_reply_without_the_world() {
    let (mut session, mut world, mut client) = setup();
    let (header, got, _) = exchange(&mut session, &mut world, &client.message(&[]), 0);
    assert_eq!((header.message_id, header.client_time), (0, 1000));
    assert!(got.is_empty());
    assert_eq!(world.requests, 0);
}

#[test]
fn an_unknown_or_unserved_command_is_answered_with_status_bit_0() {
    let (mut session, mut world, mut client) = setup();
    let blocks = [
        block(0x1234, OpMode::Blocking, &int(5), &[], 0, 0),
        block(0x4000, OpMode::Blocking, &[], b"xyz", 0, 0),
        block(
            SET_OBJECT_POSITION,
            OpMode::Oneshot,
            &int(10),
            &[0; 16],
            0,
            0,
        ),
        block(GET_OBJECT_HANDLE, OpMode::Blocking, b"nobody\0", &[], 0, 0),
        block(GET_JOINT_POSITION, OpMode::Buffer, &int(11), &[], 0, 0),
    ];
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&blocks), 0);
    let summary: Vec<(u16, Vec<u8>, u8)> = got
        .iter()
        .map(|(w, d, p, s, _)| (id_of_word(*w), d.clone(), *s | p.len() as u8))
        .collect();
    assert_eq!(
        summary,
        [
            (0x1234, int(5), STATUS_ERROR),
            (0x4000, vec![], STATUS_ERROR),
            (SET_OBJECT_POSITION, int(10), STATUS_ERROR),
            (GET_OBJECT_HANDLE, b"nobody\0".to_vec(), STATUS_ERROR),
            (GET_JOINT_POSITION, int(11), STATUS_ERROR),
        ]
    );
}

#[test]
fn a_stream_runs_again_after_its_delay_and_stops_on_discontinue() {
    let (mut session, mut world, mut client) = setup();
    let data = ints(10, -1);
    let stream = block(GET_OBJECT_POSITION, OpMode::Streaming, &data, &[], 100, 0);
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[stream]), 1000);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].0, 0x0002_200E, "the reply echoes the streaming mode");
    assert_eq!(got[0].2, [1.0f32, 2.0, 0.5].map(f32::to_le_bytes).concat());
    let runs = |session: &mut Session, world: &mut FakeWorld, client: &mut Client, t| {
        exchange(session, world, &client.message(&[]), t).1.len()
    };
    assert_eq!(
        runs(&mut session, &mut world, &mut client, 1050),
        0,
        "within its delay"
    );
    assert_eq!(runs(&mut session, &mut world, &mut client, 1100), 1);
    assert_eq!(runs(&mut session, &mut world, &mut client, 1150), 0);
    let stop = block(GET_OBJECT_POSITION, OpMode::Discontinue, &data, &[], 0, 0);
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[stop]), 1300);
    assert_eq!(got, [(0x0005_200E, data, vec![], 0, 0)]);
    assert_eq!(session.stream_count(), 0);
    assert_eq!(runs(&mut session, &mut world, &mut client, 5000), 0);
}

#[test]
fn a_blocking_call_with_a_streams_key_replaces_the_stream() {
    // DQ's connect streams integer parameter 1; its first step wait asks it blocking.
    let (mut session, mut world, mut client) = setup();
    let param = int(INTPARAM_PROGRAM_VERSION);
    let stream = block(GET_INTEGER_PARAMETER, OpMode::Streaming, &param, &[], 0, 0);
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[stream]), 0);
    assert_eq!(got[0].2, DEFAULT_PROGRAM_VERSION.to_le_bytes());
    assert_eq!(
        exchange(&mut session, &mut world, &client.message(&[]), 1)
            .1
            .len(),
        1
    );
    let ping = block(GET_INTEGER_PARAMETER, OpMode::Blocking, &param, &[], 0, 0);
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[ping]), 2);
    assert_eq!(got.len(), 1, "one reply for the key, not two");
    assert_eq!(got[0].0, 0x0001_1021);
    assert_eq!(session.stream_count(), 0);
    assert!(exchange(&mut session, &mut world, &client.message(&[]), 3)
        .1
        .is_empty());
}

#[test]
fn the_ping_after_a_trigger_carries_every_stream_after_the_step() {
    let (mut session, mut world, mut client) = setup();
    let joint = block(
        GET_JOINT_POSITION,
        OpMode::Streaming,
        &int(11),
        &[],
        60_000,
        0,
    );
    let setup_blocks = [
        block(SYNCHRONOUS_ENABLE, OpMode::Blocking, &[], &[], 0, 0),
        block(SIMULATION_CONTROL, OpMode::Blocking, &int(0), &[], 0, 0),
        joint,
    ];
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&setup_blocks), 0);
    assert!(got.iter().all(|g| g.3 == 0), "{got:?}");
    assert!(session.is_synchronous());
    for step in 1..=3u64 {
        let trigger = block(SYNCHRONOUS_TRIGGER, OpMode::Blocking, &[], &[], 0, 0);
        let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[trigger]), step);
        assert_eq!(got.len(), 1, "the stream's 60 s delay holds it back");
        let ping = block(GET_INTEGER_PARAMETER, OpMode::Blocking, &int(1), &[], 0, 0);
        let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[ping]), step);
        let joint_reply = got.iter().find(|g| id_of_word(g.0) == GET_JOINT_POSITION);
        let (_, _, pure, status, sim_time) = joint_reply.expect("the stream came with the ping");
        assert_eq!((*status, *sim_time), (0, step as i32 * 50));
        assert_eq!(pure, &(step as f32).to_le_bytes());
    }
}

#[test]
fn waiting_for_trigger_follows_stepping_mode_and_the_simulation() {
    let (mut session, mut world, mut client) = setup();
    let ask = || block(GET_BOOLEAN_PARAMETER, OpMode::Blocking, &int(45), &[], 0, 0);
    let mut flag = |blocks: &[Vec<u8>]| {
        let bytes = client.message(&[blocks, &[ask()]].concat());
        let (_, got, _) = exchange(&mut session, &mut world, &bytes, 0);
        assert!(got.iter().all(|g| g.3 == 0), "{got:?}");
        got.last().unwrap().2.clone()
    };
    assert_eq!(flag(&[]), int(0), "not stepping");
    let sync = |id| block(id, OpMode::Blocking, &[], &[], 0, 0);
    assert_eq!(flag(&[sync(SYNCHRONOUS_ENABLE)]), int(0), "stopped");
    let start = block(SIMULATION_CONTROL, OpMode::Blocking, &int(0), &[], 0, 0);
    assert_eq!(flag(&[start]), int(1));
    assert_eq!(flag(&[sync(SYNCHRONOUS_DISABLE)]), int(0));
}

#[test]
fn a_repeated_key_in_one_message_is_answered_once() {
    let (mut session, mut world, mut client) = setup();
    let ask = || block(GET_BOOLEAN_PARAMETER, OpMode::Blocking, &int(45), &[], 0, 0);
    let (_, got, _) = exchange(
        &mut session,
        &mut world,
        &client.message(&[ask(), ask()]),
        0,
    );
    assert_eq!(got.len(), 1);
}

#[test]
fn the_kill_command_is_answered_and_then_the_connection_closes() {
    let (mut session, mut world, mut client) = setup();
    let kill = block(KILL_CONNECTION, OpMode::Oneshot, &[], &int(0), 0, 0);
    let (_, got, close) = exchange(&mut session, &mut world, &client.message(&[kill]), 0);
    assert!(close);
    assert_eq!(got, [(0x000A, vec![], vec![], 0, 0)]);
}

#[test]
fn a_split_upload_runs_once_complete_and_replies_whole() {
    let (mut session, mut world, mut client) = setup();
    let value: Vec<u8> = (0..1024u32).map(|i| (i % 251) as u8).collect();
    let whole = Block {
        word: word(SET_STRING_SIGNAL, OpMode::OneshotSplit),
        data: b"big\0",
        pure: &value,
        delay_or_split: 300,
        sim_time: 0,
        status: 0,
    };
    for index in 0..4 {
        let mut chunk = Vec::new();
        assert!(encode_chunk(&whole, 300, index, &mut chunk));
        let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[chunk]), 0);
        if index < 3 {
            assert!(got.is_empty(), "chunk {index}: {got:?}");
            assert_eq!(session.split_count(), 1);
        } else {
            assert_eq!(got, [(0x0003_3015, b"big\0".to_vec(), vec![], 0, 0)]);
        }
    }
    assert_eq!(world.strings["big"], value);
    assert_eq!(session.split_count(), 0);
}

#[test]
fn a_chunk_out_of_order_is_refused_and_its_transfer_dropped() {
    let (mut session, mut world, mut client) = setup();
    let value = vec![1u8; 600];
    let whole = Block {
        word: word(SET_STRING_SIGNAL, OpMode::OneshotSplit),
        data: b"s\0",
        pure: &value,
        delay_or_split: 200,
        sim_time: 0,
        status: 0,
    };
    let chunk = |i| {
        let mut c = Vec::new();
        encode_chunk(&whole, 200, i, &mut c);
        c
    };
    exchange(&mut session, &mut world, &client.message(&[chunk(0)]), 0);
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[chunk(2)]), 0);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].3, STATUS_ERROR);
    assert_eq!(session.split_count(), 0);
}

#[test]
fn a_later_command_with_the_same_key_replaces_an_earlier_one_unless_told_not_to() {
    let (mut session, mut world, mut client) = setup();
    let set = |v: f32, options| {
        block(
            SET_JOINT_TARGET_VELOCITY,
            OpMode::Oneshot,
            &int(11),
            &v.to_le_bytes(),
            0,
            options,
        )
    };
    let mut pass_calls = |blocks: &[Vec<u8>]| {
        let bytes = client.message(blocks);
        let mut input = &bytes[..];
        let mut pass = session.feed(&mut input, 0).unwrap().unwrap();
        let calls = pass.calls().to_vec();
        let reply = pass.take_request(1).map(|r| world.run(r));
        session.answer(pass, reply.as_ref()).unwrap();
        calls
    };
    let velocity = |v: f64| Call::SetJointTargetVelocity {
        joint: 11,
        velocity: v,
    };
    assert_eq!(pass_calls(&[set(1.0, 0), set(2.0, 0)]), [velocity(2.0)]);
    assert_eq!(
        pass_calls(&[set(1.0, OPTION_NO_MERGE), set(2.0, OPTION_NO_MERGE)]),
        [velocity(1.0), velocity(2.0)]
    );
}

#[test]
fn quaternions_and_vision_packets_have_their_client_layouts() {
    let (mut session, mut world, mut client) = setup();
    let blocks = [
        block(
            GET_OBJECT_QUATERNION,
            OpMode::Blocking,
            &ints(10, -1),
            &[],
            0,
            0,
        ),
        block(READ_VISION_SENSOR, OpMode::Blocking, &int(12), &[], 0, 0),
    ];
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&blocks), 0);
    let q: Vec<f32> = got[0]
        .2
        .chunks(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(q.len(), 4);
    assert!(
        (q[2] - libm::sin(0.5) as f32).abs() < 1e-6 && (q[3] - libm::cos(0.5) as f32).abs() < 1e-6
    );
    let vision = &got[1].2;
    assert_eq!(vision.len(), 1 + 4 + 8 + 21 * 4);
    assert_eq!(vision[1..13], [int(2), int(15), int(6)].concat());
}

#[test]
fn a_joint_velocity_is_float_parameter_2012_and_other_parameters_are_refused() {
    let (mut session, mut world, mut client) = setup();
    let blocks = [
        block(
            GET_OBJECT_FLOAT_PARAMETER,
            OpMode::Blocking,
            &ints(11, 2012),
            &[],
            0,
            0,
        ),
        block(
            GET_OBJECT_FLOAT_PARAMETER,
            OpMode::Blocking,
            &ints(11, 2013),
            &[],
            0,
            0,
        ),
    ];
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&blocks), 0);
    assert_eq!(got[0].3, 0, "served");
    assert_eq!(got[0].2, (-2.5f32).to_le_bytes());
    assert_eq!(got[1].3, STATUS_ERROR, "not served");
}

#[test]
fn the_simulation_time_is_zero_while_stopped() {
    let (mut session, mut world, mut client) = setup();
    world.step = 4;
    let read = || block(GET_JOINT_POSITION, OpMode::Blocking, &int(11), &[], 0, 0);
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[read()]), 0);
    assert_eq!(got[0].4, 0);
    world.running = true;
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&[read()]), 0);
    assert_eq!(got[0].4, 200);
}

#[test]
fn streams_past_the_limit_are_refused_and_the_rest_keep_running() {
    let mut config = SessionConfig::default();
    config.limits.max_streams = 2;
    let (mut session, mut world, mut client) =
        (Session::new(config), FakeWorld::default(), Client::new());
    let blocks: Vec<Vec<u8>> = (0..3)
        .map(|i| {
            block(
                GET_OBJECT_POSITION,
                OpMode::Streaming,
                &ints(10, i),
                &[],
                0,
                0,
            )
        })
        .collect();
    let (_, got, _) = exchange(&mut session, &mut world, &client.message(&blocks), 0);
    let statuses: Vec<u8> = got.iter().map(|g| g.3).collect();
    assert_eq!(statuses, [0, 0, STATUS_ERROR]);
    assert_eq!(session.stream_count(), 2);
    assert_eq!(
        exchange(&mut session, &mut world, &client.message(&[]), 1)
            .1
            .len(),
        2
    );
}

#[test]
fn too_few_results_are_a_listener_error() {
    let (mut session, _, mut client) = setup();
    let bytes = client.message(&[block(
        GET_JOINT_POSITION,
        OpMode::Blocking,
        &int(11),
        &[],
        0,
        0,
    )]);
    let mut input = &bytes[..];
    let pass = session.feed(&mut input, 0).unwrap().unwrap();
    assert_eq!(
        session.answer(pass, None),
        Err(LegacyError::ResultCount {
            expected: 1,
            got: 0
        })
    );
}

#[test]
fn calls_past_the_pass_limit_are_refused_not_dropped() {
    let mut config = SessionConfig::default();
    config.limits.max_calls_per_pass = 2;
    let (mut session, mut world, mut client) =
        (Session::new(config), FakeWorld::default(), Client::new());
    let read = block(GET_INTEGER_SIGNAL, OpMode::Oneshot, b"a\0", &[], 0, 0);
    let set = |n: &[u8]| block(SET_INTEGER_SIGNAL, OpMode::Oneshot, n, &int(1), 0, 0);
    let (_, got, _) = exchange(
        &mut session,
        &mut world,
        &client.message(&[read, set(b"b\0"), set(b"c\0")]),
        0,
    );
    let statuses: Vec<u8> = got.iter().map(|g| g.3).collect();
    assert_eq!(
        statuses,
        [STATUS_ERROR, 0, STATUS_ERROR],
        "a is missing, c has no room"
    );
}
