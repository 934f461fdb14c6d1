//! Cluttered halls: one large room with boxes and cylinders scattered at
//! random, every gap wide enough for the youBot.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::draft::{mm, Draft, WALL};
use crate::shapes::Vec2;

/// The least gap between any two obstacles, or an obstacle and a wall,
/// metres: room for the youBot (0.57 m wide) and a margin.
pub const MIN_GAP: f64 = 0.9;

/// A cluttered hall for `seed`.
pub fn cluttered(rng: &mut ChaCha8Rng) -> Draft {
    let h = mm(rng.random_range(5.5..7.0));
    let wanted = rng.random_range(10..23u32) as usize;
    let mut d = Draft {
        bounds: ([-7.5, -7.5], [7.5, 7.5]),
        ..Draft::default()
    };
    d.polyline(vec![[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]]);
    let start: Vec2 = [
        mm(rng.random_range(-h + 1.0..h - 1.0)),
        mm(rng.random_range(-h + 1.0..h - 1.0)),
    ];
    // Bounding discs of what is placed so far: the robot's start first.
    let mut discs: Vec<(Vec2, f64)> = vec![(start, 0.5)];
    let mut attempts = 0;
    while discs.len() <= wanted && attempts < 5000 {
        attempts += 1;
        let is_box = rng.random_range(0..5u32) < 3;
        let size: Vec2 = [
            mm(rng.random_range(0.3..1.2)),
            mm(rng.random_range(0.3..1.2)),
        ];
        let radius = mm(rng.random_range(0.15..0.5));
        let yaw = mm(rng.random_range(0.0..std::f64::consts::PI));
        let bound = if is_box {
            0.5 * (size[0] * size[0] + size[1] * size[1]).sqrt()
        } else {
            radius
        };
        let reach = h - WALL / 2.0 - MIN_GAP - bound;
        if reach <= 0.0 {
            continue;
        }
        let c: Vec2 = [
            mm(rng.random_range(-reach..reach)),
            mm(rng.random_range(-reach..reach)),
        ];
        let clear = discs.iter().all(|(q, r)| {
            let (dx, dy) = (c[0] - q[0], c[1] - q[1]);
            (dx * dx + dy * dy).sqrt() >= r + bound + MIN_GAP
        });
        if !clear {
            continue;
        }
        discs.push((c, bound));
        if is_box {
            d.boxes.push((c, size, yaw));
        } else {
            d.cylinders.push((c, radius));
        }
    }
    let heading = mm(rng.random_range(-std::f64::consts::PI..std::f64::consts::PI));
    d.robot = [start[0], start[1], heading];
    d.description = format!(
        "A hall of {:.1} m x {:.1} m with {} boxes and {} cylinders, gaps of {MIN_GAP} m or more.",
        2.0 * h,
        2.0 * h,
        d.boxes.len(),
        d.cylinders.len()
    );
    d
}
