//! A scene under construction, written out as the TOML text the loader reads.

use std::fmt::Write as _;

use crate::shapes::Vec2;

/// Wall thickness of generated scenes, metres (the TRS house's).
pub const WALL: f64 = 0.1;

/// A thick polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct WallLine {
    /// Object name.
    pub name: String,
    /// Centre-line points, metres.
    pub points: Vec<Vec2>,
}

/// The parts of a scene, in the order they are written.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Draft {
    /// Scene name.
    pub name: String,
    /// Free text: what the generator made.
    pub description: String,
    /// World bounds (min, max), metres.
    pub bounds: (Vec2, Vec2),
    /// Walls.
    pub walls: Vec<WallLine>,
    /// Boxes: centre, size, yaw (rad).
    pub boxes: Vec<(Vec2, Vec2, f64)>,
    /// Cylinders: centre, radius.
    pub cylinders: Vec<(Vec2, f64)>,
    /// The youBot's start pose: x, y (m), yaw (rad).
    pub robot: [f64; 3],
}

impl Draft {
    /// Add a wall segment from `a` to `b`, named after its index.
    pub fn wall(&mut self, a: Vec2, b: Vec2) {
        let name = format!("Wall{}", self.walls.len() + 1);
        self.walls.push(WallLine {
            name,
            points: vec![a, b],
        });
    }

    /// Add a wall along `points`, named after its index.
    pub fn polyline(&mut self, points: Vec<Vec2>) {
        let name = format!("Wall{}", self.walls.len() + 1);
        self.walls.push(WallLine { name, points });
    }

    /// The scene as TOML text in the format of [`crate`] (every number
    /// rounded to a millimetre, written with a decimal point).
    pub fn to_toml(&self) -> String {
        let mut t = String::new();
        let _ = writeln!(t, "# {}", self.description);
        let _ = writeln!(t, "name = {:?}", self.name);
        let _ = writeln!(t, "description = {:?}\n", self.description);
        let (min, max) = self.bounds;
        let _ = writeln!(t, "[world]\nmin = {}\nmax = {}", pair(min), pair(max));
        let _ = writeln!(t, "time_step = 0.05\nseed = 1\n");
        for w in &self.walls {
            let pts: Vec<String> = w.points.iter().map(|p| pair(*p)).collect();
            let _ = writeln!(t, "[[wall]]\nname = {:?}", w.name);
            let _ = writeln!(
                t,
                "points = [{}]\nthickness = {}\n",
                pts.join(", "),
                num(WALL)
            );
        }
        for (center, size, yaw) in &self.boxes {
            let _ = writeln!(
                t,
                "[[box]]\ncenter = {}\nsize = {}",
                pair(*center),
                pair(*size)
            );
            let _ = writeln!(t, "yaw = {}\n", num(*yaw));
        }
        for (center, radius) in &self.cylinders {
            let _ = writeln!(
                t,
                "[[cylinder]]\ncenter = {}\nradius = {}\n",
                pair(*center),
                num(*radius)
            );
        }
        let r = self.robot;
        let _ = writeln!(t, "[[robot]]\nmodel = \"youbot\"\nname = \"youBot\"");
        let _ = writeln!(t, "pose = [{}, {}, {}]", num(r[0]), num(r[1]), num(r[2]));
        t
    }
}

/// `x` rounded to a millimetre (what the TOML text will say).
pub fn mm(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn num(x: f64) -> String {
    // Debug prints the shortest text that reads back as the same f64, and
    // always with a decimal point, so TOML reads a float.
    format!("{:?}", mm(x) + 0.0)
}

fn pair(p: Vec2) -> String {
    format!("[{}, {}]", num(p[0]), num(p[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_floats_rounded_to_millimetres() {
        assert_eq!(num(1.0), "1.0");
        assert_eq!(num(-0.0), "0.0");
        assert_eq!(num(0.12345), "0.123");
        assert_eq!(num(-2.0006), "-2.001");
    }
}
