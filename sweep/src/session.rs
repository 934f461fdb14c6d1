//! One `simx-sweep run`: a results directory, a shard, resume.
//!
//! The results directory holds a copy of the sweep file (`sweep.toml`, what
//! `merge` expands), one results file per shard (`results-I-of-N.jsonl`)
//! and the outputs of runs (`runs/<id>/`, removed once a run's line is
//! written unless kept).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::error::{io_err, Error, Result};
use crate::expand::{expand, Run};
use crate::interrupt::Interrupt;
use crate::progress::Progress;
use crate::results::{read_lines, results_files, ResultsFile};
use crate::runner::{done_ids, run_all, Outcome, RunConfig};
use crate::shard::Shard;
use crate::spec::Sweep;

/// The copy of the sweep file in a results directory.
pub const SWEEP_COPY: &str = "sweep.toml";

/// A shard's run: what it found done and what it did.
#[derive(Debug, Clone, PartialEq)]
pub struct ShardReport {
    /// The shard's runs.
    pub runs: u64,
    /// Of them, done before this start (in any results file).
    pub already_done: u64,
    /// What this start did.
    pub outcome: Outcome,
}

/// Make `dir` the results directory of `sweep`: create it and its copy of
/// the sweep file, or check that the copy there is the same sweep (the same
/// runs and report; `replace` overwrites a different one).
pub fn prepare_dir(sweep: &Sweep, dir: &Path, replace: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let copy = dir.join(SWEEP_COPY);
    if !copy.exists() || replace {
        let tmp = dir.join(format!(".{SWEEP_COPY}.{}", std::process::id()));
        std::fs::write(&tmp, &sweep.source).map_err(io_err(&tmp))?;
        let placed = if replace {
            std::fs::rename(&tmp, &copy)
        } else {
            // Several shards may start at once: the first link wins.
            let r = std::fs::hard_link(&tmp, &copy);
            let _ = std::fs::remove_file(&tmp);
            match r {
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
                r => r,
            }
        };
        placed.map_err(io_err(&copy))?;
        if replace {
            return Ok(());
        }
    }
    let there = Sweep::load(&copy)?;
    if same_sweep(&there, sweep) {
        return Ok(());
    }
    Err(Error::Sweep {
        path: sweep.path.clone(),
        message: format!(
            "{} holds results of a different sweep ({} differs in its runs or report); \
             give another --results directory, or --replace-sweep to make this file the \
             sweep (finished runs that are still in it are kept)",
            dir.display(),
            copy.display()
        ),
    })
}

/// Whether two sweep files mean the same runs and report.
fn same_sweep(a: &Sweep, b: &Sweep) -> bool {
    let ids = |s: &Sweep| expand(s).into_iter().map(|r| r.id).collect::<BTreeSet<_>>();
    a.report == b.report && a.name == b.name && ids(a) == ids(b)
}

/// The ids with an `Ok` line in any results file of `dir`.
pub fn done_in_dir(dir: &Path) -> Result<BTreeSet<String>> {
    let mut done = BTreeSet::new();
    for file in results_files(dir)? {
        done.extend(done_ids(&read_lines(&file)?));
    }
    Ok(done)
}

/// Run shard `shard` of `sweep` into `dir`, skipping runs done already.
pub fn run_shard(
    sweep: &Sweep,
    dir: &Path,
    shard: Shard,
    config: &RunConfig,
    interrupt: &Interrupt,
) -> Result<ShardReport> {
    let path = dir.join(shard.file_name());
    // Open (and lock) this shard's file first: it cuts a torn last line.
    let (mut file, _) = ResultsFile::open(&path)?;
    let done = done_in_dir(dir)?;
    let mine: Vec<Run> = expand(sweep)
        .into_iter()
        .filter(|r| shard.holds(r.index))
        .collect();
    let todo: Vec<Run> = mine
        .iter()
        .filter(|r| !done.contains(&r.id))
        .cloned()
        .collect();
    let already_done = (mine.len() - todo.len()) as u64;
    let progress = Progress::new(todo.len() as u64, already_done, config.quiet);
    let outcome = run_all(&todo, config, &mut file, progress, interrupt)?;
    Ok(ShardReport {
        runs: mine.len() as u64,
        already_done,
        outcome,
    })
}

/// Where runs' outputs go in a results directory.
pub fn outputs_dir(dir: &Path) -> PathBuf {
    dir.join("runs")
}
