//! What changes the world, as the record sees it: applied commands and
//! steps, each written to the record when one is kept.

use std::time::Instant;

use simx_protocol::Value;
use tracing::{debug, warn};

use super::Sim;
use crate::error::Result;
use crate::record::{RecordEntry, WorldCommand};

impl Sim {
    /// Apply `command` for `client`, and record it.
    pub(super) fn apply(&mut self, client: u32, command: WorldCommand) -> Result<Value> {
        command.apply(&mut self.world)?;
        self.digest = None;
        if let Some(rec) = &mut self.recorder {
            rec.write(&RecordEntry::Apply {
                step: self.world.steps(),
                client,
                command,
            })?;
        }
        Ok(Value::None)
    }

    /// One world step (the one computed ahead, if it still holds), and its
    /// digest in the record.
    pub(super) fn step(&mut self) {
        self.started_stepping = true;
        let digest = self.lookahead.step(&mut self.world);
        self.digest = Some(digest);
        if let Some(rec) = &mut self.recorder {
            if let Err(e) = rec.write(&RecordEntry::Step {
                step: self.world.steps(),
                digest,
            }) {
                warn!(error = %e, "recording failed; recording stops");
                self.recorder = None;
            }
        }
        self.view_after_step();
        debug!(step = self.world.steps(), "stepped");
    }

    /// Flush the record if its buffered entries are due, so that a server
    /// killed hard loses at most [`crate::record::RECORD_FLUSH_DELAY`] of it.
    pub(super) fn flush_record_if_due(&mut self) {
        if let Some(rec) = &mut self.recorder {
            if rec.flush_due().is_some_and(|due| Instant::now() >= due) {
                if let Err(e) = rec.flush() {
                    warn!(error = %e, "recording failed; recording stops");
                    self.recorder = None;
                }
            }
        }
    }

    /// Flush whatever the record still buffers.
    pub(super) fn finish_record(&mut self) {
        if let Some(rec) = &mut self.recorder {
            if let Err(e) = rec.flush() {
                warn!(error = %e, "could not flush the record file");
            }
        }
    }
}
