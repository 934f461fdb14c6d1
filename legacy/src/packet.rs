//! Packet framing (both directions).
//!
//! A message travels as packets of at most `P` bytes, each a 6-byte header
//! (u16 marker 1, i16 payload length, i16 number of packets still to come)
//! and its payload (CoppeliaRobotics/remoteApi, extApi.c,
//! `_sendMessage_socketOrSharedMem` and `_receiveReplyMessage_socketOrSharedMem`).
//! The client sends `P` = 1300; it reads the length and counter as signed
//! 16-bit values and sizes its receive buffer from the *first* packet, so
//! a reply must never have a later packet longer than its first.

use crate::error::{LegacyError, Result};

/// Bytes of a packet header.
pub const PACKET_HEADER_LEN: usize = 6;
/// The packet size both reference sides use by default, header included.
pub const DEFAULT_PACKET_SIZE: usize = 1300;
/// Largest payload a packet can announce (the length is a signed i16).
pub const MAX_PACKET_PAYLOAD: usize = i16::MAX as usize;
/// Most packets one message can have (the counter is a signed i16).
const MAX_PACKETS: usize = i16::MAX as usize + 1;
/// The marker every packet starts with.
const MARKER: u16 = 1;

/// Reassembles messages from the bytes of a connection, however the reads
/// cut them. Holds at most one partial message, never more than
/// `max_message_len` bytes of it, and allocates only as bytes arrive.
#[derive(Debug, Clone)]
pub struct PacketReader {
    max_message_len: usize,
    max_payload: usize,
    header: [u8; PACKET_HEADER_LEN],
    header_len: usize,
    /// Payload bytes still due in the current packet.
    payload_left: usize,
    /// The counter the next packet must carry, once a message has started.
    next_counter: Option<i16>,
    /// Whether the packet being read is the message's last.
    last_packet: bool,
    message: Vec<u8>,
}

impl PacketReader {
    /// A reader refusing messages over `max_message_len` bytes and packets
    /// whose payload is over `max_payload` bytes (at most 32,767).
    pub fn new(max_message_len: usize, max_payload: usize) -> PacketReader {
        PacketReader {
            max_message_len,
            max_payload: max_payload.clamp(1, MAX_PACKET_PAYLOAD),
            header: [0; PACKET_HEADER_LEN],
            header_len: 0,
            payload_left: 0,
            next_counter: None,
            last_packet: false,
            message: Vec::new(),
        }
    }

    /// True when no byte of a message is buffered: a listener's "a message
    /// must arrive whole within T of its first byte" timer runs only while
    /// this is false.
    pub fn is_idle(&self) -> bool {
        self.header_len == 0 && self.next_counter.is_none()
    }

    /// Bytes of the partial message held (its payload so far).
    pub fn buffered(&self) -> usize {
        self.message.len()
    }

    /// Consume bytes from the front of `input` until a message is complete
    /// (returned, with `input` advanced past it) or `input` is used up
    /// (`None`). Call again with the rest of `input` for a next message.
    ///
    /// # Errors
    /// A bad marker, length or counter, or a message past the limit.
    pub fn push(&mut self, input: &mut &[u8]) -> Result<Option<Vec<u8>>> {
        while !input.is_empty() {
            if self.payload_left == 0 {
                self.take_header_bytes(input)?;
                continue;
            }
            let n = self.payload_left.min(input.len());
            self.message.extend_from_slice(&input[..n]);
            *input = &input[n..];
            self.payload_left -= n;
            if self.payload_left == 0 && self.last_packet {
                self.next_counter = None;
                return Ok(Some(std::mem::take(&mut self.message)));
            }
        }
        Ok(None)
    }

    fn take_header_bytes(&mut self, input: &mut &[u8]) -> Result<()> {
        let n = (PACKET_HEADER_LEN - self.header_len).min(input.len());
        self.header[self.header_len..self.header_len + n].copy_from_slice(&input[..n]);
        self.header_len += n;
        *input = &input[n..];
        if self.header_len == PACKET_HEADER_LEN {
            self.header_len = 0;
            self.start_packet()?;
        }
        Ok(())
    }

    fn start_packet(&mut self) -> Result<()> {
        let h = &self.header;
        let marker = u16::from_le_bytes([h[0], h[1]]);
        let len = i16::from_le_bytes([h[2], h[3]]);
        let left = i16::from_le_bytes([h[4], h[5]]);
        if marker != MARKER {
            return Err(LegacyError::BadMarker { found: marker });
        }
        if len <= 0 || len as usize > self.max_payload {
            return Err(LegacyError::BadPacketLength {
                len: len.into(),
                max: self.max_payload,
            });
        }
        let expected = self.next_counter.unwrap_or(left);
        if left < 0 || left != expected {
            return Err(LegacyError::BadPacketCounter {
                found: left.into(),
                expected: if self.next_counter.is_some() {
                    expected.into()
                } else {
                    -1
                },
            });
        }
        // Each later packet holds at least one byte: refuse a message that
        // cannot fit before reading any more of it.
        let at_least = self.message.len() + len as usize + left as usize;
        if at_least > self.max_message_len {
            return Err(LegacyError::MessageTooLong {
                len: at_least,
                max: self.max_message_len,
            });
        }
        self.payload_left = len as usize;
        self.last_packet = left == 0;
        self.next_counter = Some(left - 1);
        Ok(())
    }
}

/// Cut `message` into packets of at most `packet_size` bytes (header
/// included; clamped to 7..=32,773), greedily: full packets first, the
/// short remainder last, as both reference sides do. A message that would
/// need more than 32,768 packets at that size gets larger packets.
///
/// # Errors
/// [`LegacyError::ReplyTooLong`] for a message that does not fit 32,768
/// packets of the largest size (about 1 GiB); an empty message, which no
/// side ever sends.
pub fn encode_packets(message: &[u8], packet_size: usize) -> Result<Vec<u8>> {
    let mut payload = packet_size
        .saturating_sub(PACKET_HEADER_LEN)
        .clamp(1, MAX_PACKET_PAYLOAD);
    if message.is_empty() || message.len() > MAX_PACKETS * MAX_PACKET_PAYLOAD {
        return Err(LegacyError::ReplyTooLong { len: message.len() });
    }
    if message.len().div_ceil(payload) > MAX_PACKETS {
        payload = message.len().div_ceil(MAX_PACKETS);
    }
    let count = message.len().div_ceil(payload);
    let mut out = Vec::with_capacity(message.len() + count * PACKET_HEADER_LEN);
    for (i, chunk) in message.chunks(payload).enumerate() {
        // Both fit in an i16: chunk.len() <= payload <= 32,767, count <= 32,768.
        let left = (count - 1 - i) as i16;
        out.extend_from_slice(&MARKER.to_le_bytes());
        out.extend_from_slice(&(chunk.len() as i16).to_le_bytes());
        out.extend_from_slice(&left.to_le_bytes());
        out.extend_from_slice(chunk);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reader() -> PacketReader {
        PacketReader::new(1 << 20, MAX_PACKET_PAYLOAD)
    }

    fn packet(marker: u16, len: i16, left: i16, payload: &[u8]) -> Vec<u8> {
        let mut p = Vec::new();
        p.extend_from_slice(&marker.to_le_bytes());
        p.extend_from_slice(&len.to_le_bytes());
        p.extend_from_slice(&left.to_le_bytes());
        p.extend_from_slice(payload);
        p
    }

    #[test]
    fn a_message_is_cut_greedily_with_the_first_packet_the_largest() {
        let message: Vec<u8> = (0..=255).cycle().take(3000).collect();
        let bytes = encode_packets(&message, DEFAULT_PACKET_SIZE).unwrap();
        // 1294 + 1294 + 412 payload bytes, counters 2, 1, 0.
        assert_eq!(bytes.len(), 3000 + 3 * 6);
        assert_eq!(&bytes[..6], &packet(1, 1294, 2, &[])[..]);
        assert_eq!(&bytes[1300..1306], &packet(1, 1294, 1, &[])[..]);
        assert_eq!(&bytes[2600..2606], &packet(1, 412, 0, &[])[..]);
        let mut input = &bytes[..];
        assert_eq!(reader().push(&mut input).unwrap(), Some(message));
        assert!(input.is_empty());
    }

    #[test]
    fn bytes_arriving_one_at_a_time_give_the_same_message() {
        let message = vec![7u8; 2000];
        let bytes = encode_packets(&message, 300).unwrap();
        let mut r = reader();
        let mut got = None;
        for b in &bytes {
            let mut one = std::slice::from_ref(b);
            if let Some(m) = r.push(&mut one).unwrap() {
                got = Some(m);
            }
            assert!(got.is_some() || !r.is_idle());
        }
        assert_eq!(got, Some(message));
        assert!(r.is_idle());
    }

    #[test]
    fn two_messages_in_one_read_come_out_one_at_a_time() {
        let mut bytes = encode_packets(b"first message....", 1300).unwrap();
        bytes.extend(encode_packets(b"second", 1300).unwrap());
        let mut r = reader();
        let mut input = &bytes[..];
        assert_eq!(
            r.push(&mut input).unwrap().as_deref(),
            Some(&b"first message...."[..])
        );
        assert_eq!(r.push(&mut input).unwrap().as_deref(), Some(&b"second"[..]));
        assert!(input.is_empty());
    }

    #[test]
    fn a_huge_message_gets_larger_packets_rather_than_a_wrapped_counter() {
        let message = vec![0u8; MAX_PACKETS * 10 + 1];
        let bytes = encode_packets(&message, 16).unwrap();
        let first_len = i16::from_le_bytes([bytes[2], bytes[3]]);
        let first_left = i16::from_le_bytes([bytes[4], bytes[5]]);
        assert_eq!(first_len, 11);
        assert!(first_left >= 0);
        let mut input = &bytes[..];
        let mut r = PacketReader::new(usize::MAX, MAX_PACKET_PAYLOAD);
        assert_eq!(
            r.push(&mut input).unwrap().map(|m| m.len()),
            Some(message.len())
        );
    }

    #[test]
    fn bad_headers_are_refused_by_name() {
        type Check = fn(&LegacyError) -> bool;
        let cases: [(Vec<u8>, Check); 5] = [
            (packet(0x0100, 4, 0, b"abcd"), |e| {
                matches!(e, LegacyError::BadMarker { found: 0x0100 })
            }),
            (packet(1, 0, 0, b""), |e| {
                matches!(e, LegacyError::BadPacketLength { len: 0, .. })
            }),
            // 0x8000 as an i16: past 32,767.
            (packet(1, i16::MIN, 0, b""), |e| {
                matches!(e, LegacyError::BadPacketLength { len: -32768, .. })
            }),
            (packet(1, 4, -1, b"abcd"), |e| {
                matches!(e, LegacyError::BadPacketCounter { found: -1, .. })
            }),
            (
                [packet(1, 1, 2, b"a"), packet(1, 1, 0, b"b")].concat(),
                |e| {
                    matches!(
                        e,
                        LegacyError::BadPacketCounter {
                            found: 0,
                            expected: 1
                        }
                    )
                },
            ),
        ];
        for (bytes, expected) in cases {
            let mut input = &bytes[..];
            let err = reader().push(&mut input).unwrap_err();
            assert!(expected(&err), "{err:?}");
        }
    }

    #[test]
    fn a_message_past_the_limit_is_refused_from_its_first_header() {
        let mut r = PacketReader::new(100, 1294);
        // 50 bytes now and 60 more packets announced: at least 110 bytes.
        let first = packet(1, 50, 60, &[0; 50]);
        let mut input = &first[..6];
        let err = r.push(&mut input).unwrap_err();
        assert_eq!(err, LegacyError::MessageTooLong { len: 110, max: 100 });
        let long = packet(1, 1295, 0, &[]);
        let mut input = &long[..];
        let err = PacketReader::new(1 << 20, 1294)
            .push(&mut input)
            .unwrap_err();
        assert!(matches!(
            err,
            LegacyError::BadPacketLength { len: 1295, .. }
        ));
    }
}
