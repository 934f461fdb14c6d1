//! Helpers for the integration tests: start a real server on a free loopback port.

pub mod legacy;

use std::sync::Arc;
use std::time::Duration;

use simx_client::Simx;
use simx_server::{EmbeddedServer, Pacing, ServerConfig};

/// A server for `scene` in synchronous pacing, with a short client time-out.
pub fn spawn_server(scene: &str) -> EmbeddedServer {
    spawn_with(scene, |_| {})
}

/// A server for `scene`, with `tweak` applied to its configuration.
pub fn spawn_with(scene: &str, tweak: impl FnOnce(&mut ServerConfig)) -> EmbeddedServer {
    let scene = Arc::new(simx_scenes::builtin(scene).expect("shipped scene"));
    let mut config = ServerConfig::new(scene);
    config.sim.pacing = Pacing::Sync;
    config.sim.client_timeout = Duration::from_secs(2);
    tweak(&mut config);
    EmbeddedServer::start(config).expect("server starts")
}

/// A connected client.
pub fn connect(server: &EmbeddedServer, name: &str) -> Simx {
    Simx::start(
        &server.addr().to_string(),
        true,
        Duration::from_secs(5),
        name,
    )
    .expect("client connects")
}

/// A raw TCP connection that has completed the handshake (its Welcome
/// read), for tests that speak the wire protocol by hand.
pub fn raw_connect(server: &EmbeddedServer, name: &str) -> std::net::TcpStream {
    use std::io::Write;
    let mut s = std::net::TcpStream::connect(server.addr()).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let hello = simx_protocol::ClientFrame::Hello {
        protocol: simx_protocol::PROTOCOL_NAME.into(),
        version: simx_protocol::PROTOCOL_VERSION,
        client_name: name.into(),
    };
    s.write_all(&simx_protocol::encode_frame(&hello).unwrap())
        .unwrap();
    match simx_protocol::read_frame(&mut s).unwrap() {
        Some(simx_protocol::ServerFrame::Welcome { .. }) => s,
        other => panic!("expected Welcome, got {other:?}"),
    }
}

/// Send `calls` as one request, each in `mode`, on a raw connection.
pub fn send_request(
    s: &mut std::net::TcpStream,
    seq: u64,
    calls: Vec<simx_protocol::Call>,
    mode: simx_protocol::WireMode,
) {
    use simx_protocol::{write_frame, ClientFrame, Command, Request};
    let commands = calls
        .into_iter()
        .map(|call| Command { call, mode })
        .collect();
    write_frame(s, &ClientFrame::Request(Request { seq, commands })).expect("request sent");
}

/// Read the reply to request `seq` (within the connection's read time-out).
pub fn read_results(s: &mut std::net::TcpStream, seq: u64) -> Vec<simx_protocol::CallResult> {
    match simx_protocol::read_frame(s).expect("an answer within the read time-out") {
        Some(simx_protocol::ServerFrame::Reply(r)) => {
            assert_eq!(r.seq, seq);
            r.results
        }
        other => panic!("request {seq}: expected its reply, got {other:?}"),
    }
}
