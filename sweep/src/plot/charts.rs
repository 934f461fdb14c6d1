//! The two kinds of chart: curves over time per configuration, and a box
//! plot of one metric per configuration.

use super::axes::{colour, legend, legend_height, Axes};
use super::canvas::{Anchor, Canvas, Colour, BLACK};
use crate::stats::quantile;

/// Picture width, pixels.
const WIDTH: i32 = 960;
/// Plot area height, pixels.
const PLOT_HEIGHT: i32 = 400;
/// Margins around the plot area, pixels.
const LEFT: i32 = 70;
const TOP: i32 = 44;
const RIGHT: i32 = 24;
/// Room for the x tick labels and the x label.
const BELOW: i32 = 44;

/// One configuration's curve: values at common times, with a band.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The line, one value per time.
    pub line: Vec<f64>,
    /// The band around it (low, high) per time, if any.
    pub band: Option<Vec<(f64, f64)>>,
    /// A second line drawn dashed, if any.
    pub dashed: Option<Vec<f64>>,
}

/// A chart of curves against common `times` (seconds), y from 0 to 1.
pub fn curves_chart(
    title: &str,
    y_label: &str,
    times: &[f64],
    curves: &[Curve],
    labels: &[String],
) -> Canvas {
    let height = TOP + PLOT_HEIGHT + BELOW + legend_height(labels.len());
    let mut c = Canvas::new(WIDTH as u32, height as u32);
    let t_max = times.last().copied().filter(|&t| t > 0.0).unwrap_or(1.0);
    let axes = Axes {
        left: LEFT,
        top: TOP,
        width: WIDTH - LEFT - RIGHT,
        height: PLOT_HEIGHT,
        x: (0.0, t_max),
        y: (0.0, 1.0),
    };
    axes.draw(&mut c, title, "simulated time (s)", y_label, true);
    for (k, curve) in curves.iter().enumerate() {
        if let Some(band) = &curve.band {
            shade(&mut c, &axes, times, band, colour(k));
        }
    }
    for (k, curve) in curves.iter().enumerate() {
        polyline(&mut c, &axes, times, &curve.line, colour(k), false);
        if let Some(d) = &curve.dashed {
            polyline(&mut c, &axes, times, d, colour(k), true);
        }
    }
    legend(&mut c, labels, LEFT, TOP + PLOT_HEIGHT + BELOW);
    c
}

fn polyline(c: &mut Canvas, axes: &Axes, times: &[f64], ys: &[f64], col: Colour, dashed: bool) {
    let points: Vec<(i32, i32)> = times
        .iter()
        .zip(ys)
        .filter(|(_, y)| y.is_finite())
        .map(|(&t, &y)| (axes.px(t), axes.py(y)))
        .collect();
    for w in points.windows(2) {
        if dashed {
            c.dashed(w[0], w[1], col, 4, 3);
        } else {
            c.line(w[0], w[1], col, 2);
        }
    }
}

/// Shade between the band's low and high, column by column.
fn shade(c: &mut Canvas, axes: &Axes, times: &[f64], band: &[(f64, f64)], col: Colour) {
    for w in 0..times.len().saturating_sub(1) {
        let (x0, x1) = (axes.px(times[w]), axes.px(times[w + 1]));
        for x in x0..x1.max(x0 + 1) {
            let f = if x1 > x0 {
                (x - x0) as f64 / (x1 - x0) as f64
            } else {
                0.0
            };
            let lo = band[w].0 + f * (band[w + 1].0 - band[w].0);
            let hi = band[w].1 + f * (band[w + 1].1 - band[w].1);
            for y in axes.py(hi.min(axes.y.1))..=axes.py(lo.max(axes.y.0)) {
                c.blend(x, y, col, 0.18);
            }
        }
    }
}

/// A box plot of one metric: per configuration, the box from the first to
/// the third quartile with the median, whiskers to the furthest values
/// within 1.5 interquartile ranges, the values beyond as circles (Tukey).
pub fn box_chart(title: &str, y_label: &str, values: &[Vec<f64>], labels: &[String]) -> Canvas {
    let height = TOP + PLOT_HEIGHT + BELOW + legend_height(labels.len());
    let mut c = Canvas::new(WIDTH as u32, height as u32);
    let all = values.iter().flatten().copied().filter(|v| v.is_finite());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = match (lo.is_finite(), hi > lo) {
        (false, _) => (0.0, 1.0),
        (true, true) => (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)),
        (true, false) => (lo - 0.5 - lo.abs() * 0.05, hi + 0.5 + hi.abs() * 0.05),
    };
    let n = values.len().max(1);
    let axes = Axes {
        left: LEFT,
        top: TOP,
        width: WIDTH - LEFT - RIGHT,
        height: PLOT_HEIGHT,
        x: (0.0, n as f64),
        y: (lo, hi),
    };
    axes.draw(&mut c, title, "configuration", y_label, false);
    for (k, v) in values.iter().enumerate() {
        let centre = axes.px(k as f64 + 0.5);
        c.text(
            &(k + 1).to_string(),
            (centre, TOP + PLOT_HEIGHT + 12),
            Anchor::Centre,
            BLACK,
        );
        let half = ((axes.px(1.0) - axes.px(0.0)) / 4).clamp(1, 40);
        one_box(&mut c, &axes, v, centre, half, colour(k));
    }
    legend(&mut c, labels, LEFT, TOP + PLOT_HEIGHT + BELOW);
    c
}

fn one_box(c: &mut Canvas, axes: &Axes, values: &[f64], centre: i32, half: i32, col: Colour) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return;
    }
    v.sort_by(f64::total_cmp);
    let (q1, med, q3) = (quantile(&v, 0.25), quantile(&v, 0.5), quantile(&v, 0.75));
    let fence = 1.5 * (q3 - q1);
    let low = v.iter().copied().find(|&x| x >= q1 - fence).unwrap_or(q1);
    let high = v
        .iter()
        .rev()
        .copied()
        .find(|&x| x <= q3 + fence)
        .unwrap_or(q3);
    let (top, bottom) = (axes.py(q3), axes.py(q1));
    c.rect(
        (centre - half, top),
        ((2 * half) as u32, (bottom - top).max(1) as u32),
        blend_white(col),
        true,
    );
    c.rect(
        (centre - half, top),
        ((2 * half) as u32, (bottom - top).max(1) as u32),
        col,
        false,
    );
    c.line(
        (centre - half, axes.py(med)),
        (centre + half, axes.py(med)),
        BLACK,
        2,
    );
    c.line((centre, top), (centre, axes.py(high)), col, 1);
    c.line((centre, bottom), (centre, axes.py(low)), col, 1);
    c.line(
        (centre - half / 2, axes.py(high)),
        (centre + half / 2, axes.py(high)),
        col,
        1,
    );
    c.line(
        (centre - half / 2, axes.py(low)),
        (centre + half / 2, axes.py(low)),
        col,
        1,
    );
    for &x in v.iter().filter(|&&x| x < low || x > high) {
        c.circle((centre, axes.py(x)), 5, col);
    }
}

fn blend_white(c: Colour) -> Colour {
    use embedded_graphics::pixelcolor::RgbColor;
    let mix = |v: u8| ((v as u16 + 3 * 255) / 4) as u8;
    Colour::new(mix(c.r()), mix(c.g()), mix(c.b()))
}
