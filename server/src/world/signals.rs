//! The three signal namespaces of V-REP, with their size kept as they change.

use std::collections::BTreeMap;

/// Integer, float and string signals by name. Each kind is its own
/// namespace, as in V-REP. Alongside the maps the total size of every name
/// and string value is kept, so a limit check costs nothing however many
/// signals there are.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Signals {
    ints: BTreeMap<String, i32>,
    floats: BTreeMap<String, f64>,
    strings: BTreeMap<String, Vec<u8>>,
    /// Bytes of every name and string value.
    bytes: usize,
}

impl Signals {
    /// Integer signals.
    pub fn ints(&self) -> &BTreeMap<String, i32> {
        &self.ints
    }

    /// Float signals.
    pub fn floats(&self) -> &BTreeMap<String, f64> {
        &self.floats
    }

    /// String signals (raw bytes).
    pub fn strings(&self) -> &BTreeMap<String, Vec<u8>> {
        &self.strings
    }

    /// Number of signals of all three kinds.
    pub fn len(&self) -> usize {
        self.ints.len() + self.floats.len() + self.strings.len()
    }

    /// True if there are no signals.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes of every signal name and string value together.
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    /// Set integer signal `name`.
    pub fn set_int(&mut self, name: &str, value: i32) {
        if self.ints.insert(name.to_string(), value).is_none() {
            self.bytes += name.len();
        }
    }

    /// Set float signal `name`.
    pub fn set_float(&mut self, name: &str, value: f64) {
        if self.floats.insert(name.to_string(), value).is_none() {
            self.bytes += name.len();
        }
    }

    /// Set string signal `name`.
    pub fn set_string(&mut self, name: &str, value: Vec<u8>) {
        self.bytes += value.len();
        match self.strings.insert(name.to_string(), value) {
            Some(old) => self.bytes -= old.len(),
            None => self.bytes += name.len(),
        }
    }

    /// Clear integer signal `name`, or every integer signal if `name` is empty.
    pub fn clear_ints(&mut self, name: &str) {
        self.bytes -= clear(&mut self.ints, name, |_| 0);
    }

    /// Clear float signal `name`, or every float signal if `name` is empty.
    pub fn clear_floats(&mut self, name: &str) {
        self.bytes -= clear(&mut self.floats, name, |_| 0);
    }

    /// Clear string signal `name`, or every string signal if `name` is empty.
    pub fn clear_strings(&mut self, name: &str) {
        self.bytes -= clear(&mut self.strings, name, Vec::len);
    }
}

/// Remove `name` from `map` (everything if `name` is empty); returns the
/// bytes of the names and values removed.
fn clear<V>(map: &mut BTreeMap<String, V>, name: &str, value_bytes: impl Fn(&V) -> usize) -> usize {
    let size = |(k, v): (&String, &V)| k.len() + value_bytes(v);
    if name.is_empty() {
        let freed = map.iter().map(size).sum();
        map.clear();
        freed
    } else {
        map.remove_entry(name).map_or(0, |(k, v)| size((&k, &v)))
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn recount(s: &Signals) -> usize {
        let names: usize = s
            .ints
            .keys()
            .chain(s.floats.keys())
            .chain(s.strings.keys())
            .map(String::len)
            .sum();
        names + s.strings.values().map(Vec::len).sum::<usize>()
    }

    /// One set or clear, on one of a few names (the empty one clears all).
    #[derive(Debug, Clone)]
    enum Op {
        SetInt(&'static str, i32),
        SetFloat(&'static str, f64),
        SetString(&'static str, usize),
        ClearInts(&'static str),
        ClearFloats(&'static str),
        ClearStrings(&'static str),
    }

    fn op() -> impl Strategy<Value = Op> {
        let name = prop::sample::select(vec!["", "a", "bb", "handle_xy_sensor", "ccc", "dddd"]);
        prop_oneof![
            1 => (name.clone(), any::<i32>()).prop_map(|(n, v)| Op::SetInt(n, v)),
            1 => (name.clone(), any::<f64>()).prop_map(|(n, v)| Op::SetFloat(n, v)),
            2 => (name.clone(), 0..40usize).prop_map(|(n, len)| Op::SetString(n, len)),
            1 => name.clone().prop_map(Op::ClearInts),
            1 => name.clone().prop_map(Op::ClearFloats),
            1 => name.prop_map(Op::ClearStrings),
        ]
    }

    proptest! {
        #[test]
        fn the_kept_size_matches_a_recount_through_any_sets_and_clears(
            ops in prop::collection::vec(op(), 0..400)
        ) {
            let mut s = Signals::default();
            for (k, op) in ops.into_iter().enumerate() {
                match op {
                    Op::SetInt(name, v) => s.set_int(name, v),
                    Op::SetFloat(name, v) => s.set_float(name, v),
                    Op::SetString(name, len) => s.set_string(name, vec![7; len]),
                    Op::ClearInts(name) => s.clear_ints(name),
                    Op::ClearFloats(name) => s.clear_floats(name),
                    Op::ClearStrings(name) => s.clear_strings(name),
                }
                prop_assert_eq!(s.bytes(), recount(&s), "after op {}", k);
            }
        }
    }

    #[test]
    fn each_kind_is_its_own_namespace() {
        let mut s = Signals::default();
        s.set_int("x", 1);
        s.set_float("x", 2.0);
        s.set_string("x", b"three".to_vec());
        assert_eq!(s.len(), 3);
        assert_eq!(s.bytes(), 3 + 5);
        s.clear_floats("");
        assert_eq!(
            (s.ints()["x"], s.strings()["x"].as_slice()),
            (1, &b"three"[..])
        );
        assert!(s.floats().is_empty());
    }
}
