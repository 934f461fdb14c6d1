//! The 32-bit command word: command id (low 16 bits) plus operation mode
//! (`simx_opmode_*`, the high bits; CoppeliaRobotics/include, simConst-old.h).

/// `simx_cmdmask`: the command-id part of a command word.
pub const CMD_MASK: i32 = 0xFFFF;

/// An operation mode as it appears in a command word. The low 16 bits
/// that the user adds to streaming and split modes travel separately, in
/// the command header's `delay_or_split` field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum OpMode {
    /// `simx_opmode_oneshot` (0x000000): run once, answered with no waiting.
    Oneshot,
    /// `simx_opmode_blocking` = `oneshot_wait` (0x010000): run once, the
    /// client waits for the reply.
    Blocking,
    /// `simx_opmode_streaming` = `continuous` (0x020000): run now and on
    /// every later pass, at most every `delay_or_split` ms.
    Streaming,
    /// `simx_opmode_oneshot_split` (0x030000): sent in chunks of at most
    /// `delay_or_split` bytes, run once complete.
    OneshotSplit,
    /// `simx_opmode_streaming_split` (0x040000): a stream whose replies the
    /// reference sends in chunks.
    StreamingSplit,
    /// `simx_opmode_discontinue` (0x050000): stop the stream with this key.
    Discontinue,
    /// `simx_opmode_buffer` (0x060000): client-side only, never sent.
    Buffer,
    /// `simx_opmode_remove` (0x070000): client-side only, never sent.
    Remove,
    /// Any other high half (its value, shifted down by 16 bits).
    Unknown(u16),
}

impl OpMode {
    /// The mode of a command word.
    pub fn of_word(word: i32) -> OpMode {
        match (word as u32 >> 16) as u16 {
            0 => OpMode::Oneshot,
            1 => OpMode::Blocking,
            2 => OpMode::Streaming,
            3 => OpMode::OneshotSplit,
            4 => OpMode::StreamingSplit,
            5 => OpMode::Discontinue,
            6 => OpMode::Buffer,
            7 => OpMode::Remove,
            other => OpMode::Unknown(other),
        }
    }

    /// This mode's bits in a command word.
    pub fn bits(self) -> i32 {
        let high: u16 = match self {
            OpMode::Oneshot => 0,
            OpMode::Blocking => 1,
            OpMode::Streaming => 2,
            OpMode::OneshotSplit => 3,
            OpMode::StreamingSplit => 4,
            OpMode::Discontinue => 5,
            OpMode::Buffer => 6,
            OpMode::Remove => 7,
            OpMode::Unknown(v) => v,
        };
        (u32::from(high) << 16) as i32
    }

    /// True for the modes whose command the server keeps and runs again.
    pub fn is_streaming(self) -> bool {
        matches!(self, OpMode::Streaming | OpMode::StreamingSplit)
    }
}

/// The command id of a command word.
pub fn id_of_word(word: i32) -> u16 {
    (word & CMD_MASK) as u16
}

/// The command word of `id` in `mode`.
pub fn word(id: u16, mode: OpMode) -> i32 {
    i32::from(id) | mode.bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn captured_command_words_split_into_id_and_mode() {
        // Captured from the official client: GetObjectHandle blocking, GetObjectPosition
        // streaming, SetJointTargetVelocity oneshot, the trigger, the kill.
        let cases = [
            (0x0001_3001, 0x3001, OpMode::Blocking),
            (0x0002_200E, 0x200E, OpMode::Streaming),
            (0x0000_1008, 0x1008, OpMode::Oneshot),
            (0x0001_0003, 0x0003, OpMode::Blocking),
            (0x0000_000A, 0x000A, OpMode::Oneshot),
            (0x0005_1001, 0x1001, OpMode::Discontinue),
        ];
        for (w, id, mode) in cases {
            assert_eq!(id_of_word(w), id);
            assert_eq!(OpMode::of_word(w), mode);
            assert_eq!(word(id, mode), w);
        }
    }

    #[test]
    fn every_high_half_survives_a_round_trip() {
        for high in [0u16, 1, 7, 8, 0x7fff, 0x8000, 0xffff] {
            let w = (u32::from(high) << 16 | 0x1234) as i32;
            assert_eq!(word(id_of_word(w), OpMode::of_word(w)), w);
        }
    }
}
