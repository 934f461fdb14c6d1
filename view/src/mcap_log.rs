//! [`McapLog`]: a run as an MCAP file that Foxglove opens.
//!
//! Messages are JSON with the Foxglove schemas (`foxglove.SceneUpdate` for
//! the scene's obstacles, `foxglove.FrameTransform` and
//! `foxglove.PoseInFrame` for each robot, `foxglove.LaserScan` for its
//! scan, `foxglove.Grid` for its explorer's map, `foxglove.SceneUpdate`
//! line strips for the planned path); log and publish times are the
//! simulation time, so a replay in Foxglove runs on simulated seconds.
//!
//! | topic | schema |
//! |---|---|
//! | `/scene` | foxglove.SceneUpdate (once, at t = 0) |
//! | `/tf` | foxglove.FrameTransform, `world` → robot name |
//! | `/<robot>/pose` | foxglove.PoseInFrame |
//! | `/<robot>/scan` | foxglove.LaserScan, in the `world` frame at the sensor |
//! | `/<robot>/map` | foxglove.Grid, one byte per cell: 255 unknown, 0 free, 100 occupied |
//! | `/<robot>/path` | foxglove.SceneUpdate, the path as a line strip |

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use serde_json::{json, Value};

use crate::error::ViewError;
use crate::frame::{ScanView, ViewFrame};
use crate::map_signal::{Cell, MapPicture};
use crate::scene_view::{SceneView, ShapeView};

mod schemas;

/// Writes frames and maps as MCAP messages; [`McapLog::finish`] completes the file.
pub struct McapLog<W: Write + Seek> {
    writer: mcap::Writer<W>,
    schemas: BTreeMap<&'static str, u16>,
    channels: BTreeMap<String, u16>,
    sequence: u32,
}

impl McapLog<BufWriter<File>> {
    /// Creates (or truncates) the file at `path` and writes the scene.
    pub fn create(path: &Path, scene: &SceneView) -> Result<Self, ViewError> {
        McapLog::new(BufWriter::new(File::create(path)?), scene)
    }
}

fn nanos(time: f64) -> u64 {
    if time.is_finite() && time > 0.0 {
        (time * 1e9).round() as u64
    } else {
        0
    }
}

fn stamp(time: f64) -> Value {
    let ns = nanos(time);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// A pose in the plane as Foxglove's 3-D pose: yaw about +z.
fn pose(x: f64, y: f64, yaw: f64) -> Value {
    let (s, c) = libm::sincos(yaw / 2.0);
    json!({"position": {"x": x, "y": y, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": s, "w": c}})
}

impl<W: Write + Seek> McapLog<W> {
    /// Starts a log on `out` and writes the scene's obstacles on `/scene` at t = 0.
    pub fn new(out: W, scene: &SceneView) -> Result<Self, ViewError> {
        let options = mcap::WriteOptions::new().compression(None).profile("");
        let mut log = McapLog {
            writer: options.create(out)?,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            sequence: 0,
        };
        let scene_update = scene_entities(scene);
        log.write("/scene", "foxglove.SceneUpdate", 0.0, &scene_update)?;
        Ok(log)
    }

    /// Logs one frame: every robot's transform, pose and scan, at the frame's simulation time.
    pub fn write_frame(&mut self, frame: &ViewFrame) -> Result<(), ViewError> {
        for robot in &frame.robots {
            let p = pose(robot.x, robot.y, robot.yaw);
            let tf = json!({
                "timestamp": stamp(frame.time), "parent_frame_id": "world", "child_frame_id": robot.name,
                "translation": p["position"], "rotation": p["orientation"],
            });
            self.write("/tf", "foxglove.FrameTransform", frame.time, &tf)?;
            let pose_msg = json!({"timestamp": stamp(frame.time), "frame_id": "world", "pose": p});
            self.write(
                &format!("/{}/pose", robot.name),
                "foxglove.PoseInFrame",
                frame.time,
                &pose_msg,
            )?;
            if let Some(scan) = &robot.scan {
                let msg = laser_scan(frame.time, scan);
                self.write(
                    &format!("/{}/scan", robot.name),
                    "foxglove.LaserScan",
                    frame.time,
                    &msg,
                )?;
            }
        }
        Ok(())
    }

    /// Logs `robot`'s map picture at simulation time `time`: the grid and the path.
    pub fn write_map(&mut self, time: f64, robot: &str, map: &MapPicture) -> Result<(), ViewError> {
        self.write(
            &format!("/{robot}/map"),
            "foxglove.Grid",
            time,
            &grid(time, map),
        )?;
        let points: Vec<Value> = map
            .path
            .iter()
            .map(|p| json!({"x": p[0], "y": p[1], "z": 0.05}))
            .collect();
        let line = json!({"type": 0, "pose": pose(0.0, 0.0, 0.0), "thickness": 0.03, "scale_invariant": false,
            "points": points, "color": {"r": 0.0, "g": 0.7, "b": 0.3, "a": 1.0}, "colors": [], "indices": []});
        let update = json!({"deletions": [], "entities": [entity(time, &format!("{robot}/path"), json!({"lines": [line]}))]});
        self.write(
            &format!("/{robot}/path"),
            "foxglove.SceneUpdate",
            time,
            &update,
        )
    }

    /// Writes the summary and index: the file is complete.
    pub fn finish(mut self) -> Result<(), ViewError> {
        self.writer.finish()?;
        Ok(())
    }

    fn write(
        &mut self,
        topic: &str,
        schema: &'static str,
        time: f64,
        msg: &Value,
    ) -> Result<(), ViewError> {
        let channel = self.channel(topic, schema)?;
        let data = serde_json::to_vec(msg)?;
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: nanos(time),
            publish_time: nanos(time),
        };
        self.writer.write_to_known_channel(&header, &data)?;
        Ok(())
    }

    fn channel(&mut self, topic: &str, schema: &'static str) -> Result<u16, ViewError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let schema_id = match self.schemas.get(schema) {
            Some(&id) => id,
            None => {
                let id = self.writer.add_schema(
                    schema,
                    "jsonschema",
                    schemas::json_schema(schema).as_bytes(),
                )?;
                self.schemas.insert(schema, id);
                id
            }
        };
        let id = self
            .writer
            .add_channel(schema_id, topic, "json", &BTreeMap::new())?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }
}

fn entity(time: f64, id: &str, primitives: Value) -> Value {
    let mut e = json!({"timestamp": stamp(time), "frame_id": "world", "id": id, "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false, "metadata": [], "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [], "triangles": [], "texts": [], "models": []});
    if let (Some(e), Some(p)) = (e.as_object_mut(), primitives.as_object()) {
        e.extend(p.clone());
    }
    e
}

fn scene_entities(scene: &SceneView) -> Value {
    let grey = json!({"r": 0.45, "g": 0.45, "b": 0.45, "a": 1.0});
    let mut cubes = Vec::new();
    let mut cylinders = Vec::new();
    for shape in scene.obstacles.iter().flat_map(|o| &o.shapes) {
        match *shape {
            ShapeView::Rect { center, half_extents, yaw } => cubes.push(json!({"pose": pose(center[0], center[1], yaw),
                "size": {"x": 2.0 * half_extents[0], "y": 2.0 * half_extents[1], "z": 0.5}, "color": grey})),
            ShapeView::Circle { center, radius } => cylinders.push(json!({"pose": pose(center[0], center[1], 0.0),
                "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": 0.5}, "bottom_scale": 1.0, "top_scale": 1.0, "color": grey})),
        }
    }
    json!({"deletions": [], "entities": [entity(0.0, "obstacles", json!({"cubes": cubes, "cylinders": cylinders}))]})
}

/// The hits as a scan from the sensor: ranges at evenly spaced angles from
/// the first hit's bearing to the last's, a bin per hit; bins no hit falls
/// in are `Infinity` (no return), written as `null` by JSON.
fn laser_scan(time: f64, scan: &ScanView) -> Value {
    let [ox, oy] = scan.origin;
    let polar: Vec<(f64, f64)> = scan
        .hits
        .iter()
        .map(|h| (f64::from(h[0]) - ox, f64::from(h[1]) - oy))
        .map(|(dx, dy)| (libm::atan2(dy, dx), (dx * dx + dy * dy).sqrt()))
        .collect();
    let (start, end) = match (polar.first(), polar.last()) {
        (Some(a), Some(b)) => (
            a.0,
            if b.0 < a.0 {
                b.0 + 2.0 * std::f64::consts::PI
            } else {
                b.0
            },
        ),
        _ => (0.0, 0.0),
    };
    let bins = polar.len().max(1);
    let spacing = if bins > 1 {
        (end - start) / (bins - 1) as f64
    } else {
        1.0
    };
    let mut ranges = vec![f64::INFINITY; bins];
    for &(angle, range) in &polar {
        let mut a = angle - start;
        if a < 0.0 {
            a += 2.0 * std::f64::consts::PI;
        }
        let bin = ((a / spacing).round() as usize).min(bins - 1);
        ranges[bin] = ranges[bin].min(range);
    }
    // Millimetres are the laser's resolution; shorter numbers keep a long run's file small.
    for r in ranges.iter_mut().filter(|r| r.is_finite()) {
        *r = libm::round(*r * 1000.0) / 1000.0;
    }
    json!({"timestamp": stamp(time), "frame_id": "world", "pose": pose(ox, oy, 0.0),
        "start_angle": start, "end_angle": end, "ranges": ranges, "intensities": []})
}

fn grid(time: f64, map: &MapPicture) -> Value {
    use base64_lite::encode;
    let data: Vec<u8> = map
        .cells
        .iter()
        .map(|c| match c {
            Cell::Unknown => 255,
            Cell::Free => 0,
            Cell::Occupied => 100,
        })
        .collect();
    let origin = pose(f64::from(map.origin[0]), f64::from(map.origin[1]), 0.0);
    json!({"timestamp": stamp(time), "frame_id": "world", "pose": origin, "column_count": map.cols,
        "cell_size": {"x": map.resolution, "y": map.resolution}, "row_stride": map.cols, "cell_stride": 1,
        "fields": [{"name": "occupancy", "offset": 0, "type": 1}], "data": encode(&data)})
}

mod base64_lite {
    //! Standard base64 with padding (RFC 4648 §4), how Foxglove's JSON encoding carries `bytes` fields.
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

    /// `bytes` in base64.
    pub fn encode(bytes: &[u8]) -> String {
        let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
        for chunk in bytes.chunks(3) {
            let b = [
                chunk[0],
                *chunk.get(1).unwrap_or(&0),
                *chunk.get(2).unwrap_or(&0),
            ];
            let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
            for i in 0..4 {
                if i <= chunk.len() {
                    out.push(ALPHABET[((n >> (18 - 6 * i)) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    #[cfg(test)]
    #[test]
    fn rfc_4648_vectors() {
        for (raw, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(encode(raw.as_bytes()), coded);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::RobotView;

    #[test]
    fn a_short_run_reads_back_with_its_topics_and_times() {
        let scene = SceneView::from(&simx_scenes::builtin("thesis_room").unwrap());
        let mut out = std::io::Cursor::new(Vec::new());
        let mut log = McapLog::new(&mut out, &scene).unwrap();
        for step in 1..=10u64 {
            let robot = RobotView {
                name: "youBot".into(),
                scan: Some(ScanView {
                    origin: [0.0, 0.0],
                    hits: vec![[1.0, 0.0], [0.0, 1.0]],
                }),
                ..RobotView::default()
            };
            log.write_frame(&ViewFrame {
                time: step as f64 * 0.05,
                step,
                robots: vec![robot],
                ..ViewFrame::default()
            })
            .unwrap();
        }
        let map = MapPicture {
            cols: 2,
            rows: 1,
            resolution: 0.1,
            cells: vec![Cell::Free, Cell::Occupied],
            ..Default::default()
        };
        log.write_map(0.5, "youBot", &map).unwrap();
        log.finish().unwrap();
        let bytes = out.into_inner();
        let mut counts: BTreeMap<String, usize> = BTreeMap::new();
        let mut last = 0;
        for message in mcap::MessageStream::new(&bytes).unwrap() {
            let message = message.unwrap();
            *counts.entry(message.channel.topic.clone()).or_default() += 1;
            last = last.max(message.log_time);
            let _: Value = serde_json::from_slice(&message.data).unwrap();
        }
        assert_eq!(counts["/scene"], 1);
        assert_eq!(counts["/tf"], 10);
        assert_eq!(counts["/youBot/scan"], 10);
        assert_eq!(counts["/youBot/map"], 1);
        assert_eq!(last, 500_000_000);
    }

    #[test]
    fn scan_bins_keep_each_hit() {
        let scan = ScanView {
            origin: [1.0, 1.0],
            hits: vec![[2.0, 1.0], [1.0, 2.0], [0.0, 1.0]],
        };
        let msg = laser_scan(0.0, &scan);
        let ranges: Vec<f64> = msg["ranges"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(ranges, vec![1.0, 1.0, 1.0]);
        assert!((msg["end_angle"].as_f64().unwrap() - std::f64::consts::PI).abs() < 1e-6);
    }
}
