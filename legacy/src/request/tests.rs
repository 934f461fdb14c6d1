use super::*;

fn f(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[test]
fn the_commands_of_the_trs_toolbox_and_dq_parse_to_their_requests() {
    use LegacyRequest as R;
    let ii = |a: i32, b: i32| [a.to_le_bytes(), b.to_le_bytes()].concat();
    let cases: Vec<(u16, Vec<u8>, Vec<u8>, LegacyRequest)> = vec![
        (0x0001, vec![], vec![], R::Synchronous { enable: true }),
        (0x0003, vec![], vec![], R::SynchronousTrigger),
        (0x000A, vec![], vec![0; 4], R::Kill),
        (
            0x1007,
            2i32.to_le_bytes().to_vec(),
            vec![],
            R::Simulation(SimulationControl::Stop),
        ),
        (
            0x1008,
            11i32.to_le_bytes().to_vec(),
            f(&[1.5]),
            R::SetJointTargetVelocity {
                joint: 11,
                velocity: 1.5,
            },
        ),
        (
            0x1019,
            10i32.to_le_bytes().to_vec(),
            (-1i32).to_le_bytes().to_vec(),
            R::GetObjectPosition {
                object: 10,
                relative_to: -1,
            },
        ),
        (
            0x200E,
            ii(10, -1),
            vec![],
            R::GetObjectPosition {
                object: 10,
                relative_to: -1,
            },
        ),
        (
            0x2801,
            ii(3, 4),
            vec![],
            R::GetObjectQuaternion {
                object: 3,
                relative_to: 4,
            },
        ),
        (
            0x1801,
            5i32.to_le_bytes().to_vec(),
            [(-1i32).to_le_bytes().to_vec(), f(&[0.0, 0.0, 0.0, 1.0])].concat(),
            R::SetObjectQuaternion {
                object: 5,
                relative_to: -1,
                quaternion: [0.0, 0.0, 0.0, 1.0],
            },
        ),
        (
            0x1021,
            1i32.to_le_bytes().to_vec(),
            vec![],
            R::GetIntegerParameter { parameter: 1 },
        ),
        (
            0x101F,
            45i32.to_le_bytes().to_vec(),
            vec![],
            R::GetBooleanParameter { parameter: 45 },
        ),
        (
            0x3001,
            b"youBot\0".to_vec(),
            vec![],
            R::GetObjectHandle {
                name: "youBot".into(),
            },
        ),
        (
            0x3014,
            b"handle_xy_sensor\0".to_vec(),
            2i32.to_le_bytes().to_vec(),
            R::SetIntegerSignal {
                name: "handle_xy_sensor".into(),
                value: 2,
            },
        ),
        (
            0x3015,
            b"s\0".to_vec(),
            b"a\0b".to_vec(),
            R::SetStringSignal {
                name: "s".into(),
                value: b"a\0b".to_vec(),
            },
        ),
        (
            0x3018,
            b"s\0".to_vec(),
            vec![],
            R::GetAndClearStringSignal { name: "s".into() },
        ),
        (0x2FFF, ii(0, 0), vec![], R::Unknown { id: 0x2FFF }),
    ];
    for (id, data, pure, expected) in cases {
        assert_eq!(
            LegacyRequest::parse(id, &data, &pure),
            expected,
            "{id:#06x}"
        );
    }
}

#[test]
fn short_values_and_bad_names_are_malformed_not_panics() {
    let short = LegacyRequest::parse(0x1008, &11i32.to_le_bytes(), &[0, 0]);
    assert!(
        matches!(short, LegacyRequest::Malformed { id: 0x1008, ref why } if why.contains("needs 4"))
    );
    let bad_name = LegacyRequest::parse(0x3001, b"\xff\xfe\0", &[]);
    assert!(matches!(
        bad_name,
        LegacyRequest::Malformed { id: 0x3001, .. }
    ));
    let control = LegacyRequest::parse(0x1007, &7i32.to_le_bytes(), &[]);
    assert!(matches!(
        control,
        LegacyRequest::Malformed { id: 0x1007, .. }
    ));
    let pose = LegacyRequest::parse(0x101B, &1i32.to_le_bytes(), &[0; 15]);
    assert!(matches!(pose, LegacyRequest::Malformed { id: 0x101B, .. }));
}

#[test]
fn a_script_call_keeps_both_strings_and_its_arguments() {
    let data = [
        &1i32.to_le_bytes()[..],
        b"DQRoboticsApiCommandServer\0get_mass\0",
    ]
    .concat();
    match LegacyRequest::parse(0x3401, &data, &[0; 16]) {
        LegacyRequest::CallScriptFunction {
            script_type,
            script,
            function,
            arguments,
        } => {
            assert_eq!(
                (script_type, script.as_str(), function.as_str()),
                (1, "DQRoboticsApiCommandServer", "get_mass")
            );
            assert_eq!(arguments.len(), 16);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn command_data_shorter_than_its_class_is_malformed() {
    for (id, data) in [
        (0x1001u16, &[1u8, 2][..]),
        (0x200E, &[0; 7][..]),
        (0x3401, &[0; 3][..]),
    ] {
        let parsed = LegacyRequest::parse(id, data, &[]);
        assert!(
            matches!(parsed, LegacyRequest::Malformed { id: i, .. } if i == id),
            "{id:#06x}: {parsed:?}"
        );
    }
}
