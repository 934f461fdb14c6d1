use std::sync::Arc;

use simx_scenes::{builtin, parse_scene, Scene};

use super::objects::HOKUYO_ORIGIN;
use super::*;

fn scene(name: &str) -> Arc<Scene> {
    Arc::new(builtin(name).unwrap())
}

fn wheel_handles(w: &World, suffix: &str) -> [i32; 4] {
    ["fl", "rl", "rr", "fr"].map(|k| w.handle_of(&format!("rollingJoint_{k}{suffix}")).unwrap())
}

#[test]
fn full_scan_in_empty_room_matches_analytic_distances() {
    let mut w = World::new(scene("empty_room"), 1);
    w.scan_robot(0);
    let scan = w.robots()[0].scan.clone().unwrap();
    let o = scan.origin;
    assert!((o[0] - HOKUYO_ORIGIN[0]).abs() < 1e-15 && (o[1] - HOKUYO_ORIGIN[1]).abs() < 1e-15);
    let face = 3.95;
    for (i, got) in scan.ranges.iter().enumerate() {
        let d = w.beam_fan().direction(i);
        let mut best = f64::INFINITY;
        for (axis, sign) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)] {
            if d[axis] * sign > 0.0 {
                best = best.min((sign * face - o[axis]) / d[axis]);
            }
        }
        let want = best.min(5.0);
        assert!((got - want).abs() < 1e-9, "beam {i}: {got} vs {want}");
    }
    // The beam straight along −y hits the wall at y = −3.95 from y = −0.23.
    assert!((scan.ranges[341] - (3.95 - 0.23)).abs() < 1e-9);
}

#[test]
fn sensor_points_follow_the_fast_hokuyo_layout() {
    let mut w = World::new(scene("empty_room"), 1);
    w.scan_robot(0);
    let pts = w.sensor_points(0, 0).unwrap();
    assert_eq!(pts.len(), 342);
    // Sample 341 of sensor 1 looks 60° off its view axis, towards sensor +x.
    let p = pts[341];
    assert!((p[0] / p[2] - 3f64.sqrt()).abs() < 1e-9, "{p:?}");
    assert!(((p[0] * p[0] + p[2] * p[2]).sqrt() - p[3]).abs() < 1e-12);
}

#[test]
fn youbot_driven_at_a_wall_stops_before_it() {
    let mut w = World::new(scene("empty_room"), 1);
    // All joints positive: the body moves along −y (towards the sensors) at 0.5 m/s.
    for h in wheel_handles(&w, "") {
        w.set_joint_target_velocity(h, 10.0).unwrap();
    }
    for _ in 0..400 {
        w.step();
    }
    let r = &w.robots()[0];
    let half = r.model.footprint_half_extents();
    // The wall's inner face is at y = −3.95: the footprint must be outside it but close.
    let min_y = r.pose.y - half[1];
    assert!(min_y >= -3.95, "overlap: {min_y}");
    assert!(min_y < -3.95 + 0.01, "stopped too early: {min_y}");
    assert!(r.in_contact);
    assert_eq!(r.collisions, 1);
    assert!(r.pose.x.abs() < 1e-9 && r.pose.yaw.abs() < 1e-9);
}

#[test]
fn rotation_follows_the_mecanum_sign_convention() {
    let mut w = World::new(scene("empty_room"), 1);
    let [fl, rl, rr, fr] = wheel_handles(&w, "");
    for (h, v) in [(fl, 2.0), (rl, 2.0), (rr, -2.0), (fr, -2.0)] {
        w.set_joint_target_velocity(h, v).unwrap();
    }
    for _ in 0..10 {
        w.step();
    }
    // ω = R·r/(a+b) with r = 2: counter-clockwise.
    let expected = 10.0 * 0.05 * youbot::WHEEL_RADIUS * 2.0 / youbot::A_PLUS_B;
    assert!((w.robots()[0].pose.yaw - expected).abs() < 1e-9);
    // The encoders integrate the joint speed.
    assert!((w.joint_position(fl).unwrap() - 1.0).abs() < 1e-9);
}

#[test]
fn relative_frames_of_the_hokuyo_sensors() {
    let w = World::new(scene("thesis_room"), 1);
    let center = w.handle_of("youBot_center").unwrap();
    let s1 = w.handle_of("fastHokuyo_sensor1").unwrap();
    let f = w.relative_frame(s1, center).unwrap();
    let e = frames::euler_of(&f);
    assert!(
        (e[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-9
            && (e[1] + std::f64::consts::FRAC_PI_3).abs() < 1e-9
    );
    let p = frames::position_of(&f);
    assert!((p[1] + 0.23).abs() < 1e-12);
    assert!(matches!(w.handle_of("nope"), Err(Error::UnknownName(_))));
    assert!(matches!(w.frame_of(9999), Err(Error::UnknownHandle(9999))));
    let mut w = w;
    assert!(matches!(
        w.set_joint_target_velocity(center, 1.0),
        Err(Error::WrongKind { .. })
    ));
    let fl = w.handle_of("rollingJoint_fl").unwrap();
    assert!(matches!(
        w.set_joint_target_velocity(fl, f64::NAN),
        Err(Error::NotFinite { .. })
    ));
}

fn scripted_run(scene: Arc<Scene>, seed: u64, steps: usize) -> Vec<u64> {
    let mut w = World::new(scene, seed);
    w.signals.set_int(HOKUYO_SIGNAL, 2);
    let names: Vec<String> = w
        .scene()
        .robots
        .iter()
        .map(|r| r.name_suffix().to_string())
        .collect();
    let mut digests = Vec::new();
    for k in 0..steps {
        for (r, suffix) in names.iter().enumerate() {
            let hs = wheel_handles(&w, suffix);
            let phase = libm::sin(k as f64 * 0.05 + r as f64);
            for (j, h) in hs.iter().enumerate() {
                w.set_joint_target_velocity(*h, 6.0 * phase + j as f64)
                    .unwrap();
            }
        }
        w.step();
        digests.push(w.digest());
    }
    digests
}

#[test]
fn two_runs_give_the_same_digest_at_every_step() {
    let a = scripted_run(scene("multi_robot"), 7, 300);
    let b = scripted_run(scene("multi_robot"), 7, 300);
    assert_eq!(a, b);
    // And the digest does change as the state changes.
    assert!(a.windows(2).all(|p| p[0] != p[1]));
}

#[test]
fn noise_with_another_seed_gives_other_digests() {
    let text = builtin("thesis_room")
        .unwrap()
        .source
        .replace("noise = false", "noise = true");
    let noisy = Arc::new(parse_scene(&text, "noisy.toml").unwrap());
    assert!(noisy.laser.noise);
    let a = scripted_run(noisy.clone(), 1, 20);
    let b = scripted_run(noisy.clone(), 2, 20);
    let a2 = scripted_run(noisy, 1, 20);
    assert_eq!(a, a2);
    assert!(a.iter().zip(&b).all(|(x, y)| x != y));
    // Without noise the seed does not change the scans, only the seed field: compare the scans.
    let mut w1 = World::new(scene("thesis_room"), 1);
    let mut w2 = World::new(scene("thesis_room"), 2);
    w1.scan_robot(0);
    w2.scan_robot(0);
    assert_eq!(w1.robots()[0].scan, w2.robots()[0].scan);
}

#[test]
fn robots_see_each_other_and_do_not_pass_through() {
    let mut w = World::new(scene("multi_robot"), 1);
    // youBot#1 at (-2.5, -3.5) sits 3.5 m along −y... of youBot: youBot at (-2.5, 0) yaw 0 looks along −y.
    w.scan_robot(0);
    let r = &w.robots()[0].scan.as_ref().unwrap().ranges;
    // Beam 341 runs along −y from y = −0.23; youBot#1's footprint top edge is at −3.5 + 0.285.
    assert!((r[341] - (3.5 - 0.285 - 0.23)).abs() < 1e-9, "{}", r[341]);
    // Drive youBot towards youBot#1: it stops short of it.
    for h in wheel_handles(&w, "") {
        w.set_joint_target_velocity(h, 12.0).unwrap();
    }
    for _ in 0..300 {
        w.step();
    }
    let a = w.robots()[0].pose;
    let b = w.robots()[2].pose;
    assert!(a.y - 0.285 >= b.y + 0.285 - 1e-9, "{a:?} {b:?}");
    assert_eq!(w.robots()[0].collisions, 1);
}

#[test]
fn a_sensor_without_data_is_named_in_the_error_not_its_robot() {
    let w = World::new(scene("multi_robot"), 1);
    let second = w.scene().robots[1].name_suffix().to_string();
    let text = w.sensor_points(1, 1).unwrap_err().to_string();
    assert!(
        text.contains(&format!("\"fastHokuyo_sensor2{second}\"")),
        "{text}"
    );
    assert!(text.contains("handle_xy_sensor"), "{text}");
}

/// A world that copies another's state steps as the other does, whether
/// it was of the same scene (only the dynamic state is taken) or of
/// another (it becomes a whole copy).
#[test]
fn a_copied_state_steps_as_its_original() {
    let multi = scene("multi_robot");
    let mut original = World::new(multi.clone(), 5);
    original.signals.set_int(HOKUYO_SIGNAL, 2);
    for (k, h) in wheel_handles(&original, "#0").into_iter().enumerate() {
        original
            .set_joint_target_velocity(h, 2.0 + k as f64)
            .unwrap();
    }
    for _ in 0..30 {
        original.step();
    }
    let mut same = World::new(multi, 9);
    let mut other = World::new(scene("thesis_room"), 5);
    same.copy_state_from(&original);
    other.copy_state_from(&original);
    assert!(same.same_scene(&original) && other.same_scene(&original));
    for _ in 0..30 {
        original.step();
        same.step();
        other.step();
        assert_eq!(same.digest(), original.digest());
        assert_eq!(other.digest(), original.digest());
        assert_eq!(same.robots(), original.robots());
    }
}
