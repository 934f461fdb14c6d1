//! The 18-byte message header (CoppeliaRobotics/include, simConst-old.h,
//! `simx_headeroffset_*`; filled by extApi.c `_communicationThread` on the
//! client and by simExtRemoteApi's simxContainer.cpp on the server).

use crate::error::{LegacyError, Result};

/// Bytes of a message header.
pub const MESSAGE_HEADER_LEN: usize = 18;
/// The protocol version both sides write (`SIMX_VERSION`; neither checks it).
pub const SIMX_VERSION: u8 = 11;

/// A message header. The client leaves `server_time`, `scene_id` and
/// `server_state` uninitialised, and neither side checks `crc`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MessageHeader {
    /// CRC-16 field, written as 0 by both sides and never checked.
    pub crc: u16,
    /// Protocol version of the sender.
    pub version: u8,
    /// Client → server: 0, 1, 2, … for every message. Server → client: the
    /// id of the client message whose commands this reply answers (−1: no
    /// fresh results).
    pub message_id: i32,
    /// The client's time in ms (26 bits, wrapping); echoed by the server.
    pub client_time: i32,
    /// The server's time in ms when the commands ran.
    pub server_time: i32,
    /// A scene id (the reference writes the scene's unique id, truncated).
    pub scene_id: u16,
    /// Server state bits: 0 = not stopped, 1 = paused, 2 = real-time mode,
    /// 3–5 = edit mode.
    pub server_state: u8,
}

impl MessageHeader {
    /// Read the header at the start of `message`.
    ///
    /// # Errors
    /// [`LegacyError::MessageTooShort`] below 18 bytes.
    pub fn decode(message: &[u8]) -> Result<MessageHeader> {
        let Some(h) = message.get(..MESSAGE_HEADER_LEN) else {
            return Err(LegacyError::MessageTooShort { len: message.len() });
        };
        Ok(MessageHeader {
            crc: u16::from_le_bytes([h[0], h[1]]),
            version: h[2],
            message_id: i32_at(h, 3),
            client_time: i32_at(h, 7),
            server_time: i32_at(h, 11),
            scene_id: u16::from_le_bytes([h[15], h[16]]),
            server_state: h[17],
        })
    }

    /// Append the 18 header bytes to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.crc.to_le_bytes());
        out.push(self.version);
        out.extend_from_slice(&self.message_id.to_le_bytes());
        out.extend_from_slice(&self.client_time.to_le_bytes());
        out.extend_from_slice(&self.server_time.to_le_bytes());
        out.extend_from_slice(&self.scene_id.to_le_bytes());
        out.push(self.server_state);
    }
}

/// The little-endian i32 at `at` in `bytes`, which must hold it.
pub(crate) fn i32_at(bytes: &[u8], at: usize) -> i32 {
    i32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The header of `simxGetObjectHandle(id, "youBot", blocking)` sent as
    /// message 0 by the official prebuilt Linux client
    /// (CoppeliaRobotics/remoteApiBindings, lib/lib/Ubuntu20_04/remoteApi.so).
    const CAPTURED: [u8; 18] = [
        0x00, 0x00, 0x0b, 0x00, 0x00, 0x00, 0x00, 0xa4, 0x6d, 0x84, 0x03, 0x00, 0x00, 0x00, 0x00,
        0x00, 0x00, 0x00,
    ];

    #[test]
    fn the_captured_header_decodes_and_encodes_back() {
        let h = MessageHeader::decode(&CAPTURED).unwrap();
        assert_eq!(h.version, SIMX_VERSION);
        assert_eq!(h.message_id, 0);
        assert_eq!(h.client_time, 0x0384_6da4);
        let mut out = Vec::new();
        h.encode(&mut out);
        assert_eq!(out, CAPTURED);
    }

    #[test]
    fn a_short_message_is_refused() {
        assert_eq!(
            MessageHeader::decode(&CAPTURED[..17]),
            Err(LegacyError::MessageTooShort { len: 17 })
        );
    }
}
