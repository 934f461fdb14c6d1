//! The sweep file (TOML): which explorer options vary, which are fixed, what
//! to report.
//!
//! ```toml
//! name = "frontier rules"            # optional, heads the table
//!
//! [axes]                             # every combination is one run
//! scene = ["thesis_room", "empty_room", "gen:office:7"]
//! seed = { from = 1, to = 20 }       # integers, both ends included
//! frontier = ["thesis", "grid"]
//!
//! [fixed]                            # given to every run
//! max-sim-time = 600
//!
//! [report]
//! metrics = ["coverage", "t90_s", "path_length_m", "collisions", "map_error"]
//! replicates = ["seed"]              # the statistics are taken over these axes
//! ```
//!
//! A key is an explorer flag without its `--`; a value is a string, an
//! integer, a float or a boolean (`true` gives the bare flag, `false` leaves
//! it out). Any flag is accepted here: the runner checks the names against
//! `simx-explore --help`, and the explorer checks the values.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{io_err, Error, Result};

/// The largest number of runs one sweep may expand to.
pub const MAX_RUNS: u64 = 10_000_000;

/// Flags that the sweep sets itself, so a sweep file may not.
const RESERVED: [&str; 4] = ["out", "json", "help", "h"];

/// The metrics reported when the sweep file names none: the issue's five.
pub const DEFAULT_METRICS: [&str; 5] = [
    "coverage",
    "t90_s",
    "path_length_m",
    "collisions",
    "map_error",
];

/// One explorer option's value, as the sweep file gives it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum OptionValue {
    /// `true`: the bare flag; `false`: no flag.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A float, passed in Rust's shortest round-trip form (`60.0` as `60`).
    Float(f64),
    /// A string, passed as it is.
    Text(String),
}

impl OptionValue {
    /// The value's command-line text: `None` for a boolean.
    pub fn arg_text(&self) -> Option<String> {
        match self {
            OptionValue::Bool(_) => None,
            OptionValue::Int(i) => Some(i.to_string()),
            OptionValue::Float(f) => Some(f.to_string()),
            OptionValue::Text(s) => Some(s.clone()),
        }
    }

    /// What makes two values one run: the command-line text, so `60` and
    /// `60.0` are the same value.
    fn identity(&self) -> String {
        match self {
            OptionValue::Bool(b) => format!("--{b}"),
            other => other.arg_text().unwrap_or_default(),
        }
    }

    /// The value as a table cell or label: booleans as `true`/`false`.
    pub fn display(&self) -> String {
        match self {
            OptionValue::Bool(b) => b.to_string(),
            other => other.arg_text().unwrap_or_default(),
        }
    }
}

/// What the merge reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Summary fields to tabulate, in order.
    pub metrics: Vec<String>,
    /// Axes the statistics are taken over; the other axes make a
    /// configuration.
    pub replicates: Vec<String>,
}

/// A parsed sweep file.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The sweep's name, if it has one.
    pub name: Option<String>,
    /// Varying options, by flag name (sorted: the canonical order).
    pub axes: BTreeMap<String, Vec<OptionValue>>,
    /// Options given to every run.
    pub fixed: BTreeMap<String, OptionValue>,
    /// What to report.
    pub report: Report,
    /// The file it came from.
    pub path: PathBuf,
    /// Its text, byte for byte.
    pub source: String,
}

impl Sweep {
    /// Read and check a sweep file.
    pub fn load(path: &Path) -> Result<Sweep> {
        let source = std::fs::read_to_string(path).map_err(io_err(path))?;
        Sweep::parse(&source, path)
    }

    /// Check a sweep file's text (`path` names it in errors).
    pub fn parse(source: &str, path: &Path) -> Result<Sweep> {
        let fail = |message: String| Error::Sweep {
            path: path.to_path_buf(),
            message,
        };
        let table: toml::Table = toml::from_str(source).map_err(|e| Error::Toml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        for key in table.keys() {
            if !["name", "description", "axes", "fixed", "report"].contains(&key.as_str()) {
                return Err(fail(format!(
                    "unknown key {key:?} (the keys are name, description, axes, fixed, report)"
                )));
            }
        }
        let name = match table.get("name") {
            None => None,
            Some(toml::Value::String(s)) => Some(s.clone()),
            Some(_) => return Err(fail("name must be a string".into())),
        };
        let axes = parse_axes(section(&table, "axes").map_err(&fail)?).map_err(&fail)?;
        let fixed = parse_fixed(section(&table, "fixed").map_err(&fail)?).map_err(&fail)?;
        if let Some(both) = axes.keys().find(|k| fixed.contains_key(*k)) {
            return Err(fail(format!("{both:?} is both an axis and fixed")));
        }
        let report =
            parse_report(section(&table, "report").map_err(&fail)?, &axes).map_err(&fail)?;
        let sweep = Sweep {
            name,
            axes,
            fixed,
            report,
            path: path.to_path_buf(),
            source: source.to_string(),
        };
        let runs = sweep.run_count().ok_or_else(|| {
            fail(format!(
                "the axes expand to more than {MAX_RUNS} runs; split the sweep"
            ))
        })?;
        if runs == 0 {
            return Err(fail(
                "an axis has no values, so the sweep has no runs".into(),
            ));
        }
        Ok(sweep)
    }

    /// How many runs the axes expand to; `None` past [`MAX_RUNS`].
    pub fn run_count(&self) -> Option<u64> {
        self.axes
            .values()
            .try_fold(1u64, |n, v| n.checked_mul(v.len() as u64))
            .filter(|&n| n <= MAX_RUNS)
    }

    /// Every flag name the sweep gives the explorer, sorted.
    pub fn flag_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self
            .axes
            .keys()
            .chain(self.fixed.keys())
            .map(String::as_str)
            .collect();
        names.sort_unstable();
        names
    }

    /// The axes that make a configuration (all but the replicates).
    pub fn configuration_axes(&self) -> Vec<&str> {
        self.axes
            .keys()
            .filter(|a| !self.report.replicates.contains(a))
            .map(String::as_str)
            .collect()
    }
}

/// The table under `key`, empty if absent.
fn section<'a>(
    table: &'a toml::Table,
    key: &str,
) -> std::result::Result<Option<&'a toml::Table>, String> {
    match table.get(key) {
        None => Ok(None),
        Some(toml::Value::Table(t)) => Ok(Some(t)),
        Some(_) => Err(format!("[{key}] must be a table")),
    }
}

/// A flag name: `--` stripped, then letters, digits, `-` and `_`.
fn flag_name(key: &str, within: &str) -> std::result::Result<String, String> {
    let name = key.strip_prefix("--").unwrap_or(key);
    let well_formed = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphanumeric())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if !well_formed {
        return Err(format!(
            "[{within}] {key:?} is not a flag name (letters, digits, '-' and '_')"
        ));
    }
    if RESERVED.contains(&name) {
        return Err(format!(
            "[{within}] {key:?}: simx-sweep sets --{name} itself"
        ));
    }
    Ok(name.to_string())
}

fn scalar(v: &toml::Value, at: &str) -> std::result::Result<OptionValue, String> {
    match v {
        toml::Value::String(s) => Ok(OptionValue::Text(s.clone())),
        toml::Value::Integer(i) => Ok(OptionValue::Int(*i)),
        toml::Value::Float(f) if f.is_finite() => Ok(OptionValue::Float(*f)),
        toml::Value::Float(f) => Err(format!("{at}: {f} is not a finite number")),
        toml::Value::Boolean(b) => Ok(OptionValue::Bool(*b)),
        _ => Err(format!("{at}: a value is a string, a number or a boolean")),
    }
}

fn insert_unique<T>(
    map: &mut BTreeMap<String, T>,
    name: String,
    value: T,
    key: &str,
) -> std::result::Result<(), String> {
    if map.contains_key(&name) {
        return Err(format!("{key:?} is given twice (with and without --)"));
    }
    map.insert(name, value);
    Ok(())
}

fn parse_axes(
    t: Option<&toml::Table>,
) -> std::result::Result<BTreeMap<String, Vec<OptionValue>>, String> {
    let mut axes = BTreeMap::new();
    for (key, v) in t.into_iter().flatten() {
        let name = flag_name(key, "axes")?;
        let at = format!("axes.{key}");
        let values = match v {
            toml::Value::Array(items) => items
                .iter()
                .map(|i| scalar(i, &at))
                .collect::<std::result::Result<Vec<_>, _>>()?,
            toml::Value::Table(range) => int_range(range, &at)?,
            other => vec![scalar(other, &at)?],
        };
        let mut seen = std::collections::BTreeSet::new();
        for a in &values {
            if !seen.insert(a.identity()) {
                return Err(format!("{at} lists {} twice", a.display()));
            }
        }
        insert_unique(&mut axes, name, values, key)?;
    }
    Ok(axes)
}

/// `{ from = A, to = B, step = S }`: A, A + S, … up to B included.
fn int_range(range: &toml::Table, at: &str) -> std::result::Result<Vec<OptionValue>, String> {
    let get = |k: &str| match range.get(k) {
        Some(toml::Value::Integer(i)) => Ok(Some(*i)),
        None => Ok(None),
        Some(_) => Err(format!("{at}.{k} must be an integer")),
    };
    if let Some(k) = range
        .keys()
        .find(|k| !["from", "to", "step"].contains(&k.as_str()))
    {
        return Err(format!("{at}: unknown key {k:?} (from, to, step)"));
    }
    let (from, to) = match (get("from")?, get("to")?) {
        (Some(f), Some(t)) => (f, t),
        _ => return Err(format!("{at}: a range needs from and to")),
    };
    let step = get("step")?.unwrap_or(1);
    if step <= 0 {
        return Err(format!("{at}.step must be positive"));
    }
    if to < from {
        return Err(format!("{at}: to ({to}) is below from ({from})"));
    }
    let count = ((to as i128 - from as i128) / step as i128 + 1) as u128;
    if count > MAX_RUNS as u128 {
        return Err(format!("{at}: more than {MAX_RUNS} values"));
    }
    Ok((0..count as i64)
        .map(|k| OptionValue::Int(from + k * step))
        .collect())
}

fn parse_fixed(
    t: Option<&toml::Table>,
) -> std::result::Result<BTreeMap<String, OptionValue>, String> {
    let mut fixed = BTreeMap::new();
    for (key, v) in t.into_iter().flatten() {
        let name = flag_name(key, "fixed")?;
        insert_unique(&mut fixed, name, scalar(v, &format!("fixed.{key}"))?, key)?;
    }
    Ok(fixed)
}

fn string_list(v: &toml::Value, at: &str) -> std::result::Result<Vec<String>, String> {
    let items = v
        .as_array()
        .ok_or_else(|| format!("{at} must be a list of strings"))?;
    items
        .iter()
        .map(|i| {
            i.as_str()
                .map(|s| s.strip_prefix("--").unwrap_or(s).to_string())
                .ok_or_else(|| format!("{at} must be a list of strings"))
        })
        .collect()
}

fn parse_report(
    t: Option<&toml::Table>,
    axes: &BTreeMap<String, Vec<OptionValue>>,
) -> std::result::Result<Report, String> {
    let empty = toml::Table::new();
    let t = t.unwrap_or(&empty);
    if let Some(k) = t
        .keys()
        .find(|k| !["metrics", "replicates"].contains(&k.as_str()))
    {
        return Err(format!("[report] unknown key {k:?} (metrics, replicates)"));
    }
    let metrics = match t.get("metrics") {
        Some(v) => string_list(v, "report.metrics")?,
        None => DEFAULT_METRICS.iter().map(|m| m.to_string()).collect(),
    };
    if metrics.is_empty() {
        return Err("report.metrics is empty".into());
    }
    let replicates = match t.get("replicates") {
        Some(v) => string_list(v, "report.replicates")?,
        None if axes.contains_key("seed") => vec!["seed".to_string()],
        None => Vec::new(),
    };
    if let Some(r) = replicates.iter().find(|r| !axes.contains_key(*r)) {
        return Err(format!("report.replicates: {r:?} is not an axis"));
    }
    Ok(Report {
        metrics,
        replicates,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Sweep> {
        Sweep::parse(text, Path::new("sweep.toml"))
    }

    fn message(text: &str) -> String {
        parse(text).expect_err("refused").to_string()
    }

    #[test]
    fn axes_fixed_and_report_are_read() {
        let s = parse(
            r#"
            name = "t"
            [axes]
            scene = ["thesis_room", "gen:office:7"]
            seed = { from = 1, to = 9, step = 4 }
            "--frontier" = ["thesis", "grid"]
            plots = [true, false]
            [fixed]
            max-sim-time = 60.0
            "#,
        )
        .unwrap();
        assert_eq!(s.name.as_deref(), Some("t"));
        assert_eq!(
            s.axes["seed"],
            vec![
                OptionValue::Int(1),
                OptionValue::Int(5),
                OptionValue::Int(9)
            ]
        );
        assert!(s.axes.contains_key("frontier"));
        assert_eq!(s.fixed["max-sim-time"].arg_text().as_deref(), Some("60"));
        assert_eq!(s.run_count(), Some(2 * 3 * 2 * 2));
        assert_eq!(s.report.replicates, vec!["seed"]);
        assert_eq!(s.report.metrics.len(), DEFAULT_METRICS.len());
        assert_eq!(s.configuration_axes(), vec!["frontier", "plots", "scene"]);
    }

    #[test]
    fn bad_files_are_refused_with_the_key_named() {
        assert!(message("[axes]\nseed = [1, 1]").contains("axes.seed lists 1 twice"));
        assert!(message("[axes]\nout = [\"a\"]").contains("sets --out itself"));
        assert!(message("[axes]\nseed = [1]\n[fixed]\nseed = 2").contains("both an axis"));
        assert!(message("[axes]\nseed = []").contains("no runs"));
        assert!(message("[axis]\nseed = [1]").contains("unknown key \"axis\""));
        assert!(message("[axes]\nseed = { from = 3, to = 1 }").contains("below from"));
        assert!(message("[axes]\nseed = [{ a = 1 }]").contains("a string, a number"));
        assert!(message("[axes]\n\"a b\" = [1]").contains("not a flag name"));
        assert!(
            message("[axes]\nseed = [1]\n[report]\nreplicates = [\"x\"]").contains("not an axis")
        );
        assert!(message("[axes]\nseed = [1, 2\n").contains("sweep.toml"));
        assert!(message("[axes]\nseed = { from = 0, to = 9999999999 }").contains("more than"));
        assert!(
            message("[axes]\na = { from = 1, to = 10000 }\nb = { from = 1, to = 10000 }")
                .contains("split the sweep")
        );
    }

    #[test]
    fn an_int_and_an_equal_float_are_the_same_value() {
        assert!(message("[axes]\nmax-sim-time = [60, 60.0]").contains("twice"));
    }
}
