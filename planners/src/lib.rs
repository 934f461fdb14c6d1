//! The grid planners of Corke's Robotics Toolbox (*Robotics, Vision and
//! Control*, 2nd ed., chapter 5), as a pure library: no networking, any
//! occupancy grid, paths as cells or as world points a drive controller can
//! follow.
//!
//! - [`Grid`]: occupied cells (row-major, row 0 at the bottom) and the world
//!   mapping (lower-left origin, cells per metre; MATLAB's `world2grid`);
//! - [`DistanceMap`]: DXform, the distance transform, 8- or 4-connected
//!   ([`Metric`]), and its path descent;
//! - [`Dstar`]: D* (Stentz 1994) with incremental replanning after cost
//!   changes;
//! - [`bug2()`]: Bug2, the reactive planner that follows obstacle boundaries;
//! - [`VoronoiRoadmap`]: the free space thinned to a skeleton, its clearance,
//!   and shortest paths along it;
//! - [`rrt()`]: an RRT for a holonomic robot, seeded, in world coordinates.
//!
//! All grid planners take and return cells; [`Grid::cell_of`] and
//! [`Grid::to_world`] convert to and from world points (cell centres).
//!
//! DXform, D* and Bug2 follow the toolbox's Python port, roboticstoolbox-python
//! 1.5.0, whose outputs on a set of grids are this crate's test fixtures.
//!
//! ```
//! use simx_planners::{Grid, DistanceMap, Metric};
//! // A 16 m × 16 m map at 10 cells per metre, lower-left corner at (-8, -8).
//! let mut occupied = vec![false; 160 * 160];
//! for row in 20..140 {
//!     occupied[row * 160 + 80] = true; // a wall along x = 0.05 m
//! }
//! let grid = Grid::new(160, 160, occupied, [-8.0, -8.0], 10.0).unwrap();
//! let start = grid.cell_of_checked([-3.0, 0.0]).unwrap();
//! let goal = grid.cell_of_checked([3.0, 0.0]).unwrap();
//! let map = DistanceMap::new(&grid, goal, Metric::Euclidean).unwrap();
//! let path = grid.to_world(&map.path_from(start).unwrap());
//! assert!(path.len() > 60); // around the wall
//! ```

pub mod bug2;
pub mod dstar;
pub mod dxform;
mod error;
pub mod grid;
pub mod plan;
pub mod rrt;
pub mod voronoi;

pub use bug2::bug2;
pub use dstar::Dstar;
pub use dxform::{DistanceMap, Metric};
pub use error::PlanError;
pub use grid::{path_length, Cell, Grid};
pub use plan::{plan_world, Planner};
pub use rrt::{rrt, RrtConfig};
pub use voronoi::VoronoiRoadmap;
