//! One legacy connection's protocol state, and the two halves of a pass:
//! [`Session::receive`] turns a client message into the simx calls to run
//! ([`Pass`]), [`Session::answer`] turns their results into the reply.
//!
//! The semantics are the reference server's (simExtRemoteApi,
//! simxSocket.cpp `_run`, simxContainer.cpp, simxCmd.cpp), executed at
//! once: every command of message K is run in K's pass and answered in
//! the reply stamped K, so a blocking call returns after one round trip.

use std::borrow::Cow;
use std::collections::BTreeSet;

use simx_protocol::{Call, CallResult, Command, Reply, ReplyHeader, Request, WireMode};

use crate::command::{decode_message, Block, CommandKey, CommandRef, STATUS_ERROR};
use crate::error::{LegacyError, Result};
use crate::header::{MessageHeader, SIMX_VERSION};
use crate::limits::SessionConfig;
use crate::native::{plan, shape_results, Planned, Shape, ShapeContext};
use crate::opmode::{id_of_word, OpMode};
use crate::packet::{encode_packets, PacketReader};
use crate::request::LegacyRequest;
use crate::splits::{Fed, Splits};
use crate::streams::{Stream, Streams};

/// The protocol state of one legacy connection: its streams, its split
/// transfers in progress, whether it is in stepping mode, and the partial
/// message being read. Drop it when the connection closes: the client
/// drops its side too, and streams never outlive a connection.
#[derive(Debug)]
pub struct Session {
    config: SessionConfig,
    reader: PacketReader,
    streams: Streams,
    splits: Splits,
    synchronous: bool,
    /// A trigger of this connection was accepted: the next pass runs
    /// every stream whatever its delay, so that the reply to the call made
    /// after the trigger (the ping) carries post-step values.
    refresh_streams: bool,
    /// The world as of the last results: state bits and simulation time.
    world: (u8, u64),
}

/// The work of one client message: the simx calls to run, all against the
/// same world state and in order, and what to make of their results.
#[derive(Debug)]
pub struct Pass {
    header: MessageHeader,
    now_ms: u64,
    items: Vec<Item>,
    calls: Vec<Call>,
    expected_results: usize,
    close: bool,
    refusals: Vec<String>,
}

/// One command of the reply.
#[derive(Debug)]
struct Item {
    word: i32,
    data: Vec<u8>,
    answer: ItemAnswer,
}

impl Item {
    fn key(&self) -> CommandKey {
        CommandKey {
            id: id_of_word(self.word),
            data: self.data.clone(),
        }
    }
}

#[derive(Debug)]
enum ItemAnswer {
    /// Answered by the session.
    Local { ok: bool },
    /// From `count` results starting at `first`.
    Native {
        first: usize,
        count: usize,
        shape: Shape,
    },
}

/// A reply ready for the socket.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Answer {
    /// Its packets, to be written with one write.
    pub bytes: Vec<u8>,
    /// Close the connection once `bytes` is written (the client sent
    /// `simxFinish`'s kill command).
    pub close: bool,
}

/// A complete command of a message (a whole block, or a finished split).
struct Incoming<'a> {
    key: CommandKey,
    word: i32,
    delay_or_split: u16,
    no_merge: bool,
    pure: Cow<'a, [u8]>,
}

impl Session {
    /// A session for a new connection.
    pub fn new(config: SessionConfig) -> Session {
        let reader = PacketReader::new(
            config.limits.max_message_len,
            config.limits.max_packet_payload,
        );
        Session {
            config,
            reader,
            streams: Streams::default(),
            splits: Splits::default(),
            synchronous: false,
            refresh_streams: false,
            world: (0, 0),
        }
    }

    /// Read bytes from the front of `input`; once they complete a message,
    /// its pass (with `input` advanced past it). `now_ms` is the
    /// listener's monotonic clock in ms (stream delays, header times).
    ///
    /// # Errors
    /// Bad framing or a message past the limits: close the connection.
    pub fn feed(&mut self, input: &mut &[u8], now_ms: u64) -> Result<Option<Pass>> {
        match self.reader.push(input)? {
            Some(message) => self.receive(&message, now_ms).map(Some),
            None => Ok(None),
        }
    }

    /// True when no byte of a partial message is held (the listener's
    /// "a message must arrive whole within T" timer runs otherwise).
    pub fn is_idle(&self) -> bool {
        self.reader.is_idle()
    }

    /// True while the connection is in stepping mode.
    pub fn is_synchronous(&self) -> bool {
        self.synchronous
    }

    /// How many streams the connection holds.
    pub fn stream_count(&self) -> usize {
        self.streams.len()
    }

    /// How many split transfers are in progress.
    pub fn split_count(&self) -> usize {
        self.splits.len()
    }

    /// The pass of one whole message (packet payloads joined).
    ///
    /// # Errors
    /// A malformed message: close the connection.
    pub fn receive(&mut self, message: &[u8], now_ms: u64) -> Result<Pass> {
        let limits = &self.config.limits;
        let decoded = decode_message(message, limits.max_commands_per_message)?;
        let mut pass = Pass {
            header: decoded.header,
            now_ms,
            items: Vec::new(),
            calls: Vec::new(),
            expected_results: 0,
            close: false,
            refusals: Vec::new(),
        };
        let (incoming, refused_chunks) = self.complete_commands(&decoded.commands);
        let superseded = superseded(&incoming);
        for (command, gone) in incoming.iter().zip(&superseded) {
            if !gone {
                self.handle(command, &mut pass);
            }
        }
        // One reply per key: a refused chunk or a stream whose key a
        // command of this message answered is not answered again.
        let mut answered: BTreeSet<CommandKey> = pass.items.iter().map(Item::key).collect();
        for (word, key, why) in refused_chunks {
            if !answered.contains(&key) {
                pass.refuse(word, key.data.clone(), why);
                answered.insert(key);
            }
        }
        self.run_streams(|k| answered.contains(k), &mut pass);
        pass.expected_results = pass.calls.len();
        Ok(pass)
    }

    /// The complete commands of a message: whole blocks as they are,
    /// chunks fed to their transfers; and the chunks refused, with why.
    fn complete_commands<'a>(
        &mut self,
        commands: &[CommandRef<'a>],
    ) -> (Vec<Incoming<'a>>, Vec<(i32, CommandKey, String)>) {
        let mut complete = Vec::with_capacity(commands.len());
        let mut refused = Vec::new();
        for c in commands {
            if !c.is_chunk() {
                complete.push(Incoming {
                    key: c.key(),
                    word: c.header.word,
                    delay_or_split: c.header.delay_or_split,
                    no_merge: c.no_merge(),
                    pure: Cow::Borrowed(c.pure),
                });
                continue;
            }
            match self.splits.feed(c, &self.config.limits) {
                Fed::Incomplete => {}
                Fed::Complete(whole) => complete.push(Incoming {
                    key: c.key(),
                    word: whole.word,
                    delay_or_split: whole.delay_or_split,
                    no_merge: whole.options & crate::command::OPTION_NO_MERGE != 0,
                    pure: Cow::Owned(whole.pure),
                }),
                Fed::Refused(why) => refused.push((c.header.word, c.key(), why)),
            }
        }
        (complete, refused)
    }

    /// Answer one complete command, or plan its calls.
    fn handle(&mut self, command: &Incoming<'_>, pass: &mut Pass) {
        let key = &command.key;
        let mode = OpMode::of_word(command.word);
        match mode {
            OpMode::Discontinue => {
                self.streams.remove(key);
                return pass.local(command.word, key.data.clone(), true);
            }
            OpMode::Buffer | OpMode::Remove | OpMode::Unknown(_) => {
                let why = format!("operation mode {mode:?} is never sent by a client");
                return pass.refuse(command.word, key.data.clone(), why);
            }
            _ => {}
        }
        let request = LegacyRequest::parse(key.id, &key.data, &command.pure);
        if !command.no_merge && !mode.is_streaming() {
            // A oneshot or blocking call with a stream's key replaces the stream.
            self.streams.remove(key);
        }
        // A streaming command always replaces the stream with its key, even
        // with "do not merge" (the reference would then keep both, and
        // answer one key twice in every reply).
        match plan(&request, self.config.program_version) {
            Planned::Answered => {
                pass.close |= request == LegacyRequest::Kill;
                pass.local(command.word, key.data.clone(), true);
            }
            Planned::Refused(why) => pass.refuse(command.word, key.data.clone(), why),
            Planned::Native { calls, shape } => {
                self.run_command(command, mode, request, calls, shape, pass)
            }
        }
    }

    fn run_command(
        &mut self,
        command: &Incoming<'_>,
        mode: OpMode,
        request: LegacyRequest,
        calls: Vec<Call>,
        shape: Shape,
        pass: &mut Pass,
    ) {
        let (key, limits) = (&command.key, &self.config.limits);
        if pass.calls.len() + calls.len() > limits.max_calls_per_pass {
            let why = format!(
                "a message may run at most {} simx calls",
                limits.max_calls_per_pass
            );
            return pass.refuse(command.word, key.data.clone(), why);
        }
        if mode.is_streaming() && may_stream(&request) {
            let stream = Stream::new(
                command.word,
                command.delay_or_split,
                request,
                pass.now_ms,
                key,
                command.pure.len(),
            );
            if let Err(why) = self.streams.insert(key.clone(), stream, limits) {
                return pass.refuse(command.word, key.data.clone(), why);
            }
        }
        pass.native(command.word, key.data.clone(), calls, shape);
    }

    /// Plan the streams due in this pass, except those `answered` names
    /// (a command of the message with that key answers for them).
    fn run_streams(&mut self, answered: impl Fn(&CommandKey) -> bool, pass: &mut Pass) {
        let everything = std::mem::take(&mut self.refresh_streams);
        let max_calls = self.config.limits.max_calls_per_pass;
        for key in self.streams.due(pass.now_ms, everything, answered) {
            let Some(stream) = self.streams.get(&key) else {
                continue;
            };
            let word = stream.word;
            let Planned::Native { calls, shape } =
                plan(&stream.request, self.config.program_version)
            else {
                continue; // only planned requests are stored
            };
            if pass.calls.len() + calls.len() > max_calls {
                break; // the rest wait for the next pass
            }
            self.streams.mark_run(&key, pass.now_ms);
            pass.native(word, key.data, calls, shape);
        }
    }

    /// The reply to `pass`, from the simx server's `reply` to
    /// [`Pass::take_request`] (`None` when there was no request).
    ///
    /// # Errors
    /// [`LegacyError::ResultCount`] when the reply does not hold one result
    /// per call (a listener bug: close the connection).
    pub fn answer(&mut self, pass: Pass, reply: Option<&Reply>) -> Result<Answer> {
        let results: &[CallResult] = match reply {
            Some(r) => {
                self.world = world_of(&r.header);
                &r.results
            }
            None => &[],
        };
        if results.len() != pass.expected_results {
            return Err(LegacyError::ResultCount {
                expected: pass.expected_results,
                got: results.len(),
            });
        }
        let mut message = Vec::new();
        self.reply_header(&pass).encode(&mut message);
        for item in &pass.items {
            self.encode_item(item, results, &mut message);
        }
        Ok(Answer {
            bytes: encode_packets(&message, self.config.packet_size)?,
            close: pass.close,
        })
    }

    fn reply_header(&self, pass: &Pass) -> MessageHeader {
        MessageHeader {
            crc: 0,
            version: SIMX_VERSION,
            message_id: pass.header.message_id,
            client_time: pass.header.client_time,
            server_time: pass.now_ms as u32 as i32,
            scene_id: self.config.scene_id,
            server_state: self.world.0,
        }
    }

    fn encode_item(&mut self, item: &Item, results: &[CallResult], out: &mut Vec<u8>) {
        let (ok, pure) = match item.answer {
            ItemAnswer::Local { ok } => (ok, Vec::new()),
            ItemAnswer::Native {
                first,
                count,
                shape,
            } => {
                let context = ShapeContext {
                    synchronous: self.synchronous,
                    server_state: self.world.0,
                };
                let (ok, pure) = shape_results(shape, &results[first..first + count], context);
                self.after(shape, ok);
                (ok, pure)
            }
        };
        let running = self.world.0 & 1 != 0;
        Block {
            word: item.word,
            data: &item.data,
            pure: &pure,
            delay_or_split: 0,
            sim_time: if running {
                i32::try_from(self.world.1).unwrap_or(i32::MAX)
            } else {
                0
            },
            status: if ok { 0 } else { STATUS_ERROR },
        }
        .encode(out);
    }

    /// What a successful stepping command changes in the session.
    fn after(&mut self, shape: Shape, ok: bool) {
        match shape {
            Shape::Synchronous(enable) if ok => self.synchronous = enable,
            Shape::Trigger if ok => self.refresh_streams = true,
            _ => {}
        }
    }
}

impl Pass {
    /// The simx calls to run, in order, against the same world state.
    pub fn calls(&self) -> &[Call] {
        &self.calls
    }

    /// The calls as a simx request with sequence number `seq` (every call
    /// [`WireMode::Once`]: the session keeps the streams itself), moved
    /// out of the pass; `None` when nothing needs the world.
    pub fn take_request(&mut self, seq: u64) -> Option<Request> {
        if self.calls.is_empty() {
            return None;
        }
        let commands = self
            .calls
            .drain(..)
            .map(|call| Command {
                call,
                mode: WireMode::Once,
            })
            .collect();
        Some(Request { seq, commands })
    }

    /// The id of the client message this pass answers.
    pub fn message_id(&self) -> i32 {
        self.header.message_id
    }

    /// True if the message held the kill command.
    pub fn closes(&self) -> bool {
        self.close
    }

    /// Why commands of this message were refused without reaching the
    /// world (for the listener's log).
    pub fn refusals(&self) -> &[String] {
        &self.refusals
    }

    fn local(&mut self, word: i32, data: Vec<u8>, ok: bool) {
        self.items.push(Item {
            word,
            data,
            answer: ItemAnswer::Local { ok },
        });
    }

    fn refuse(&mut self, word: i32, data: Vec<u8>, why: String) {
        self.refusals.push(why);
        self.local(word, data, false);
    }

    fn native(&mut self, word: i32, data: Vec<u8>, calls: Vec<Call>, shape: Shape) {
        let (first, count) = (self.calls.len(), calls.len());
        self.calls.extend(calls);
        self.items.push(Item {
            word,
            data,
            answer: ItemAnswer::Native {
                first,
                count,
                shape,
            },
        });
    }
}

/// The state bits and simulation time of a simx reply header.
fn world_of(header: &ReplyHeader) -> (u8, u64) {
    (header.server_state, header.sim_time_ms)
}

/// For each command, whether a later command of the same message with the
/// same key replaces it (the reference's input container keeps one
/// command per key unless the newer one says "do not merge").
fn superseded(commands: &[Incoming<'_>]) -> Vec<bool> {
    let mut later = BTreeSet::new();
    let mut gone = vec![false; commands.len()];
    for (i, c) in commands.iter().enumerate().rev() {
        gone[i] = later.contains(&c.key);
        if !c.no_merge {
            later.insert(&c.key);
        }
    }
    gone
}

/// Control commands run once even when sent in streaming mode.
fn may_stream(request: &LegacyRequest) -> bool {
    !matches!(
        request,
        LegacyRequest::Synchronous { .. }
            | LegacyRequest::SynchronousTrigger
            | LegacyRequest::Kill
            | LegacyRequest::Simulation(_)
    )
}

#[cfg(test)]
mod tests;
