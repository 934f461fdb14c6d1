//! `world` and `scan`: the world's step and the laser's scan, timed in
//! process (no server), with a BVH yardstick and an oracle floor.

use std::sync::Arc;
use std::time::Instant;

use anyhow::bail;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;
use simx_geometry::Rotation;
use simx_scenes::{Bounds, Obstacle, ObstacleKind, Scene, Shape};
use simx_server::world::raycast::{BeamFan, Primitive};
use simx_server::world::reference::ParryCaster;
use simx_server::world::{Scan, World, HOKUYO_SIGNAL};

use crate::args::{ScanArgs, WorldArgs};
use crate::{arc_targets, median_us};

/// `simx-bench world`.
pub fn world_bench(a: &WorldArgs) -> anyhow::Result<serde_json::Value> {
    let steps = a.steps;
    let base = simx_scenes::load(&a.scene.scene)?;
    let scene = Arc::new(base.with_robots(a.robots, a.seed.seed)?);
    let mut world = World::new(scene.clone(), a.seed.seed);
    world.signals.set_int(HOKUYO_SIGNAL, 2);
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed.seed);
    for r in &scene.robots {
        let suffix = r.name_suffix();
        let targets = arc_targets(&mut rng);
        for (w, t) in ["fl", "rl", "rr", "fr"].iter().zip(targets) {
            let joint = world.handle_of(&format!("rollingJoint_{w}{suffix}"))?;
            world.set_joint_target_velocity(joint, t)?;
        }
    }
    let t0 = Instant::now();
    for _ in 0..steps {
        world.step();
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let steps_per_s = steps as f64 / elapsed;
    let samples: Vec<f64> = (0..a.scans)
        .map(|k| {
            let t = Instant::now();
            world.scan_robot(k % scene.robots.len());
            t.elapsed().as_secs_f64()
        })
        .collect();
    let scan_us = median_us(samples);
    let collisions: u64 = world.robots().iter().map(|r| r.collisions).sum();
    eprintln!(
        "world {}: {} robots, {steps} steps in {elapsed:.3} s = {steps_per_s:.0} steps/s ({:.1}x real time), scan median {scan_us:.2} us, {collisions} contacts",
        scene.name,
        scene.robots.len(),
        steps_per_s * scene.time_step,
    );
    Ok(json!({
        "bench": "world",
        "scene": scene.name,
        "robots": scene.robots.len(),
        "steps": steps,
        "steps_per_s": steps_per_s,
        "real_time_factor": steps_per_s * scene.time_step,
        "scan_us_median": scan_us,
    }))
}

/// `n` seeded random boxes and cylinders in a `side` × `side` field
/// (metres), with 16 robots placed in free space as viewpoints.
fn obstacle_field(n: usize, side: f64, seed: u64) -> anyhow::Result<Scene> {
    if !(side.is_finite() && side >= 4.0) {
        bail!("the field must be at least 4 m, not {side}");
    }
    let mut scene = simx_scenes::builtin("empty_room")?;
    scene.name = format!("field_{n}");
    let h = side / 2.0;
    scene.bounds = Bounds::new([-h, -h], [h, h]);
    scene.obstacles.clear();
    scene.robots.clear();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut unit = move || rng.random::<f64>();
    for k in 0..n {
        let center = [unit() * side - h, unit() * side - h];
        let shape = if k % 4 == 3 {
            Shape::Circle {
                center,
                radius: 0.1 + 0.3 * unit(),
            }
        } else {
            Shape::Rect {
                center,
                half_extents: [0.1 + 0.4 * unit(), 0.1 + 0.4 * unit()],
                yaw: unit() * std::f64::consts::PI,
            }
        };
        scene.obstacles.push(Obstacle {
            name: format!("Obstacle{k}"),
            kind: if k % 4 == 3 {
                ObstacleKind::Cylinder
            } else {
                ObstacleKind::Box
            },
            shapes: vec![shape],
        });
    }
    Ok(scene.with_robots(16, seed)?)
}

/// `simx-bench scan`.
pub fn scan_bench(a: &ScanArgs) -> anyhow::Result<serde_json::Value> {
    let scene = Arc::new(obstacle_field(a.obstacles, a.field, a.seed.seed)?);
    let mut world = World::new(scene.clone(), a.seed.seed);
    let robots = scene.robots.len();
    for k in 0..robots * 4 {
        world.scan_robot(k % robots); // warm the caches and scratch buffers
    }
    let samples: Vec<f64> = (0..a.scans)
        .map(|k| {
            let t = Instant::now();
            world.scan_robot(k % robots);
            t.elapsed().as_secs_f64()
        })
        .collect();
    let scan_us = median_us(samples);
    let fan = world.beam_fan();
    let scans: Vec<&Scan> = world
        .robots()
        .iter()
        .filter_map(|r| r.scan.as_ref())
        .collect();
    let hits: usize = scans
        .iter()
        .map(|s| s.ranges.iter().filter(|d| **d < fan.range).count())
        .sum();

    // The yardstick: one ray at a time through parry's BVH, from the same
    // viewpoints. It sees no robots, so beams that hit one may differ.
    let shapes: Vec<Shape> = scene.shapes().copied().collect();
    let parry = ParryCaster::new(&shapes);
    let mut ranges = vec![0.0; fan.len()];
    let mut differing = 0;
    for s in &scans {
        parry.cast_fan(fan, s.origin, s.yaw, &mut ranges);
        differing += ranges
            .iter()
            .zip(&s.ranges)
            .filter(|(p, w)| (*p - *w).abs() > 1e-9)
            .count();
    }
    let parry_samples: Vec<f64> = (0..(a.scans / 10).max(1))
        .map(|k| {
            let s = scans[k % scans.len()];
            let t = Instant::now();
            parry.cast_fan(fan, s.origin, s.yaw, &mut ranges);
            t.elapsed().as_secs_f64()
        })
        .collect();
    let parry_us = median_us(parry_samples);
    let floor_us = oracle_floor_us(&scene, fan, &scans, a.scans);
    let all_beams = scans.len() * fan.len();
    eprintln!(
        "scan: {} obstacles in {f} m x {f} m, {robots} viewpoints, median {scan_us:.2} us per {}-ray scan ({:.0} % of rays hit)",
        a.obstacles,
        fan.len(),
        100.0 * hits as f64 / all_beams as f64,
        f = a.field,
    );
    eprintln!(
        "  parry2d BVH, one ray at a time: median {parry_us:.2} us per scan; {differing} of {all_beams} beams differ (by robots in view)",
    );
    eprintln!(
        "  floor of any exact caster (each beam told what it hits, one intersection each): median {floor_us:.2} us per scan",
    );
    Ok(json!({
        "bench": "scan",
        "obstacles": a.obstacles,
        "field_m": a.field,
        "scan_us_median": scan_us,
        "parry_bvh_scan_us_median": parry_us,
        "oracle_floor_us_median": floor_us,
    }))
}

/// What a scan costs at the least when an oracle has already said which
/// static primitive each beam hits: fill the ranges, turn each hitting beam
/// into the world frame and intersect it with that one primitive. No exact
/// caster can do less work, so this bounds every caster from below. The
/// result is checked against the world's scans (beams that hit a robot are
/// left out, which only lowers the floor).
fn oracle_floor_us(scene: &Scene, fan: &BeamFan, scans: &[&Scan], samples: usize) -> f64 {
    let mut statics = Vec::new();
    for shape in scene.shapes() {
        Primitive::push_shape(shape, &mut statics);
    }
    let world_dir = |rotation: Rotation, j: usize| rotation.apply(fan.direction(j));
    // Per viewpoint, (beam, the primitive it hits first).
    let plans: Vec<Vec<(usize, Primitive)>> = scans
        .iter()
        .map(|scan| {
            let near: Vec<&Primitive> = statics
                .iter()
                .filter(|p| {
                    let (lo, hi) = p.bounds();
                    Bounds::new(lo, hi).distance_squared_to(scan.origin) <= fan.range * fan.range
                })
                .collect();
            (0..fan.len())
                .filter(|&j| scan.ranges[j] < fan.range)
                .filter_map(|j| {
                    let w = world_dir(Rotation::from_angle(scan.yaw), j);
                    near.iter()
                        .find(|p| p.ray_hit(scan.origin, w) == Some(scan.ranges[j]))
                        .map(|p| (j, **p))
                })
                .collect()
        })
        .collect();
    let mut ranges = vec![0.0; fan.len()];
    let times: Vec<f64> = (0..samples.max(1))
        .map(|k| {
            let (scan, plan) = (scans[k % scans.len()], &plans[k % scans.len()]);
            let t = Instant::now();
            let rot = Rotation::from_angle(scan.yaw);
            ranges.iter_mut().for_each(|d| *d = fan.range);
            for &(j, p) in plan {
                ranges[j] = p
                    .ray_hit(scan.origin, world_dir(rot, j))
                    .unwrap_or(fan.range);
            }
            std::hint::black_box(&mut ranges);
            let dt = t.elapsed().as_secs_f64();
            for &(j, _) in plan {
                assert_eq!(ranges[j], scan.ranges[j], "the floor reproduces beam {j}");
            }
            dt
        })
        .collect();
    median_us(times)
}
