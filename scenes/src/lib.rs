//! Scenes for simx: a documented TOML format, its loader, the shipped scenes
//! and a ground-truth rasteriser.
//!
//! This crate is data only: no physics, no networking. The server builds its
//! world from a [`Scene`]; the explorer scores its map against a
//! [`GroundTruth`].
//!
//! # The format
//!
//! All lengths are metres, angles radians unless the key says `_deg`.
//!
//! ```toml
//! name = "my_room"              # optional; defaults to the file name
//! description = "free text"     # optional
//!
//! [world]
//! min = [-8.0, -8.0]            # world bounds: robots must stay inside
//! max = [8.0, 8.0]
//! time_step = 0.05              # seconds, default 0.05 (V-REP's default)
//! seed = 1                      # seed of the world RNGs (laser noise, slip), default 0
//!
//! [laser]                       # optional, these are the defaults
//! beams = 684                   # even: split over the two fastHokuyo sensors
//! field_of_view_deg = 240.0
//! range = 5.0
//! noise = false                 # URG-04LX noise: ±30 mm to 1 m, 3 % beyond
//!
//! [slip]                        # optional wheel slip of every youBot base; default none
//! preset = "realistic"          # "none" (default) or "realistic"; keys below override it
//! scale_error = -0.02           # systematic: the body travels (1 + this) × what the wheels roll
//! turn_scale_error = -0.02      # systematic: the body turns (1 + this) × what the wheels turn it
//! drift = 0.0035                # systematic yaw drift, rad per metre travelled
//! translation_per_metre = 0.03  # random, per step: σ of each body-frame axis per metre travelled
//! translation_per_radian = 0.005  # … per radian turned, m/rad
//! rotation_per_radian = 0.02    # random, per step: σ of the yaw per radian turned
//! rotation_per_metre = 0.0175   # … per metre travelled, rad/m
//!
//! [[wall]]                      # a polyline of thick segments
//! name = "Wall1"                # optional; object name for get_object_handle
//! points = [[-4.0, -4.0], [4.0, -4.0], [4.0, 4.0]]
//! thickness = 0.1               # default 0.1
//!
//! [[box]]
//! center = [1.0, 2.0]
//! size = [0.8, 0.4]             # side lengths along the box's own axes
//! yaw = 0.3                     # default 0
//!
//! [[cylinder]]                  # baskets, tables
//! center = [-2.0, 1.0]
//! radius = 0.3
//!
//! [[robot]]
//! model = "youbot"
//! name = "youBot"               # copies: "youBot#0", "youBot#1", …
//! pose = [0.0, 0.0, 0.0]        # x, y, yaw of youBot_center
//! ```
//!
//! With `[slip]`, the body moves by the wheels' mecanum kinematics
//! perturbed as [`slip`] describes (seeded, on a random stream of its own),
//! while the wheel joints report the rotation they were driven through, as
//! encoders do: odometry from `simxGetJointPosition` drifts from the truth.
//! Scale errors must lie in [−0.5, 0.5], the drift in [−0.5, 0.5] rad/m,
//! the random coefficients in [0, 1]; parameters that are all zero are no slip.
//!
//! Unknown keys, wrong types, zero-length wall segments, non-positive sizes,
//! non-finite numbers or numbers beyond ±10⁶ ([`load::MAX_MAGNITUDE`]),
//! robots outside the bounds or inside an obstacle or another robot are
//! errors that name the file, line and column.

pub mod error;
pub mod generate;
pub mod load;
pub mod model;
pub mod place;
pub mod raster;
pub mod shapes;
pub mod slip;

pub use error::SceneError;
pub use load::{load_scene_file, parse_scene, MAX_SCENE_FILE_BYTES};
pub use model::{Bounds, LaserConfig, Obstacle, ObstacleKind, Pose2, RobotModel, RobotSpec, Scene};
pub use raster::{GridSpec, GroundTruth};
pub use shapes::{Shape, Vec2};
pub use slip::{SlipConfig, SlipPreset};

/// The shipped scenes: (name, TOML text). The first is the default.
pub const BUILTIN_SCENES: &[(&str, &str)] = &[
    ("thesis_room", include_str!("../data/thesis_room.toml")),
    ("trs_house", include_str!("../data/trs_house.toml")),
    ("empty_room", include_str!("../data/empty_room.toml")),
    ("maze", include_str!("../data/maze.toml")),
    ("multi_robot", include_str!("../data/multi_robot.toml")),
];

/// Name of the default scene.
pub const DEFAULT_SCENE: &str = "thesis_room";

/// A shipped scene by name.
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    match BUILTIN_SCENES.iter().find(|(n, _)| *n == name) {
        Some((n, text)) => parse_scene(text, &format!("{n}.toml")),
        None => Err(SceneError::Unknown {
            name: name.to_string(),
            known: builtin_names(),
        }),
    }
}

/// The names of the shipped scenes, joined by commas (for messages and help texts).
pub fn builtin_names() -> String {
    BUILTIN_SCENES
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The help text's scene list: the shipped names, then the generated
/// families and how to write one out for editing.
pub fn scenes_help() -> String {
    format!(
        "Built-in scenes: {}.\nGenerated scenes: {} (`simx-scene gen FAMILY SEED > my.toml` \
         writes one out to edit).",
        builtin_names(),
        generate::family_names()
    )
}

/// A shipped scene by name, a generated one (`gen:office:7`, see
/// [`generate`]), or else a scene file by path.
pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
    if let Some(generated) = generate::parse_name(name_or_path) {
        let (family, seed) = generated?;
        return generate::generate(family, seed);
    }
    if BUILTIN_SCENES.iter().any(|(n, _)| *n == name_or_path) {
        return builtin(name_or_path);
    }
    let path = std::path::Path::new(name_or_path);
    if path.exists() {
        return load_scene_file(path);
    }
    Err(SceneError::Unknown {
        name: name_or_path.to_string(),
        known: builtin_names(),
    })
}
