//! Command blocks: the 26-byte command header, the command data implied by
//! the command id, and the pure data (CoppeliaRobotics/include,
//! simConst-old.h, `simx_cmdheaderoffset_*`; extApi.c `_getCmdDataSize`;
//! simExtRemoteApi simxCmd.cpp, the `CSimxCmd` constructor).

use crate::error::{LegacyError, Result};
use crate::header::{i32_at, MessageHeader, MESSAGE_HEADER_LEN};
use crate::opmode::{id_of_word, OpMode};

/// Bytes of a command header.
pub const COMMAND_HEADER_LEN: usize = 26;
/// Client → server status bit: do not merge with a same-key command
/// (`simxCallScriptFunction` and `simxAppendStringSignal` set it).
pub const OPTION_NO_MERGE: u8 = 1;
/// Server → client status bit: the command failed on the server; the
/// client then returns `simx_return_remote_error_flag` (8).
pub const STATUS_ERROR: u8 = 1;

/// A command header. Client-side fields the client leaves uninitialised
/// (`sim_time`, `reserved`) are kept as read and otherwise ignored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CommandHeader {
    /// Bytes of this block, header included.
    pub mem_size: i32,
    /// Bytes of the whole command; more than `mem_size` only for a chunk.
    pub full_mem_size: i32,
    /// Length of the command data (both sides compute it from the id instead).
    pub pdata_offset0: u16,
    /// Offset of this chunk within the pure data (0 unless split).
    pub pdata_offset1: i32,
    /// Command id plus operation mode.
    pub word: i32,
    /// Streaming: least re-execution interval, ms. Split: largest chunk,
    /// bytes. Otherwise 0.
    pub delay_or_split: u16,
    /// Server → client: simulation time when the command ran, ms.
    pub sim_time: i32,
    /// Client → server: options ([`OPTION_NO_MERGE`]). Server → client:
    /// status ([`STATUS_ERROR`]).
    pub status: u8,
    /// Unused.
    pub reserved: u8,
}

impl CommandHeader {
    /// Read a header from the first 26 bytes of `b`, which must hold them.
    fn read(b: &[u8]) -> CommandHeader {
        CommandHeader {
            mem_size: i32_at(b, 0),
            full_mem_size: i32_at(b, 4),
            pdata_offset0: u16::from_le_bytes([b[8], b[9]]),
            pdata_offset1: i32_at(b, 10),
            word: i32_at(b, 14),
            delay_or_split: u16::from_le_bytes([b[18], b[19]]),
            sim_time: i32_at(b, 20),
            status: b[24],
            reserved: b[25],
        }
    }

    /// Append the 26 header bytes to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.mem_size.to_le_bytes());
        out.extend_from_slice(&self.full_mem_size.to_le_bytes());
        out.extend_from_slice(&self.pdata_offset0.to_le_bytes());
        out.extend_from_slice(&self.pdata_offset1.to_le_bytes());
        out.extend_from_slice(&self.word.to_le_bytes());
        out.extend_from_slice(&self.delay_or_split.to_le_bytes());
        out.extend_from_slice(&self.sim_time.to_le_bytes());
        out.push(self.status);
        out.push(self.reserved);
    }
}

/// What a command's command data holds, by id range. The range bounds are
/// exclusive: 0x1000, 0x2000, 0x3000 and 0x3400 are no command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataClass {
    /// 0x0000–0x1000: none.
    Null,
    /// 0x1000–0x2000: one i32.
    OneInt,
    /// 0x2000–0x3000: two i32.
    TwoInts,
    /// 0x3000–0x3400: a NUL-terminated string.
    OneString,
    /// 0x3400–0x3500: an i32 and two NUL-terminated strings.
    IntTwoStrings,
    /// A bound, or past 0x3500: none (as the reference parses it).
    Unknown,
}

/// The command-data class of command `id`.
pub fn data_class(id: u16) -> DataClass {
    match id {
        0x0001..=0x0FFF => DataClass::Null,
        0x1001..=0x1FFF => DataClass::OneInt,
        0x2001..=0x2FFF => DataClass::TwoInts,
        0x3001..=0x33FF => DataClass::OneString,
        0x3401..=0x34FF => DataClass::IntTwoStrings,
        _ => DataClass::Unknown,
    }
}

/// Length of the command data of command `id` at the front of `body` (the
/// block after its header).
fn command_data_len(id: u16, body: &[u8], offset: usize) -> Result<usize> {
    let short = |need: usize| LegacyError::BadCommand {
        offset,
        why: format!(
            "command {id:#06x} needs {need} bytes of command data, the block has {}",
            body.len()
        ),
    };
    let nul_after = |from: usize| {
        body.get(from..)
            .and_then(|rest| rest.iter().position(|&b| b == 0))
            .map(|i| from + i + 1)
            .ok_or(LegacyError::UnterminatedString { id, offset })
    };
    match data_class(id) {
        DataClass::Null | DataClass::Unknown => Ok(0),
        DataClass::OneInt if body.len() >= 4 => Ok(4),
        DataClass::OneInt => Err(short(4)),
        DataClass::TwoInts if body.len() >= 8 => Ok(8),
        DataClass::TwoInts => Err(short(8)),
        DataClass::OneString => nul_after(0),
        DataClass::IntTwoStrings if body.len() < 4 => Err(short(4)),
        DataClass::IntTwoStrings => nul_after(4).and_then(nul_after),
    }
}

/// What decides which stored command a new one replaces, in the client's
/// inbox and in the server's streams: the command id and the exact
/// command-data bytes (terminating NULs included). Operation mode and pure
/// data are not part of it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CommandKey {
    /// Command id.
    pub id: u16,
    /// Command data.
    pub data: Vec<u8>,
}

/// One command block of a received message, borrowing from it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandRef<'a> {
    /// Its header.
    pub header: CommandHeader,
    /// Command data (implied by the id).
    pub data: &'a [u8],
    /// Pure data of this block (for a chunk, only this chunk's part).
    pub pure: &'a [u8],
    /// Offset of the block in its message.
    pub offset: usize,
}

impl CommandRef<'_> {
    /// The command id.
    pub fn id(&self) -> u16 {
        id_of_word(self.header.word)
    }

    /// The operation mode.
    pub fn mode(&self) -> OpMode {
        OpMode::of_word(self.header.word)
    }

    /// True for one chunk of a split command (`mem_size < full_mem_size`).
    pub fn is_chunk(&self) -> bool {
        self.header.mem_size != self.header.full_mem_size
    }

    /// True if the client asked that this command replace no other.
    pub fn no_merge(&self) -> bool {
        self.header.status & OPTION_NO_MERGE != 0
    }

    /// Its key.
    pub fn key(&self) -> CommandKey {
        CommandKey {
            id: self.id(),
            data: self.data.to_vec(),
        }
    }

    /// Bytes of pure data of the whole command (for a chunk, all chunks).
    pub fn full_pure_len(&self) -> usize {
        // decode_message checked full_mem_size >= 26 + data.len().
        self.header.full_mem_size as usize - COMMAND_HEADER_LEN - self.data.len()
    }
}

/// A decoded message: its header and its command blocks, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message<'a> {
    /// The header.
    pub header: MessageHeader,
    /// The command blocks.
    pub commands: Vec<CommandRef<'a>>,
}

/// Decode a whole message (the concatenated packet payloads).
///
/// # Errors
/// A message shorter than its header; a block that runs past the end or
/// gives an impossible size; command data without its NUL; more than
/// `max_commands` blocks.
pub fn decode_message(bytes: &[u8], max_commands: usize) -> Result<Message<'_>> {
    let header = MessageHeader::decode(bytes)?;
    let mut commands = Vec::new();
    let mut offset = MESSAGE_HEADER_LEN;
    while offset < bytes.len() {
        if commands.len() == max_commands {
            return Err(LegacyError::TooManyCommands { max: max_commands });
        }
        let command = decode_block(&bytes[offset..], offset)?;
        offset += command.header.mem_size as usize;
        commands.push(command);
    }
    Ok(Message { header, commands })
}

/// Decode the command block at the front of `rest`, `offset` bytes into
/// its message.
fn decode_block(rest: &[u8], offset: usize) -> Result<CommandRef<'_>> {
    let bad = |why: String| LegacyError::BadCommand { offset, why };
    if rest.len() < COMMAND_HEADER_LEN {
        return Err(bad(format!(
            "{} bytes left, a command header needs {COMMAND_HEADER_LEN}",
            rest.len()
        )));
    }
    let header = CommandHeader::read(rest);
    let mem = usize::try_from(header.mem_size).unwrap_or(0);
    if mem < COMMAND_HEADER_LEN || mem > rest.len() {
        return Err(bad(format!(
            "mem_size {} is outside {COMMAND_HEADER_LEN}..={}",
            header.mem_size,
            rest.len()
        )));
    }
    let body = &rest[COMMAND_HEADER_LEN..mem];
    let id = id_of_word(header.word);
    let data_len = command_data_len(id, body, offset)?;
    let command = CommandRef {
        header,
        data: &body[..data_len],
        pure: &body[data_len..],
        offset,
    };
    check_chunk(&command).map_err(bad)?;
    Ok(command)
}

/// A chunk's full size and offset must leave its part inside the whole.
fn check_chunk(c: &CommandRef<'_>) -> std::result::Result<(), String> {
    let h = &c.header;
    if h.full_mem_size < h.mem_size {
        return Err(format!(
            "full_mem_size {} is below mem_size {}",
            h.full_mem_size, h.mem_size
        ));
    }
    if !c.is_chunk() {
        return Ok(());
    }
    let full_pure = i64::from(h.full_mem_size) - (COMMAND_HEADER_LEN + c.data.len()) as i64;
    let end = i64::from(h.pdata_offset1) + c.pure.len() as i64;
    if h.pdata_offset1 < 0 || end > full_pure {
        return Err(format!(
            "chunk of {} bytes at {} does not fit the {full_pure} bytes of its command",
            c.pure.len(),
            h.pdata_offset1
        ));
    }
    Ok(())
}

/// A command block to encode: a whole command, or (with
/// [`encode_chunk`]) a part of one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block<'a> {
    /// Command id plus operation mode.
    pub word: i32,
    /// Command data.
    pub data: &'a [u8],
    /// Pure data of the whole command.
    pub pure: &'a [u8],
    /// `delay_or_split` (0 in replies).
    pub delay_or_split: u16,
    /// `sim_time` (the execution time in replies; ignored in requests).
    pub sim_time: i32,
    /// Options (requests) or status (replies).
    pub status: u8,
}

impl Block<'_> {
    /// Append this whole command to `out`.
    ///
    /// # Panics
    /// If the block is over 2 GiB, which no message can hold.
    pub fn encode(&self, out: &mut Vec<u8>) {
        self.encode_part(out, 0, self.pure.len());
    }

    fn encode_part(&self, out: &mut Vec<u8>, at: usize, len: usize) {
        let fixed = COMMAND_HEADER_LEN + self.data.len();
        let size = |pure: usize| i32::try_from(fixed + pure).expect("a command block under 2 GiB");
        let header = CommandHeader {
            mem_size: size(len),
            full_mem_size: size(self.pure.len()),
            pdata_offset0: u16::try_from(self.data.len()).unwrap_or(u16::MAX),
            pdata_offset1: i32::try_from(at).expect("a chunk offset under 2 GiB"),
            word: self.word,
            delay_or_split: self.delay_or_split,
            sim_time: self.sim_time,
            status: self.status,
            reserved: 0,
        };
        header.encode(out);
        out.extend_from_slice(self.data);
        out.extend_from_slice(&self.pure[at..at + len]);
    }
}

/// Append chunk number `index` of `block`, cut in chunks of `chunk_len`
/// pure bytes (at least 1), to `out`; false (nothing appended) past the
/// last chunk. A command whose pure data fits one chunk is one whole block.
pub fn encode_chunk(block: &Block<'_>, chunk_len: usize, index: usize, out: &mut Vec<u8>) -> bool {
    let chunk_len = chunk_len.max(1);
    let at = index.saturating_mul(chunk_len);
    if at >= block.pure.len() {
        if index == 0 {
            block.encode(out);
            return true;
        }
        return false;
    }
    let len = chunk_len.min(block.pure.len() - at);
    block.encode_part(out, at, len);
    true
}

#[cfg(test)]
mod tests;
