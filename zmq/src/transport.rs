//! The ZMTP codec over a tokio byte stream (a `TcpStream` in the server),
//! with the time-outs that keep a slow or silent peer from holding a
//! connection's memory for ever.

use std::time::Duration;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::time::{timeout, timeout_at, Instant};

use crate::error::{Error, Result};
use crate::zmtp::{split_request, Codec, Envelope, Event, PeerInfo, Role, ZmtpLimits};

/// How long a peer may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Timeouts {
    /// From connecting to the end of the handshake (greeting and READY).
    pub handshake: Duration,
    /// From the first byte of a message to its last.
    pub message: Duration,
    /// To take one write of ours (a peer that reads none of its replies is dropped).
    pub write: Duration,
}

impl Default for Timeouts {
    /// 10 s each, as simx's native server allows.
    fn default() -> Self {
        let ten = Duration::from_secs(10);
        Timeouts {
            handshake: ten,
            message: ten,
            write: ten,
        }
    }
}

/// Bytes asked of the socket per read, and kept in the buffer after a large message.
const READ_CHUNK: usize = 64 * 1024;

/// A ZMTP connection over `S`, after its handshake.
#[derive(Debug)]
pub struct ZmtpStream<S> {
    io: S,
    codec: Codec,
    buf: Vec<u8>,
    timeouts: Timeouts,
    peer: PeerInfo,
}

impl<S: AsyncRead + AsyncWrite + Unpin> ZmtpStream<S> {
    /// Serve a REQ (or DEALER) peer: our greeting, its greeting, both READYs.
    pub async fn accept(io: S, limits: ZmtpLimits, timeouts: Timeouts) -> Result<ZmtpStream<S>> {
        Self::handshake(io, Role::Rep, limits, timeouts).await
    }

    /// Talk to a REP (or ROUTER) server as a REQ socket (tests and tools).
    pub async fn connect(io: S, limits: ZmtpLimits, timeouts: Timeouts) -> Result<ZmtpStream<S>> {
        Self::handshake(io, Role::Req, limits, timeouts).await
    }

    async fn handshake(
        io: S,
        role: Role,
        limits: ZmtpLimits,
        timeouts: Timeouts,
    ) -> Result<ZmtpStream<S>> {
        let mut stream = ZmtpStream {
            io,
            codec: Codec::new(role, limits),
            buf: Vec::new(),
            timeouts,
            peer: PeerInfo {
                socket_type: String::new(),
                minor: 0,
            },
        };
        let deadline = Instant::now() + timeouts.handshake;
        loop {
            let event = stream.decode().await?;
            // Our greeting, then our READY once the peer's greeting is in.
            stream.flush().await?;
            match event {
                Some(Event::Ready(peer)) => {
                    stream.peer = peer;
                    return Ok(stream);
                }
                Some(Event::Message(_)) => {
                    return Err(Error::Protocol("a message before READY".into()))
                }
                None => {
                    stream
                        .read_more(Some(deadline), "during the ZMTP handshake")
                        .await?
                }
            }
        }
    }

    /// What the peer said in its handshake.
    pub fn peer(&self) -> &PeerInfo {
        &self.peer
    }

    /// The next message's frames; `None` when the peer closed the
    /// connection between messages. Waits as long as it takes for a
    /// message to begin, then at most [`Timeouts::message`] for its end.
    /// Cancel-safe between messages (nothing read is lost).
    pub async fn recv(&mut self) -> Result<Option<Vec<Vec<u8>>>> {
        let mut deadline = None;
        loop {
            match self.decode().await? {
                Some(Event::Message(frames)) => {
                    self.flush().await?;
                    if self.buf.is_empty() && self.buf.capacity() > READ_CHUNK {
                        self.buf.shrink_to(READ_CHUNK);
                    }
                    return Ok(Some(frames));
                }
                Some(Event::Ready(_)) => return Err(Error::Protocol("a second READY".into())),
                None => {}
            }
            self.flush().await?;
            let idle = self.buf.is_empty() && !self.codec.in_message();
            if idle {
                deadline = None;
            } else if deadline.is_none() {
                deadline = Some(Instant::now() + self.timeouts.message);
            }
            match self
                .read_more(deadline, "waiting for the rest of a message")
                .await
            {
                Err(Error::Truncated(_)) if idle => return Ok(None),
                other => other?,
            }
        }
    }

    /// The next request: its envelope and its one body frame; `None` when
    /// the peer closed the connection between messages. A message that is
    /// not a request (no delimiter, several body frames) is an error.
    pub async fn recv_request(&mut self) -> Result<Option<(Envelope, Vec<u8>)>> {
        match self.recv().await? {
            Some(frames) => split_request(frames).map(Some),
            None => Ok(None),
        }
    }

    /// Send the reply to a request received with [`ZmtpStream::recv_request`].
    pub async fn send_reply(&mut self, envelope: &Envelope, body: &[u8]) -> Result<()> {
        self.send(&envelope.reply_frames(body)).await
    }

    /// Send one message (for a reply: [`crate::zmtp::Envelope::reply_frames`]).
    /// Not cancel-safe: a send dropped half-way leaves the stream unusable.
    pub async fn send(&mut self, frames: &[&[u8]]) -> Result<()> {
        self.codec.encode_message(frames)?;
        self.flush().await
    }

    /// The codec's next event from what is buffered; on a protocol error,
    /// send what it queued for the peer (an ERROR command) before failing.
    async fn decode(&mut self) -> Result<Option<Event>> {
        match self.codec.decode(&mut self.buf) {
            Ok(event) => Ok(event),
            Err(e) => {
                let _ = self.flush().await;
                Err(e)
            }
        }
    }

    async fn flush(&mut self) -> Result<()> {
        if !self.codec.has_output() {
            return Ok(());
        }
        let out = self.codec.take_output();
        let write = async {
            self.io.write_all(&out).await?;
            self.io.flush().await
        };
        match timeout(self.timeouts.write, write).await {
            Ok(result) => Ok(result?),
            Err(_) => Err(Error::Timeout("writing to a peer that does not read")),
        }
    }

    /// Read what the socket has (up to [`READ_CHUNK`] bytes) into the buffer.
    async fn read_more(&mut self, deadline: Option<Instant>, what: &'static str) -> Result<()> {
        self.buf.reserve(READ_CHUNK);
        let read = self.io.read_buf(&mut self.buf);
        let n = match deadline {
            Some(d) => timeout_at(d, read)
                .await
                .map_err(|_| Error::Timeout(what))??,
            None => read.await?,
        };
        if n == 0 {
            return Err(Error::Truncated(if self.codec.is_open() {
                "message"
            } else {
                "handshake"
            }));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::duplex;

    /// A server task that accepts a peer and waits for one message, and
    /// the client connected to it.
    async fn receiving_server() -> (
        tokio::task::JoinHandle<Result<Option<Vec<Vec<u8>>>>>,
        ZmtpStream<tokio::io::DuplexStream>,
    ) {
        let (a, b) = duplex(1024);
        let server = tokio::spawn(async move {
            let mut s = ZmtpStream::accept(a, limits(), Timeouts::default())
                .await
                .unwrap();
            s.recv().await
        });
        let client = ZmtpStream::connect(b, limits(), Timeouts::default())
            .await
            .unwrap();
        (server, client)
    }

    fn limits() -> ZmtpLimits {
        ZmtpLimits::default()
    }

    #[tokio::test]
    async fn a_request_and_its_reply_cross_a_pipe() {
        let (a, b) = duplex(1024);
        let server = tokio::spawn(async move {
            let mut s = ZmtpStream::accept(a, limits(), Timeouts::default())
                .await
                .unwrap();
            assert_eq!(s.peer().socket_type, "REQ");
            let (env, body) = s.recv_request().await.unwrap().unwrap();
            let reply = [body, b"!".to_vec()].concat();
            s.send_reply(&env, &reply).await.unwrap();
            s.recv().await.unwrap()
        });
        let mut c = ZmtpStream::connect(b, limits(), Timeouts::default())
            .await
            .unwrap();
        c.send(&[b"", b"hello"]).await.unwrap();
        assert_eq!(
            c.recv().await.unwrap().unwrap(),
            vec![b"".to_vec(), b"hello!".to_vec()]
        );
        drop(c);
        assert_eq!(
            server.await.unwrap(),
            None,
            "a close between messages is a clean end"
        );
    }

    #[tokio::test(start_paused = true)]
    async fn a_silent_peer_times_out_in_the_handshake() {
        let (a, _b) = duplex(1024);
        let started = Instant::now();
        let r = ZmtpStream::accept(a, limits(), Timeouts::default()).await;
        assert!(matches!(r, Err(Error::Timeout(_))), "{r:?}");
        assert!(started.elapsed() >= Duration::from_secs(10));
    }

    #[tokio::test(start_paused = true)]
    async fn half_a_message_times_out_but_an_idle_peer_does_not() {
        let (server, mut c) = receiving_server().await;
        tokio::time::sleep(Duration::from_secs(3600)).await;
        assert!(!server.is_finished(), "idle between messages is allowed");
        // The delimiter and the header of a 100-byte frame, then nothing.
        c.io.write_all(&[0x01, 0x00, 0x00, 100, 1, 2, 3])
            .await
            .unwrap();
        let r = server.await.unwrap();
        assert!(matches!(r, Err(Error::Timeout(_))), "{r:?}");
    }

    #[tokio::test]
    async fn a_close_in_the_middle_of_a_message_is_an_error() {
        let (server, mut c) = receiving_server().await;
        c.io.write_all(&[0x01, 0x00]).await.unwrap();
        drop(c);
        assert!(matches!(
            server.await.unwrap(),
            Err(Error::Truncated("message"))
        ));
    }

    #[tokio::test]
    async fn a_non_zmtp_peer_is_refused_at_once() {
        let (a, mut b) = duplex(1024);
        let server = tokio::spawn(ZmtpStream::accept(a, limits(), Timeouts::default()));
        b.write_all(b"GET / HTTP/1.1\r\n\r\n").await.unwrap();
        assert!(matches!(server.await.unwrap(), Err(Error::Greeting(_))));
    }
}
