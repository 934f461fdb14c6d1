//! A ray caster built for laser scans: many rays from one origin.
//!
//! Static geometry is reduced to primitives (rectangle edges with outward
//! normals, and circles) kept in a uniform grid. A scan gathers the primitives
//! within range once, drops edges that face away from the origin (every
//! rectangle is convex, so its front edges hide its back edges), and tests
//! each primitive only against the beams inside the angle it subtends. The
//! cost grows with what is near the sensor, not with the size of the scene.

use std::f64::consts::PI;

use simx_scenes::{Shape, Vec2};

use super::grid::{Dedup, SpatialGrid};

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

    fn aabb(&self) -> (Vec2, Vec2) {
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
        match *self {
            Primitive::Edge { a, b } => {
                let e = [b[0] - a[0], b[1] - a[1]];
                let denom = d[0] * e[1] - d[1] * e[0];
                if denom.abs() < 1e-15 {
                    return None;
                }
                let w = [a[0] - o[0], a[1] - o[1]];
                let t = (w[0] * e[1] - w[1] * e[0]) / denom;
                let s = (w[0] * d[1] - w[1] * d[0]) / denom;
                (t > 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
            }
            Primitive::Circle { center, radius } => {
                let m = [o[0] - center[0], o[1] - center[1]];
                let b = m[0] * d[0] + m[1] * d[1];
                let c = m[0] * m[0] + m[1] * m[1] - radius * radius;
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

    /// The angular interval `(start, width)` the primitive subtends from `o`,
    /// radians, or `None` if it cannot be hit (an edge seen from behind).
    #[inline]
    fn subtended(&self, o: Vec2) -> Option<(f64, f64)> {
        match *self {
            Primitive::Edge { a, b } => {
                let pa = [a[0] - o[0], a[1] - o[1]];
                let pb = [b[0] - o[0], b[1] - o[1]];
                // The polygon lies on the left of a→b: the edge faces o only if o is on its right.
                if pa[0] * pb[1] - pa[1] * pb[0] >= 0.0 {
                    return None;
                }
                let a0 = pa[1].atan2(pa[0]);
                let a1 = pb[1].atan2(pb[0]);
                // Seen from the right, b is clockwise of a.
                let width = wrap_to_pi(a0 - a1).abs();
                Some((a1, width))
            }
            Primitive::Circle { center, radius } => {
                let dx = center[0] - o[0];
                let dy = center[1] - o[1];
                let d = (dx * dx + dy * dy).sqrt();
                if d <= radius {
                    return Some((-PI, 2.0 * PI));
                }
                let half = (radius / d).asin();
                Some((dy.atan2(dx) - half, 2.0 * half))
            }
        }
    }
}

/// The four corners of a rectangle, counter-clockwise.
pub fn rect_corners(center: Vec2, half: Vec2, yaw: f64) -> [Vec2; 4] {
    let (s, c) = yaw.sin_cos();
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

/// Wrap an angle to [−π, π), radians.
#[inline]
pub fn wrap_to_pi(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// The ray layout of a two-sensor fastHokuyo (youbot-hokuyo.md §5.3).
///
/// Beams `0..n/2` belong to sensor 1, `n/2..n` to sensor 2. Within a sensor,
/// sample `j` of `m` has `t = −1 + 2j/(m−1)` and angle `atan(tan(h)·t)` from
/// the sensor's view axis, `h` being a quarter of the field of view. The whole
/// fan sweeps counter-clockwise.
#[derive(Debug, Clone)]
pub struct BeamFan {
    per_sensor: usize,
    half_angle: f64,
    tan_half: f64,
    /// View-axis angle of each sensor in the robot frame, radians.
    axes: [f64; 2],
    /// Unit direction of every beam in the robot frame.
    dirs: Vec<Vec2>,
    /// Angle of every beam from its sensor's view axis, radians.
    deltas: Vec<f64>,
    /// Maximum range, metres.
    pub range: f64,
}

impl BeamFan {
    /// A fan of `beams` rays (even, at least 4) over `field_of_view` radians.
    pub fn new(beams: usize, field_of_view: f64, range: f64) -> BeamFan {
        let per_sensor = (beams / 2).max(2);
        let half_angle = field_of_view / 4.0;
        let tan_half = half_angle.tan();
        let forward = -PI / 2.0;
        let axes = [forward - half_angle, forward + half_angle];
        let mut dirs = Vec::with_capacity(2 * per_sensor);
        let mut deltas = Vec::with_capacity(2 * per_sensor);
        for axis in axes {
            for j in 0..per_sensor {
                let t = -1.0 + 2.0 * j as f64 / (per_sensor - 1) as f64;
                let delta = (tan_half * t).atan();
                let a = axis + delta;
                dirs.push([a.cos(), a.sin()]);
                deltas.push(delta);
            }
        }
        BeamFan {
            per_sensor,
            half_angle,
            tan_half,
            axes,
            dirs,
            deltas,
            range,
        }
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.dirs.len()
    }

    /// True if the fan has no beams (never).
    pub fn is_empty(&self) -> bool {
        self.dirs.is_empty()
    }

    /// Beams per sensor.
    pub fn per_sensor(&self) -> usize {
        self.per_sensor
    }

    /// Unit direction of beam `i` in the robot frame.
    pub fn direction(&self, i: usize) -> Vec2 {
        self.dirs[i]
    }

    /// Angle of beam `i` from its sensor's view axis, radians (positive towards sensor +x).
    pub fn delta(&self, i: usize) -> f64 {
        self.deltas[i]
    }

    /// Beam index range `[lo, hi]` of sensor `s` that may fall inside the
    /// interval of relative angles `[rel_lo, rel_hi]` (one beam of margin).
    #[inline]
    fn beam_range(&self, rel_lo: f64, rel_hi: f64) -> Option<(usize, usize)> {
        let h = self.half_angle;
        if rel_hi < -h || rel_lo > h {
            return None;
        }
        let m1 = (self.per_sensor - 1) as f64;
        let idx = |a: f64| (a.clamp(-h, h).tan() / self.tan_half + 1.0) * 0.5 * m1;
        let lo = (idx(rel_lo).floor() - 1.0).max(0.0) as usize;
        let hi = ((idx(rel_hi).ceil() + 1.0) as usize).min(self.per_sensor - 1);
        Some((lo, hi))
    }
}

/// Reusable buffers for [`RayCaster::cast_fan`], so a scan allocates nothing.
#[derive(Debug, Default, Clone)]
pub struct CastScratch {
    dedup: Dedup,
    candidates: Vec<u32>,
    world_dirs: Vec<Vec2>,
}

/// Static primitives in a uniform grid.
#[derive(Debug, Clone)]
pub struct RayCaster {
    prims: Vec<Primitive>,
    grid: SpatialGrid,
}

impl RayCaster {
    /// Index `shapes` for casting.
    pub fn new(shapes: &[Shape]) -> RayCaster {
        let mut prims = Vec::new();
        for s in shapes {
            Primitive::push_shape(s, &mut prims);
        }
        let boxes: Vec<_> = prims.iter().map(Primitive::aabb).collect();
        RayCaster {
            grid: SpatialGrid::new(&boxes),
            prims,
        }
    }

    /// Number of primitives.
    pub fn primitive_count(&self) -> usize {
        self.prims.len()
    }

    /// Distance to the first static hit along one unit ray, if within `max_range`.
    /// Tests every primitive (for checks and rare single rays).
    pub fn cast_ray_brute(&self, o: Vec2, d: Vec2, max_range: f64) -> Option<f64> {
        self.prims
            .iter()
            .filter_map(|p| p.ray_hit(o, d))
            .filter(|t| *t <= max_range)
            .fold(None, |best: Option<f64>, t| {
                Some(best.map_or(t, |b| b.min(t)))
            })
    }

    /// Cast the whole fan of a sensor at world position `origin`, robot yaw
    /// `yaw` (radians), against the static primitives and `dynamic` ones.
    /// Writes the hit distance of every beam to `out`, or `fan.range` where
    /// nothing is hit within range.
    pub fn cast_fan(
        &self,
        fan: &BeamFan,
        origin: Vec2,
        yaw: f64,
        dynamic: &[Primitive],
        scratch: &mut CastScratch,
        out: &mut [f64],
    ) {
        debug_assert_eq!(out.len(), fan.len());
        out.iter_mut().for_each(|r| *r = fan.range);
        let (s, c) = yaw.sin_cos();
        let mut world_dirs = std::mem::take(&mut scratch.world_dirs);
        world_dirs.clear();
        world_dirs.extend(
            fan.dirs
                .iter()
                .map(|d| [c * d[0] - s * d[1], s * d[0] + c * d[1]]),
        );

        scratch.dedup.begin(self.prims.len());
        scratch.candidates.clear();
        let r = fan.range;
        let (dedup, candidates) = (&mut scratch.dedup, &mut scratch.candidates);
        self.grid.query(
            [origin[0] - r, origin[1] - r],
            [origin[0] + r, origin[1] + r],
            |i| {
                if dedup.first(i) {
                    candidates.push(i);
                }
            },
        );
        for &i in &scratch.candidates {
            cast_primitive(&self.prims[i as usize], fan, origin, yaw, &world_dirs, out);
        }
        for p in dynamic {
            cast_primitive(p, fan, origin, yaw, &world_dirs, out);
        }
        scratch.world_dirs = world_dirs;
    }
}

#[inline]
fn cast_primitive(p: &Primitive, fan: &BeamFan, o: Vec2, yaw: f64, dirs: &[Vec2], out: &mut [f64]) {
    let Some((start, width)) = p.subtended(o) else {
        return;
    };
    let m = fan.per_sensor;
    for (sensor, axis) in fan.axes.iter().enumerate() {
        let rel = wrap_to_pi(start - (yaw + axis));
        for shift in [0.0, -2.0 * PI] {
            let lo = rel + shift;
            let hi = lo + width;
            if let Some((j0, j1)) = fan.beam_range(lo, hi) {
                let base = sensor * m;
                for j in base + j0..=base + j1 {
                    if let Some(t) = p.ray_hit(o, dirs[j]) {
                        if t < out[j] {
                            out[j] = t;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_against_box_at_known_distance() {
        let boxes = [Shape::Rect {
            center: [3.0, 0.0],
            half_extents: [0.5, 1.0],
            yaw: 0.0,
        }];
        let caster = RayCaster::new(&boxes);
        let t = caster.cast_ray_brute([0.0, 0.0], [1.0, 0.0], 5.0).unwrap();
        assert!((t - 2.5).abs() < 1e-12, "{t}");
        // At 45° the ray enters through the near face at y = 2.5: misses the box (y extent ±1).
        let d = std::f64::consts::FRAC_1_SQRT_2;
        assert!(caster.cast_ray_brute([0.0, 0.0], [d, d], 5.0).is_none());
        assert!(caster
            .cast_ray_brute([0.0, 0.0], [-1.0, 0.0], 5.0)
            .is_none());
    }

    #[test]
    fn ray_against_circle() {
        let c = Primitive::Circle {
            center: [2.0, 0.0],
            radius: 0.5,
        };
        assert!((c.ray_hit([0.0, 0.0], [1.0, 0.0]).unwrap() - 1.5).abs() < 1e-12);
        assert!(c.ray_hit([0.0, 0.0], [0.0, 1.0]).is_none());
    }

    #[test]
    fn fan_matches_brute_force_in_a_cluttered_field() {
        // Deterministic pseudo-random boxes and circles; compare every beam with the brute-force caster.
        let mut shapes = Vec::new();
        let mut x: u64 = 12345;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..200 {
            let cx = next() * 20.0 - 10.0;
            let cy = next() * 20.0 - 10.0;
            if cx.abs() < 1.0 && cy.abs() < 1.0 {
                continue;
            }
            if i % 3 == 0 {
                shapes.push(Shape::Circle {
                    center: [cx, cy],
                    radius: 0.1 + next() * 0.4,
                });
            } else {
                shapes.push(Shape::Rect {
                    center: [cx, cy],
                    half_extents: [0.05 + next() * 0.5, 0.05 + next() * 0.5],
                    yaw: next() * 6.0,
                });
            }
        }
        let caster = RayCaster::new(&shapes);
        let fan = BeamFan::new(684, 240f64.to_radians(), 5.0);
        let mut out = vec![0.0; fan.len()];
        let mut scratch = CastScratch::default();
        for (k, yaw) in [0.0, 0.7, -2.0, 3.1].iter().enumerate() {
            let o = [0.1 * k as f64, -0.2 * k as f64];
            caster.cast_fan(&fan, o, *yaw, &[], &mut scratch, &mut out);
            let (s, c) = yaw.sin_cos();
            for (i, got) in out.iter().enumerate() {
                let d = fan.direction(i);
                let wd = [c * d[0] - s * d[1], s * d[0] + c * d[1]];
                let want = caster.cast_ray_brute(o, wd, 5.0).unwrap_or(5.0);
                assert!(
                    (got - want).abs() < 1e-9,
                    "yaw {yaw} beam {i}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn fan_layout_matches_the_fast_hokuyo() {
        let fan = BeamFan::new(684, 240f64.to_radians(), 5.0);
        assert_eq!(fan.len(), 684);
        let angle = |i: usize| {
            let d = fan.direction(i);
            d[1].atan2(d[0])
        };
        // Beam 0 at −120° from −y (world angle 150°), beams 341 and 342 along −y, beam 683 at +120°.
        assert!((wrap_to_pi(angle(0) - 150f64.to_radians())).abs() < 1e-12);
        assert!((angle(341) + PI / 2.0).abs() < 1e-12);
        assert!((angle(342) + PI / 2.0).abs() < 1e-12);
        assert!((angle(683) - 30f64.to_radians()).abs() < 1e-12);
        // Counter-clockwise sweep throughout.
        for i in 1..684 {
            assert!(wrap_to_pi(angle(i) - angle(i - 1)) >= 0.0, "beam {i}");
        }
    }
}
