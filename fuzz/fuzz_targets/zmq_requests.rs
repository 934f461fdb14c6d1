//! Any bytes as the body of a ZMQ remote API request: the CBOR decoder and
//! the request parser never panic and stay within their limits; whatever
//! decodes encodes back to the same item; and a fresh hub answers the bytes
//! with a reply (after at most a few native rounds, each answered "failed"),
//! never a panic.
#![no_main]

use std::time::Instant;

use libfuzzer_sys::fuzz_target;
use simx_zmq::cbor::{decode, encode, CborLimits, Value};
use simx_zmq::request::parse_request;
use simx_zmq::{Hub, HubConfig, NativeAnswer, ObjectNode, ObjectTree, Outcome};

fn hub() -> Hub {
    let tree = ObjectTree::new([
        ObjectNode::model(0, "youBot"),
        ObjectNode::child(1, "rollingJoint_fl", 0),
        ObjectNode::child(2, "fastHokuyo_sensor1", 0),
        ObjectNode::model(3, "youBot#0"),
        ObjectNode::child(4, "rollingJoint_fl#0", 3),
    ])
    .expect("a valid tree");
    Hub::new(tree, HubConfig::new(0.05))
}

fn is_reply(bytes: &[u8]) -> bool {
    matches!(decode(bytes, &CborLimits::default()), Ok(Value::Map(_)))
}

fuzz_target!(|data: &[u8]| {
    let limits = CborLimits::default();
    if let Ok(value) = decode(data, &limits) {
        let again = decode(&encode(&value), &limits).expect("an encoded item decodes");
        // Debug, not PartialEq: NaN must survive too.
        assert_eq!(format!("{value:?}"), format!("{again:?}"));
    }
    let _ = parse_request(data, &limits);

    let mut hub = hub();
    let conn = hub.connect();
    let mut outcome = hub.handle(conn, data, Instant::now());
    for _ in 0..4 {
        match outcome {
            Outcome::Reply(bytes) => {
                assert!(is_reply(&bytes), "every reply is a CBOR map");
                return;
            }
            Outcome::Native(work) => {
                let failed = NativeAnswer::Failed("fuzz".into());
                outcome = hub.resume(work.pending, &failed, Instant::now());
            }
        }
    }
    panic!("no reply after four native rounds");
});
