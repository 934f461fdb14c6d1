//! Scene families with a seed: `gen:office:7`, `gen:maze:3`,
//! `gen:cluttered:12`, `gen:spiral:5`, usable wherever a scene name goes.
//!
//! A generator writes the TOML text of a scene ([`scene_text`]), and the
//! scene is that text read by the ordinary loader, so a generated scene
//! passes every check a hand-written one does, and the text a user gets
//! (`simx-scene gen office 7 > my.toml`) is exactly what was simulated. The
//! same family and seed give the same text on every platform (ChaCha8, and
//! only `+ − × ÷` and `sqrt` on the numbers).

mod cluttered;
mod draft;
mod maze;
mod office;
mod spiral;

use std::fmt;
use std::str::FromStr;

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::SceneError;
use crate::load::parse_scene;
use crate::model::Scene;

pub use draft::Draft;

/// The prefix of a generated scene's name.
pub const PREFIX: &str = "gen:";

/// A family of generated scenes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Family {
    /// Rooms off a corridor (1.4 m or wider), doors of 0.9 m or more,
    /// furniture as boxes; one office in three has a room with no door.
    Office,
    /// A maze of square cells of 1.5 m to 2 m, with loops.
    Maze,
    /// A hall with boxes and cylinders, every gap 0.9 m or more.
    Cluttered,
    /// One square spiral corridor, 1.3 m to 1.7 m wide.
    Spiral,
}

/// Every family, in the order help texts list them.
pub const FAMILIES: [Family; 4] = [
    Family::Office,
    Family::Maze,
    Family::Cluttered,
    Family::Spiral,
];

impl Family {
    /// The family's name in `gen:NAME:SEED`.
    pub fn name(self) -> &'static str {
        match self {
            Family::Office => "office",
            Family::Maze => "maze",
            Family::Cluttered => "cluttered",
            Family::Spiral => "spiral",
        }
    }

    fn draft(self, rng: &mut ChaCha8Rng) -> Draft {
        match self {
            Family::Office => office::office(rng),
            Family::Maze => maze::maze(rng),
            Family::Cluttered => cluttered::cluttered(rng),
            Family::Spiral => spiral::spiral(rng),
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Family {
    type Err = SceneError;

    fn from_str(s: &str) -> Result<Family, SceneError> {
        FAMILIES
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| SceneError::UnknownGenerated {
                name: format!("{PREFIX}{s}"),
                known: family_names(),
            })
    }
}

/// `gen:office:SEED, gen:maze:SEED, …` (for messages and help texts).
pub fn family_names() -> String {
    FAMILIES.map(|f| format!("{PREFIX}{f}:SEED")).join(", ")
}

/// The TOML text of scene `seed` of `family`.
pub fn scene_text(family: Family, seed: u64) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draft = family.draft(&mut rng);
    draft.name = format!("{PREFIX}{family}:{seed}");
    draft.to_toml()
}

/// Scene `seed` of `family`, read by the loader.
pub fn generate(family: Family, seed: u64) -> Result<Scene, SceneError> {
    parse_scene(
        &scene_text(family, seed),
        &format!("{PREFIX}{family}:{seed}"),
    )
}

/// Parse `gen:FAMILY:SEED`; `None` if `name` does not start with `gen:`.
pub fn parse_name(name: &str) -> Option<Result<(Family, u64), SceneError>> {
    let rest = name.strip_prefix(PREFIX)?;
    let bad = || SceneError::UnknownGenerated {
        name: name.to_string(),
        known: family_names(),
    };
    Some(match rest.split_once(':') {
        Some((family, seed)) => family
            .parse::<Family>()
            .and_then(|f| seed.parse::<u64>().map(|s| (f, s)).map_err(|_| bad())),
        None => Err(bad()),
    })
}

#[cfg(test)]
mod tests;
