//! Running a shard's runs, several at once, one explorer process each.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use sha2::{Digest, Sha256};

use crate::error::{io_err, Error, Result};
use crate::expand::{hex16, Run};
use crate::explorer::Explorer;
use crate::interrupt::Interrupt;
use crate::progress::Progress;
use crate::results::{ResultLine, ResultsFile, Status, Versions};
use crate::spec::OptionValue;

/// Exit codes of the explorer that mean it wrote its summary: 0 (ended by
/// its own rule) and 3 (`--max-sim-time` ran out).
const FINISHED_EXITS: [i32; 2] = [0, 3];

/// How much of a failed run's stderr its result line keeps.
const ERROR_TAIL_BYTES: usize = 2000;

/// How to run a shard.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// The explorer.
    pub explorer: Explorer,
    /// Explorations at once.
    pub jobs: usize,
    /// The explorers' working directory (the sweep file's, so that scene
    /// files are found relative to it).
    pub cwd: PathBuf,
    /// Where each run's `--out` goes: `runs/<id>/` under the results.
    pub outputs: PathBuf,
    /// Keep a finished run's outputs (maps, trajectory); else they are
    /// removed once its line is written. A failed run's are kept.
    pub keep_outputs: bool,
    /// Stop starting runs after this many failures.
    pub max_failures: Option<u64>,
    /// Draw no progress line.
    pub quiet: bool,
}

/// What a shard's run came to.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Runs that finished well this time.
    pub done: u64,
    /// Runs that failed this time (their lines say why).
    pub failed: u64,
    /// Runs not started or not finished (an interrupt, too many failures).
    pub left: u64,
    /// The signal that stopped the shard, if any.
    pub signal: Option<i32>,
    /// Seconds the explorations took, added up.
    pub exploration_s: f64,
    /// Wall-clock seconds of the whole shard.
    pub wall_s: f64,
}

struct Shared<'a> {
    runs: &'a [Run],
    next: AtomicUsize,
    config: &'a RunConfig,
    file: Mutex<&'a mut ResultsFile>,
    progress: Mutex<Progress>,
    interrupt: &'a Interrupt,
    first_error: Mutex<Option<Error>>,
    exploration_s: Mutex<f64>,
}

/// Run `runs` (none of them done yet), appending a line per finished run
/// to `file`.
pub fn run_all(
    runs: &[Run],
    config: &RunConfig,
    file: &mut ResultsFile,
    mut progress: Progress,
    interrupt: &Interrupt,
) -> Result<Outcome> {
    std::fs::create_dir_all(&config.outputs).map_err(io_err(&config.outputs))?;
    progress.draw();
    let started = Instant::now();
    let shared = Shared {
        runs,
        next: AtomicUsize::new(0),
        config,
        file: Mutex::new(file),
        progress: Mutex::new(progress),
        interrupt,
        first_error: Mutex::new(None),
        exploration_s: Mutex::new(0.0),
    };
    std::thread::scope(|s| {
        for _ in 0..config.jobs.max(1) {
            s.spawn(|| worker(&shared));
        }
    });
    if let Some(e) = lock(&shared.first_error).take() {
        return Err(e);
    }
    let exploration_s = *lock(&shared.exploration_s);
    let mut progress = shared
        .progress
        .into_inner()
        .unwrap_or_else(|e| e.into_inner());
    progress.finish();
    let (done, failed) = progress.counts();
    Ok(Outcome {
        done,
        failed,
        left: runs.len() as u64 - done - failed,
        signal: interrupt.signal(),
        exploration_s,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn worker(shared: &Shared) {
    loop {
        if shared.interrupt.signal().is_some() || lock(&shared.first_error).is_some() {
            return;
        }
        if let Some(max) = shared.config.max_failures {
            if lock(&shared.progress).counts().1 >= max {
                return;
            }
        }
        let k = shared.next.fetch_add(1, Ordering::SeqCst);
        let Some(run) = shared.runs.get(k) else {
            return;
        };
        let line = match execute(run, shared.config, shared.interrupt) {
            Ok(Some(line)) => line,
            Ok(None) => return,
            Err(e) => {
                lock(&shared.first_error).get_or_insert(e);
                return;
            }
        };
        let ok = line.status == Status::Ok;
        *lock(&shared.exploration_s) += line.wall_s;
        if let Err(e) = lock(&shared.file).append(&line) {
            lock(&shared.first_error).get_or_insert(e);
            return;
        }
        if ok && !shared.config.keep_outputs {
            let _ = std::fs::remove_dir_all(shared.config.outputs.join(&run.id));
        }
        lock(&shared.progress).finished(ok);
    }
}

/// Run one exploration; `None` if the shard was interrupted meanwhile.
fn execute(run: &Run, config: &RunConfig, interrupt: &Interrupt) -> Result<Option<ResultLine>> {
    let out = config.outputs.join(&run.id);
    if out.exists() {
        // What a killed attempt left.
        std::fs::remove_dir_all(&out).map_err(io_err(&out))?;
    }
    std::fs::create_dir_all(&out).map_err(io_err(&out))?;
    let stderr_path = out.join("stderr.log");
    let stderr = std::fs::File::create(&stderr_path).map_err(io_err(&stderr_path))?;
    let started = Instant::now();
    let mut child = Command::new(&config.explorer.path)
        .args(placed_args(run, &out))
        .arg("--out")
        .arg(&out)
        .current_dir(&config.cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .map_err(|e| {
            Error::Explorer(format!(
                "cannot start {}: {e}",
                config.explorer.path.display()
            ))
        })?;
    if !interrupt.started(child.id()) {
        let _ = child.kill();
        let _ = child.wait();
        return Ok(None);
    }
    let status = child.wait();
    interrupt.ended(child.id());
    let wall_s = started.elapsed().as_secs_f64();
    let status = status.map_err(|e| Error::Explorer(format!("waiting for an exploration: {e}")))?;
    if interrupt.signal().is_some() || killed(&status) {
        // Not the run's fault: run it again next time rather than record it.
        return Ok(None);
    }
    Ok(Some(result_line(run, config, status, &out, wall_s)))
}

/// The run's arguments with `{id}` and `{out}` in values replaced by its
/// id and its output directory (`record = "{out}/run.rec"` gives each run
/// a record of its own); the run's id hashes the text as written.
pub fn placed_args(run: &Run, out: &Path) -> Vec<String> {
    let out = out.to_string_lossy();
    run.args()
        .into_iter()
        .map(|a| a.replace("{id}", &run.id).replace("{out}", &out))
        .collect()
}

fn killed(status: &ExitStatus) -> bool {
    use std::os::unix::process::ExitStatusExt;
    status.signal().is_some()
}

fn result_line(
    run: &Run,
    config: &RunConfig,
    status: ExitStatus,
    out: &Path,
    wall_s: f64,
) -> ResultLine {
    let code = status.code();
    let finished = code.is_some_and(|c| FINISHED_EXITS.contains(&c));
    let summary_path = out.join("summary.json");
    let summary = if finished {
        std::fs::read_to_string(&summary_path)
            .map_err(|e| format!("{}: {e}", summary_path.display()))
            .and_then(|t| {
                serde_json::from_str::<serde_json::Value>(&t)
                    .map_err(|e| format!("{}: {e}", summary_path.display()))
            })
    } else {
        Err(stderr_tail(&out.join("stderr.log")))
    };
    let versions = versions(run, config, summary.as_ref().ok());
    let (status, summary, error) = match summary {
        Ok(s) => (Status::Ok, Some(s), None),
        Err(e) => (Status::Failed, None, Some(e)),
    };
    ResultLine {
        id: run.id.clone(),
        index: run.index,
        options: json_options(&run.options),
        status,
        exit_code: code,
        summary,
        versions,
        error,
        host: hostname(),
        wall_s,
    }
}

/// The options as JSON values, by flag name.
pub fn json_options(
    options: &BTreeMap<String, OptionValue>,
) -> BTreeMap<String, serde_json::Value> {
    options
        .iter()
        .map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or_default()))
        .collect()
}

fn versions(run: &Run, config: &RunConfig, summary: Option<&serde_json::Value>) -> Versions {
    let field = |name: &str| {
        summary
            .and_then(|s| s.get(name))
            .filter(|v| !v.is_null())
            .cloned()
    };
    let scene = field("scene_version")
        .map(|v| v.as_str().map_or(v.to_string(), String::from))
        .or_else(|| scene_file_hash(run, &config.cwd));
    Versions {
        explorer_sha256: config.explorer.sha256.clone(),
        explorer: config.explorer.version.clone(),
        scene,
        record_format: field("record_version").or_else(|| field("record_format_version")),
    }
}

/// `sha256:…` of the run's scene when `--scene` names a file.
fn scene_file_hash(run: &Run, cwd: &Path) -> Option<String> {
    let OptionValue::Text(scene) = run.options.get("scene")? else {
        return None;
    };
    let path = cwd.join(scene);
    let bytes = std::fs::read(path.is_file().then_some(path)?).ok()?;
    Some(format!("sha256:{}", hex16(&Sha256::digest(&bytes))))
}

fn stderr_tail(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_default();
    let from = bytes.len().saturating_sub(ERROR_TAIL_BYTES);
    let text = String::from_utf8_lossy(&bytes[from..]).trim().to_string();
    if text.is_empty() {
        "the explorer failed and printed nothing".into()
    } else {
        text
    }
}

/// This machine's name.
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .filter(|h| !h.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// The ids of runs with an `Ok` line among `lines`.
pub fn done_ids<'a>(lines: impl IntoIterator<Item = &'a ResultLine>) -> BTreeSet<String> {
    lines
        .into_iter()
        .filter(|l| l.status == Status::Ok)
        .map(|l| l.id.clone())
        .collect()
}

/// The explorations to run at once: `SLURM_CPUS_PER_TASK` in a Slurm job,
/// else the cores this process may use.
pub fn default_jobs(env: impl Fn(&str) -> Option<String>) -> usize {
    env("SLURM_CPUS_PER_TASK")
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_give_each_run_its_own_paths() {
        let mut options = BTreeMap::new();
        options.insert(
            "record".to_string(),
            OptionValue::Text("{out}/run.rec".into()),
        );
        options.insert("seed".to_string(), OptionValue::Int(3));
        let run = Run::new(0, options);
        let args = placed_args(&run, Path::new("/r/runs/x"));
        assert_eq!(args, ["--record", "/r/runs/x/run.rec", "--seed", "3"]);
    }
}
