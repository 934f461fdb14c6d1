//! The merged tables: `table.md` (one table per configuration), `table.csv`
//! (the same figures, one row per configuration and metric) and `runs.csv`
//! (one row per run, sorted by id).
//!
//! Numbers have a fixed format and rows a fixed order, so that the same
//! runs give the same bytes however they were sharded.

use std::collections::BTreeSet;
use std::fmt::Write;

use crate::merge::{Collected, Configuration};
use crate::spec::Sweep;
use crate::stats::Stats;

/// One configuration's figures for one metric.
#[derive(Debug, Clone)]
pub struct Row<'a> {
    /// The configuration.
    pub configuration: &'a Configuration,
    /// The metric's name.
    pub metric: &'a str,
    /// Its figures; `None` when no run has the metric.
    pub stats: Option<Stats>,
    /// The configuration's runs with an `Ok` line.
    pub finished: usize,
}

/// Every configuration × metric, in order.
pub fn rows<'a>(
    sweep: &'a Sweep,
    collected: &Collected,
    groups: &'a [Configuration],
) -> Vec<Row<'a>> {
    let mut rows = Vec::new();
    for g in groups {
        let finished = g
            .runs
            .iter()
            .filter(|r| collected.ok.contains_key(&r.id))
            .count();
        for metric in &sweep.report.metrics {
            let values: Vec<f64> = g
                .runs
                .iter()
                .filter_map(|r| collected.metric(&r.id, metric))
                .collect();
            rows.push(Row {
                configuration: g,
                metric,
                stats: Stats::of(&values),
                finished,
            });
        }
    }
    rows
}

/// Significant digits in `table.md`.
const SIGNIFICANT: i32 = 4;

/// A number as `table.md` prints it: 4 significant digits (at least 4
/// decimals below 1, none dropped above), no `-0`.
pub fn number(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    // The decade of |x| by comparison, not by a logarithm: exact.
    let (mut exponent, mut decade) = (0i32, 1.0f64);
    let a = x.abs();
    if a > 0.0 {
        while a >= decade * 10.0 {
            decade *= 10.0;
            exponent += 1;
        }
        while a < decade && exponent > -300 {
            decade /= 10.0;
            exponent -= 1;
        }
    }
    let decimals = (SIGNIFICANT - 1 - exponent)
        .clamp(0, 12)
        .max(if a < 1.0 { 4 } else { 0 }) as usize;
    let s = format!("{x:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A number as the CSV files print it: the shortest text that reads back
/// as the same `f64`.
pub fn exact(x: f64) -> String {
    x.to_string()
}

fn opt(x: Option<f64>, format: fn(f64) -> String) -> String {
    x.map_or(String::new(), format)
}

/// `table.md`.
pub fn markdown(sweep: &Sweep, collected: &Collected, groups: &[Configuration]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", sweep.name.as_deref().unwrap_or("simx-sweep"));
    let over = if sweep.report.replicates.is_empty() {
        "one run per configuration".to_string()
    } else {
        format!("statistics over {}", sweep.report.replicates.join(", "))
    };
    let _ = writeln!(
        s,
        "{} runs ({} finished, {} failed) in {} configurations; {over}; 95 % interval of \
         the mean by Student's t.\n",
        collected.runs.len(),
        collected.ok.len(),
        collected.failed.len(),
        groups.len()
    );
    let _ = writeln!(s, "{}\n", provenance(collected));
    let all = rows(sweep, collected, groups);
    for g in groups {
        let title = if g.label.is_empty() {
            "all runs"
        } else {
            &g.label
        };
        let finished = g
            .runs
            .iter()
            .filter(|r| collected.ok.contains_key(&r.id))
            .count();
        let _ = writeln!(
            s,
            "## {title}\n\n{} runs, {finished} finished.\n",
            g.runs.len()
        );
        s += "| metric | n | mean | sd | 95 % interval | median | min | max |\n";
        s += "|---|--:|--:|--:|:-:|--:|--:|--:|\n";
        for row in all.iter().filter(|r| std::ptr::eq(r.configuration, g)) {
            s += &markdown_row(row);
        }
        s += "\n";
    }
    s
}

fn markdown_row(row: &Row) -> String {
    let Some(st) = &row.stats else {
        return format!("| {} | 0/{} | | | | | | |\n", row.metric, row.finished);
    };
    let ci = st.ci95.map_or(String::new(), |(lo, hi)| {
        format!("{} – {}", number(lo), number(hi))
    });
    format!(
        "| {} | {}/{} | {} | {} | {ci} | {} | {} | {} |\n",
        row.metric,
        st.n,
        row.finished,
        number(st.mean),
        opt(st.sd, number),
        number(st.median),
        number(st.min),
        number(st.max)
    )
}

/// What made the runs: explorer binaries, record formats, scene versions.
fn provenance(collected: &Collected) -> String {
    let mut explorers = BTreeSet::new();
    let mut records = BTreeSet::new();
    let mut scenes = BTreeSet::new();
    for line in collected.ok.values() {
        let v = &line.versions;
        explorers.insert(match &v.explorer {
            Some(version) => format!("{} ({version})", v.explorer_sha256),
            None => v.explorer_sha256.clone(),
        });
        records.insert(
            v.record_format
                .as_ref()
                .map_or("not reported".into(), |r| r.to_string()),
        );
        scenes.insert(v.scene.clone().unwrap_or_else(|| "not reported".into()));
    }
    let list = |set: &BTreeSet<String>| set.iter().cloned().collect::<Vec<_>>().join(", ");
    let mut s = format!(
        "Explorer {}; record format {}; scene versions {}.",
        list(&explorers),
        list(&records),
        list(&scenes)
    );
    if explorers.len() > 1 {
        s += &format!(
            "\n\n**Warning: the runs come from {} different explorer binaries.**",
            explorers.len()
        );
    }
    s
}

/// A CSV field, quoted when it needs to be.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// `table.csv`.
pub fn csv(sweep: &Sweep, collected: &Collected, groups: &[Configuration]) -> String {
    let axes = sweep.configuration_axes();
    let mut s = String::from("configuration");
    for a in &axes {
        s += &format!(",{}", csv_field(a));
    }
    s += ",metric,n,finished,mean,sd,ci95_low,ci95_high,min,q1,median,q3,max\n";
    for row in rows(sweep, collected, groups) {
        let run = &row.configuration.runs[0];
        s += &csv_field(&row.configuration.label);
        for a in &axes {
            s += &format!(",{}", csv_field(&run.options[*a].display()));
        }
        let figures = match &row.stats {
            None => format!("0,{},,,,,,,,,", row.finished),
            Some(st) => format!(
                "{},{},{},{},{},{},{},{},{},{},{}",
                st.n,
                row.finished,
                exact(st.mean),
                opt(st.sd, exact),
                opt(st.ci95.map(|c| c.0), exact),
                opt(st.ci95.map(|c| c.1), exact),
                exact(st.min),
                exact(st.q1),
                exact(st.median),
                exact(st.q3),
                exact(st.max)
            ),
        };
        s += &format!(",{},{figures}\n", csv_field(row.metric));
    }
    s
}

/// `runs.csv`: every run, sorted by id, with its axes, status and metrics.
pub fn runs_csv(sweep: &Sweep, collected: &Collected) -> String {
    let axes: Vec<&String> = sweep.axes.keys().collect();
    let mut s = String::from("id,index");
    for a in &axes {
        s += &format!(",{}", csv_field(a));
    }
    s += ",status";
    for m in &sweep.report.metrics {
        s += &format!(",{}", csv_field(m));
    }
    s += "\n";
    let mut runs: Vec<_> = collected.runs.iter().collect();
    runs.sort_by(|a, b| a.id.cmp(&b.id));
    for run in runs {
        let status = if collected.ok.contains_key(&run.id) {
            "ok"
        } else if collected.failed.contains_key(&run.id) {
            "failed"
        } else {
            "missing"
        };
        s += &format!("{},{}", run.id, run.index);
        for a in &axes {
            s += &format!(",{}", csv_field(&run.options[*a].display()));
        }
        s += &format!(",{status}");
        for m in &sweep.report.metrics {
            s += &format!(",{}", opt(collected.metric(&run.id, m), exact));
        }
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::expand::expand;
    use crate::results::{tests::line, Status};

    fn merged(order: &[usize]) -> (String, String, String) {
        let sweep = Sweep::parse(
            "name = \"t\"\n[axes]\nseed = [1, 2, 3]\nscene = [\"a\", \"b,c\"]\n[report]\nmetrics = [\"coverage\", \"t90_s\"]",
            Path::new("s.toml"),
        )
        .unwrap();
        let runs = expand(&sweep);
        let lines = order
            .iter()
            .map(|&k| {
                let mut l = line(&runs[k].id, Status::Ok);
                let t90 = if k == 0 {
                    serde_json::Value::Null
                } else {
                    (100.0 * k as f64).into()
                };
                l.summary =
                    Some(serde_json::json!({"coverage": 0.9 + 0.01 * k as f64, "t90_s": t90}));
                l
            })
            .collect();
        let c = Collected::from_lines(runs, lines);
        let groups = c.configurations(&sweep);
        (
            markdown(&sweep, &c, &groups),
            csv(&sweep, &c, &groups),
            runs_csv(&sweep, &c),
        )
    }

    #[test]
    fn tables_do_not_depend_on_the_order_of_lines() {
        let a = merged(&[0, 1, 2, 3, 4, 5]);
        let b = merged(&[5, 3, 1, 0, 2, 4]);
        assert_eq!(a, b);
        let (md, csv, runs) = a;
        assert!(md.contains("## scene=a\n\n3 runs, 3 finished."), "{md}");
        // Run 0 never reached 90 %: T90 over 2 of the 3 runs.
        assert!(md.contains("| t90_s | 2/3 | 150.0 |"), "{md}");
        assert!(
            csv.contains("\"scene=b,c\",\"b,c\",coverage,3,3,0.94"),
            "{csv}"
        );
        assert_eq!(runs.lines().count(), 7);
        assert!(runs.starts_with("id,index,scene,seed,status,coverage,t90_s\n"));
    }

    #[test]
    fn numbers_have_one_form() {
        assert_eq!(number(-0.0), "0.0000");
        assert_eq!(number(-0.00001234), "-0.00001234");
        assert_eq!(number(0.00023456), "0.0002346");
        assert_eq!(number(-0.5), "-0.5000");
        assert_eq!(number(4.95543), "4.955");
        assert_eq!(number(1234.5678), "1235");
        assert_eq!(number(150.0), "150.0");
        assert_eq!(exact(2.0 / 3.0), "0.6666666666666666");
        assert_eq!(exact(60.0), "60");
    }
}
