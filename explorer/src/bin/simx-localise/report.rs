//! What `simx-localise` prints: a table, or one JSON line per start and a
//! summary line.

use serde_json::{json, Value};

use crate::trial::Outcome;

/// The run's identity, repeated on every line.
#[derive(Debug, Clone, Copy)]
pub struct RunId<'a> {
    /// Scene name.
    pub scene: &'a str,
    /// `--seed`.
    pub seed: u64,
}

/// One start as a JSON object.
pub fn start_line(id: RunId<'_>, k: usize, o: &Outcome) -> Value {
    json!({
        "scene": id.scene,
        "seed": id.seed,
        "start": k,
        "start_pose": [o.start.x, o.start.y, o.start.yaw],
        "converged": o.t_converge_s.is_some(),
        "t_converge_s": o.t_converge_s,
        "final_error_m": o.error_m,
        "final_error_deg": o.error_deg,
        "estimate": o.estimate,
        "spread_m": o.spread_m,
        "sim_time_s": o.sim_time_s,
        "collisions": o.collisions,
        "wall_time_s": o.wall_time_s,
    })
}

/// The median of `values` (the mean of the middle two for an even count),
/// `None` if empty.
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some(0.5 * (v[n / 2 - 1] + v[n / 2])),
    }
}

/// The summary as a JSON object.
pub fn summary_line(id: RunId<'_>, outcomes: &[Outcome], wall_time_s: f64) -> Value {
    let converged: Vec<f64> = outcomes.iter().filter_map(|o| o.t_converge_s).collect();
    let errors: Vec<f64> = outcomes.iter().map(|o| o.error_m).collect();
    let headings: Vec<f64> = outcomes.iter().map(|o| o.error_deg.abs()).collect();
    let walls: Vec<f64> = outcomes.iter().map(|o| o.wall_time_s).collect();
    json!({
        "summary": true,
        "scene": id.scene,
        "seed": id.seed,
        "starts": outcomes.len(),
        "converged": converged.len(),
        "median_t_converge_s": median(&converged),
        "max_t_converge_s": converged.iter().copied().reduce(f64::max),
        "median_final_error_m": median(&errors),
        "median_final_error_deg": median(&headings),
        "median_wall_time_s": median(&walls),
        "max_wall_time_s": walls.iter().copied().reduce(f64::max),
        "collisions": outcomes.iter().map(|o| o.collisions).sum::<u32>(),
        "wall_time_s": wall_time_s,
    })
}

/// The human table: a row per start and a closing sentence.
pub fn table(id: RunId<'_>, outcomes: &[Outcome], wall_time_s: f64) -> String {
    let mut out = format!(
        "{:>5}  {:>24}  {:>9}  {:>8}  {:>8}  {:>8}  {:>6}\n",
        "start", "true start (x, y, yaw°)", "converged", "error m", "error °", "spread m", "wall s"
    );
    for (k, o) in outcomes.iter().enumerate() {
        let t = o
            .t_converge_s
            .map_or_else(|| "no".to_string(), |t| format!("{t:.2} s"));
        out += &format!(
            "{k:>5}  {:>7.2} {:>7.2} {:>8.1}  {t:>9}  {:>8.3}  {:>8.2}  {:>8.3}  {:>6.2}\n",
            o.start.x,
            o.start.y,
            o.start.yaw.to_degrees(),
            o.error_m,
            o.error_deg,
            o.spread_m,
            o.wall_time_s
        );
    }
    let s = summary_line(id, outcomes, wall_time_s);
    let median_t = s["median_t_converge_s"]
        .as_f64()
        .map_or_else(|| "-".to_string(), |t| format!("{t:.2} s"));
    out += &format!(
        "{}: {} of {} starts converged (median time {median_t}), {} collisions, in {wall_time_s:.1} s\n",
        id.scene,
        s["converged"],
        outcomes.len(),
        s["collisions"]
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use simx_scenes::Pose2;

    fn outcome(t: Option<f64>, e: f64) -> Outcome {
        Outcome {
            start: Pose2 {
                x: 1.0,
                y: 2.0,
                yaw: 0.5,
            },
            t_converge_s: t,
            estimate: [1.0, 2.0, 0.5],
            error_m: e,
            error_deg: -1.0,
            spread_m: 0.05,
            sim_time_s: 30.0,
            collisions: 1,
            wall_time_s: 0.5,
        }
    }

    #[test]
    fn medians_and_the_summary_count_only_converged_times() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        let runs = [
            outcome(Some(4.0), 0.02),
            outcome(None, 2.0),
            outcome(Some(6.0), 0.04),
        ];
        let id = RunId {
            scene: "s",
            seed: 7,
        };
        let s = summary_line(id, &runs, 1.5);
        assert_eq!(s["converged"], 2);
        assert_eq!(s["starts"], 3);
        assert_eq!(s["median_t_converge_s"], 5.0);
        assert_eq!(s["median_final_error_m"], 0.04);
        assert_eq!(s["collisions"], 3);
        let line = start_line(id, 1, &runs[1]);
        assert_eq!(line["converged"], false);
        assert!(line["t_converge_s"].is_null());
        assert!(table(id, &runs, 1.5).contains("2 of 3 starts converged"));
    }
}
