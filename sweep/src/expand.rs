//! From a sweep to its numbered runs, each with a stable id.
//!
//! The canonical order is the odometer over the axes sorted by flag name,
//! the last axis varying fastest, each axis's values in the order the file
//! lists them; a run's `index` is its place in that order, from 0. The
//! **join key** is the run's `id`: the first 16 hex digits of the SHA-256 of
//! its command-line options (fixed and varying, sorted by flag, one
//! `--flag=value` per line). It does not depend on the order of the axes or
//! of their values, on the sweep's other runs, or on the machine, so results
//! from different shardings, re-orderings or extensions of a sweep join.

use std::collections::BTreeMap;

use sha2::{Digest, Sha256};

use crate::spec::{OptionValue, Sweep};

/// One exploration of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Place in the canonical order, from 0.
    pub index: u64,
    /// The join key: a hash of the options (see the module doc).
    pub id: String,
    /// Every option of the run, fixed and varying, by flag name.
    pub options: BTreeMap<String, OptionValue>,
}

impl Run {
    /// A run with these options, its id computed from them.
    pub fn new(index: u64, options: BTreeMap<String, OptionValue>) -> Run {
        let id = run_id(&options);
        Run { index, id, options }
    }

    /// The explorer's arguments, sorted by flag (without `--out`).
    pub fn args(&self) -> Vec<String> {
        explorer_args(&self.options)
    }

    /// The run's values of `axes`, as `axis=value` joined by `, `.
    pub fn label(&self, axes: &[&str]) -> String {
        axes.iter()
            .filter_map(|a| self.options.get(*a).map(|v| format!("{a}={}", v.display())))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The explorer's arguments for `options`: `--flag value`, or `--flag` alone
/// for `true`, nothing for `false`; sorted by flag.
pub fn explorer_args(options: &BTreeMap<String, OptionValue>) -> Vec<String> {
    let mut args = Vec::new();
    for (flag, value) in options {
        match value {
            OptionValue::Bool(false) => {}
            OptionValue::Bool(true) => args.push(format!("--{flag}")),
            v => {
                args.push(format!("--{flag}"));
                args.push(v.arg_text().unwrap_or_default());
            }
        }
    }
    args
}

/// The id of a run with `options`: 16 hex digits of SHA-256 over its
/// sorted `--flag=value` lines (`--flag` for `true`; `false` is no option).
pub fn run_id(options: &BTreeMap<String, OptionValue>) -> String {
    let mut hasher = Sha256::new();
    hasher.update(b"simx-sweep run 1\n");
    for (flag, value) in options {
        match value {
            OptionValue::Bool(false) => continue,
            OptionValue::Bool(true) => hasher.update(format!("--{flag}\n")),
            v => hasher.update(format!("--{flag}={}\n", v.arg_text().unwrap_or_default())),
        }
    }
    hex16(&hasher.finalize())
}

/// The first 8 bytes of a digest as 16 lowercase hex digits.
pub fn hex16(bytes: &[u8]) -> String {
    bytes.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// Every run of the sweep, in canonical order.
pub fn expand(sweep: &Sweep) -> Vec<Run> {
    let axes: Vec<(&String, &Vec<OptionValue>)> = sweep.axes.iter().collect();
    let total = sweep.run_count().unwrap_or(0);
    let mut runs = Vec::with_capacity(total as usize);
    let mut digits = vec![0usize; axes.len()];
    for index in 0..total {
        let mut options = sweep.fixed.clone();
        for ((flag, values), &d) in axes.iter().zip(&digits) {
            options.insert((*flag).clone(), values[d].clone());
        }
        runs.push(Run::new(index, options));
        // The odometer: the last axis turns fastest.
        for (k, (_, values)) in axes.iter().enumerate().rev() {
            digits[k] += 1;
            if digits[k] < values.len() {
                break;
            }
            digits[k] = 0;
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;
    use std::path::Path;

    use super::*;

    fn sweep(text: &str) -> Sweep {
        Sweep::parse(text, Path::new("s.toml")).unwrap()
    }

    #[test]
    fn expansion_is_the_odometer_in_flag_order() {
        let runs = expand(&sweep(
            "[axes]\nseed = [1, 2]\nfrontier = [\"thesis\", \"grid\"]\n[fixed]\nmax-sim-time = 60",
        ));
        let labels: Vec<String> = runs
            .iter()
            .map(|r| r.label(&["frontier", "seed"]))
            .collect();
        assert_eq!(
            labels,
            [
                "frontier=thesis, seed=1",
                "frontier=thesis, seed=2",
                "frontier=grid, seed=1",
                "frontier=grid, seed=2"
            ]
        );
        assert_eq!(
            runs.iter().map(|r| r.index).collect::<Vec<_>>(),
            [0, 1, 2, 3]
        );
        assert_eq!(
            runs[3].args(),
            ["--frontier", "grid", "--max-sim-time", "60", "--seed", "2"]
        );
    }

    #[test]
    fn ids_do_not_depend_on_the_order_of_axes_or_values() {
        let a = expand(&sweep(
            "[axes]\nseed = [1, 2, 3]\nscene = [\"a\", \"b\"]\n[fixed]\nrobots = 1",
        ));
        let b = expand(&sweep(
            "[fixed]\nrobots = 1\n[axes]\nscene = [\"b\", \"a\"]\nseed = [3, 1, 2]",
        ));
        let ids = |runs: &[Run]| runs.iter().map(|r| r.id.clone()).collect::<BTreeSet<_>>();
        assert_eq!(ids(&a), ids(&b));
        assert_eq!(ids(&a).len(), 6);
        // And a run's id is its options' alone: a larger sweep holds the same run.
        let c = expand(&sweep(
            "[axes]\nseed = { from = 1, to = 10 }\nscene = [\"a\", \"b\", \"c\"]\n[fixed]\nrobots = 1",
        ));
        assert!(ids(&a).is_subset(&ids(&c)));
    }

    #[test]
    fn ids_are_pinned() {
        // Changing the hashed text would orphan every results file written
        // so far: this value must never change.
        let runs = expand(&sweep(
            "[axes]\nseed = [3]\n[fixed]\nscene = \"thesis_room\"\nplots = true\nrecord = false",
        ));
        // `printf 'simx-sweep run 1\n--plots\n--scene=thesis_room\n--seed=3\n' | sha256sum`
        assert_eq!(runs[0].id, "e296130f2a4d5239");
        assert_eq!(runs[0].id.len(), 16);
        assert_eq!(
            runs[0].args(),
            ["--plots", "--scene", "thesis_room", "--seed", "3"]
        );
    }

    #[test]
    fn a_false_flag_is_the_same_run_as_no_flag() {
        let with = expand(&sweep("[axes]\nseed = [1]\nplots = [false]"));
        let without = expand(&sweep("[axes]\nseed = [1]"));
        assert_eq!(with[0].id, without[0].id);
    }
}
