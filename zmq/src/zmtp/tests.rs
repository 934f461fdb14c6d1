//! The codec against bytes captured from the real Python client, against
//! itself, and against hostile peers.

use proptest::prelude::*;

use super::codec::{Codec, Event, Role, ZmtpLimits};
use super::envelope::split_request;
use crate::error::Error;

/// The captured session (fixtures/README.md): (client to server?, bytes).
fn captured() -> Vec<(bool, Vec<u8>)> {
    include_str!("../../fixtures/session-2.0.4.hexlog")
        .lines()
        .map(|line| {
            let (dir, hex) = line.split_once(' ').unwrap();
            let bytes = (0..hex.len())
                .step_by(2)
                .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
                .collect();
            (dir == "C>S", bytes)
        })
        .collect()
}

fn client_stream() -> Vec<u8> {
    captured()
        .into_iter()
        .filter(|(c, _)| *c)
        .flat_map(|(_, b)| b)
        .collect()
}

fn server_stream() -> Vec<u8> {
    captured()
        .into_iter()
        .filter(|(c, _)| !*c)
        .flat_map(|(_, b)| b)
        .collect()
}

/// Feed `stream` in chunks of `chunk` bytes; collect every event.
fn feed(codec: &mut Codec, stream: &[u8], chunk: usize) -> Result<Vec<Event>, Error> {
    let mut buf = Vec::new();
    let mut events = Vec::new();
    for piece in stream.chunks(chunk.max(1)) {
        buf.extend_from_slice(piece);
        while let Some(e) = codec.decode(&mut buf)? {
            events.push(e);
        }
    }
    assert!(buf.is_empty(), "{} bytes left over", buf.len());
    Ok(events)
}

#[test]
fn the_python_clients_bytes_decode_whole_and_byte_by_byte() {
    for chunk in [1, 7, 64, usize::MAX] {
        let mut codec = Codec::new(Role::Rep, ZmtpLimits::default());
        let events = feed(&mut codec, &client_stream(), chunk).unwrap();
        let Event::Ready(peer) = &events[0] else {
            panic!("first event {:?}", events[0]);
        };
        assert_eq!((peer.socket_type.as_str(), peer.minor), ("REQ", 1));
        assert_eq!(events.len(), 1 + 10, "ready + 10 requests");
        for e in &events[1..] {
            let Event::Message(frames) = e else {
                panic!("{e:?}");
            };
            let (_, body) = split_request(frames.clone()).unwrap();
            // Every request is a CBOR map of four or seven keys (a4 / a7).
            assert!(body[0] == 0xa4 || body[0] == 0xa7, "{:02x}", body[0]);
        }
    }
}

#[test]
fn our_handshake_and_replies_are_byte_for_byte_libzmqs() {
    let mut codec = Codec::new(Role::Rep, ZmtpLimits::default());
    let mut out = codec.take_output();
    let events = feed(&mut codec, &client_stream(), usize::MAX).unwrap();
    out.extend(codec.take_output());
    // Answer each request with the reply the libzmq REP mock sent.
    let libzmq = server_stream();
    let handshake_len = 64 + 27;
    assert_eq!(out, libzmq[..handshake_len]);
    let mut rest = &libzmq[handshake_len..];
    for e in &events[1..] {
        let Event::Message(frames) = e else { panic!() };
        let (env, _) = split_request(frames.clone()).unwrap();
        // Each captured reply: 01 00 (delimiter), 00 LEN, body.
        let len = usize::from(rest[3]);
        let body = &rest[4..4 + len];
        codec.encode_message(&env.reply_frames(body)).unwrap();
        assert_eq!(codec.take_output(), rest[..4 + len]);
        rest = &rest[4 + len..];
    }
    assert!(rest.is_empty());
}

/// A REQ codec and a REP codec that have completed their handshake.
fn connected(limits: ZmtpLimits) -> (Codec, Codec) {
    let mut req = Codec::new(Role::Req, ZmtpLimits::default());
    let mut rep = Codec::new(Role::Rep, limits);
    let mut to_rep = req.take_output();
    let mut to_req = rep.take_output();
    assert!(rep.decode(&mut to_rep).unwrap().is_none());
    assert!(req.decode(&mut to_req).unwrap().is_none());
    to_rep.extend(req.take_output());
    to_req.extend(rep.take_output());
    assert!(matches!(rep.decode(&mut to_rep), Ok(Some(Event::Ready(_)))));
    assert!(matches!(req.decode(&mut to_req), Ok(Some(Event::Ready(_)))));
    assert!(to_rep.is_empty() && to_req.is_empty());
    (req, rep)
}

proptest! {
    #[test]
    fn any_messages_survive_any_chunking(
        bodies in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..600), 1..6),
        chunk in 1usize..300,
    ) {
        let (mut req, mut rep) = connected(ZmtpLimits::default());
        let mut sent = Vec::new();
        for body in &bodies {
            req.encode_message(&[b"", body]).unwrap();
            sent.push(vec![Vec::new(), body.clone()]);
        }
        let stream = req.take_output();
        let events = feed(&mut rep, &stream, chunk).unwrap();
        let got: Vec<_> = events.into_iter().map(|e| match e {
            Event::Message(f) => f,
            other => panic!("{other:?}"),
        }).collect();
        prop_assert_eq!(got, sent);
    }

    #[test]
    fn garbage_never_panics_and_stays_bounded(bytes in prop::collection::vec(any::<u8>(), 0..2000)) {
        let mut codec = Codec::new(Role::Rep, ZmtpLimits::default());
        let mut buf = bytes.clone();
        let _ = codec.decode(&mut buf);
        prop_assert!(buf.len() <= bytes.len());
    }
}

fn open_rep(limits: ZmtpLimits) -> (Codec, Vec<u8>) {
    let (_, rep) = connected(limits);
    (rep, Vec::new())
}

#[test]
fn an_oversized_frame_is_refused_at_its_header() {
    let (mut rep, mut buf) = open_rep(ZmtpLimits::default());
    // Long frame announcing 16 MiB + 1, with no body sent at all.
    buf.extend_from_slice(&[0x02, 0, 0, 0, 0, 0x01, 0, 0, 0x01]);
    match rep.decode(&mut buf) {
        Err(Error::FrameTooLarge { len, .. }) => assert_eq!(len, (16 << 20) + 1),
        other => panic!("{other:?}"),
    }
    // And the connection stays failed.
    assert!(rep.decode(&mut Vec::new()).is_err());
}

#[test]
fn a_message_over_the_size_or_frame_limit_is_refused() {
    let limits = ZmtpLimits {
        max_message: 300,
        max_frames: 3,
        ..ZmtpLimits::default()
    };
    let (mut rep, mut buf) = open_rep(limits);
    buf.extend_from_slice(&[0x01, 200]);
    buf.extend_from_slice(&[0; 200]);
    buf.extend_from_slice(&[0x00, 200]);
    assert!(matches!(
        rep.decode(&mut buf),
        Err(Error::MessageTooLarge { max: 300 })
    ));

    let (mut rep, mut buf) = open_rep(limits);
    for _ in 0..4 {
        buf.extend_from_slice(&[0x01, 0]);
    }
    assert!(matches!(
        rep.decode(&mut buf),
        Err(Error::TooManyFrames { max: 3 })
    ));
}

#[test]
fn before_ready_only_a_small_command_is_accepted() {
    let mut rep = Codec::new(Role::Rep, ZmtpLimits::default());
    let mut greeting = Codec::new(Role::Req, ZmtpLimits::default()).take_output();
    greeting.extend_from_slice(&[0x00, 0x05, 1, 2, 3]); // a message frame, not READY
    assert!(matches!(rep.decode(&mut greeting), Err(Error::Protocol(_))));

    let mut rep = Codec::new(Role::Rep, ZmtpLimits::default());
    let mut greeting = Codec::new(Role::Req, ZmtpLimits::default()).take_output();
    greeting.extend_from_slice(&[0x06, 0, 0, 0, 0, 0, 0, 0x10, 0x01]); // 4 KiB + 1 command
    assert!(matches!(
        rep.decode(&mut greeting),
        Err(Error::FrameTooLarge { max: 4096, .. })
    ));
}

#[test]
fn a_pub_peer_is_told_and_refused() {
    let mut rep = Codec::new(Role::Rep, ZmtpLimits::default());
    rep.take_output();
    let mut bytes = super::greeting::encode_greeting(false).to_vec();
    super::command::encode_ready(&mut bytes, "PUB", false);
    match rep.decode(&mut bytes) {
        Err(Error::IncompatiblePeer { peer, .. }) => assert_eq!(peer, "PUB"),
        other => panic!("{other:?}"),
    }
    let out = rep.take_output();
    assert!(
        out.windows(5).any(|w| w == b"ERROR"),
        "an ERROR command is queued"
    );
}

#[test]
fn a_curve_peer_is_refused() {
    let mut rep = Codec::new(Role::Rep, ZmtpLimits::default());
    let mut g = super::greeting::encode_greeting(false).to_vec();
    g[12..17].copy_from_slice(b"CURVE");
    assert!(matches!(rep.decode(&mut g), Err(Error::Mechanism(m)) if m == "CURVE"));
}

#[test]
fn a_ping_between_frames_is_answered_and_the_message_still_arrives() {
    let (mut rep, mut buf) = open_rep(ZmtpLimits::default());
    rep.take_output();
    buf.extend_from_slice(&[0x01, 0x00]);
    buf.extend_from_slice(b"\x04\x09\x04PING\x00\x01hi");
    buf.extend_from_slice(&[0x00, 0x02, b'o', b'k']);
    let Some(Event::Message(frames)) = rep.decode(&mut buf).unwrap() else {
        panic!()
    };
    assert_eq!(frames, vec![b"".to_vec(), b"ok".to_vec()]);
    assert_eq!(rep.take_output(), b"\x04\x07\x04PONGhi");
}

#[test]
fn a_second_ready_or_an_error_ends_the_connection() {
    let (mut rep, mut buf) = open_rep(ZmtpLimits::default());
    super::command::encode_ready(&mut buf, "REQ", true);
    assert!(rep.decode(&mut buf).is_err());

    let (mut rep, mut buf) = open_rep(ZmtpLimits::default());
    super::command::encode_error(&mut buf, "bye");
    assert!(matches!(rep.decode(&mut buf), Err(Error::PeerError(r)) if r == "bye"));
}

#[test]
fn nothing_can_be_sent_before_the_handshake() {
    let mut rep = Codec::new(Role::Rep, ZmtpLimits::default());
    assert!(rep.encode_message(&[b"", b"x"]).is_err());
    assert!(!rep.is_open());
}
