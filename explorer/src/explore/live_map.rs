//! The explorer's map, and a scan whose mapping may wait.
//!
//! Client and server take turns: while the server steps, the explorer
//! would wait for the reply. A scan's mapping (the free fill of its
//! polygon and its hits) needs nothing from the server, so the scan stage
//! hands it over as a [`PendingScan`], and the step runs it between
//! sending the trigger and waiting for the step
//! ([`Explorer::drive_and_step`](super::Explorer)). The map is reached only
//! through [`LiveMap::grid`], which maps a waiting scan first, so every decision sees the map it would have seen with the
//! scan mapped at once: the same maps, plans and digests, in less time.
//!
//! It also keeps grid mode's clearance field of the map
//! ([`LiveMap::clearance`]), made again only once the map has changed: the
//! target choice and the plan that follows it share one.

use std::rc::Rc;

use simx_geometry::Vec2;

use crate::mapping::{Cell, OccupancyGrid};

use super::clearance::Clearance;
use super::walls::HitMemory;

/// A scan to be mapped: the thesis's update (see [`super::scan`]).
#[derive(Debug, Clone)]
pub(super) struct PendingScan {
    /// The polygon of the robot's position and the scan's points, world metres.
    pub polygon: Vec<Vec2>,
    /// The hits to mark occupied, world metres (teammates left out).
    pub hits: Vec<Vec2>,
}

/// The occupancy map, the remembered hits and a scan waiting to be mapped.
#[derive(Debug, Clone)]
pub(super) struct LiveMap {
    grid: OccupancyGrid,
    /// Every cell a laser hit has marked (see [`super::walls`]).
    memory: HitMemory,
    /// Whether remembered hits stay occupied (`ExploreConfig::keep_hits`).
    keep_hits: bool,
    pending: Option<PendingScan>,
    /// Scans mapped so far: the map's version.
    mapped: u64,
    /// The clearance field and the version it was made for.
    clearance: Option<(u64, Rc<Clearance>)>,
}

impl LiveMap {
    /// An empty map.
    pub fn new(grid: OccupancyGrid, keep_hits: bool) -> LiveMap {
        LiveMap {
            grid,
            memory: HitMemory::default(),
            keep_hits,
            pending: None,
            mapped: 0,
            clearance: None,
        }
    }

    /// Let `scan` wait until the map is next needed (or [`LiveMap::settle`]).
    /// A scan already waiting is mapped first.
    pub fn defer(&mut self, scan: PendingScan) {
        self.settle();
        self.pending = Some(scan);
    }

    /// Map the waiting scan, if any.
    pub fn settle(&mut self) {
        if let Some(scan) = self.pending.take() {
            self.apply(&scan);
        }
    }

    /// The map, with every scan mapped.
    pub fn grid(&mut self) -> &OccupancyGrid {
        self.settle();
        &self.grid
    }

    /// The clearance field of the map, with every scan mapped: the one
    /// made before when the map has not changed since.
    pub fn clearance(&mut self) -> Rc<Clearance> {
        self.settle();
        match &self.clearance {
            Some((version, field)) if *version == self.mapped => field.clone(),
            _ => {
                let field = Rc::new(Clearance::of(&self.grid));
                self.clearance = Some((self.mapped, field.clone()));
                field
            }
        }
    }

    /// The map as it stands, for readers that cannot settle it (an
    /// observer between steps, when no scan waits).
    pub fn settled(&self) -> &OccupancyGrid {
        debug_assert!(self.pending.is_none(), "a scan waits to be mapped");
        &self.grid
    }

    /// The map, settled, to keep.
    pub fn into_grid(mut self) -> OccupancyGrid {
        self.settle();
        self.grid
    }

    /// The thesis's map update: free inside the polygon (remembered hits
    /// kept occupied, unless `keep_hits` is off), then the hits occupied.
    fn apply(&mut self, scan: &PendingScan) {
        self.mapped += 1;
        if self.keep_hits {
            self.memory.fill_free(&mut self.grid, &scan.polygon);
        } else {
            self.grid.fill_polygon_free(&scan.polygon);
        }
        for &q in &scan.hits {
            if self.keep_hits {
                self.memory.mark(&mut self.grid, q);
            } else {
                self.grid.set(q, Cell::Occupied);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use simx_scenes::GridSpec;

    use super::*;

    fn scan(x0: f64) -> PendingScan {
        PendingScan {
            polygon: vec![[x0, 0.2], [x0 + 1.0, 0.2], [x0 + 1.0, 1.0], [x0, 1.0]],
            hits: vec![[x0 + 0.55, 0.55]],
        }
    }

    /// The maps seen through a deferring map equal those of mapping each
    /// scan at once, whenever they are looked at.
    #[test]
    fn a_waiting_scan_is_mapped_before_anyone_reads_the_map() {
        for keep in [true, false] {
            let empty = OccupancyGrid::new(GridSpec::new([0.0, 0.0], 3.0, 2.0, 10.0));
            let mut at_once = LiveMap::new(empty.clone(), keep);
            let mut deferred = LiveMap::new(empty, keep);
            for (k, x0) in [0.0, 0.4, 0.8, 1.2, 1.6].into_iter().enumerate() {
                at_once.apply(&scan(x0));
                deferred.defer(scan(x0));
                if k % 2 == 1 {
                    assert_eq!(deferred.grid().digest(), at_once.grid.digest());
                }
            }
            assert!(deferred.pending.is_some(), "the last scan still waits");
            let grid = deferred.into_grid();
            assert_eq!(grid.digest(), at_once.grid.digest(), "keep_hits {keep}");
            assert!(grid.counts().2 > 0, "some hits are marked");
        }
    }

    #[test]
    fn the_clearance_field_is_made_again_only_after_a_scan() {
        let empty = OccupancyGrid::new(GridSpec::new([0.0, 0.0], 3.0, 2.0, 10.0));
        let mut map = LiveMap::new(empty, true);
        map.defer(scan(0.0));
        let first = map.clearance();
        assert!(
            Rc::ptr_eq(&first, &map.clearance()),
            "unchanged map: the same field"
        );
        map.defer(scan(1.0));
        let second = map.clearance();
        assert!(!Rc::ptr_eq(&first, &second), "a new scan: a new field");
        let fresh = Clearance::of(map.grid());
        let cells = map.grid().spec;
        for r in 0..cells.rows {
            for c in 0..cells.cols {
                assert_eq!(second.passable(c, r), fresh.passable(c, r));
            }
        }
    }
}
