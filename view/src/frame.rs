//! What one picture of the running world carries: [`ViewFrame`].
//!
//! Positions are world metres, angles radians. A youBot's yaw 0 faces world
//! −y: its front (the side of the lasers) is its body −y axis, as in the
//! TRS V-REP model (`youBot_center` frame), so the heading of a robot at yaw
//! θ is the world direction (sin θ, −cos θ).

use serde::{Deserialize, Serialize};

/// One sampled state of the simulation, sent to every open page as JSON.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ViewFrame {
    /// Simulation time, seconds.
    pub time: f64,
    /// Steps run since the start.
    pub step: u64,
    /// Simulation seconds per wall-clock second, over the last sampling interval.
    pub real_time_factor: f64,
    /// Pacing mode name (`realtime`, `fast`, `sync`, `replay`, ...).
    pub pacing: String,
    /// Names of the connected remote-API clients.
    pub clients: Vec<String>,
    /// Every robot of the world, in scene order.
    pub robots: Vec<RobotView>,
    /// Present while a record is replayed: its state, for the page's controls.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replay: Option<ReplayStatus>,
}

/// One robot as the page draws it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotView {
    /// Object name (`youBot`, `youBot#0`, ...).
    pub name: String,
    /// Centre x, metres.
    pub x: f64,
    /// Centre y, metres.
    pub y: f64,
    /// Heading, radians (0 faces world −y).
    pub yaw: f64,
    /// Half the footprint's sides along body x and y, metres.
    pub half_extents: [f64; 2],
    /// The latest laser scan, if the robot has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scan: Option<ScanView>,
}

/// A laser scan in the world frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ScanView {
    /// Where the rays start (the sensor), metres.
    pub origin: [f64; 2],
    /// The points the rays hit, metres (rays that hit nothing are left out).
    pub hits: Vec<[f32; 2]>,
}

/// The state of a replay, shown beside its controls.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReplayStatus {
    /// Whether the replay is paused.
    pub paused: bool,
    /// Simulation seconds per wall-clock second the replay aims for.
    pub speed: f64,
    /// Steps in the record, when known.
    pub total_steps: Option<u64>,
}

impl RobotView {
    /// The world direction the robot faces, a unit vector.
    pub fn heading(&self) -> [f64; 2] {
        let (s, c) = libm::sincos(self.yaw);
        [s, -c]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_json_round_trips_and_omits_absent_parts() {
        let frame = ViewFrame {
            time: 1.5,
            step: 30,
            real_time_factor: 12.0,
            pacing: "sync".into(),
            clients: vec!["explorer".into()],
            robots: vec![RobotView {
                name: "youBot".into(),
                x: 1.0,
                y: -2.0,
                yaw: 0.5,
                half_extents: [0.208, 0.285],
                scan: Some(ScanView {
                    origin: [1.0, -2.3],
                    hits: vec![[3.0, 4.5]],
                }),
            }],
            replay: None,
        };
        let json = serde_json::to_string(&frame).unwrap();
        assert!(json.contains("\"step\":30"), "{json}");
        assert!(!json.contains("replay"), "{json}");
        let back: ViewFrame = serde_json::from_str(&json).unwrap();
        assert_eq!(back, frame);
    }

    #[test]
    fn yaw_zero_faces_minus_y() {
        let mut robot = RobotView::default();
        let h = robot.heading();
        assert!(h[0].abs() < 1e-12 && (h[1] + 1.0).abs() < 1e-12);
        robot.yaw = std::f64::consts::FRAC_PI_2;
        let h = robot.heading();
        assert!((h[0] - 1.0).abs() < 1e-12 && h[1].abs() < 1e-12);
    }
}
