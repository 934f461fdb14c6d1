//! The client against a server that sends anything after its Welcome:
//! well-formed frames with any values and any sequence numbers, or raw
//! bytes. No call may panic or hang; each returns a return code, and
//! after `finish` every call says the connection is closed.
#![no_main]

use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener};
use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use simx_client::{OpMode, ReturnCode, Simx};
use simx_protocol::{decode_body, encode_frame, read_frame, ClientFrame, ServerFrame};

fuzz_target!(|data: &[u8]| {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let script: Vec<u8> = match decode_body::<Vec<ServerFrame>>(data) {
        Ok(frames) => frames
            .iter()
            .flat_map(|f| encode_frame(f).unwrap())
            .collect(),
        Err(_) => data.to_vec(),
    };
    let fake = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let _: Option<ClientFrame> = read_frame(&mut s).ok().flatten();
        let welcome = ServerFrame::Welcome {
            version: simx_protocol::PROTOCOL_VERSION,
            client_id: 1,
            scene: "fuzz".into(),
            time_step: 0.05,
        };
        let _ = s.write_all(&encode_frame(&welcome).unwrap());
        let _ = s.write_all(&script);
        let _ = s.shutdown(Shutdown::Write);
        // Take whatever the client sends until it hangs up.
        let mut sink = [0u8; 4096];
        while matches!(s.read(&mut sink), Ok(n) if n > 0) {}
    });
    if let Ok(mut simx) = Simx::start(&addr, false, Duration::from_millis(500), "fuzz") {
        let (_, h) = simx.get_object_handle("youBot", OpMode::OneshotWait);
        simx.get_object_position(h, -1, OpMode::Streaming);
        simx.read_hokuyo(h, OpMode::Streaming);
        simx.set_joint_target_velocity(h, 1.0, OpMode::Oneshot);
        simx.synchronous_trigger();
        simx.get_object_position(h, -1, OpMode::Buffer);
        simx.read_hokuyo(h, OpMode::Buffer);
        simx.read_vision_sensor(h, OpMode::OneshotWait);
        simx.get_string_signal("s", OpMode::OneshotWait);
        simx.get_ping_time();
        simx.get_digest(OpMode::OneshotWait);
        simx.finish();
        let closed = ReturnCode::INITIALIZE_ERROR.with(ReturnCode::LOCAL_ERROR);
        assert_eq!(simx.get_ping_time().0, closed, "a call after finish");
    }
    fake.join().unwrap();
});
