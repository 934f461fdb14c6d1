//! The world as the live view and its MCAP log see it (`simx-view`).
//!
//! The world itself knows nothing of the view: this module reads a
//! [`World`] after a step and turns it into a [`ViewFrame`]; the
//! simulation task publishes it through a [`ViewTap`], and
//! [`replay_in_view`] plays a record on the page.
//!
//! | file | what it holds |
//! |---|---|
//! | `mod.rs` | [`world_frame`]: one picture of the world |
//! | `tap.rs` | [`ViewTap`]: sampling frames for the page (≤ 30 per second of wall clock, only while a page is open), MCAP at 10 Hz of simulated time, map signals |
//! | `replay.rs` | [`replay_in_view`]: a record played on the page, with pause, step and speed |

mod replay;
mod tap;

use simx_view::{RobotView, ScanView, ViewFrame};

use crate::world::World;
pub use replay::replay_in_view;
pub use tap::{ViewTap, MCAP_RATE};

/// One picture of `world`: time, step, every robot's footprint, heading
/// and laser hits (rays that reach the laser's range hit nothing and are
/// left out). `pacing`, `clients` and the real-time factor are the
/// caller's to fill in.
pub fn world_frame(world: &World) -> ViewFrame {
    let range = world.beam_fan().range;
    let robots = world
        .robots()
        .iter()
        .enumerate()
        .map(|(i, robot)| {
            let scan = robot.scan.as_ref().map(|scan| {
                let points = world.scan_points_world(i).unwrap_or_default();
                ScanView {
                    origin: scan.origin,
                    hits: scan
                        .ranges
                        .iter()
                        .zip(points)
                        .filter(|(d, _)| **d < range)
                        .map(|(_, p)| [p[0] as f32, p[1] as f32])
                        .collect(),
                }
            });
            RobotView {
                name: world.scene().robots[i].name.clone(),
                x: robot.pose.x,
                y: robot.pose.y,
                yaw: robot.pose.yaw,
                half_extents: robot.model.footprint_half_extents(),
                scan,
            }
        })
        .collect();
    ViewFrame {
        time: world.time(),
        step: world.steps(),
        robots,
        ..ViewFrame::default()
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;

    #[test]
    fn a_scanning_robot_has_hits_on_the_walls() {
        let scene = Arc::new(simx_scenes::builtin("thesis_room").unwrap());
        let mut world = World::new(scene.clone(), 1);
        world.signals.set_int(crate::world::HOKUYO_SIGNAL, 2);
        world.step();
        let frame = world_frame(&world);
        assert_eq!(frame.step, 1);
        let robot = &frame.robots[0];
        assert_eq!(robot.name, "youBot");
        let scan = robot.scan.as_ref().expect("a scan");
        assert!(scan.hits.len() > 100, "{} hits", scan.hits.len());
        let bounds = scene.bounds;
        for h in &scan.hits {
            let inside = (0..2).all(|k| {
                f64::from(h[k]) >= bounds.min[k] - 0.5 && f64::from(h[k]) <= bounds.max[k] + 0.5
            });
            assert!(inside, "hit {h:?} outside the scene");
        }
    }
}
