//! Any bytes from a peer, in any chunking, through the ZMTP codec of a
//! server and of a client: no panic, the buffer only shrinks, a failed
//! connection stays failed, and every message delivered respects the limits.
#![no_main]

use libfuzzer_sys::fuzz_target;
use simx_zmq::zmtp::{Codec, Event, Role, ZmtpLimits};

fn feed(role: Role, chunk: usize, data: &[u8]) {
    let limits = ZmtpLimits {
        max_frame: 1024,
        max_message: 2048,
        max_frames: 8,
        max_command: 256,
    };
    let mut codec = Codec::new(role, limits);
    let mut buf = Vec::new();
    for piece in data.chunks(chunk) {
        buf.extend_from_slice(piece);
        loop {
            let before = buf.len();
            match codec.decode(&mut buf) {
                Ok(Some(Event::Message(frames))) => {
                    assert!(frames.len() <= limits.max_frames);
                    assert!(frames.iter().map(Vec::len).sum::<usize>() <= limits.max_message);
                    assert!(codec.is_open());
                }
                Ok(Some(Event::Ready(_))) => assert!(codec.is_open()),
                Ok(None) => break,
                Err(_) => {
                    assert!(
                        codec.decode(&mut buf).is_err(),
                        "a failed connection stays failed"
                    );
                    return;
                }
            }
            assert!(buf.len() <= before);
        }
        // Never more buffered than one frame of the limit and its header.
        assert!(buf.len() <= limits.max_frame + 9 + chunk);
        let _ = codec.take_output();
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let chunk = usize::from(first % 64) + 1;
    feed(Role::Rep, chunk, rest);
    feed(Role::Req, chunk, rest);
});
