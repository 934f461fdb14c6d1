use super::*;

const RUNNING: ShapeContext = ShapeContext {
    synchronous: true,
    server_state: 1,
};

fn ok(v: Value) -> CallResult {
    CallResult::Ok(v)
}

/// R = Rx(a)·Ry(b)·Rz(g) applied to `v`, by matrices.
fn rotate_by_euler([a, b, g]: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let (sa, ca, sb, cb, sg, cg) = (
        libm::sin(a),
        libm::cos(a),
        libm::sin(b),
        libm::cos(b),
        libm::sin(g),
        libm::cos(g),
    );
    let rz = [cg * v[0] - sg * v[1], sg * v[0] + cg * v[1], v[2]];
    let ry = [cb * rz[0] + sb * rz[2], rz[1], -sb * rz[0] + cb * rz[2]];
    [ry[0], ca * ry[1] - sa * ry[2], sa * ry[1] + ca * ry[2]]
}

/// `v` rotated by the unit quaternion (x, y, z, w): v + 2w(u×v) + 2u×(u×v).
fn rotate_by_quaternion(q: [f32; 4], v: [f64; 3]) -> [f64; 3] {
    let (u, w) = ([q[0] as f64, q[1] as f64, q[2] as f64], q[3] as f64);
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v).map(|c| 2.0 * c);
    let ut = cross(u, t);
    [0, 1, 2].map(|i| v[i] + w * t[i] + ut[i])
}

#[test]
fn quaternions_rotate_as_the_euler_angles_they_come_from() {
    // The fastHokuyo sensors' orientations in youBot_center (TRS toolbox,
    // youbot_hokuyo_init.m reads them), and others.
    let angles = [
        [
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_3,
            0.0,
        ],
        [
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_3,
            0.0,
        ],
        [0.3, -1.2, 2.9],
        [-3.0, 0.7, -0.4],
    ];
    for euler in angles {
        let q = quaternion_of_euler(euler);
        let norm: f32 = q.iter().map(|c| c * c).sum();
        assert!((norm - 1.0).abs() < 1e-6, "{q:?}");
        for v in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.2, -0.5, 0.9]] {
            let (a, b) = (rotate_by_euler(euler, v), rotate_by_quaternion(q, v));
            for i in 0..3 {
                assert!(
                    (a[i] - b[i]).abs() < 1e-6,
                    "{euler:?} {v:?}: {a:?} vs {b:?}"
                );
            }
        }
    }
    let yaw = quaternion_of_euler([0.0, 0.0, 1.0]);
    assert_eq!(yaw[..2], [0.0, 0.0]);
    assert!((yaw[2] - libm::sin(0.5) as f32).abs() < 1e-7);
}

#[test]
fn a_vision_result_has_the_layout_remote_api_clients_decode() {
    let packets = vec![vec![0.5f32; 15].into(), vec![342.0, 1.0, 0.25].into()];
    let (good, pure) = shape_results(
        Shape::Vision,
        &[ok(Value::Vision {
            detection: true,
            packets,
        })],
        RUNNING,
    );
    assert!(good);
    assert_eq!(pure.len(), 1 + 4 + 2 * 4 + 18 * 4);
    assert_eq!(pure[0], 1);
    assert_eq!(pure[1..5], 2i32.to_le_bytes());
    assert_eq!(pure[5..9], 15i32.to_le_bytes());
    assert_eq!(pure[9..13], 3i32.to_le_bytes());
    assert_eq!(pure[13..17], 0.5f32.to_le_bytes());
    assert_eq!(pure[13 + 15 * 4..17 + 15 * 4], 342.0f32.to_le_bytes());
}

#[test]
fn a_failed_call_or_a_value_of_the_wrong_type_fails_the_reply() {
    let err = CallResult::Err("unknown handle".into());
    assert_eq!(shape_results(Shape::Vec3, &[err], RUNNING), (false, vec![]));
    assert_eq!(
        shape_results(Shape::Vec3, &[ok(Value::Float(1.0))], RUNNING),
        (false, vec![])
    );
    // Get-and-clear: the value of the first call, the success of both.
    let both = [ok(Value::Bytes(b"ab".to_vec())), ok(Value::None)];
    assert_eq!(
        shape_results(Shape::Bytes, &both, RUNNING),
        (true, b"ab".to_vec())
    );
}

#[test]
fn waiting_for_trigger_needs_stepping_mode_and_a_running_simulation() {
    let answer = |synchronous, server_state| {
        let context = ShapeContext {
            synchronous,
            server_state,
        };
        shape_results(Shape::WaitingForTrigger, &[ok(Value::None)], context).1
    };
    assert_eq!(answer(true, 1), 1i32.to_le_bytes());
    assert_eq!(answer(true, 3), 0i32.to_le_bytes(), "paused");
    assert_eq!(answer(true, 0), 0i32.to_le_bytes(), "stopped");
    assert_eq!(answer(false, 1), 0i32.to_le_bytes(), "not stepping");
}

#[test]
fn the_ping_and_the_trigger_flag_are_pings_and_other_parameters_are_refused() {
    let ping = plan(&LegacyRequest::GetIntegerParameter { parameter: 1 }, 40500);
    assert_eq!(
        ping,
        Planned::Native {
            calls: vec![Call::Ping],
            shape: Shape::Const(40500)
        }
    );
    let flag = plan(&LegacyRequest::GetBooleanParameter { parameter: 45 }, 0);
    assert!(matches!(
        flag,
        Planned::Native {
            shape: Shape::WaitingForTrigger,
            ..
        }
    ));
    for other in [
        LegacyRequest::GetIntegerParameter { parameter: 2 },
        LegacyRequest::GetBooleanParameter { parameter: 1 },
        LegacyRequest::SetObjectPosition {
            object: 1,
            relative_to: -1,
            position: [0.0; 3],
        },
        LegacyRequest::Unknown { id: 0x1234 },
    ] {
        assert!(matches!(plan(&other, 0), Planned::Refused(_)), "{other:?}");
    }
}

#[test]
fn get_and_clear_reads_then_clears_in_one_request() {
    let p = plan(
        &LegacyRequest::GetAndClearStringSignal { name: "s".into() },
        0,
    );
    assert_eq!(
        p,
        Planned::Native {
            calls: vec![
                Call::GetSignal {
                    kind: simx_protocol::SignalKind::String,
                    name: "s".into()
                },
                Call::ClearSignal {
                    kind: simx_protocol::SignalKind::String,
                    name: "s".into()
                }
            ],
            shape: Shape::Bytes
        }
    );
}
