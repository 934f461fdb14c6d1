//! Landmark extraction from a laser scan: cylinders (the round baskets and
//! tables of the TRS house) as clusters of points fit by a circle.
//!
//! A cluster is a run of consecutive hits with gaps below
//! [`CylinderConfig::max_gap`]. It is a cylinder if it has enough points,
//! stands in front of what lies on either side of it (a jump back to a
//! farther surface or to no hit, which rejects wall corners), and a circle
//! fits it (Kåsa's algebraic fit, refined by Gauss–Newton on the geometric
//! residuals, with the radius free or fixed) with a radius in range, a
//! small RMS residual, its centre behind the points, clearly better
//! than a straight line (a wall seen through noise fits a small circle as
//! well as a line; a cylinder does not fit a line), and better than two
//! straight lines meeting in a corner (a box corner or a wall's end fits
//! a circle of a few centimetres' residual, two lines exactly). The last
//! compares the residual variances per degree of freedom, `SSR/(n − 3)`
//! for the circle and `SSR/(n − 4)` for the two lines, so that the extra
//! parameter of the corner model does not reject noisy cylinders.

use crate::ekf::RangeBearing;
use nalgebra::{Matrix3, Vector3};

/// Settings of the extractor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderConfig {
    /// Largest gap between neighbouring points of one cluster, metres.
    pub max_gap: f64,
    /// Fewest points in a cluster.
    pub min_points: usize,
    /// The radius if known (metres); `None` estimates it.
    pub radius: Option<f64>,
    /// Accepted radii when estimated, metres.
    pub radius_range: (f64, f64),
    /// Largest RMS distance of the points from the circle, metres.
    pub max_rms: f64,
}

impl Default for CylinderConfig {
    /// Cylinders of 0.1–0.6 m radius (the TRS baskets and tables are 0.4 m).
    fn default() -> CylinderConfig {
        CylinderConfig {
            max_gap: 0.1,
            min_points: 6,
            radius: None,
            radius_range: (0.1, 0.6),
            max_rms: 0.03,
        }
    }
}

/// A cylinder found in a scan (robot frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Centre in the `youBot_center` frame, metres.
    pub centre: [f64; 2],
    /// Radius, metres.
    pub radius: f64,
    /// RMS distance of its points from the circle, metres.
    pub rms: f64,
    /// Number of points.
    pub points: usize,
}

impl Cylinder {
    /// Range and bearing of the centre from `youBot_center`.
    pub fn observation(&self) -> RangeBearing {
        RangeBearing {
            range: libm::hypot(self.centre[0], self.centre[1]),
            bearing: libm::atan2(self.centre[1], self.centre[0]),
        }
    }
}

fn gap(a: [f64; 2], b: [f64; 2]) -> f64 {
    libm::hypot(a[0] - b[0], a[1] - b[1])
}

/// Index ranges of the clusters of consecutive hits.
fn clusters(points: &[[f64; 2]], hits: &[bool], max_gap: f64) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for i in 0..points.len().min(hits.len()) {
        let allowed = max_gap + 0.03 * libm::hypot(points[i][0], points[i][1]);
        let joins = start.is_some() && hits[i] && gap(points[i - 1], points[i]) <= allowed;
        if !joins {
            if let Some(s) = start.take() {
                out.push((s, i));
            }
            if hits[i] {
                start = Some(i);
            }
        }
    }
    if let Some(s) = start {
        out.push((s, points.len().min(hits.len())));
    }
    out
}

/// True if the neighbours outside `[s, e)` are no hits or farther away.
fn stands_out(points: &[[f64; 2]], hits: &[bool], s: usize, e: usize) -> bool {
    let range = |p: [f64; 2]| libm::hypot(p[0], p[1]);
    let before = s == 0 || !hits[s - 1] || range(points[s - 1]) > range(points[s]) + 0.1;
    let after = e >= points.len() || !hits[e] || range(points[e]) > range(points[e - 1]) + 0.1;
    before && after
}

/// Kåsa's fit: the circle minimising Σ(|p − c|² − r²)².
fn kasa(pts: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for p in pts {
        let row = Vector3::new(p[0], p[1], 1.0);
        let rhs = -(p[0] * p[0] + p[1] * p[1]);
        a += row * row.transpose();
        b += row * rhs;
    }
    let s = a.lu().solve(&b)?;
    let c = [-s[0] / 2.0, -s[1] / 2.0];
    let r2 = c[0] * c[0] + c[1] * c[1] - s[2];
    (r2 > 0.0).then(|| (c, libm::sqrt(r2)))
}

/// RMS distance of the points from their best straight line (the square
/// root of the scatter matrix's smallest eigenvalue per point).
fn line_rms(pts: &[[f64; 2]]) -> f64 {
    libm::sqrt(line_ssr(pts) / pts.len() as f64)
}

/// Least residual sum of squares of the points split, in scan order, into
/// two runs of at least two points each fit by a straight line each
/// (infinite if there are fewer than four points).
fn two_lines_ssr(pts: &[[f64; 2]]) -> f64 {
    (2..pts.len().saturating_sub(1))
        .map(|k| line_ssr(&pts[..k]) + line_ssr(&pts[k..]))
        .fold(f64::INFINITY, f64::min)
}

/// Sum of squared distances of the points from their best straight line
/// (the scatter matrix's smallest eigenvalue).
fn line_ssr(pts: &[[f64; 2]]) -> f64 {
    let n = pts.len() as f64;
    let m = pts
        .iter()
        .fold([0.0, 0.0], |m, p| [m[0] + p[0] / n, m[1] + p[1] / n]);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dx, dy) = (p[0] - m[0], p[1] - m[1]);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let half_trace = 0.5 * (sxx + syy);
    let det = sxx * syy - sxy * sxy;
    let smallest = half_trace - libm::sqrt((half_trace * half_trace - det).max(0.0));
    smallest.max(0.0)
}

/// Gauss–Newton on the geometric residuals |p − c| − r; with `fixed` the
/// radius stays at that value.
fn refine(pts: &[[f64; 2]], mut c: [f64; 2], mut r: f64, fixed: Option<f64>) -> ([f64; 2], f64) {
    if let Some(f) = fixed {
        r = f;
    }
    for _ in 0..10 {
        let mut a = Matrix3::zeros();
        let mut g = Vector3::zeros();
        for p in pts {
            let d = gap(*p, c).max(1e-9);
            let res = d - r;
            let j = Vector3::new(
                -(p[0] - c[0]) / d,
                -(p[1] - c[1]) / d,
                if fixed.is_some() { 0.0 } else { -1.0 },
            );
            a += j * j.transpose();
            g += j * res;
        }
        if fixed.is_some() {
            a[(2, 2)] = 1.0;
        }
        let Some(step) = a.lu().solve(&(-g)) else {
            break;
        };
        c = [c[0] + step[0], c[1] + step[1]];
        r += step[2];
        if step.norm() < 1e-7 {
            break;
        }
    }
    (c, r)
}

/// The cylinders in one scan: `points` in the `youBot_center` frame in scan
/// order, `hits` true where the ray hit something.
pub fn extract(points: &[[f64; 2]], hits: &[bool], config: &CylinderConfig) -> Vec<Cylinder> {
    let mut out = Vec::new();
    for (s, e) in clusters(points, hits, config.max_gap) {
        let pts = &points[s..e];
        if pts.len() < config.min_points || !stands_out(points, hits, s, e) {
            continue;
        }
        let Some((c0, r0)) = kasa(pts) else { continue };
        let (c, r) = refine(pts, c0, r0, config.radius);
        let rms = libm::sqrt(
            pts.iter()
                .map(|p| (gap(*p, c) - r) * (gap(*p, c) - r))
                .sum::<f64>()
                / pts.len() as f64,
        );
        let mean = pts
            .iter()
            .fold([0.0, 0.0], |m, p| [m[0] + p[0], m[1] + p[1]]);
        let mean = [mean[0] / pts.len() as f64, mean[1] / pts.len() as f64];
        let behind = libm::hypot(c[0], c[1]) > libm::hypot(mean[0], mean[1]);
        let radius_ok =
            config.radius.is_some() || (config.radius_range.0..=config.radius_range.1).contains(&r);
        let curved = line_rms(pts) > 3.0 * rms.max(0.003);
        let n = pts.len() as f64;
        let round = || rms * rms * n / (n - 3.0) < two_lines_ssr(pts) / (n - 4.0);
        if behind && radius_ok && curved && rms <= config.max_rms && r.is_finite() && round() {
            out.push(Cylinder {
                centre: c,
                radius: r,
                rms,
                points: pts.len(),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::{to_world, Pose};
    use crate::synthetic::World;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn world() -> World {
        let mut w = World::room(-4.0, -4.0, 4.0, 4.0);
        w.cylinders = vec![([1.5, -1.0], 0.4), ([-1.0, -2.5], 0.4), ([2.5, 2.5], 0.25)];
        w
    }

    #[test]
    fn finds_the_cylinders_in_view_and_not_the_walls() {
        let w = world();
        let pose: Pose = [0.0, 0.5, std::f64::consts::FRAC_PI_2];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let scan = w.scan(pose, Some(&mut rng));
        let found = extract(&scan.points, &scan.hits, &CylinderConfig::default());
        assert!(found.len() >= 2, "{found:?}");
        for f in &found {
            let c = to_world(pose, f.centre);
            let (truth, r) = w
                .cylinders
                .iter()
                .copied()
                .min_by(|a, b| {
                    let da = libm::hypot(a.0[0] - c[0], a.0[1] - c[1]);
                    let db = libm::hypot(b.0[0] - c[0], b.0[1] - c[1]);
                    da.total_cmp(&db)
                })
                .unwrap();
            let err = libm::hypot(truth[0] - c[0], truth[1] - c[1]);
            assert!(err < 0.05, "centre off by {err} m: {f:?}");
            assert!((f.radius - r).abs() < 0.05, "{f:?}");
        }
    }

    #[test]
    fn a_known_radius_is_kept_and_the_centre_is_exact_without_noise() {
        let mut w = World::room(-4.0, -4.0, 4.0, 4.0);
        w.cylinders = vec![([0.0, -2.0], 0.4)];
        let scan = w.scan([0.0, 0.0, 0.0], None);
        let cfg = CylinderConfig {
            radius: Some(0.4),
            ..Default::default()
        };
        let found = extract(&scan.points, &scan.hits, &cfg);
        assert_eq!(found.len(), 1, "{found:?}");
        let z = found[0].observation();
        assert!(
            (z.range - 2.0).abs() < 1e-6 && (z.bearing + std::f64::consts::FRAC_PI_2).abs() < 1e-6,
            "{z:?}"
        );
    }

    /// The outline of a `w` × `h` box centred at `c`, turned by `yaw`.
    fn outline(c: [f64; 2], w: f64, h: f64, yaw: f64) -> Vec<([f64; 2], [f64; 2])> {
        let (s, co) = libm::sincos(yaw);
        let corner = |x: f64, y: f64| [c[0] + co * x - s * y, c[1] + s * x + co * y];
        let (a, b) = (w / 2.0, h / 2.0);
        let k = [corner(-a, -b), corner(a, -b), corner(a, b), corner(-a, b)];
        (0..4).map(|i| (k[i], k[(i + 1) % 4])).collect()
    }

    #[test]
    fn box_corners_and_wall_ends_are_not_cylinders() {
        // The thesis room: boxes, a door in a 0.1 m thick wall and three
        // baskets, seen from a grid of poses at many headings, with and
        // without range noise.
        let mut w = World::room(-6.0, -5.0, 6.0, 5.0);
        w.walls.extend(outline([-3.8, -2.2], 1.0, 0.6, 0.4));
        w.walls.extend(outline([-0.8, 3.0], 0.8, 0.8, 0.0));
        w.walls.extend(outline([3.5, -2.5], 1.2, 0.5, -0.3));
        w.walls.extend(outline([1.0, -2.9], 0.1, 4.2, 0.0));
        w.walls.extend(outline([1.0, 2.9], 0.1, 4.2, 0.0));
        w.cylinders = vec![([-4.2, 2.8], 0.3), ([-1.5, -3.0], 0.3), ([3.0, 2.0], 0.3)];
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (mut false_ones, mut baskets, mut near) = (Vec::new(), 0, 0);
        for i in 0..22 {
            for j in 0..18 {
                let p = [-5.5 + 0.5 * i as f64, -4.5 + 0.5 * j as f64];
                let clear =
                    |b: &([f64; 2], [f64; 2])| simx_geometry::segment_distance(p, b.0, b.1) > 0.35;
                let dist = |c: [f64; 2]| libm::hypot(c[0] - p[0], c[1] - p[1]);
                if !w.walls.iter().all(clear) || w.cylinders.iter().any(|c| dist(c.0) < 0.7) {
                    continue;
                }
                let pose = [p[0], p[1], (i * 7 + j * 3) as f64 * 0.7];
                let noise = ((i + j) % 2 == 0).then_some(&mut rng);
                let scan = w.scan(pose, noise);
                near += w.cylinders.iter().filter(|c| dist(c.0) < 3.0).count();
                for f in extract(&scan.points, &scan.hits, &CylinderConfig::default()) {
                    let c = to_world(pose, f.centre);
                    match w
                        .cylinders
                        .iter()
                        .any(|b| libm::hypot(b.0[0] - c[0], b.0[1] - c[1]) < 0.05)
                    {
                        true => baskets += 1,
                        false => false_ones.push((pose, c, f.radius, f.rms, f.points)),
                    }
                }
            }
        }
        assert!(
            false_ones.is_empty(),
            "{} false cylinders: {:?}",
            false_ones.len(),
            &false_ones[..false_ones.len().min(8)]
        );
        // The baskets within 3 m: found 205 times of 222 (the 240° fan
        // misses some, a box hides some), with the corner test as without.
        assert!(
            10 * baskets > 8 * near,
            "{baskets} baskets found of {near} within 3 m"
        );
    }

    #[test]
    fn an_empty_room_has_no_cylinders() {
        let w = World::room(-3.0, -2.0, 3.0, 2.0);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for yaw in [0.0, 0.7, 2.0, -2.5] {
            let scan = w.scan([0.5, 0.3, yaw], Some(&mut rng));
            let found = extract(&scan.points, &scan.hits, &CylinderConfig::default());
            assert!(found.is_empty(), "{yaw}: {found:?}");
        }
    }
}
