//! The explorer's picture for the live view: its map, target, path and
//! roadmap as the string signal `simx.view.map.<robot>` (the layout of
//! `simx_view::map_signal`), which `simx-server` hands to its page and
//! MCAP log and keeps out of the world, so that no digest changes.
//!
//! Sent only with [`super::ExploreConfig::publish_map`], after each plan
//! and, while scanning, at most once per [`SCAN_INTERVAL`] of simulated
//! time and when the sweep ends: never every step. It goes out with the
//! next trigger (a oneshot call, as V-REP's own), so it costs no round trip.

use simx_client::OpMode;
use simx_geometry::Vec2;
use simx_view::{map_signal_name, Cell as PictureCell, MapPicture};
use tracing::warn;

use super::Explorer;
use crate::mapping::{Cell, OccupancyGrid};
use crate::planning::Prm;

/// Least simulated time between two pictures sent while scanning, seconds.
pub const SCAN_INTERVAL: f64 = 1.0;

/// What the picture shows besides the map, and when it was last sent.
#[derive(Debug, Clone, Default)]
pub(super) struct Picture {
    target: Option<Vec2>,
    path: Vec<Vec2>,
    roadmap: Vec<[Vec2; 2]>,
    /// Simulation time of the last picture sent, seconds.
    sent_at: Option<f64>,
}

fn point(p: Vec2) -> [f32; 2] {
    [p[0] as f32, p[1] as f32]
}

/// `map` and the plan as a map picture.
fn picture_of(map: &OccupancyGrid, shown: &Picture) -> MapPicture {
    let spec = map.spec;
    MapPicture {
        cols: spec.cols as u32,
        rows: spec.rows as u32,
        origin: point(spec.origin),
        resolution: (1.0 / spec.resolution) as f32,
        cells: map
            .cells()
            .iter()
            .map(|c| match c {
                Cell::Unknown => PictureCell::Unknown,
                Cell::Free => PictureCell::Free,
                Cell::Occupied => PictureCell::Occupied,
            })
            .collect(),
        target: shown.target.map(point),
        path: shown.path.iter().copied().map(point).collect(),
        roadmap: shown
            .roadmap
            .iter()
            .map(|[a, b]| [point(*a), point(*b)])
            .collect(),
    }
}

impl Explorer<'_> {
    /// A plan was made: show its target, path (empty when none was found) and roadmap.
    pub(super) fn show_plan(&mut self, target: Vec2, prm: &Prm, path: Option<&[Vec2]>) {
        if !self.cfg.publish_map {
            return;
        }
        self.picture.target = Some(target);
        self.picture.path = path.map(<[Vec2]>::to_vec).unwrap_or_default();
        self.picture.roadmap = prm
            .edges
            .iter()
            .map(|&(a, b)| [prm.nodes[a], prm.nodes[b]])
            .collect();
        self.send_picture();
    }

    /// While scanning: the map, if the last picture is [`SCAN_INTERVAL`]
    /// old (or `sweep_done`, the scan's last step).
    pub(super) fn show_scan(&mut self, sweep_done: bool) {
        if !self.cfg.publish_map {
            return;
        }
        let now = self.sim_time();
        let due = self
            .picture
            .sent_at
            .is_none_or(|t| now - t >= SCAN_INTERVAL);
        if due || sweep_done {
            self.send_picture();
        }
    }

    fn send_picture(&mut self) {
        self.picture.sent_at = Some(self.sim_time());
        let bytes = match picture_of(self.map.grid(), &self.picture).encode() {
            Ok(bytes) => bytes,
            Err(e) => return warn!(error = %e, "map picture not sent"),
        };
        let name = map_signal_name(&self.cfg.robot);
        // Oneshot: no reply awaited; a refusal is the view's business, not the exploration's.
        let _ = self.simx.set_string_signal(&name, &bytes, OpMode::Oneshot);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::test_maps::half_known;

    #[test]
    fn the_picture_decodes_to_the_map_and_plan() {
        let map = half_known();
        let shown = Picture {
            target: Some([1.0, 0.5]),
            path: vec![[-1.0, 0.0], [1.0, 0.5]],
            roadmap: vec![[[-1.0, 0.0], [0.0, 0.0]]],
            sent_at: None,
        };
        let bytes = picture_of(&map, &shown).encode().unwrap();
        let back = MapPicture::decode(&bytes).unwrap();
        assert_eq!(
            (back.cols as usize, back.rows as usize),
            (map.spec.cols, map.spec.rows)
        );
        assert!((f64::from(back.resolution) - 0.1).abs() < 1e-6);
        let same = back.cells.iter().zip(map.cells()).all(|(p, c)| {
            matches!(
                (p, c),
                (PictureCell::Unknown, Cell::Unknown)
                    | (PictureCell::Free, Cell::Free)
                    | (PictureCell::Occupied, Cell::Occupied)
            )
        });
        assert!(same && back.cells.len() == map.cells().len());
        assert!(back.cells.contains(&PictureCell::Unknown));
        assert!(back.cells.contains(&PictureCell::Free));
        assert_eq!(back.target, Some([1.0, 0.5]));
        assert_eq!(back.path.len(), 2);
        assert_eq!(back.roadmap.len(), 1);
    }
}
