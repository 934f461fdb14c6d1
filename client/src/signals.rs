//! The signal calls of [`Simx`]: integer, float and string signals, each
//! beside the remApi function it mirrors.

use simx_protocol::{Call, OpMode, ReturnCode, SignalKind, SignalValue, Value};

use crate::remote::{wrong_kind, Simx};

impl Simx {
    /// `[res, value] = simxGetIntegerSignal(id, name, opmode)`; a signal
    /// never set is a remote error (8) naming it.
    pub fn get_integer_signal(&mut self, name: &str, mode: OpMode) -> (ReturnCode, i32) {
        match self.call(
            Call::GetSignal {
                kind: SignalKind::Integer,
                name: name.into(),
            },
            mode,
        ) {
            (rc, Some(Value::Int(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), 0),
        }
    }

    /// `res = simxSetIntegerSignal(id, name, value, opmode)`. The TRS
    /// scene's signals: `handle_xy_sensor` (0: Hokuyo off, 1: one scan,
    /// 2: a scan every step) and `displaylasers` (accepted, GUI only).
    ///
    /// ```no_run
    /// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
    /// use simx_client::OpMode;
    ///
    /// simx.set_integer_signal("handle_xy_sensor", 2, OpMode::Oneshot);
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
    pub fn set_integer_signal(&mut self, name: &str, value: i32, mode: OpMode) -> ReturnCode {
        self.call(
            Call::SetSignal {
                name: name.into(),
                value: SignalValue::Integer(value),
            },
            mode,
        )
        .0
    }

    /// `res = simxClearIntegerSignal(id, name, opmode)`.
    pub fn clear_integer_signal(&mut self, name: &str, mode: OpMode) -> ReturnCode {
        self.call(
            Call::ClearSignal {
                kind: SignalKind::Integer,
                name: name.into(),
            },
            mode,
        )
        .0
    }

    /// `[res, value] = simxGetFloatSignal(id, name, opmode)` (f64 here, f32 in V-REP).
    pub fn get_float_signal(&mut self, name: &str, mode: OpMode) -> (ReturnCode, f64) {
        match self.call(
            Call::GetSignal {
                kind: SignalKind::Float,
                name: name.into(),
            },
            mode,
        ) {
            (rc, Some(Value::Float(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), 0.0),
        }
    }

    /// `res = simxSetFloatSignal(id, name, value, opmode)`.
    pub fn set_float_signal(&mut self, name: &str, value: f64, mode: OpMode) -> ReturnCode {
        self.call(
            Call::SetSignal {
                name: name.into(),
                value: SignalValue::Float(value),
            },
            mode,
        )
        .0
    }

    /// `res = simxClearFloatSignal(id, name, opmode)`.
    pub fn clear_float_signal(&mut self, name: &str, mode: OpMode) -> ReturnCode {
        self.call(
            Call::ClearSignal {
                kind: SignalKind::Float,
                name: name.into(),
            },
            mode,
        )
        .0
    }

    /// `[res, value] = simxGetStringSignal(id, name, opmode)`: the bytes as set.
    pub fn get_string_signal(&mut self, name: &str, mode: OpMode) -> (ReturnCode, Vec<u8>) {
        match self.call(
            Call::GetSignal {
                kind: SignalKind::String,
                name: name.into(),
            },
            mode,
        ) {
            (rc, Some(Value::Bytes(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), Vec::new()),
        }
    }

    /// `res = simxSetStringSignal(id, name, value, opmode)`: any bytes.
    pub fn set_string_signal(&mut self, name: &str, value: &[u8], mode: OpMode) -> ReturnCode {
        self.call(
            Call::SetSignal {
                name: name.into(),
                value: SignalValue::String(value.to_vec()),
            },
            mode,
        )
        .0
    }

    /// `res = simxClearStringSignal(id, name, opmode)`.
    pub fn clear_string_signal(&mut self, name: &str, mode: OpMode) -> ReturnCode {
        self.call(
            Call::ClearSignal {
                kind: SignalKind::String,
                name: name.into(),
            },
            mode,
        )
        .0
    }
}
