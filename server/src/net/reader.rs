//! The read half of a connection: bytes in, whole frames out, for any
//! protocol that says how its frames are cut ([`Framing`]).

use std::sync::Arc;
use std::time::{Duration, Instant};

use simx_protocol::BUFFER_KEEP;
use tokio::net::tcp::OwnedReadHalf;
use tokio::sync::OwnedSemaphorePermit;

use super::frame_memory::FrameMemory;
use crate::error::{Error, Result};

/// How a protocol cuts its byte stream into frames.
pub(crate) trait Framing {
    /// A decoded frame.
    type Frame;
    /// The size in bytes of the whole frame at the front of `buffered`
    /// (headers included), once enough of it is there to tell; an error
    /// for a header the protocol refuses (a length over its own limit).
    fn frame_size(&self, buffered: &[u8]) -> Result<Option<usize>>;
    /// Decode one whole frame, exactly as many bytes as [`Framing::frame_size`] said.
    fn decode(&mut self, frame: &[u8]) -> Result<Self::Frame>;
}

/// A frame as read, with the room it holds among the large frames.
pub(crate) struct Incoming<T> {
    /// The frame.
    pub frame: T,
    /// Held until the frame's reply is written; `None` for a small frame.
    pub room: Option<OwnedSemaphorePermit>,
}

/// Reads frames off one connection into a buffer of its own, so the
/// connection can tell whether the next frame has already arrived.
pub(crate) struct FrameReader<F> {
    framing: F,
    rd: OwnedReadHalf,
    /// A duplicate of the socket's descriptor, for polling reads that do not
    /// go through the runtime's readiness state (which only the reactor
    /// refreshes, so a task that spins would never see new data through it).
    poll: Option<std::net::TcpStream>,
    buf: Vec<u8>,
    chunk: Box<[u8]>,
    /// Poll for up to this long before sleeping; zero: never (see `next`).
    pub spin: Duration,
    /// Moving average of how long frames took to arrive once asked for.
    gap_estimate: Duration,
    /// Largest frame accepted now, bytes, and what the limit is for.
    limit: (usize, &'static str),
    /// Room held for the large frame being read.
    room: Option<OwnedSemaphorePermit>,
    frame_memory: Arc<FrameMemory>,
    /// When the frame being read must be complete.
    frame_deadline: Option<Instant>,
    stall_timeout: Duration,
}

impl<F: Framing> FrameReader<F> {
    /// A reader of `framing`'s frames, each at most `limit.0` bytes (the
    /// second part says why, for the error), sharing `frame_memory`.
    pub(crate) fn new(
        rd: OwnedReadHalf,
        framing: F,
        limit: (usize, &'static str),
        frame_memory: Arc<FrameMemory>,
        stall_timeout: Duration,
    ) -> FrameReader<F> {
        use std::os::fd::AsFd;
        let poll = rd
            .as_ref()
            .as_fd()
            .try_clone_to_owned()
            .ok()
            .map(std::net::TcpStream::from);
        FrameReader {
            framing,
            rd,
            poll,
            buf: Vec::with_capacity(BUFFER_KEEP),
            chunk: vec![0; 64 * 1024].into_boxed_slice(),
            spin: Duration::ZERO,
            gap_estimate: Duration::ZERO,
            limit,
            room: None,
            frame_memory,
            frame_deadline: None,
            stall_timeout,
        }
    }

    /// From now on accept frames of up to `bytes`, for the reason `why`.
    pub(crate) fn set_limit(&mut self, bytes: usize, why: &'static str) {
        self.limit = (bytes, why);
    }

    /// True if a whole frame is already buffered.
    pub(crate) fn frame_buffered(&self) -> bool {
        matches!(self.framing.frame_size(&self.buf), Ok(Some(size)) if self.buf.len() >= size)
    }

    /// The next frame; `None` on a clean end of stream between frames.
    ///
    /// The size is checked against the limit before the body is read,
    /// and the buffer only ever holds bytes that arrived.
    ///
    /// With a spin set, and while recent frames came within it, the socket
    /// is polled before the task sleeps: a lone lockstep client's next
    /// request then costs no wake-up of the server thread. The task yields
    /// once before it spins, so that other ready tasks are not held up.
    ///
    /// A frame over [`BUFFER_KEEP`] bytes is read only once it has room in
    /// the shared frame memory, and every frame must arrive whole within
    /// the stall time-out of its first byte (or of getting its room).
    pub(crate) async fn next(&mut self) -> Result<Option<Incoming<F::Frame>>> {
        let spinning = !self.spin.is_zero() && self.gap_estimate < self.spin;
        if spinning && !self.frame_buffered() {
            // A spin holds the thread: the runtime's other tasks that are
            // ready (the simulation's look-ahead) run first, on their own time.
            crate::task::after_woken_tasks().await;
        }
        let asked = Instant::now();
        let spin_until = spinning.then(|| asked + self.spin);
        loop {
            if let Some(size) = self.framing.frame_size(&self.buf)? {
                self.check_limit(size)?;
                if self.buf.len() >= size {
                    let frame = self.framing.decode(&self.buf[..size])?;
                    self.buf.drain(..size);
                    simx_protocol::shrink_after_burst(&mut self.buf);
                    self.gap_estimate = (self.gap_estimate * 3 + asked.elapsed()) / 4;
                    self.frame_deadline = None;
                    let room = self.room.take();
                    return Ok(Some(Incoming { frame, room }));
                }
                if size > BUFFER_KEEP && self.room.is_none() {
                    self.room = Some(self.frame_memory.take(size).await?);
                    self.frame_deadline = Some(Instant::now() + self.stall_timeout);
                }
            }
            if !self.buf.is_empty() && self.frame_deadline.is_none() {
                self.frame_deadline = Some(Instant::now() + self.stall_timeout);
            }
            if spin_until.is_some_and(|until| Instant::now() < until) && self.poll_once() {
                continue;
            }
            if !self.read_some().await? {
                return if self.buf.is_empty() {
                    Ok(None)
                } else {
                    Err(Error::Protocol(
                        "connection closed in the middle of a frame".into(),
                    ))
                };
            }
        }
    }

    fn check_limit(&self, size: usize) -> Result<()> {
        let (limit, why) = self.limit;
        if size > limit {
            return Err(Error::Protocol(format!(
                "a frame of {size} bytes {why}: at most {limit}"
            )));
        }
        Ok(())
    }

    /// One non-blocking read through the duplicate descriptor; true if it
    /// is worth trying again at once (bytes came, or none yet).
    fn poll_once(&mut self) -> bool {
        use std::io::Read;
        let Some(poll) = self.poll.as_mut() else {
            return false;
        };
        // The descriptor is non-blocking (the runtime set it), so this never waits.
        match poll.read(&mut self.chunk) {
            Ok(0) => false, // end of stream: let the runtime's read report it
            Ok(n) => {
                self.buf.extend_from_slice(&self.chunk[..n]);
                true
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::hint::spin_loop();
                true
            }
            Err(_) => false, // the runtime's read reports it
        }
    }

    /// Read what has arrived into the buffer, waiting for it (within the
    /// frame's deadline once a frame has begun); false at the end of stream.
    async fn read_some(&mut self) -> Result<bool> {
        loop {
            match self.rd.try_read(&mut self.chunk) {
                Ok(0) => return Ok(false),
                Ok(n) => {
                    self.buf.extend_from_slice(&self.chunk[..n]);
                    return Ok(true);
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => self.readable().await?,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e.into()),
            }
        }
    }

    /// Wait until the socket is readable, or fail once the frame is overdue.
    async fn readable(&self) -> Result<()> {
        match self.frame_deadline {
            None => self.rd.readable().await?,
            Some(deadline) => tokio::time::timeout_at(deadline.into(), self.rd.readable())
                .await
                .map_err(|_| {
                    Error::Protocol(format!(
                        "a frame did not arrive whole within {:?}",
                        self.stall_timeout
                    ))
                })??,
        }
        Ok(())
    }
}
