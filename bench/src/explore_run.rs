//! One exploration of `simx-bench explore`: a `simx-explore` process, its
//! summary, and its peak resident memory.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use serde_json::{json, Value};

use crate::explore_fields::SUMMARY_FIELDS;

/// Exit codes of the explorer that mean it wrote its summary: 0 (ended by
/// its own rule) and 3 (`--max-sim-time` ran out), as `simx-sweep` counts them.
const FINISHED_EXITS: [i32; 2] = [0, 3];

/// How often the child's memory high-water mark is read.
const RSS_POLL: Duration = Duration::from_millis(5);

/// How much of a failed run's stderr its line keeps.
const ERROR_TAIL_BYTES: usize = 1000;

/// One exploration to run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Its place in the bench's list, from 0.
    pub index: usize,
    /// The scene as `--scene` takes it.
    pub scene: String,
    /// The explorer's seed.
    pub seed: u64,
    /// The explorer flags every run shares (`--frontier`, `--planner`, …).
    pub shared_args: Vec<String>,
}

/// What one exploration came to.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// Its JSON line (scene, seed, the summary's figures, peak memory).
    pub line: Value,
    /// Why it failed, if it did (then the line has no figures).
    pub error: Option<String>,
}

/// Run `spec` with the explorer `explore`, its outputs under `scratch`
/// (removed afterwards unless it failed).
pub fn run_one(explore: &Path, spec: &RunSpec, scratch: &Path) -> anyhow::Result<RunOutcome> {
    let out = scratch.join(format!("run-{}", spec.index));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let stderr_path = out.join("stderr.log");
    let stderr = std::fs::File::create(&stderr_path)
        .with_context(|| format!("cannot create {}", stderr_path.display()))?;
    let started = Instant::now();
    let child = Command::new(explore)
        .arg("--scene")
        .arg(&spec.scene)
        .arg("--seed")
        .arg(spec.seed.to_string())
        .args(&spec.shared_args)
        .arg("--out")
        .arg(&out)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .with_context(|| format!("cannot start {}", explore.display()))?;
    let (status, peak_rss_bytes) = wait_watching_memory(child)?;
    let process_s = started.elapsed().as_secs_f64();
    let mut line = json!({
        "index": spec.index,
        "scene": spec.scene,
        "seed": spec.seed,
        "exit_code": status.code(),
        "peak_rss_bytes": peak_rss_bytes,
        "process_s": process_s,
    });
    let summary = read_summary(&status, &out);
    let error = match summary {
        Ok(summary) => {
            copy_summary(&summary, &mut line);
            let _ = std::fs::remove_dir_all(&out);
            None
        }
        Err(why) => {
            line["error"] = Value::String(why.clone());
            Some(why)
        }
    };
    Ok(RunOutcome { line, error })
}

/// Wait for `child`, reading its memory high-water mark (`VmHWM` of
/// `/proc/PID/status`, the kernel's peak resident set size) every
/// [`RSS_POLL`] while it runs: the last figure read before it exits, or
/// `None` where `/proc` does not tell. What the process adds in its last
/// few milliseconds may be missed; an exploration's peak comes earlier.
fn wait_watching_memory(mut child: Child) -> anyhow::Result<(ExitStatus, Option<u64>)> {
    let status_file = PathBuf::from(format!("/proc/{}/status", child.id()));
    let mut peak = None;
    loop {
        if let Some(bytes) = high_water_mark(&status_file) {
            peak = Some(peak.map_or(bytes, |p: u64| p.max(bytes)));
        }
        if let Some(status) = child.try_wait().context("waiting for an exploration")? {
            return Ok((status, peak));
        }
        std::thread::sleep(RSS_POLL);
    }
}

/// `VmHWM` of a `/proc/PID/status` file, in bytes.
fn high_water_mark(status_file: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(status_file).ok()?;
    parse_vm_hwm(&text)
}

/// The `VmHWM:` line of a `/proc/PID/status` text (`VmHWM:  8123 kB`), in bytes.
pub fn parse_vm_hwm(text: &str) -> Option<u64> {
    let rest = text.lines().find_map(|l| l.strip_prefix("VmHWM:"))?;
    let kib = rest.trim().strip_suffix("kB")?.trim().parse::<u64>().ok()?;
    Some(kib * 1024)
}

/// The run's `summary.json`, or why there is none.
fn read_summary(status: &ExitStatus, out: &Path) -> Result<Value, String> {
    if !status.code().is_some_and(|c| FINISHED_EXITS.contains(&c)) {
        return Err(stderr_tail(&out.join("stderr.log"), status));
    }
    let path = out.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The summary's figures into `line`, under the same names.
fn copy_summary(summary: &Value, line: &mut Value) {
    for field in SUMMARY_FIELDS {
        line[field] = summary.get(field).cloned().unwrap_or(Value::Null);
    }
    line["frontier"] = summary.get("frontier").cloned().unwrap_or(Value::Null);
}

fn stderr_tail(path: &Path, status: &ExitStatus) -> String {
    let bytes = std::fs::read(path).unwrap_or_default();
    let from = bytes.len().saturating_sub(ERROR_TAIL_BYTES);
    let text = String::from_utf8_lossy(&bytes[from..]).trim().to_string();
    if text.is_empty() {
        format!("the explorer ended with {status} and printed nothing")
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_high_water_mark_is_read_in_bytes() {
        let text =
            "Name:\tsimx-explore\nVmPeak:\t  20000 kB\nVmHWM:\t    8123 kB\nVmRSS:\t 7000 kB\n";
        assert_eq!(parse_vm_hwm(text), Some(8123 * 1024));
        assert_eq!(parse_vm_hwm("VmRSS:\t 7000 kB\n"), None);
        assert_eq!(parse_vm_hwm("VmHWM:\t lots kB\n"), None);
    }

    #[test]
    fn this_process_has_a_high_water_mark() {
        let own = high_water_mark(Path::new("/proc/self/status"));
        assert!(own.is_some_and(|b| b > 100 * 1024), "{own:?}");
    }
}
