//! The other youBots of the scene: their streamed poses, whether one stands
//! in the robot's way, and the robot's rank among them.
//!
//! With the simulator's pose (`--pose truth`, the thesis's) a teammate's
//! pose is its `youBot_center`'s. With an estimator, no robot reads where
//! another truly is: each publishes its own estimate every step as the
//! string signal [`pose_signal`] (x, y in metres and yaw in radians, three
//! little-endian f64), as a team would share poses over its network, and
//! the others stream that.

use simx_client::trs::vrchk;
use simx_client::{OpMode, Simx};
use simx_geometry::{dist, dot, segment_distance, sub, Frame, Vec2};
use simx_scenes::RobotModel;

use crate::error::Result;

/// Radius around a teammate's centre that plans keep clear of (before the
/// planning inflation), metres: the youBot's footprint radius of 0.353 m
/// plus a margin.
pub(super) const PEER_RADIUS: f64 = 0.45;

/// A teammate nearer a leg than this, metres, stands in its way: its
/// radius and the robot's footprint radius (0.353 m).
pub(super) fn leg_keep_out() -> f64 {
    PEER_RADIUS + RobotModel::YouBot.footprint_radius()
}

/// Where teammates' poses come from.
#[derive(Debug, Clone)]
enum PeerPose {
    /// The simulator: each teammate's `youBot_center` handle.
    Truth(i32),
    /// The teammate's own estimate: the name of its [`pose_signal`].
    Shared(String),
}

/// The string signal a robot named `robot` publishes its estimated pose
/// on: `simx.pose.<robot>`.
pub(super) fn pose_signal(robot: &str) -> String {
    format!("simx.pose.{robot}")
}

/// A pose as its signal's bytes: x, y (m), yaw (rad), little-endian f64.
pub(super) fn pose_bytes(pos: Vec2, yaw: f64) -> [u8; 24] {
    let mut out = [0u8; 24];
    for (slot, v) in out.chunks_exact_mut(8).zip([pos[0], pos[1], yaw]) {
        slot.copy_from_slice(&v.to_le_bytes());
    }
    out
}

/// The pose in a signal's bytes; `None` unless it is three finite values.
fn pose_from_bytes(bytes: &[u8]) -> Option<(Vec2, f64)> {
    if bytes.len() != 24 {
        return None;
    }
    let v: [f64; 3] = std::array::from_fn(|i| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[8 * i..8 * i + 8]);
        f64::from_le_bytes(b)
    });
    v.iter()
        .all(|x| x.is_finite())
        .then_some(([v[0], v[1]], v[2]))
}

/// The teammates, their poses streaming.
#[derive(Debug, Clone, Default)]
pub(super) struct Teammates {
    peers: Vec<PeerPose>,
    rank: usize,
}

impl Teammates {
    /// Every other youBot of the scene, found by V-REP's copy names
    /// (`youBot`, `youBot#0`, `youBot#1`, … up to the first missing copy),
    /// with their poses streaming (their own estimates when `shared`); and
    /// the rank of `me` in that order (how many teammates come before it).
    pub fn find(simx: &mut Simx, me: &str, shared: bool) -> Result<Teammates> {
        let mut peers = Vec::new();
        let mut rank = None;
        for k in -1i32.. {
            let suffix = if k < 0 {
                String::new()
            } else {
                format!("#{k}")
            };
            let name = format!("youBot{suffix}");
            let (rc, _) = simx.get_object_handle(&name, OpMode::OneshotWait);
            if !rc.is_ok() {
                if k < 0 {
                    continue; // the original may be absent while copies exist
                }
                break;
            }
            if name == me {
                rank = Some(peers.len());
                continue;
            }
            peers.push(if shared {
                stream_shared_pose(simx, &name)?
            } else {
                PeerPose::Truth(stream_center(simx, &suffix)?)
            });
        }
        let rank = rank.unwrap_or(peers.len());
        Ok(Teammates { peers, rank })
    }

    /// True when the scene has no other robot.
    pub fn is_empty(&self) -> bool {
        self.peers.is_empty()
    }

    /// How many teammates come before the robot.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Latest streamed (x, y) of each teammate.
    pub fn positions(&self, simx: &mut Simx) -> Vec<Vec2> {
        self.poses(simx).into_iter().map(|(p, _)| p).collect()
    }

    /// Latest streamed pose of each teammate, as its body frame.
    pub fn frames(&self, simx: &mut Simx) -> Vec<Frame> {
        self.poses(simx)
            .into_iter()
            .map(|(p, yaw)| Frame::new(p, yaw))
            .collect()
    }

    /// Latest streamed position and yaw of each teammate whose pose has
    /// arrived.
    fn poses(&self, simx: &mut Simx) -> Vec<(Vec2, f64)> {
        self.peers
            .iter()
            .filter_map(|peer| match peer {
                PeerPose::Truth(h) => {
                    let (rc, p) = simx.get_object_position(*h, -1, OpMode::Buffer);
                    let (rc2, e) = simx.get_object_orientation(*h, -1, OpMode::Buffer);
                    (rc.is_ok() && rc2.is_ok()).then_some(([p[0], p[1]], e[2]))
                }
                PeerPose::Shared(signal) => {
                    let (rc, bytes) = simx.get_string_signal(signal, OpMode::Buffer);
                    rc.is_ok().then(|| pose_from_bytes(&bytes)).flatten()
                }
            })
            .collect()
    }

    /// True if a teammate stands in the way of a drive from `pos` to
    /// `waypoint`: nearer than `near` metres, ahead, and its keep-out disc
    /// across the leg.
    pub fn in_the_way(&self, simx: &mut Simx, pos: Vec2, waypoint: Vec2, near: f64) -> bool {
        let keep_out = leg_keep_out();
        let heading = sub(waypoint, pos);
        self.positions(simx).iter().any(|&p| {
            dist(p, pos) < near
                && dot(sub(p, pos), heading) > 0.0
                && segment_distance(p, pos, waypoint) < keep_out
        })
    }
}

/// The pose signal of the teammate `name`, streaming. Until the teammate
/// first publishes, its pose is unknown (a remote error read as none).
fn stream_shared_pose(simx: &mut Simx, name: &str) -> Result<PeerPose> {
    let signal = pose_signal(name);
    let rc = simx.get_string_signal(&signal, OpMode::Streaming).0;
    vrchk(rc, true, "simxGetStringSignal(peer pose)")?;
    Ok(PeerPose::Shared(signal))
}

/// The handle of `youBot_center{suffix}`, with its pose streaming.
fn stream_center(simx: &mut Simx, suffix: &str) -> Result<i32> {
    let (rc, center) =
        simx.get_object_handle(&format!("youBot_center{suffix}"), OpMode::OneshotWait);
    vrchk(rc, false, "simxGetObjectHandle(youBot_center)")?;
    vrchk(
        simx.get_object_position(center, -1, OpMode::Streaming).0,
        true,
        "simxGetObjectPosition(peer)",
    )?;
    vrchk(
        simx.get_object_orientation(center, -1, OpMode::Streaming).0,
        true,
        "simxGetObjectOrientation(peer)",
    )?;
    Ok(center)
}

/// True if `q` lies on the footprint of a youBot whose body frame is
/// `frame` (3 cm margin for the laser's point quantisation).
pub(super) fn on_footprint(frame: &Frame, q: Vec2) -> bool {
    on_footprint_within(frame, q, 0.03)
}

/// True if `q` lies on the footprint of a youBot whose body frame is
/// `frame`, grown by `margin` metres on every side.
pub(super) fn on_footprint_within(frame: &Frame, q: Vec2, margin: f64) -> bool {
    let half = RobotModel::YouBot.footprint_half_extents();
    let [lx, ly] = frame.to_local(q);
    lx.abs() <= half[0] + margin && ly.abs() <= half[1] + margin
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shared_pose_reads_back_and_bad_bytes_are_no_pose() {
        let bytes = pose_bytes([1.25, -3.5], 0.75);
        assert_eq!(pose_from_bytes(&bytes), Some(([1.25, -3.5], 0.75)));
        assert_eq!(pose_from_bytes(&bytes[..23]), None);
        assert_eq!(pose_from_bytes(&pose_bytes([f64::NAN, 0.0], 0.0)), None);
        assert_eq!(pose_signal("youBot#0"), "simx.pose.youBot#0");
    }

    #[test]
    fn teammate_footprint_follows_its_yaw() {
        let frame = Frame::new([1.0, 2.0], std::f64::consts::FRAC_PI_2);
        // Turned by 90°: the 0.285 m half-length lies along world x.
        assert!(on_footprint(&frame, [1.3, 2.0]));
        assert!(!on_footprint(&frame, [1.0, 2.3]));
        assert!(on_footprint(&frame, [1.0, 2.2]));
        assert!(!on_footprint(&frame, [1.5, 2.0]));
    }
}
