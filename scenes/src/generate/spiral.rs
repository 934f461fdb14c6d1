//! Spirals: one long corridor winding inwards around a square, from a dead
//! end at the outer corner to a dead end near the centre.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::draft::{mm, Draft, WALL};
use crate::shapes::Vec2;

/// Narrowest corridor, metres of clear width.
pub const MIN_WIDTH: f64 = 1.3;

/// A spiral for `seed`.
pub fn spiral(rng: &mut ChaCha8Rng) -> Draft {
    let half = mm(rng.random_range(6.0..7.0));
    let width = mm(rng.random_range(MIN_WIDTH..1.7));
    let pitch = width + WALL;
    let mut d = Draft {
        bounds: ([-7.5, -7.5], [7.5, 7.5]),
        ..Draft::default()
    };
    d.polyline(vec![
        [-half, -half],
        [half, -half],
        [half, half],
        [-half, half],
        [-half, -half],
    ]);
    let inner = spiral_wall(half, pitch);
    let legs = inner.len() - 1;
    d.polyline(inner);
    d.robot = [
        mm(-half + pitch / 2.0),
        mm(-half + pitch / 2.0),
        std::f64::consts::PI,
    ];
    d.description = format!(
        "A square spiral corridor {width:.2} m wide in a {:.1} m square, {legs} legs long.",
        2.0 * half
    );
    d
}

/// The inner wall: from the bottom wall, up, right, down, left, up, …,
/// each pair of legs one pitch shorter, until a leg would be shorter than
/// two pitches.
fn spiral_wall(half: f64, pitch: f64) -> Vec<Vec2> {
    const TURNS: [Vec2; 4] = [[0.0, 1.0], [1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]];
    let mut p: Vec2 = [mm(-half + pitch), -half];
    let mut points = vec![p];
    let mut length = 2.0 * half - pitch;
    for k in 0.. {
        if length < 2.0 * pitch {
            break;
        }
        let dir = TURNS[k % 4];
        p = [mm(p[0] + dir[0] * length), mm(p[1] + dir[1] * length)];
        points.push(p);
        if k % 2 == 0 {
            length -= pitch;
        }
    }
    points
}
