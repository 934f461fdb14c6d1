//! Joining the shards' results: every run exactly once, then grouped by
//! configuration.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::expand::{expand, Run};
use crate::results::{read_lines, results_files, ResultLine, Status};
use crate::spec::Sweep;

/// The results of a sweep, checked against its runs.
#[derive(Debug, Clone)]
pub struct Collected {
    /// Every run of the sweep, canonical order.
    pub runs: Vec<Run>,
    /// Each run's one `Ok` line, by id.
    pub ok: BTreeMap<String, ResultLine>,
    /// Runs with failed lines and no `Ok` one: the last failure, by id.
    pub failed: BTreeMap<String, ResultLine>,
    /// Runs with no line at all.
    pub missing: Vec<Run>,
    /// Runs with more than one `Ok` line, with how many.
    pub duplicates: BTreeMap<String, usize>,
    /// `Ok` lines whose id is not a run of the sweep.
    pub strays: usize,
}

impl Collected {
    /// Read every results file of `dir` against `sweep`'s runs.
    pub fn read(sweep: &Sweep, dir: &Path) -> Result<Collected> {
        let mut lines = Vec::new();
        for file in results_files(dir)? {
            lines.extend(read_lines(&file)?);
        }
        Ok(Collected::from_lines(expand(sweep), lines))
    }

    /// Check `lines` (in file order) against `runs`.
    pub fn from_lines(runs: Vec<Run>, lines: Vec<ResultLine>) -> Collected {
        let known: BTreeMap<&str, &Run> = runs.iter().map(|r| (r.id.as_str(), r)).collect();
        let mut ok = BTreeMap::new();
        let mut failed = BTreeMap::new();
        let mut duplicates = BTreeMap::new();
        let mut strays = 0;
        for line in lines {
            if !known.contains_key(line.id.as_str()) {
                strays += usize::from(line.status == Status::Ok);
                continue;
            }
            match line.status {
                Status::Failed => {
                    failed.insert(line.id.clone(), line);
                }
                Status::Ok => {
                    if ok.contains_key(&line.id) {
                        *duplicates.entry(line.id.clone()).or_insert(1) += 1;
                    } else {
                        ok.insert(line.id.clone(), line);
                    }
                }
            }
        }
        failed.retain(|id, _| !ok.contains_key(id));
        let missing = runs
            .iter()
            .filter(|r| !ok.contains_key(&r.id) && !failed.contains_key(&r.id))
            .cloned()
            .collect();
        Collected {
            runs,
            ok,
            failed,
            missing,
            duplicates,
            strays,
        }
    }

    /// An error naming the missing and duplicated runs, if there are any.
    pub fn check(&self) -> Result<()> {
        if self.missing.is_empty() && self.duplicates.is_empty() {
            return Ok(());
        }
        let mut text = String::new();
        if !self.missing.is_empty() {
            text += &format!(
                "{} of {} runs missing:\n",
                self.missing.len(),
                self.runs.len()
            );
            for r in self.missing.iter().take(50) {
                text += &format!("  {} #{} {}\n", r.id, r.index, r.args().join(" "));
            }
            if self.missing.len() > 50 {
                text += &format!("  … and {} more\n", self.missing.len() - 50);
            }
        }
        if !self.duplicates.is_empty() {
            text += &format!("{} runs counted more than once:\n", self.duplicates.len());
            for (id, n) in &self.duplicates {
                text += &format!("  {id}: {n} lines\n");
            }
        }
        text += "(run the missing shards again, or merge --partial)";
        Err(Error::Incomplete(text))
    }

    /// The configurations: runs grouped by their values of the
    /// configuration axes, in the canonical order of their first runs.
    pub fn configurations(&self, sweep: &Sweep) -> Vec<Configuration> {
        let axes = sweep.configuration_axes();
        let mut groups: Vec<Configuration> = Vec::new();
        let mut by_label: BTreeMap<String, usize> = BTreeMap::new();
        for run in &self.runs {
            let label = run.label(&axes);
            let k = *by_label.entry(label.clone()).or_insert_with(|| {
                groups.push(Configuration {
                    label,
                    runs: Vec::new(),
                });
                groups.len() - 1
            });
            groups[k].runs.push(run.clone());
        }
        for g in &mut groups {
            g.runs.sort_by(|a, b| a.id.cmp(&b.id));
        }
        groups
    }

    /// A metric of a run: its `Ok` line's summary field, if a number.
    pub fn metric(&self, run_id: &str, metric: &str) -> Option<f64> {
        self.ok.get(run_id)?.summary.as_ref()?.get(metric)?.as_f64()
    }
}

/// Runs that differ only in their replicate axes (the seed).
#[derive(Debug, Clone)]
pub struct Configuration {
    /// `axis=value, …` of the configuration axes (empty for one).
    pub label: String,
    /// Its runs, sorted by id.
    pub runs: Vec<Run>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::tests::line;

    fn runs() -> Vec<Run> {
        let sweep = Sweep::parse(
            "[axes]\nseed = [1, 2, 3]\nfrontier = [\"thesis\", \"grid\"]",
            Path::new("s.toml"),
        )
        .unwrap();
        expand(&sweep)
    }

    #[test]
    fn missing_failed_and_duplicated_runs_are_named() {
        let runs = runs();
        let id = |k: usize| runs[k].id.clone();
        let lines = vec![
            line(&id(0), Status::Ok),
            line(&id(1), Status::Failed),
            line(&id(2), Status::Failed),
            line(&id(2), Status::Ok), // failed, then done on a retry
            line(&id(3), Status::Ok),
            line(&id(3), Status::Ok), // twice
            line("0123456789abcdef", Status::Ok),
        ];
        let c = Collected::from_lines(runs.clone(), lines);
        assert_eq!(c.ok.len(), 3);
        assert_eq!(c.failed.keys().collect::<Vec<_>>(), [&id(1)]);
        assert_eq!(
            c.missing.iter().map(|r| r.index).collect::<Vec<_>>(),
            [4, 5]
        );
        assert_eq!(c.duplicates.get(&id(3)), Some(&2));
        assert_eq!(c.strays, 1);
        let e = c.check().unwrap_err().to_string();
        assert!(e.contains("2 of 6 runs missing"), "{e}");
        assert!(
            e.contains(&format!("{} #4 --frontier grid --seed 2", id(4))),
            "{e}"
        );
        assert!(e.contains(&format!("{}: 2 lines", id(3))), "{e}");
    }

    #[test]
    fn a_complete_sweep_passes_and_groups_by_configuration() {
        let runs = runs();
        let lines = runs.iter().rev().map(|r| line(&r.id, Status::Ok)).collect();
        let c = Collected::from_lines(runs, lines);
        c.check().unwrap();
        let sweep = Sweep::parse(
            "[axes]\nseed = [1, 2, 3]\nfrontier = [\"thesis\", \"grid\"]",
            Path::new("s.toml"),
        )
        .unwrap();
        let groups = c.configurations(&sweep);
        let labels: Vec<_> = groups.iter().map(|g| g.label.as_str()).collect();
        assert_eq!(labels, ["frontier=thesis", "frontier=grid"]);
        assert!(groups.iter().all(|g| g.runs.len() == 3));
        assert_eq!(c.metric(&groups[0].runs[0].id, "coverage"), Some(0.5));
    }
}
