//! ZMTP frame headers (rfc.zeromq.org 23/ZMTP, "Framing"): a flags octet
//! (bit 0 MORE, bit 1 LONG, bit 2 COMMAND, the rest zero), then the body
//! size in one octet, or in eight octets in network order when LONG is set.

use crate::error::{Error, Result};

/// More frames of the same message follow.
pub const FLAG_MORE: u8 = 0x01;
/// The size field is eight octets.
pub const FLAG_LONG: u8 = 0x02;
/// The frame is a command, not a message frame.
pub const FLAG_COMMAND: u8 = 0x04;

/// A parsed frame header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameHeader {
    /// More frames of this message follow.
    pub more: bool,
    /// A command frame.
    pub command: bool,
    /// Body size, bytes, as the peer announced it (not yet checked against any limit).
    pub size: u64,
    /// Length of the header itself: 2 or 9 bytes.
    pub header_len: usize,
}

/// Parse the frame header at the start of `bytes`; `None` until all of it
/// has arrived.
pub fn parse_header(bytes: &[u8]) -> Result<Option<FrameHeader>> {
    let Some(&flags) = bytes.first() else {
        return Ok(None);
    };
    if flags & !(FLAG_MORE | FLAG_LONG | FLAG_COMMAND) != 0 {
        return Err(Error::Protocol(format!(
            "frame flags 0x{flags:02x} set reserved bits"
        )));
    }
    let more = flags & FLAG_MORE != 0;
    let command = flags & FLAG_COMMAND != 0;
    if command && more {
        return Err(Error::Protocol("a command frame with the MORE flag".into()));
    }
    let (size, header_len) = if flags & FLAG_LONG != 0 {
        let Some(field) = bytes.get(1..9) else {
            return Ok(None);
        };
        let mut be = [0u8; 8];
        be.copy_from_slice(field);
        (u64::from_be_bytes(be), 9)
    } else {
        let Some(&size) = bytes.get(1) else {
            return Ok(None);
        };
        (u64::from(size), 2)
    };
    Ok(Some(FrameHeader {
        more,
        command,
        size,
        header_len,
    }))
}

/// Append one frame to `out`: the short size form up to 255 bytes, the long one above.
pub fn encode_frame(out: &mut Vec<u8>, more: bool, command: bool, body: &[u8]) {
    let mut flags = 0;
    if more {
        flags |= FLAG_MORE;
    }
    if command {
        flags |= FLAG_COMMAND;
    }
    match u8::try_from(body.len()) {
        Ok(short) => out.extend_from_slice(&[flags, short]),
        Err(_) => {
            out.push(flags | FLAG_LONG);
            out.extend_from_slice(&(body.len() as u64).to_be_bytes());
        }
    }
    out.extend_from_slice(body);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_req_delimiter_is_a_short_empty_frame_with_more() {
        // As libzmq's REQ socket sends it before every request (captured).
        let h = parse_header(&[0x01, 0x00]).unwrap().unwrap();
        assert!(h.more && !h.command);
        assert_eq!((h.size, h.header_len), (0, 2));
    }

    #[test]
    fn a_ready_command_header_parses() {
        // libzmq's REP READY: 0x04 (command), 25 bytes.
        let h = parse_header(&[0x04, 0x19]).unwrap().unwrap();
        assert!(h.command && !h.more);
        assert_eq!(h.size, 25);
    }

    #[test]
    fn a_long_header_needs_all_nine_bytes() {
        let bytes = [0x02, 0, 0, 0, 0, 0, 0, 0x01, 0x00];
        for n in 0..bytes.len() {
            assert_eq!(parse_header(&bytes[..n]).unwrap(), None, "{n} bytes");
        }
        let h = parse_header(&bytes).unwrap().unwrap();
        assert_eq!((h.size, h.header_len), (256, 9));
    }

    #[test]
    fn a_huge_long_size_is_reported_not_trusted() {
        let h = parse_header(&[0x02, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF])
            .unwrap()
            .unwrap();
        assert_eq!(h.size, u64::MAX);
    }

    #[test]
    fn reserved_bits_and_more_on_a_command_are_refused() {
        assert!(parse_header(&[0x08, 0]).is_err());
        assert!(parse_header(&[0x80, 0]).is_err());
        assert!(parse_header(&[FLAG_COMMAND | FLAG_MORE, 0]).is_err());
    }

    #[test]
    fn encoding_picks_the_short_form_up_to_255_bytes() {
        for (len, header_len) in [(0, 2), (255, 2), (256, 9), (70_000, 9)] {
            let body = vec![7u8; len];
            let mut out = Vec::new();
            encode_frame(&mut out, true, false, &body);
            let h = parse_header(&out).unwrap().unwrap();
            assert_eq!(
                (h.size as usize, h.header_len, h.more),
                (len, header_len, true)
            );
            assert_eq!(&out[header_len..], &body[..]);
        }
    }
}
