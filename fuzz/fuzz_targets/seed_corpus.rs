//! Writes starting inputs for the `requests` target (request sequences a
//! real client sends: handles, wheels, lockstep, lasers, signals, streams)
//! the `replies` target (replies a real server sends) and the `records`
//! target (a short record of a real run).
//! `cargo run --manifest-path fuzz/Cargo.toml --bin seed_corpus`.

use simx_protocol::{
    Call, CallResult, Command, Reply, ReplyHeader, Request, ServerFrame, SignalValue, Value,
    WireMode,
};

fn once(call: Call) -> Command {
    Command {
        call,
        mode: WireMode::Once,
    }
}

fn main() -> std::io::Result<()> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/requests");
    std::fs::create_dir_all(&dir)?;
    let handles: Vec<Command> = [
        "youBot",
        "rollingJoint_fl",
        "fastHokuyo_sensor1",
        "youBot#0",
    ]
    .into_iter()
    .map(|n| once(Call::GetObjectHandle { name: n.into() }))
    .collect();
    let drive = vec![
        once(Call::Synchronous { enable: true }),
        once(Call::SetSignal {
            name: "handle_xy_sensor".into(),
            value: SignalValue::Integer(2),
        }),
        once(Call::StartSimulation),
        once(Call::SetJointTargetVelocity {
            joint: 3,
            velocity: -2.0,
        }),
        once(Call::SynchronousTrigger),
    ];
    let sense = vec![
        Command {
            call: Call::ReadHokuyo { sensor: 6 },
            mode: WireMode::Stream,
        },
        once(Call::GetObjectPosition {
            object: 0,
            relative_to: -1,
        }),
        once(Call::ReadVisionSensor { sensor: 6 }),
        once(Call::SynchronousTrigger),
        once(Call::StopSimulation),
    ];
    let seqs: [(&str, Vec<Vec<Command>>); 3] = [
        ("handles", vec![handles.clone()]),
        ("drive", vec![handles.clone(), drive.clone()]),
        ("drive_and_sense", vec![handles, drive, sense]),
    ];
    for (name, batches) in seqs {
        let requests: Vec<Request> = batches
            .into_iter()
            .enumerate()
            .map(|(k, commands)| Request {
                seq: k as u64 + 1,
                commands,
            })
            .collect();
        let bytes = simx_protocol::encode_frame(&requests).expect("encode");
        // The target decodes a frame body, without the 4-byte length.
        std::fs::write(dir.join(name), &bytes[4..])?;
    }
    let dir = dir.with_file_name("replies");
    std::fs::create_dir_all(&dir)?;
    let header = ReplyHeader {
        step: 1,
        sim_time_ms: 50,
        server_state: 1,
        digest: 7,
    };
    let reply = |seq: u64, results: Vec<CallResult>| {
        ServerFrame::Reply(Reply {
            seq,
            header,
            results,
            streams: Vec::new(),
        })
    };
    let frames = vec![
        reply(1, vec![CallResult::Ok(Value::Handle(3))]),
        reply(2, vec![CallResult::Ok(Value::None); 4]),
        reply(3, vec![CallResult::Ok(Value::Vec3([1.0, 2.0, 0.1]))]),
        reply(4, vec![CallResult::Err("no such object".into())]),
        ServerFrame::Fatal {
            reason: "fuzz".into(),
        },
    ];
    let bytes = simx_protocol::encode_frame(&frames).expect("encode");
    std::fs::write(dir.join("replies"), &bytes[4..])?;

    let dir = dir.with_file_name("records");
    std::fs::create_dir_all(&dir)?;
    record(&dir.join("multi_robot"))
}

/// Record a few steps of `multi_robot` with the lasers on and a robot driving.
fn record(path: &std::path::Path) -> std::io::Result<()> {
    use simx_server::record::{RecordEntry, Recorder, WorldCommand};
    use simx_server::world::{World, HOKUYO_SIGNAL};
    let fail = |e: simx_server::Error| std::io::Error::other(e.to_string());
    let scene = std::sync::Arc::new(simx_scenes::builtin("multi_robot").expect("shipped scene"));
    let mut world = World::new(scene, 3);
    let mut rec = Recorder::create(path, &world).map_err(fail)?;
    let commands = [
        WorldCommand::SetSignal {
            name: HOKUYO_SIGNAL.into(),
            value: SignalValue::Integer(2),
        },
        WorldCommand::SetJointTargetVelocity {
            joint: world.handle_of("rollingJoint_fl").map_err(fail)?,
            velocity: -2.0,
        },
    ];
    for command in commands {
        command.apply(&mut world).map_err(fail)?;
        let entry = RecordEntry::Apply {
            step: world.steps(),
            client: 1,
            command,
        };
        rec.write(&entry).map_err(fail)?;
    }
    for _ in 0..5 {
        world.step();
        let entry = RecordEntry::Step {
            step: world.steps(),
            digest: world.digest(),
        };
        rec.write(&entry).map_err(fail)?;
    }
    rec.flush().map_err(fail)
}
