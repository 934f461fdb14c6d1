//! The typed calls of [`Simx`] on objects, joints, sensors and the
//! simulation, each beside the remApi function it mirrors. Where MATLAB
//! returns `[res, value]`, these return `(ReturnCode, value)`; the
//! connection id is the `Simx` itself.

use std::time::Instant;

use simx_protocol::{Call, HokuyoScan, OpMode, PackedF32s, ReturnCode, Value};

use crate::remote::{wrong_kind, Simx};

impl Simx {
    /// `[res, handle] = simxGetObjectHandle(id, name, opmode)`: the handle
    /// of the object named `name` (V-REP names, with the `#k` suffix of a
    /// copy: `rollingJoint_fl#0`; a leading `/` as CoppeliaSim 4.3+ sends
    /// is accepted). An unknown name is a remote error (8) whose reason
    /// names it; `simx-server --list-objects --scene S` lists every name.
    ///
    /// ```no_run
    /// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
    /// use simx_client::{OpMode, ReturnCode};
    ///
    /// let (rc, center) = simx.get_object_handle("youBot_center", OpMode::OneshotWait);
    /// assert_eq!(rc, ReturnCode::OK);
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
    pub fn get_object_handle(&mut self, name: &str, mode: OpMode) -> (ReturnCode, i32) {
        match self.call(Call::GetObjectHandle { name: name.into() }, mode) {
            (rc, Some(Value::Handle(h))) => (rc, h),
            (rc, _) => (wrong_kind(rc, mode), 0),
        }
    }

    fn float(&mut self, call: Call, mode: OpMode) -> (ReturnCode, f64) {
        match self.call(call, mode) {
            (rc, Some(Value::Float(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), 0.0),
        }
    }

    fn vec3(&mut self, call: Call, mode: OpMode) -> (ReturnCode, [f64; 3]) {
        match self.call(call, mode) {
            (rc, Some(Value::Vec3(v))) => (rc, v),
            (rc, _) => (wrong_kind(rc, mode), [0.0; 3]),
        }
    }

    /// `[res, position] = simxGetObjectPosition(id, object, relativeTo, opmode)`:
    /// metres, relative to `relative_to` (−1: the world). Usually streamed
    /// once and then read with `Buffer` every step.
    ///
    /// ```no_run
    /// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
    /// use simx_client::{trs::vrchk, OpMode};
    ///
    /// let (_, center) = simx.get_object_handle("youBot_center", OpMode::OneshotWait);
    /// // Streaming returns 1 (no value yet) the first time: vrchk with buffer = true.
    /// vrchk(simx.get_object_position(center, -1, OpMode::Streaming).0, true, "simxGetObjectPosition")?;
    /// simx.get_ping_time();
    /// let (rc, [x, y, _z]) = simx.get_object_position(center, -1, OpMode::Buffer);
    /// vrchk(rc, true, "simxGetObjectPosition")?;
    /// println!("the robot is at ({x:.3}, {y:.3}) m");
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
    pub fn get_object_position(
        &mut self,
        object: i32,
        relative_to: i32,
        mode: OpMode,
    ) -> (ReturnCode, [f64; 3]) {
        self.vec3(
            Call::GetObjectPosition {
                object,
                relative_to,
            },
            mode,
        )
    }

    /// `[res, eulerAngles] = simxGetObjectOrientation(id, object, relativeTo, opmode)`:
    /// V-REP Euler angles α, β, γ in radians (R = Rx(α)·Ry(β)·Rz(γ)),
    /// relative to `relative_to` (−1: the world). A youBot's yaw is γ; at
    /// γ = 0 its sensors (its TRS "forward", local −y) face world −y.
    pub fn get_object_orientation(
        &mut self,
        object: i32,
        relative_to: i32,
        mode: OpMode,
    ) -> (ReturnCode, [f64; 3]) {
        self.vec3(
            Call::GetObjectOrientation {
                object,
                relative_to,
            },
            mode,
        )
    }

    /// `res = simxSetJointTargetVelocity(id, joint, velocity, opmode)`:
    /// rad/s, on a wheel joint (`rollingJoint_fl`…). In `Oneshot` mode it
    /// returns the code of the previous reply for the same joint, so the
    /// first one returns 1 (no value), as in V-REP; `youbot_drive` takes
    /// care of that.
    pub fn set_joint_target_velocity(
        &mut self,
        joint: i32,
        velocity: f64,
        mode: OpMode,
    ) -> ReturnCode {
        self.call(Call::SetJointTargetVelocity { joint, velocity }, mode)
            .0
    }

    /// `[res, position] = simxGetJointPosition(id, joint, opmode)`: radians
    /// (a wheel's angle wraps to (−π, π]).
    pub fn get_joint_position(&mut self, joint: i32, mode: OpMode) -> (ReturnCode, f64) {
        self.float(Call::GetJointPosition { joint }, mode)
    }

    /// `[res, linearVelocity, angularVelocity] = simxGetObjectVelocity(id, object, opmode)`:
    /// m/s and rad/s in the world frame, over the latest step (the change
    /// of the object's pose divided by the time step, as V-REP measures it
    /// for objects that are not dynamically enabled). Obstacles are still.
    pub fn get_object_velocity(
        &mut self,
        object: i32,
        mode: OpMode,
    ) -> (ReturnCode, [f64; 3], [f64; 3]) {
        match self.call(Call::GetObjectVelocity { object }, mode) {
            (rc, Some(Value::Velocity { linear, angular })) => (rc, linear, angular),
            (rc, _) => (wrong_kind(rc, mode), [0.0; 3], [0.0; 3]),
        }
    }

    /// `[res, velocity] = simxGetObjectFloatParameter(id, joint,
    /// sim_jointfloatparam_velocity, opmode)`: a joint's velocity, rad/s (a
    /// wheel's actual speed, which follows its target within the youBot's
    /// acceleration limit; the arm and the Hokuyo joints hold still).
    pub fn get_joint_velocity(&mut self, joint: i32, mode: OpMode) -> (ReturnCode, f64) {
        self.float(Call::GetJointVelocity { joint }, mode)
    }

    /// `[res, detectionState, auxData, auxPacketInfo] = simxReadVisionSensor(id, sensor, opmode)`:
    /// on `fastHokuyo_sensor1` or `_sensor2`, the detection state, every
    /// auxiliary value as one flat list (`auxData`) and the size of each
    /// packet (`auxPacketInfo`, `[15, 1370]`).
    ///
    /// The layout, as the TRS scene's fastHokuyo gives it (ULgRobotics/trs,
    /// `matlab/youbot_hokuyo.m` reads it so): values 0–14 are V-REP's
    /// default packet (min, max, mean of intensity, red, green, blue,
    /// depth); value 15 is the point count (342), 16 the height (1), then
    /// 342 quadruples (x, y, z, distance) in the sensor frame, distance in
    /// metres from the sensor origin, 5.0 where nothing was hit within 5 m
    /// (`youbot_hokuyo` calls a point a contact when distance < 4.9999).
    ///
    /// The sensors have no data until the integer signal
    /// `handle_xy_sensor` is 1 (one scan) or 2 (a scan every step), as in
    /// the TRS scene's Hokuyo script; until then the read is a remote
    /// error (8) that says so. [`youbot_hokuyo_init`](crate::trs::youbot_hokuyo_init)
    /// sets it to 2.
    pub fn read_vision_sensor(
        &mut self,
        sensor: i32,
        mode: OpMode,
    ) -> (ReturnCode, bool, Vec<f32>, Vec<i32>) {
        match self.call(Call::ReadVisionSensor { sensor }, mode) {
            (rc, Some(Value::Vision { detection, packets })) => {
                let sizes = packets.iter().map(|p| p.len() as i32).collect();
                let mut aux = Vec::with_capacity(packets.iter().map(PackedF32s::len).sum());
                for p in &packets {
                    aux.extend(p.iter());
                }
                (rc, detection, aux, sizes)
            }
            (rc, _) => (wrong_kind(rc, mode), false, Vec::new(), Vec::new()),
        }
    }

    /// No remApi counterpart (simx's own `simxReadHokuyo`): the whole
    /// latest scan of the Hokuyo `sensor` (either of its two sensors)
    /// belongs to, as a [`HokuyoScan`]: 684 ranges in one counter-clockwise
    /// sweep and their world points, in f64, without the TRS transforms.
    /// Needs `handle_xy_sensor` as [`Simx::read_vision_sensor`] does.
    pub fn read_hokuyo(&mut self, sensor: i32, mode: OpMode) -> (ReturnCode, Option<HokuyoScan>) {
        match self.call(Call::ReadHokuyo { sensor }, mode) {
            (rc, Some(Value::Hokuyo(s))) => (rc, Some(s)),
            (rc, _) => (wrong_kind(rc, mode), None),
        }
    }

    /// `res = simxStartSimulation(id, opmode)`.
    pub fn start_simulation(&mut self, mode: OpMode) -> ReturnCode {
        self.call(Call::StartSimulation, mode).0
    }

    /// `res = simxPauseSimulation(id, opmode)`.
    pub fn pause_simulation(&mut self, mode: OpMode) -> ReturnCode {
        self.call(Call::PauseSimulation, mode).0
    }

    /// `res = simxStopSimulation(id, opmode)`: the scene returns to its
    /// initial state (poses, signals, the seed), as in V-REP.
    pub fn stop_simulation(&mut self, mode: OpMode) -> ReturnCode {
        self.call(Call::StopSimulation, mode).0
    }

    /// `res = simxSynchronous(id, enable)` (blocking): in synchronous mode
    /// the world steps only when this client (and every other synchronous
    /// one, under `--sync all`) has triggered.
    pub fn synchronous(&mut self, enable: bool) -> ReturnCode {
        self.call(Call::Synchronous { enable }, OpMode::OneshotWait)
            .0
    }

    /// `res = simxSynchronousTrigger(id)` (blocking): returns once the step
    /// it enabled has run, with that step's stream values, so buffer reads
    /// right after it are post-step (see [`crate::remote`]). A remote error
    /// (8) without `synchronous(true)` or a running simulation, with the
    /// reason in [`Simx::last_failure`].
    ///
    /// ```no_run
    /// # let mut simx = simx_client::Simx::start("127.0.0.1:19998", true, std::time::Duration::from_secs(5), "doc")?;
    /// use simx_client::{trs::vrchk, OpMode};
    ///
    /// vrchk(simx.synchronous(true), false, "simxSynchronous")?;
    /// vrchk(simx.start_simulation(OpMode::OneshotWait), false, "simxStartSimulation")?;
    /// for _ in 0..20 {
    ///     vrchk(simx.synchronous_trigger(), false, "simxSynchronousTrigger")?;
    /// }
    /// println!("simulation time {} ms", simx.get_last_cmd_time());
    /// # Ok::<(), simx_client::ClientError>(())
    /// ```
    pub fn synchronous_trigger(&mut self) -> ReturnCode {
        self.call(Call::SynchronousTrigger, OpMode::OneshotWait).0
    }

    /// `[res, pingTime] = simxGetPingTime(id)`: one blocking round trip
    /// (which also sends the outbox), and its duration in milliseconds.
    pub fn get_ping_time(&mut self) -> (ReturnCode, f64) {
        let t = Instant::now();
        let rc = self.call(Call::Ping, OpMode::OneshotWait).0;
        (rc, t.elapsed().as_secs_f64() * 1000.0)
    }

    /// No remApi counterpart (simx's own): the world digest after the
    /// latest step and that step's number, for determinism checks.
    pub fn get_digest(&mut self, mode: OpMode) -> (ReturnCode, u64, u64) {
        match self.call(Call::GetDigest, mode) {
            (rc, Some(Value::Digest { step, digest })) => (rc, step, digest),
            (rc, _) => (wrong_kind(rc, mode), 0, 0),
        }
    }

    /// No remApi counterpart (simx's own, blocking): how many contacts the
    /// robot whose part `robot` is has had with walls, obstacles and other robots.
    pub fn get_collision_count(&mut self, robot: i32) -> (ReturnCode, i32) {
        match self.call(Call::GetCollisionCount { robot }, OpMode::OneshotWait) {
            (rc, Some(Value::Int(n))) => (rc, n),
            (rc, _) => (wrong_kind(rc, OpMode::OneshotWait), 0),
        }
    }

    /// No remApi counterpart (simx's own, blocking): claim a robot's
    /// joints for this client, so that another client's drive commands to
    /// them are refused (a remote error naming the owner).
    pub fn claim_robot(&mut self, robot: i32) -> ReturnCode {
        self.call(Call::ClaimRobot { robot }, OpMode::OneshotWait).0
    }

    /// No remApi counterpart (simx's own, blocking): release a claim made
    /// by [`Simx::claim_robot`].
    pub fn release_robot(&mut self, robot: i32) -> ReturnCode {
        self.call(Call::ReleaseRobot { robot }, OpMode::OneshotWait)
            .0
    }
}
