//! A synthetic world for tests and benchmarks: walls (segments) and
//! cylinders, scanned with the fastHokuyo's 684-ray layout and the
//! URG-04LX's range noise. Nothing here is used by the estimators.
//!
//! Ray layout (the TRS scene's two 120° sensors, `simVision`'s
//! non-angular mode): sample i = 0…341 of each sensor has t = −1 + 2i/341
//! and angle δ = atan(√3·t) from its view axis, which points at −150°
//! (sensor 1) and −30° (sensor 2) in the `youBot_center` frame; both
//! sensor origins are at (−0.000234, −0.23). Range noise: the URG-04LX
//! datasheet's accuracy (±30 mm to 1 m, ±3 % beyond) taken as 3σ.

use crate::pose::{to_world, Pose};
use crate::random::standard_normal;
use rand_chacha::ChaCha8Rng;

/// The Hokuyo's far clip, metres.
pub const MAX_RANGE: f64 = 5.0;
/// Where the two sensors sit in the `youBot_center` frame, metres.
pub const SENSOR_ORIGIN: [f64; 2] = [-0.000234, -0.23];

/// Walls and cylinders.
#[derive(Debug, Clone, Default)]
pub struct World {
    /// Wall segments, world metres.
    pub walls: Vec<([f64; 2], [f64; 2])>,
    /// Cylinders: centre and radius, metres.
    pub cylinders: Vec<([f64; 2], f64)>,
}

/// One scan: points in the `youBot_center` frame and whether each is a hit
/// (a no-hit point lies 5 m along its ray), as `youbot_hokuyo` returns them.
#[derive(Debug, Clone, Default)]
pub struct Scan {
    /// Points, metres, robot frame.
    pub points: Vec<[f64; 2]>,
    /// True where the ray hit something within 5 m.
    pub hits: Vec<bool>,
}

/// The 684 ray directions in the `youBot_center` frame, radians, in scan order.
pub fn ray_angles() -> Vec<f64> {
    let mut out = Vec::with_capacity(684);
    for axis in [-150f64, -30.0] {
        for i in 0..342 {
            let t = -1.0 + 2.0 * i as f64 / 341.0;
            out.push(axis.to_radians() + libm::atan(libm::sqrt(3.0) * t));
        }
    }
    out
}

impl World {
    /// A rectangular room `[x0, x1] × [y0, y1]`.
    pub fn room(x0: f64, y0: f64, x1: f64, y1: f64) -> World {
        World {
            walls: vec![
                ([x0, y0], [x1, y0]),
                ([x1, y0], [x1, y1]),
                ([x1, y1], [x0, y1]),
                ([x0, y1], [x0, y0]),
            ],
            cylinders: Vec::new(),
        }
    }

    /// The world as an occupancy map of `resolution` cells per metre over
    /// `[origin, origin + size]`: a cell is occupied if a wall or a
    /// cylinder's outline passes within half a cell of its centre, free
    /// otherwise.
    pub fn rasterise(
        &self,
        origin: [f64; 2],
        size: [f64; 2],
        resolution: f64,
    ) -> crate::likelihood::OccupancyMap {
        use crate::likelihood::{MapCell, OccupancyMap};
        let cols = libm::ceil(size[0] * resolution) as usize;
        let rows = libm::ceil(size[1] * resolution) as usize;
        let mut map = OccupancyMap {
            origin,
            resolution,
            cols,
            rows,
            cells: vec![MapCell::Free; cols * rows],
        };
        let half = 0.5 / resolution;
        for r in 0..rows {
            for c in 0..cols {
                let p = map.centre(c, r);
                let wall = self
                    .walls
                    .iter()
                    .any(|&(a, b)| simx_geometry::segment_distance(p, a, b) <= half);
                let cyl = self
                    .cylinders
                    .iter()
                    .any(|&(o, rad)| (libm::hypot(p[0] - o[0], p[1] - o[1]) - rad).abs() <= half);
                if wall || cyl {
                    map.cells[r * cols + c] = MapCell::Occupied;
                }
            }
        }
        map
    }

    /// Two rooms (10 m × 8 m) joined above a partition at x = −1, three
    /// boxes (cupboards, 0.6 m) and two baskets (cylinders, 0.4 m radius).
    pub fn two_rooms() -> World {
        let mut w = World::room(-5.0, -4.0, 5.0, 4.0);
        w.walls.push(([-1.0, -4.0], [-1.0, 1.0]));
        let h = 0.3;
        for c in [[2.5, -2.0], [-2.0, -1.0], [-4.4, 0.5]] {
            w.walls.extend([
                ([c[0] - h, c[1] - h], [c[0] + h, c[1] - h]),
                ([c[0] + h, c[1] - h], [c[0] + h, c[1] + h]),
                ([c[0] + h, c[1] + h], [c[0] - h, c[1] + h]),
                ([c[0] - h, c[1] + h], [c[0] - h, c[1] - h]),
            ]);
        }
        w.cylinders = vec![([3.0, 2.0], 0.4), ([-4.0, 3.0], 0.4)];
        w
    }

    /// Distance along the ray from `o` in unit direction `d` to the first
    /// surface, if any.
    pub fn cast(&self, o: [f64; 2], d: [f64; 2]) -> Option<f64> {
        let mut best = f64::INFINITY;
        for &(a, b) in &self.walls {
            let e = [b[0] - a[0], b[1] - a[1]];
            let den = d[0] * e[1] - d[1] * e[0];
            if den.abs() < 1e-12 {
                continue;
            }
            let w = [a[0] - o[0], a[1] - o[1]];
            let t = (w[0] * e[1] - w[1] * e[0]) / den;
            let u = (w[0] * d[1] - w[1] * d[0]) / den;
            if t > 1e-9 && (0.0..=1.0).contains(&u) {
                best = best.min(t);
            }
        }
        for &(c, r) in &self.cylinders {
            let w = [o[0] - c[0], o[1] - c[1]];
            let b = w[0] * d[0] + w[1] * d[1];
            let disc = b * b - (w[0] * w[0] + w[1] * w[1] - r * r);
            if disc >= 0.0 {
                let t = -b - libm::sqrt(disc);
                if t > 1e-9 {
                    best = best.min(t);
                }
            }
        }
        best.is_finite().then_some(best)
    }

    /// A scan from `pose`, with range noise if `rng` is given.
    pub fn scan(&self, pose: Pose, mut rng: Option<&mut ChaCha8Rng>) -> Scan {
        let origin = to_world(pose, SENSOR_ORIGIN);
        let mut scan = Scan::default();
        for a in ray_angles() {
            let (s, c) = libm::sincos(a);
            let (ws, wc) = libm::sincos(a + pose[2]);
            let hit = self.cast(origin, [wc, ws]).filter(|&t| t <= MAX_RANGE);
            let range = match (hit, rng.as_deref_mut()) {
                (Some(t), Some(r)) => {
                    let sigma = if t < 1.0 { 0.01 } else { 0.01 * t };
                    (t + sigma * standard_normal(r)).clamp(0.04, MAX_RANGE)
                }
                (Some(t), None) => t,
                (None, _) => MAX_RANGE,
            };
            scan.points
                .push([SENSOR_ORIGIN[0] + c * range, SENSOR_ORIGIN[1] + s * range]);
            scan.hits.push(hit.is_some());
        }
        scan
    }
}

/// Commanded body increments that drive a holonomic robot from `start`
/// through `waypoints`, TRS-style: turn on the spot until body −y (the
/// Hokuyo side) faces the next waypoint, then drive along −y. `speed` m/s,
/// `turn_rate` rad/s, `dt` s per step.
pub fn waypoint_drive(
    start: Pose,
    waypoints: &[[f64; 2]],
    speed: f64,
    turn_rate: f64,
    dt: f64,
) -> Vec<crate::pose::Increment> {
    let mut out = Vec::new();
    let mut pose = start;
    for w in waypoints {
        let target = libm::atan2(w[1] - pose[1], w[0] - pose[0]) + std::f64::consts::FRAC_PI_2;
        let mut turn = simx_geometry::angdiff(target, pose[2]);
        while turn.abs() > 1e-9 {
            let d = turn.clamp(-turn_rate * dt, turn_rate * dt);
            out.push([0.0, 0.0, d]);
            pose = crate::pose::compose(pose, [0.0, 0.0, d]);
            turn -= d;
        }
        let mut left = libm::hypot(w[0] - pose[0], w[1] - pose[1]);
        while left > 1e-9 {
            let d = left.min(speed * dt);
            out.push([0.0, -d, 0.0]);
            pose = crate::pose::compose(pose, [0.0, -d, 0.0]);
            left -= d;
        }
    }
    out
}

/// Wheel slip: how the body's true motion differs from what the wheel
/// encoders report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slip {
    /// True translation / reported translation (e.g. 0.97: 3 % lost).
    pub scale: f64,
    /// True turn / reported turn.
    pub turn_scale: f64,
    /// Random σ on both, as a fraction of the motion.
    pub sigma: f64,
    /// Random sideways creep σ, as a fraction of the translation.
    pub creep: f64,
}

impl Slip {
    /// The true body motion for a reported increment `inc`.
    pub fn apply(
        &self,
        inc: crate::pose::Increment,
        rng: &mut ChaCha8Rng,
    ) -> crate::pose::Increment {
        let k = self.scale + self.sigma * standard_normal(rng);
        let d = libm::hypot(inc[0], inc[1]);
        let creep = self.creep * d * standard_normal(rng);
        // Creep is perpendicular to the motion.
        let (nx, ny) = if d > 0.0 {
            (-inc[1] / d, inc[0] / d)
        } else {
            (0.0, 0.0)
        };
        [
            inc[0] * k + creep * nx,
            inc[1] * k + creep * ny,
            inc[2] * (self.turn_scale + self.sigma * standard_normal(rng)),
        ]
    }
}
