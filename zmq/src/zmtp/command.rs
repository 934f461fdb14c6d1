//! ZMTP commands (rfc.zeromq.org 23/ZMTP "Commands" and "The NULL Security
//! Mechanism"; 37/ZMTP adds PING and PONG): a name (one length octet and
//! ASCII letters) followed by command data.

use crate::error::{Error, Result};

use super::frame::encode_frame;

/// Longest PING context a peer may send (37/ZMTP: 0 to 16 octets).
const MAX_PING_CONTEXT: usize = 16;

/// One command from the peer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    /// The NULL handshake: the peer's metadata.
    Ready(Metadata),
    /// The peer refuses the handshake; its reason.
    Error(String),
    /// A heartbeat (37/ZMTP) to answer with PONG and the same context.
    Ping {
        /// The context to echo.
        context: Vec<u8>,
    },
    /// A heartbeat answer.
    Pong,
    /// Any other command (SUBSCRIBE, CANCEL, …), which a REP socket ignores.
    Other(String),
}

/// The metadata properties of a READY command, in the order sent.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Metadata {
    properties: Vec<(String, Vec<u8>)>,
}

impl Metadata {
    /// The value of the first property with this name (names compare
    /// ASCII-case-insensitively, as 23/ZMTP says).
    pub fn get(&self, name: &str) -> Option<&[u8]> {
        self.properties
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_slice())
    }
}

/// Parse a command frame's body.
pub fn parse_command(body: &[u8]) -> Result<Command> {
    let (name, data) = split_short_string(body, "command name")?;
    if name.is_empty() || !name.iter().all(u8::is_ascii_alphabetic) {
        return Err(Error::Protocol(
            "a command name that is not ASCII letters".into(),
        ));
    }
    let name = String::from_utf8_lossy(name).into_owned();
    Ok(match name.as_str() {
        "READY" => Command::Ready(parse_metadata(data)?),
        "ERROR" => {
            let (reason, _) = split_short_string(data, "ERROR reason")?;
            Command::Error(String::from_utf8_lossy(reason).into_owned())
        }
        "PING" => {
            let context = data
                .get(2..)
                .ok_or_else(|| Error::Protocol("a PING command without its time-to-live".into()))?;
            if context.len() > MAX_PING_CONTEXT {
                return Err(Error::Protocol(format!(
                    "a PING context of {} bytes (at most {MAX_PING_CONTEXT})",
                    context.len()
                )));
            }
            Command::Ping {
                context: context.to_vec(),
            }
        }
        "PONG" => Command::Pong,
        _ => Command::Other(name),
    })
}

/// Split a one-octet-length string off the front of `bytes`.
fn split_short_string<'a>(bytes: &'a [u8], what: &str) -> Result<(&'a [u8], &'a [u8])> {
    let (&len, rest) = bytes
        .split_first()
        .ok_or_else(|| Error::Protocol(format!("{what} missing")))?;
    if rest.len() < usize::from(len) {
        return Err(Error::Protocol(format!("{what} runs past the frame")));
    }
    Ok(rest.split_at(usize::from(len)))
}

/// Parse metadata: properties of a one-octet name length, the name, a
/// four-octet value length in network order and the value.
fn parse_metadata(mut data: &[u8]) -> Result<Metadata> {
    let mut properties = Vec::new();
    while !data.is_empty() {
        let (name, rest) = split_short_string(data, "property name")?;
        if name.is_empty() {
            return Err(Error::Protocol("an empty property name".into()));
        }
        let (len, rest) = rest
            .split_first_chunk::<4>()
            .ok_or_else(|| Error::Protocol("a property without its value length".into()))?;
        let len = u32::from_be_bytes(*len) as usize;
        if rest.len() < len {
            return Err(Error::Protocol(
                "a property value runs past the frame".into(),
            ));
        }
        let (value, rest) = rest.split_at(len);
        properties.push((String::from_utf8_lossy(name).into_owned(), value.to_vec()));
        data = rest;
    }
    Ok(Metadata { properties })
}

/// Append a command frame with this name and data.
fn encode_command(out: &mut Vec<u8>, name: &str, data: &[u8]) {
    let mut body = Vec::with_capacity(1 + name.len() + data.len());
    body.push(name.len() as u8);
    body.extend_from_slice(name.as_bytes());
    body.extend_from_slice(data);
    encode_frame(out, false, true, &body);
}

/// Append a READY command announcing `socket_type` (and an empty identity,
/// as libzmq does for REQ and DEALER sockets when `with_identity` is set).
pub fn encode_ready(out: &mut Vec<u8>, socket_type: &str, with_identity: bool) {
    let mut data = Vec::new();
    push_property(&mut data, "Socket-Type", socket_type.as_bytes());
    if with_identity {
        push_property(&mut data, "Identity", b"");
    }
    encode_command(out, "READY", &data);
}

fn push_property(data: &mut Vec<u8>, name: &str, value: &[u8]) {
    data.push(name.len() as u8);
    data.extend_from_slice(name.as_bytes());
    data.extend_from_slice(&(value.len() as u32).to_be_bytes());
    data.extend_from_slice(value);
}

/// Append an ERROR command; the reason is cut to the 255 bytes ZMTP allows.
pub fn encode_error(out: &mut Vec<u8>, reason: &str) {
    let mut cut = reason.len().min(255);
    while !reason.is_char_boundary(cut) {
        cut -= 1;
    }
    let mut data = vec![cut as u8];
    data.extend_from_slice(&reason.as_bytes()[..cut]);
    encode_command(out, "ERROR", &data);
}

/// Append a PONG echoing a PING's context.
pub fn encode_pong(out: &mut Vec<u8>, context: &[u8]) {
    encode_command(out, "PONG", context);
}

#[cfg(test)]
mod tests {
    use super::super::frame::parse_header;
    use super::*;

    /// libzmq 4.3.5's REP READY (captured): Socket-Type REP.
    const LIBZMQ_REP_READY: &[u8] = b"\x04\x19\x05READY\x0bSocket-Type\x00\x00\x00\x03REP";
    /// libzmq 4.3.5's REQ READY (captured): Socket-Type REQ and an empty Identity.
    const LIBZMQ_REQ_READY: &[u8] =
        b"\x04\x26\x05READY\x0bSocket-Type\x00\x00\x00\x03REQ\x08Identity\x00\x00\x00\x00";

    fn body(frame: &[u8]) -> &[u8] {
        let h = parse_header(frame).unwrap().unwrap();
        &frame[h.header_len..]
    }

    #[test]
    fn libzmqs_req_ready_parses() {
        let Command::Ready(meta) = parse_command(body(LIBZMQ_REQ_READY)).unwrap() else {
            panic!("not READY");
        };
        assert_eq!(meta.get("socket-type"), Some(&b"REQ"[..]));
        assert_eq!(meta.get("Identity"), Some(&b""[..]));
        assert_eq!(meta.get("Resource"), None);
    }

    #[test]
    fn our_ready_is_byte_for_byte_libzmqs() {
        let mut out = Vec::new();
        encode_ready(&mut out, "REP", false);
        assert_eq!(out, LIBZMQ_REP_READY);
        out.clear();
        encode_ready(&mut out, "REQ", true);
        assert_eq!(out, LIBZMQ_REQ_READY);
    }

    #[test]
    fn ping_is_answered_with_its_context() {
        let mut ping = Vec::new();
        encode_command(&mut ping, "PING", b"\x00\x0aabc");
        let Command::Ping { context } = parse_command(body(&ping)).unwrap() else {
            panic!("not PING");
        };
        assert_eq!(context, b"abc");
        let mut pong = Vec::new();
        encode_pong(&mut pong, &context);
        assert_eq!(parse_command(body(&pong)).unwrap(), Command::Pong);
    }

    #[test]
    fn error_reasons_round_trip_and_are_cut_at_a_char_boundary() {
        let mut out = Vec::new();
        encode_error(&mut out, &"é".repeat(200));
        let Command::Error(reason) = parse_command(body(&out)).unwrap() else {
            panic!("not ERROR");
        };
        assert_eq!(reason.len(), 254);
    }

    #[test]
    fn truncated_or_bad_commands_are_refused() {
        for bad in [
            &b""[..],
            b"\x05REA",
            b"\x00",
            b"\x05RE DY",
            b"\x05READY\x03abc",
            b"\x05READY\x03abc\x00\x00\x00\x05ab",
            b"\x05READY\x00\x00\x00\x00\x00",
            b"\x04PING\x00",
            b"\x05ERROR\x05ab",
        ] {
            assert!(parse_command(bad).is_err(), "{bad:?}");
        }
        let long_ping = [&b"\x04PING\x00\x01"[..], &[0u8; 17]].concat();
        assert!(parse_command(&long_ping).is_err());
    }

    #[test]
    fn unknown_commands_are_reported_by_name() {
        assert_eq!(
            parse_command(b"\x09SUBSCRIBEtopic").unwrap(),
            Command::Other("SUBSCRIBE".into())
        );
    }
}
