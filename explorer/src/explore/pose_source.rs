//! Where the loop reads its pose (`--pose`): the simulator's, as in the
//! thesis, or an [`PoseEstimator`]'s, fed after every step with the wheel
//! joint angles (`simxGetJointPosition`, streamed since `youbot_init`) and,
//! on the steps it uses one, the laser scan in the `youBot_center` frame
//! (`youbot_hokuyo` without a transform, teammates' bodies left out).
//!
//! With an estimator, the simulator's pose is read once at the start (the
//! known start pose, which puts the estimate in the world frame so that
//! the map can be scored against the scene) and then only for the
//! trajectory error: everything the loop does (mapping, targets, plans,
//! the drive) uses the estimate.

use simx_client::trs::{vrchk, youbot_hokuyo};
use simx_client::{ClientError, OpMode, ReturnCode};
use simx_geometry::Frame;

use crate::error::Result;

use super::estimator::{Estimate, PoseChoice, PoseEstimator, Scan};
use super::teammates::on_footprint_within;
use super::Explorer;

/// Margin round a teammate's footprint inside which the estimators ignore
/// hits, metres: its shared pose's error and a step of its motion.
const TEAMMATE_MASK: f64 = 0.15;

/// The estimator of one explorer, started on its first reading.
#[derive(Debug, Clone, Default)]
pub(super) struct PoseSource {
    estimator: Option<PoseEstimator>,
    /// `youBot_center`'s height and roll and pitch at the start, which a
    /// planar estimate does not change.
    height: f64,
    tilt: [f64; 2],
}

impl Explorer<'_> {
    /// The pose the loop works with, as `simxGetObjectPosition` and
    /// `simxGetObjectOrientation` give it: position and Euler angles of
    /// `youBot_center` in the world.
    pub(super) fn pose_reading(&mut self) -> Result<([f64; 3], [f64; 3])> {
        if self.cfg.pose == PoseChoice::Truth {
            return self.true_pose_reading();
        }
        let [x, y, yaw] = self.estimate()?.pose;
        let s = &self.source;
        Ok(([x, y, s.height], [s.tilt[0], s.tilt[1], yaw]))
    }

    /// The estimate now (`None` with `--pose truth`), the estimator
    /// started if it was not yet.
    pub(super) fn current_estimate(&mut self) -> Result<Option<Estimate>> {
        if self.cfg.pose == PoseChoice::Truth {
            return Ok(None);
        }
        self.estimate().map(Some)
    }

    /// After a step: the estimator takes its wheel angles and scan. A step
    /// whose wheel angles have not arrived yet is taken with the next one.
    pub(super) fn update_estimate(&mut self) -> Result<()> {
        if self.cfg.pose == PoseChoice::Truth || self.source.estimator.is_none() {
            return Ok(());
        }
        let Some(wheels) = self.wheel_angles()? else {
            return Ok(());
        };
        let Some(estimator) = self.source.estimator.as_mut() else {
            return Ok(());
        };
        estimator.predict(wheels)?;
        // The laser is read only when the estimator will use it.
        if !estimator.wants_scan() {
            return Ok(());
        }
        let (points, hits) = self.robot_frame_scan();
        let scan = Scan {
            points: &points,
            hits: &hits,
        };
        if let Some(estimator) = self.source.estimator.as_mut() {
            estimator.correct(scan)?;
        }
        Ok(())
    }

    fn estimate(&mut self) -> Result<Estimate> {
        if let Some(estimator) = &self.source.estimator {
            return Ok(estimator.estimate());
        }
        self.start_estimator()
    }

    /// The known start pose, the wheel angles and the first scan.
    fn start_estimator(&mut self) -> Result<Estimate> {
        let reference = self.handles.reference;
        let (rc, p) = self.simx.get_object_position(reference, -1, OpMode::Buffer);
        arrived(rc, "simxGetObjectPosition")?;
        let (rc, e) = self
            .simx
            .get_object_orientation(reference, -1, OpMode::Buffer);
        arrived(rc, "simxGetObjectOrientation")?;
        let wheels = self
            .wheel_angles()?
            .ok_or_else(|| not_arrived("simxGetJointPosition"))?;
        let (points, hits) = self.robot_frame_scan();
        let spec = self.cfg.grid;
        let size = [
            spec.cols as f64 / spec.resolution,
            spec.rows as f64 / spec.resolution,
        ];
        let scan = Scan {
            points: &points,
            hits: &hits,
        };
        let estimator = PoseEstimator::start(
            self.cfg.pose,
            [p[0], p[1], e[2]],
            wheels,
            scan,
            (spec.origin, size),
        )?;
        let estimate = estimator.estimate();
        self.source = PoseSource {
            estimator: Some(estimator),
            height: p[2],
            tilt: [e[0], e[1]],
        };
        Ok(estimate)
    }

    /// The four wheel joint angles (fl, rl, rr, fr), radians; `None` while
    /// a stream has not delivered its first value.
    fn wheel_angles(&mut self) -> Result<Option<[f64; 4]>> {
        let mut angles = [0.0; 4];
        for (angle, joint) in angles.iter_mut().zip(self.handles.wheel_joints) {
            let (rc, q) = self.simx.get_joint_position(joint, OpMode::Buffer);
            if rc == ReturnCode::NOVALUE {
                return Ok(None);
            }
            vrchk(rc, false, "simxGetJointPosition")?;
            *angle = q;
        }
        Ok(Some(angles))
    }

    /// This step's scan in the `youBot_center` frame (scan matching and the
    /// EKF need it; odometry does not).
    fn robot_frame_scan(&mut self) -> (Vec<[f64; 2]>, Vec<bool>) {
        if self.cfg.pose == PoseChoice::Odometry {
            return (Vec::new(), Vec::new());
        }
        let (pts, mut hits) = youbot_hokuyo(self.simx, &self.handles, OpMode::Buffer, None);
        let points: Vec<[f64; 2]> = pts.iter().map(|q| [q[0], q[1]]).collect();
        self.mask_teammates(&points, &mut hits);
        (points, hits)
    }

    /// Teammates move: their bodies are neither walls to match nor
    /// landmarks. Hits on a teammate's footprint, as its shared pose and
    /// this robot's estimate (the start pose before there is one) place
    /// it, count as no return.
    fn mask_teammates(&mut self, points: &[[f64; 2]], hits: &mut [bool]) {
        if self.team.is_empty() {
            return;
        }
        let me = match &self.source.estimator {
            Some(estimator) => estimator.estimate().pose,
            None => self.start_pose_reading(),
        };
        let me = Frame::new([me[0], me[1]], me[2]);
        let frames = self.team.frames(self.simx);
        for (p, hit) in points.iter().zip(hits.iter_mut()) {
            let w = me.to_world(*p);
            if *hit
                && frames
                    .iter()
                    .any(|f| on_footprint_within(f, w, TEAMMATE_MASK))
            {
                *hit = false;
            }
        }
    }

    /// The simulator's pose of the robot before its estimator starts (the
    /// known start), `[x, y, yaw]`.
    fn start_pose_reading(&mut self) -> [f64; 3] {
        let reference = self.handles.reference;
        let (_, p) = self.simx.get_object_position(reference, -1, OpMode::Buffer);
        let (_, e) = self
            .simx
            .get_object_orientation(reference, -1, OpMode::Buffer);
        [p[0], p[1], e[2]]
    }
}

/// A streamed value that must be there: the start pose.
fn arrived(rc: ReturnCode, call: &str) -> Result<()> {
    if rc == ReturnCode::NOVALUE {
        return Err(not_arrived(call).into());
    }
    vrchk(rc, false, call).map_err(Into::into)
}

fn not_arrived(call: &str) -> ClientError {
    ClientError::Vrchk {
        call: call.into(),
        code: 1,
        explanation: "the stream has not delivered the start pose yet".into(),
        reason: None,
    }
}
