//! The primitives the ray caster tests beams against: the edges of convex
//! polygons (rectangles) and discs, with the ray test prepared once per
//! origin so that a fan's beams share what does not depend on the beam.

use simx_scenes::{Shape, Vec2};

/// A primitive the caster tests rays against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// One side of a convex polygon, from `a` to `b`, with the polygon on its left.
    Edge {
        /// Start point, metres.
        a: Vec2,
        /// End point, metres.
        b: Vec2,
    },
    /// A disc.
    Circle {
        /// Centre, metres.
        center: Vec2,
        /// Radius, metres.
        radius: f64,
    },
}

impl Primitive {
    /// Append the primitives of `shape` to `out` (a rectangle gives four
    /// counter-clockwise edges, a circle one circle).
    pub fn push_shape(shape: &Shape, out: &mut Vec<Primitive>) {
        match *shape {
            Shape::Circle { center, radius } => out.push(Primitive::Circle { center, radius }),
            Shape::Rect {
                center,
                half_extents,
                yaw,
            } => {
                let corners = rect_corners(center, half_extents, yaw);
                for k in 0..4 {
                    out.push(Primitive::Edge {
                        a: corners[k],
                        b: corners[(k + 1) % 4],
                    });
                }
            }
        }
    }

    /// Axis-aligned bounding box `(min, max)`, metres.
    pub fn bounds(&self) -> (Vec2, Vec2) {
        match *self {
            Primitive::Edge { a, b } => (
                [a[0].min(b[0]), a[1].min(b[1])],
                [a[0].max(b[0]), a[1].max(b[1])],
            ),
            Primitive::Circle { center, radius } => (
                [center[0] - radius, center[1] - radius],
                [center[0] + radius, center[1] + radius],
            ),
        }
    }

    /// Distance along the unit ray `o + t·d` to the first hit, if any, with `t > 0`.
    #[inline]
    pub fn ray_hit(&self, o: Vec2, d: Vec2) -> Option<f64> {
        self.prepare(o).hit(d)
    }

    /// The ray test from origin `o`, its beam-independent terms worked out.
    #[inline]
    pub(super) fn prepare(&self, o: Vec2) -> Prepared {
        match *self {
            Primitive::Edge { a, b } => {
                let e = [b[0] - a[0], b[1] - a[1]];
                let w = [a[0] - o[0], a[1] - o[1]];
                Prepared::Edge {
                    e,
                    w,
                    tn: w[0] * e[1] - w[1] * e[0],
                }
            }
            Primitive::Circle { center, radius } => {
                let m = [o[0] - center[0], o[1] - center[1]];
                Prepared::Circle {
                    m,
                    c: m[0] * m[0] + m[1] * m[1] - radius * radius,
                }
            }
        }
    }

    /// The two points relative to `o` whose directions bound the primitive
    /// as seen from `o` (clockwise first), its distance from `o` (metres), or
    /// `None` if no ray from `o` can hit it first (an edge seen from behind or
    /// edge-on). The bounds are `None` when every direction can hit it (`o`
    /// inside a disc).
    #[inline]
    pub(super) fn silhouette(&self, o: Vec2) -> Option<(Option<(Vec2, Vec2)>, f64)> {
        match *self {
            Primitive::Edge { a, b } => {
                let pa = [a[0] - o[0], a[1] - o[1]];
                let pb = [b[0] - o[0], b[1] - o[1]];
                // The polygon lies on the left of a→b: the edge faces o only if o is on its right.
                let cross = pa[0] * pb[1] - pa[1] * pb[0];
                if cross >= 0.0 {
                    return None;
                }
                let e = [pb[0] - pa[0], pb[1] - pa[1]];
                let len2 = e[0] * e[0] + e[1] * e[1];
                let u = (-(pa[0] * e[0] + pa[1] * e[1]) / len2).clamp(0.0, 1.0);
                let q = [pa[0] + u * e[0], pa[1] + u * e[1]];
                let dist = (q[0] * q[0] + q[1] * q[1]).sqrt();
                // Seen from the right, b is clockwise of a.
                Some((Some((pb, pa)), dist))
            }
            Primitive::Circle { center, radius } => {
                let c = [center[0] - o[0], center[1] - o[1]];
                let d2 = c[0] * c[0] + c[1] * c[1];
                if d2 <= radius * radius {
                    return Some((None, 0.0));
                }
                let d = d2.sqrt();
                // Tangent directions: the centre direction turned by ±asin(r/d).
                let sin = radius / d;
                let cos = (1.0 - sin * sin).sqrt();
                let right = [cos * c[0] + sin * c[1], -sin * c[0] + cos * c[1]];
                let left = [cos * c[0] - sin * c[1], sin * c[0] + cos * c[1]];
                Some((Some((right, left)), d - radius))
            }
        }
    }
}

/// The four corners of a rectangle, counter-clockwise.
pub fn rect_corners(center: Vec2, half: Vec2, yaw: f64) -> [Vec2; 4] {
    let (s, c) = libm::sincos(yaw);
    let local = [
        [-half[0], -half[1]],
        [half[0], -half[1]],
        [half[0], half[1]],
        [-half[0], half[1]],
    ];
    local.map(|p| {
        [
            center[0] + c * p[0] - s * p[1],
            center[1] + s * p[0] + c * p[1],
        ]
    })
}

/// A primitive's ray test from one origin (see [`Primitive::prepare`]).
#[derive(Debug, Clone, Copy)]
pub(super) enum Prepared {
    /// An edge from `a` to `b`: `e = b − a`, `w = a − o`, and `w × e`.
    Edge { e: Vec2, w: Vec2, tn: f64 },
    /// A disc round `center`: `m = o − center` and `m·m − r²`.
    Circle { m: Vec2, c: f64 },
}

impl Prepared {
    /// Distance along the unit direction `d` to the first hit, if any, with `t > 0`.
    #[inline]
    pub(super) fn hit(&self, d: Vec2) -> Option<f64> {
        match *self {
            Prepared::Edge { e, w, tn } => {
                let denom = d[0] * e[1] - d[1] * e[0];
                if denom.abs() < 1e-15 {
                    return None;
                }
                // t = tn/denom > 0 and s = sn/denom in [0, 1], tested before the one division.
                let sn = w[0] * d[1] - w[1] * d[0];
                let (tn, sn, den) = if denom > 0.0 {
                    (tn, sn, denom)
                } else {
                    (-tn, -sn, -denom)
                };
                (tn > 0.0 && sn >= 0.0 && sn <= den).then(|| tn / den)
            }
            Prepared::Circle { m, c } => {
                let b = m[0] * d[0] + m[1] * d[1];
                if c > 0.0 && b > 0.0 {
                    return None;
                }
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let t = -b - disc.sqrt();
                Some(if t > 0.0 { t } else { 0.0 })
            }
        }
    }
}
