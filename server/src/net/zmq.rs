//! CoppeliaSim's ZMQ remote API (`simx_zmq`): ZMTP 3 over TCP from REQ
//! peers, CBOR requests naming their client by a uuid.
//!
//! The core reads ZMTP frames ([`ZmtpFraming`]: the 64-byte greeting, then
//! each frame by its header) with its limits, memory and deadlines; the
//! crate's codec checks and assembles them. A client is a uuid, not a
//! connection: the listener's [`Hub`] keeps the sessions, and each session
//! is one simulation client ([`ClientSession`]), registered when the hub
//! opens it and dropped when the hub closes it (`_*end*_`, its idle
//! time-out, its last connection gone, or the simulation dropping it).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use simx_protocol::{Command, WireMode};
use simx_zmq::zmtp::frame::{encode_frame, parse_header};
use simx_zmq::zmtp::greeting::{check_prefix, encode_greeting, GREETING_LEN};
use simx_zmq::zmtp::{split_request, Codec, Event, PeerInfo, Role, ZmtpLimits};
use simx_zmq::{
    ConnectionId, Hub, HubConfig, NativeAnswer, NativeWork, ObjectNode, ObjectTree, Outcome,
    SessionEvent, SessionId,
};
use tracing::info;

use super::core::{Connection, Core, Farewell, Protocol, Refusal};
use super::reader::Framing;
use crate::error::{Error, Result};
use crate::sim::{Answer, ClientSession};
use crate::world::objects::{object_table, ObjectKind};

/// How often a connection ends the sessions idle past their time-out.
const EVICT_EVERY: Duration = Duration::from_secs(1);

/// The ZMQ remote API's listener: one hub for all its connections.
pub(crate) struct Zmq {
    shared: Arc<Shared>,
}

/// The hub and the simulation clients of its sessions.
struct Shared {
    hub: Mutex<Hub>,
    clients: Mutex<BTreeMap<SessionId, Arc<ClientSession>>>,
}

impl Zmq {
    /// A listener over `scene`'s objects.
    pub(crate) fn new(scene: &simx_scenes::Scene) -> Result<Zmq> {
        let tree = object_tree(scene)?;
        let hub = Hub::new(tree, HubConfig::new(scene.time_step));
        Ok(Zmq {
            shared: Arc::new(Shared {
                hub: Mutex::new(hub),
                clients: Mutex::new(BTreeMap::new()),
            }),
        })
    }
}

/// The scene's objects as CoppeliaSim's tree: each robot's first object a
/// model root with its parts as children; obstacles and dummies roots.
fn object_tree(scene: &simx_scenes::Scene) -> Result<ObjectTree> {
    let mut root_of = BTreeMap::new();
    let mut nodes = Vec::new();
    for (handle, object) in object_table(scene).into_iter().enumerate() {
        let handle =
            i32::try_from(handle).map_err(|_| Error::Protocol("too many objects".into()))?;
        let node = match object.kind {
            ObjectKind::RobotPart { robot, .. } => match root_of.get(&robot) {
                Some(&root) => ObjectNode::child(handle, object.name, root),
                None => {
                    root_of.insert(robot, handle);
                    ObjectNode::model(handle, object.name)
                }
            },
            _ => ObjectNode::root(handle, object.name),
        };
        nodes.push(node);
    }
    ObjectTree::new(nodes).map_err(|e| Error::Protocol(format!("the scene's object tree: {e}")))
}

/// ZMTP's byte stream cut into units the codec takes whole: the greeting,
/// then one frame (header and body) at a time.
pub(crate) struct ZmtpFraming {
    codec: Codec,
    greeted: bool,
}

/// What one unit did: the event it completed, and bytes to send (our
/// READY, a PONG).
pub(crate) struct ZmtpIn {
    event: Option<Event>,
    output: Vec<u8>,
}

impl Framing for ZmtpFraming {
    type Frame = ZmtpIn;

    fn frame_size(&self, buffered: &[u8]) -> Result<Option<usize>> {
        if !self.greeted {
            check_prefix(buffered).map_err(zmq_error)?;
            return Ok(Some(GREETING_LEN));
        }
        Ok(parse_header(buffered).map_err(zmq_error)?.map(|h| {
            usize::try_from(h.size)
                .ok()
                .and_then(|size| size.checked_add(h.header_len))
                .unwrap_or(usize::MAX)
        }))
    }

    fn decode(&mut self, frame: &[u8]) -> Result<ZmtpIn> {
        let mut input = frame.to_vec();
        let event = self.codec.decode(&mut input).map_err(zmq_error)?;
        self.greeted = true;
        if !input.is_empty() {
            return Err(Error::Protocol(
                "a ZMTP unit the codec did not take whole".into(),
            ));
        }
        Ok(ZmtpIn {
            event,
            output: self.codec.take_output(),
        })
    }
}

fn zmq_error(e: simx_zmq::Error) -> Error {
    Error::Protocol(e.to_string())
}

impl Protocol for Zmq {
    type Framing = ZmtpFraming;
    type Greeting = PeerInfo;

    fn name(&self) -> &'static str {
        "zmq"
    }

    fn framing(&self) -> ZmtpFraming {
        let mut codec = Codec::new(Role::Rep, ZmtpLimits::default());
        // The greeting it queued is sent by `handshake`, before any read.
        codec.take_output();
        ZmtpFraming {
            codec,
            greeted: false,
        }
    }

    async fn handshake(
        &self,
        conn: &mut Connection<ZmtpFraming>,
    ) -> Result<Option<PeerInfo>, Refusal> {
        // libzmq waits for our signature before it sends all of its greeting.
        conn.writer
            .write_all(&encode_greeting(false))
            .await
            .map_err(Refusal::Failed)?;
        loop {
            let unit = match conn.reader.next().await {
                Ok(Some(incoming)) => incoming.frame,
                Ok(None) => return Ok(None),
                Err(e) => return Err(Refusal::Failed(e)),
            };
            write_output(conn, &unit.output)
                .await
                .map_err(Refusal::Failed)?;
            match unit.event {
                Some(Event::Ready(peer)) => return Ok(Some(peer)),
                Some(Event::Message(_)) => {
                    return Err(Refusal::Refused("a message before READY".into()))
                }
                None => {}
            }
        }
    }

    async fn serve(&self, mut conn: Connection<ZmtpFraming>, peer: PeerInfo) -> Result<()> {
        let limits = ZmtpLimits::default();
        conn.admit(limits.max_frame + 9);
        info!(socket = %peer.socket_type, peer = %conn.peer, "zmq handshake done");
        let id = self.shared.hub().connect();
        let result = serve_requests(&self.shared, &mut conn, id).await;
        let mut hub = self.shared.hub();
        hub.disconnect(id);
        self.shared.apply(&mut hub, conn.core());
        result
    }

    fn farewell(&self, _farewell: Farewell<'_>) -> Option<Vec<u8>> {
        // ZMTP has an ERROR command only after a greeting; close without a word.
        None
    }
}

async fn write_output(conn: &mut Connection<ZmtpFraming>, bytes: &[u8]) -> Result<()> {
    if bytes.is_empty() {
        return Ok(());
    }
    conn.writer.write_all(bytes).await
}

/// Requests in, replies out, until the peer leaves or the server stops.
async fn serve_requests(
    shared: &Shared,
    conn: &mut Connection<ZmtpFraming>,
    id: ConnectionId,
) -> Result<()> {
    let mut evict = tokio::time::interval(EVICT_EVERY);
    let mut stop = conn.stop.clone();
    loop {
        conn.spin_if_alone();
        let incoming = tokio::select! {
            f = conn.reader.next() => f?,
            _ = evict.tick() => {
                let mut hub = shared.hub();
                hub.evict_idle(Instant::now());
                shared.apply(&mut hub, conn.core());
                continue;
            }
            _ = stop.stopped() => return Ok(()),
        };
        let Some(incoming) = incoming else {
            return Ok(());
        };
        write_output(conn, &incoming.frame.output).await?;
        let Some(Event::Message(frames)) = incoming.frame.event else {
            continue;
        };
        let (envelope, body) = split_request(frames).map_err(zmq_error)?;
        let reply = answer(shared, conn, id, &body).await;
        let mut out = Vec::with_capacity(reply.len() + 16);
        let frames = envelope.reply_frames(&reply);
        for (i, frame) in frames.iter().enumerate() {
            encode_frame(&mut out, i + 1 < frames.len(), false, frame);
        }
        conn.writer.write_all(&out).await?;
    }
}

/// The reply to one request body, after whatever native calls it takes.
async fn answer(
    shared: &Shared,
    conn: &Connection<ZmtpFraming>,
    id: ConnectionId,
    body: &[u8],
) -> Vec<u8> {
    let mut outcome = {
        let mut hub = shared.hub();
        let o = hub.handle(id, body, Instant::now());
        shared.apply(&mut hub, conn.core());
        o
    };
    loop {
        match outcome {
            Outcome::Reply(bytes) => return bytes,
            Outcome::Native(work) => outcome = run_native(shared, conn, work).await,
        }
    }
}

/// Submit a hub's native work, wait for its answer, and resume the call.
async fn run_native(shared: &Shared, conn: &Connection<ZmtpFraming>, work: NativeWork) -> Outcome {
    if !work.delay.is_zero() {
        tokio::time::sleep(work.delay).await;
    }
    let session = work.session;
    let submitted = {
        // Under the hub lock, so that nothing is submitted in between.
        let _hub = shared.hub();
        let clients = shared.clients();
        let mine = clients
            .get(&session)
            .map(|c| (c.clone(), c.send(commands(work.calls))));
        for (other, calls) in work.others {
            if let Some(c) = clients.get(&other) {
                // Answers ignored: the hub only needs them to reach the simulation first.
                drop(c.send(commands(calls)));
            }
        }
        mine
    };
    let mut stop = conn.stop.clone();
    let answer = match submitted {
        None => NativeAnswer::Failed("this client's session has ended".into()),
        Some((client, answer)) => tokio::select! {
            a = answer => native_answer(a),
            _ = client.dropped() => NativeAnswer::Failed("dropped by the server: no sim.step within the client time-out".into()),
            _ = stop.stopped() => NativeAnswer::Failed("the server is shutting down".into()),
        },
    };
    let mut hub = shared.hub();
    if matches!(answer, NativeAnswer::Failed(_)) {
        hub.close_session(session);
    }
    let out = hub.resume(work.pending, &answer, Instant::now());
    shared.apply(&mut hub, conn.core());
    out
}

fn commands(calls: Vec<simx_protocol::Call>) -> Vec<Command> {
    calls
        .into_iter()
        .map(|call| Command {
            call,
            mode: WireMode::Once,
        })
        .collect()
}

fn native_answer(answer: Answer) -> NativeAnswer {
    match answer {
        Answer::Reply(b) => NativeAnswer::Reply(simx_protocol::Reply {
            seq: 0,
            header: b.header,
            results: b.results,
            streams: b.streams,
        }),
        Answer::Refused(why) => NativeAnswer::Failed(why),
        Answer::Shutdown => NativeAnswer::Failed("the server is shutting down".into()),
    }
}

impl Shared {
    fn hub(&self) -> MutexGuard<'_, Hub> {
        self.hub.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn clients(&self) -> MutexGuard<'_, BTreeMap<SessionId, Arc<ClientSession>>> {
        self.clients.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Register or drop one simulation client per session opened or
    /// closed; called with the hub locked, so in the hub's order.
    fn apply(&self, hub: &mut Hub, core: &Core) {
        for event in hub.take_events() {
            match event {
                SessionEvent::Opened { id, uuid } => {
                    let client = core.new_client_id();
                    match core.register(client, format!("zmq {uuid}")) {
                        Some(session) => {
                            self.clients().insert(id, Arc::new(session));
                        }
                        None => hub.close_session(id),
                    }
                }
                SessionEvent::Closed { id, why } => {
                    info!(session = id.0, %why, "zmq session ended");
                    self.clients().remove(&id);
                }
            }
        }
    }
}
