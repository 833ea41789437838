//! The embedded store: session records and their event logs in redb.
//!
//! * table `sessions`: session id → prost-encoded [`Session`]
//! * table `events`: (session id, seq) → prost-encoded [`SessionEvent`]
//!
//! Writes from running sessions go through a [`StoreWriter`] thread that
//! commits them in batches, so the run never waits for an fsync.

use std::path::Path;
use std::sync::Arc;
use std::sync::mpsc;

use dynmesh_proto::v1::{Session, SessionEvent, SessionState, StateChanged, session_event};
use prost::Message;
use redb::{Database, ReadableDatabase, ReadableTable, TableDefinition};

const SESSIONS: TableDefinition<&str, &[u8]> = TableDefinition::new("sessions");
const EVENTS: TableDefinition<(&str, u64), &[u8]> = TableDefinition::new("events");

/// A failure of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("store: {0}")]
    Db(#[from] redb::Error),
    #[error("store: corrupt record {key}: {source}")]
    Decode {
        key: String,
        source: prost::DecodeError,
    },
    #[error("store: the writer thread has stopped")]
    WriterGone,
}

macro_rules! from_redb {
    ($($t:ty),*) => {$(
        impl From<$t> for StoreError {
            fn from(e: $t) -> Self { StoreError::Db(e.into()) }
        }
    )*};
}
from_redb!(
    redb::DatabaseError,
    redb::TransactionError,
    redb::TableError,
    redb::StorageError,
    redb::CommitError
);

/// Milliseconds since the Unix epoch.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_millis()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

/// The redb database of sessions and events.
pub struct Store {
    db: Database,
}

impl Store {
    /// Opens (or creates) the database and makes sure both tables exist.
    /// A database still held by this process (a daemon that is just
    /// stopping) is retried for up to 5 s.
    pub fn open(path: &Path) -> Result<Store, StoreError> {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(5);
        let db = loop {
            match Database::create(path) {
                Ok(db) => break db,
                Err(redb::DatabaseError::DatabaseAlreadyOpen)
                    if std::time::Instant::now() < deadline =>
                {
                    std::thread::sleep(std::time::Duration::from_millis(50));
                }
                Err(e) => return Err(e.into()),
            }
        };
        let txn = db.begin_write()?;
        {
            txn.open_table(SESSIONS)?;
            txn.open_table(EVENTS)?;
        }
        txn.commit()?;
        Ok(Store { db })
    }

    /// Marks every session that was queued or running as INTERRUPTED (the
    /// daemon stopped under it) and appends the state change to its log.
    /// Returns the ids that were marked.
    pub fn mark_interrupted(&self) -> Result<Vec<String>, StoreError> {
        let stale: Vec<Session> = self
            .list_sessions()?
            .into_iter()
            .filter(|s| matches!(s.state(), SessionState::Queued | SessionState::Running))
            .collect();
        let mut ids = Vec::new();
        if stale.is_empty() {
            return Ok(ids);
        }
        let txn = self.db.begin_write()?;
        {
            let mut sessions = txn.open_table(SESSIONS)?;
            let mut events = txn.open_table(EVENTS)?;
            for mut s in stale {
                let now = now_ms();
                // the last persisted event might be newer than last_seq if the record lagged
                let last = {
                    let mut r = events.range((s.id.as_str(), 0u64)..=(s.id.as_str(), u64::MAX))?;
                    match r.next_back() {
                        Some(item) => item?.0.value().1,
                        None => 0,
                    }
                };
                let seq = last.max(s.last_seq) + 1;
                let ev = SessionEvent {
                    seq,
                    time_unix_ms: now,
                    payload: Some(session_event::Payload::State(StateChanged {
                        state: SessionState::Interrupted as i32,
                        message: "the daemon stopped while the session was queued or running"
                            .into(),
                    })),
                };
                events.insert((s.id.as_str(), seq), ev.encode_to_vec().as_slice())?;
                s.set_state(SessionState::Interrupted);
                s.last_seq = seq;
                s.updated_unix_ms = now;
                for sc in &mut s.scenes {
                    if sc.status == "running" || sc.status == "pending" {
                        sc.status = "interrupted".into();
                    }
                }
                sessions.insert(s.id.as_str(), s.encode_to_vec().as_slice())?;
                ids.push(s.id.clone());
            }
        }
        txn.commit()?;
        Ok(ids)
    }

    /// Writes one session record.
    pub fn put_session(&self, s: &Session) -> Result<(), StoreError> {
        self.write_batch(std::slice::from_ref(s), &[])
    }

    /// Appends events of one session.
    pub fn append_events(&self, id: &str, evs: &[SessionEvent]) -> Result<(), StoreError> {
        let batch: Vec<(String, SessionEvent)> =
            evs.iter().map(|e| (id.to_owned(), e.clone())).collect();
        self.write_batch(&[], &batch)
    }

    /// Writes session records and events in one transaction.
    pub fn write_batch(
        &self,
        sessions: &[Session],
        events: &[(String, SessionEvent)],
    ) -> Result<(), StoreError> {
        let txn = self.db.begin_write()?;
        {
            let mut st = txn.open_table(SESSIONS)?;
            for s in sessions {
                st.insert(s.id.as_str(), s.encode_to_vec().as_slice())?;
            }
            let mut et = txn.open_table(EVENTS)?;
            for (id, e) in events {
                et.insert((id.as_str(), e.seq), e.encode_to_vec().as_slice())?;
            }
        }
        txn.commit()?;
        Ok(())
    }

    /// One session record.
    pub fn get_session(&self, id: &str) -> Result<Option<Session>, StoreError> {
        let txn = self.db.begin_read()?;
        let t = txn.open_table(SESSIONS)?;
        match t.get(id)? {
            Some(v) => Session::decode(v.value())
                .map(Some)
                .map_err(|source| StoreError::Decode {
                    key: id.to_owned(),
                    source,
                }),
            None => Ok(None),
        }
    }

    /// Every session record, in no particular order.
    pub fn list_sessions(&self) -> Result<Vec<Session>, StoreError> {
        let txn = self.db.begin_read()?;
        let t = txn.open_table(SESSIONS)?;
        let mut out = Vec::new();
        for item in t.iter()? {
            let (k, v) = item?;
            let s = Session::decode(v.value()).map_err(|source| StoreError::Decode {
                key: k.value().to_owned(),
                source,
            })?;
            out.push(s);
        }
        Ok(out)
    }

    /// The events of a session with `seq >= from_seq`, in order.
    pub fn events(&self, id: &str, from_seq: u64) -> Result<Vec<SessionEvent>, StoreError> {
        let txn = self.db.begin_read()?;
        let t = txn.open_table(EVENTS)?;
        let mut out = Vec::new();
        for item in t.range((id, from_seq)..=(id, u64::MAX))? {
            let (k, v) = item?;
            let e = SessionEvent::decode(v.value()).map_err(|source| StoreError::Decode {
                key: format!("{}#{}", k.value().0, k.value().1),
                source,
            })?;
            out.push(e);
        }
        Ok(out)
    }
}

enum WriteOp {
    Session(Box<Session>),
    Event(String, Box<SessionEvent>),
    Flush(tokio::sync::oneshot::Sender<()>),
}

/// Commits session records and events on a background thread, in batches.
/// Order is preserved; [`flush`](Self::flush) waits until everything sent
/// before it is committed.
#[derive(Clone)]
pub struct StoreWriter {
    tx: mpsc::Sender<WriteOp>,
}

impl StoreWriter {
    pub fn spawn(store: Arc<Store>) -> std::io::Result<StoreWriter> {
        let (tx, rx) = mpsc::channel::<WriteOp>();
        std::thread::Builder::new()
            .name("dynmeshd-store".into())
            .spawn(move || writer_loop(&store, &rx))?;
        Ok(StoreWriter { tx })
    }

    pub fn put_session(&self, s: &Session) {
        if self.tx.send(WriteOp::Session(Box::new(s.clone()))).is_err() {
            tracing::error!(session = %s.id, "store writer has stopped; session record not saved");
        }
    }

    pub fn append_event(&self, id: &str, e: &SessionEvent) {
        if self
            .tx
            .send(WriteOp::Event(id.to_owned(), Box::new(e.clone())))
            .is_err()
        {
            tracing::error!(session = %id, seq = e.seq, "store writer has stopped; event not saved");
        }
    }

    /// Waits until every write sent before this call is committed.
    pub async fn flush(&self) -> Result<(), StoreError> {
        let (tx, rx) = tokio::sync::oneshot::channel();
        self.tx
            .send(WriteOp::Flush(tx))
            .map_err(|_| StoreError::WriterGone)?;
        rx.await.map_err(|_| StoreError::WriterGone)
    }
}

fn writer_loop(store: &Store, rx: &mpsc::Receiver<WriteOp>) {
    const MAX_BATCH: usize = 4096;
    while let Ok(first) = rx.recv() {
        let mut ops = vec![first];
        while ops.len() < MAX_BATCH {
            match rx.try_recv() {
                Ok(op) => ops.push(op),
                Err(_) => break,
            }
        }
        let mut sessions: Vec<Session> = Vec::new();
        let mut events: Vec<(String, SessionEvent)> = Vec::new();
        let mut acks = Vec::new();
        for op in ops {
            match op {
                WriteOp::Session(s) => {
                    // only the newest record of each session in a batch matters
                    if let Some(old) = sessions.iter_mut().find(|o| o.id == s.id) {
                        *old = *s;
                    } else {
                        sessions.push(*s);
                    }
                }
                WriteOp::Event(id, e) => events.push((id, *e)),
                WriteOp::Flush(ack) => acks.push(ack),
            }
        }
        let result = if sessions.is_empty() && events.is_empty() {
            Ok(())
        } else {
            store.write_batch(&sessions, &events)
        };
        if let Err(e) = result {
            tracing::error!(error = %e, sessions = sessions.len(), events = events.len(), "store write failed");
        }
        for a in acks {
            let _ = a.send(());
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_proto::v1::{LogLine, SessionKind};

    fn session(id: &str, state: SessionState) -> Session {
        let mut s = Session {
            id: id.into(),
            label: "t".into(),
            created_unix_ms: 5,
            ..Default::default()
        };
        s.set_kind(SessionKind::Analysis);
        s.set_state(state);
        s
    }

    fn log_event(seq: u64) -> SessionEvent {
        SessionEvent {
            seq,
            time_unix_ms: 7,
            payload: Some(session_event::Payload::Log(LogLine {
                level: "info".into(),
                message: format!("line {seq}"),
                scene: String::new(),
            })),
        }
    }

    #[test]
    fn round_trip_survives_reopen_and_running_becomes_interrupted() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("dynmesh.redb");
        {
            let store = Store::open(&path).unwrap();
            let mut done = session("done", SessionState::Completed);
            done.last_seq = 3;
            let mut running = session("running", SessionState::Running);
            running.last_seq = 2;
            store.put_session(&done).unwrap();
            store.put_session(&running).unwrap();
            store
                .append_events("done", &[log_event(1), log_event(2), log_event(3)])
                .unwrap();
            store
                .append_events("running", &[log_event(1), log_event(2)])
                .unwrap();
            // a neighbouring id must not leak into the range
            store.append_events("done2", &[log_event(1)]).unwrap();
        }
        let store = Store::open(&path).unwrap();
        let marked = store.mark_interrupted().unwrap();
        assert_eq!(marked, vec!["running".to_owned()]);
        let done = store.get_session("done").unwrap().unwrap();
        assert_eq!(done.state(), SessionState::Completed);
        assert_eq!(done.label, "t");
        let evs = store.events("done", 2).unwrap();
        assert_eq!(evs.iter().map(|e| e.seq).collect::<Vec<_>>(), vec![2, 3]);
        assert_eq!(evs[0], log_event(2));
        let r = store.get_session("running").unwrap().unwrap();
        assert_eq!(r.state(), SessionState::Interrupted);
        assert_eq!(r.last_seq, 3);
        let evs = store.events("running", 0).unwrap();
        assert_eq!(evs.len(), 3);
        match &evs[2].payload {
            Some(session_event::Payload::State(s)) => {
                assert_eq!(s.state(), SessionState::Interrupted)
            }
            other => panic!("unexpected {other:?}"),
        }
        assert_eq!(store.list_sessions().unwrap().len(), 2);
        assert!(store.get_session("nope").unwrap().is_none());
        // nothing more to mark the second time
        assert!(store.mark_interrupted().unwrap().is_empty());
    }

    #[tokio::test]
    async fn writer_batches_and_flushes() {
        let dir = tempfile::tempdir().unwrap();
        let store = Arc::new(Store::open(&dir.path().join("db.redb")).unwrap());
        let w = StoreWriter::spawn(store.clone()).unwrap();
        let mut s = session("a", SessionState::Running);
        for seq in 1..=500 {
            w.append_event("a", &log_event(seq));
            s.last_seq = seq;
            w.put_session(&s);
        }
        w.flush().await.unwrap();
        assert_eq!(store.events("a", 1).unwrap().len(), 500);
        assert_eq!(store.get_session("a").unwrap().unwrap().last_seq, 500);
    }
}
