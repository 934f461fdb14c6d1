//! Recording the commands the server applied, and replaying them headless.
//!
//! A record is a sequence of frames (the protocol codec): one
//! [`RecordHeader`], then [`RecordEntry`] values in the order the server
//! applied them. Replaying applies the same commands between the same steps
//! and checks the digest after every step.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use simx_protocol::{read_frame, write_frame, SignalKind, SignalValue};

use crate::error::{Error, Result};
use crate::world::World;

/// A change to the world state, as the server applies it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum WorldCommand {
    /// A joint target velocity, rad/s.
    SetJointTargetVelocity {
        /// Joint handle.
        joint: i32,
        /// Velocity, rad/s.
        velocity: f64,
    },
    /// Set a signal (the value's kind is its namespace).
    SetSignal {
        /// Name.
        name: String,
        /// Value.
        value: SignalValue,
    },
    /// Clear signals of one kind (empty name: all of that kind).
    ClearSignal {
        /// Which kind.
        kind: SignalKind,
        /// Name.
        name: String,
    },
    /// Stop: the world returns to the scene's initial state and seed.
    Reset,
}

impl WorldCommand {
    /// Apply to `world`.
    pub fn apply(&self, world: &mut World) -> Result<()> {
        let s = &mut world.signals;
        match self {
            WorldCommand::SetJointTargetVelocity { joint, velocity } => {
                world.set_joint_target_velocity(*joint, *velocity)?
            }
            WorldCommand::SetSignal { name, value } => match value {
                SignalValue::Integer(v) => s.set_int(name, *v),
                SignalValue::Float(v) => s.set_float(name, *v),
                SignalValue::String(v) => s.set_string(name, v.clone()),
            },
            WorldCommand::ClearSignal { kind, name } => match kind {
                SignalKind::Integer => s.clear_ints(name),
                SignalKind::Float => s.clear_floats(name),
                SignalKind::String => s.clear_strings(name),
            },
            WorldCommand::Reset => *world = World::new(world.scene().clone(), world.seed()),
        }
        Ok(())
    }
}

/// First frame of a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordHeader {
    /// Format version.
    pub version: u32,
    /// The scene's TOML text.
    pub scene_source: String,
    /// The scene's name.
    pub scene_name: String,
    /// The world seed.
    pub seed: u64,
}

/// One event of a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RecordEntry {
    /// A command applied between steps.
    Apply {
        /// Steps taken when it was applied.
        step: u64,
        /// The client that sent it.
        client: u32,
        /// The command.
        command: WorldCommand,
    },
    /// One world step, with the digest after it.
    Step {
        /// Steps taken after it.
        step: u64,
        /// The digest after it.
        digest: u64,
    },
}

/// Bumped whenever the simulation's arithmetic or the record's encoding
/// changes, so that an older record is refused by name instead of
/// "diverging" at its first step or failing to decode (2: transcendental
/// functions from libm; 3: one set and one clear command for the three
/// kinds of signal).
const RECORD_VERSION: u32 = 3;

/// How long written entries may wait in the buffer before they go to the
/// file: what a server killed hard (SIGKILL) can lose of its record.
pub const RECORD_FLUSH_DELAY: std::time::Duration = std::time::Duration::from_millis(100);

/// Writes a record as the server runs.
#[derive(Debug)]
pub struct Recorder {
    out: BufWriter<File>,
    /// When the oldest entry not yet flushed was written.
    unflushed_since: Option<std::time::Instant>,
}

impl Recorder {
    /// Create the file and write its header.
    pub fn create(path: &Path, world: &World) -> Result<Recorder> {
        let mut out = BufWriter::new(File::create(path)?);
        let header = RecordHeader {
            version: RECORD_VERSION,
            scene_source: world.scene().source.clone(),
            scene_name: world.scene().name.clone(),
            seed: world.seed(),
        };
        write_frame(&mut out, &header).map_err(|e| Error::Protocol(e.to_string()))?;
        Ok(Recorder {
            out,
            unflushed_since: Some(std::time::Instant::now()),
        })
    }

    /// Append one entry.
    pub fn write(&mut self, entry: &RecordEntry) -> Result<()> {
        let bytes =
            simx_protocol::encode_frame(entry).map_err(|e| Error::Protocol(e.to_string()))?;
        self.out.write_all(&bytes)?;
        self.unflushed_since
            .get_or_insert_with(std::time::Instant::now);
        Ok(())
    }

    /// Flush buffered entries to the file.
    pub fn flush(&mut self) -> Result<()> {
        self.out.flush()?;
        self.unflushed_since = None;
        Ok(())
    }

    /// When the buffered entries are due to be flushed ([`RECORD_FLUSH_DELAY`]
    /// after the oldest of them was written), if any are buffered.
    pub fn flush_due(&self) -> Option<std::time::Instant> {
        self.unflushed_since.map(|t| t + RECORD_FLUSH_DELAY)
    }
}

/// The outcome of a replay.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReplayOutcome {
    /// Every step's digest matched.
    Ok {
        /// Steps replayed.
        steps: u64,
    },
    /// Every step's digest matched up to the end of the file, which cuts
    /// an entry short: the recording server was killed while writing.
    Truncated {
        /// Steps replayed before the cut.
        steps: u64,
    },
    /// The first step whose digest differs.
    Diverged {
        /// The step.
        step: u64,
        /// Digest in the record.
        recorded: u64,
        /// Digest now.
        replayed: u64,
    },
}

/// Re-run a record headless and check every digest.
pub fn replay(path: &Path) -> Result<ReplayOutcome> {
    let mut replayer = Replayer::open(path)?;
    loop {
        if let Some(outcome) = replayer.next_step()? {
            return Ok(outcome);
        }
    }
}

/// A record replayed step by step ([`replay`] runs it to the end; the live
/// view's replay paces it): the world it rebuilds, and where it is.
#[derive(Debug)]
pub struct Replayer {
    input: BufReader<File>,
    world: World,
    steps: u64,
}

impl Replayer {
    /// Open a record: read its header, check its version, build its scene's world.
    pub fn open(path: &Path) -> Result<Replayer> {
        let mut input = BufReader::new(File::open(path)?);
        let header: RecordHeader = read_frame(&mut input)
            .map_err(bad_record)?
            .ok_or_else(|| Error::Record("empty file".into()))?;
        if header.version != RECORD_VERSION {
            return Err(Error::Record(format!(
                "record version {} (this server reads {RECORD_VERSION})",
                header.version
            )));
        }
        let scene = simx_scenes::parse_scene(
            &header.scene_source,
            &format!("{} (recorded)", header.scene_name),
        )?;
        Ok(Replayer {
            input,
            world: World::new(Arc::new(scene), header.seed),
            steps: 0,
        })
    }

    /// The world as replayed so far.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Apply the record's commands up to its next step and run it: `None`
    /// when the step's digest matched, else how the replay ended (the
    /// record's end, its cut, or a divergence).
    pub fn next_step(&mut self) -> Result<Option<ReplayOutcome>> {
        loop {
            let entry = match read_frame::<RecordEntry, _>(&mut self.input) {
                Ok(Some(entry)) => entry,
                Ok(None) => return Ok(Some(ReplayOutcome::Ok { steps: self.steps })),
                Err(simx_protocol::ProtocolError::Truncated) => {
                    return Ok(Some(ReplayOutcome::Truncated { steps: self.steps }))
                }
                Err(e) => return Err(bad_record(e)),
            };
            match entry {
                RecordEntry::Apply { command, .. } => {
                    // A command the live server refused was not recorded; one that fails here is a divergence too.
                    command.apply(&mut self.world)?;
                }
                RecordEntry::Step { step, digest } => {
                    self.world.step();
                    self.steps += 1;
                    let now = self.world.digest();
                    if self.world.steps() != step || now != digest {
                        return Ok(Some(ReplayOutcome::Diverged {
                            step,
                            recorded: digest,
                            replayed: now,
                        }));
                    }
                    return Ok(None);
                }
            }
        }
    }
}

fn bad_record(e: simx_protocol::ProtocolError) -> Error {
    Error::Record(e.to_string())
}
