//! Offices: two rows of rooms off a straight corridor, one door each, with
//! furniture as boxes; sometimes one room has no door at all.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::draft::{mm, Draft, WALL};
use crate::shapes::Vec2;

/// Narrowest corridor, metres of clear width.
pub const MIN_CORRIDOR: f64 = 1.4;
/// Narrowest door, metres of clear width.
pub const MIN_DOOR: f64 = 0.9;
/// Clearance kept around free-standing furniture, metres.
const FURNITURE_CLEARANCE: f64 = 0.9;

/// The rooms of one side of the corridor: x extents, and the y of the
/// corridor wall and of the outer wall.
struct Row {
    cuts: Vec<f64>,
    door_y: f64,
    far_y: f64,
}

/// An office floor for `seed`.
pub fn office(rng: &mut ChaCha8Rng) -> Draft {
    let hx = mm(rng.random_range(6.0..7.0));
    let hy = mm(rng.random_range(5.0..7.0));
    let cw = mm(rng.random_range(MIN_CORRIDOR..2.0));
    let cy = mm(rng.random_range(-0.8..0.8));
    let mut d = Draft {
        bounds: ([-7.5, -7.5], [7.5, 7.5]),
        ..Draft::default()
    };
    d.polyline(vec![[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]]);
    let rows = [
        Row {
            cuts: partition(rng, hx),
            door_y: cy + cw / 2.0,
            far_y: hy,
        },
        Row {
            cuts: partition(rng, hx),
            door_y: cy - cw / 2.0,
            far_y: -hy,
        },
    ];
    let rooms = rows[0].cuts.len() - 1 + rows[1].cuts.len() - 1;
    // One office in three has a room with no door, which coverage leaves out.
    let sealed =
        (rng.random_range(0..3u32) == 0).then(|| rng.random_range(0..rooms as u32) as usize);
    let mut room = 0;
    for row in &rows {
        let mut door_wall_from = -hx;
        for w in row.cuts.windows(2) {
            let (left, right) = (w[0], w[1]);
            if left > -hx {
                d.wall([left, row.door_y], [left, row.far_y]);
            }
            if sealed != Some(room) {
                let door = mm(rng.random_range(MIN_DOOR..1.2));
                let x = mm(rng.random_range(left + 0.3 + door / 2.0..right - 0.3 - door / 2.0));
                // Segments grow by half a thickness at each end: the clear gap is `door`.
                d.wall(
                    [door_wall_from, row.door_y],
                    [x - door / 2.0 - WALL / 2.0, row.door_y],
                );
                door_wall_from = x + door / 2.0 + WALL / 2.0;
            }
            furnish(rng, &mut d, left, right, row);
            room += 1;
        }
        d.wall([door_wall_from, row.door_y], [hx, row.door_y]);
    }
    let heading = [0.0, 0.5, 1.0, -0.5][rng.random_range(0..4u32) as usize] * std::f64::consts::PI;
    d.robot = [mm(rng.random_range(-hx + 1.0..hx - 1.0)), cy, heading];
    d.description = format!(
        "An office of {:.1} m x {:.1} m: {rooms} rooms off a corridor {cw:.2} m wide{}.",
        2.0 * hx,
        2.0 * hy,
        if sealed.is_some() {
            ", one of them with no door"
        } else {
            ""
        }
    );
    d
}

/// Room boundaries along x from `-hx` to `hx`: rooms of about 3.3 m, each
/// at least 2.4 m wide.
fn partition(rng: &mut ChaCha8Rng, hx: f64) -> Vec<f64> {
    let n = (2.0 * hx / 3.3).round().max(2.0) as u32;
    let width = 2.0 * hx / n as f64;
    let mut cuts = vec![-hx];
    for k in 1..n {
        cuts.push(mm(-hx + k as f64 * width + rng.random_range(-0.4..0.4)));
    }
    cuts.push(hx);
    cuts
}

/// Boxes in the far corners of a room, against both walls (so that no
/// pocket is left behind them), and sometimes a table in the middle.
fn furnish(rng: &mut ChaCha8Rng, d: &mut Draft, left: f64, right: f64, row: &Row) {
    let side = (row.far_y - row.door_y).signum();
    let depth_of_room = (row.far_y - row.door_y).abs();
    let mut far_depth: f64 = 0.0;
    let mut room_left = right - left;
    for corner in [left, right] {
        let w = mm(rng.random_range(0.5..1.4));
        let depth = mm(rng.random_range(0.4..0.8));
        if rng.random_range(0..3u32) == 0 || w + FURNITURE_CLEARANCE > room_left {
            continue;
        }
        room_left -= w + FURNITURE_CLEARANCE;
        far_depth = far_depth.max(depth);
        let x = if corner == left {
            left + w / 2.0
        } else {
            right - w / 2.0
        };
        d.boxes
            .push(([x, row.far_y - side * depth / 2.0], [w, depth], 0.0));
    }
    let table: Vec2 = [
        mm(rng.random_range(0.6..1.2)),
        mm(rng.random_range(0.5..0.8)),
    ];
    let free_depth = depth_of_room - far_depth - 2.0 * FURNITURE_CLEARANCE;
    let free_width = right - left - 2.0 * FURNITURE_CLEARANCE;
    if rng.random_range(0..2u32) == 0 && free_depth > table[1] && free_width > table[0] {
        let x = mm((left + right) / 2.0);
        let y = mm(row.door_y + side * (depth_of_room - far_depth) / 2.0);
        d.boxes.push(([x, y], table, 0.0));
    }
}
