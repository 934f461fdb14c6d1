//! Criterion benches: one 684-ray scan and one world step in `thesis_room`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use simx_server::world::{World, HOKUYO_SIGNAL};

fn benches(c: &mut Criterion) {
    let scene = Arc::new(simx_scenes::builtin("thesis_room").unwrap());
    let mut world = World::new(scene.clone(), 1);
    c.bench_function("scan_thesis_room", |b| b.iter(|| world.scan_robot(0)));
    let mut world = World::new(scene, 1);
    world.signals.set_int(HOKUYO_SIGNAL, 2);
    let fl = world.handle_of("rollingJoint_fl").unwrap();
    world.set_joint_target_velocity(fl, 3.0).unwrap();
    c.bench_function("step_with_scan_thesis_room", |b| b.iter(|| world.step()));
}

criterion_group!(world_benches, benches);
criterion_main!(world_benches);
