//! `zmqRemoteApi.info('sim')`: every function and constant simx serves,
//! in the shape the Python client turns into attributes (its `getObject`):
//! `{name: {"func": {}}}` for a function, `{name: {"const": value}}` for a
//! constant. Flat, as the 2.0.4 asyncio client needs.

use crate::cbor::Value;
use crate::consts::CONSTANTS;
use crate::dispatch::function_names;

/// The INFO map of the `sim` module, entries sorted by name.
pub fn sim_info() -> Value {
    let mut entries: Vec<(String, Value)> = function_names()
        .map(|f| {
            (
                f.to_string(),
                Value::map([("func", Value::Map(Vec::new()))]),
            )
        })
        .chain(
            CONSTANTS
                .iter()
                .map(|&(name, v)| (name.to_string(), Value::map([("const", Value::from(v))]))),
        )
        .collect();
    entries.sort_by(|a, b| a.0.cmp(&b.0));
    Value::map(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_is_a_one_key_map_under_a_unique_name() {
        let Value::Map(entries) = sim_info() else {
            panic!()
        };
        assert!(entries.len() > 100);
        for (i, (k, v)) in entries.iter().enumerate() {
            let name = k.as_str().unwrap();
            assert!(!entries[..i].iter().any(|(o, _)| o == k), "{name} twice");
            let Value::Map(inner) = v else {
                panic!("{name}")
            };
            assert_eq!(inner.len(), 1, "{name}");
            let key = inner[0].0.as_str().unwrap();
            assert!(key == "func" || key == "const", "{name}");
        }
        assert_eq!(
            sim_info().get("handle_world"),
            Some(&Value::map([("const", Value::from(-1))]))
        );
        assert_eq!(
            sim_info().get("getObject"),
            Some(&Value::map([("func", Value::Map(vec![]))]))
        );
    }
}
