//! The merged plots, as PNG: coverage against time per configuration (as
//! Explore-Bench draws them: the mean with a band of ± one standard
//! deviation) and a box plot per metric.
//!
//! The coverage curve needs the explorer's coverage over time. When the
//! summaries have a `coverage_curve` (pairs of simulated seconds and
//! coverage) it is drawn; when they do not (`simx-explore` does not write
//! one yet), the chart shows what the summaries have instead: the share of
//! a configuration's runs that have reached 90 % (solid) and 99 % (dashed)
//! coverage by each time, from `t90_s` and `t99_s`.

pub mod axes;
pub mod canvas;
pub mod charts;

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::merge::{Collected, Configuration};
use crate::spec::Sweep;
use charts::{box_chart, curves_chart, Curve};

/// Points along the time axis of the coverage chart.
const SAMPLES: usize = 201;

/// Write `coverage.png` and one `box-<metric>.png` per metric into `dir`;
/// return the files written.
pub fn write_plots(
    sweep: &Sweep,
    collected: &Collected,
    groups: &[Configuration],
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
    let mut written = Vec::new();
    let path = dir.join("coverage.png");
    coverage_chart(collected, groups, &labels).write_png(&path)?;
    written.push(path);
    for metric in &sweep.report.metrics {
        let values: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| {
                g.runs
                    .iter()
                    .filter_map(|r| collected.metric(&r.id, metric))
                    .collect()
            })
            .collect();
        let title = format!("{metric} per configuration");
        let path = dir.join(format!("box-{}.png", file_safe(metric)));
        box_chart(&title, metric, &values, &labels).write_png(&path)?;
        written.push(path);
    }
    Ok(written)
}

fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A run's coverage curve from its summary, if it has one.
fn run_curve(collected: &Collected, id: &str) -> Option<Vec<(f64, f64)>> {
    let curve = collected
        .ok
        .get(id)?
        .summary
        .as_ref()?
        .get("coverage_curve")?
        .as_array()?;
    let points: Vec<(f64, f64)> = curve
        .iter()
        .filter_map(|p| Some((p.get(0)?.as_f64()?, p.get(1)?.as_f64()?)))
        .collect();
    (!points.is_empty()).then_some(points)
}

/// A curve's value at `t`: linear between points, flat beyond the ends.
pub fn value_at(curve: &[(f64, f64)], t: f64) -> f64 {
    let after = curve.partition_point(|p| p.0 <= t);
    match after {
        0 => curve[0].1,
        n if n == curve.len() => curve[n - 1].1,
        n => {
            let (a, b) = (curve[n - 1], curve[n]);
            a.1 + (t - a.0) / (b.0 - a.0) * (b.1 - a.1)
        }
    }
}

fn coverage_chart(
    collected: &Collected,
    groups: &[Configuration],
    labels: &[String],
) -> canvas::Canvas {
    let t_max = collected
        .ok
        .keys()
        .filter_map(|id| collected.metric(id, "sim_time_s"))
        .fold(0.0, f64::max);
    let t_max = if t_max > 0.0 { t_max } else { 1.0 };
    let times: Vec<f64> = (0..SAMPLES)
        .map(|k| t_max * k as f64 / (SAMPLES - 1) as f64)
        .collect();
    let has_curves = collected
        .ok
        .keys()
        .any(|id| run_curve(collected, id).is_some());
    let curves: Vec<Curve> = groups
        .iter()
        .map(|g| {
            if has_curves {
                mean_curve(collected, g, &times)
            } else {
                reached_curve(collected, g, &times)
            }
        })
        .collect();
    let (title, y_label) = if has_curves {
        ("coverage against time (mean, band: +/- 1 sd)", "coverage")
    } else {
        (
            "runs at 90 % (solid) and 99 % (dashed) coverage by each time (summaries have no coverage_curve)",
            "share of runs",
        )
    };
    curves_chart(title, y_label, &times, &curves, labels)
}

fn mean_curve(collected: &Collected, g: &Configuration, times: &[f64]) -> Curve {
    let runs: Vec<Vec<(f64, f64)>> = g
        .runs
        .iter()
        .filter_map(|r| run_curve(collected, &r.id))
        .collect();
    let mut line = Vec::with_capacity(times.len());
    let mut band = Vec::with_capacity(times.len());
    for &t in times {
        let values: Vec<f64> = runs.iter().map(|c| value_at(c, t)).collect();
        match crate::stats::Stats::of(&values) {
            Some(s) => {
                let sd = s.sd.unwrap_or(0.0);
                line.push(s.mean);
                band.push(((s.mean - sd).max(0.0), (s.mean + sd).min(1.0)));
            }
            None => {
                line.push(f64::NAN);
                band.push((f64::NAN, f64::NAN));
            }
        }
    }
    Curve {
        line,
        band: Some(band),
        dashed: None,
    }
}

fn reached_curve(collected: &Collected, g: &Configuration, times: &[f64]) -> Curve {
    let finished: Vec<&str> = g
        .runs
        .iter()
        .filter(|r| collected.ok.contains_key(&r.id))
        .map(|r| r.id.as_str())
        .collect();
    let share = |metric: &str| -> Vec<f64> {
        let reached: Vec<f64> = finished
            .iter()
            .filter_map(|id| collected.metric(id, metric))
            .collect();
        times
            .iter()
            .map(|&t| {
                let n = reached.iter().filter(|&&r| r <= t).count();
                if finished.is_empty() {
                    f64::NAN
                } else {
                    n as f64 / finished.len() as f64
                }
            })
            .collect()
    };
    Curve {
        line: share("t90_s"),
        band: None,
        dashed: Some(share("t99_s")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_interpolate_and_hold_their_ends() {
        let c = [(1.0, 0.2), (3.0, 0.6), (5.0, 0.7)];
        assert_eq!(value_at(&c, 0.0), 0.2);
        assert!((value_at(&c, 2.0) - 0.4).abs() < 1e-12);
        assert_eq!(value_at(&c, 3.0), 0.6);
        assert_eq!(value_at(&c, 9.0), 0.7);
    }
}
