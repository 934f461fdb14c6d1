//! The ZMQ remote API listener: a REQ client built from `simx_zmq`'s own
//! ZMTP codec against a real server on port 0, beside a native client on
//! the same world; hostile peers next to a client that keeps being served.

use std::time::Duration;

use simx_client::OpMode;
use simx_server::EmbeddedServer;
use simx_tests::{connect, spawn_with};
use simx_zmq::cbor::{decode, encode, CborLimits, Value};
use simx_zmq::transport::{Timeouts, ZmtpStream};
use simx_zmq::zmtp::ZmtpLimits;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// A ZMQ remote API client: one REQ socket, one uuid.
struct ZmqClient {
    stream: ZmtpStream<TcpStream>,
    uuid: String,
}

impl ZmqClient {
    async fn connect(server: &EmbeddedServer, uuid: &str) -> ZmqClient {
        let addr = server.zmq_addr().expect("a zmq listener");
        let tcp = TcpStream::connect(addr).await.expect("connects");
        let stream = ZmtpStream::connect(tcp, ZmtpLimits::default(), Timeouts::default())
            .await
            .expect("ZMTP handshake");
        ZmqClient {
            stream,
            uuid: uuid.into(),
        }
    }

    /// The reply map to `func(args)`.
    async fn request(&mut self, func: &str, args: Vec<Value>) -> Value {
        let request = Value::map([
            ("func", Value::text(func)),
            ("args", Value::Array(args)),
            ("uuid", Value::text(self.uuid.clone())),
            ("ver", Value::Int(2)),
            ("lang", Value::text("rust")),
        ]);
        self.stream.send(&[b"", &encode(&request)]).await.unwrap();
        let frames = self.stream.recv().await.unwrap().expect("a reply");
        assert_eq!(frames.len(), 2, "delimiter and body");
        decode(&frames[1], &CborLimits::default()).unwrap()
    }

    /// The values `func(args)` returns; panics on an error reply.
    async fn call(&mut self, func: &str, args: Vec<Value>) -> Vec<Value> {
        let reply = self.request(func, args).await;
        match reply.get("ret") {
            Some(Value::Array(values)) => values.clone(),
            _ => panic!("{func}: {reply:?}"),
        }
    }
}

fn int(v: &Value) -> i128 {
    match v {
        Value::Int(i) => *i,
        other => panic!("not an int: {other:?}"),
    }
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(items) => items
            .iter()
            .map(|x| match x {
                Value::Float(f) => *f,
                Value::Int(i) => *i as f64,
                other => panic!("not a number: {other:?}"),
            })
            .collect(),
        other => panic!("not an array: {other:?}"),
    }
}

fn zmq_server() -> EmbeddedServer {
    spawn_with("thesis_room", |c| c.zmq_port = Some(0))
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

const K: usize = 20;

#[test]
fn a_stepping_zmq_client_moves_the_robot_a_native_client_sees() {
    let server = zmq_server();
    let mut native = connect(&server, "observer");
    runtime().block_on(async {
        let mut c = ZmqClient::connect(&server, "stepper").await;
        c.call("zmqRemoteApi.require", vec![Value::text("sim")])
            .await;
        let robot = int(&c.call("sim.getObject", vec![Value::text("/youBot")]).await[0]);
        let start = floats(
            &c.call(
                "sim.getObjectPosition",
                vec![Value::Int(robot), Value::Int(-1)],
            )
            .await[0],
        );
        c.call("sim.setStepping", vec![Value::Bool(true)]).await;
        c.call("sim.startSimulation", vec![]).await;
        for w in ["fl", "rl", "rr", "fr"] {
            let path = format!("/youBot/rollingJoint_{w}");
            let joint = c.call("sim.getObject", vec![Value::text(path)]).await[0].clone();
            c.call(
                "sim.setJointTargetVelocity",
                vec![joint, Value::Float(-2.0)],
            )
            .await;
        }
        for _ in 0..K {
            c.call("sim.step", vec![]).await;
        }
        let time = &c.call("sim.getSimulationTime", vec![]).await[0];
        let Value::Float(time) = time else {
            panic!("{time:?}")
        };
        let dt = server_time_step();
        assert!((time - K as f64 * dt).abs() < 1e-9, "{K} steps: {time} s");
        let end = floats(
            &c.call(
                "sim.getObjectPosition",
                vec![Value::Int(robot), Value::Int(-1)],
            )
            .await[0],
        );
        let moved = libm::hypot(end[0] - start[0], end[1] - start[1]);
        assert!(moved > 0.01, "the robot drove: {start:?} → {end:?}");
        let handle = native.get_object_handle("youBot", OpMode::OneshotWait).1;
        assert_eq!(i128::from(handle), robot, "one object table");
        let (rc, seen) = native.get_object_position(handle, -1, OpMode::OneshotWait);
        assert_eq!(rc, simx_client::ReturnCode::OK);
        assert_eq!(seen.to_vec(), end, "one world for both listeners");
    });
}

fn server_time_step() -> f64 {
    simx_scenes::builtin("thesis_room").unwrap().time_step
}

/// A served client's call still answers.
async fn still_served(c: &mut ZmqClient) {
    let state = c.call("sim.getSimulationState", vec![]).await;
    assert_eq!(state.len(), 1);
}

/// Send `bytes` raw and expect the server to close the connection.
async fn closed_after(server: &EmbeddedServer, bytes: &[u8]) {
    let mut tcp = TcpStream::connect(server.zmq_addr().unwrap())
        .await
        .unwrap();
    tcp.write_all(bytes).await.unwrap();
    let mut sink = Vec::new();
    let read = tokio::time::timeout(Duration::from_secs(5), tcp.read_to_end(&mut sink)).await;
    assert!(matches!(read, Ok(Ok(_)) | Ok(Err(_))), "closed within 5 s");
}

#[test]
fn hostile_peers_are_closed_while_a_client_is_served() {
    let server = zmq_server();
    runtime().block_on(async {
        let mut good = ZmqClient::connect(&server, "good").await;
        still_served(&mut good).await;
        closed_after(&server, b"GET / HTTP/1.1\r\nHost: x\r\n\r\n").await;
        still_served(&mut good).await;
        // A handshake, then a message frame announcing 1 GiB.
        let tcp = TcpStream::connect(server.zmq_addr().unwrap())
            .await
            .unwrap();
        let mut big = ZmtpStream::connect(tcp, ZmtpLimits::default(), Timeouts::default())
            .await
            .unwrap();
        // A 1 MiB body that is not one CBOR item: an error reply, not a close.
        let huge = vec![0u8; 1 << 20];
        big.send(&[b"", &huge]).await.unwrap();
        let frames = big.stream_reply().await;
        let reply = decode(&frames[1], &CborLimits::default()).unwrap();
        assert!(reply.get("err").is_some(), "{reply:?}");
        still_served(&mut good).await;
        let mut header = vec![0x02];
        header.extend_from_slice(&(1u64 << 30).to_be_bytes());
        closed_after(&server, &[greeting_and_ready(), header].concat()).await;
        still_served(&mut good).await;
        // Malformed CBOR: an error reply, the connection goes on.
        let mut bad = ZmqClient::connect(&server, "bad").await;
        bad.stream.send(&[b"", &[0xbf, 0xff, 0x1c]]).await.unwrap();
        let frames = bad.stream.recv().await.unwrap().expect("a reply");
        let reply = decode(&frames[1], &CborLimits::default()).unwrap();
        assert!(reply.get("err").is_some(), "{reply:?}");
        still_served(&mut bad).await;
        still_served(&mut good).await;
    });
}

/// The next message on a bare ZMTP stream, within 10 s.
trait ReplyWithin {
    async fn stream_reply(&mut self) -> Vec<Vec<u8>>;
}

impl ReplyWithin for ZmtpStream<TcpStream> {
    async fn stream_reply(&mut self) -> Vec<Vec<u8>> {
        tokio::time::timeout(Duration::from_secs(10), self.recv())
            .await
            .expect("a reply within 10 s")
            .unwrap()
            .expect("a reply, not a close")
    }
}

/// A REQ peer's greeting and READY, as libzmq sends them.
fn greeting_and_ready() -> Vec<u8> {
    let mut out = simx_zmq::zmtp::greeting::encode_greeting(false).to_vec();
    let mut ready = Vec::new();
    simx_zmq::zmtp::command::encode_ready(&mut ready, "REQ", false);
    out.extend_from_slice(&ready);
    out
}
