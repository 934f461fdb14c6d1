//! The one error type of the planners.

use simx_geometry::Vec2;

/// Why a planner could not be built or could not answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The occupancy slice does not have `cols × rows` entries.
    #[error("grid of {cols} × {rows} cells needs {expected} occupancy values, got {got}")]
    SizeMismatch {
        /// Columns.
        cols: usize,
        /// Rows.
        rows: usize,
        /// `cols × rows`.
        expected: usize,
        /// Length of the slice given.
        got: usize,
    },
    /// A grid with no cells, or a resolution that is not finite and positive.
    #[error("bad grid: {0}")]
    BadGrid(&'static str),
    /// A world point outside the grid (or not finite).
    #[error("point ({}, {}) is outside the grid", .0[0], .0[1])]
    OutsideGrid(Vec2),
    /// A cell outside the grid.
    #[error("cell ({0}, {1}) is outside the grid")]
    CellOutside(usize, usize),
    /// The start or the goal lies on an obstacle.
    #[error("{0} cell ({1}, {2}) is occupied")]
    Occupied(&'static str, usize, usize),
    /// No path joins the start to the goal.
    #[error("no path from the start to the goal")]
    NoPath,
    /// Bug2 ran out of boundary to follow (the toolbox's `RTB:bug2:noplan`).
    #[error("bug2: the robot is trapped (boundary exhausted)")]
    Trapped,
    /// A parameter out of its range.
    #[error("bad parameter: {0}")]
    BadParameter(&'static str),
}
