//! A proptest strategy for the calls that name one object by handle (or,
//! for `GetObjectHandle`, by name), built from strategies for the values:
//! the round-trip tests (`frames.rs`) give it any values, the hostile
//! clients of the integration tests (`tests/tests/hostile_clients.rs`,
//! which includes this file) bad ones.

use proptest::prelude::*;
use simx_protocol::Call;

/// How many calls [`handle_calls`] chooses among, each as likely: the weight
/// that keeps them as likely as the other arms of a `prop_oneof!` round it.
pub const HANDLE_CALLS: u32 = 10;

/// `GetObjectHandle` by `name`; positions, orientations, joint target
/// velocities (`velocity`) and positions, both sensor reads, and claiming,
/// releasing and counting the contacts of a robot, by handles from `handle()`.
pub fn handle_calls<H: Strategy<Value = i32> + 'static>(
    handle: impl Fn() -> H,
    name: impl Strategy<Value = String> + 'static,
    velocity: impl Strategy<Value = f64> + 'static,
) -> impl Strategy<Value = Call> {
    prop_oneof![
        name.prop_map(|name| Call::GetObjectHandle { name }),
        (handle(), handle()).prop_map(|(object, relative_to)| Call::GetObjectPosition {
            object,
            relative_to
        }),
        (handle(), handle()).prop_map(|(object, relative_to)| Call::GetObjectOrientation {
            object,
            relative_to
        }),
        (handle(), velocity)
            .prop_map(|(joint, velocity)| Call::SetJointTargetVelocity { joint, velocity }),
        handle().prop_map(|joint| Call::GetJointPosition { joint }),
        handle().prop_map(|sensor| Call::ReadVisionSensor { sensor }),
        handle().prop_map(|sensor| Call::ReadHokuyo { sensor }),
        handle().prop_map(|robot| Call::ClaimRobot { robot }),
        handle().prop_map(|robot| Call::ReleaseRobot { robot }),
        handle().prop_map(|robot| Call::GetCollisionCount { robot }),
    ]
}
