//! A legacy remote API client speaking bytes over a blocking socket, with
//! `simx_legacy::client` for the encoding: what the tests use where the
//! real C client (`pytests/`) is not at hand.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use simx_legacy::client::{string_data, ClientCodec, ClientCommand, ClientReply};
use simx_legacy::ids::{GET_OBJECT_HANDLE, SIMULATION_CONTROL, SYNCHRONOUS_ENABLE};
use simx_legacy::OpMode;

/// One legacy connection.
pub struct LegacyClient {
    stream: TcpStream,
    codec: ClientCodec,
}

impl LegacyClient {
    /// Connect and exchange the header-only first message, as
    /// `simxStart`'s communication thread does.
    pub fn connect(addr: SocketAddr) -> LegacyClient {
        let stream = TcpStream::connect(addr).expect("connects");
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        stream.set_nodelay(true).unwrap();
        let mut c = LegacyClient {
            stream,
            codec: ClientCodec::default(),
        };
        c.call(&[]);
        c
    }

    /// Send one message without waiting for its reply.
    pub fn send(&mut self, commands: &[ClientCommand<'_>]) {
        let bytes = self.codec.encode(commands);
        self.stream.write_all(&bytes).expect("sends");
    }

    /// Read the next reply.
    pub fn receive(&mut self) -> ClientReply {
        let mut buf = [0u8; 1 << 16];
        loop {
            let n = self.stream.read(&mut buf).expect("reads a reply");
            assert!(n > 0, "the server closed the connection");
            let mut input = &buf[..n];
            if let Some(reply) = self.codec.feed(&mut input).expect("a well-formed reply") {
                assert!(input.is_empty(), "one reply per message");
                return reply;
            }
        }
    }

    /// Send one message and read its reply.
    pub fn call(&mut self, commands: &[ClientCommand<'_>]) -> ClientReply {
        self.send(commands);
        self.receive()
    }

    /// A blocking call of one command that must succeed; its reply.
    pub fn call_ok(&mut self, id: u16, data: &[u8], pure: &[u8]) -> ClientReply {
        let reply = self.call(&[ClientCommand::new(id, OpMode::Blocking, data, pure)]);
        let c = reply.find(id).expect("the command is answered");
        assert!(c.ok, "command {id:#06x} failed");
        reply
    }

    /// `simxGetObjectHandle(name, blocking)`.
    pub fn handle(&mut self, name: &str) -> i32 {
        let reply = self.call_ok(GET_OBJECT_HANDLE, &string_data(name), &[]);
        let c = reply.find(GET_OBJECT_HANDLE).unwrap();
        c.i32_at(0).expect("a handle")
    }

    /// `simxSynchronous(true)`.
    pub fn synchronous(&mut self) {
        self.call_ok(SYNCHRONOUS_ENABLE, &[], &[]);
    }

    /// `simxStartSimulation(blocking)`.
    pub fn start_simulation(&mut self) {
        self.call_ok(SIMULATION_CONTROL, &0i32.to_le_bytes(), &[]);
    }
}
