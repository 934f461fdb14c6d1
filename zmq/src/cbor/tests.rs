//! CBOR examples of RFC 8949 Appendix A, round trips and hostile input.

use proptest::prelude::*;

use super::*;
use crate::cbor::{encode, Value, Writer};
use crate::error::Error;

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

fn dec(s: &str) -> Value {
    decode(&hex(s), &CborLimits::default()).unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn int(i: i128) -> Value {
    Value::Int(i)
}

#[test]
fn rfc_8949_integers() {
    let cases: &[(&str, i128)] = &[
        ("00", 0),
        ("01", 1),
        ("0a", 10),
        ("17", 23),
        ("1818", 24),
        ("1819", 25),
        ("1864", 100),
        ("1903e8", 1000),
        ("1a000f4240", 1_000_000),
        ("1b000000e8d4a51000", 1_000_000_000_000),
        ("1bffffffffffffffff", 18_446_744_073_709_551_615),
        ("3bffffffffffffffff", -18_446_744_073_709_551_616),
        ("20", -1),
        ("29", -10),
        ("3863", -100),
        ("3903e7", -1000),
    ];
    for &(h, i) in cases {
        assert_eq!(dec(h), int(i), "{h}");
        // Our encoder writes the same shortest forms.
        assert_eq!(encode(&int(i)), hex(h), "{i}");
    }
}

#[test]
fn rfc_8949_floats_of_every_width() {
    let cases: &[(&str, f64)] = &[
        ("f90000", 0.0),
        ("f93c00", 1.0),
        ("fb3ff199999999999a", 1.1),
        ("f93e00", 1.5),
        ("f97bff", 65504.0),
        ("fa47c35000", 100000.0),
        ("fa7f7fffff", 3.4028234663852886e38),
        ("fb7e37e43c8800759c", 1.0e300),
        ("f90001", 5.960464477539063e-8),
        ("f90400", 0.00006103515625),
        ("f9c400", -4.0),
        ("fbc010666666666666", -4.1),
        ("f97c00", f64::INFINITY),
        ("f9fc00", f64::NEG_INFINITY),
        ("fa7f800000", f64::INFINITY),
    ];
    for &(h, x) in cases {
        assert_eq!(dec(h), Value::Float(x), "{h}");
    }
    assert!(matches!(dec("f98000"), Value::Float(z) if z == 0.0 && z.is_sign_negative()));
    // cbor2 sends NaN as a half float (f97e00).
    assert!(matches!(dec("f97e00"), Value::Float(n) if n.is_nan()));
    // We always write doubles.
    assert_eq!(encode(&Value::Float(1.5)), hex("fb3ff8000000000000"));
}

#[test]
fn rfc_8949_simple_values_strings_and_containers() {
    assert_eq!(dec("f4"), Value::Bool(false));
    assert_eq!(dec("f5"), Value::Bool(true));
    assert_eq!(dec("f6"), Value::Null);
    assert_eq!(dec("f7"), Value::Undefined);
    assert_eq!(dec("40"), Value::Bytes(vec![]));
    assert_eq!(dec("4401020304"), Value::Bytes(vec![1, 2, 3, 4]));
    assert_eq!(dec("60"), Value::text(""));
    assert_eq!(dec("6449455446"), Value::text("IETF"));
    assert_eq!(dec("62225c"), Value::text("\"\\"));
    assert_eq!(dec("62c3bc"), Value::text("ü"));
    assert_eq!(dec("63e6b0b4"), Value::text("水"));
    assert_eq!(dec("80"), Value::Array(vec![]));
    let nested = Value::Array(vec![
        int(1),
        Value::Array(vec![int(2), int(3)]),
        Value::Array(vec![int(4), int(5)]),
    ]);
    assert_eq!(dec("8301820203820405"), nested);
    let long: Vec<Value> = (1..=25).map(int).collect();
    let long_hex = "98190102030405060708090a0b0c0d0e0f101112131415161718181819";
    assert_eq!(dec(long_hex), Value::Array(long.clone()));
    assert_eq!(encode(&Value::Array(long)), hex(long_hex));
    assert_eq!(dec("a0"), Value::Map(vec![]));
    assert_eq!(
        dec("a201020304"),
        Value::Map(vec![(int(1), int(2)), (int(3), int(4))])
    );
    let ab = Value::map([("a", int(1)), ("b", Value::Array(vec![int(2), int(3)]))]);
    assert_eq!(dec("a26161016162820203"), ab);
    assert_eq!(encode(&ab), hex("a26161016162820203"));
}

#[test]
fn rfc_8949_indefinite_lengths() {
    assert_eq!(dec("5f42010243030405ff"), Value::Bytes(vec![1, 2, 3, 4, 5]));
    assert_eq!(dec("7f657374726561646d696e67ff"), Value::text("streaming"));
    assert_eq!(dec("9fff"), Value::Array(vec![]));
    let nested = Value::Array(vec![
        int(1),
        Value::Array(vec![int(2), int(3)]),
        Value::Array(vec![int(4), int(5)]),
    ]);
    assert_eq!(dec("9f018202039f0405ffff"), nested);
    assert_eq!(dec("83018202039f0405ff"), nested);
    let ab = Value::map([("a", int(1)), ("b", Value::Array(vec![int(2), int(3)]))]);
    assert_eq!(dec("bf61610161629f0203ffff"), ab);
}

#[test]
fn tags_and_other_simple_values_are_refused() {
    for h in [
        "c074323031332d30332d32315432303a30343a30305a", // 0("2013-03-21T20:04:00Z")
        "c249010000000000000000", // bignum 2^64, as Python sends ints beyond 64 bits
        "f0",                     // simple(16)
        "f8ff",                   // simple(255)
        "ff",                     // a lone break
    ] {
        assert!(decode(&hex(h), &CborLimits::default()).is_err(), "{h}");
    }
}

#[test]
fn truncated_and_trailing_input_is_refused() {
    for h in [
        "",
        "18",
        "1a000f42",
        "44010203",
        "6449",
        "83010203ff",
        "8301",
        "a201",
        "9f01",
        "7f6161",
    ] {
        assert!(decode(&hex(h), &CborLimits::default()).is_err(), "{h}");
    }
    // Invalid UTF-8 in a text string.
    assert!(decode(&hex("62c328"), &CborLimits::default()).is_err());
}

#[test]
fn an_announced_length_beyond_the_input_allocates_nothing() {
    // An array of 2^64-1 entries, a map of 2^63, a byte string of 4 GiB,
    // each followed by one byte.
    for h in [
        "9bffffffffffffffff00",
        "bb800000000000000000",
        "5affffffff00",
        "7bffffffffffffffff00",
    ] {
        assert!(
            matches!(decode(&hex(h), &CborLimits::default()), Err(Error::Cbor(_))),
            "{h}"
        );
    }
}

#[test]
fn nesting_and_item_counts_are_bounded() {
    let limits = CborLimits {
        max_depth: 4,
        max_items: 10,
    };
    assert!(
        decode(&hex("81818181f6"), &limits).is_ok(),
        "4 levels and a null"
    );
    assert!(matches!(
        decode(&hex("8181818181f6"), &limits),
        Err(Error::TooDeep { max: 4 })
    ));
    let eleven = [vec![0x8a], vec![0; 10]].concat();
    assert!(matches!(
        decode(&eleven, &limits),
        Err(Error::TooManyItems { max: 10 })
    ));
    // A deep indefinite nest of a million levels stops at the limit, not the stack.
    let deep = vec![0x9f; 1_000_000];
    assert!(matches!(
        decode(&deep, &CborLimits::default()),
        Err(Error::TooDeep { max: 32 })
    ));
}

#[test]
fn the_python_clients_first_request_decodes() {
    // require('sim'), the first request of the captured session.
    let body = hex(concat!(
        "a76466756e63747a6d7152656d6f74654170692e726571756972656461726773",
        "816373696d65617267734c016475756964782433663932613235652d66633537",
        "2d343065312d613439612d6539386162373531326166616376657202646c616e",
        "6766707974686f6e6774696d656f7574190258",
    ));
    let v = decode(&body, &CborLimits::default()).unwrap();
    assert_eq!(
        v.get("func").and_then(Value::as_str),
        Some("zmqRemoteApi.require")
    );
    assert_eq!(v.get("args"), Some(&Value::Array(vec![Value::text("sim")])));
    assert_eq!(v.get("timeout"), Some(&int(600)));
    assert_eq!(encode(&v), body, "the same bytes back");
}

fn any_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(|i| Value::Int(i128::from(i))),
        any::<u64>().prop_map(|i| Value::Int(i128::from(i))),
        any::<f64>()
            .prop_filter("NaN != NaN", |x| !x.is_nan())
            .prop_map(Value::Float),
        prop::collection::vec(any::<u8>(), 0..40).prop_map(Value::Bytes),
        ".{0,12}".prop_map(Value::Text),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..8).prop_map(Value::Array),
            prop::collection::vec((inner.clone(), inner), 0..6).prop_map(Value::Map),
        ]
    })
}

proptest! {
    #[test]
    fn the_writer_writes_what_encode_writes(
        head in any_value(),
        xs in prop::collection::vec(any::<f64>(), 0..40),
    ) {
        let mut w = Writer::with_capacity(16);
        w.map(1).value(&Value::text("ret")).array(2).value(&head).floats(xs.iter().copied());
        let floats = Value::Array(xs.iter().map(|&x| Value::Float(x)).collect());
        let whole = Value::map([("ret", Value::Array(vec![head, floats]))]);
        prop_assert_eq!(w.into_bytes(), encode(&whole));
    }

    #[test]
    fn every_value_round_trips(v in any_value()) {
        prop_assert_eq!(decode(&encode(&v), &CborLimits::default()).unwrap(), v);
    }

    #[test]
    fn any_bytes_decode_or_fail_cleanly(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = decode(&bytes, &CborLimits::default());
    }
}
