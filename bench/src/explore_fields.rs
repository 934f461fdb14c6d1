//! The summary fields a `simx-bench explore` line copies from its run's
//! `summary.json`: one list for the bench and for its end-to-end test
//! (`tests/explore_cli.rs` includes this file).

/// The summary fields each line copies, in this order.
pub const SUMMARY_FIELDS: [&str; 13] = [
    "coverage",
    "map_error",
    "collisions",
    "stalls",
    "escapes",
    "t90_s",
    "t99_s",
    "path_length_m",
    "sim_time_s",
    "wall_time_s",
    "real_time_factor",
    "finished_reason",
    "planner",
];
