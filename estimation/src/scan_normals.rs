//! Local surface normals of a laser scan: each hit's normal is that of the
//! line through it and its neighbours along the scan, so that scan
//! matching associates a hit only with a map line of about its direction
//! (the normal-compatibility test of point-to-plane ICP; Pomerleau, Colas
//! & Siegwart, "A review of point cloud registration algorithms for mobile
//! robotics", 2015). Without it the hits on a wall's end face, in the
//! same cell as the wall's side, were matched to the side's line and
//! pulled the pose along the wall by up to the wall's thickness
//! (measured: 6 cm on `trs_house` without slip, passing a wall's end).

use crate::ndt::line_normal;

/// Neighbours on either side of a hit, along the scan, that its line uses.
const SPAN: usize = 3;

/// The normal (either sign) of each of `points` (ordered along the scan,
/// metres), from the neighbours within `radius` metres of it along the
/// scan; `None` where fewer than 3 points are that close or they do not
/// lie along a line.
pub fn local_normals(points: &[[f64; 2]], radius: f64) -> Vec<Option<[f64; 2]>> {
    (0..points.len())
        .map(|i| normal_at(points, i, radius))
        .collect()
}

fn normal_at(points: &[[f64; 2]], i: usize, radius: f64) -> Option<[f64; 2]> {
    let p = points[i];
    let window = &points[i.saturating_sub(SPAN)..(i + SPAN + 1).min(points.len())];
    // Sums of the offsets from `p`, one pass.
    let (mut n, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for q in window {
        let d = [q[0] - p[0], q[1] - p[1]];
        if d[0] * d[0] + d[1] * d[1] <= radius * radius {
            n += 1.0;
            sx += d[0];
            sy += d[1];
            sxx += d[0] * d[0];
            sxy += d[0] * d[1];
            syy += d[1] * d[1];
        }
    }
    if n < 3.0 {
        return None;
    }
    let m = [sx / n, sy / n];
    let (sxx, sxy, syy) = (
        sxx - n * m[0] * m[0],
        sxy - n * m[0] * m[1],
        syy - n * m[1] * m[1],
    );
    line_normal(sxx / n, sxy / n, syy / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_corner_gives_each_wall_its_normal_and_its_apex_none() {
        // Along y = 1 towards x = 1, then down x = 1: a corner at (1, 1).
        let mut points: Vec<[f64; 2]> = (0..10).map(|i| [0.55 + 0.05 * i as f64, 1.0]).collect();
        points.extend((1..10).map(|i| [1.0, 1.0 - 0.05 * i as f64]));
        let normals = local_normals(&points, 0.2);
        let across = |n: Option<[f64; 2]>, axis: usize| n.is_some_and(|n| n[axis].abs() > 0.999);
        assert!(across(normals[2], 1), "{:?}", normals[2]);
        assert!(across(normals[15], 0), "{:?}", normals[15]);
        assert!(normals[9].is_none(), "the apex: {:?}", normals[9]);
        // A lone hit, its neighbours beyond the radius, has no normal.
        let sparse = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert!(local_normals(&sparse, 0.2).iter().all(Option::is_none));
    }
}
