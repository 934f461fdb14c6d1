//! Captured and hand-made bytes shared by the unit tests.

/// Hex text (whitespace ignored) to bytes.
pub(crate) fn hex(s: &str) -> Vec<u8> {
    let digits: Vec<u8> = s.bytes().filter(|b| !b.is_ascii_whitespace()).collect();
    digits
        .chunks(2)
        .map(|p| u8::from_str_radix(std::str::from_utf8(p).unwrap(), 16).unwrap())
        .collect()
}

/// The header of message 0 as the official prebuilt Linux client sent it
/// (CoppeliaRobotics/remoteApiBindings, lib/lib/Ubuntu20_04/remoteApi.so).
pub(crate) const HEADER: &str = "0000 0b 00000000 a46d8403 00000000 0000 00";

/// `simxGetObjectHandle(id, "youBot", blocking)` as message 0, 51 bytes;
/// the client's uninitialised sim_time and reserved bytes stand as `ee`.
pub(crate) const GET_HANDLE_YOUBOT: &str = "0000 0b 00000000 a46d8403 00000000 0000 00
     21000000 21000000 0700 00000000 01300100 0000 eeeeeeee 00 ee 796f75426f7400";
