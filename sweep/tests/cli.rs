//! `simx-sweep` as users run it, against a stand-in explorer (a shell
//! script that takes any flag and writes a summary computed from its seed
//! and scene), so that the sweep's own behaviour is tested without the
//! real explorer: sharded and local merges byte-identical, resume after a
//! SIGTERM with nothing lost or doubled, failures recorded and retried.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const FAKE_EXPLORER: &str = r#"#!/bin/sh
# A stand-in for simx-explore: --help lists flags; --scene bad fails;
# FAKE_SLEEP seconds of "exploring"; the summary follows from the seed.
out=""; seed=1; scene=thesis_room
while [ $# -gt 0 ]; do
  case "$1" in
    --help) echo "usage: fake [--scene S] [--seed N] [--out DIR] [--frontier F] [--max-sim-time S] [--plots]"; exit 0 ;;
    --out) out="$2"; shift ;;
    --seed) seed="$2"; shift ;;
    --scene) scene="$2"; shift ;;
    --plots) ;;
    --*) shift ;;
  esac
  shift
done
[ "$scene" = bad ] && { echo "simx-explore: unknown scene \"bad\"" >&2; exit 2; }
sleep "${FAKE_SLEEP:-0}"
mkdir -p "$out"
t90=$((100 + 7 * seed)); [ "$seed" -eq 3 ] && t90=null
printf '{"scene":"%s","seed":%s,"coverage":0.%02d5,"t90_s":%s,"t99_s":null,"path_length_m":%s.25,"collisions":%s,"map_error":0.0%s1,"sim_time_s":600,"wall_time_s":0.0%s}\n' \
  "$scene" "$seed" "$((90 + seed % 9))" "$t90" "$((20 + seed))" "$((seed % 3))" "$seed" "$$" > "$out/summary.json"
exit 3
"#;

struct Env {
    dir: PathBuf,
    explorer: PathBuf,
}

fn env(name: &str) -> Env {
    let dir = std::env::temp_dir().join(format!("simx-sweep-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let explorer = dir.join("fake-explore");
    std::fs::write(&explorer, FAKE_EXPLORER).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&explorer, std::fs::Permissions::from_mode(0o755)).unwrap();
    Env { dir, explorer }
}

impl Env {
    fn sweep(&self, name: &str, text: &str) -> PathBuf {
        let path = self.dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    fn command(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_simx-sweep"));
        c.args(args)
            .arg("--explore")
            .arg(&self.explorer)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("JOB_COMPLETION_INDEX")
            .stdin(Stdio::null());
        c
    }

    fn run(&self, args: &[&str]) -> Output {
        self.command(args).output().unwrap()
    }

    /// `simx-sweep run FILE --results DIR EXTRA… --quiet`.
    fn sweep_command(
        &self,
        file: impl AsRef<OsStr>,
        results: impl AsRef<OsStr>,
        extra: &[&str],
    ) -> Command {
        let mut c = self.command(&["run"]);
        c.arg(file)
            .arg("--results")
            .arg(results)
            .args(extra)
            .arg("--quiet");
        c
    }

    fn run_sweep(
        &self,
        file: impl AsRef<OsStr>,
        results: impl AsRef<OsStr>,
        extra: &[&str],
    ) -> Output {
        self.sweep_command(file, results, extra).output().unwrap()
    }
}

fn merge(dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simx-sweep"))
        .arg("merge")
        .arg(dir)
        .output()
        .unwrap()
}

fn ok(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "exit {:?}\n{err}", out.status);
    err
}

fn line_count(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".jsonl"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap().lines().count())
        .sum()
}

const SWEEP: &str = r#"
name = "stand-in"
[axes]
seed = { from = 1, to = 6 }
scene = ["thesis_room", "empty_room"]
frontier = ["thesis", "grid"]
[fixed]
max-sim-time = 600
"#;

#[test]
fn sharded_and_local_merges_are_byte_identical() {
    let e = env("shards");
    let file = e.sweep("s.toml", SWEEP);
    let f = file.to_str().unwrap();
    let local = e.dir.join("local");
    let sharded = e.dir.join("sharded");
    ok(&e.run_sweep(f, &local, &["--jobs", "2"]));
    // Shards in reverse order, with different --jobs: order must not matter.
    for (i, jobs) in [(2, "1"), (0, "3"), (1, "2")] {
        let shard = format!("{i}/3");
        ok(&e.run_sweep(f, &sharded, &["--shard", &shard, "--jobs", jobs]));
    }
    assert_eq!(line_count(&sharded), 24);
    ok(&merge(&local));
    ok(&merge(&sharded));
    for name in [
        "table.md",
        "table.csv",
        "runs.csv",
        "coverage.png",
        "box-coverage.png",
        "box-t90_s.png",
    ] {
        let a = std::fs::read(local.join("merged").join(name)).unwrap();
        let b = std::fs::read(sharded.join("merged").join(name)).unwrap();
        assert!(
            a == b,
            "{name} differs between the local and the sharded merge"
        );
    }
    let table = std::fs::read_to_string(local.join("merged/table.md")).unwrap();
    assert!(
        table.contains("## frontier=thesis, scene=thesis_room\n\n6 runs, 6 finished."),
        "{table}"
    );
    // Seed 3 never reaches 90 %: T90 over 5 of the 6 runs.
    assert!(table.contains("| t90_s | 5/6 |"), "{table}");
}

#[test]
fn a_terminated_shard_resumes_without_losing_or_doubling_runs() {
    let e = env("resume");
    let file = e.sweep("s.toml", SWEEP);
    let results = e.dir.join("r");
    let mut child = e
        .sweep_command(&file, &results, &["--jobs", "2"])
        .env("FAKE_SLEEP", "0.2")
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait for a few runs to be written, then stop it as scancel would.
    let deadline = Instant::now() + Duration::from_secs(60);
    while !results.exists() || line_count(&results) < 4 {
        assert!(Instant::now() < deadline, "no results within 60 s");
        std::thread::sleep(Duration::from_millis(20));
    }
    rustix::process::kill_process(
        rustix::process::Pid::from_child(&child),
        rustix::process::Signal::TERM,
    )
    .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143), "exit code of a terminated shard");
    let done = line_count(&results);
    assert!((4..24).contains(&done), "{done} lines after the stop");
    let text = std::fs::read_to_string(results.join("results-0-of-1.jsonl")).unwrap();
    assert!(
        text.ends_with('\n') && text.lines().all(|l| l.ends_with('}')),
        "no partial line"
    );
    let incomplete = merge(&results);
    assert!(!incomplete.status.success());
    let why = String::from_utf8_lossy(&incomplete.stderr);
    assert!(
        why.contains(&format!("{} of 24 runs missing", 24 - done)),
        "{why}"
    );
    // Start again: the rest only.
    let err = ok(&e.run_sweep(&file, &results, &[]));
    assert!(
        err.contains(&format!("{done} done before, {} done now", 24 - done)),
        "{err}"
    );
    assert_eq!(line_count(&results), 24);
    ok(&merge(&results));
    // A third start has nothing to do.
    let err = ok(&e.run_sweep(&file, &results, &[]));
    assert!(err.contains("24 done before, 0 done now"), "{err}");
}

#[test]
fn a_torn_last_line_is_cut_and_the_run_done_again() {
    let e = env("torn");
    let file = e.sweep("s.toml", "[axes]\nseed = [1, 2, 3]");
    let results = e.dir.join("r");
    let r = results.to_str().unwrap();
    ok(&e.run_sweep(&file, r, &[]));
    let path = results.join("results-0-of-1.jsonl");
    let text = std::fs::read_to_string(&path).unwrap();
    let keep = text
        .lines()
        .take(2)
        .map(|l| format!("{l}\n"))
        .collect::<String>();
    let torn = &text.lines().nth(2).unwrap()[..30];
    std::fs::write(&path, format!("{keep}{torn}")).unwrap();
    let err = ok(&e.run_sweep(&file, r, &[]));
    assert!(err.contains("2 done before, 1 done now"), "{err}");
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 3);
    assert!(text
        .lines()
        .all(|l| l.starts_with("{\"id\"") && l.ends_with('}')));
    ok(&merge(&results));
}

#[test]
fn failed_runs_are_recorded_listed_and_tried_again() {
    let e = env("failed");
    let file = e.sweep(
        "s.toml",
        "[axes]\nseed = [1, 2]\nscene = [\"thesis_room\", \"bad\"]",
    );
    let results = e.dir.join("r");
    let r = results.to_str().unwrap();
    let err = ok(&e.run_sweep(&file, r, &[]));
    assert!(err.contains("2 done now, 2 failed"), "{err}");
    ok(&merge(&results));
    let failed = std::fs::read_to_string(results.join("merged/failed.txt")).unwrap();
    assert!(
        failed.contains("unknown scene \\\"bad\\\"") || failed.contains("unknown scene \"bad\""),
        "{failed}"
    );
    assert!(failed.contains("--scene bad --seed 1"), "{failed}");
    let table = std::fs::read_to_string(results.join("merged/table.md")).unwrap();
    assert!(
        table.contains("## scene=bad\n\n2 runs, 0 finished."),
        "{table}"
    );
    // Started again, the failed runs are tried again (and fail again).
    let err = ok(&e.run_sweep(&file, r, &[]));
    assert!(err.contains("2 done before, 0 done now, 2 failed"), "{err}");
}

#[test]
fn unknown_flags_and_other_sweeps_are_refused_before_running() {
    let e = env("refused");
    let typo = e.sweep("typo.toml", "[axes]\nseed = [1]\n[fixed]\nmax-sim-tme = 60");
    let out = e.run(&["run", typo.to_str().unwrap(), "--quiet"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("does not take --max-sim-tme"), "{err}");
    assert!(!e.dir.join("typo-results").exists(), "nothing was run");
    let a = e.sweep("a.toml", "[axes]\nseed = [1, 2]");
    let b = e.sweep("b.toml", "[axes]\nseed = [1, 2, 3]");
    let r = e.dir.join("shared");
    ok(&e.run_sweep(&a, &r, &[]));
    let out = e.run_sweep(&b, &r, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("holds results of a different sweep"), "{err}");
    // Extending the sweep on purpose keeps the two runs done.
    let err = ok(&e.run_sweep(&b, &r, &["--replace-sweep"]));
    assert!(err.contains("2 done before, 1 done now"), "{err}");
}

#[test]
fn the_shard_comes_from_the_array_task() {
    let e = env("array");
    let file = e.sweep("s.toml", "[axes]\nseed = { from = 1, to = 5 }");
    let results = e.dir.join("r");
    for task in ["1", "0"] {
        let out = e
            .sweep_command(&file, &results, &["--shard-count", "2"])
            .env("SLURM_ARRAY_TASK_ID", task)
            .env("SLURM_ARRAY_TASK_COUNT", "1")
            .output()
            .unwrap();
        ok(&out);
    }
    assert!(
        results.join("results-0-of-2.jsonl").exists()
            && results.join("results-1-of-2.jsonl").exists()
    );
    let count = |f: &str| {
        std::fs::read_to_string(results.join(f))
            .unwrap()
            .lines()
            .count()
    };
    assert_eq!(
        (count("results-0-of-2.jsonl"), count("results-1-of-2.jsonl")),
        (3, 2)
    );
    let out = e
        .sweep_command(&file, &results, &["--shard-count", "2"])
        .env("JOB_COMPLETION_INDEX", "2")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("numbered 0 to 1"),
        "{err}"
    );
}
