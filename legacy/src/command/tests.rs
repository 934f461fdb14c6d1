//! Bytes captured from the official prebuilt Linux client
//! (CoppeliaRobotics/remoteApiBindings, lib/lib/Ubuntu20_04/remoteApi.so), and the refusals of malformed blocks.

use super::*;
use crate::opmode::word;
use crate::test_bytes::{hex, GET_HANDLE_YOUBOT, HEADER};

fn one_command(command_hex: &str) -> (Vec<u8>, CommandHeader, Vec<u8>, Vec<u8>) {
    let bytes = hex(&format!("{HEADER} {command_hex}"));
    let m = decode_message(&bytes, 16).unwrap();
    assert_eq!(m.commands.len(), 1);
    let c = m.commands[0];
    let (data, pure) = (c.data.to_vec(), c.pure.to_vec());
    (bytes.clone(), c.header, data, pure)
}

fn reply(word: i32, data: &[u8], pure: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    Block {
        word,
        data,
        pure,
        delay_or_split: 0,
        sim_time: 0,
        status: 0,
    }
    .encode(&mut out);
    out
}

#[test]
fn the_captured_get_object_handle_message_decodes() {
    let bytes = hex(GET_HANDLE_YOUBOT);
    assert_eq!(bytes.len(), 51);
    let m = decode_message(&bytes, 16).unwrap();
    assert_eq!(m.header.message_id, 0);
    assert_eq!(m.commands.len(), 1);
    let c = &m.commands[0];
    assert_eq!(c.id(), 0x3001);
    assert_eq!(c.mode(), OpMode::Blocking);
    assert_eq!(c.data, b"youBot\0");
    assert!(c.pure.is_empty());
    assert!(!c.is_chunk() && !c.no_merge());
    assert_eq!(
        c.key(),
        CommandKey {
            id: 0x3001,
            data: b"youBot\0".to_vec()
        }
    );
}

#[test]
fn the_reply_to_get_object_handle_is_the_37_bytes_the_client_expects() {
    let out = reply(
        word(0x3001, OpMode::Blocking),
        b"youBot\0",
        &10i32.to_le_bytes(),
    );
    let expected =
        "25000000 25000000 0700 00000000 01300100 0000 00000000 00 00 796f75426f7400 0a000000";
    assert_eq!(out, hex(expected));
}

#[test]
fn streaming_get_object_position_carries_its_delay_and_two_ints() {
    let (_, h, data, pure) = one_command(
        "22000000 22000000 0800 00000000 0e200200 6400 eeeeeeee 00 ee 0a000000 ffffffff",
    );
    assert_eq!(h.word, 0x0002_200E);
    assert_eq!(OpMode::of_word(h.word), OpMode::Streaming);
    assert_eq!(h.delay_or_split, 100);
    assert_eq!(data, hex("0a000000 ffffffff"));
    assert!(pure.is_empty());
    let out = reply(h.word, &data, &[0; 12]);
    assert_eq!(out.len(), 26 + 8 + 12);
}

#[test]
fn set_joint_target_velocity_has_a_handle_and_a_float() {
    let (_, h, data, pure) = one_command(
        "22000000 22000000 0400 00000000 08100000 0000 eeeeeeee 00 ee 0b000000 0000c03f",
    );
    assert_eq!(h.word, 0x1008);
    assert_eq!(data, 11i32.to_le_bytes());
    assert_eq!(pure, 1.5f32.to_le_bytes());
    assert_eq!(reply(h.word, &data, &[]).len(), 30);
}

#[test]
fn the_trigger_is_a_bare_header_and_the_kill_carries_four_pure_bytes() {
    let (_, h, data, pure) =
        one_command("1a000000 1a000000 0000 00000000 03000100 0000 eeeeeeee 00 ee");
    assert_eq!((h.word, data.len(), pure.len()), (0x0001_0003, 0, 0));
    // pdata_offset0 says 4, but id 10 is in the null range: 4 pure bytes.
    let (_, h, data, pure) =
        one_command("1e000000 1e000000 0400 00000000 0a000000 0000 eeeeeeee 00 ee 00000000");
    assert_eq!((h.word, h.pdata_offset0), (10, 4));
    assert_eq!((data.len(), pure), (0, vec![0; 4]));
}

#[test]
fn the_id_range_bounds_are_no_command_and_carry_no_command_data() {
    for id in [0x0000, 0x1000, 0x2000, 0x3000, 0x3400, 0x3500, 0xffff] {
        assert_eq!(data_class(id), DataClass::Unknown, "{id:#x}");
    }
    assert_eq!(data_class(0x1001), DataClass::OneInt);
    assert_eq!(data_class(0x2801), DataClass::TwoInts);
    assert_eq!(data_class(0x3018), DataClass::OneString);
    assert_eq!(data_class(0x3401), DataClass::IntTwoStrings);
}

#[test]
fn call_script_function_command_data_is_an_int_and_two_strings() {
    let data = [&1i32.to_le_bytes()[..], b"obj\0", b"fn\0"].concat();
    let pure = [0u8; 16];
    let mut block = Vec::new();
    Block {
        word: word(0x3401, OpMode::Blocking),
        data: &data,
        pure: &pure,
        delay_or_split: 0,
        sim_time: 0,
        status: OPTION_NO_MERGE,
    }
    .encode(&mut block);
    let bytes = [hex(HEADER), block].concat();
    let m = decode_message(&bytes, 4).unwrap();
    assert_eq!(m.commands[0].data, &data[..]);
    assert_eq!(m.commands[0].pure, &pure[..]);
    assert!(m.commands[0].no_merge());
}

#[test]
fn malformed_blocks_are_refused_with_the_reason() {
    let cases = [
        // Fewer than 26 bytes after the message header.
        ("1a000000 1a000000", "bytes left"),
        // mem_size smaller than a header.
        (
            "19000000 19000000 0000 00000000 03000100 0000 00000000 00 00",
            "mem_size",
        ),
        // mem_size past the end of the message.
        (
            "ff000000 ff000000 0000 00000000 03000100 0000 00000000 00 00",
            "mem_size",
        ),
        // A 4-byte command with 2 bytes of command data.
        (
            "1c000000 1c000000 0400 00000000 01100000 0000 00000000 00 00 0b00",
            "needs 4",
        ),
        // full_mem_size below mem_size.
        (
            "1a000000 19000000 0000 00000000 03000100 0000 00000000 00 00",
            "below mem_size",
        ),
        // A chunk of 4 bytes at offset 10 of a 12-byte string value.
        (
            "22000000 2a000000 0400 0a000000 15300300 0400 00000000 00 00 6e6d6500 61626364",
            "does not fit",
        ),
    ];
    for (command, why) in cases {
        let bytes = hex(&format!("{HEADER} {command}"));
        match decode_message(&bytes, 16) {
            Err(LegacyError::BadCommand { offset: 18, why: w }) => assert!(w.contains(why), "{w}"),
            other => panic!("{command}: {other:?}"),
        }
    }
}

#[test]
fn a_name_without_its_nul_is_refused() {
    let bytes = hex(&format!(
        "{HEADER} 21000000 21000000 0700 00000000 01300100 0000 00000000 00 00 796f75426f7421"
    ));
    assert_eq!(
        decode_message(&bytes, 16),
        Err(LegacyError::UnterminatedString {
            id: 0x3001,
            offset: 18
        })
    );
    // The second string of a 0x3401 command, likewise.
    let bytes = hex(&format!(
        "{HEADER} 22000000 22000000 0800 00000000 01340100 0000 00000000 00 00 01000000 6100 6263"
    ));
    assert!(matches!(
        decode_message(&bytes, 16),
        Err(LegacyError::UnterminatedString { id: 0x3401, .. })
    ));
}

#[test]
fn too_many_commands_are_refused_before_the_next_is_read() {
    let trigger = "1a000000 1a000000 0000 00000000 03000100 0000 00000000 00 00 ";
    let bytes = hex(&format!("{HEADER} {}", trigger.repeat(3)));
    assert_eq!(decode_message(&bytes, 3).unwrap().commands.len(), 3);
    assert_eq!(
        decode_message(&bytes, 2),
        Err(LegacyError::TooManyCommands { max: 2 })
    );
}

#[test]
fn chunks_cover_the_pure_data_in_order() {
    let value: Vec<u8> = (0..250).collect();
    let block = Block {
        word: word(0x3015, OpMode::OneshotSplit),
        data: b"big\0",
        pure: &value,
        delay_or_split: 100,
        sim_time: 0,
        status: 0,
    };
    let mut message = hex(HEADER);
    let mut index = 0;
    while encode_chunk(&block, 100, index, &mut message) {
        index += 1;
    }
    assert_eq!(index, 3);
    let m = decode_message(&message, 16).unwrap();
    let parts: Vec<(i32, usize)> = m
        .commands
        .iter()
        .map(|c| (c.header.pdata_offset1, c.pure.len()))
        .collect();
    assert_eq!(parts, [(0, 100), (100, 100), (200, 50)]);
    assert!(m
        .commands
        .iter()
        .all(|c| c.is_chunk() && c.full_pure_len() == 250));
    let joined: Vec<u8> = m.commands.iter().flat_map(|c| c.pure.to_vec()).collect();
    assert_eq!(joined, value);
}
