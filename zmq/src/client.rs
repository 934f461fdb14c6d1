//! A minimal blocking REQ client of the remote API, for benches and tests.
//!
//! It frames its requests as the Python client 2.0.4 does
//! (`coppeliasim_zmqremoteapi_client/__init__.py`, `RemoteAPIClient._send`):
//! one ZMTP message `["", body]` from a REQ socket with the NULL mechanism,
//! the body the CBOR map `{func, args, argsL, uuid}` in that order, with
//! `ver: 2`, `lang: "python"` and `timeout: 600` added to the first request
//! only. Replies are read as that client reads them (`RemoteAPIClient.call`):
//! `ret` is the list of return values, `err` an error.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use crate::cbor::{decode, encode, CborLimits, Value};
use crate::error::{Error, Result};
use crate::zmtp::{Codec, Event, Role, ZmtpLimits};

/// One connection from one client identity (`uuid`), strictly alternating
/// requests and replies as a REQ socket does.
#[derive(Debug)]
pub struct ReqClient {
    stream: TcpStream,
    codec: Codec,
    input: Vec<u8>,
    read_buf: Vec<u8>,
    uuid: String,
    sent: u64,
    limits: CborLimits,
    spin: Duration,
    last_wait: Duration,
}

impl ReqClient {
    /// Connect to `addr`, complete the ZMTP handshake with a REP or ROUTER
    /// peer, and be the client `uuid` (the Python client's is
    /// `str(uuid.uuid4())`). Reads time out after `timeout`.
    pub fn connect(
        addr: impl ToSocketAddrs,
        uuid: impl Into<String>,
        timeout: Duration,
    ) -> Result<ReqClient> {
        let stream = TcpStream::connect(addr)?;
        stream.set_nodelay(true)?;
        stream.set_read_timeout(Some(timeout))?;
        let mut client = ReqClient {
            stream,
            codec: Codec::new(Role::Req, ZmtpLimits::default()),
            input: Vec::new(),
            read_buf: vec![0; 64 << 10],
            uuid: uuid.into(),
            sent: 0,
            limits: CborLimits::default(),
            spin: Duration::ZERO,
            last_wait: Duration::ZERO,
        };
        match client.next_event()? {
            Event::Ready(_) => Ok(client),
            Event::Message(_) => Err(Error::Protocol("a message before READY".into())),
        }
    }

    /// Poll for a reply for up to `spin` before blocking on it (zero, the
    /// default: always block). Polling saves the wake-up of a sleeping
    /// thread, which on an idle machine costs more than the server's
    /// answer; it is skipped after a reply that took longer than `spin`
    /// (as `Simx::set_spin` does), since on a loaded machine a polling
    /// client takes the core the server needs.
    pub fn set_spin(&mut self, spin: Duration) {
        self.spin = spin;
    }

    /// Call `func` (e.g. `sim.step`) with `args`: its return values, or
    /// [`Error::Remote`] with the server's error text.
    pub fn call(&mut self, func: &str, args: Vec<Value>) -> Result<Vec<Value>> {
        let body = request_body(func, args, &self.uuid, self.sent == 0);
        let reply = self.request(&body)?;
        let reply = decode(&reply, &self.limits)?;
        let Value::Map(mut pairs) = reply else {
            return Err(Error::Request(format!(
                "a reply that is not a map: {reply:?}"
            )));
        };
        let Some(at) = pairs
            .iter()
            .position(|(k, _)| matches!(k.as_str(), Some("err" | "ret")))
        else {
            // `{}`, as CoppeliaSim answers `_*end*_`.
            return Ok(Vec::new());
        };
        let (k, v) = pairs.swap_remove(at);
        match (k.as_str(), v) {
            (Some("err"), Value::Text(e)) => Err(Error::Remote(e)),
            (Some("ret"), Value::Array(values)) => Ok(values),
            // CoppeliaSim's Lua server sends an empty `ret` as an empty map.
            (Some("ret"), Value::Map(m)) if m.is_empty() => Ok(Vec::new()),
            (_, v) => Err(Error::Request(format!("an unexpected reply: {v:?}"))),
        }
    }

    /// Send one request body as it is and return the reply's body.
    pub fn request(&mut self, body: &[u8]) -> Result<Vec<u8>> {
        self.codec.encode_message(&[b"", body])?;
        self.sent += 1;
        match self.next_event()? {
            Event::Message(mut frames) if frames.len() == 2 && frames[0].is_empty() => {
                Ok(frames.pop().unwrap_or_default())
            }
            other => Err(Error::Protocol(format!(
                "a reply that is not [\"\", body]: {other:?}"
            ))),
        }
    }

    /// Read until the codec has an event, writing whatever it queues
    /// (the greeting, READY, PONGs, the request) before every wait.
    fn next_event(&mut self) -> Result<Event> {
        loop {
            let event = self.codec.decode(&mut self.input)?;
            if self.codec.has_output() {
                self.stream.write_all(&self.codec.take_output())?;
            }
            if let Some(event) = event {
                return Ok(event);
            }
            let n = self.read_some()?;
            if n == 0 {
                return Err(Error::Truncated("reply"));
            }
            self.input.extend_from_slice(&self.read_buf[..n]);
        }
    }

    /// Read what has come: polled for up to the spin while replies have
    /// been coming within it, else blocking.
    fn read_some(&mut self) -> Result<usize> {
        let started = Instant::now();
        if self.spin > Duration::ZERO && self.last_wait <= self.spin {
            self.stream.set_nonblocking(true)?;
            let polled = self.poll(started);
            self.stream.set_nonblocking(false)?;
            if let Some(n) = polled? {
                self.last_wait = started.elapsed();
                return Ok(n);
            }
        }
        let n = self.stream.read(&mut self.read_buf)?;
        self.last_wait = started.elapsed();
        Ok(n)
    }

    /// Nonblocking reads until one gives bytes (`Some`) or the spin is over.
    fn poll(&mut self, started: Instant) -> Result<Option<usize>> {
        loop {
            match self.stream.read(&mut self.read_buf) {
                Ok(n) => return Ok(Some(n)),
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    if started.elapsed() >= self.spin {
                        return Ok(None);
                    }
                    std::hint::spin_loop();
                }
                Err(e) => return Err(e.into()),
            }
        }
    }
}

/// The body of a call of `func` from client `uuid`, as the Python client
/// 2.0.4 encodes it (cbor2 keeps the dict's order); `first` for the
/// client's first request, which also carries `ver`, `lang` and `timeout`.
pub fn request_body(func: &str, args: Vec<Value>, uuid: &str, first: bool) -> Vec<u8> {
    let mut pairs = vec![
        ("func", Value::text(func)),
        ("argsL", Value::from(args.len() as u64)),
        ("uuid", Value::text(uuid)),
    ];
    pairs.insert(1, ("args", Value::Array(args)));
    if first {
        pairs.push(("ver", Value::from(2)));
        pairs.push(("lang", Value::text("python")));
        pairs.push(("timeout", Value::from(600)));
    }
    encode(&Value::map(pairs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::request::{parse_request, Request};
    use crate::zmtp::split_request;
    use std::net::TcpListener;

    /// A REP peer on the crate's own codec that answers `sim.ok` with
    /// `{"ret": [uuid]}` and anything else with `{"err": func}`.
    fn rep_peer(listener: TcpListener, requests: usize) {
        let (mut s, _) = listener.accept().unwrap();
        let mut codec = Codec::new(Role::Rep, ZmtpLimits::default());
        let (mut input, mut buf, mut served) = (Vec::new(), [0u8; 4096], 0);
        while served < requests {
            let event = codec.decode(&mut input).unwrap();
            s.write_all(&codec.take_output()).unwrap();
            match event {
                Some(Event::Message(frames)) => {
                    let (envelope, body) = split_request(frames).unwrap();
                    let Ok(Request::Call(call)) = parse_request(&body, &CborLimits::default())
                    else {
                        panic!("not a call");
                    };
                    let reply = match call.func.as_str() {
                        "sim.ok" => crate::reply::ret(vec![Value::text(call.uuid)]),
                        other => crate::reply::err(other),
                    };
                    codec
                        .encode_message(&envelope.reply_frames(&reply))
                        .unwrap();
                    s.write_all(&codec.take_output()).unwrap();
                    served += 1;
                }
                Some(Event::Ready(_)) => {}
                None => {
                    let n = s.read(&mut buf).unwrap();
                    input.extend_from_slice(&buf[..n]);
                }
            }
        }
    }

    #[test]
    fn a_call_gets_its_values_and_an_error_reply_is_an_error() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let peer = std::thread::spawn(move || rep_peer(listener, 3));
        let mut c = ReqClient::connect(addr, "u-1", Duration::from_secs(10)).unwrap();
        assert_eq!(c.call("sim.ok", vec![]).unwrap(), vec![Value::text("u-1")]);
        let e = c.call("sim.nope", vec![Value::from(1)]).unwrap_err();
        assert!(matches!(&e, Error::Remote(m) if m == "sim.nope"), "{e}");
        assert_eq!(
            c.call("sim.ok", vec![]).unwrap().len(),
            1,
            "the client goes on"
        );
        peer.join().unwrap();
    }

    const UUID: &str = "3f92a25e-fc57-40e1-a49a-e98ab7512afa";

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn requests_are_byte_for_byte_the_python_clients() {
        // The client's first and third request bodies in fixtures/session-2.0.4.hexlog.
        let first = request_body("zmqRemoteApi.require", vec![Value::text("sim")], UUID, true);
        assert_eq!(hex(&first), "a76466756e63747a6d7152656d6f74654170692e726571756972656461726773816373696d65617267734c016475756964782433663932613235652d666335372d343065312d613439612d6539386162373531326166616376657202646c616e6766707974686f6e6774696d656f7574190258");
        let later = request_body("sim.getObject", vec![Value::text("/youBot")], UUID, false);
        assert_eq!(hex(&later), "a46466756e636d73696d2e6765744f626a656374646172677381672f796f75426f7465617267734c016475756964782433663932613235652d666335372d343065312d613439612d653938616237353132616661");
    }
}
