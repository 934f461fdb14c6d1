//! `simx-explore` as users run it: the real binary, its embedded server on a
//! loopback port, its `--json` line and its exit codes.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("simx-explore-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn explore(name: &str, args: &[&str]) -> (Output, PathBuf) {
    let dir = out_dir(name);
    let out = Command::new(env!("CARGO_BIN_EXE_simx-explore"))
        .args(args)
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("simx-explore runs");
    (out, dir)
}

/// Run with `--json`, expect exit 0, return the summary (last stdout line).
fn summary(name: &str, args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let (out, dir) = explore(name, &all);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "simx-explore {args:?} failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let last = stdout.lines().last().expect("a JSON line");
    let v: Value = serde_json::from_str(last).expect("the last line is JSON");
    for file in [
        "map.png",
        "map.pgm",
        "map.yaml",
        "trajectory.csv",
        "summary.json",
    ] {
        assert!(dir.join(file).is_file(), "{file} written");
    }
    let _ = std::fs::remove_dir_all(&dir);
    v
}

#[test]
fn same_seed_same_map_and_path_other_seed_other_map() {
    let a = summary("seed3a", &["--seed", "3"]);
    let b = summary("seed3b", &["--seed", "3"]);
    let c = summary("seed4", &["--seed", "4"]);
    assert_eq!(a["map_digest"], b["map_digest"]);
    assert_eq!(a["path_length_m"], b["path_length_m"]);
    assert_eq!(a["world_digest"], b["world_digest"]);
    assert_ne!(a["map_digest"], c["map_digest"]);
    for key in [
        "scene",
        "seed",
        "finished_reason",
        "coverage",
        "map_error",
        "sim_time_s",
        "wall_time_s",
        "steps",
        "scans",
        "plans",
        "path_length_m",
        "collisions",
        "t90_s",
        "t99_s",
        "map_digest",
    ] {
        assert!(a.get(key).is_some(), "summary has {key}");
    }
    assert_eq!(a["collisions"], 0);
}

#[test]
fn three_explorers_share_one_world_deterministically() {
    let args = ["--scene", "multi_robot", "--robots", "3"];
    let a = summary("multi_a", &args);
    let b = summary("multi_b", &args);
    assert_eq!(a["map_digest"], b["map_digest"]);
    assert_eq!(a["collisions"], 0);
    let coverage = a["coverage"].as_f64().unwrap();
    assert!(coverage >= 0.95, "merged coverage {coverage}");
    let robots = a["robots"].as_array().unwrap();
    assert_eq!(robots.len(), 3);
    // Each robot mapped part of the world, and the merged map (where a hit
    // in any robot's map wins) covers as much as any alone, give or take
    // the few cells another robot's hits mark on the edge of free space.
    for r in robots {
        let own = r["coverage"].as_f64().unwrap();
        assert!(own > 0.1 && own <= coverage + 0.002, "{r}");
    }
}

#[test]
fn three_grid_explorers_give_way_to_each_other() {
    let v = summary(
        "multi_grid",
        &[
            "--scene",
            "multi_robot",
            "--robots",
            "3",
            "--frontier",
            "grid",
        ],
    );
    assert_eq!(v["collisions"], 0);
    let coverage = v["coverage"].as_f64().unwrap();
    assert!(coverage >= 0.99, "merged coverage {coverage}");
    // Robots that waited on each other until the stall guard fired: 19 to
    // 40 of them before teammates gave way and cut-off frontiers were waited
    // for; 12 now that a robot gives a target up when a teammate that has
    // finished stands in its way (it had replanned round it for ever).
    let stalls = v["stalls"].as_u64().unwrap();
    assert!(stalls <= 16, "{stalls} stalls");
    assert_eq!(v["finished_reason"], "no_candidates");
}

#[test]
fn grid_frontier_explores_the_maze_without_contact() {
    let v = summary("maze_grid", &["--scene", "maze", "--frontier", "grid"]);
    assert_eq!(v["collisions"], 0);
    let coverage = v["coverage"].as_f64().unwrap();
    assert!(coverage >= 0.97, "coverage {coverage}");
}

#[test]
fn clear_failures_and_exit_codes() {
    let (out, _) = explore("unknown_robot", &["--robot", "youBot#7"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("youBot#7"), "{err}");

    let (out, dir) = explore("short", &["--max-sim-time", "5"]);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-sim-time"));
    let _ = std::fs::remove_dir_all(&dir);

    let (out, _) = explore("lost", &["--connect", "127.0.0.1:1"]);
    assert!(!out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
}

#[test]
fn help_lists_the_scenes_and_bad_arguments_exit_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_simx-explore"))
        .arg("--help")
        .output()
        .expect("simx-explore runs");
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8_lossy(&out.stdout);
    for (scene, _) in simx_scenes::BUILTIN_SCENES {
        assert!(help.contains(scene), "{scene} is not listed:\n{help}");
    }
    for family in simx_scenes::generate::FAMILIES {
        let name = format!("gen:{}:SEED", family.name());
        assert!(help.contains(&name), "{name} is not listed:\n{help}");
    }
    for bad in [
        &["--frobnicate"][..],
        &["--robots", "0"],
        &["--max-sim-time", "0"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_simx-explore"))
            .args(bad)
            .output()
            .expect("simx-explore runs");
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(bad[0]) && err.contains("--help"), "{err}");
    }
}

/// Three `simx-explore --connect` processes against one server that holds
/// its first step for all three: the multi-process set-up the README shows.
/// Returns each robot's summary.
fn three_processes() -> Vec<Value> {
    use std::sync::Arc;
    let scene = Arc::new(simx_scenes::builtin("multi_robot").unwrap());
    let mut config = simx_server::ServerConfig::new(scene);
    config.sim.pacing = simx_server::Pacing::Sync;
    config.sim.sync_clients = 3;
    let server = simx_server::EmbeddedServer::start(config).unwrap();
    let addr = server.addr().to_string();
    let children: Vec<_> = ["youBot", "youBot#0", "youBot#1"]
        .iter()
        .map(|robot| {
            let dir = out_dir(&format!("proc_{}", robot.replace('#', "_")));
            let child = Command::new(env!("CARGO_BIN_EXE_simx-explore"))
                .args([
                    "--connect",
                    &addr,
                    "--scene",
                    "multi_robot",
                    "--robot",
                    robot,
                    "--json",
                ])
                .arg("--out")
                .arg(&dir)
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::null())
                .spawn()
                .expect("simx-explore starts");
            (child, dir)
        })
        .collect();
    children
        .into_iter()
        .map(|(child, dir)| {
            let out = child.wait_with_output().unwrap();
            assert_eq!(out.status.code(), Some(0));
            let _ = std::fs::remove_dir_all(&dir);
            let stdout = String::from_utf8_lossy(&out.stdout);
            serde_json::from_str(stdout.lines().last().expect("a summary line")).unwrap()
        })
        .collect()
}

#[test]
fn three_separate_explorer_processes_share_a_server_deterministically() {
    let a = three_processes();
    let b = three_processes();
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x["collisions"], 0, "{x}");
        let own = x["coverage"].as_f64().unwrap();
        assert!(own > 0.1, "{x}");
        assert_eq!(x["map_digest"], y["map_digest"], "{x}\n{y}");
    }
}
