//! Serves the view of a scene with a synthetic robot, scan and map, for the
//! screenshot test (`scripts/view-screenshot.sh`) and for a look by hand.
//!
//! `cargo run --release -p simx-view --example view-demo -- [SCENE] [PORT] [--still]`
//! prints `listening on ADDR:PORT`. The robot stands at the scene's first
//! start pose (with `--still`) or drives a slow circle around it; its
//! "laser" is 121 rays over 240° marched against the scene's shapes, and its
//! "map" marks the cells within 2 m of it free or occupied, the rest unknown.

use std::time::{Duration, Instant};

use anyhow::Context;
use simx_scenes::{Pose2, Scene};
use simx_view::{Cell, FramePacer, MapPicture, RobotView, ScanView, ViewFrame, ViewHub};

const RANGE: f64 = 5.0;
const MAP_RADIUS: f64 = 2.0;

fn blocked(scene: &Scene, p: [f64; 2]) -> bool {
    scene.shapes().any(|s| s.contains(p))
}

/// Ray hits by marching 1 cm steps: a picture, not the world's caster.
fn scan(scene: &Scene, pose: Pose2) -> ScanView {
    let origin = [
        pose.x + 0.3 * libm::sin(pose.yaw),
        pose.y - 0.3 * libm::cos(pose.yaw),
    ];
    let heading = libm::atan2(-libm::cos(pose.yaw), libm::sin(pose.yaw));
    let fov = 240f64.to_radians();
    let hits = (0..121)
        .filter_map(|i| {
            let a = heading - fov / 2.0 + fov * i as f64 / 120.0;
            let (s, c) = libm::sincos(a);
            (1..=(RANGE * 100.0) as usize)
                .map(|k| k as f64 / 100.0)
                .map(|d| [origin[0] + c * d, origin[1] + s * d])
                .find(|&p| blocked(scene, p))
                .map(|p| [p[0] as f32, p[1] as f32])
        })
        .collect();
    ScanView { origin, hits }
}

fn map(scene: &Scene, pose: Pose2) -> MapPicture {
    let res = 0.05;
    let (min, max) = (scene.bounds.min, scene.bounds.max);
    let cols = ((max[0] - min[0]) / res).ceil() as u32;
    let rows = ((max[1] - min[1]) / res).ceil() as u32;
    let mut cells = Vec::with_capacity((cols * rows) as usize);
    for r in 0..rows {
        for c in 0..cols {
            let p = [
                min[0] + (c as f64 + 0.5) * res,
                min[1] + (r as f64 + 0.5) * res,
            ];
            let near = (p[0] - pose.x).abs().max((p[1] - pose.y).abs()) < MAP_RADIUS;
            cells.push(match (near, blocked(scene, p)) {
                (false, _) => Cell::Unknown,
                (true, false) => Cell::Free,
                (true, true) => Cell::Occupied,
            });
        }
    }
    let target = [pose.x as f32 + 1.0, pose.y as f32 + 1.0];
    MapPicture {
        cols,
        rows,
        origin: [min[0] as f32, min[1] as f32],
        resolution: res as f32,
        cells,
        target: Some(target),
        path: vec![
            [pose.x as f32, pose.y as f32],
            [pose.x as f32 + 1.0, pose.y as f32],
            target,
        ],
        roadmap: vec![[
            [pose.x as f32, pose.y as f32],
            [pose.x as f32 - 1.0, pose.y as f32 + 0.5],
        ]],
    }
}

fn frame(scene: &Scene, pose: Pose2, step: u64) -> ViewFrame {
    let robot = &scene.robots[0];
    let h = robot.model.footprint_half_extents();
    ViewFrame {
        time: step as f64 * scene.time_step,
        step,
        real_time_factor: 1.0,
        pacing: "demo".into(),
        clients: vec!["view-demo".into()],
        robots: vec![RobotView {
            name: robot.name.clone(),
            x: pose.x,
            y: pose.y,
            yaw: pose.yaw,
            half_extents: h,
            scan: Some(scan(scene, pose)),
        }],
        replay: None,
    }
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let still = args.iter().any(|a| a == "--still");
    let mut plain = args.iter().filter(|a| !a.starts_with("--"));
    let scene = simx_scenes::load(plain.next().map_or("thesis_room", |s| s.as_str()))?;
    let port: u16 = plain.next().map_or(Ok(0), |p| p.parse()).context("PORT")?;
    let start = scene
        .robots
        .first()
        .context("the scene has no robot")?
        .start;
    let hub = ViewHub::new(&scene);
    let listener = tokio::net::TcpListener::bind(("127.0.0.1", port)).await?;
    println!("listening on {}", listener.local_addr()?);
    let server = tokio::spawn(simx_view::serve(listener, hub.clone(), async {
        let _ = tokio::signal::ctrl_c().await;
    }));
    hub.set_map(&scene.robots[0].name, &map(&scene, start).encode()?)?;
    hub.publish(&frame(&scene, start, 0));
    let mut pacer = FramePacer::default();
    let begun = Instant::now();
    for step in 1u64.. {
        if server.is_finished() {
            break;
        }
        tokio::time::sleep(Duration::from_millis(5)).await;
        if still || !(hub.has_viewers() && pacer.due(Instant::now())) {
            continue;
        }
        let a = begun.elapsed().as_secs_f64() * 0.3;
        let pose = Pose2 {
            x: start.x + 0.3 * libm::cos(a),
            y: start.y + 0.3 * libm::sin(a),
            yaw: start.yaw + a,
        };
        hub.publish(&frame(&scene, pose, step));
    }
    server.await??;
    Ok(())
}
