//! The write half of a connection, whatever its protocol.

use std::time::Duration;

use tokio::io::AsyncWriteExt;
use tokio::net::tcp::OwnedWriteHalf;

use crate::error::{Error, Result};

/// Writes bytes to a peer, each write making progress within the stall
/// time-out: a client that stops reading its replies is dropped, rather
/// than holding its task, its slot and its unsent replies for as long as
/// it keeps the socket open.
#[derive(Debug)]
pub(crate) struct FrameWriter {
    wr: OwnedWriteHalf,
    stall_timeout: Duration,
}

impl FrameWriter {
    pub(crate) fn new(wr: OwnedWriteHalf, stall_timeout: Duration) -> FrameWriter {
        FrameWriter { wr, stall_timeout }
    }

    /// Write all of `bytes`.
    pub(crate) async fn write_all(&mut self, mut bytes: &[u8]) -> Result<()> {
        while !bytes.is_empty() {
            let written = tokio::time::timeout(self.stall_timeout, self.wr.write(bytes))
                .await
                .map_err(|_| {
                    Error::Protocol(format!(
                        "the client took no reply bytes for {:?}: dropped",
                        self.stall_timeout
                    ))
                })??;
            if written == 0 {
                return Err(std::io::Error::from(std::io::ErrorKind::WriteZero).into());
            }
            bytes = &bytes[written..];
        }
        Ok(())
    }
}
