//! The static part of the picture: [`SceneView`], built once from a scene.

use serde::{Deserialize, Serialize};
use simx_scenes::{ObstacleKind, Scene, Shape};

/// The scene as the page draws it: bounds, obstacles and robot names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneView {
    /// Scene name.
    pub name: String,
    /// Lower-left corner of the scene's bounds, metres.
    pub min: [f64; 2],
    /// Upper-right corner of the scene's bounds, metres.
    pub max: [f64; 2],
    /// Simulation time step, seconds.
    pub time_step: f64,
    /// Walls, boxes and cylinders.
    pub obstacles: Vec<ObstacleView>,
    /// Robot names, in scene order.
    pub robots: Vec<String>,
}

/// One obstacle: its kind (`wall`, `box`, `cylinder`) and its primitives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObstacleView {
    /// Obstacle name.
    pub name: String,
    /// `wall`, `box` or `cylinder`.
    pub kind: String,
    /// The primitives it is made of.
    pub shapes: Vec<ShapeView>,
}

/// A primitive, in world metres and radians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum ShapeView {
    /// An oriented rectangle.
    Rect {
        /// Centre.
        center: [f64; 2],
        /// Half the sides along the rectangle's x and y.
        half_extents: [f64; 2],
        /// Rotation from world x.
        yaw: f64,
    },
    /// A disc.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
}

impl From<&Shape> for ShapeView {
    fn from(shape: &Shape) -> Self {
        match *shape {
            Shape::Rect {
                center,
                half_extents,
                yaw,
            } => ShapeView::Rect {
                center,
                half_extents,
                yaw,
            },
            Shape::Circle { center, radius } => ShapeView::Circle { center, radius },
        }
    }
}

fn kind_name(kind: ObstacleKind) -> &'static str {
    match kind {
        ObstacleKind::Wall => "wall",
        ObstacleKind::Box => "box",
        ObstacleKind::Cylinder => "cylinder",
    }
}

impl From<&Scene> for SceneView {
    fn from(scene: &Scene) -> Self {
        SceneView {
            name: scene.name.clone(),
            min: scene.bounds.min,
            max: scene.bounds.max,
            time_step: scene.time_step,
            obstacles: scene
                .obstacles
                .iter()
                .map(|o| ObstacleView {
                    name: o.name.clone(),
                    kind: kind_name(o.kind).to_string(),
                    shapes: o.shapes.iter().map(ShapeView::from).collect(),
                })
                .collect(),
            robots: scene.robots.iter().map(|r| r.name.clone()).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_room_has_walls_and_robot() {
        let scene = simx_scenes::builtin("thesis_room").unwrap();
        let view = SceneView::from(&scene);
        assert_eq!(view.robots, vec!["youBot".to_string()]);
        assert!(view.obstacles.iter().any(|o| o.kind == "wall"));
        let json = serde_json::to_string(&view).unwrap();
        assert!(json.contains("\"type\":\"rect\""), "{json}");
    }
}
