//! The named objects of a world, in a fixed order: their handles are indices.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_3};

use simx_scenes::Scene;

use super::frames::{frame_from_euler, Frame};

/// What a named object is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectKind {
    /// A part of robot `robot` rigidly attached to its `youBot_center` frame.
    RobotPart {
        /// Robot index in scene order.
        robot: usize,
        /// Pose relative to `youBot_center`.
        local: Frame,
        /// Which joint or sensor it is, if any.
        role: PartRole,
    },
    /// Static obstacle `index` of the scene, at its reference point.
    Obstacle {
        /// Obstacle index in scene order.
        index: usize,
        /// Its frame in the world.
        frame: Frame,
    },
    /// A scene-level dummy at the world origin (`map`, `Landmarks`).
    Dummy,
}

/// The role of a robot part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartRole {
    /// A frame only.
    Frame,
    /// Wheel joint `k` in TRS order fl, rl, rr, fr.
    Wheel(usize),
    /// Arm joint `k` (0..5); holds its rest position.
    Arm(usize),
    /// One of the two Hokuyo sensor joints (fixed at ∓60°).
    HokuyoJoint(usize),
    /// Hokuyo vision sensor 0 or 1 (`fastHokuyo_sensor1` / `_sensor2`).
    Hokuyo(usize),
}

/// A named object.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// V-REP name, with the `#k` suffix of copies.
    pub name: String,
    /// What it is.
    pub kind: ObjectKind,
}

/// Arm rest pose, radians (the TRS "startingJoints").
pub const ARM_REST: [f64; 5] = [0.0001, 0.5395, 0.9149, 1.2685, -0.0001];

/// Height of `youBot_center` above the floor, metres.
pub const CENTER_HEIGHT: f64 = 0.0957;

/// Hokuyo sensor origin in the `youBot_center` frame, metres.
pub const HOKUYO_ORIGIN: [f64; 3] = [-0.000234, -0.2300, 0.0780];

/// A joint's frame turns the joint's axis, its z, onto the robot's +x.
const X_AXIS_JOINT: [f64; 3] = [0.0, FRAC_PI_2, 0.0];

/// Every part of a youBot: name, position (metres) and V-REP Euler angles
/// (radians) in the `youBot_center` frame, and role.
#[rustfmt::skip]
const PARTS: [(&str, [f64; 3], [f64; 3], PartRole); 25] = [
    ("youBot_center",                   [0.0; 3],                     [0.0; 3],                    PartRole::Frame),
    ("youBot_ref",                      [-0.0001, 0.1662, -0.0957],   [0.0; 3],                    PartRole::Frame),
    ("rollingJoint_fl",                 [-0.1586, 0.2280, -0.0454],   X_AXIS_JOINT,                PartRole::Wheel(0)),
    ("rollingJoint_rl",                 [-0.1586, -0.2280, -0.0454],  X_AXIS_JOINT,                PartRole::Wheel(1)),
    ("rollingJoint_rr",                 [0.1585, -0.2280, -0.0454],   X_AXIS_JOINT,                PartRole::Wheel(2)),
    ("rollingJoint_fr",                 [0.1585, 0.2280, -0.0454],    X_AXIS_JOINT,                PartRole::Wheel(3)),
    ("fastHokuyo",                      [-0.0002, -0.2300, 0.0500],   [0.0, 0.0, -FRAC_PI_2],      PartRole::Frame),
    ("fastHokuyo_ref",                  [-0.0002, -0.2300, 0.0150],   [0.0, 0.0, -FRAC_PI_2],      PartRole::Frame),
    ("fastHokuyo_joint1",               [-0.000234, -0.2300, 0.0500], [0.0; 3],                    PartRole::HokuyoJoint(0)),
    ("fastHokuyo_joint2",               [-0.000234, -0.2300, 0.0500], [0.0; 3],                    PartRole::HokuyoJoint(1)),
    ("fastHokuyo_sensor1",              HOKUYO_ORIGIN,                [FRAC_PI_2, -FRAC_PI_3, 0.0], PartRole::Hokuyo(0)),
    ("fastHokuyo_sensor2",              HOKUYO_ORIGIN,                [FRAC_PI_2, FRAC_PI_3, 0.0], PartRole::Hokuyo(1)),
    ("rgbdSensor",                      [-0.0003, -0.2500, 0.1300],   [0.0, 0.0, -FRAC_PI_2],      PartRole::Frame),
    ("xyzSensor",                       [-0.0003, -0.2528, 0.1300],   [FRAC_PI_2, 0.0, 0.0],       PartRole::Frame),
    ("rgbSensor",                       [-0.0003, -0.2528, 0.1300],   [FRAC_PI_2, 0.0, 0.0],       PartRole::Frame),
    ("Rectangle22",                     [-0.0001, 0.1662, 0.0489],    [0.0; 3],                    PartRole::Frame),
    ("youBot_gripperPositionTip",       [-0.0011, -0.0998, 0.1093],   [0.0; 3],                    PartRole::Frame),
    ("youBot_gripperPositionTarget",    [-0.0011, -0.0998, 0.1093],   [0.0; 3],                    PartRole::Frame),
    ("youBot_gripperOrientationTip",    [-0.0011, -0.0998, 0.1093],   [0.0; 3],                    PartRole::Frame),
    ("youBot_gripperOrientationTarget", [-0.0011, -0.0998, 0.1093],   [0.0; 3],                    PartRole::Frame),
    ("youBotArmJoint0",                 [-0.0001, 0.1662, 0.0489],    [0.0; 3],                    PartRole::Arm(0)),
    ("youBotArmJoint1",                 [-0.0001, 0.1662, 0.0489],    [0.0; 3],                    PartRole::Arm(1)),
    ("youBotArmJoint2",                 [-0.0001, 0.1662, 0.0489],    [0.0; 3],                    PartRole::Arm(2)),
    ("youBotArmJoint3",                 [-0.0001, 0.1662, 0.0489],    [0.0; 3],                    PartRole::Arm(3)),
    ("youBotArmJoint4",                 [-0.0001, 0.1662, 0.0489],    [0.0; 3],                    PartRole::Arm(4)),
];

/// Build the object table of a scene: per robot (scene order) the model
/// itself and its parts, then the obstacles, then the scene dummies.
pub fn object_table(scene: &Scene) -> Vec<Object> {
    let mut out = Vec::new();
    for (r, spec) in scene.robots.iter().enumerate() {
        let suffix = spec.name_suffix();
        out.push(Object {
            name: spec.name.clone(),
            kind: ObjectKind::RobotPart {
                robot: r,
                local: Frame::identity(),
                role: PartRole::Frame,
            },
        });
        for (name, pos, euler, role) in PARTS {
            out.push(Object {
                name: format!("{name}{suffix}"),
                kind: ObjectKind::RobotPart {
                    robot: r,
                    local: frame_from_euler(pos, euler),
                    role,
                },
            });
        }
    }
    for (i, o) in scene.obstacles.iter().enumerate() {
        let p = o.position();
        out.push(Object {
            name: o.name.clone(),
            kind: ObjectKind::Obstacle {
                index: i,
                frame: frame_from_euler([p[0], p[1], 0.0], [0.0; 3]),
            },
        });
    }
    for name in ["map", "Landmarks"] {
        out.push(Object {
            name: name.to_string(),
            kind: ObjectKind::Dummy,
        });
    }
    out
}

/// What `simx-server --list-objects` prints: one line per object a client
/// can ask `simxGetObjectHandle` for, `handle<TAB>name<TAB>what it is`, in
/// handle order. Handles are the same on every listener.
pub fn object_listing(scene: &Scene) -> String {
    let mut out = String::from("handle\tname\twhat\n");
    for (handle, object) in object_table(scene).iter().enumerate() {
        let what = match object.kind {
            ObjectKind::RobotPart { robot, role, .. } => {
                let robot = &scene.robots[robot].name;
                match role {
                    PartRole::Frame => format!("frame of {robot}"),
                    PartRole::Wheel(_) => format!("wheel joint of {robot}"),
                    PartRole::Arm(_) => format!("arm joint of {robot}"),
                    PartRole::HokuyoJoint(_) => format!("Hokuyo joint of {robot}"),
                    PartRole::Hokuyo(_) => format!("Hokuyo vision sensor of {robot}"),
                }
            }
            ObjectKind::Obstacle { .. } => "obstacle".to_string(),
            ObjectKind::Dummy => "scene dummy".to_string(),
        };
        out.push_str(&format!("{handle}\t{}\t{what}\n", object.name));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_listing_gives_every_object_with_its_handle() {
        let scene = simx_scenes::builtin("multi_robot").unwrap();
        let listing = object_listing(&scene);
        let table = object_table(&scene);
        let lines: Vec<&str> = listing.lines().skip(1).collect();
        assert_eq!(lines.len(), table.len());
        for (handle, (line, object)) in lines.iter().zip(&table).enumerate() {
            let fields: Vec<&str> = line.split('\t').collect();
            assert_eq!(fields[0], handle.to_string());
            assert_eq!(fields[1], object.name);
        }
        let second = &scene.robots[1];
        let sensor = format!("fastHokuyo_sensor2{}", second.name_suffix());
        assert!(
            listing.contains(&format!(
                "\t{sensor}\tHokuyo vision sensor of {}\n",
                second.name
            )),
            "{listing}"
        );
        assert!(listing.contains("\tLandmarks\tscene dummy\n"));
    }
}
