//! The explorer's picture as a string signal: [`MapPicture`].
//!
//! Any remote-API client may publish what it believes about the world by
//! setting the string signal `simx.view.map.<robot>` ([`map_signal_name`])
//! to [`MapPicture::encode`]'s bytes; the view decodes it and draws it under
//! the robots. Layout, version 1, every number little-endian:
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 4 | magic `SXMP` |
//! | 4 | 2 | version, 1 |
//! | 6 | 2 | reserved, 0 |
//! | 8 | 4 | columns (u32) |
//! | 12 | 4 | rows (u32) |
//! | 16 | 4 | origin x (f32, metres): the outer corner of cell (0, 0) |
//! | 20 | 4 | origin y (f32, metres) |
//! | 24 | 4 | resolution (f32, metres per cell side, > 0) |
//! | 28 | 8 | target x, y (f32 each; NaN, NaN when there is none) |
//! | 36 | 4 | path points P (u32) |
//! | 40 | 4 | roadmap edges E (u32) |
//! | 44 | ⌈cols·rows/4⌉ | cells, row-major from row 0 (lowest y), 2 bits each, the first cell in the lowest bits: 0 unknown, 1 free, 2 occupied |
//! | … | 8·P | path points, x then y, f32 |
//! | … | 16·E | roadmap edges, x₀ y₀ x₁ y₁, f32 |
//!
//! Nothing may follow. Cells per map are at most [`MAX_CELLS`], path points
//! and edges at most [`MAX_POINTS`] each, so a picture stays under the
//! server's 16 MiB frame.

use crate::error::ViewError;

/// Prefix of the string signal that carries a robot's map picture.
pub const MAP_SIGNAL_PREFIX: &str = "simx.view.map.";
/// The four magic bytes that open a map picture.
pub const MAGIC: &[u8; 4] = b"SXMP";
/// The layout version this crate writes and reads.
pub const VERSION: u16 = 1;
/// Largest number of cells a picture may carry (4096 × 4096).
pub const MAX_CELLS: u64 = 1 << 24;
/// Largest number of path points, and of roadmap edges, a picture may carry.
pub const MAX_POINTS: u32 = 1 << 18;
const HEADER_BYTES: usize = 44;

/// What one cell of the map is believed to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Cell {
    /// Not seen yet.
    #[default]
    Unknown = 0,
    /// Seen free.
    Free = 1,
    /// Seen occupied.
    Occupied = 2,
}

/// An explorer's picture: occupancy grid, current target, planned path and roadmap.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MapPicture {
    /// Columns (cells along x).
    pub cols: u32,
    /// Rows (cells along y).
    pub rows: u32,
    /// The outer corner of cell (0, 0), metres.
    pub origin: [f32; 2],
    /// Side of a cell, metres.
    pub resolution: f32,
    /// Cells, row-major from row 0 (lowest y); `cols × rows` of them.
    pub cells: Vec<Cell>,
    /// The current target, metres.
    pub target: Option<[f32; 2]>,
    /// The planned path, metres.
    pub path: Vec<[f32; 2]>,
    /// The roadmap's edges, metres.
    pub roadmap: Vec<[[f32; 2]; 2]>,
}

/// The signal name that carries `robot`'s map picture.
pub fn map_signal_name(robot: &str) -> String {
    format!("{MAP_SIGNAL_PREFIX}{robot}")
}

/// The robot a map signal belongs to, or `None` when `signal` is not one.
pub fn map_signal_robot(signal: &str) -> Option<&str> {
    signal
        .strip_prefix(MAP_SIGNAL_PREFIX)
        .filter(|r| !r.is_empty())
}

fn bad(what: impl Into<String>) -> ViewError {
    ViewError::BadMapSignal(what.into())
}

fn count_u32(n: usize, what: &str) -> Result<u32, ViewError> {
    u32::try_from(n)
        .ok()
        .filter(|&n| n <= MAX_POINTS)
        .ok_or_else(|| ViewError::MapTooLarge(format!("{n} {what} (at most {MAX_POINTS})")))
}

impl MapPicture {
    /// The bytes to set the map signal to.
    pub fn encode(&self) -> Result<Vec<u8>, ViewError> {
        let cells = u64::from(self.cols) * u64::from(self.rows);
        if cells > MAX_CELLS || self.cells.len() as u64 != cells {
            return Err(ViewError::MapTooLarge(format!(
                "{} × {} grid with {} cells (at most {MAX_CELLS})",
                self.cols,
                self.rows,
                self.cells.len()
            )));
        }
        let path = count_u32(self.path.len(), "path points")?;
        let edges = count_u32(self.roadmap.len(), "roadmap edges")?;
        let mut out = Vec::with_capacity(HEADER_BYTES + self.cells.len() / 4 + 1);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        for v in [self.cols, self.rows] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let target = self.target.unwrap_or([f32::NAN, f32::NAN]);
        let floats = [
            self.origin[0],
            self.origin[1],
            self.resolution,
            target[0],
            target[1],
        ];
        for v in floats {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out.extend_from_slice(&path.to_le_bytes());
        out.extend_from_slice(&edges.to_le_bytes());
        for quad in self.cells.chunks(4) {
            let byte = quad
                .iter()
                .enumerate()
                .fold(0u8, |b, (i, &c)| b | ((c as u8) << (2 * i)));
            out.push(byte);
        }
        let points = self.path.iter().chain(self.roadmap.iter().flatten());
        for p in points {
            out.extend_from_slice(&p[0].to_le_bytes());
            out.extend_from_slice(&p[1].to_le_bytes());
        }
        Ok(out)
    }

    /// Reads a picture, checking every field and the exact length.
    pub fn decode(bytes: &[u8]) -> Result<MapPicture, ViewError> {
        let header = bytes
            .get(..HEADER_BYTES)
            .ok_or_else(|| bad(format!("{} bytes, shorter than the header", bytes.len())))?;
        if &header[..4] != MAGIC {
            return Err(bad("does not start with SXMP"));
        }
        let version = u16::from_le_bytes([header[4], header[5]]);
        if version != VERSION {
            return Err(bad(format!(
                "version {version}, this reader knows {VERSION}"
            )));
        }
        let u32_at =
            |o: usize| u32::from_le_bytes([header[o], header[o + 1], header[o + 2], header[o + 3]]);
        let f32_at = |o: usize| f32::from_bits(u32_at(o));
        let (cols, rows) = (u32_at(8), u32_at(12));
        let resolution = f32_at(24);
        let origin = [f32_at(16), f32_at(20)];
        let finite = origin.iter().all(|v| v.is_finite()) && resolution.is_finite();
        if !(finite && resolution > 0.0) {
            return Err(bad("origin and resolution must be finite, resolution > 0"));
        }
        let cells = u64::from(cols) * u64::from(rows);
        let (path_len, edges) = (u32_at(36), u32_at(40));
        if cells > MAX_CELLS || path_len > MAX_POINTS || edges > MAX_POINTS {
            return Err(bad(format!(
                "{cols} × {rows} cells, {path_len} points, {edges} edges: over the limits"
            )));
        }
        let cell_bytes = cells.div_ceil(4) as usize;
        let expected = HEADER_BYTES + cell_bytes + 8 * path_len as usize + 16 * edges as usize;
        if bytes.len() != expected {
            return Err(bad(format!(
                "{} bytes, the header promises {expected}",
                bytes.len()
            )));
        }
        let body = &bytes[HEADER_BYTES..];
        let cells = decode_cells(&body[..cell_bytes], cells as usize)?;
        let points = decode_points(&body[cell_bytes..]);
        let (path, rest) = points.split_at(path_len as usize);
        let target = [f32_at(28), f32_at(32)];
        Ok(MapPicture {
            cols,
            rows,
            origin,
            resolution,
            cells,
            target: target.iter().all(|v| v.is_finite()).then_some(target),
            path: path.to_vec(),
            roadmap: rest.chunks_exact(2).map(|e| [e[0], e[1]]).collect(),
        })
    }
}

fn decode_cells(packed: &[u8], count: usize) -> Result<Vec<Cell>, ViewError> {
    let mut cells = Vec::with_capacity(count);
    for i in 0..count {
        let code = (packed[i / 4] >> (2 * (i % 4))) & 3;
        cells.push(match code {
            0 => Cell::Unknown,
            1 => Cell::Free,
            2 => Cell::Occupied,
            _ => return Err(bad(format!("cell {i} has code 3"))),
        });
    }
    Ok(cells)
}

fn decode_points(bytes: &[u8]) -> Vec<[f32; 2]> {
    bytes
        .chunks_exact(8)
        .map(|p| {
            let x = f32::from_le_bytes([p[0], p[1], p[2], p[3]]);
            let y = f32::from_le_bytes([p[4], p[5], p[6], p[7]]);
            [x, y]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> MapPicture {
        let cells = (0..7 * 5)
            .map(|i| [Cell::Unknown, Cell::Free, Cell::Occupied][i % 3])
            .collect();
        MapPicture {
            cols: 7,
            rows: 5,
            origin: [-1.5, 2.25],
            resolution: 0.05,
            cells,
            target: Some([0.5, 0.75]),
            path: vec![[0.0, 0.0], [0.5, 0.25], [0.5, 0.75]],
            roadmap: vec![[[0.0, 0.0], [1.0, 1.0]]],
        }
    }

    #[test]
    fn round_trip() {
        let map = sample();
        let bytes = map.encode().unwrap();
        assert_eq!(bytes.len(), 44 + 9 + 3 * 8 + 16);
        assert_eq!(MapPicture::decode(&bytes).unwrap(), map);
        let no_target = MapPicture {
            target: None,
            ..map
        };
        assert_eq!(
            MapPicture::decode(&no_target.encode().unwrap()).unwrap(),
            no_target
        );
    }

    #[test]
    fn bad_input_is_refused_with_a_reason() {
        let bytes = sample().encode().unwrap();
        for cut in [0, 10, 43, bytes.len() - 1] {
            assert!(MapPicture::decode(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(MapPicture::decode(&longer).is_err());
        let mut code3 = bytes.clone();
        code3[44] = 0xff;
        assert!(MapPicture::decode(&code3)
            .unwrap_err()
            .to_string()
            .contains("code 3"));
        let mut huge = bytes.clone();
        huge[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
        huge[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(MapPicture::decode(&huge).is_err());
        let mut zero_res = bytes;
        zero_res[24..28].copy_from_slice(&0f32.to_le_bytes());
        assert!(MapPicture::decode(&zero_res).is_err());
    }

    #[test]
    fn encode_checks_the_cell_count() {
        let mut map = sample();
        map.cells.pop();
        assert!(map.encode().is_err());
    }

    #[test]
    fn signal_names() {
        assert_eq!(map_signal_name("youBot#0"), "simx.view.map.youBot#0");
        assert_eq!(map_signal_robot("simx.view.map.youBot#0"), Some("youBot#0"));
        assert_eq!(map_signal_robot("simx.view.map."), None);
        assert_eq!(map_signal_robot("other"), None);
    }
}
