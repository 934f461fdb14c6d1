//! V-REP's legacy remote API (`simx*`, CoppeliaRobotics/remoteApi,
//! extApi.c): no handshake, messages cut into packets, one reply per
//! message. The codec and the per-connection protocol state are
//! `simx_legacy`'s; this file only feeds it frames and forwards its
//! requests to the simulation task, as a native connection's.

use std::time::Instant;

use simx_legacy::{LegacyError, Session, SessionConfig, PACKET_HEADER_LEN};
use simx_protocol::Reply;
use tracing::info;

use super::core::{Connection, Farewell, Protocol, Refusal};
use super::reader::Framing;
use crate::error::{Error, Result};
use crate::sim::{Answer, ClientSession};

/// The marker every packet starts with (extApi.c).
const MARKER: u16 = 1;

/// The legacy protocol's listener.
#[derive(Debug, Clone, Default)]
pub(crate) struct Legacy {
    config: SessionConfig,
}

/// A whole message as one frame: its packets, headers included.
#[derive(Debug)]
pub(crate) struct LegacyFraming {
    max_payload: usize,
}

impl Framing for LegacyFraming {
    /// The frame's bytes, packet headers included.
    type Frame = Vec<u8>;

    /// Walks the packet headers buffered so far. Once the last packet's
    /// header is in, the size is exact; before that it is the most the
    /// message can take, (packets left + 1) × (first length + 6), which
    /// holds because no later packet may be longer than the first (the
    /// client sizes its own buffer that way, and so does the reference
    /// server).
    fn frame_size(&self, buffered: &[u8]) -> Result<Option<usize>> {
        let mut offset = 0;
        let mut first: Option<(usize, usize)> = None; // (length, upper bound)
        let mut due: Option<i16> = None;
        while let Some(header) = buffered.get(offset..offset + PACKET_HEADER_LEN) {
            let (len, left) = check_header(header, self.max_payload, due)?;
            match first {
                None => {
                    let bound = (left as usize + 1) * (len + PACKET_HEADER_LEN);
                    first = Some((len, bound));
                }
                Some((first_len, _)) if len > first_len => {
                    return Err(Error::Protocol(format!(
                        "a packet of {len} bytes after a first one of {first_len}"
                    )));
                }
                Some(_) => {}
            }
            if left == 0 {
                return Ok(Some(offset + PACKET_HEADER_LEN + len));
            }
            offset += PACKET_HEADER_LEN + len;
            due = Some(left - 1);
        }
        Ok(first.map(|(_, bound)| bound))
    }

    fn decode(&mut self, frame: &[u8]) -> Result<Vec<u8>> {
        Ok(frame.to_vec())
    }
}

/// A packet header's payload length and packets left, checked against the
/// protocol and against the counter `due` (`None` for a first packet).
fn check_header(header: &[u8], max_payload: usize, due: Option<i16>) -> Result<(usize, i16)> {
    let marker = u16::from_le_bytes([header[0], header[1]]);
    let len = i16::from_le_bytes([header[2], header[3]]);
    let left = i16::from_le_bytes([header[4], header[5]]);
    if marker != MARKER {
        return Err(legacy_error(LegacyError::BadMarker { found: marker }));
    }
    if len <= 0 || len as usize > max_payload {
        return Err(legacy_error(LegacyError::BadPacketLength {
            len: len.into(),
            max: max_payload,
        }));
    }
    if left < 0 || due.is_some_and(|d| d != left) {
        return Err(legacy_error(LegacyError::BadPacketCounter {
            found: left.into(),
            expected: due.map_or(-1, i32::from),
        }));
    }
    Ok((len as usize, left))
}

fn legacy_error(e: LegacyError) -> Error {
    Error::Protocol(e.to_string())
}

impl Legacy {
    /// Largest frame once a client is past its first message: the
    /// longest message and the headers of its packets, at the smallest
    /// packets a reasonable client sends (100 bytes).
    fn frame_limit(&self) -> usize {
        let message = self.config.limits.max_message_len;
        message + message.div_ceil(100 - PACKET_HEADER_LEN) * PACKET_HEADER_LEN
    }
}

impl Protocol for Legacy {
    type Framing = LegacyFraming;
    /// The first message, which is the handshake.
    type Greeting = Vec<u8>;

    fn name(&self) -> &'static str {
        "legacy"
    }

    fn framing(&self) -> LegacyFraming {
        LegacyFraming {
            max_payload: self.config.limits.max_packet_payload,
        }
    }

    async fn handshake(
        &self,
        conn: &mut Connection<LegacyFraming>,
    ) -> Result<Option<Vec<u8>>, Refusal> {
        match conn.reader.next().await {
            Ok(Some(incoming)) => Ok(Some(incoming.frame)),
            Ok(None) => Ok(None),
            Err(e) => Err(Refusal::Failed(e)),
        }
    }

    async fn serve(&self, mut conn: Connection<LegacyFraming>, first: Vec<u8>) -> Result<()> {
        let Some(client) = conn.register(format!("legacy {}", conn.peer)) else {
            return Ok(());
        };
        conn.admit(self.frame_limit());
        info!(peer = %conn.peer, "legacy client connected");
        let mut served = Served {
            session: Session::new(self.config.clone()),
            clock: Instant::now(),
            seq: 0,
        };
        if served.one(&mut conn, &client, &first).await? {
            return Ok(());
        }
        loop {
            conn.spin_if_alone();
            let incoming = tokio::select! {
                f = conn.reader.next() => f?,
                _ = client.dropped() => return Err(Error::Protocol(DROPPED.into())),
                _ = conn.stop.stopped() => return Ok(()),
            };
            // A large message's room is held until its reply is written.
            let Some(incoming) = incoming else {
                return Ok(());
            };
            if served.one(&mut conn, &client, &incoming.frame).await? {
                return Ok(());
            }
        }
    }

    /// The legacy API has no refusal message: close without a word.
    fn farewell(&self, _farewell: Farewell<'_>) -> Option<Vec<u8>> {
        None
    }
}

/// Why a lockstep client that kept the others waiting is closed.
const DROPPED: &str = "dropped by the server: no trigger within the client time-out";

/// One connection's protocol state and request count.
struct Served {
    session: Session,
    clock: Instant,
    seq: u64,
}

impl Served {
    /// Answer one whole message; true once the connection is to close.
    async fn one(
        &mut self,
        conn: &mut Connection<LegacyFraming>,
        client: &ClientSession,
        frame: &[u8],
    ) -> Result<bool> {
        let now_ms = u64::try_from(self.clock.elapsed().as_millis()).unwrap_or(u64::MAX);
        let mut input = frame;
        let Some(mut pass) = self
            .session
            .feed(&mut input, now_ms)
            .map_err(legacy_error)?
        else {
            return Err(Error::Protocol(
                "a frame that is not a whole message".into(),
            ));
        };
        self.seq += 1;
        let reply = match pass.take_request(self.seq) {
            None => None,
            Some(request) => {
                let answer = tokio::select! {
                    a = client.run(request.commands) => a,
                    _ = client.dropped() => Answer::Refused(DROPPED.into()),
                    _ = conn.stop.stopped() => Answer::Shutdown,
                };
                match answer {
                    Answer::Reply(b) => Some(Reply {
                        seq: self.seq,
                        header: b.header,
                        results: b.results,
                        streams: b.streams,
                    }),
                    Answer::Refused(reason) => return Err(Error::Protocol(reason)),
                    Answer::Shutdown => return Ok(true),
                }
            }
        };
        let answer = self
            .session
            .answer(pass, reply.as_ref())
            .map_err(legacy_error)?;
        conn.writer.write_all(&answer.bytes).await?;
        Ok(answer.close)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(len: i16, left: i16) -> Vec<u8> {
        let mut p = Vec::new();
        p.extend_from_slice(&MARKER.to_le_bytes());
        p.extend_from_slice(&len.to_le_bytes());
        p.extend_from_slice(&left.to_le_bytes());
        p.extend(std::iter::repeat_n(0u8, len.max(0) as usize));
        p
    }

    fn framing() -> LegacyFraming {
        LegacyFraming {
            max_payload: i16::MAX as usize,
        }
    }

    #[test]
    fn the_size_is_a_bound_until_the_last_header_then_exact() {
        let bytes = [packet(10, 2), packet(10, 1), packet(4, 0)].concat();
        let f = framing();
        assert_eq!(f.frame_size(&bytes[..3]).unwrap(), None);
        assert_eq!(f.frame_size(&bytes[..6]).unwrap(), Some(48));
        assert_eq!(f.frame_size(&bytes[..35]).unwrap(), Some(48));
        assert_eq!(f.frame_size(&bytes[..38]).unwrap(), Some(42));
        assert_eq!(f.frame_size(&bytes).unwrap(), Some(42));
    }

    #[test]
    fn bad_headers_are_errors() {
        let f = framing();
        let mut wrong_marker = packet(4, 0);
        wrong_marker[0] = 2;
        assert!(f.frame_size(&wrong_marker).is_err());
        assert!(f.frame_size(&packet(i16::MIN, 0)).is_err());
        assert!(f.frame_size(&packet(4, -1)).is_err());
        let skipped = [packet(4, 2), packet(4, 0)].concat();
        assert!(f.frame_size(&skipped).is_err());
        let growing = [packet(4, 1), packet(5, 0)].concat();
        assert!(f.frame_size(&growing).is_err());
    }
}
