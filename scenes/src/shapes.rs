//! Planar obstacle primitives shared by the world, the rasteriser and the scorer.
//!
//! Every obstacle of a scene becomes one or more of these: walls are
//! rectangles along their segments, boxes are rectangles, baskets and tables
//! are circles. Coordinates are world metres, angles radians.

use simx_geometry::{bearing, dist, dot, norm, sub, Aabb, Frame, Rotation};

/// A 2-D point or vector in metres.
pub use simx_geometry::Vec2;

/// A convex obstacle primitive in the plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// An oriented rectangle.
    Rect {
        /// Centre, metres.
        center: Vec2,
        /// Half the side lengths along the rectangle's own x and y axes, metres.
        half_extents: Vec2,
        /// Rotation of the rectangle's x axis from world x, radians.
        yaw: f64,
    },
    /// A disc.
    Circle {
        /// Centre, metres.
        center: Vec2,
        /// Radius, metres.
        radius: f64,
    },
}

impl Shape {
    /// Centre of the shape, metres.
    pub fn center(&self) -> Vec2 {
        match *self {
            Shape::Rect { center, .. } | Shape::Circle { center, .. } => center,
        }
    }

    /// Axis-aligned bounding box as (min, max), metres (the server's
    /// spatial grid takes these pairs).
    pub fn aabb(&self) -> (Vec2, Vec2) {
        let b = self.bounding_box();
        (b.min, b.max)
    }

    /// Axis-aligned bounding box, metres.
    pub fn bounding_box(&self) -> Aabb {
        match *self {
            Shape::Rect {
                center,
                half_extents,
                yaw,
            } => Aabb::around(
                center,
                Rotation::from_angle(yaw).aabb_half_extents(half_extents),
            ),
            Shape::Circle { center, radius } => Aabb::around(center, [radius, radius]),
        }
    }

    /// Signed distance from `p` to the shape's boundary, metres: negative inside.
    pub fn signed_distance(&self, p: Vec2) -> f64 {
        match *self {
            Shape::Rect {
                center,
                half_extents,
                yaw,
            } => {
                let local = Frame::new(center, yaw).to_local(p);
                let qx = local[0].abs() - half_extents[0];
                let qy = local[1].abs() - half_extents[1];
                let (ox, oy) = (qx.max(0.0), qy.max(0.0));
                let outside = (ox * ox + oy * oy).sqrt();
                outside + qx.max(qy).min(0.0)
            }
            Shape::Circle { center, radius } => dist(p, center) - radius,
        }
    }

    /// True if `p` lies inside or on the shape.
    pub fn contains(&self, p: Vec2) -> bool {
        self.signed_distance(p) <= 0.0
    }

    /// True if the closed axis-aligned square of centre `c` and half side `h`
    /// touches or overlaps the shape (touching counts, within `1e-9` m).
    pub fn intersects_square(&self, c: Vec2, h: f64) -> bool {
        const EPS: f64 = 1e-9;
        match *self {
            Shape::Circle { center, radius } => {
                let dx = (center[0] - c[0]).abs() - h;
                let dy = (center[1] - c[1]).abs() - h;
                let (dx, dy) = (dx.max(0.0), dy.max(0.0));
                let reach = radius + EPS;
                dx * dx + dy * dy <= reach * reach
            }
            Shape::Rect {
                center,
                half_extents,
                yaw,
            } => {
                // Separating axis test on the square's axes and the rectangle's axes.
                let rotation = Rotation::from_angle(yaw);
                let d = sub(center, c);
                let [ex, ey] = rotation.aabb_half_extents(half_extents);
                if d[0].abs() > h + ex + EPS || d[1].abs() > h + ey + EPS {
                    return false;
                }
                let axes = [rotation.x_axis(), rotation.y_axis()];
                for (k, axis) in axes.iter().enumerate() {
                    let dist = dot(d, *axis).abs();
                    let square_r = h * (axis[0].abs() + axis[1].abs());
                    if dist > square_r + half_extents[k] + EPS {
                        return false;
                    }
                }
                true
            }
        }
    }

    /// The rectangle covering the segment `a`–`b` with the given thickness,
    /// extended by half the thickness at both ends so that the corners of a
    /// polyline close. `None` for a zero-length segment.
    pub fn thick_segment(a: Vec2, b: Vec2, thickness: f64) -> Option<Shape> {
        let len = norm(sub(b, a));
        if len <= 0.0 || !len.is_finite() {
            return None;
        }
        Some(Shape::Rect {
            center: [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
            half_extents: [len / 2.0 + thickness / 2.0, thickness / 2.0],
            yaw: bearing(a, b),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rect_signed_distance_and_square_test() {
        let r = Shape::Rect {
            center: [1.0, 0.0],
            half_extents: [0.5, 0.25],
            yaw: 0.0,
        };
        assert!((r.signed_distance([3.0, 0.0]) - 1.5).abs() < 1e-12);
        assert!((r.signed_distance([1.0, 0.0]) + 0.25).abs() < 1e-12);
        assert!(r.intersects_square([1.6, 0.0], 0.1));
        assert!(!r.intersects_square([1.75, 0.0], 0.1));
        // Touching exactly counts.
        assert!(r.intersects_square([1.6, 0.35], 0.1));
    }

    #[test]
    fn rotated_rect_square_uses_rect_axes() {
        let r = Shape::Rect {
            center: [0.0, 0.0],
            half_extents: [1.0, 0.05],
            yaw: std::f64::consts::FRAC_PI_4,
        };
        // The AABB of the diagonal wall covers (0.6, -0.6) but the wall does not.
        assert!(!r.intersects_square([0.6, -0.6], 0.05));
        assert!(r.intersects_square([0.5, 0.5], 0.05));
    }

    #[test]
    fn circle_square_corner_case() {
        let c = Shape::Circle {
            center: [0.0, 0.0],
            radius: 1.0,
        };
        // Square whose nearest corner is at distance sqrt(2)*0.8 > 1.
        assert!(!c.intersects_square([0.9, 0.9], 0.1));
        assert!(c.intersects_square([0.7, 0.7], 0.1));
    }

    #[test]
    fn thick_segment_rejects_zero_length() {
        assert!(Shape::thick_segment([1.0, 1.0], [1.0, 1.0], 0.1).is_none());
        let s = Shape::thick_segment([0.0, 0.0], [2.0, 0.0], 0.2).unwrap();
        assert!(s.contains([-0.09, 0.0]));
        assert!(!s.contains([-0.11, 0.0]));
    }
}
