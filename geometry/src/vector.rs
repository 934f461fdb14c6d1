//! 2-D points and vectors, metres unless a caller says otherwise.

/// A 2-D point or vector, `[x, y]`.
pub type Vec2 = [f64; 2];

/// `a + b`, component-wise.
#[inline]
pub fn add(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] + b[0], a[1] + b[1]]
}

/// `a − b`, component-wise.
#[inline]
pub fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}

/// `k · v`, evaluated as `[k·x, k·y]`.
#[inline]
pub fn scale(v: Vec2, k: f64) -> Vec2 {
    [k * v[0], k * v[1]]
}

/// The dot product `a·b = ax·bx + ay·by`.
#[inline]
pub fn dot(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The Euclidean length `√(x² + y²)`.
#[inline]
pub fn norm(v: Vec2) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// The Euclidean distance `√(dx² + dy²)` with `d = a − b` (symmetric to
/// the bit: `(−d)² = d²`).
#[inline]
pub fn dist(a: Vec2, b: Vec2) -> f64 {
    norm(sub(a, b))
}

/// The direction from `from` to `to`, radians from the x axis:
/// `atan2(dy, dx)` with `d = to − from` (libm's `atan2`).
#[inline]
pub fn bearing(from: Vec2, to: Vec2) -> f64 {
    libm::atan2(to[1] - from[1], to[0] - from[0])
}

/// Distance from `p` to the segment from `a` to `b`: to the point
/// `a + u·(b − a)`, `u = ((p − a)·(b − a)) / |b − a|²` clamped to [0, 1]
/// (`u = 0` for a segment of zero length).
pub fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = sub(b, a);
    let len2 = dot(ab, ab);
    let u = if len2 > 0.0 {
        (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, add(a, scale(ab, u)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn segment_distance_clamps_to_the_ends() {
        let (a, b) = ([0.0, 0.0], [2.0, 0.0]);
        assert!((segment_distance([1.0, 0.5], a, b) - 0.5).abs() < 1e-12);
        assert!((segment_distance([3.0, 0.0], a, b) - 1.0).abs() < 1e-12);
        assert!((segment_distance([-0.3, -0.4], a, b) - 0.5).abs() < 1e-12);
        assert!((segment_distance([1.0, 1.0], a, a) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn bearing_is_measured_from_the_x_axis() {
        assert_eq!(bearing([1.0, 1.0], [2.0, 1.0]), 0.0);
        assert!((bearing([0.0, 0.0], [0.0, -3.0]) + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    fn point() -> impl Strategy<Value = Vec2> {
        [-1e3..1e3f64, -1e3..1e3f64]
    }

    proptest! {
        #[test]
        fn distance_is_symmetric_to_the_bit(a in point(), b in point()) {
            prop_assert_eq!(dist(a, b).to_bits(), dist(b, a).to_bits());
            prop_assert!(dist(a, b) <= (a[0] - b[0]).abs() + (a[1] - b[1]).abs() + 1e-9);
        }

        #[test]
        fn the_segment_is_never_farther_than_its_ends(p in point(), a in point(), b in point()) {
            let d = segment_distance(p, a, b);
            prop_assert!(d <= dist(p, a) + 1e-9 && d <= dist(p, b) + 1e-9);
            prop_assert!(d >= 0.0);
        }
    }
}
