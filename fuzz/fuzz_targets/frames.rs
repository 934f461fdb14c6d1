//! Any bytes through the frame decoders: no panic, no allocation beyond
//! the frame limit, and whatever decodes encodes back to a frame that
//! decodes to the same message.
#![no_main]

use libfuzzer_sys::fuzz_target;
use serde::{de::DeserializeOwned, Serialize};
use simx_protocol::codec::{encode_frame, try_decode};
use simx_protocol::{ClientFrame, ServerFrame};

fn round_trip<T: Serialize + DeserializeOwned + std::fmt::Debug>(data: &[u8]) {
    if let Ok(Some((msg, used))) = try_decode::<T>(data) {
        assert!(used <= data.len());
        let bytes = encode_frame(&msg).expect("a decoded message encodes");
        let (again, n) = try_decode::<T>(&bytes)
            .expect("an encoded message decodes")
            .expect("and is complete");
        assert_eq!(n, bytes.len());
        // Debug, not PartialEq: NaN values must survive bit for bit too.
        assert_eq!(format!("{msg:?}"), format!("{again:?}"));
    }
}

fuzz_target!(|data: &[u8]| {
    round_trip::<ClientFrame>(data);
    round_trip::<ServerFrame>(data);
});
