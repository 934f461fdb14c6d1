//! Any sequence of well-formed requests, with any values in them, against a
//! fresh server: every request gets its reply (or the connection a `Fatal`
//! frame), nothing panics or hangs, and afterwards the server still serves
//! a new client and shuts down cleanly.
#![no_main]

use std::net::TcpStream;
use std::sync::Arc;
use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use simx_protocol::{
    decode_body, read_frame, write_frame, Call, CallResult, ClientFrame, Command, Request,
    ServerFrame, Value, WireMode, PROTOCOL_NAME, PROTOCOL_VERSION,
};
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

/// A server that does not answer within this long counts as hung.
const ANSWER_WITHIN: Duration = Duration::from_secs(5);

fn connect(server: &EmbeddedServer) -> TcpStream {
    let mut s = TcpStream::connect(server.addr()).expect("connect");
    s.set_read_timeout(Some(ANSWER_WITHIN)).unwrap();
    s.set_nodelay(true).unwrap();
    let hello = ClientFrame::Hello {
        protocol: PROTOCOL_NAME.into(),
        version: PROTOCOL_VERSION,
        client_name: "fuzz".into(),
    };
    write_frame(&mut s, &hello).expect("hello");
    match read_frame::<ServerFrame, _>(&mut s) {
        Ok(Some(ServerFrame::Welcome { .. })) => s,
        other => panic!("no Welcome: {other:?}"),
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(requests) = decode_body::<Vec<Request>>(data) else {
        return;
    };
    let scene = Arc::new(simx_scenes::builtin("multi_robot").unwrap());
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    let server = EmbeddedServer::start(config).expect("server starts");
    let mut s = connect(&server);
    for request in requests {
        let (seq, calls) = (request.seq, request.commands.len());
        write_frame(&mut s, &ClientFrame::Request(request)).expect("send");
        match read_frame::<ServerFrame, _>(&mut s) {
            Ok(Some(ServerFrame::Reply(reply))) => {
                assert_eq!(reply.seq, seq, "reply to the request sent");
                assert_eq!(reply.results.len(), calls, "one result per command");
            }
            Ok(Some(ServerFrame::Fatal { .. })) => break,
            other => panic!("request {seq}: {other:?}"),
        }
    }
    drop(s);
    // A bystander is served after whatever came before.
    let mut t = connect(&server);
    let probe = Request {
        seq: 1,
        commands: vec![Command {
            call: Call::GetObjectHandle {
                name: "youBot#1".into(),
            },
            mode: WireMode::Once,
        }],
    };
    write_frame(&mut t, &ClientFrame::Request(probe)).expect("send probe");
    match read_frame::<ServerFrame, _>(&mut t) {
        Ok(Some(ServerFrame::Reply(r))) => assert!(
            matches!(r.results[..], [CallResult::Ok(Value::Handle(_))]),
            "{r:?}"
        ),
        other => panic!("probe: {other:?}"),
    }
    drop(t);
    server.stop().expect("clean shutdown");
});
