//! [`ViewHub`]: where the simulation leaves frames and maps for the pages.
//!
//! The publisher (the server's simulation task) calls [`ViewHub::publish`]
//! after a step when [`ViewHub::has_viewers`] and its [`crate::FramePacer`]
//! agree; each page's stream takes the latest frame whenever it is ready for
//! one, so a slow page skips frames and holds at most one, and the
//! publisher never waits for any page.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use serde::Serialize;
use tokio::sync::{mpsc, watch};

use crate::control::{ReplayControl, CONTROL_QUEUE};
use crate::error::ViewError;
use crate::frame::ViewFrame;
use crate::map_signal::MapPicture;
use crate::scene_view::SceneView;

/// The default cap on pages streaming at once.
pub const DEFAULT_MAX_VIEWERS: usize = 64;

/// A frame as sent: its sequence number and its JSON text.
#[derive(Debug, Clone, Default)]
pub(crate) struct Published {
    pub(crate) seq: u64,
    pub(crate) json: Arc<str>,
}

#[derive(Serialize)]
struct Envelope<'a> {
    seq: u64,
    #[serde(flatten)]
    frame: &'a ViewFrame,
    /// Robot name → revision of its map picture (fetch `/map/<robot>` when it changes).
    maps: BTreeMap<&'a str, u64>,
}

struct MapEntry {
    revision: u64,
    bytes: Arc<[u8]>,
}

struct Inner {
    scene_json: Arc<str>,
    frames: watch::Sender<Published>,
    seq: AtomicU64,
    maps: Mutex<BTreeMap<String, MapEntry>>,
    map_revision: AtomicU64,
    viewers: AtomicUsize,
    max_viewers: usize,
    controls: mpsc::Sender<ReplayControl>,
    control_receiver: Mutex<Option<mpsc::Receiver<ReplayControl>>>,
}

/// The shared state between the simulation and the view server; clones are cheap and share it.
#[derive(Clone)]
pub struct ViewHub {
    inner: Arc<Inner>,
}

/// Holds one of the hub's viewer places; gives it back when dropped.
pub(crate) struct ViewerSlot {
    hub: ViewHub,
}

impl Drop for ViewerSlot {
    fn drop(&mut self) {
        self.hub.inner.viewers.fetch_sub(1, Ordering::AcqRel);
    }
}

impl std::fmt::Debug for ViewHub {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ViewHub")
            .field("viewers", &self.viewer_count())
            .field("max_viewers", &self.inner.max_viewers)
            .finish_non_exhaustive()
    }
}

impl ViewHub {
    /// A hub for `scene`, with at most [`DEFAULT_MAX_VIEWERS`] pages streaming.
    pub fn new(scene: &simx_scenes::Scene) -> Self {
        ViewHub::with_scene_view(SceneView::from(scene), DEFAULT_MAX_VIEWERS)
    }

    /// A hub for an already converted scene, with at most `max_viewers` pages streaming.
    pub fn with_scene_view(scene: SceneView, max_viewers: usize) -> Self {
        let scene_json = serde_json::to_string(&scene).unwrap_or_else(|_| "{}".into());
        let (controls, receiver) = mpsc::channel(CONTROL_QUEUE);
        ViewHub {
            inner: Arc::new(Inner {
                scene_json: scene_json.into(),
                frames: watch::Sender::new(Published::default()),
                seq: AtomicU64::new(0),
                maps: Mutex::new(BTreeMap::new()),
                map_revision: AtomicU64::new(0),
                viewers: AtomicUsize::new(0),
                max_viewers,
                controls,
                control_receiver: Mutex::new(Some(receiver)),
            }),
        }
    }

    /// Whether any page is streaming: when not, the publisher need not build frames.
    pub fn has_viewers(&self) -> bool {
        self.viewer_count() > 0
    }

    /// How many pages are streaming now.
    pub fn viewer_count(&self) -> usize {
        self.inner.viewers.load(Ordering::Acquire)
    }

    /// Makes `frame` the latest one. Never blocks on pages: it encodes the
    /// frame once (JSON, shared by every page) and replaces the previous one.
    pub fn publish(&self, frame: &ViewFrame) {
        let seq = self.inner.seq.fetch_add(1, Ordering::AcqRel) + 1;
        let json = {
            let maps = self.lock_maps();
            let envelope = Envelope {
                seq,
                frame,
                maps: maps.iter().map(|(k, v)| (k.as_str(), v.revision)).collect(),
            };
            match serde_json::to_string(&envelope) {
                Ok(json) => json,
                Err(_) => return,
            }
        };
        self.inner.frames.send_replace(Published {
            seq,
            json: json.into(),
        });
    }

    /// Sets `robot`'s map picture to the bytes of its map signal (see
    /// [`crate::map_signal`]); they are checked first, and kept only when valid.
    pub fn set_map(&self, robot: &str, bytes: &[u8]) -> Result<(), ViewError> {
        MapPicture::decode(bytes)?;
        let revision = self.inner.map_revision.fetch_add(1, Ordering::AcqRel) + 1;
        let entry = MapEntry {
            revision,
            bytes: bytes.into(),
        };
        self.lock_maps().insert(robot.to_string(), entry);
        Ok(())
    }

    /// Forgets `robot`'s map picture (its signal was cleared).
    pub fn clear_map(&self, robot: &str) {
        self.lock_maps().remove(robot);
    }

    /// The replay driver's end of the control channel; `None` once taken.
    /// Until it is taken, `POST /control` answers 404.
    pub fn take_controls(&self) -> Option<mpsc::Receiver<ReplayControl>> {
        self.inner
            .control_receiver
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
    }

    pub(crate) fn controls_taken(&self) -> bool {
        self.inner
            .control_receiver
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_none()
    }

    pub(crate) fn send_control(&self, control: ReplayControl) -> bool {
        self.inner.controls.try_send(control).is_ok()
    }

    pub(crate) fn scene_json(&self) -> Arc<str> {
        self.inner.scene_json.clone()
    }

    pub(crate) fn map_bytes(&self, robot: &str) -> Option<Arc<[u8]>> {
        self.lock_maps().get(robot).map(|e| e.bytes.clone())
    }

    pub(crate) fn latest(&self) -> Published {
        self.inner.frames.borrow().clone()
    }

    pub(crate) fn subscribe(&self) -> watch::Receiver<Published> {
        self.inner.frames.subscribe()
    }

    /// A viewer place, or `None` when the cap is reached.
    pub(crate) fn join(&self) -> Option<ViewerSlot> {
        let max = self.inner.max_viewers;
        self.inner
            .viewers
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
                (n < max).then_some(n + 1)
            })
            .ok()
            .map(|_| ViewerSlot { hub: self.clone() })
    }

    fn lock_maps(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, MapEntry>> {
        self.inner.maps.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hub(max: usize) -> ViewHub {
        let scene = simx_scenes::builtin("empty_room").unwrap();
        ViewHub::with_scene_view(SceneView::from(&scene), max)
    }

    #[test]
    fn viewer_cap_and_release() {
        let hub = hub(2);
        assert!(!hub.has_viewers());
        let a = hub.join().unwrap();
        let _b = hub.join().unwrap();
        assert!(hub.join().is_none());
        drop(a);
        assert_eq!(hub.viewer_count(), 1);
        assert!(hub.join().is_some());
    }

    #[test]
    fn published_frames_carry_sequence_and_map_revisions() {
        let hub = hub(4);
        let map = MapPicture {
            cols: 1,
            rows: 1,
            resolution: 0.1,
            cells: vec![crate::Cell::Free],
            ..MapPicture::default()
        };
        hub.set_map("youBot", &map.encode().unwrap()).unwrap();
        assert!(hub.set_map("youBot", b"junk").is_err());
        hub.publish(&ViewFrame {
            step: 7,
            ..ViewFrame::default()
        });
        let latest = hub.latest();
        assert_eq!(latest.seq, 1);
        let value: serde_json::Value = serde_json::from_str(&latest.json).unwrap();
        assert_eq!(value["step"], 7);
        assert_eq!(value["maps"]["youBot"], 1);
    }

    #[test]
    fn controls_are_taken_once() {
        let hub = hub(1);
        assert!(!hub.controls_taken());
        let mut rx = hub.take_controls().unwrap();
        assert!(hub.take_controls().is_none());
        assert!(hub.send_control(ReplayControl::Step));
        assert_eq!(rx.try_recv().unwrap(), ReplayControl::Step);
    }
}
