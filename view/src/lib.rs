//! simx's live view: a page that draws the running world in a browser.
//!
//! The server keeps a [`ViewHub`], publishes a [`ViewFrame`] after a step
//! when [`ViewHub::has_viewers`] and its [`FramePacer`] (30 Hz of wall
//! clock) say so, and runs [`serve`] on a listener of its own. Explorers
//! publish their map as a string signal in the [`map_signal`] layout,
//! which the server hands to [`ViewHub::set_map`]. [`mcap_log`] writes the
//! same frames and maps as an MCAP file that Foxglove opens.

mod control;
mod error;
mod frame;
mod hub;
pub mod map_signal;
pub mod mcap_log;
mod pacer;
mod scene_view;
mod serve;

pub use control::{ReplayControl, CONTROL_QUEUE};
pub use error::ViewError;
pub use frame::{ReplayStatus, RobotView, ScanView, ViewFrame};
pub use hub::{ViewHub, DEFAULT_MAX_VIEWERS};
pub use map_signal::{map_signal_name, map_signal_robot, Cell, MapPicture};
pub use pacer::{FramePacer, DEFAULT_FPS};
pub use scene_view::{ObstacleView, SceneView, ShapeView};
pub use serve::{serve, FRAME_WAIT};
