//! Writes a synthetic run as an MCAP file, for `scripts/view-mcap-check.sh`:
//! a robot driving a straight line through `thesis_room`, one frame per
//! 0.05 s step with a three-hit scan, and a map picture every 10 steps.
//!
//! `cargo run --release -p simx-view --example mcap-demo -- FILE STEPS`
//! prints one JSON line with the message count per topic and the time span
//! (nanoseconds) the file must show.

use std::collections::BTreeMap;

use anyhow::Context;
use simx_view::mcap_log::McapLog;
use simx_view::{Cell, MapPicture, RobotView, ScanView, SceneView, ViewFrame};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().context("usage: mcap-demo FILE STEPS")?;
    let steps: u64 = args.next().context("STEPS")?.parse()?;
    let scene = simx_scenes::builtin("thesis_room")?;
    let mut log = McapLog::create(path.as_ref(), &SceneView::from(&scene))?;
    let mut counts: BTreeMap<&str, u64> = BTreeMap::from([("/scene", 1)]);
    let dt = scene.time_step;
    for step in 1..=steps {
        let x = step as f64 * 0.01;
        let robot = RobotView {
            name: "youBot".into(),
            x,
            half_extents: [0.208, 0.285],
            scan: Some(ScanView {
                origin: [x, -0.3],
                hits: vec![
                    [x as f32 + 1.0, -0.3],
                    [x as f32, -2.0],
                    [x as f32 - 1.0, -0.3],
                ],
            }),
            ..RobotView::default()
        };
        log.write_frame(&ViewFrame {
            time: step as f64 * dt,
            step,
            robots: vec![robot],
            ..ViewFrame::default()
        })?;
        for topic in ["/tf", "/youBot/pose", "/youBot/scan"] {
            *counts.entry(topic).or_default() += 1;
        }
        if step % 10 == 0 {
            let map = MapPicture {
                cols: 20,
                rows: 10,
                origin: [-1.0, -1.0],
                resolution: 0.1,
                cells: vec![Cell::Free; 200],
                target: Some([1.0, 1.0]),
                path: vec![[x as f32, 0.0], [1.0, 1.0]],
                roadmap: vec![],
            };
            log.write_map(step as f64 * dt, "youBot", &map)?;
            for topic in ["/youBot/map", "/youBot/path"] {
                *counts.entry(topic).or_default() += 1;
            }
        }
    }
    log.finish()?;
    let end_ns = (steps as f64 * dt * 1e9).round() as u64;
    println!(
        "{}",
        serde_json::json!({"counts": counts, "start_ns": 0, "end_ns": end_ns})
    );
    Ok(())
}
