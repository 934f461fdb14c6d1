//! The thesis loop end to end over TCP.

use simx_explorer::explore::{coverage, explore, ground_truth, ExploreConfig};
use simx_scenes::GridSpec;
use simx_tests::{connect, spawn_server};

fn run(scene: &str, seed: u64) -> simx_explorer::explore::Exploration {
    let server = spawn_server(scene);
    let mut simx = connect(&server, "explore");
    let mut cfg = ExploreConfig::thesis("youBot", seed);
    cfg.max_sim_time = 3000.0;
    explore(&mut simx, &cfg).expect("exploration runs")
}

#[test]
fn thesis_room_end_to_end() {
    let scene = simx_scenes::builtin("thesis_room").unwrap();
    let out = run("thesis_room", 1);
    assert!(out.finished.is_thesis_end(), "{:?}", out.finished);
    let (_, reach) = ground_truth(&scene, "youBot", GridSpec::thesis()).unwrap();
    let cov = coverage(&out.map, &reach);
    assert!(cov >= 0.95, "coverage {cov}");
    assert_eq!(out.collisions, 0);
    assert!(out.scans >= 2);
    // Same seed, same map and path.
    let again = run("thesis_room", 1);
    assert_eq!(out.map.digest(), again.map.digest());
    assert_eq!(out.path_length_m, again.path_length_m);
    let other = run("thesis_room", 2);
    assert_ne!(out.map.digest(), other.map.digest());
}
