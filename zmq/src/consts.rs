//! The `sim.*` constants simx lists in `zmqRemoteApi.info`, with
//! CoppeliaSim's numeric values (CoppeliaRobotics/include, simConst.h,
//! tag coppeliasim-v4.7.0-rev0; unchanged in 4.9).

/// `sim.handle_world`.
pub const HANDLE_WORLD: i64 = -1;
/// `sim.handle_parent`.
pub const HANDLE_PARENT: i64 = -11;
/// `sim.handle_scene`: the target of scene-wide properties (signals, 4.8+).
pub const HANDLE_SCENE: i64 = -12;
/// `sim.handle_app`.
pub const HANDLE_APP: i64 = -13;
/// `sim.handleflag_axis`: angular velocities in axis form.
pub const HANDLEFLAG_AXIS: i64 = 0x0040_0000;
/// `sim.handleflag_wxyzquat`: quaternions w first.
pub const HANDLEFLAG_WXYZQUAT: i64 = 0x0100_0000;
/// `sim.simulation_stopped`.
pub const SIMULATION_STOPPED: i64 = 0;
/// `sim.simulation_paused`.
pub const SIMULATION_PAUSED: i64 = 8;
/// `sim.simulation_advancing_running`.
pub const SIMULATION_ADVANCING_RUNNING: i64 = 17;
/// `sim.intparam_program_version`.
pub const INTPARAM_PROGRAM_VERSION: i64 = 1;
/// `sim.intparam_program_revision`.
pub const INTPARAM_PROGRAM_REVISION: i64 = 30;
/// `sim.intparam_processid`.
pub const INTPARAM_PROCESSID: i64 = 52;
/// `sim.floatparam_simulation_time_step`.
pub const FLOATPARAM_SIMULATION_TIME_STEP: i64 = 1;
/// `sim.boolparam_display_enabled`.
pub const BOOLPARAM_DISPLAY_ENABLED: i64 = 16;
/// `sim.boolparam_headless`.
pub const BOOLPARAM_HEADLESS: i64 = 34;
/// `sim.boolparam_execunsafeext`.
pub const BOOLPARAM_EXECUNSAFEEXT: i64 = 59;

/// The CoppeliaSim version simx answers `sim.intparam_program_version`
/// with: 4.7.0, whose calltips the replies follow (start, pause and stop
/// return nothing).
pub const PROGRAM_VERSION: i64 = 40700;

/// Every constant listed in `zmqRemoteApi.info('sim')`, by name.
pub const CONSTANTS: &[(&str, i64)] = &[
    ("handle_world", HANDLE_WORLD),
    ("handle_all", -2),
    ("handle_all_except_explicit", -3),
    ("handle_self", -4),
    ("handle_main_script", -5),
    ("handle_tree", -6),
    ("handle_chain", -7),
    ("handle_single", -8),
    ("handle_default", -9),
    ("handle_all_except_self", -10),
    ("handle_parent", HANDLE_PARENT),
    ("handle_scene", HANDLE_SCENE),
    ("handle_app", HANDLE_APP),
    ("handle_inverse", -14),
    ("handleflag_axis", HANDLEFLAG_AXIS),
    ("handleflag_reljointbaseframe", 0x0040_0000),
    ("handleflag_abscoords", 0x0080_0000),
    ("handleflag_depthbuffer", 0x0080_0000),
    ("handleflag_wxyzquat", HANDLEFLAG_WXYZQUAT),
    ("handleflag_silenterror", 0x0200_0000),
    ("simulation_stopped", SIMULATION_STOPPED),
    ("simulation_paused", SIMULATION_PAUSED),
    ("simulation_advancing", 16),
    ("simulation_advancing_firstafterstop", 16),
    ("simulation_advancing_running", SIMULATION_ADVANCING_RUNNING),
    ("simulation_advancing_lastbeforepause", 19),
    ("simulation_advancing_firstafterpause", 20),
    ("simulation_advancing_abouttostop", 21),
    ("simulation_advancing_lastbeforestop", 22),
    ("object_shape_type", 0),
    ("object_joint_type", 1),
    ("object_graph_type", 2),
    ("object_camera_type", 3),
    ("object_dummy_type", 4),
    ("object_proximitysensor_type", 5),
    ("object_path_type", 8),
    ("object_visionsensor_type", 9),
    ("object_forcesensor_type", 12),
    ("object_light_type", 13),
    ("object_octree_type", 15),
    ("object_pointcloud_type", 16),
    ("object_script_type", 17),
    ("verbosity_none", 100),
    ("verbosity_errors", 200),
    ("verbosity_warnings", 300),
    ("verbosity_loadinfos", 400),
    ("verbosity_scripterrors", 420),
    ("verbosity_scriptwarnings", 430),
    ("verbosity_scriptinfos", 450),
    ("verbosity_msgs", 450),
    ("verbosity_infos", 500),
    ("verbosity_debug", 600),
    ("verbosity_trace", 700),
    ("intparam_program_version", INTPARAM_PROGRAM_VERSION),
    ("intparam_platform", 19),
    ("intparam_program_revision", INTPARAM_PROGRAM_REVISION),
    ("intparam_processid", INTPARAM_PROCESSID),
    (
        "floatparam_simulation_time_step",
        FLOATPARAM_SIMULATION_TIME_STEP,
    ),
    ("boolparam_display_enabled", BOOLPARAM_DISPLAY_ENABLED),
    ("boolparam_realtime_simulation", 25),
    ("boolparam_headless", BOOLPARAM_HEADLESS),
    ("boolparam_execunsafeext", BOOLPARAM_EXECUNSAFEEXT),
    ("jointmode_kinematic", 0),
    ("jointmode_dynamic", 5),
    ("scripttype_main", 0),
    ("scripttype_simulation", 1),
    ("scripttype_childscript", 1),
    ("scripttype_addon", 2),
    ("scripttype_customization", 6),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_python_identifiers() {
        for (i, (name, _)) in CONSTANTS.iter().enumerate() {
            assert!(
                name.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'),
                "{name}"
            );
            assert!(
                !CONSTANTS[..i].iter().any(|(n, _)| n == name),
                "{name} twice"
            );
        }
    }
}
