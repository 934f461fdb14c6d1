//! Shards: a stable partition of a sweep's runs for a job array.
//!
//! Shard `I` of `N` (`I` from 0) holds the runs whose canonical index is `I`
//! modulo `N`: the shards' sizes differ by one at most, and each shard draws
//! from every part of the sweep (every scene, every frontier rule), so the
//! array's tasks take about as long as each other.

use crate::error::{Error, Result};

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// From 0 to `count - 1`.
    pub index: u64,
    /// How many shards the sweep is cut into, at least 1.
    pub count: u64,
}

/// The whole sweep as one shard.
pub const WHOLE: Shard = Shard { index: 0, count: 1 };

impl Shard {
    /// A checked shard.
    pub fn new(index: u64, count: u64) -> Result<Shard> {
        if count == 0 {
            return Err(Error::Shard("the shard count must be at least 1".into()));
        }
        if index >= count {
            return Err(Error::Shard(format!(
                "shard {index} of {count}: shards are numbered 0 to {} (a Slurm array \
                 for {count} shards is --array=0-{})",
                count - 1,
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }

    /// `I/N`, as `--shard` takes it.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || Error::Shard(format!("{text:?}: expected I/N, as 0/4"));
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        Shard::new(
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        )
    }

    /// The shard a job array's task is, from its environment (`env` looks a
    /// variable up): Slurm's `SLURM_ARRAY_TASK_ID` with the count from
    /// `count` or else `SLURM_ARRAY_TASK_COUNT`, or Kubernetes'
    /// `JOB_COMPLETION_INDEX` with `count` (its Job's `completions`), which
    /// Kubernetes does not put in the environment. `None` outside an array.
    pub fn from_env(
        env: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
    ) -> Result<Option<Shard>> {
        let number = |var: &str| -> Result<Option<u64>> {
            match env(var) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| Error::Shard(format!("{var}={v:?} is not a number"))),
            }
        };
        if let Some(task) = number("SLURM_ARRAY_TASK_ID")? {
            let count = match count {
                Some(c) => c,
                None => number("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                    Error::Shard(
                        "SLURM_ARRAY_TASK_ID is set but not the count: give --shard-count".into(),
                    )
                })?,
            };
            return Shard::new(task, count).map(Some);
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = count.ok_or_else(|| {
                Error::Shard(
                    "JOB_COMPLETION_INDEX is set: give --shard-count (the Job's completions)"
                        .into(),
                )
            })?;
            return Shard::new(index, count).map(Some);
        }
        match count {
            Some(_) => Err(Error::Shard(
                "--shard-count without SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX: give --shard I/N".into(),
            )),
            None => Ok(None),
        }
    }

    /// Whether the run with canonical index `run_index` is in this shard.
    pub fn holds(&self, run_index: u64) -> bool {
        run_index % self.count == self.index
    }

    /// The name of this shard's results file.
    pub fn file_name(&self) -> String {
        format!("results-{}-of-{}.jsonl", self.index, self.count)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k: &str| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn shards_partition_the_runs_evenly() {
        for count in 1..=7u64 {
            let shards: Vec<Shard> = (0..count).map(|i| Shard::new(i, count).unwrap()).collect();
            let mut sizes = vec![0u64; count as usize];
            for run in 0..100u64 {
                let owners: Vec<_> = shards.iter().filter(|s| s.holds(run)).collect();
                assert_eq!(owners.len(), 1, "run {run} of {count} shards");
                sizes[owners[0].index as usize] += 1;
            }
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "{sizes:?}");
        }
    }

    #[test]
    fn shard_text_is_checked() {
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { index: 2, count: 4 });
        assert!(Shard::parse("4/4")
            .unwrap_err()
            .to_string()
            .contains("--array=0-3"));
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("1").is_err());
        assert!(Shard::parse("a/2").is_err());
    }

    #[test]
    fn the_shard_comes_from_slurm_or_kubernetes() {
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(
            Shard::from_env(&slurm, None).unwrap(),
            Some(Shard { index: 3, count: 4 })
        );
        // A task resubmitted alone (--array=3) counts 1 task: the count given wins.
        let again = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "1"),
        ]);
        assert_eq!(
            Shard::from_env(&again, Some(4)).unwrap(),
            Some(Shard { index: 3, count: 4 })
        );
        assert!(Shard::from_env(&again, None).is_err());
        let k8s = env(&[("JOB_COMPLETION_INDEX", "1")]);
        assert_eq!(
            Shard::from_env(&k8s, Some(2)).unwrap(),
            Some(Shard { index: 1, count: 2 })
        );
        assert!(Shard::from_env(&k8s, None)
            .unwrap_err()
            .to_string()
            .contains("--shard-count"));
        assert_eq!(Shard::from_env(env(&[]), None).unwrap(), None);
        assert!(Shard::from_env(env(&[]), Some(4)).is_err());
        assert!(Shard::from_env(env(&[("SLURM_ARRAY_TASK_ID", "x")]), Some(4)).is_err());
    }
}
