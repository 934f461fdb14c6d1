//! Replies as the Python client 2.0.4 reads them (its `call`): a map with
//! `ret` (an array, unpacked to `None`, one value or a tuple) or `err`
//! (raised as `Exception(err)`); never `func`, which it would take for a
//! callback.

use crate::cbor::{encode, Value};

/// `{"ret": values}`.
pub fn ret(values: Vec<Value>) -> Vec<u8> {
    encode(&Value::map([("ret", Value::Array(values))]))
}

/// `{"err": message}`.
pub fn err(message: &str) -> Vec<u8> {
    encode(&Value::map([("err", Value::text(message))]))
}

/// `{}`: the answer to `_*end*_`.
pub fn empty() -> Vec<u8> {
    encode(&Value::Map(Vec::new()))
}

/// What CoppeliaSim answers a request without `uuid` (a protocol-1
/// client), in that protocol's own reply shape.
pub fn version_mismatch() -> Vec<u8> {
    encode(&Value::map([
        ("success", Value::Bool(false)),
        (
            "error",
            Value::text(
                "The client ZeroMQ remote API version does not match CoppeliaSim's version",
            ),
        ),
    ]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn replies_are_byte_for_byte_what_the_client_was_tested_with() {
        // {"ret":[]}, {"ret":[17]}: the bytes the libzmq mock sent (captured).
        assert_eq!(hex(&ret(vec![])), "a16372657480");
        assert_eq!(hex(&ret(vec![Value::from(17)])), "a1637265748111");
        // {"ret":[0.05]} as cbor2 encoded it.
        assert_eq!(
            hex(&ret(vec![Value::Float(0.05)])),
            "a16372657481fb3fa999999999999a"
        );
        assert_eq!(hex(&empty()), "a0");
        let e = err("No such function: sim.foo");
        // {"err": text of 25 bytes}: a1 63 "err" 78 19 … (the spec's example).
        assert_eq!(hex(&e[..7]), "a1636572727819");
        assert_eq!(&e[7..], b"No such function: sim.foo");
    }
}
