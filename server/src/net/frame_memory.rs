//! The memory that large incoming frames share, across every connection
//! of every protocol.

use tokio::sync::{OwnedSemaphorePermit, Semaphore};

use crate::error::{Error, Result};
use std::sync::Arc;

/// Room for large frames being read, in KiB permits.
#[derive(Debug)]
pub(crate) struct FrameMemory {
    permits: Arc<Semaphore>,
    kib: usize,
}

impl FrameMemory {
    /// A pool of `bytes` (rounded down to whole KiB).
    pub(crate) fn new(bytes: usize) -> FrameMemory {
        let kib = (bytes / 1024).min(Semaphore::MAX_PERMITS);
        FrameMemory {
            permits: Arc::new(Semaphore::new(kib)),
            kib,
        }
    }

    /// Wait until a frame of `len` bytes fits, and take its room; an error
    /// at once for a frame larger than the whole pool.
    pub(crate) async fn take(&self, len: usize) -> Result<OwnedSemaphorePermit> {
        let kib = len.div_ceil(1024);
        if kib > self.kib {
            return Err(Error::Protocol(format!(
                "a frame of {len} bytes is larger than the server's memory for frames ({} KiB)",
                self.kib
            )));
        }
        let kib = u32::try_from(kib).map_err(|_| Error::Protocol("frame too large".into()))?;
        self.permits
            .clone()
            .acquire_many_owned(kib)
            .await
            .map_err(|_| Error::Protocol("the server is shutting down".into()))
    }
}
