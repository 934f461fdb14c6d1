//! The REQ envelope (rfc.zeromq.org 28/REQREP): a request is any routing
//! frames, an empty delimiter frame, then the body; the reply carries the
//! same routing frames and delimiter back. A REQ peer sends no routing
//! frames, so its requests are `["", body]`.

use crate::error::{Error, Result};

/// The frames in front of a request's body, to be sent back with its reply.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Envelope {
    routing: Vec<Vec<u8>>,
}

impl Envelope {
    /// The reply's frames: the routing frames, the delimiter, then `body`.
    pub fn reply_frames<'a>(&'a self, body: &'a [u8]) -> Vec<&'a [u8]> {
        let mut frames: Vec<&[u8]> = self.routing.iter().map(Vec::as_slice).collect();
        frames.push(b"");
        frames.push(body);
        frames
    }
}

/// Split a request message into its envelope and its one body frame.
///
/// A message without the empty delimiter, or with more than one frame
/// after it, is refused: the remote API sends one CBOR item per request.
pub fn split_request(mut frames: Vec<Vec<u8>>) -> Result<(Envelope, Vec<u8>)> {
    let Some(delimiter) = frames.iter().position(Vec::is_empty) else {
        return Err(Error::Protocol(
            "a request without the empty delimiter frame".into(),
        ));
    };
    if frames.len() != delimiter + 2 {
        return Err(Error::Protocol(format!(
            "a request of {} frames after its delimiter (the remote API sends one)",
            frames.len() - delimiter - 1
        )));
    }
    let body = frames.pop().unwrap_or_default();
    frames.truncate(delimiter);
    Ok((Envelope { routing: frames }, body))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_req_request_has_an_empty_envelope() {
        let (env, body) = split_request(vec![vec![], b"abc".to_vec()]).unwrap();
        assert_eq!(body, b"abc");
        assert_eq!(env.reply_frames(b"xy"), vec![&b""[..], b"xy"]);
    }

    #[test]
    fn routing_frames_go_back_with_the_reply() {
        let frames = vec![b"id1".to_vec(), b"id2".to_vec(), vec![], b"req".to_vec()];
        let (env, body) = split_request(frames).unwrap();
        assert_eq!(body, b"req");
        assert_eq!(env.reply_frames(b"r"), vec![&b"id1"[..], b"id2", b"", b"r"]);
    }

    #[test]
    fn a_missing_delimiter_or_a_multipart_body_is_refused() {
        assert!(split_request(vec![b"body".to_vec()]).is_err());
        assert!(split_request(vec![vec![]]).is_err());
        assert!(split_request(vec![vec![], b"a".to_vec(), b"b".to_vec()]).is_err());
    }

    #[test]
    fn an_empty_body_after_the_delimiter_is_a_body() {
        let (_, body) = split_request(vec![vec![], vec![]]).unwrap();
        assert!(body.is_empty());
    }
}
