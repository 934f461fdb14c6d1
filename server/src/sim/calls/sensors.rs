//! The Hokuyo, both as V-REP's two fastHokuyo vision sensors and as one
//! typed scan.

use simx_protocol::{HokuyoScan, Value};

use crate::error::{Error, Result};
use crate::sim::hokuyo_packets::vision_packets;
use crate::sim::Sim;

impl Sim {
    /// `simxReadVisionSensor` on `fastHokuyo_sensor1` or `2`: the half of
    /// the latest scan that sensor sees.
    pub(super) fn read_vision_sensor(&self, sensor: i32) -> Result<Value> {
        let w = &self.world;
        let (robot, k) = w.hokuyo_sensor(sensor)?;
        Ok(vision_packets(
            w.sensor_beams(robot, k)?,
            w.beam_fan().range,
        ))
    }

    /// The latest scan of the robot `sensor` belongs to: ranges and world points.
    pub(super) fn read_hokuyo(&self, sensor: i32) -> Result<Value> {
        let w = &self.world;
        let robot = self.robot_for(sensor)?;
        let scan = w.robots()[robot].scan.as_ref().ok_or_else(|| {
            Error::NoSensorData(w.object(sensor).map(|o| o.name.clone()).unwrap_or_default())
        })?;
        Ok(Value::Hokuyo(HokuyoScan {
            step: scan.step,
            origin: scan.origin,
            ranges: scan.ranges.clone(),
            points: w.scan_points_world(robot).unwrap_or_default(),
            range_max: w.beam_fan().range,
        }))
    }
}
