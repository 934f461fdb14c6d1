//! `simx-localise` against the real binary and its embedded servers (one
//! per start, on a free loopback port): two starts of `thesis_room`,
//! a short time limit; and its errors on bad input.

use std::process::{Command, Output};

use serde_json::Value;

fn localise(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simx-localise"))
        .args(args)
        .output()
        .expect("simx-localise runs")
}

#[test]
fn two_starts_give_a_line_each_and_a_summary() {
    let out = localise(&[
        "--scene",
        "thesis_room",
        "--starts",
        "2",
        "--seed",
        "1",
        "--max-sim-time",
        "10",
        "--json",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    for (k, line) in lines[..2].iter().enumerate() {
        assert_eq!(line["scene"], "thesis_room");
        assert_eq!(line["seed"], 1);
        assert_eq!(line["start"], k);
        let pose: Vec<f64> = serde_json::from_value(line["start_pose"].clone()).unwrap();
        assert_eq!(pose.len(), 3);
        assert!(
            pose[0].abs() < 6.0 && pose[1].abs() < 5.0,
            "inside the room: {pose:?}"
        );
        for key in [
            "final_error_m",
            "final_error_deg",
            "spread_m",
            "wall_time_s",
        ] {
            assert!(
                line[key].as_f64().is_some_and(f64::is_finite),
                "{key}: {line}"
            );
        }
        assert!((line["sim_time_s"].as_f64().unwrap() - 10.0).abs() < 1e-9);
        assert!(line["collisions"].as_u64().is_some(), "{line}");
        let converged = line["converged"].as_bool().unwrap();
        assert_eq!(converged, line["t_converge_s"].is_number(), "{line}");
        if converged {
            assert!(line["final_error_m"].as_f64().unwrap() < 0.1);
            assert!(line["final_error_deg"].as_f64().unwrap().abs() < 5.0);
            assert!(line["t_converge_s"].as_f64().unwrap() <= 10.0);
        }
    }
    let summary = &lines[2];
    assert_eq!(summary["summary"], true);
    assert_eq!(summary["starts"], 2);
    let converged = lines[..2].iter().filter(|l| l["converged"] == true).count();
    assert_eq!(summary["converged"], converged);
    // The seed's first two starts are easy ones: in the middle of the rooms.
    assert_eq!(converged, 2, "{stdout}");
}

#[test]
fn bad_input_is_a_clear_error() {
    let out = localise(&["--scene", "no_such_scene"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no_such_scene") && stderr.contains("thesis_room"),
        "{stderr}"
    );
    let out = localise(&["--starts", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--starts"));
    let out = localise(&["--clearance", "3", "--scene", "maze", "--starts", "1"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("too little room"), "{stderr}");
}
