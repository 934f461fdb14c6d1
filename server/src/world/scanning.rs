//! Scanning: the Hokuyo's 684 beams cast from a robot's pose, the URG-04LX
//! noise on them, and the scan's points in the sensors' and the world's frames.

use rand_chacha::rand_core::RngCore;
use rand_chacha::ChaCha8Rng;
use simx_geometry::Rotation;
use simx_scenes::Vec2;

use super::objects::HOKUYO_ORIGIN;
use super::raycast::Primitive;
use super::{Scan, World};
use crate::error::{Error, Result};

/// A beam's point in its sensor's frame, `(x, y, z, distance)` (see
/// [`World::sensor_points`]), from its range `d` (metres) and the sine and
/// cosine of its angle from the view axis.
#[inline]
pub fn sensor_point(d: f64, (s, c): (f64, f64)) -> [f64; 4] {
    [d * s, 0.0, d * c, d]
}

/// One fastHokuyo sensor's half of a scan ([`World::sensor_beams`]).
#[derive(Debug, Clone, Copy)]
pub struct SensorBeams<'a> {
    /// Distance per beam from the sensor origin, metres (the range where nothing was hit).
    pub ranges: &'a [f64],
    /// `(sin, cos)` of each beam's angle from the sensor's view axis.
    pub sin_cos: &'a [(f64, f64)],
}

impl World {
    /// Take a scan for robot `i` now (also called by [`World::step`] when the Hokuyo is on).
    pub fn scan_robot(&mut self, i: usize) {
        let pose = self.robots[i].pose;
        let (s, c) = libm::sincos(pose.yaw);
        let o = [
            pose.x + c * HOKUYO_ORIGIN[0] - s * HOKUYO_ORIGIN[1],
            pose.y + s * HOKUYO_ORIGIN[0] + c * HOKUYO_ORIGIN[1],
        ];
        let range = self.fan.range;
        self.scratch.dynamic.clear();
        for (j, other) in self.robots.iter().enumerate() {
            if j == i {
                continue;
            }
            let dx = other.pose.x - o[0];
            let dy = other.pose.y - o[1];
            let reach = range + other.model.footprint_radius();
            if dx * dx + dy * dy <= reach * reach {
                Primitive::push_shape(
                    &other.model.footprint_at(other.pose),
                    &mut self.scratch.dynamic,
                );
            }
        }
        let mut ranges = self.robots[i]
            .scan
            .take()
            .map(|s| s.ranges)
            .unwrap_or_default();
        ranges.resize(self.fan.len(), range);
        self.caster.cast_fan(
            &self.fan,
            o,
            pose.yaw,
            &self.scratch.dynamic,
            &mut self.scratch.cast,
            &mut ranges,
        );
        if self.scene.laser.noise {
            for d in ranges.iter_mut() {
                if *d < range {
                    // URG-04LX accuracy: ±30 mm up to 1 m, ±3 % of the distance beyond.
                    let bound = if *d <= 1.0 { 0.03 } else { 0.03 * *d };
                    let u = unit_f64(&mut self.rng) * 2.0 - 1.0;
                    *d = (*d + bound * u).clamp(0.0, range * (1.0 - 1e-9));
                }
            }
        }
        self.robots[i].scan = Some(Scan {
            step: self.steps,
            origin: o,
            yaw: pose.yaw,
            ranges,
        });
    }

    /// Points of one sensor's half of the latest scan of `robot`, in that
    /// sensor's frame: `(x, y, z, distance)` per sample, as the TRS scene's
    /// fastHokuyo gives them (its vision sensors' "coordinates from image"
    /// filter, CoppeliaRobotics/simVision `simVision.cpp`,
    /// `coordinatesFromWorkImg`: x along the sensor's +x, z along its view
    /// axis, y = 0 in the scan plane). A miss lies on the range circle.
    pub fn sensor_points(&self, robot: usize, sensor: usize) -> Result<Vec<[f64; 4]>> {
        Ok(self.sensor_points_iter(robot, sensor)?.collect())
    }

    /// [`World::sensor_points`] one point at a time, without the vector.
    pub fn sensor_points_iter(
        &self,
        robot: usize,
        sensor: usize,
    ) -> Result<impl ExactSizeIterator<Item = [f64; 4]> + '_> {
        let beams = self.sensor_beams(robot, sensor)?;
        Ok(beams
            .ranges
            .iter()
            .zip(beams.sin_cos)
            .map(|(&d, &sin_cos)| sensor_point(d, sin_cos)))
    }

    /// One sensor's half of the latest scan of `robot`: its ranges and the
    /// sines and cosines of its beams, from which
    /// [`World::sensor_points`] follow (`[d·sin, 0, d·cos, d]`).
    pub fn sensor_beams(&self, robot: usize, sensor: usize) -> Result<SensorBeams<'_>> {
        let scan = self.robots[robot].scan.as_ref().ok_or_else(|| {
            // Named as the client knows it: the sensor, not its robot.
            let suffix = self.scene.robots[robot].name_suffix();
            Error::NoSensorData(format!("fastHokuyo_sensor{}{suffix}", sensor + 1))
        })?;
        let beams = self.fan.sensor_beams(sensor);
        Ok(SensorBeams {
            ranges: &scan.ranges[beams.clone()],
            sin_cos: self.fan.delta_sin_cos(beams),
        })
    }

    /// Beam end points of the latest scan of `robot` in the world frame (x, y), metres.
    pub fn scan_points_world(&self, robot: usize) -> Option<Vec<Vec2>> {
        let scan = self.robots[robot].scan.as_ref()?;
        let rot = Rotation::from_angle(scan.yaw);
        Some(
            scan.ranges
                .iter()
                .enumerate()
                .map(|(i, d)| {
                    let w = rot.apply(self.fan.direction(i));
                    [scan.origin[0] + d * w[0], scan.origin[1] + d * w[1]]
                })
                .collect(),
        )
    }
}

/// A uniform number in [0, 1) from the top 53 bits of one RNG word.
fn unit_f64(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}
