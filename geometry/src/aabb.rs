//! Axis-aligned boxes, metres.

use crate::vector::Vec2;

/// A closed axis-aligned box `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower-left corner.
    pub min: Vec2,
    /// Upper-right corner.
    pub max: Vec2,
}

impl Aabb {
    /// The box from `min` to `max`.
    #[inline]
    pub fn new(min: Vec2, max: Vec2) -> Aabb {
        Aabb { min, max }
    }

    /// The box of centre `center` and half extents `half`:
    /// `[center − half, center + half]`.
    #[inline]
    pub fn around(center: Vec2, half: Vec2) -> Aabb {
        Aabb {
            min: [center[0] - half[0], center[1] - half[1]],
            max: [center[0] + half[0], center[1] + half[1]],
        }
    }

    /// True if `p` lies inside or on the box.
    #[inline]
    pub fn contains(&self, p: Vec2) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }

    /// True if the two closed boxes share a point.
    #[inline]
    pub fn intersects(&self, other: &Aabb) -> bool {
        self.min[0] <= other.max[0]
            && other.min[0] <= self.max[0]
            && self.min[1] <= other.max[1]
            && other.min[1] <= self.max[1]
    }

    /// The smallest box holding both.
    #[inline]
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: [self.min[0].min(other.min[0]), self.min[1].min(other.min[1])],
            max: [self.max[0].max(other.max[0]), self.max[1].max(other.max[1])],
        }
    }

    /// Squared distance from `p` to the box (0 inside): `dx² + dy²` with
    /// `dx = max(min.x − px, px − max.x, 0)`, likewise `dy`.
    #[inline]
    pub fn distance_squared_to(&self, p: Vec2) -> f64 {
        let dx = (self.min[0] - p[0]).max(p[0] - self.max[0]).max(0.0);
        let dy = (self.min[1] - p[1]).max(p[1] - self.max[1]).max(0.0);
        dx * dx + dy * dy
    }

    /// Width and height, `max − min`.
    #[inline]
    pub fn size(&self) -> Vec2 {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn boxes_contain_meet_and_measure() {
        let a = Aabb::around([1.0, 1.0], [1.0, 0.5]);
        assert_eq!(a, Aabb::new([0.0, 0.5], [2.0, 1.5]));
        assert!(a.contains([2.0, 1.5]) && !a.contains([2.1, 1.0]));
        let b = Aabb::new([2.0, 0.0], [3.0, 1.0]);
        assert!(a.intersects(&b), "touching counts");
        assert!(!a.intersects(&Aabb::new([2.1, 0.0], [3.0, 1.0])));
        assert_eq!(a.union(&b), Aabb::new([0.0, 0.0], [3.0, 1.5]));
        assert_eq!(a.distance_squared_to([3.0, 1.0]), 1.0);
        assert_eq!(a.distance_squared_to([1.0, 1.0]), 0.0);
        assert_eq!(a.size(), [2.0, 1.0]);
    }

    proptest! {
        #[test]
        fn a_point_is_inside_exactly_when_its_distance_is_zero(
            c in [-1e3..1e3f64, -1e3..1e3f64],
            h in [0.0..1e2f64, 0.0..1e2f64],
            p in [-1e3..1e3f64, -1e3..1e3f64],
        ) {
            let a = Aabb::around(c, h);
            prop_assert_eq!(a.contains(p), a.distance_squared_to(p) == 0.0);
            prop_assert!(a.union(&Aabb::new(p, p)).contains(p));
        }
    }
}
