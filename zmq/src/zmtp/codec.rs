//! A ZMTP 3.x connection as a state machine over byte buffers (no I/O):
//! greeting, NULL handshake, then message frames and heartbeat commands.
//!
//! Every size a peer announces is checked against [`ZmtpLimits`] as soon as
//! its header has arrived, before any of the body is waited for, so a peer
//! can make the connection buffer at most one frame of the allowed size.

use crate::error::{Error, Result};

use super::command::{encode_error, encode_pong, encode_ready, parse_command, Command};
use super::frame::{encode_frame, parse_header, FrameHeader};
use super::greeting::{
    check_prefix, encode_greeting, parse_greeting, GREETING_LEN, NULL_MECHANISM,
};

/// Size limits of one connection.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZmtpLimits {
    /// Largest message frame, bytes.
    pub max_frame: usize,
    /// Largest message, all frames together, bytes.
    pub max_message: usize,
    /// Most frames in one message (a REQ request has two: the empty delimiter and the body).
    pub max_frames: usize,
    /// Largest command frame (READY, PING, …), bytes.
    pub max_command: usize,
}

impl Default for ZmtpLimits {
    /// 16 MiB frames and messages (simx's native frame limit), 16 frames,
    /// 4 KiB commands (libzmq's READY is about 40 bytes).
    fn default() -> Self {
        ZmtpLimits {
            max_frame: 16 << 20,
            max_message: 16 << 20,
            max_frames: 16,
            max_command: 4096,
        }
    }
}

/// Which end of the REQ/REP pair this codec plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The server: a REP socket, serving REQ and DEALER peers.
    Rep,
    /// A client: a REQ socket, talking to REP and ROUTER peers (tests, fuzzing).
    Req,
}

impl Role {
    /// The Socket-Type this end announces.
    pub fn socket_type(self) -> &'static str {
        match self {
            Role::Rep => "REP",
            Role::Req => "REQ",
        }
    }

    /// Whether a peer of this socket type may talk to us (23/ZMTP, "Socket
    /// Semantics": REQ pairs with REP and ROUTER, REP with REQ and DEALER).
    pub fn accepts(self, peer: &[u8]) -> bool {
        let ok: &[&[u8]] = match self {
            Role::Rep => &[b"REQ", b"DEALER"],
            Role::Req => &[b"REP", b"ROUTER"],
        };
        ok.contains(&peer)
    }
}

/// What the peer said about itself in its handshake.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PeerInfo {
    /// Its Socket-Type property, e.g. `REQ`.
    pub socket_type: String,
    /// ZMTP minor version of its greeting (0 or 1).
    pub minor: u8,
}

/// What [`Codec::decode`] produced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Event {
    /// The handshake is complete: messages may flow.
    Ready(PeerInfo),
    /// A whole message, its frames in order.
    Message(Vec<Vec<u8>>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Greeting,
    Handshake { minor: u8 },
    Open,
    Failed,
}

/// One ZMTP connection: feed it what arrives, send what it queues.
#[derive(Debug)]
pub struct Codec {
    role: Role,
    limits: ZmtpLimits,
    state: State,
    out: Vec<u8>,
    frames: Vec<Vec<u8>>,
    message_len: usize,
}

impl Codec {
    /// A new connection; our greeting is queued at once (23/ZMTP lets a peer
    /// send the whole greeting without waiting for the other's signature).
    pub fn new(role: Role, limits: ZmtpLimits) -> Codec {
        Codec {
            role,
            limits,
            state: State::Greeting,
            out: encode_greeting(false).to_vec(),
            frames: Vec::new(),
            message_len: 0,
        }
    }

    /// Consume what it can from the front of `input` and return the first
    /// event, or `None` when it needs more bytes. Heartbeats are answered on
    /// the way (see [`Codec::take_output`]). After an error the connection
    /// is unusable: queue nothing more, send what [`Codec::take_output`]
    /// holds (perhaps an ERROR command) and close.
    pub fn decode(&mut self, input: &mut Vec<u8>) -> Result<Option<Event>> {
        let result = self.decode_inner(input);
        if result.is_err() {
            self.state = State::Failed;
        }
        result
    }

    fn decode_inner(&mut self, input: &mut Vec<u8>) -> Result<Option<Event>> {
        loop {
            let progress = match self.state {
                State::Greeting => self.greeting(input)?,
                State::Handshake { minor } => self.handshake(input, minor)?,
                State::Open => self.open(input)?,
                State::Failed => {
                    return Err(Error::Protocol("the connection already failed".into()))
                }
            };
            match progress {
                Progress::NeedMore => return Ok(None),
                Progress::Event(e) => return Ok(Some(e)),
                Progress::Continue => {}
            }
        }
    }

    /// The greeting: refused at its first wrong byte.
    fn greeting(&mut self, input: &mut Vec<u8>) -> Result<Progress> {
        let Some(bytes) = input.first_chunk::<GREETING_LEN>() else {
            check_prefix(input)?;
            return Ok(Progress::NeedMore);
        };
        let greeting = parse_greeting(bytes)?;
        if greeting.mechanism != NULL_MECHANISM {
            encode_error(&mut self.out, "simx speaks the NULL mechanism only");
            return Err(Error::Mechanism(greeting.mechanism));
        }
        input.drain(..GREETING_LEN);
        encode_ready(
            &mut self.out,
            self.role.socket_type(),
            self.role == Role::Req,
        );
        self.state = State::Handshake {
            minor: greeting.minor,
        };
        Ok(Progress::Continue)
    }

    /// The peer's READY, the only thing allowed after its greeting.
    fn handshake(&mut self, input: &mut Vec<u8>, minor: u8) -> Result<Progress> {
        // Refused at its header: nothing but a command is buffered before READY.
        if parse_header(input)?.is_some_and(|h| !h.command) {
            return Err(Error::Protocol(
                "a message frame before the handshake".into(),
            ));
        }
        let Some((_, body)) = self.take_frame(input)? else {
            return Ok(Progress::NeedMore);
        };
        let meta = match parse_command(&body)? {
            Command::Ready(meta) => meta,
            Command::Error(reason) => return Err(Error::PeerError(reason)),
            other => return Err(Error::Protocol(format!("expected READY, got {other:?}"))),
        };
        let peer = meta.get("Socket-Type").unwrap_or_default();
        if !self.role.accepts(peer) {
            encode_error(&mut self.out, "Invalid socket type");
            return Err(Error::IncompatiblePeer {
                ours: self.role.socket_type(),
                peer: String::from_utf8_lossy(peer).into_owned(),
            });
        }
        self.state = State::Open;
        Ok(Progress::Event(Event::Ready(PeerInfo {
            socket_type: String::from_utf8_lossy(peer).into_owned(),
            minor,
        })))
    }

    /// Message frames and commands once the handshake is done.
    fn open(&mut self, input: &mut Vec<u8>) -> Result<Progress> {
        let Some((header, body)) = self.take_frame(input)? else {
            return Ok(Progress::NeedMore);
        };
        if header.command {
            return match parse_command(&body)? {
                Command::Ping { context } => {
                    encode_pong(&mut self.out, &context);
                    Ok(Progress::Continue)
                }
                Command::Pong | Command::Other(_) => Ok(Progress::Continue),
                Command::Error(reason) => Err(Error::PeerError(reason)),
                Command::Ready(_) => Err(Error::Protocol("a second READY".into())),
            };
        }
        self.frames.push(body);
        if header.more {
            return Ok(Progress::Continue);
        }
        self.message_len = 0;
        Ok(Progress::Event(Event::Message(std::mem::take(
            &mut self.frames,
        ))))
    }

    /// Check the next frame's header against the limits and, once its body
    /// has arrived, remove the frame from `input`.
    fn take_frame(&mut self, input: &mut Vec<u8>) -> Result<Option<(FrameHeader, Vec<u8>)>> {
        let Some(header) = parse_header(input)? else {
            return Ok(None);
        };
        self.check_size(&header)?;
        let end = header.header_len + header.size as usize;
        if input.len() < end {
            return Ok(None);
        }
        let body = input[header.header_len..end].to_vec();
        input.drain(..end);
        if !header.command {
            self.message_len += body.len();
        }
        Ok(Some((header, body)))
    }

    /// Check a header against the limits; the frames already taken count
    /// towards the message size (a header is checked again each time more
    /// of its body arrives).
    fn check_size(&self, header: &FrameHeader) -> Result<()> {
        let l = &self.limits;
        let max = if header.command {
            l.max_command
        } else {
            l.max_frame
        };
        if header.size > max as u64 {
            return Err(Error::FrameTooLarge {
                len: header.size,
                max,
            });
        }
        if header.command {
            return Ok(());
        }
        if self.frames.len() >= l.max_frames {
            return Err(Error::TooManyFrames { max: l.max_frames });
        }
        if self.message_len + header.size as usize > l.max_message {
            return Err(Error::MessageTooLarge { max: l.max_message });
        }
        Ok(())
    }

    /// Queue a message (the frames in order) for sending.
    pub fn encode_message(&mut self, frames: &[&[u8]]) -> Result<()> {
        if self.state != State::Open {
            return Err(Error::Protocol(
                "a message queued before the handshake was complete".into(),
            ));
        }
        for (i, frame) in frames.iter().enumerate() {
            encode_frame(&mut self.out, i + 1 < frames.len(), false, frame);
        }
        Ok(())
    }

    /// Bytes queued for the peer (the greeting, READY, PONGs, messages), now
    /// handed over for writing.
    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    /// Whether bytes are waiting in [`Codec::take_output`].
    pub fn has_output(&self) -> bool {
        !self.out.is_empty()
    }

    /// Whether the handshake is complete and messages may be sent.
    pub fn is_open(&self) -> bool {
        self.state == State::Open
    }

    /// Whether some frames of a message have arrived but not its last one.
    pub fn in_message(&self) -> bool {
        !self.frames.is_empty()
    }
}

/// The outcome of one decoding step.
enum Progress {
    NeedMore,
    Continue,
    Event(Event),
}
