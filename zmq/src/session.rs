//! Clients by uuid, as CoppeliaSim's add-on keeps them (`allClients`,
//! keyed by the `uuid` of every request): each has its stepping level, its
//! idle time-out, and here also the connections it has used.

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

/// A client session (one uuid); the listener maps each to one native simx client.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SessionId(pub u64);

/// One TCP connection of the listener (a REQ socket).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ConnectionId(pub u64);

/// What the listener must tell the simulation about sessions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SessionEvent {
    /// A new uuid: register a native client for it before running its calls.
    Opened {
        /// The session.
        id: SessionId,
        /// Its uuid, for logs.
        uuid: String,
    },
    /// The session ended (`_*end*_`, idle time-out, or its last connection
    /// closed): remove its native client, which also takes it out of the
    /// lockstep barrier.
    Closed {
        /// The session.
        id: SessionId,
        /// Why, for logs.
        why: &'static str,
    },
}

/// Bounds on sessions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SessionLimits {
    /// Most sessions at once (simx serves at most 1,024 native connections).
    pub max_sessions: usize,
    /// Most distinct uuids one connection may use (a client has one; the
    /// cap stops one connection from filling the table).
    pub max_uuids_per_connection: usize,
    /// Idle time-out of a client that does not ask for one (CoppeliaSim's 600 s).
    pub default_timeout: Duration,
}

impl Default for SessionLimits {
    fn default() -> Self {
        SessionLimits {
            max_sessions: 1024,
            max_uuids_per_connection: 8,
            default_timeout: Duration::from_secs(600),
        }
    }
}

/// One client's state.
#[derive(Debug, Clone)]
pub(crate) struct Session {
    pub(crate) id: SessionId,
    /// `sim.setStepping` nests like a counter; > 0 means the client holds the barrier.
    pub(crate) stepping: u32,
    /// The connection whose `sim.step` is under way: no other call of this
    /// session runs until it is answered.
    pub(crate) stepping_call: Option<ConnectionId>,
    pub(crate) last_active: Instant,
    pub(crate) timeout: Duration,
    pub(crate) connections: BTreeSet<ConnectionId>,
}

/// Why a session could not be found or made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Refusal {
    Full(usize),
    TooManyUuids(usize),
}

impl Refusal {
    pub(crate) fn message(&self) -> String {
        match self {
            Refusal::Full(max) => format!("simx serves at most {max} clients at once"),
            Refusal::TooManyUuids(max) => {
                format!("one connection may carry at most {max} client uuids")
            }
        }
    }
}

/// Every session, by uuid.
#[derive(Debug, Default)]
pub(crate) struct Sessions {
    by_uuid: BTreeMap<String, Session>,
    uuids: BTreeMap<SessionId, String>,
    per_connection: BTreeMap<ConnectionId, BTreeSet<String>>,
    next_id: u64,
    events: Vec<SessionEvent>,
}

impl Sessions {
    /// The session of `uuid`, made on its first request; its idle clock restarts.
    pub(crate) fn touch(
        &mut self,
        uuid: &str,
        conn: ConnectionId,
        timeout: Option<Duration>,
        limits: &SessionLimits,
        now: Instant,
    ) -> Result<SessionId, Refusal> {
        let used = self.per_connection.get(&conn);
        if !used.is_some_and(|u| u.contains(uuid))
            && used.map_or(0, BTreeSet::len) >= limits.max_uuids_per_connection
        {
            return Err(Refusal::TooManyUuids(limits.max_uuids_per_connection));
        }
        if !self.by_uuid.contains_key(uuid) {
            if self.by_uuid.len() >= limits.max_sessions {
                return Err(Refusal::Full(limits.max_sessions));
            }
            self.open(uuid, timeout.unwrap_or(limits.default_timeout), now);
        }
        self.per_connection
            .entry(conn)
            .or_default()
            .insert(uuid.to_string());
        let s = self.by_uuid.get_mut(uuid).ok_or(Refusal::Full(0))?;
        s.connections.insert(conn);
        s.last_active = now;
        Ok(s.id)
    }

    fn open(&mut self, uuid: &str, timeout: Duration, now: Instant) {
        let id = SessionId(self.next_id);
        self.next_id += 1;
        self.by_uuid.insert(
            uuid.to_string(),
            Session {
                id,
                stepping: 0,
                stepping_call: None,
                last_active: now,
                timeout,
                connections: BTreeSet::new(),
            },
        );
        self.uuids.insert(id, uuid.to_string());
        self.events.push(SessionEvent::Opened {
            id,
            uuid: uuid.to_string(),
        });
    }

    /// The session of `uuid`, if it has one.
    pub(crate) fn id_of(&self, uuid: &str) -> Option<SessionId> {
        self.by_uuid.get(uuid).map(|s| s.id)
    }

    pub(crate) fn get(&self, id: SessionId) -> Option<&Session> {
        self.by_uuid.get(self.uuids.get(&id)?)
    }

    pub(crate) fn get_mut(&mut self, id: SessionId) -> Option<&mut Session> {
        self.by_uuid.get_mut(self.uuids.get(&id)?)
    }

    /// Every session, in uuid order.
    pub(crate) fn iter_mut(&mut self) -> impl Iterator<Item = &mut Session> {
        self.by_uuid.values_mut()
    }

    pub(crate) fn len(&self) -> usize {
        self.by_uuid.len()
    }

    /// End a session.
    pub(crate) fn close(&mut self, id: SessionId, why: &'static str) {
        let Some(uuid) = self.uuids.remove(&id) else {
            return;
        };
        if let Some(s) = self.by_uuid.remove(&uuid) {
            for conn in s.connections {
                if let Some(set) = self.per_connection.get_mut(&conn) {
                    set.remove(&uuid);
                }
            }
        }
        self.events.push(SessionEvent::Closed { id, why });
    }

    /// A connection closed: sessions it was the last connection of end; a
    /// `sim.step` it was waiting in is forgotten.
    pub(crate) fn disconnect(&mut self, conn: ConnectionId) {
        let uuids = self.per_connection.remove(&conn).unwrap_or_default();
        let mut orphans = Vec::new();
        for uuid in uuids {
            if let Some(s) = self.by_uuid.get_mut(&uuid) {
                s.connections.remove(&conn);
                if s.stepping_call == Some(conn) {
                    s.stepping_call = None;
                }
                if s.connections.is_empty() {
                    orphans.push(s.id);
                }
            }
        }
        for id in orphans {
            self.close(id, "its last connection closed");
        }
    }

    /// End the sessions idle for longer than their time-out (a session
    /// waiting in `sim.step` is not idle).
    pub(crate) fn evict_idle(&mut self, now: Instant) {
        let idle: Vec<SessionId> = self
            .by_uuid
            .values()
            .filter(|s| s.stepping_call.is_none() && now.duration_since(s.last_active) > s.timeout)
            .map(|s| s.id)
            .collect();
        for id in idle {
            self.close(id, "idle for longer than its time-out");
        }
    }

    /// When the next session would become idle, if any.
    pub(crate) fn next_idle_deadline(&self) -> Option<Instant> {
        self.by_uuid
            .values()
            .filter(|s| s.stepping_call.is_none())
            .map(|s| s.last_active + s.timeout)
            .min()
    }

    pub(crate) fn take_events(&mut self) -> Vec<SessionEvent> {
        std::mem::take(&mut self.events)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> SessionLimits {
        SessionLimits {
            max_sessions: 3,
            max_uuids_per_connection: 2,
            default_timeout: Duration::from_secs(600),
        }
    }

    #[test]
    fn a_uuid_is_one_session_across_connections() {
        let mut s = Sessions::default();
        let now = Instant::now();
        let a = s
            .touch("u1", ConnectionId(1), None, &limits(), now)
            .unwrap();
        let b = s
            .touch("u1", ConnectionId(2), None, &limits(), now)
            .unwrap();
        assert_eq!(a, b);
        assert_eq!(
            s.take_events(),
            vec![SessionEvent::Opened {
                id: a,
                uuid: "u1".into()
            }]
        );
        s.disconnect(ConnectionId(1));
        assert!(s.take_events().is_empty(), "one connection is left");
        s.disconnect(ConnectionId(2));
        assert_eq!(
            s.take_events(),
            vec![SessionEvent::Closed {
                id: a,
                why: "its last connection closed"
            }]
        );
        assert_eq!(s.len(), 0);
    }

    #[test]
    fn the_table_and_each_connection_are_bounded() {
        let mut s = Sessions::default();
        let now = Instant::now();
        s.touch("a", ConnectionId(1), None, &limits(), now).unwrap();
        s.touch("b", ConnectionId(1), None, &limits(), now).unwrap();
        assert_eq!(
            s.touch("c", ConnectionId(1), None, &limits(), now),
            Err(Refusal::TooManyUuids(2))
        );
        assert!(
            s.touch("a", ConnectionId(1), None, &limits(), now).is_ok(),
            "a known uuid is fine"
        );
        s.touch("c", ConnectionId(2), None, &limits(), now).unwrap();
        assert_eq!(
            s.touch("d", ConnectionId(3), None, &limits(), now),
            Err(Refusal::Full(3))
        );
    }

    #[test]
    fn idle_sessions_are_evicted_after_their_own_time_out() {
        let mut s = Sessions::default();
        let t0 = Instant::now();
        let short = s
            .touch(
                "short",
                ConnectionId(1),
                Some(Duration::from_secs(5)),
                &limits(),
                t0,
            )
            .unwrap();
        let long = s
            .touch("long", ConnectionId(2), None, &limits(), t0)
            .unwrap();
        s.take_events();
        assert_eq!(s.next_idle_deadline(), Some(t0 + Duration::from_secs(5)));
        s.evict_idle(t0 + Duration::from_secs(5));
        assert!(
            s.take_events().is_empty(),
            "exactly at the time-out is not past it"
        );
        s.evict_idle(t0 + Duration::from_secs(6));
        assert_eq!(
            s.take_events(),
            vec![SessionEvent::Closed {
                id: short,
                why: "idle for longer than its time-out"
            }]
        );
        s.get_mut(long).unwrap().stepping_call = Some(ConnectionId(2));
        s.evict_idle(t0 + Duration::from_secs(10_000));
        assert!(
            s.take_events().is_empty(),
            "a client waiting in sim.step is not idle"
        );
        assert_eq!(s.next_idle_deadline(), None);
    }

    #[test]
    fn closing_twice_reports_once() {
        let mut s = Sessions::default();
        let id = s
            .touch("u", ConnectionId(1), None, &limits(), Instant::now())
            .unwrap();
        s.take_events();
        s.close(id, "ended");
        s.close(id, "ended");
        assert_eq!(s.take_events().len(), 1);
        assert!(s.get(id).is_none());
    }
}
