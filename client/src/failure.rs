//! Why a call failed, kept where the caller can read it.
//!
//! V-REP's remote API returns only a code (8: "the function caused an error
//! on the server side"); simx servers also send the reason as text. Every
//! call that returns a failure records it twice: on its connection
//! ([`Simx::last_failure`](crate::Simx::last_failure)) and on the calling
//! thread, where [`vrchk`](crate::trs::vrchk) finds it without being given
//! the connection, as MATLAB's `vrchk(vrep, res)` is given only the code.

use std::cell::RefCell;
use std::fmt;

use simx_protocol::{Call, ReturnCode};

/// A failed call: which remApi function, the code it returned, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CallFailure {
    /// The remApi name of the call (`simxGetObjectHandle`…), see [`remapi_name`].
    pub call: &'static str,
    /// The code the call returned.
    pub code: ReturnCode,
    /// The server's reason for a remote error (code 8), or the client's
    /// for a local one (lost connection, time-out, a call too large).
    pub reason: String,
}

impl fmt::Display for CallFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} returned {}: {}", self.call, self.code.0, self.reason)
    }
}

thread_local! {
    static LAST_ON_THIS_THREAD: RefCell<Option<CallFailure>> = const { RefCell::new(None) };
}

/// Note `failure` as the latest of the calling thread.
pub(crate) fn record_on_this_thread(failure: &CallFailure) {
    LAST_ON_THIS_THREAD.with(|last| *last.borrow_mut() = Some(failure.clone()));
}

/// Forget the calling thread's latest failure (a call succeeded since).
pub(crate) fn clear_on_this_thread() {
    LAST_ON_THIS_THREAD.with(|last| *last.borrow_mut() = None);
}

/// The latest failure any [`Simx`](crate::Simx) call returned on this thread.
pub fn last_failure_on_this_thread() -> Option<CallFailure> {
    LAST_ON_THIS_THREAD.with(|last| last.borrow().clone())
}

/// The name MATLAB's `remApi` gives `call` (`simxReadVisionSensor`…);
/// calls of simx's own, which V-REP does not have, are named `simx` + the
/// [`Simx`](crate::Simx) method's name in camel case.
pub fn remapi_name(call: &Call) -> &'static str {
    use simx_protocol::SignalKind::{Float, Integer, String};
    use simx_protocol::SignalValue;
    match call {
        Call::GetObjectHandle { .. } => "simxGetObjectHandle",
        Call::GetObjectPosition { .. } => "simxGetObjectPosition",
        Call::GetObjectOrientation { .. } => "simxGetObjectOrientation",
        Call::SetJointTargetVelocity { .. } => "simxSetJointTargetVelocity",
        Call::GetJointPosition { .. } => "simxGetJointPosition",
        Call::GetObjectVelocity { .. } => "simxGetObjectVelocity",
        Call::GetJointVelocity { .. } => "simxGetObjectFloatParameter",
        Call::ReadVisionSensor { .. } => "simxReadVisionSensor",
        Call::ReadHokuyo { .. } => "simxReadHokuyo",
        Call::GetSignal { kind: Integer, .. } => "simxGetIntegerSignal",
        Call::GetSignal { kind: Float, .. } => "simxGetFloatSignal",
        Call::GetSignal { kind: String, .. } => "simxGetStringSignal",
        Call::SetSignal { value, .. } => match value {
            SignalValue::Integer(_) => "simxSetIntegerSignal",
            SignalValue::Float(_) => "simxSetFloatSignal",
            SignalValue::String(_) => "simxSetStringSignal",
        },
        Call::ClearSignal { kind: Integer, .. } => "simxClearIntegerSignal",
        Call::ClearSignal { kind: Float, .. } => "simxClearFloatSignal",
        Call::ClearSignal { kind: String, .. } => "simxClearStringSignal",
        Call::StartSimulation => "simxStartSimulation",
        Call::PauseSimulation => "simxPauseSimulation",
        Call::StopSimulation => "simxStopSimulation",
        Call::Synchronous { .. } => "simxSynchronous",
        Call::SynchronousTrigger => "simxSynchronousTrigger",
        Call::Ping => "simxGetPingTime",
        Call::GetDigest => "simxGetDigest",
        Call::ClaimRobot { .. } => "simxClaimRobot",
        Call::ReleaseRobot { .. } => "simxReleaseRobot",
        Call::GetCollisionCount { .. } => "simxGetCollisionCount",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latest_failure_of_a_thread_is_its_own() {
        let failure = CallFailure {
            call: "simxGetObjectHandle",
            code: ReturnCode::REMOTE_ERROR,
            reason: "no object named \"x\"".into(),
        };
        record_on_this_thread(&failure);
        assert_eq!(last_failure_on_this_thread(), Some(failure.clone()));
        let other = std::thread::spawn(last_failure_on_this_thread)
            .join()
            .unwrap();
        assert_eq!(other, None);
        assert_eq!(
            failure.to_string(),
            "simxGetObjectHandle returned 8: no object named \"x\""
        );
    }
}
