//! The turn guard (not in the thesis): before a turn on the spot, whether
//! the footprint's corners would sweep over something the robot can see or
//! has mapped, and if so, backing away from it first.
//!
//! The thesis maps only while it scans, and its roadmap nodes may lie next
//! to space it has not seen, so a waypoint can be nearer a wall than the
//! corners of a turning youBot reach (0.353 m). The laser, though, sees the
//! wall by then: a turn that would touch what this step's scan shows is put
//! off until the robot has backed straight away from the nearest such point.

use std::f64::consts::TAU;

use simx_geometry::{angdiff, dist, sub, Rotation, Vec2};
use simx_scenes::RobotModel;

use crate::error::Result;

use super::escape::{away_from_closest, Escape, ESCAPE_DISTANCE};
use super::plan_map::occupied_near;
use super::stage::Stage;
use super::Explorer;

/// Angular step of the swept check, radians: 2°, 1.2 cm at the corners.
const SWEEP_STEP: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// Margin round the footprint, metres: a mapped wall's face may lie half a
/// cell (5 cm) nearer than its cell's centre.
const SWEEP_MARGIN: f64 = 0.05;

/// The youBot footprint's half extents, [`SWEEP_MARGIN`] larger, metres.
fn swept_half_extents() -> Vec2 {
    RobotModel::YouBot
        .footprint_half_extents()
        .map(|h| h + SWEEP_MARGIN)
}

/// The points of `points` that the youBot's footprint, inflated by
/// [`SWEEP_MARGIN`], covers at some heading while turning on the spot at
/// `pos` from `yaw` by `turn` radians (signed; a full turn is ±2π).
pub(super) fn swept(pos: Vec2, yaw: f64, turn: f64, points: &[Vec2]) -> Vec<Vec2> {
    let [hx, hy] = swept_half_extents();
    let reach = libm::hypot(hx, hy);
    let steps = (turn.abs() / SWEEP_STEP).ceil().max(1.0) as usize;
    let headings: Vec<Rotation> = (0..=steps)
        .map(|k| Rotation::from_angle(yaw + turn * k as f64 / steps as f64))
        .collect();
    points
        .iter()
        .copied()
        .filter(|&q| dist(pos, q) <= reach)
        .filter(|&q| {
            headings.iter().any(|r| {
                let [x, y] = r.apply_inverse(sub(q, pos));
                x.abs() <= hx && y.abs() <= hy
            })
        })
        .collect()
}

impl Explorer<'_> {
    /// The turn guard, before `turn` (a rotate or a scan stage): if the
    /// turn would sweep the footprint over this step's laser hits or the
    /// map's occupied cells, back away from the nearest of them first, far
    /// enough for the footprint's corners to clear it (at least
    /// [`ESCAPE_DISTANCE`]; counted as an escape), then turn. Teammates are
    /// left to the escape guard and the teammates' rules: they move.
    pub(super) fn turn_guard(&mut self, turn: Stage, now: f64) -> Result<Stage> {
        let sweep = match &turn {
            Stage::Rotate { heading, .. } => angdiff(*heading, self.pose.yaw),
            Stage::Scan(_) => TAU,
            _ => return Ok(turn),
        };
        let pos = self.pose.pos;
        let mut near = self.live_hits()?;
        let [hx, hy] = swept_half_extents();
        let reach = libm::hypot(hx, hy);
        near.extend(occupied_near(self.map.grid(), pos, reach));
        let touched = swept(pos, self.pose.yaw, sweep, &near);
        let Some((away, d)) = away_from_closest(pos, touched.into_iter()) else {
            return Ok(turn);
        };
        tracing::debug!(robot = %self.cfg.robot, x = pos[0], y = pos[1], nearest = d, "a turn would touch: backing away");
        self.record.escapes += 1;
        let distance = (reach - d).max(ESCAPE_DISTANCE);
        Ok(Stage::Escape {
            escape: Escape::new(now, pos, Some(away), distance),
            resume: Box::new(turn),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn a_turn_touches_what_its_corners_sweep_and_nothing_else() {
        // A youBot at the origin, yaw 0: body x (±0.208 m) is world x,
        // body y (±0.285 m) world y; a wall point 0.3 m to its right.
        let wall = [0.3, 0.0];
        // Not touched where it stands, nor by a 10° turn.
        assert!(swept([0.0, 0.0], 0.0, 0.0, &[wall]).is_empty());
        assert!(swept([0.0, 0.0], 0.0, 10f64.to_radians(), &[wall]).is_empty());
        // A quarter turn brings the long side round to it, either way.
        assert_eq!(swept([0.0, 0.0], 0.0, FRAC_PI_2, &[wall]), vec![wall]);
        assert_eq!(swept([0.0, 0.0], 0.0, -FRAC_PI_2, &[wall]), vec![wall]);
        // Out of reach of the corners (0.353 m + the margin): never.
        assert!(swept([0.0, 0.0], 0.0, TAU, &[[0.45, 0.0]]).is_empty());
        // Where it stands, the ends of the long axis are touched at once.
        assert_eq!(swept([1.0, 1.0], 0.0, 0.0, &[[1.0, 1.3]]), vec![[1.0, 1.3]]);
    }
}
