//! `simx-sweep slurm`: a script that submits a sweep to Slurm as a job
//! array (one task per shard) and a merge job after it
//! (`--dependency=afterok`).
//!
//! The script is run with `bash`, not given to `sbatch`: it calls `sbatch`
//! twice. `TASKS=2 bash sweep.sbatch` submits shard 2 again (a cancelled,
//! preempted or failed task) with a new merge that also waits for the
//! sweep's tasks still queued or running; the tasks skip the runs that are
//! done, so nothing is lost and nothing counted twice.

use std::fmt::Write;
use std::path::PathBuf;

use sha2::{Digest, Sha256};

use crate::expand::hex16;

/// What the batch script needs to know.
#[derive(Debug, Clone)]
pub struct SlurmParams {
    /// The `simx-sweep` binary the tasks run (absolute).
    pub sweep_bin: PathBuf,
    /// The sweep file (absolute).
    pub sweep_file: PathBuf,
    /// The results directory (absolute, on a file system every node sees).
    pub results: PathBuf,
    /// The explorer binary (absolute).
    pub explore: PathBuf,
    /// Shards, so tasks in the array.
    pub shards: u64,
    /// CPUs per task: explorations at once in each task.
    pub cpus_per_task: u32,
    /// Most tasks running at once (`--array=…%K`).
    pub max_parallel: Option<u64>,
    /// `--time` of each task.
    pub time: Option<String>,
    /// `--mem` of each task.
    pub mem: Option<String>,
    /// `--partition`.
    pub partition: Option<String>,
    /// More `sbatch` arguments, for both jobs (`--account=…`, `--qos=…`).
    pub extra: Vec<String>,
}

/// A word quoted for the shell: `'…'`, with `'` as `'\''`.
pub fn shell_quote(word: &str) -> String {
    format!("'{}'", word.replace('\'', "'\\''"))
}

fn quoted(p: &std::path::Path) -> String {
    shell_quote(&p.to_string_lossy())
}

/// The job name of a sweep's tasks (its merge is `NAME-merge`): the same
/// for every submission into one results directory.
pub fn job_name(params: &SlurmParams) -> String {
    let hash = hex16(&Sha256::digest(params.results.to_string_lossy().as_bytes()));
    format!("simx-sweep-{}", &hash[..8])
}

fn common_args(params: &SlurmParams) -> String {
    let mut s = String::new();
    if let Some(p) = &params.partition {
        s += &format!(" --partition={}", shell_quote(p));
    }
    if let Some(t) = &params.time {
        s += &format!(" --time={}", shell_quote(t));
    }
    for a in &params.extra {
        s += &format!(" {}", shell_quote(a));
    }
    s
}

/// The submission script.
pub fn batch_script(params: &SlurmParams) -> String {
    let last = params.shards - 1;
    let throttle = params
        .max_parallel
        .map_or(String::new(), |k| format!("%{k}"));
    let run = format!(
        "exec {} run {} --results {} --shard-count {} --explore {}",
        quoted(&params.sweep_bin),
        quoted(&params.sweep_file),
        quoted(&params.results),
        params.shards,
        quoted(&params.explore)
    );
    let merge = format!(
        "exec {} merge {}",
        quoted(&params.sweep_bin),
        quoted(&params.results)
    );
    let mem = params
        .mem
        .as_ref()
        .map_or(String::new(), |m| format!(" --mem={}", shell_quote(m)));
    let mut s = String::new();
    let _ = write!(
        s,
        r#"#!/bin/bash
# A simx-sweep sweep on Slurm, written by `simx-sweep slurm`.
#   bash THIS_FILE           submit the {shards} shards as one job array and the merge after them
#   TASKS=2 bash THIS_FILE   submit shard 2 again (cancelled, preempted, failed) and a merge
# Each task skips the runs already done: submitting again loses and repeats nothing.
# The tables and plots end up in {results}/merged/.
set -euo pipefail

NAME={name}
TASKS="${{TASKS:-0-{last}}}"
LOGS={logs}
mkdir -p "$LOGS"

# Jobs of this sweep still queued or running (the rest of an array one of whose
# tasks is submitted again): the new merge waits for them too.
active=$(squeue -h --name="$NAME" -o %F 2>/dev/null | sort -u | paste -sd: - || true)

array=$(sbatch --parsable --job-name="$NAME" --array="$TASKS{throttle}" \
  --cpus-per-task={cpus}{mem}{common} \
  --output="$LOGS/shard-%a-%A.out" \
  --wrap={run})
array=${{array%%;*}}

depend="afterok:$array"
if [ -n "$active" ]; then depend="$depend,afterany:$active"; fi
merge=$(sbatch --parsable --job-name="$NAME-merge" --dependency="$depend" \
  --kill-on-invalid-dep=yes --cpus-per-task=1{common} \
  --output="$LOGS/merge-%j.out" \
  --wrap={merge})
merge=${{merge%%;*}}

echo "$array $merge" >> "$LOGS/jobs"
echo "shards $TASKS: job array $array; merge: job $merge (after it); logs in $LOGS"
echo "array=$array merge=$merge"
"#,
        shards = params.shards,
        results = params.results.display(),
        name = shell_quote(&job_name(params)),
        logs = quoted(&params.results.join("slurm")),
        cpus = params.cpus_per_task,
        common = common_args(params),
        run = shell_quote(&run),
        merge = shell_quote(&merge),
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> SlurmParams {
        SlurmParams {
            sweep_bin: "/opt/simx/simx-sweep".into(),
            sweep_file: "/home/a b/sweep's.toml".into(),
            results: "/scratch/res".into(),
            explore: "/opt/simx/simx-explore".into(),
            shards: 4,
            cpus_per_task: 2,
            max_parallel: Some(2),
            time: Some("01:00:00".into()),
            mem: None,
            partition: Some("debug".into()),
            extra: vec!["--account=lab".into()],
        }
    }

    #[test]
    fn the_script_submits_an_array_then_a_merge() {
        let s = batch_script(&params());
        assert!(s.contains(r#"TASKS="${TASKS:-0-3}""#), "{s}");
        assert!(s.contains(r#"--array="$TASKS%2""#), "{s}");
        assert!(s.contains("--dependency=\"$depend\""), "{s}");
        assert!(s.contains(r#"depend="afterok:$array""#), "{s}");
        assert!(s.contains("--shard-count 4"), "{s}");
        assert!(
            s.contains("--partition='debug' --time='01:00:00' '--account=lab'"),
            "{s}"
        );
        let check = std::process::Command::new("bash")
            .arg("-n")
            .arg("-c")
            .arg(&s)
            .output()
            .expect("bash runs");
        assert!(
            check.status.success(),
            "{}",
            String::from_utf8_lossy(&check.stderr)
        );
    }

    #[test]
    fn quoting_survives_the_shell() {
        let word = "/home/a b/it's $HOME \"x\"";
        let out = std::process::Command::new("bash")
            .arg("-c")
            .arg(format!("printf %s {}", shell_quote(word)))
            .output()
            .unwrap();
        assert_eq!(String::from_utf8_lossy(&out.stdout), word);
        assert_eq!(job_name(&params()), job_name(&params()));
        assert!(job_name(&params()).starts_with("simx-sweep-"));
    }
}
