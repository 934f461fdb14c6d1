//! The client's side of the wire, for tests, benches and tools that play
//! a legacy client without the C library: message ids, headers and
//! packets out, replies reassembled and decoded in. Pure, like the rest
//! of the crate: the caller owns the socket.
//!
//! What the C client does that this does not: it keeps an inbox of
//! replies per command key for buffer reads, resends streaming commands
//! only once, and merges same-key commands (extApi.c
//! `_communicationThread`, `_setLastFetchedCmd`). A caller here sends
//! exactly the commands it lists and reads exactly what each reply holds.
//!
//! ```
//! use simx_legacy::client::{string_data, ClientCodec, ClientCommand};
//! use simx_legacy::{ids, OpMode};
//!
//! let mut codec = ClientCodec::default();
//! let name = string_data("youBot");
//! let bytes = codec.encode(&[ClientCommand::new(
//!     ids::GET_OBJECT_HANDLE,
//!     OpMode::Blocking,
//!     &name,
//!     &[],
//! )]);
//! assert_eq!(codec.next_message_id(), 1);
//! # let _ = bytes; // written to the socket; replies go to `codec.feed`
//! ```

use crate::command::{decode_message, Block, STATUS_ERROR};
use crate::error::Result;
use crate::header::{i32_at, MessageHeader, SIMX_VERSION};
use crate::opmode::{word, OpMode};
use crate::packet::{encode_packets, PacketReader, DEFAULT_PACKET_SIZE, MAX_PACKET_PAYLOAD};

/// One command of a client message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClientCommand<'a> {
    /// Command id (`simx_cmd_*`, [`crate::ids`]).
    pub id: u16,
    /// Operation mode.
    pub mode: OpMode,
    /// Command data: what the id implies ([`crate::data_class`]).
    pub data: &'a [u8],
    /// Pure data.
    pub pure: &'a [u8],
    /// Streaming: least re-execution interval, ms; split: chunk size.
    pub delay_or_split: u16,
}

impl<'a> ClientCommand<'a> {
    /// A command with no delay or split size.
    pub fn new(id: u16, mode: OpMode, data: &'a [u8], pure: &'a [u8]) -> ClientCommand<'a> {
        ClientCommand {
            id,
            mode,
            data,
            pure,
            delay_or_split: 0,
        }
    }
}

/// One command of a server reply, owned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReplyCommand {
    /// Command id.
    pub id: u16,
    /// Its command data (the key the client files the reply under).
    pub data: Vec<u8>,
    /// False when the server set [`STATUS_ERROR`] (the client returns 8).
    pub ok: bool,
    /// Its pure data.
    pub pure: Vec<u8>,
    /// Simulation time when the command ran, ms.
    pub sim_time: i32,
}

impl ReplyCommand {
    /// The little-endian i32 at byte `at` of the pure data, if it is there.
    pub fn i32_at(&self, at: usize) -> Option<i32> {
        (self.pure.len() >= at + 4).then(|| i32_at(&self.pure, at))
    }

    /// The `N` little-endian f32s from byte `at` of the pure data, if there.
    pub fn f32s<const N: usize>(&self, at: usize) -> Option<[f32; N]> {
        (self.pure.len() >= at + 4 * N)
            .then(|| std::array::from_fn(|i| f32::from_bits(i32_at(&self.pure, at + 4 * i) as u32)))
    }
}

/// A decoded server reply.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClientReply {
    /// Its message header (`message_id`: the client message it answers).
    pub header: MessageHeader,
    /// Its commands, in order.
    pub commands: Vec<ReplyCommand>,
}

impl ClientReply {
    /// The first reply command with id `id`.
    pub fn find(&self, id: u16) -> Option<&ReplyCommand> {
        self.commands.iter().find(|c| c.id == id)
    }
}

/// A client connection's codec state: the next message id, the packet
/// size it sends, and the reply being reassembled.
#[derive(Debug, Clone)]
pub struct ClientCodec {
    next_id: i32,
    packet_size: usize,
    reader: PacketReader,
    max_commands: usize,
}

impl Default for ClientCodec {
    /// Packets of 1,300 bytes (the C client's), replies of up to 64 MiB.
    fn default() -> ClientCodec {
        ClientCodec::new(DEFAULT_PACKET_SIZE, 64 << 20)
    }
}

impl ClientCodec {
    /// A codec sending packets of `packet_size` bytes (header included)
    /// and accepting replies of at most `max_reply_len` bytes.
    pub fn new(packet_size: usize, max_reply_len: usize) -> ClientCodec {
        ClientCodec {
            next_id: 0,
            packet_size,
            reader: PacketReader::new(max_reply_len, MAX_PACKET_PAYLOAD),
            max_commands: usize::MAX,
        }
    }

    /// The id the next encoded message will carry (0, 1, 2, … as the C
    /// client numbers them).
    pub fn next_message_id(&self) -> i32 {
        self.next_id
    }

    /// The packets of the next message, holding `commands` (none: the
    /// header-only message the client's thread sends when idle).
    ///
    /// # Panics
    /// For a message over about 1 GiB, which no server accepts.
    pub fn encode(&mut self, commands: &[ClientCommand<'_>]) -> Vec<u8> {
        let mut m = Vec::new();
        MessageHeader {
            version: SIMX_VERSION,
            message_id: self.next_id,
            ..MessageHeader::default()
        }
        .encode(&mut m);
        self.next_id = self.next_id.wrapping_add(1);
        for c in commands {
            Block {
                word: word(c.id, c.mode),
                data: c.data,
                pure: c.pure,
                delay_or_split: c.delay_or_split,
                sim_time: 0,
                status: 0,
            }
            .encode(&mut m);
        }
        encode_packets(&m, self.packet_size).expect("a message under 1 GiB")
    }

    /// Read reply bytes from the front of `input`; once they complete a
    /// reply, it (with `input` advanced past it).
    ///
    /// # Errors
    /// Bad framing, or a reply that does not decode.
    pub fn feed(&mut self, input: &mut &[u8]) -> Result<Option<ClientReply>> {
        let Some(message) = self.reader.push(input)? else {
            return Ok(None);
        };
        let decoded = decode_message(&message, self.max_commands)?;
        let commands = decoded
            .commands
            .iter()
            .map(|c| ReplyCommand {
                id: c.id(),
                data: c.data.to_vec(),
                ok: c.header.status & STATUS_ERROR == 0,
                pure: c.pure.to_vec(),
                sim_time: c.header.sim_time,
            })
            .collect();
        Ok(Some(ClientReply {
            header: decoded.header,
            commands,
        }))
    }
}

/// Command data of a string command: `text` and its NUL.
pub fn string_data(text: &str) -> Vec<u8> {
    [text.as_bytes(), &[0]].concat()
}

/// Command data of a one-int command.
pub fn int_data(a: i32) -> [u8; 4] {
    a.to_le_bytes()
}

/// Command data of a two-int command (an object and a frame, say).
pub fn two_int_data(a: i32, b: i32) -> [u8; 8] {
    let mut d = [0; 8];
    d[..4].copy_from_slice(&a.to_le_bytes());
    d[4..].copy_from_slice(&b.to_le_bytes());
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::GET_OBJECT_HANDLE;
    use crate::test_bytes::{hex, GET_HANDLE_YOUBOT};

    #[test]
    fn the_first_message_is_the_c_clients_bytes_but_its_uninitialised_ones() {
        let mut codec = ClientCodec::default();
        let name = string_data("youBot");
        let packets = codec.encode(&[ClientCommand::new(
            GET_OBJECT_HANDLE,
            OpMode::Blocking,
            &name,
            &[],
        )]);
        let captured = hex(GET_HANDLE_YOUBOT);
        let message = &packets[6..];
        assert_eq!(packets[..6], [1, 0, 51, 0, 0, 0]);
        assert_eq!(message.len(), captured.len());
        // The header's client time and the client's uninitialised bytes
        // (sim_time, reserved) are the only differences.
        let differ: Vec<usize> = (0..message.len())
            .filter(|&i| message[i] != captured[i])
            .collect();
        assert!(
            differ
                .iter()
                .all(|&i| (7..11).contains(&i) || (38..42).contains(&i) || i == 43),
            "{differ:?}"
        );
        assert_eq!(codec.next_message_id(), 1);
    }

    #[test]
    fn a_reply_is_decoded_into_owned_commands_with_their_status() {
        let mut reply = Vec::new();
        MessageHeader {
            message_id: 4,
            ..MessageHeader::default()
        }
        .encode(&mut reply);
        let pure = [7i32.to_le_bytes(), 1.5f32.to_le_bytes()].concat();
        let data = string_data("x");
        for status in [0, STATUS_ERROR] {
            Block {
                word: word(GET_OBJECT_HANDLE, OpMode::Blocking),
                data: &data,
                pure: &pure,
                delay_or_split: 0,
                sim_time: 150,
                status,
            }
            .encode(&mut reply);
        }
        let bytes = encode_packets(&reply, 20).unwrap();
        let mut codec = ClientCodec::default();
        let (first, second) = bytes.split_at(11);
        let mut input = first;
        assert_eq!(codec.feed(&mut input).unwrap(), None);
        let mut input = second;
        let r = codec.feed(&mut input).unwrap().unwrap();
        assert!(input.is_empty());
        assert_eq!(r.header.message_id, 4);
        assert_eq!(r.commands.len(), 2);
        assert!(r.commands[0].ok && !r.commands[1].ok);
        let c = r.find(GET_OBJECT_HANDLE).unwrap();
        assert_eq!(
            (c.i32_at(0), c.f32s::<1>(4), c.sim_time),
            (Some(7), Some([1.5]), 150)
        );
        assert_eq!(c.f32s::<2>(4), None);
    }
}
