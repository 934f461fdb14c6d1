//! The native simx protocol (`simx_protocol`): length-prefixed bincode
//! frames, a Hello/Welcome handshake, one reply per request.

use simx_protocol::{
    decode_body, encode_frame, encode_frame_into, frame_len, ClientFrame, Reply, Request,
    ServerFrame, BUFFER_KEEP, MAX_COMMANDS_PER_REQUEST, MAX_FRAME_LEN, PROTOCOL_NAME,
    PROTOCOL_VERSION,
};
use tracing::{info, warn};

use super::core::{Connection, Farewell, Protocol, Refusal};
use super::reader::Framing;
use crate::error::{Error, Result};
use crate::sim::{Answer, ClientSession};

/// What a connection is told when the simulation drops its client.
const DROPPED: &str = "dropped by the server: no trigger within the client time-out";

/// The native protocol's listener.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Native;

/// A `u32` little-endian body length, then a bincode body.
#[derive(Debug)]
pub(crate) struct NativeFraming;

impl Framing for NativeFraming {
    type Frame = ClientFrame;

    fn frame_size(&self, buffered: &[u8]) -> Result<Option<usize>> {
        let Some(header) = buffered.first_chunk::<4>() else {
            return Ok(None);
        };
        let len = frame_len(*header).map_err(|e| Error::Protocol(e.to_string()))?;
        Ok(Some(4 + len))
    }

    fn decode(&mut self, frame: &[u8]) -> Result<ClientFrame> {
        decode_body(&frame[4..]).map_err(|e| Error::Protocol(e.to_string()))
    }
}

impl Protocol for Native {
    type Framing = NativeFraming;
    /// The client's name.
    type Greeting = String;

    fn name(&self) -> &'static str {
        "native"
    }

    fn framing(&self) -> NativeFraming {
        NativeFraming
    }

    async fn handshake(
        &self,
        conn: &mut Connection<NativeFraming>,
    ) -> Result<Option<String>, Refusal> {
        let hello = match conn.reader.next().await {
            Ok(Some(incoming)) => incoming.frame,
            Ok(None) => return Ok(None),
            Err(e) => return Err(Refusal::Failed(e)),
        };
        match hello {
            ClientFrame::Hello {
                protocol,
                version,
                client_name,
            } if protocol == PROTOCOL_NAME && version == PROTOCOL_VERSION => Ok(Some(client_name)),
            ClientFrame::Hello {
                protocol, version, ..
            } => Err(Refusal::Refused(format!(
                "client speaks {protocol:?} version {version}; this server speaks {PROTOCOL_NAME:?} version {PROTOCOL_VERSION}"
            ))),
            ClientFrame::Request(_) => Err(Refusal::Refused("the first frame must be Hello".into())),
        }
    }

    async fn serve(&self, mut conn: Connection<NativeFraming>, name: String) -> Result<()> {
        let Some(session) = conn.register(name.clone()) else {
            return conn
                .writer
                .write_all(&frame_bytes(&ServerFrame::Shutdown)?)
                .await;
        };
        conn.admit(4 + MAX_FRAME_LEN as usize);
        info!(%name, peer = %conn.peer, "handshake done");
        let config = conn.core().config();
        let welcome = ServerFrame::Welcome {
            version: PROTOCOL_VERSION,
            client_id: conn.id,
            scene: config.sim.scene.name.clone(),
            time_step: config.sim.scene.time_step,
        };
        conn.writer.write_all(&frame_bytes(&welcome)?).await?;
        serve_requests(conn, session).await
    }

    fn farewell(&self, farewell: Farewell<'_>) -> Option<Vec<u8>> {
        let frame = match farewell {
            Farewell::Refused(reason) => ServerFrame::Refused {
                reason: reason.into(),
            },
            Farewell::Fatal(reason) => ServerFrame::Fatal {
                reason: reason.into(),
            },
        };
        frame_bytes(&frame).ok()
    }
}

fn frame_bytes(frame: &ServerFrame) -> Result<Vec<u8>> {
    encode_frame(frame).map_err(|e| Error::Protocol(e.to_string()))
}

/// How a connection's service ends: its goodbye frame, if any, and the
/// error to log, if any.
struct Ending {
    last: Option<ServerFrame>,
    error: Option<Error>,
}

impl Ending {
    /// A clean end with `last` as the goodbye.
    fn with(last: ServerFrame) -> Ending {
        Ending {
            last: Some(last),
            error: None,
        }
    }

    /// The peer closed the connection between requests.
    fn closed() -> Ending {
        Ending {
            last: None,
            error: None,
        }
    }

    /// A `Fatal` frame saying `reason`, which is also the error.
    fn refused(reason: String) -> Ending {
        Ending {
            last: Some(fatal(&reason)),
            error: Some(Error::Protocol(reason)),
        }
    }

    /// A `Fatal` frame for a connection that failed with `error`.
    fn failed(error: Error) -> Ending {
        Ending {
            last: Some(fatal(&error.to_string())),
            error: Some(error),
        }
    }
}

/// Requests in, replies out, until the connection ends; then the replies
/// not yet written and the goodbye, and the session's end.
async fn serve_requests(mut conn: Connection<NativeFraming>, session: ClientSession) -> Result<()> {
    // Encoded replies not yet written; always empty while waiting for the network.
    let mut out = Vec::with_capacity(BUFFER_KEEP);
    let ending = loop {
        if let Some(ending) = serve_one(&mut conn, &session, &mut out).await? {
            break ending;
        }
    };
    if let Some(last) = &ending.last {
        if encode_frame_into(last, &mut out).is_err() {
            warn!("could not encode the final frame");
        }
    }
    if let Err(e) = conn.writer.write_all(&out).await {
        info!(error = %e, "could not send the last frames");
    }
    drop(session);
    ending.error.map_or(Ok(()), Err)
}

/// Read one request, run it and queue its reply; `Some` once the
/// connection is to end.
async fn serve_one(
    conn: &mut Connection<NativeFraming>,
    session: &ClientSession,
    out: &mut Vec<u8>,
) -> Result<Option<Ending>> {
    conn.spin_if_alone();
    let incoming = tokio::select! {
        f = conn.reader.next() => f,
        _ = session.dropped() => return Ok(Some(Ending::with(fatal(DROPPED)))),
        _ = conn.stop.stopped() => return Ok(Some(Ending::with(ServerFrame::Shutdown))),
    };
    // A large request's room is held until its reply is written.
    let (request, _room) = match incoming {
        Ok(Some(incoming)) => match accept(incoming.frame) {
            Ok(request) => (request, incoming.room),
            Err(reason) => return Ok(Some(Ending::refused(reason))),
        },
        Ok(None) => return Ok(Some(Ending::closed())),
        Err(e) => return Ok(Some(Ending::failed(e))),
    };
    let seq = request.seq;
    let answer = tokio::select! {
        a = session.run(request.commands) => a,
        _ = session.dropped() => Answer::Refused(DROPPED.into()),
        _ = conn.stop.stopped() => Answer::Shutdown,
    };
    let reply = match answer {
        Answer::Reply(b) => ServerFrame::Reply(Reply {
            seq,
            header: b.header,
            results: b.results,
            streams: b.streams,
        }),
        Answer::Refused(reason) => return Ok(Some(Ending::with(fatal(&reason)))),
        Answer::Shutdown => return Ok(Some(Ending::with(ServerFrame::Shutdown))),
    };
    if let Err(e) = encode_frame_into(&reply, out) {
        return Ok(Some(Ending::refused(format!("cannot send the reply: {e}"))));
    }
    // When the client's next request is already here (a non-waiting call
    // followed by a trigger, say), answer both with one write, but only
    // small replies: pipelined requests for large values would otherwise
    // pile their replies up here.
    if !conn.reader.frame_buffered() || out.len() > BUFFER_KEEP {
        conn.writer.write_all(out).await?;
        out.clear();
        simx_protocol::shrink_after_burst(out);
    }
    Ok(None)
}

/// The request in a frame, or why the connection ends if it holds none.
fn accept(frame: ClientFrame) -> std::result::Result<Request, String> {
    match frame {
        ClientFrame::Request(r) if r.commands.len() > MAX_COMMANDS_PER_REQUEST => {
            // Refused before any of it runs, so nothing is done that the client is not told of.
            Err(format!(
                "a request of {} calls: at most {MAX_COMMANDS_PER_REQUEST} in one request",
                r.commands.len(),
            ))
        }
        ClientFrame::Request(r) => Ok(r),
        ClientFrame::Hello { .. } => Err("unexpected second Hello".into()),
    }
}

fn fatal(reason: &str) -> ServerFrame {
    ServerFrame::Fatal {
        reason: reason.into(),
    }
}
