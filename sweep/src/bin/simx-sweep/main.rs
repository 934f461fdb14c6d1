//! `simx-sweep`: sweeps of `simx-explore` runs on one machine, a Slurm job
//! array or a Kubernetes Indexed Job, merged into one table.

mod args;
mod bench;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use simx_sweep::expand::expand;
use simx_sweep::explorer::Explorer;
use simx_sweep::interrupt::Interrupt;
use simx_sweep::report::merge_dir;
use simx_sweep::runner::{default_jobs, RunConfig};
use simx_sweep::session::{outputs_dir, prepare_dir, run_shard};
use simx_sweep::shard::{Shard, WHOLE};
use simx_sweep::slurm::{batch_script, SlurmParams};
use simx_sweep::spec::Sweep;

use args::Flags;

const USAGE: &str = "usage: simx-sweep run FILE [--shard I/N | --shard-count N] [--results DIR] [--jobs N]
                      [--explore BIN] [--keep-outputs] [--max-failures N] [--replace-sweep] [--quiet]
       simx-sweep merge DIR [--partial]
       simx-sweep slurm FILE --array-size N [--results DIR] [--explore BIN] [--cpus-per-task N]
                      [--time T] [--mem M] [--partition P] [--max-parallel K] [--sbatch ARG]... [-o FILE]
       simx-sweep list FILE
       simx-sweep bench FILE [--jobs 1,2] [--explore BIN] [--no-baseline]";

const HELP: &str = "
Run a sweep of simx-explore runs (every combination of the sweep file's axes),
on this machine or as shards of a Slurm job array or a Kubernetes Indexed Job,
and merge the shards' results into tables and plots.

  run FILE         run the sweep's runs (a shard of them with --shard, or in a
                   job array), several at once, appending one JSON line per
                   finished run to DIR/results-I-of-N.jsonl; runs already done
                   (in any results file of DIR) are skipped
    --shard I/N        shard I of N, I from 0 [the array task's, else 0/1]
    --shard-count N    the shard count, the index from SLURM_ARRAY_TASK_ID or
                       JOB_COMPLETION_INDEX
    --results DIR      the results directory [FILE's directory/FILE's stem-results]
    --jobs N           explorations at once [SLURM_CPUS_PER_TASK, else the cores]
    --explore BIN      the explorer [simx-explore beside simx-sweep, else on PATH]
    --keep-outputs     keep each run's --out directory (DIR/runs/ID) [failed runs' only]
    --max-failures N   start no run after N have failed
    --replace-sweep    make FILE the sweep of a DIR that holds another
    --quiet            no progress line
  merge DIR        check that every run is in DIR's results exactly once and
                   write DIR/merged/: table.md, table.csv, runs.csv, failed.txt,
                   coverage.png, box-METRIC.png
    --partial          tabulate what there is instead of refusing missing runs
  slurm FILE       write a script that submits the sweep as a job array with one
                   task per shard and a merge job after it (run it with bash)
    --array-size N     shards (tasks) [required]
    --cpus-per-task N  explorations at once per task [2]
    -o FILE            write the script there [stdout]
  list FILE        print the runs: index, id, explorer arguments
  bench FILE       time the sweep one exploration at a time without simx-sweep,
                   then with each --jobs count; print the rates and overhead

Exit codes: 0 the shard's runs all have a line (failed runs included: their
lines say why, merge lists them), 1 an error, 130/143 interrupted (start the
same command again to resume).
";

fn main() {
    match real_main() {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("simx-sweep: {e:#}");
            std::process::exit(1);
        }
    }
}

fn real_main() -> anyhow::Result<i32> {
    let mut argv: Vec<String> = std::env::args().skip(1).collect();
    if argv.is_empty() || matches!(argv[0].as_str(), "-h" | "--help" | "help") {
        println!("{USAGE}\n{HELP}");
        return Ok(0);
    }
    let command = argv.remove(0);
    let flags = Flags::parse(argv)?;
    match command.as_str() {
        "run" => run(flags),
        "merge" => merge(flags),
        "slurm" => slurm(flags),
        "list" => list(flags),
        "bench" => bench::bench(flags),
        other => bail!("unknown command {other:?}\n{USAGE}"),
    }
}

/// The default results directory: beside FILE, named after it.
fn default_results(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
    file.parent()
        .unwrap_or(Path::new("."))
        .join(format!("{stem}-results"))
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("{}", p.display()))
}

fn load(flags: &mut Flags) -> anyhow::Result<(Sweep, PathBuf)> {
    let file = absolute(&PathBuf::from(flags.positional("FILE")?))?;
    let sweep = Sweep::load(&file)?;
    let results = match flags.value("--results")? {
        Some(d) => absolute(Path::new(&d))?,
        None => default_results(&file),
    };
    Ok((sweep, results))
}

fn shard(flags: &mut Flags) -> anyhow::Result<Shard> {
    let count = flags.number::<u64>("--shard-count")?;
    if let Some(text) = flags.value("--shard")? {
        if count.is_some() {
            bail!("--shard and --shard-count do not go together");
        }
        return Ok(Shard::parse(&text)?);
    }
    Ok(Shard::from_env(|k| std::env::var(k).ok(), count)?.unwrap_or(WHOLE))
}

fn run(mut flags: Flags) -> anyhow::Result<i32> {
    let (sweep, results) = load(&mut flags)?;
    let shard = shard(&mut flags)?;
    let explore = flags.value("--explore")?.map(PathBuf::from);
    let jobs = flags
        .number::<usize>("--jobs")?
        .unwrap_or_else(|| default_jobs(|k| std::env::var(k).ok()));
    let config = RunConfig {
        explorer: Explorer::locate(explore.as_deref())?,
        jobs,
        cwd: sweep.path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        outputs: outputs_dir(&results),
        keep_outputs: flags.switch("--keep-outputs"),
        max_failures: flags.number("--max-failures")?,
        quiet: flags.switch("--quiet"),
    };
    let replace = flags.switch("--replace-sweep");
    flags.finish()?;
    if jobs == 0 {
        bail!("--jobs must be at least 1");
    }
    config.explorer.check_flags(&sweep.flag_names())?;
    prepare_dir(&sweep, &results, replace)?;
    let interrupt = Interrupt::on_signals().context("installing the signal handlers")?;
    eprintln!(
        "simx-sweep: shard {shard} of {} ({} runs in all), {jobs} at once, results in {}",
        sweep.path.display(),
        sweep.run_count().unwrap_or(0),
        results.display()
    );
    let report = run_shard(&sweep, &results, shard, &config, &interrupt)?;
    let o = &report.outcome;
    let busy = o.exploration_s / (o.wall_s.max(1e-9) * jobs as f64);
    eprintln!(
        "simx-sweep: shard {shard}: {} runs: {} done before, {} done now, {} failed, {} left; \
         {:.1} s, explorations {:.1} s ({:.1} % of {jobs} x wall)",
        report.runs,
        report.already_done,
        o.done,
        o.failed,
        o.left,
        o.wall_s,
        o.exploration_s,
        100.0 * busy
    );
    if o.failed > 0 {
        eprintln!("simx-sweep: {} runs failed; their lines say why (merge lists them in merged/failed.txt); the next start runs them again", o.failed);
    }
    if let Some(sig) = o.signal {
        eprintln!("simx-sweep: interrupted by signal {sig}: run the same command again to resume");
        return Ok(128 + sig);
    }
    if o.left > 0 {
        bail!(
            "stopped after {} failures with {} runs left",
            o.failed,
            o.left
        );
    }
    Ok(0)
}

fn merge(mut flags: Flags) -> anyhow::Result<i32> {
    let dir = PathBuf::from(flags.positional("DIR")?);
    let partial = flags.switch("--partial");
    flags.finish()?;
    let report = merge_dir(&dir, partial)?;
    let c = &report.collected;
    eprintln!(
        "simx-sweep: merged {} of {} runs ({} failed, {} missing, {} counted twice{}) into {}",
        c.ok.len(),
        c.runs.len(),
        c.failed.len(),
        c.missing.len(),
        c.duplicates.len(),
        if c.strays > 0 {
            format!(", {} lines of runs not in the sweep ignored", c.strays)
        } else {
            String::new()
        },
        dir.join("merged").display()
    );
    if !c.failed.is_empty() {
        eprintln!(
            "simx-sweep: {} runs failed: see {}",
            c.failed.len(),
            dir.join("merged/failed.txt").display()
        );
    }
    Ok(0)
}

fn slurm(mut flags: Flags) -> anyhow::Result<i32> {
    let (sweep, results) = load(&mut flags)?;
    let shards = flags
        .number::<u64>("--array-size")?
        .context("--array-size N is required")?;
    Shard::new(0, shards)?;
    let explore = flags.value("--explore")?.map(PathBuf::from);
    let explorer = Explorer::locate(explore.as_deref())?;
    let params = SlurmParams {
        sweep_bin: std::env::current_exe().context("finding simx-sweep itself")?,
        sweep_file: sweep.path.clone(),
        results,
        explore: explorer.path.clone(),
        shards,
        cpus_per_task: flags.number("--cpus-per-task")?.unwrap_or(2),
        max_parallel: flags.number("--max-parallel")?,
        time: flags.value("--time")?,
        mem: flags.value("--mem")?,
        partition: flags.value("--partition")?,
        extra: flags.values("--sbatch")?,
    };
    let output = flags.value("-o")?;
    flags.finish()?;
    explorer.check_flags(&sweep.flag_names())?;
    let script = batch_script(&params);
    match output {
        Some(path) => {
            std::fs::write(&path, script).with_context(|| path.clone())?;
            eprintln!("simx-sweep: wrote {path}: submit with `bash {path}`");
        }
        None => print!("{script}"),
    }
    Ok(0)
}

fn list(mut flags: Flags) -> anyhow::Result<i32> {
    let file = PathBuf::from(flags.positional("FILE")?);
    flags.finish()?;
    let sweep = Sweep::load(&file)?;
    let mut out = String::new();
    for run in expand(&sweep) {
        out += &format!("{}\t{}\t{}\n", run.index, run.id, run.args().join(" "));
    }
    print!("{out}");
    Ok(0)
}
