//! A ray caster built for laser scans: many rays from one origin.
//!
//! Static geometry is reduced to primitives (rectangle edges with outward
//! normals, and circles) kept in a uniform grid. A scan walks the grid's
//! cells in rings around the sensor, near to far, skips cells and
//! primitives hidden behind hits already found, drops edges that face away
//! from the origin (every rectangle is convex, so its front edges hide its
//! back edges), and tests each primitive only against the beams inside the
//! angle it subtends. The cost grows with what the sensor sees, not with
//! the size of the scene or the laser's range.

use std::f64::consts::PI;

pub use simx_geometry::wrap_to_pi;
use simx_scenes::{Shape, Vec2};

use super::grid::{Dedup, SpatialGrid};

mod primitive;

pub use primitive::{rect_corners, Primitive};

/// The ray layout of a two-sensor fastHokuyo: the TRS scene's two 120°
/// vision sensors, each turned ∓60° on its joint, whose "coordinates from
/// image" filter samples points evenly in the image plane, not in angle
/// (CoppeliaRobotics/simVision `simVision.cpp`, `coordinatesFromWorkImg`).
///
/// Beams `0..n/2` belong to sensor 1, `n/2..n` to sensor 2. Within a sensor,
/// sample `j` of `m` has `t = −1 + 2j/(m−1)` and angle `atan(tan(h)·t)` from
/// the sensor's view axis, `h` being a quarter of the field of view. The whole
/// fan sweeps counter-clockwise.
#[derive(Debug, Clone)]
pub struct BeamFan {
    per_sensor: usize,
    tan_half: f64,
    /// View-axis angle of each sensor in the robot frame, radians.
    axes: [f64; 2],
    /// Unit direction of every beam in the robot frame.
    dirs: Vec<Vec2>,
    /// `(sin, cos)` of every beam's angle from its sensor's view axis.
    delta_sin_cos: Vec<(f64, f64)>,
    /// Maximum range, metres.
    pub range: f64,
}

impl BeamFan {
    /// A fan of `beams` rays (even, at least 4) over `field_of_view` radians.
    pub fn new(beams: usize, field_of_view: f64, range: f64) -> BeamFan {
        let per_sensor = (beams / 2).max(2);
        let half_angle = field_of_view / 4.0;
        let tan_half = libm::tan(half_angle);
        let forward = -PI / 2.0;
        let axes = [forward - half_angle, forward + half_angle];
        let mut dirs = Vec::with_capacity(2 * per_sensor);
        let mut delta_sin_cos = Vec::with_capacity(2 * per_sensor);
        for axis in axes {
            for j in 0..per_sensor {
                let t = -1.0 + 2.0 * j as f64 / (per_sensor - 1) as f64;
                let delta = libm::atan(tan_half * t);
                let a = axis + delta;
                dirs.push([libm::cos(a), libm::sin(a)]);
                delta_sin_cos.push(libm::sincos(delta));
            }
        }
        BeamFan {
            per_sensor,
            tan_half,
            axes,
            dirs,
            delta_sin_cos,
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

    /// The beam indices of `sensor` (0 or 1).
    pub fn sensor_beams(&self, sensor: usize) -> std::ops::Range<usize> {
        sensor * self.per_sensor..(sensor + 1) * self.per_sensor
    }

    /// `(sin, cos)` of the angles of `beams` from their sensor's view axis
    /// (positive towards the sensor's +x).
    pub fn delta_sin_cos(&self, beams: std::ops::Range<usize>) -> &[(f64, f64)] {
        &self.delta_sin_cos[beams]
    }

    /// Beam index range `[lo, hi]` (within one sensor, one beam of margin
    /// each side) of the sensor whose view axis is the unit vector `axis`
    /// that may pass between the directions of `bounds` (relative points,
    /// the second counter-clockwise of the first by less than π), or `None`
    /// if none can. `None` bounds mean every direction.
    ///
    /// A beam's index follows from the tangent of its angle to the axis,
    /// `cross/dot`, so no trigonometry is needed.
    #[inline]
    fn beams_between(&self, axis: &Vec2, bounds: Option<(Vec2, Vec2)>) -> Option<(usize, usize)> {
        let last = self.per_sensor - 1;
        let Some((p, q)) = bounds else {
            return Some((0, last));
        };
        let frame = |v: Vec2| {
            (
                axis[0] * v[0] + axis[1] * v[1],
                axis[0] * v[1] - axis[1] * v[0],
            )
        };
        let (dp, cp) = frame(p);
        let (dq, cq) = frame(q);
        let th = self.tan_half;
        let (lo, hi) = match (dp > 0.0, dq > 0.0) {
            (true, true) => (cp / dp, cq / dq),
            // Wholly behind the sensor's half-plane: the field of view (±60°) cannot see it.
            (false, false) => return None,
            // Crossing the half-plane's edge: open on the side where it leaves.
            (true, false) => (cp / dp, f64::INFINITY),
            (false, true) => (f64::NEG_INFINITY, cq / dq),
        };
        if hi < -th || lo > th || lo > hi {
            return None;
        }
        let m1 = last as f64;
        // Non-negative after the clamp, so `as usize` is floor; the result is widened by a beam each side.
        let idx = |u: f64| ((u.clamp(-th, th) / th + 1.0) * 0.5 * m1) as usize;
        let j0 = idx(lo).saturating_sub(1);
        let j1 = (idx(hi) + 2).min(last);
        Some((j0, j1))
    }
}

/// Reusable buffers for [`RayCaster::cast_fan`], so a scan allocates nothing.
#[derive(Debug, Default, Clone)]
pub struct CastScratch {
    dedup: Dedup,
    sector_max: Vec<f64>,
    dirty: Vec<u32>,
    /// Every beam's world direction for this cast.
    world_dirs: Vec<Vec2>,
}

/// Static primitives in a uniform grid, visited near to far.
#[derive(Debug, Clone)]
pub struct RayCaster {
    prims: Vec<Primitive>,
    grid: SpatialGrid,
    /// `prims` in the grid's cell order, so a cell's primitives are contiguous in memory.
    packed: Vec<Primitive>,
}

impl RayCaster {
    /// Index `shapes` (static geometry) for casting rays.
    pub fn new(shapes: &[Shape]) -> RayCaster {
        let mut prims = Vec::new();
        for s in shapes {
            Primitive::push_shape(s, &mut prims);
        }
        let boxes: Vec<_> = prims.iter().map(Primitive::bounds).collect();
        let grid = SpatialGrid::new(&boxes);
        RayCaster {
            packed: grid.items().iter().map(|&i| prims[i as usize]).collect(),
            grid,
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
    ///
    /// Grid cells are visited in square rings around the origin's cell, near
    /// to far, and only where the grid is; a cell, or a primitive, whose
    /// beams have all hit something nearer than it already is skipped, and
    /// the walk ends once every beam has hit something nearer than the next
    /// ring. So the cost follows what is visible, not what is in range or
    /// in the scene, and needs no memory beyond the scratch buffers. The
    /// result is the exact nearest hit per beam, independent of the
    /// visiting order.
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
        let r = fan.range;
        out.iter_mut().for_each(|d| *d = r);
        let sectors = fan.len().div_ceil(SECTOR);
        scratch.sector_max.clear();
        scratch.sector_max.resize(sectors, r);
        scratch.dirty.clear();
        scratch.dedup.begin(self.prims.len());
        let (s, c) = libm::sincos(yaw);
        scratch.world_dirs.clear();
        scratch.world_dirs.extend(
            fan.dirs
                .iter()
                .map(|d| [c * d[0] - s * d[1], s * d[0] + c * d[1]]),
        );
        let mut cast = Cast {
            fan,
            origin,
            world_dirs: &scratch.world_dirs,
            axes: fan.axes.map(|a| {
                let (s, c) = libm::sincos(yaw + a);
                [c, s]
            }),
            out,
            sector_max: &mut scratch.sector_max,
            dirty: &mut scratch.dirty,
        };
        for p in dynamic {
            cast.primitive(p);
        }
        let cell = self.grid.cell_size();
        let (cols, rows) = self.grid.dims();
        let (cols, rows) = (cols as isize, rows as isize);
        let (oc, or) = self.grid.cell_coords(origin);
        // Rings past the farthest grid cell hold nothing.
        let last_ring = [oc, cols - 1 - oc, or, rows - 1 - or]
            .into_iter()
            .map(isize::abs)
            .max()
            .unwrap_or(0);
        for k in 0..=last_ring {
            // Every cell of ring k is at least k − 1 cells away from any point of the origin's cell.
            let lower = (k - 1).max(0) as f64 * cell;
            if lower >= r {
                break;
            }
            cast.refresh();
            if cast.sector_max.iter().all(|m| *m < lower - HIDDEN_MARGIN) {
                break;
            }
            // The ring's rows at dr = ±k, then its columns at dc = ±k between them,
            // each clipped to the grid.
            let clip = |lo: isize, hi: isize, o: isize, n: isize| (lo.max(-o), hi.min(n - 1 - o));
            let (c0, c1) = clip(-k, k, oc, cols);
            let (r0, r1) = clip(-k + 1, k - 1, or, rows);
            let edge_rows = if k == 0 { &[0][..] } else { &[-k, k][..] };
            for &dr in edge_rows {
                if (0..rows).contains(&(or + dr)) {
                    for dc in c0..=c1 {
                        self.visit_cell(&mut cast, &mut scratch.dedup, oc + dc, or + dr);
                    }
                }
            }
            if k > 0 {
                for dc in [-k, k] {
                    if (0..cols).contains(&(oc + dc)) {
                        for dr in r0..=r1 {
                            self.visit_cell(&mut cast, &mut scratch.dedup, oc + dc, or + dr);
                        }
                    }
                }
            }
        }
    }

    /// Test the primitives of grid cell (`c`, `row`) not seen yet, unless
    /// the cell is out of range or hidden behind hits already found.
    #[inline]
    fn visit_cell(&self, cast: &mut Cast<'_>, dedup: &mut Dedup, c: isize, row: isize) {
        let span = self.grid.cell_span(c, row);
        if span.is_empty() {
            return;
        }
        let cell = self.grid.cell_size();
        let origin = cast.origin;
        let (x0, y0) = self.grid.cell_min(c as usize, row as usize);
        let rect = [
            x0 - origin[0],
            y0 - origin[1],
            x0 + cell - origin[0],
            y0 + cell - origin[1],
        ];
        let gx = rect[0].max(0.0).max(-rect[2]);
        let gy = rect[1].max(0.0).max(-rect[3]);
        let dist = (gx * gx + gy * gy).sqrt();
        if dist >= cast.fan.range {
            return;
        }
        cast.refresh();
        if dist > 0.0 && cast.hidden(rect_silhouette(rect), dist) {
            return;
        }
        let ids = &self.grid.items()[span.clone()];
        for (&id, p) in ids.iter().zip(&self.packed[span]) {
            if dedup.first(id) {
                cast.primitive(p);
            }
        }
    }
}

/// The clockwise-most and counter-clockwise-most corners of the rectangle
/// `[x0, y0, x1, y1]` (relative to the sensor, which is outside it).
fn rect_silhouette(q: [f64; 4]) -> Option<(Vec2, Vec2)> {
    let [x0, y0, x1, y1] = q;
    let (cw, ccw) = match (x0 > 0.0, x1 < 0.0, y0 > 0.0, y1 < 0.0) {
        (true, _, true, _) => ([x1, y0], [x0, y1]),
        (true, _, _, true) => ([x0, y0], [x1, y1]),
        (true, _, _, _) => ([x0, y0], [x0, y1]),
        (_, true, true, _) => ([x1, y1], [x0, y0]),
        (_, true, _, true) => ([x0, y1], [x1, y0]),
        (_, true, _, _) => ([x1, y1], [x1, y0]),
        (_, _, true, _) => ([x1, y0], [x0, y0]),
        (_, _, _, true) => ([x0, y1], [x1, y1]),
        _ => return None,
    };
    Some((cw, ccw))
}

/// Beams per sector of the occlusion test.
const SECTOR: usize = 32;
/// Something counts as hidden only when it is this much farther (metres)
/// than every hit it could improve, so rounding cannot change a range.
const HIDDEN_MARGIN: f64 = 1e-9;

/// One scan in progress.
struct Cast<'a> {
    fan: &'a BeamFan,
    origin: Vec2,
    /// Every beam's world direction.
    world_dirs: &'a [Vec2],
    /// World unit vector of each sensor's view axis.
    axes: [Vec2; 2],
    out: &'a mut [f64],
    /// Upper bound of the ranges in each sector of beams.
    sector_max: &'a mut Vec<f64>,
    /// Sectors whose bound may have dropped.
    dirty: &'a mut Vec<u32>,
}

impl Cast<'_> {
    /// Tighten the bounds of the sectors that changed.
    fn refresh(&mut self) {
        for k in self.dirty.drain(..) {
            let k = k as usize;
            let hi = ((k + 1) * SECTOR).min(self.out.len());
            self.sector_max[k] = self.out[k * SECTOR..hi].iter().copied().fold(0.0, f64::max);
        }
    }

    /// Beam ranges of both sensors that may pass between `bounds`.
    #[inline]
    fn beams(&self, bounds: Option<(Vec2, Vec2)>) -> [Option<(usize, usize)>; 2] {
        let m = self.fan.per_sensor;
        [0, 1].map(|s| {
            self.fan
                .beams_between(&self.axes[s], bounds)
                .map(|(a, b)| (s * m + a, s * m + b))
        })
    }

    /// True if every beam that could reach something at `dist` or farther
    /// between `bounds` has already hit something nearer.
    fn hidden(&self, bounds: Option<(Vec2, Vec2)>, dist: f64) -> bool {
        self.beams(bounds).iter().flatten().all(|&(j0, j1)| {
            self.sector_max[j0 / SECTOR..=j1 / SECTOR]
                .iter()
                .all(|m| *m < dist - HIDDEN_MARGIN)
        })
    }

    fn primitive(&mut self, p: &Primitive) {
        let Some((bounds, dist)) = p.silhouette(self.origin) else {
            return;
        };
        if dist >= self.fan.range {
            return;
        }
        let prepared = p.prepare(self.origin);
        for (j0, j1) in self.beams(bounds).into_iter().flatten() {
            let (s0, s1) = (j0 / SECTOR, j1 / SECTOR);
            if self.sector_max[s0..=s1]
                .iter()
                .all(|m| *m < dist - HIDDEN_MARGIN)
            {
                continue;
            }
            let mut lowered = false;
            for j in j0..=j1 {
                if self.out[j] < dist - HIDDEN_MARGIN {
                    continue;
                }
                if let Some(t) = prepared.hit(self.world_dirs[j]) {
                    if t < self.out[j] {
                        self.out[j] = t;
                        lowered = true;
                    }
                }
            }
            if lowered {
                self.dirty.extend(s0 as u32..=s1 as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests;
