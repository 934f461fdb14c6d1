use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

#[test]
fn ray_against_box_at_known_distance() {
    let boxes = [Shape::Rect {
        center: [3.0, 0.0],
        half_extents: [0.5, 1.0],
        yaw: 0.0,
    }];
    let caster = RayCaster::new(&boxes);
    let t = caster.cast_ray_brute([0.0, 0.0], [1.0, 0.0], 5.0).unwrap();
    assert!((t - 2.5).abs() < 1e-12, "{t}");
    // At 45° the ray enters through the near face at y = 2.5: misses the box (y extent ±1).
    let d = std::f64::consts::FRAC_1_SQRT_2;
    assert!(caster.cast_ray_brute([0.0, 0.0], [d, d], 5.0).is_none());
    assert!(caster
        .cast_ray_brute([0.0, 0.0], [-1.0, 0.0], 5.0)
        .is_none());
}

#[test]
fn ray_against_circle() {
    let c = Primitive::Circle {
        center: [2.0, 0.0],
        radius: 0.5,
    };
    assert!((c.ray_hit([0.0, 0.0], [1.0, 0.0]).unwrap() - 1.5).abs() < 1e-12);
    assert!(c.ray_hit([0.0, 0.0], [0.0, 1.0]).is_none());
}

#[test]
fn fan_matches_brute_force_in_a_cluttered_field() {
    // Seeded random boxes and circles; compare every beam with the brute-force caster.
    let mut shapes = Vec::new();
    let mut rng = ChaCha8Rng::seed_from_u64(12345);
    for i in 0..200 {
        let cx: f64 = rng.random_range(-10.0..10.0);
        let cy: f64 = rng.random_range(-10.0..10.0);
        if cx.abs() < 1.0 && cy.abs() < 1.0 {
            continue;
        }
        if i % 3 == 0 {
            shapes.push(Shape::Circle {
                center: [cx, cy],
                radius: rng.random_range(0.1..0.5),
            });
        } else {
            shapes.push(Shape::Rect {
                center: [cx, cy],
                half_extents: [rng.random_range(0.05..0.55), rng.random_range(0.05..0.55)],
                yaw: rng.random_range(0.0..6.0),
            });
        }
    }
    let caster = RayCaster::new(&shapes);
    for (k, yaw) in [0.0, 0.7, -2.0, 3.1].iter().enumerate() {
        let o = [0.1 * k as f64, -0.2 * k as f64];
        assert_fan_matches_brute_force(&caster, o, *yaw, &[], 5.0);
    }
}

/// Every beam of a fan of `range` metres cast from `o` at `yaw` equals
/// the nearest hit found by testing every primitive (static and
/// `dynamic`), exactly.
fn assert_fan_matches_brute_force(
    caster: &RayCaster,
    o: Vec2,
    yaw: f64,
    dynamic: &[Primitive],
    range: f64,
) {
    let fan = BeamFan::new(684, 240f64.to_radians(), range);
    let mut out = vec![0.0; fan.len()];
    caster.cast_fan(&fan, o, yaw, dynamic, &mut CastScratch::default(), &mut out);
    let (s, c) = libm::sincos(yaw);
    for (i, got) in out.iter().enumerate() {
        let d = fan.direction(i);
        let wd = [c * d[0] - s * d[1], s * d[0] + c * d[1]];
        let dyn_hit = dynamic.iter().filter_map(|p| p.ray_hit(o, wd));
        let want = caster
            .cast_ray_brute(o, wd, range)
            .into_iter()
            .chain(dyn_hit)
            .fold(range, f64::min);
        assert_eq!(*got, want, "from {o:?} at yaw {yaw}, beam {i}");
    }
}

/// Viewpoints in [`dense_field`], one of them outside its grid.
const DENSE_VIEWPOINTS: [Vec2; 5] = [
    [0.0, 0.0],
    [7.3, -2.1],
    [-14.9, 14.9],
    [17.0, 3.0],
    [0.31, 0.07],
];

/// 3000 seeded shapes in 30 m × 30 m, none within 0.5 m of a viewpoint
/// (a sensor is never inside an obstacle).
fn dense_field() -> Vec<Shape> {
    let mut rng = ChaCha8Rng::seed_from_u64(987654321);
    let mut shapes = Vec::new();
    for i in 0..3000 {
        let c = [rng.random_range(-15.0..15.0), rng.random_range(-15.0..15.0)];
        if DENSE_VIEWPOINTS
            .iter()
            .any(|v| libm::hypot(v[0] - c[0], v[1] - c[1]) < 0.5)
        {
            continue;
        }
        shapes.push(if i % 4 == 0 {
            Shape::Circle {
                center: c,
                radius: rng.random_range(0.05..0.25),
            }
        } else {
            Shape::Rect {
                center: c,
                half_extents: [rng.random_range(0.05..0.35), rng.random_range(0.02..0.32)],
                yaw: rng.random_range(0.0..6.3),
            }
        });
    }
    shapes
}

#[test]
fn dense_field_with_occlusion_culling_matches_brute_force() {
    // Most of what is in range is hidden, so this exercises the culling,
    // with a robot as a dynamic primitive.
    let caster = RayCaster::new(&dense_field());
    let mut dynamic = Vec::new();
    Primitive::push_shape(
        &Shape::Rect {
            center: [0.3, -0.9],
            half_extents: [0.208, 0.285],
            yaw: 0.4,
        },
        &mut dynamic,
    );
    for o in DENSE_VIEWPOINTS {
        for yaw in [0.0, 1.3, -2.9] {
            assert_fan_matches_brute_force(&caster, o, yaw, &dynamic, 5.0);
        }
    }
}

#[test]
fn long_ranges_and_far_viewpoints_match_brute_force() {
    // The loader allows ranges up to 1000 m; the ring walk must stop at
    // the grid's edge, and reach the grid from far outside it.
    let caster = RayCaster::new(&dense_field());
    for o in [[0.0, 0.0], [7.3, -2.1], [400.0, -300.0], [-20.0, 0.2]] {
        for yaw in [0.0, 2.2] {
            assert_fan_matches_brute_force(&caster, o, yaw, &[], 1000.0);
        }
    }
}

#[test]
fn dense_field_agrees_with_parry_bvh() {
    // An oracle that shares no geometry code with the caster: parry's
    // cuboids and balls in its own BVH. Only rounding may differ.
    let shapes = dense_field();
    let caster = RayCaster::new(&shapes);
    let parry = crate::world::reference::ParryCaster::new(&shapes);
    let fan = BeamFan::new(684, 240f64.to_radians(), 5.0);
    let (mut ours, mut theirs) = (vec![0.0; fan.len()], vec![0.0; fan.len()]);
    let mut hits = 0;
    for o in DENSE_VIEWPOINTS {
        for yaw in [0.0, 1.3, -2.9] {
            caster.cast_fan(&fan, o, yaw, &[], &mut CastScratch::default(), &mut ours);
            parry.cast_fan(&fan, o, yaw, &mut theirs);
            for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
                assert!(
                    (a - b).abs() < 1e-9,
                    "from {o:?} at yaw {yaw}, beam {i}: {a} vs {b}"
                );
                hits += usize::from(*a < 5.0);
            }
        }
    }
    // The comparison means something only if most beams hit (two
    // viewpoints are at the field's edge or outside it).
    assert!(hits > 15 * 684 / 2, "{hits}");
}

#[test]
fn fan_layout_matches_the_fast_hokuyo() {
    let fan = BeamFan::new(684, 240f64.to_radians(), 5.0);
    assert_eq!(fan.len(), 684);
    let angle = |i: usize| {
        let d = fan.direction(i);
        libm::atan2(d[1], d[0])
    };
    // Beam 0 at −120° from −y (world angle 150°), beams 341 and 342 along −y, beam 683 at +120°.
    assert!((wrap_to_pi(angle(0) - 150f64.to_radians())).abs() < 1e-12);
    assert!((angle(341) + PI / 2.0).abs() < 1e-12);
    assert!((angle(342) + PI / 2.0).abs() < 1e-12);
    assert!((angle(683) - 30f64.to_radians()).abs() < 1e-12);
    // Counter-clockwise sweep throughout.
    for i in 1..684 {
        assert!(wrap_to_pi(angle(i) - angle(i - 1)) >= 0.0, "beam {i}");
    }
}
