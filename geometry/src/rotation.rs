//! Planar rotations, kept as their sine and cosine, and frames.
//!
//! A [`Rotation`] by θ maps `[x, y]` to `[c·x − s·y, s·x + c·y]` with
//! `(s, c) = (sin θ, cos θ)` from `libm::sincos`. Code that already has the
//! sine and cosine (a beam fan's precomputed angles) builds one with
//! [`Rotation::from_sin_cos`] and pays for no transcendental function.

use crate::vector::{sub, Vec2};

/// A rotation of the plane, counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    /// sin θ.
    pub sin: f64,
    /// cos θ.
    pub cos: f64,
}

impl Rotation {
    /// The rotation by `angle` radians: `(sin, cos) = libm::sincos(angle)`.
    #[inline]
    pub fn from_angle(angle: f64) -> Rotation {
        let (sin, cos) = libm::sincos(angle);
        Rotation { sin, cos }
    }

    /// The rotation whose sine and cosine are given (not checked to be unit).
    #[inline]
    pub fn from_sin_cos(sin: f64, cos: f64) -> Rotation {
        Rotation { sin, cos }
    }

    /// `R·v = [c·x − s·y, s·x + c·y]`.
    #[inline]
    pub fn apply(self, v: Vec2) -> Vec2 {
        let (s, c) = (self.sin, self.cos);
        [c * v[0] - s * v[1], s * v[0] + c * v[1]]
    }

    /// `Rᵀ·v = [c·x + s·y, −s·x + c·y]`: a world vector in the rotated frame.
    #[inline]
    pub fn apply_inverse(self, v: Vec2) -> Vec2 {
        let (s, c) = (self.sin, self.cos);
        [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
    }

    /// The rotated frame's x axis, `[c, s]`.
    #[inline]
    pub fn x_axis(self) -> Vec2 {
        [self.cos, self.sin]
    }

    /// The rotated frame's y axis, `[−s, c]`.
    #[inline]
    pub fn y_axis(self) -> Vec2 {
        [-self.sin, self.cos]
    }

    /// Half extents of the axis-aligned box around a rectangle of half
    /// extents `half` (along its own axes) turned by this rotation:
    /// `[|c·hx| + |s·hy|, |s·hx| + |c·hy|]`.
    #[inline]
    pub fn aabb_half_extents(self, half: Vec2) -> Vec2 {
        let (s, c) = (self.sin, self.cos);
        [
            (c * half[0]).abs() + (s * half[1]).abs(),
            (s * half[0]).abs() + (c * half[1]).abs(),
        ]
    }
}

/// A frame of the plane: its origin in the world and its rotation from the
/// world's axes (a pose `(x, y, yaw)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The frame's origin, world coordinates.
    pub origin: Vec2,
    /// The rotation from world axes to the frame's axes.
    pub rotation: Rotation,
}

impl Frame {
    /// The frame at `origin` turned by `yaw` radians.
    #[inline]
    pub fn new(origin: Vec2, yaw: f64) -> Frame {
        Frame {
            origin,
            rotation: Rotation::from_angle(yaw),
        }
    }

    /// A point of the frame in the world: `[ox + c·x − s·y, oy + s·x + c·y]`,
    /// added left to right (which is not `origin + R·p` to the bit).
    #[inline]
    pub fn to_world(&self, p: Vec2) -> Vec2 {
        let (s, c) = (self.rotation.sin, self.rotation.cos);
        [
            self.origin[0] + c * p[0] - s * p[1],
            self.origin[1] + s * p[0] + c * p[1],
        ]
    }

    /// A world point in the frame: `Rᵀ·(p − origin)`.
    #[inline]
    pub fn to_local(&self, p: Vec2) -> Vec2 {
        self.rotation.apply_inverse(sub(p, self.origin))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vector::dist;
    use proptest::prelude::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn a_quarter_turn_takes_x_to_y() {
        let r = Rotation::from_angle(FRAC_PI_2);
        assert!(dist(r.apply([1.0, 0.0]), [0.0, 1.0]) < 1e-15);
        assert!(dist(r.apply_inverse([0.0, 1.0]), [1.0, 0.0]) < 1e-15);
        assert!(dist(r.x_axis(), [0.0, 1.0]) < 1e-15);
        assert!(dist(r.y_axis(), [-1.0, 0.0]) < 1e-15);
        let e = r.aabb_half_extents([2.0, 0.5]);
        assert!(dist(e, [0.5, 2.0]) < 1e-15, "{e:?}");
    }

    #[test]
    fn frames_place_points_in_the_world() {
        let f = Frame::new([1.0, 2.0], FRAC_PI_2);
        assert!(dist(f.to_world([1.0, 0.0]), [1.0, 3.0]) < 1e-15);
        assert!(dist(f.to_local([1.0, 3.0]), [1.0, 0.0]) < 1e-15);
    }

    fn point() -> impl Strategy<Value = Vec2> {
        [-1e3..1e3f64, -1e3..1e3f64]
    }

    proptest! {
        #[test]
        fn rotations_keep_lengths_and_invert(v in point(), angle in -10.0..10.0f64) {
            let r = Rotation::from_angle(angle);
            let w = r.apply(v);
            prop_assert!(dist(r.apply_inverse(w), v) <= 1e-9);
            prop_assert!((crate::vector::norm(w) - crate::vector::norm(v)).abs() <= 1e-9);
        }

        #[test]
        fn to_local_undoes_to_world(p in point(), o in point(), yaw in -10.0..10.0f64) {
            let f = Frame::new(o, yaw);
            prop_assert!(dist(f.to_local(f.to_world(p)), p) <= 1e-9);
        }

        #[test]
        fn the_box_holds_the_turned_rectangle(h in [0.0..10.0f64, 0.0..10.0f64], yaw in -4.0..4.0f64) {
            let f = Frame::new([0.0, 0.0], yaw);
            let e = f.rotation.aabb_half_extents(h);
            for corner in [[h[0], h[1]], [-h[0], h[1]], [h[0], -h[1]], [-h[0], -h[1]]] {
                let w = f.to_world(corner);
                prop_assert!(w[0].abs() <= e[0] + 1e-12 && w[1].abs() <= e[1] + 1e-12);
            }
        }
    }
}
