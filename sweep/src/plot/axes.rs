//! A chart's frame: the plot area, its value ranges, ticks and labels, and
//! the legend of configurations under it.

use super::canvas::{Anchor, Canvas, Colour, BLACK, CHAR};

/// Ten colours that tell apart on screen and in print (Tableau 10).
pub const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// The colour of configuration `k`.
pub fn colour(k: usize) -> Colour {
    let (r, g, b) = PALETTE[k % PALETTE.len()];
    Colour::new(r, g, b)
}

/// Grey of the grid lines.
const GRID: Colour = Colour::new(225, 225, 225);

/// The plot area of a chart and the values it spans.
#[derive(Debug, Clone, Copy)]
pub struct Axes {
    /// Left edge, pixels.
    pub left: i32,
    /// Top edge, pixels.
    pub top: i32,
    /// Width, pixels.
    pub width: i32,
    /// Height, pixels.
    pub height: i32,
    /// Values at the left and right edges.
    pub x: (f64, f64),
    /// Values at the bottom and top edges.
    pub y: (f64, f64),
}

impl Axes {
    /// The pixel column of value `x`.
    pub fn px(&self, x: f64) -> i32 {
        let f = (x - self.x.0) / (self.x.1 - self.x.0);
        self.left + (f * self.width as f64).round() as i32
    }

    /// The pixel row of value `y`.
    pub fn py(&self, y: f64) -> i32 {
        let f = (y - self.y.0) / (self.y.1 - self.y.0);
        self.top + self.height - (f * self.height as f64).round() as i32
    }

    /// Grid, frame, y ticks, and x ticks unless `x_ticks` is false; a title
    /// above and the axis labels.
    pub fn draw(&self, c: &mut Canvas, title: &str, x_label: &str, y_label: &str, x_ticks: bool) {
        let (ys, y_dec) = nice_ticks(self.y.0, self.y.1, 6);
        for y in ys {
            let row = self.py(y);
            c.line((self.left, row), (self.left + self.width, row), GRID, 1);
            c.line((self.left - 4, row), (self.left, row), BLACK, 1);
            let text = format!("{y:.y_dec$}");
            c.text(&text, (self.left - 7, row), Anchor::Right, BLACK);
        }
        if x_ticks {
            let (xs, x_dec) = nice_ticks(self.x.0, self.x.1, 8);
            let bottom = self.top + self.height;
            for x in xs {
                let col = self.px(x);
                c.line((col, self.top), (col, bottom), GRID, 1);
                c.line((col, bottom), (col, bottom + 4), BLACK, 1);
                let text = format!("{x:.x_dec$}");
                c.text(&text, (col, bottom + 12), Anchor::Centre, BLACK);
            }
        }
        c.rect(
            (self.left, self.top),
            (self.width as u32 + 1, self.height as u32 + 1),
            BLACK,
            false,
        );
        c.text(title, (self.left, self.top - 24), Anchor::Left, BLACK);
        c.text(y_label, (self.left, self.top - 10), Anchor::Left, BLACK);
        let below = self.top + self.height + 28;
        c.text(
            x_label,
            (self.left + self.width / 2, below),
            Anchor::Centre,
            BLACK,
        );
    }
}

/// Ticks at round values (1, 2 or 5 × 10^k apart) within `[lo, hi]`,
/// about `target` of them, and the decimals to print them with.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, usize) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 2);
    }
    let raw = span / target.max(1) as f64;
    // 10^k ≤ raw < 10^(k+1), by multiplying (no logarithm: exact decades).
    let (mut decade, mut decimals) = (1.0f64, 0usize);
    while decade > raw {
        decade /= 10.0;
        decimals += 1;
    }
    while decade * 10.0 <= raw {
        decade *= 10.0;
    }
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * decade);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let ticks = (first..=last).map(|k| k as f64 * step).collect();
    (ticks, decimals)
}

/// The legend's height for `n` entries, pixels.
pub fn legend_height(n: usize) -> i32 {
    n.min(MAX_LEGEND + 1) as i32 * (CHAR.1 + 4) + 8
}

/// Entries past this are summed up in one line.
const MAX_LEGEND: usize = 40;

/// The configurations' numbers, colours and labels, from `top` down.
pub fn legend(c: &mut Canvas, labels: &[String], left: i32, top: i32) {
    for (k, label) in labels.iter().enumerate().take(MAX_LEGEND) {
        let y = top + k as i32 * (CHAR.1 + 4) + 6;
        c.rect((left, y - 4), (14, 9), colour(k), true);
        let text = format!(
            "{}: {}",
            k + 1,
            if label.is_empty() { "all runs" } else { label }
        );
        c.text(&ascii(&text), (left + 20, y), Anchor::Left, BLACK);
    }
    if labels.len() > MAX_LEGEND {
        let y = top + MAX_LEGEND as i32 * (CHAR.1 + 4) + 6;
        let text = format!("... and {} more (see table.md)", labels.len() - MAX_LEGEND);
        c.text(&text, (left + 20, y), Anchor::Left, BLACK);
    }
}

/// Text the font can draw: other characters become `?`.
pub fn ascii(text: &str) -> String {
    text.chars()
        .map(|ch| {
            if ch.is_ascii() && !ch.is_ascii_control() {
                ch
            } else {
                '?'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round() {
        assert_eq!(
            nice_ticks(0.0, 1.0, 6),
            (vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0], 1)
        );
        let (t, d) = nice_ticks(0.0, 600.0, 8);
        assert_eq!(
            (t.first(), t.last(), t.len(), d),
            (Some(&0.0), Some(&600.0), 7, 0)
        );
        let (t, _) = nice_ticks(0.013, 0.0171, 6);
        assert!(
            t.iter().all(|&x| (0.013..=0.0171).contains(&x)) && t.len() >= 3,
            "{t:?}"
        );
        assert_eq!(nice_ticks(1.0, 1.0, 6).0, vec![1.0]);
    }

    #[test]
    fn axes_map_values_to_pixels() {
        let a = Axes {
            left: 10,
            top: 20,
            width: 100,
            height: 50,
            x: (0.0, 10.0),
            y: (0.0, 1.0),
        };
        assert_eq!((a.px(0.0), a.px(10.0), a.px(5.0)), (10, 110, 60));
        assert_eq!((a.py(0.0), a.py(1.0)), (70, 20));
    }
}
