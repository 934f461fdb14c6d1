//! The reply budget: how many bytes of values one reply may carry, so that
//! any reply to an accepted request fits in one frame.
//!
//! Results are charged as they are made; one that does not fit becomes a
//! reply-full error, and the calls after it in the batch are refused
//! without running.

use simx_protocol::{CallResult, Value, MAX_COMMANDS_PER_REQUEST, MAX_NAME_LEN};

use super::MAX_STREAMS;

/// Room in every reply frame for what the budget does not count: the
/// header, a reply-full error for every command and stream (at most 96
/// bytes of text each), and the streamed calls themselves (names of at most
/// [`MAX_NAME_LEN`] bytes). A test encodes the worst case to check it.
const REPLY_RESERVE: usize =
    4096 + (MAX_COMMANDS_PER_REQUEST + MAX_STREAMS) * (16 + 96) + MAX_STREAMS * (32 + MAX_NAME_LEN);
/// Most bytes of values in one reply (about 14 MiB): the frame limit less
/// [`REPLY_RESERVE`], so that any reply to an accepted request fits a frame.
pub(super) const REPLY_BUDGET: usize = simx_protocol::MAX_FRAME_LEN as usize - REPLY_RESERVE;

/// The error that replaces a result past the budget.
pub(super) fn reply_full() -> String {
    format!(
        "the reply would pass {} MiB: ask for less in one request",
        REPLY_BUDGET >> 20
    )
}

/// Charge `result` to what is left of a reply's `budget` (bytes). A result
/// that does not fit becomes a reply-full error and leaves no budget.
pub(super) fn charge(budget: &mut usize, result: CallResult) -> CallResult {
    match budget.checked_sub(result_size(&result)) {
        Some(left) => {
            *budget = left;
            result
        }
        None => {
            *budget = 0;
            CallResult::Err(reply_full())
        }
    }
}

/// An upper estimate of the encoded size of a result, bytes.
pub(super) fn result_size(result: &CallResult) -> usize {
    16 + match result {
        CallResult::Err(why) => why.len(),
        CallResult::Ok(Value::Bytes(b)) => b.len(),
        CallResult::Ok(Value::Vision { packets, .. }) => {
            packets.iter().map(|p| 8 + 4 * p.len()).sum::<usize>()
        }
        CallResult::Ok(Value::Hokuyo(scan)) => 64 + 8 * scan.ranges.len() + 16 * scan.points.len(),
        CallResult::Ok(_) => 32,
    }
}

#[cfg(test)]
mod tests {
    use simx_protocol::{Call, HokuyoScan, Reply, ReplyHeader, ServerFrame, SignalKind};

    use super::*;

    fn encoded_len(frame: &ServerFrame) -> usize {
        simx_protocol::encode_frame(frame).unwrap().len()
    }

    fn reply(results: Vec<CallResult>, streams: Vec<(Call, CallResult)>) -> ServerFrame {
        ServerFrame::Reply(Reply {
            seq: u64::MAX,
            header: ReplyHeader {
                step: u64::MAX,
                sim_time_ms: u64::MAX,
                server_state: u8::MAX,
                digest: u64::MAX,
            },
            results,
            streams,
        })
    }

    #[test]
    fn the_reserve_holds_the_worst_reply_beyond_the_budget() {
        assert!(reply_full().len() <= 96, "{}", reply_full());
        let refused = CallResult::Err(reply_full());
        let long_name = "n".repeat(MAX_NAME_LEN);
        let worst = reply(
            vec![refused.clone(); MAX_COMMANDS_PER_REQUEST],
            vec![
                (
                    Call::GetSignal {
                        kind: SignalKind::String,
                        name: long_name
                    },
                    refused
                );
                MAX_STREAMS
            ],
        );
        let len = encoded_len(&worst);
        assert!(len <= REPLY_RESERVE, "{len} bytes > {REPLY_RESERVE}");
    }

    #[test]
    fn result_sizes_are_upper_bounds_of_their_encoding() {
        let scan = HokuyoScan {
            step: u64::MAX,
            origin: [f64::MAX; 2],
            ranges: vec![5.0; 684],
            points: vec![[1.0, 2.0]; 684],
            range_max: 5.0,
        };
        let samples = [
            CallResult::Ok(Value::None),
            CallResult::Ok(Value::Handle(-1)),
            CallResult::Ok(Value::Vec3([f64::MAX; 3])),
            CallResult::Ok(Value::Float(f64::MIN)),
            CallResult::Ok(Value::Int(i32::MIN)),
            CallResult::Ok(Value::Bytes(vec![0xff; 1000])),
            CallResult::Ok(Value::Hokuyo(scan)),
            CallResult::Ok(Value::Vision {
                detection: true,
                packets: vec![vec![1.0; 15].into(), vec![2.0; 1370].into()],
            }),
            CallResult::Ok(Value::Digest {
                step: u64::MAX,
                digest: u64::MAX,
            }),
            CallResult::Err("x".repeat(5000)),
        ];
        let empty = encoded_len(&reply(vec![], vec![]));
        for r in samples {
            let len = encoded_len(&reply(vec![r.clone()], vec![])) - empty;
            assert!(len <= result_size(&r), "{r:?}: {len} > {}", result_size(&r));
        }
    }
}
