//! A per-ray laser caster over parry2d's bounding-volume hierarchy: the
//! independent yardstick for [`RayCaster`](super::raycast::RayCaster).
//!
//! Tests compare every beam of the world's caster with it, and `simx-bench
//! scan` reports its cost beside the world's. It shares no geometry code with
//! the world's caster: shapes become parry cuboids and balls in one
//! `Compound`, and each beam is one `cast_ray` through its BVH.

use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::query::{Ray, RayCast};
use parry2d_f64::shape::Compound;
use simx_geometry::Rotation;
use simx_scenes::{Shape, Vec2};

use super::collision::to_parry;
use super::raycast::BeamFan;

/// Static shapes in one parry `Compound`, cast one ray at a time.
pub struct ParryCaster {
    /// `None` for a scene with no static shapes (parry's compound cannot be empty).
    compound: Option<Compound>,
}

impl ParryCaster {
    /// Build the BVH over `shapes`.
    pub fn new(shapes: &[Shape]) -> ParryCaster {
        let parts: Vec<_> = shapes.iter().map(to_parry).collect();
        ParryCaster {
            compound: (!parts.is_empty()).then(|| Compound::new(parts)),
        }
    }

    /// Cast every beam of `fan` from world position `origin` at robot yaw
    /// `yaw` (radians); writes each beam's hit distance (metres) to `out`, or
    /// `fan.range` where nothing is hit within range.
    pub fn cast_fan(&self, fan: &BeamFan, origin: Vec2, yaw: f64, out: &mut [f64]) {
        let rot = Rotation::from_angle(yaw);
        let identity = Isometry::identity();
        for (i, d) in out.iter_mut().enumerate() {
            let b = rot.apply(fan.direction(i));
            let ray = Ray::new(Point::new(origin[0], origin[1]), Vector::new(b[0], b[1]));
            *d = self
                .compound
                .as_ref()
                .and_then(|shape| shape.cast_ray(&identity, &ray, fan.range, true))
                .unwrap_or(fan.range);
        }
    }
}
