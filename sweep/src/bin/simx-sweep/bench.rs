//! `simx-sweep bench FILE`: how much of the machine a sweep keeps busy, and
//! what simx-sweep adds to the explorations' own time.
//!
//! It times the sweep's runs one after another as plain `simx-explore`
//! processes (the baseline: the explorations' own time), then the same runs
//! through `simx-sweep run` with each `--jobs` count, each into a fresh
//! results directory. Figures go to stderr, one JSON object to stdout.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{bail, Context};
use serde_json::json;
use simx_sweep::expand::expand;
use simx_sweep::explorer::Explorer;
use simx_sweep::interrupt::Interrupt;
use simx_sweep::runner::RunConfig;
use simx_sweep::session::{outputs_dir, prepare_dir, run_shard};
use simx_sweep::shard::WHOLE;
use simx_sweep::spec::Sweep;

use crate::args::Flags;

/// Time the runs one at a time, without simx-sweep; seconds.
fn baseline(sweep: &Sweep, explorer: &Explorer, scratch: &Path) -> anyhow::Result<f64> {
    let started = Instant::now();
    for run in expand(sweep) {
        let out = scratch.join(&run.id);
        let status = Command::new(&explorer.path)
            .args(run.args())
            .arg("--out")
            .arg(&out)
            .current_dir(sweep.path.parent().unwrap_or(Path::new(".")))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .context("running the explorer")?;
        if !matches!(status.code(), Some(0 | 3)) {
            bail!(
                "run {} ({}) failed: {status}",
                run.index,
                run.args().join(" ")
            );
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    Ok(started.elapsed().as_secs_f64())
}

/// Run the sweep with `jobs` explorations at once into a fresh `dir`;
/// its figures as JSON.
fn time_sweep(
    sweep: &Sweep,
    explorer: &Explorer,
    jobs: usize,
    dir: &Path,
) -> anyhow::Result<serde_json::Value> {
    let config = RunConfig {
        explorer: explorer.clone(),
        jobs,
        cwd: sweep.path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        outputs: outputs_dir(dir),
        keep_outputs: false,
        max_failures: None,
        quiet: true,
    };
    prepare_dir(sweep, dir, false)?;
    let started = Instant::now();
    let report = run_shard(sweep, dir, WHOLE, &config, &Interrupt::new())?;
    let wall = started.elapsed().as_secs_f64();
    let o = report.outcome;
    if o.failed > 0 || o.left > 0 {
        bail!("--jobs {jobs}: {} runs failed, {} left", o.failed, o.left);
    }
    let runs = report.runs as f64;
    let busy = o.exploration_s / (wall * jobs as f64);
    eprintln!(
        "bench: --jobs {jobs}: {wall:.2} s, {:.3} runs/s, explorations {:.2} s, cores busy {:.1} %",
        runs / wall,
        o.exploration_s,
        100.0 * busy
    );
    Ok(
        json!({"jobs": jobs, "wall_s": wall, "runs_per_s": runs / wall,
        "exploration_s": o.exploration_s, "busy": busy}),
    )
}

/// `simx-sweep bench FILE [--jobs 1,2] [--explore BIN] [--no-baseline]`.
pub fn bench(mut flags: Flags) -> anyhow::Result<i32> {
    let file = std::path::absolute(PathBuf::from(flags.positional("FILE")?))?;
    let sweep = Sweep::load(&file)?;
    let jobs: Vec<usize> = match flags.value("--jobs")? {
        Some(list) => list
            .split(',')
            .map(|j| j.trim().parse().with_context(|| format!("--jobs {list:?}")))
            .collect::<anyhow::Result<_>>()?,
        None => vec![1, 2],
    };
    let explore = flags.value("--explore")?.map(PathBuf::from);
    let no_baseline = flags.switch("--no-baseline");
    flags.finish()?;
    let explorer = Explorer::locate(explore.as_deref())?;
    let runs = sweep.run_count().unwrap_or(0);
    let scratch = std::env::temp_dir().join(format!("simx-sweep-bench-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    let base = if no_baseline {
        None
    } else {
        eprintln!("bench: {runs} runs one at a time as plain simx-explore processes");
        let t = baseline(&sweep, &explorer, &scratch.join("baseline"))?;
        eprintln!("bench: baseline {t:.2} s, {:.3} runs/s", runs as f64 / t);
        Some(t)
    };
    let mut rows = Vec::new();
    for &j in &jobs {
        rows.push(time_sweep(
            &sweep,
            &explorer,
            j,
            &scratch.join(format!("jobs-{j}")),
        )?);
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let wall_of = |j: usize| {
        rows.iter()
            .find(|r| r["jobs"] == j)
            .and_then(|r| r["wall_s"].as_f64())
    };
    let one = wall_of(1);
    let speedup: Vec<_> = jobs
        .iter()
        .filter_map(|&j| Some(json!({"jobs": j, "speedup_over_jobs_1": one? / wall_of(j)?})))
        .collect();
    let overhead = match (base, one) {
        (Some(b), Some(o)) => Some(o / b - 1.0),
        _ => None,
    };
    if let Some(x) = overhead {
        eprintln!(
            "bench: simx-sweep --jobs 1 over the plain loop: {:+.2} %",
            100.0 * x
        );
    }
    for s in &speedup {
        eprintln!(
            "bench: --jobs {} is {:.2}x --jobs 1",
            s["jobs"],
            s["speedup_over_jobs_1"].as_f64().unwrap_or(0.0)
        );
    }
    println!(
        "{}",
        json!({"runs": runs, "baseline_s": base, "sweeps": rows, "speedup": speedup,
            "overhead_jobs_1": overhead})
    );
    Ok(0)
}
