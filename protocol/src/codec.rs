//! Length-prefixed frames: a little-endian `u32` body length, then a bincode
//! body. This is the only module that names bincode.
//!
//! The length is checked against [`MAX_FRAME_LEN`] before anything is
//! allocated, and the decoder is limited to the same size, so a hostile peer
//! cannot make either side allocate more than that.

use std::io::{Read, Write};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::ProtocolError;

/// Largest frame body accepted, bytes (16 MiB).
pub const MAX_FRAME_LEN: u32 = 16 * 1024 * 1024;

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_little_endian()
        .with_limit::<{ MAX_FRAME_LEN as usize }>()
}

/// Encode `msg` as one frame (length prefix included).
pub fn encode_frame<T: Serialize>(msg: &T) -> Result<Vec<u8>, ProtocolError> {
    let mut out = Vec::new();
    encode_frame_into(msg, &mut out)?;
    Ok(out)
}

/// [`encode_frame`], appending the frame to `out` (left as it was on error).
pub fn encode_frame_into<T: Serialize>(msg: &T, out: &mut Vec<u8>) -> Result<(), ProtocolError> {
    let start = out.len();
    out.extend_from_slice(&[0u8; 4]);
    if let Err(e) = bincode::serde::encode_into_std_write(msg, out, config()) {
        out.truncate(start);
        return Err(ProtocolError::Encode(e.to_string()));
    }
    let len = out.len() - start - 4;
    if len > MAX_FRAME_LEN as usize {
        out.truncate(start);
        return Err(ProtocolError::FrameTooLarge {
            len: u32::try_from(len).unwrap_or(u32::MAX),
            max: MAX_FRAME_LEN,
        });
    }
    out[start..start + 4].copy_from_slice(&(len as u32).to_le_bytes());
    Ok(())
}

/// Body length announced by a frame header, checked against the limit.
pub fn frame_len(header: [u8; 4]) -> Result<usize, ProtocolError> {
    let len = u32::from_le_bytes(header);
    if len > MAX_FRAME_LEN {
        return Err(ProtocolError::FrameTooLarge {
            len,
            max: MAX_FRAME_LEN,
        });
    }
    Ok(len as usize)
}

/// Decode one frame body (without its length prefix). Trailing bytes are an error.
pub fn decode_body<T: DeserializeOwned>(body: &[u8]) -> Result<T, ProtocolError> {
    let (msg, used) = bincode::serde::decode_from_slice(body, config())
        .map_err(|e| ProtocolError::Malformed(e.to_string()))?;
    if used != body.len() {
        return Err(ProtocolError::Malformed(format!(
            "{} trailing bytes after the message",
            body.len() - used
        )));
    }
    Ok(msg)
}

/// Try to take one whole frame from the front of `buf`.
///
/// Returns `Ok(None)` while the frame is incomplete, `Ok(Some((msg, used)))`
/// once it is whole (`used` bytes to drop from `buf`), and an error for a
/// frame that is too large or malformed.
pub fn try_decode<T: DeserializeOwned>(buf: &[u8]) -> Result<Option<(T, usize)>, ProtocolError> {
    if buf.len() < 4 {
        return Ok(None);
    }
    let len = frame_len([buf[0], buf[1], buf[2], buf[3]])?;
    if buf.len() < 4 + len {
        return Ok(None);
    }
    let msg = decode_body(&buf[4..4 + len])?;
    Ok(Some((msg, 4 + len)))
}

/// Write one frame to a blocking writer.
pub fn write_frame<T: Serialize, W: Write>(w: &mut W, msg: &T) -> Result<(), ProtocolError> {
    let bytes = encode_frame(msg)?;
    w.write_all(&bytes)?;
    w.flush()?;
    Ok(())
}

/// Read one frame from a blocking reader. A clean end of stream before a
/// frame starts gives `Ok(None)`; an end inside a frame is [`ProtocolError::Truncated`].
pub fn read_frame<T: DeserializeOwned, R: Read>(r: &mut R) -> Result<Option<T>, ProtocolError> {
    let mut header = [0u8; 4];
    let mut got = 0;
    while got < 4 {
        match r.read(&mut header[got..]) {
            Ok(0) if got == 0 => return Ok(None),
            Ok(0) => return Err(ProtocolError::Truncated),
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    }
    let len = frame_len(header)?;
    let mut body = vec![0u8; len];
    r.read_exact(&mut body).map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            ProtocolError::Truncated
        } else {
            ProtocolError::Io(e)
        }
    })?;
    decode_body(&body).map(Some)
}

/// Capacity a connection's frame buffers keep between frames, bytes.
pub const BUFFER_KEEP: usize = 64 * 1024;

/// Give back what a large frame made `buf` grow to, once it holds no more
/// than [`BUFFER_KEEP`]: otherwise every connection that once sent or got
/// a 16 MiB frame would hold 16 MiB for as long as it stays open.
pub fn shrink_after_burst(buf: &mut Vec<u8>) {
    if buf.capacity() > 4 * BUFFER_KEEP && buf.len() <= BUFFER_KEEP {
        buf.shrink_to(BUFFER_KEEP);
    }
}
