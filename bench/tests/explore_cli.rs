//! `simx-bench explore` end to end: two short explorations through the
//! real `simx-explore`, their JSON lines against a direct run.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

#[path = "../src/explore_fields.rs"]
mod explore_fields;

use explore_fields::SUMMARY_FIELDS;

/// The `simx-explore` built beside this package's binary
/// (`cargo test --workspace` builds it; alone: `cargo build --release --bin simx-explore`).
fn explorer() -> PathBuf {
    let bench = Path::new(env!("CARGO_BIN_EXE_simx-bench"));
    let explore = bench.with_file_name("simx-explore");
    assert!(
        explore.is_file(),
        "{} is missing: cargo build --release --bin simx-explore first",
        explore.display()
    );
    explore
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("simx-bench-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// What a line holds besides the summary's figures ([`SUMMARY_FIELDS`]).
const LINE_FIELDS: [&str; 4] = ["scene", "seed", "frontier", "peak_rss_bytes"];

/// The summary figures that depend on the machine's speed: the only ones a
/// line need not share with a direct run.
const MACHINE_SPEED: [&str; 2] = ["wall_time_s", "real_time_factor"];

#[test]
fn two_short_runs_give_lines_that_match_direct_runs() {
    let explore = explorer();
    let dir = scratch("explore");
    let jsonl = dir.join("runs.jsonl");
    let out = Command::new(env!("CARGO_BIN_EXE_simx-bench"))
        .args(["explore", "--scenes", "thesis_room", "--seeds", "1..2"])
        .args([
            "--frontier",
            "thesis",
            "--max-sim-time",
            "15",
            "--jobs",
            "2",
        ])
        .arg("--explore")
        .arg(&explore)
        .arg("--out")
        .arg(&jsonl)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("median RTF") && stderr.contains("thesis_room"),
        "{stderr}"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(
        (report["bench"].as_str(), report["runs"].as_u64()),
        (Some("explore"), Some(2))
    );
    assert_eq!(report["groups"][0]["runs"], 2);

    let text = std::fs::read_to_string(&jsonl).unwrap();
    let mut lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    lines.sort_by_key(|l| l["seed"].as_u64());
    assert_eq!(lines.len(), 2, "{text}");
    for (line, seed) in lines.iter().zip([1u64, 2]) {
        for field in LINE_FIELDS.iter().chain(&SUMMARY_FIELDS) {
            assert!(line.get(field).is_some(), "no {field} in {line}");
        }
        assert_eq!(
            (line["scene"].as_str(), line["seed"].as_u64()),
            (Some("thesis_room"), Some(seed))
        );
        let sim = line["sim_time_s"].as_f64().unwrap();
        assert!(sim > 10.0 && sim <= 15.1, "{line}");
        assert!(line["peak_rss_bytes"].as_u64().unwrap() > 1 << 20, "{line}");
        let direct = direct_run(&explore, seed, &dir);
        let deterministic = SUMMARY_FIELDS.iter().filter(|f| !MACHINE_SPEED.contains(f));
        for field in deterministic.chain(&["frontier"]) {
            assert_eq!(
                line[field], direct[field],
                "{field}: bench {line} direct {direct}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `simx-explore` itself with the bench's flags: its JSON summary.
fn direct_run(explore: &Path, seed: u64, dir: &Path) -> Value {
    let out = Command::new(explore)
        .args(["--scene", "thesis_room", "--seed", &seed.to_string()])
        .args(["--frontier", "thesis", "--max-sim-time", "15", "--json"])
        .arg("--out")
        .arg(dir.join(format!("direct-{seed}")))
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn a_failing_exploration_fails_the_bench_with_its_reason() {
    let dir = scratch("explore-bad");
    let out = Command::new(env!("CARGO_BIN_EXE_simx-bench"))
        .args(["explore", "--scenes", "no_such_scene", "--seeds", "1"])
        .arg("--explore")
        .arg(explorer())
        .arg("--out")
        .arg(dir.join("runs.jsonl"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("1 of 1 runs failed") && stderr.contains("no_such_scene"),
        "{stderr}"
    );
    let text = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    let line: Value = serde_json::from_str(text.trim()).unwrap();
    assert!(
        line["error"].as_str().is_some_and(|e| !e.is_empty()),
        "{line}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
