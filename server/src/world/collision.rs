//! Collision: whether a robot's footprint at a pose is free of the scene's
//! obstacles, of the other robots and of the scene's bounds.

use parry2d_f64::na::{Isometry2, Translation2, UnitComplex, Vector2};
use parry2d_f64::shape::{Ball, Cuboid, SharedShape};
use simx_scenes::{Pose2, Shape};

use super::raycast::rect_corners;
use super::World;

impl World {
    /// True if robot `i` at `pose` overlaps no obstacle, no other robot, and stays in bounds.
    pub fn footprint_free(&mut self, i: usize, pose: Pose2) -> bool {
        let model = self.robots[i].model;
        let half = model.footprint_half_extents();
        let cuboid = Cuboid::new(Vector2::new(half[0], half[1]));
        let iso = isometry(pose.x, pose.y, pose.yaw);
        let corners = rect_corners([pose.x, pose.y], half, pose.yaw);
        let b = self.scene.bounds;
        if corners.iter().any(|c| !b.contains(*c)) {
            return false;
        }
        let lo = [
            corners.iter().map(|c| c[0]).fold(f64::INFINITY, f64::min),
            corners.iter().map(|c| c[1]).fold(f64::INFINITY, f64::min),
        ];
        let hi = [
            corners
                .iter()
                .map(|c| c[0])
                .fold(f64::NEG_INFINITY, f64::max),
            corners
                .iter()
                .map(|c| c[1])
                .fold(f64::NEG_INFINITY, f64::max),
        ];
        self.scratch.dedup.begin(self.statics.len());
        self.scratch.near.clear();
        let (dedup, near) = (&mut self.scratch.dedup, &mut self.scratch.near);
        self.static_grid.query(lo, hi, |k| {
            if dedup.first(k) {
                near.push(k);
            }
        });
        for &k in &self.scratch.near {
            if overlaps(&iso, &cuboid, &self.statics[k as usize]) {
                return false;
            }
        }
        for (j, other) in self.robots.iter().enumerate() {
            if j == i {
                continue;
            }
            let dx = other.pose.x - pose.x;
            let dy = other.pose.y - pose.y;
            let reach = model.footprint_radius() + other.model.footprint_radius();
            if dx * dx + dy * dy > reach * reach {
                continue;
            }
            if overlaps(&iso, &cuboid, &other.model.footprint_at(other.pose)) {
                return false;
            }
        }
        true
    }
}

fn overlaps(iso: &Isometry2<f64>, cuboid: &Cuboid, shape: &Shape) -> bool {
    let (other_iso, other) = to_parry(shape);
    parry2d_f64::query::intersection_test(iso, cuboid, &other_iso, other.as_ref()).unwrap_or(true)
}

/// The planar pose at (`x`, `y`) metres with heading `yaw` radians, built
/// from libm's sine and cosine (`Isometry2::new` uses the platform's).
fn isometry(x: f64, y: f64, yaw: f64) -> Isometry2<f64> {
    let (s, c) = libm::sincos(yaw);
    Isometry2::from_parts(
        Translation2::new(x, y),
        UnitComplex::from_cos_sin_unchecked(c, s),
    )
}

/// A scene shape as a parry shape and its pose.
pub(super) fn to_parry(shape: &Shape) -> (Isometry2<f64>, SharedShape) {
    match *shape {
        Shape::Rect {
            center,
            half_extents,
            yaw,
        } => (
            isometry(center[0], center[1], yaw),
            SharedShape::new(Cuboid::new(Vector2::new(half_extents[0], half_extents[1]))),
        ),
        Shape::Circle { center, radius } => (
            isometry(center[0], center[1], 0.0),
            SharedShape::new(Ball::new(radius)),
        ),
    }
}
