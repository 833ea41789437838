//! The session manager: creates sessions, runs them on blocking threads
//! (bounded by a semaphore), keeps each live session's state and event log in
//! memory, fans events out to watchers and persists everything through the
//! store writer.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use dynmesh_engine::{CancelToken, Event, Sink};
use dynmesh_proto::v1::{
    Artifact, CreateAnalysisRequest, CreateExperimentRequest, LogLine, MetricRow, Progress,
    SceneStatus, Session, SessionEvent, SessionKind, SessionState, StateChanged,
    create_analysis_request, create_experiment_request, session_event::Payload,
};
use tokio::sync::{Semaphore, broadcast, watch};

use crate::paths::{self, AllowedRoots, PathError};
use crate::runner::{
    AnalysisRunner, ConfigProblem, ConfigSource, PreparedAnalysis, PreparedExperiment, RunReport,
};
use crate::store::{Store, StoreError, StoreWriter, now_ms};

/// Capacity of each live session's broadcast channel; a watcher that falls
/// further behind catches up from the log.
const BROADCAST_CAPACITY: usize = 1024;

/// A failure of a manager operation; maps onto a gRPC status.
#[derive(Debug, thiserror::Error)]
pub enum ManagerError {
    #[error("session {0} not found")]
    NotFound(String),
    #[error("{message}")]
    InvalidArgument { field: String, message: String },
    #[error("{0}")]
    FailedPrecondition(String),
    #[error("{0}")]
    Unavailable(String),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<PathError> for ManagerError {
    fn from(e: PathError) -> Self {
        ManagerError::InvalidArgument {
            message: e.to_string(),
            field: e.field,
        }
    }
}

impl From<ConfigProblem> for ManagerError {
    fn from(e: ConfigProblem) -> Self {
        ManagerError::InvalidArgument {
            field: e.field.unwrap_or_else(|| "config".into()),
            message: e.message,
        }
    }
}

impl From<ManagerError> for tonic::Status {
    fn from(e: ManagerError) -> Self {
        match e {
            ManagerError::NotFound(_) => tonic::Status::not_found(e.to_string()),
            ManagerError::InvalidArgument { field, message } => {
                let mut s = tonic::Status::invalid_argument(message);
                if let Ok(v) = field.parse() {
                    s.metadata_mut().insert("dynmesh-field", v);
                }
                s
            }
            ManagerError::FailedPrecondition(m) => tonic::Status::failed_precondition(m),
            ManagerError::Unavailable(m) => tonic::Status::unavailable(m),
            ManagerError::Store(e) => tonic::Status::internal(e.to_string()),
            ManagerError::Internal(m) => tonic::Status::internal(m),
        }
    }
}

fn invalid(field: &str, message: impl Into<String>) -> ManagerError {
    let message = message.into();
    ManagerError::InvalidArgument {
        message: format!("{field}: {message}"),
        field: field.to_owned(),
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    match m.lock() {
        Ok(g) => g,
        Err(p) => p.into_inner(),
    }
}

/// Tunables of the manager.
#[derive(Debug, Clone)]
pub struct ManagerConfig {
    /// How many sessions run at once; the rest wait QUEUED.
    pub max_concurrent_runs: usize,
}

impl Default for ManagerConfig {
    fn default() -> Self {
        Self {
            max_concurrent_runs: 2,
        }
    }
}

struct StageInfo {
    started: Instant,
}

struct LiveState {
    session: Session,
    events: Vec<SessionEvent>,
    stages: HashMap<(String, String), StageInfo>,
}

/// A session that is queued or running (or just finishing).
pub(crate) struct Live {
    state: Mutex<LiveState>,
    tx: broadcast::Sender<SessionEvent>,
    cancel: CancelToken,
    /// Set when the daemon shuts down: the session ends INTERRUPTED.
    interrupt: AtomicBool,
    done: watch::Sender<bool>,
}

impl Live {
    fn snapshot(&self) -> Session {
        lock(&self.state).session.clone()
    }

    /// Applies `f` to the state and appends the payloads it returns as events,
    /// in order, under one lock (so seq order = broadcast order = store order).
    fn apply<F>(&self, writer: &StoreWriter, f: F)
    where
        F: FnOnce(&mut LiveState) -> Vec<Payload>,
    {
        let mut st = lock(&self.state);
        let payloads = f(&mut st);
        let now = now_ms();
        for p in payloads {
            let seq = st.session.last_seq + 1;
            let ev = SessionEvent {
                seq,
                time_unix_ms: now,
                payload: Some(p),
            };
            st.session.last_seq = seq;
            writer.append_event(&st.session.id, &ev);
            // no receivers is fine
            let _ = self.tx.send(ev.clone());
            st.events.push(ev);
        }
        st.session.updated_unix_ms = now;
        writer.put_session(&st.session);
    }
}

fn state_payload(state: SessionState, message: impl Into<String>) -> Payload {
    Payload::State(StateChanged {
        state: state as i32,
        message: message.into(),
    })
}

fn log_payload(level: &str, scene: &str, message: impl Into<String>) -> Payload {
    Payload::Log(LogLine {
        level: level.into(),
        message: message.into(),
        scene: scene.into(),
    })
}

fn scene_mut<'a>(session: &'a mut Session, name: &str) -> &'a mut SceneStatus {
    let idx = match session.scenes.iter().position(|s| s.scene == name) {
        Some(i) => i,
        None => {
            session.scenes.push(SceneStatus {
                scene: name.into(),
                status: "pending".into(),
                ..Default::default()
            });
            session.scenes.len() - 1
        }
    };
    &mut session.scenes[idx]
}

/// Turns one engine event into session updates and event payloads.
fn map_engine_event(st: &mut LiveState, out_root: &Path, ev: Event) -> Vec<Payload> {
    match ev {
        Event::StageStarted {
            scene,
            stage,
            total,
        } => {
            let sc = scene_mut(&mut st.session, &scene);
            sc.status = "running".into();
            sc.frames_total = total;
            sc.frames_done = 0;
            st.stages.insert(
                (scene.clone(), stage.clone()),
                StageInfo {
                    started: Instant::now(),
                },
            );
            vec![Payload::Progress(Progress {
                scene,
                stage,
                done: 0,
                total,
                eta_seconds: -1.0,
            })]
        }
        Event::Progress {
            scene,
            stage,
            done,
            total,
        } => {
            let sc = scene_mut(&mut st.session, &scene);
            if sc.status == "pending" {
                sc.status = "running".into();
            }
            sc.frames_done = done;
            sc.frames_total = total;
            let info = st
                .stages
                .entry((scene.clone(), stage.clone()))
                .or_insert_with(|| StageInfo {
                    started: Instant::now(),
                });
            let eta_seconds = if done > 0 && total >= done {
                let el = info.started.elapsed().as_secs_f64();
                el / done as f64 * (total - done) as f64
            } else {
                -1.0
            };
            vec![Payload::Progress(Progress {
                scene,
                stage,
                done,
                total,
                eta_seconds,
            })]
        }
        Event::SimProgress {
            scene,
            time,
            total_time,
            steps_per_second,
            step,
            ..
        } => {
            // Simulation time as per-mille of the duration.
            let total = 1000u64;
            let done = if total_time > 0.0 {
                ((time / total_time).clamp(0.0, 1.0) * 1000.0).round() as u64
            } else {
                0
            };
            let sc = scene_mut(&mut st.session, &scene);
            sc.frames_done = done;
            sc.frames_total = total;
            let eta_seconds = if steps_per_second > 0.0 && time > 0.0 && step > 0 {
                (total_time - time).max(0.0) / time * step as f64 / steps_per_second
            } else {
                -1.0
            };
            vec![Payload::Progress(Progress {
                scene,
                stage: dynmesh_engine::lab_run::LAB_STAGE.to_string(),
                done,
                total,
                eta_seconds,
            })]
        }
        Event::StageFinished { scene, stage } => {
            // the engine reports its last Progress itself; a cancelled stage
            // must not look finished, so nothing is synthesised here
            st.stages.remove(&(scene, stage));
            Vec::new()
        }
        Event::MetricRow {
            scene,
            table,
            frame,
            frame_index,
            columns,
            values,
        } => {
            vec![Payload::MetricRow(MetricRow {
                scene,
                table,
                frame,
                frame_index: frame_index as u64,
                columns,
                values,
            })]
        }
        Event::Log {
            level,
            scene,
            message,
        } => vec![log_payload(level.as_str(), &scene, message)],
        Event::Artifact { scene, path, kind } => {
            let rel = paths::to_slash(&path);
            let size_bytes = std::fs::metadata(out_root.join(&path))
                .map(|m| m.len())
                .unwrap_or(0);
            let art = Artifact {
                path: rel,
                size_bytes,
                scene,
                kind,
            };
            match st.session.artifacts.iter_mut().find(|a| a.path == art.path) {
                Some(a) => *a = art.clone(),
                None => st.session.artifacts.push(art.clone()),
            }
            vec![Payload::Artifact(art)]
        }
        Event::SceneFinished {
            scene,
            error,
            cancelled,
        } => {
            let sc = scene_mut(&mut st.session, &scene);
            let (status, level, msg) = if cancelled {
                ("cancelled", "warn", format!("scene {scene} cancelled"))
            } else if let Some(e) = &error {
                ("failed", "error", format!("scene {scene} failed: {e}"))
            } else {
                ("completed", "info", format!("scene {scene} completed"))
            };
            sc.status = status.into();
            sc.error = error.unwrap_or_default();
            vec![log_payload(level, &scene, msg)]
        }
    }
}

/// The sink handed to the engine: appends to the session's log.
struct SessionSink {
    live: Arc<Live>,
    writer: StoreWriter,
    /// What artifact paths are relative to (an experiment's run folder once
    /// it exists).
    out_root: Mutex<PathBuf>,
}

impl SessionSink {
    /// An experiment created its run folder: from now on it is the
    /// session's output directory (artifact paths are relative to it).
    fn set_run_dir(&self, dir: &Path) {
        *lock(&self.out_root) = dir.to_path_buf();
        self.live.apply(&self.writer, |st| {
            st.session.out_dir = dir.display().to_string();
            let scene = st
                .session
                .scenes
                .first()
                .map(|s| s.scene.clone())
                .unwrap_or_default();
            vec![log_payload(
                "info",
                &scene,
                format!("run folder {}", dir.display()),
            )]
        });
    }
}

impl Sink for SessionSink {
    fn emit(&self, event: Event) {
        let out_root = lock(&self.out_root).clone();
        self.live
            .apply(&self.writer, |st| map_engine_event(st, &out_root, event));
    }
}

/// What a session runs.
enum Job {
    Analysis(Arc<dyn PreparedAnalysis>),
    Experiment {
        job: Arc<dyn PreparedExperiment>,
        /// Root of the run folders (absolute, checked).
        output_root: PathBuf,
    },
}

/// What a Watch starts from: the replayed events, and a live receiver when
/// the session is still running.
pub struct WatchStart {
    pub replay: Vec<SessionEvent>,
    pub live: Option<broadcast::Receiver<SessionEvent>>,
}

/// True when `ev` is the final state change of a session.
pub fn is_final_event(ev: &SessionEvent) -> bool {
    match &ev.payload {
        Some(Payload::State(s)) => s.state().is_terminal(),
        _ => false,
    }
}

/// The session manager.
pub struct Manager {
    store: Arc<Store>,
    writer: StoreWriter,
    runner: Arc<dyn AnalysisRunner>,
    roots: AllowedRoots,
    live: Mutex<HashMap<String, Arc<Live>>>,
    request_ids: Mutex<HashMap<String, String>>,
    create_lock: tokio::sync::Mutex<()>,
    permits: Arc<Semaphore>,
    shutting_down: AtomicBool,
}

impl Manager {
    /// Opens the store at `<data_dir>/dynmesh.redb`, marks sessions that were
    /// queued or running as INTERRUPTED, and starts the store writer.
    pub fn open(
        data_dir: &Path,
        roots: AllowedRoots,
        runner: Arc<dyn AnalysisRunner>,
        config: &ManagerConfig,
    ) -> Result<Arc<Manager>, ManagerError> {
        std::fs::create_dir_all(data_dir)
            .map_err(|e| ManagerError::Internal(format!("data dir {}: {e}", data_dir.display())))?;
        let store = Arc::new(Store::open(&data_dir.join("dynmesh.redb"))?);
        let marked = store.mark_interrupted()?;
        for id in &marked {
            tracing::warn!(session = %id, "session was queued or running when the daemon stopped: marked INTERRUPTED");
        }
        let mut request_ids = HashMap::new();
        for s in store.list_sessions()? {
            if !s.request_id.is_empty() {
                request_ids.insert(s.request_id.clone(), s.id.clone());
            }
        }
        let writer = StoreWriter::spawn(store.clone())
            .map_err(|e| ManagerError::Internal(format!("cannot start the store writer: {e}")))?;
        Ok(Arc::new(Manager {
            store,
            writer,
            runner,
            roots,
            live: Mutex::new(HashMap::new()),
            request_ids: Mutex::new(request_ids),
            create_lock: tokio::sync::Mutex::new(()),
            permits: Arc::new(Semaphore::new(config.max_concurrent_runs.max(1))),
            shutting_down: AtomicBool::new(false),
        }))
    }

    pub fn allowed_roots(&self) -> &AllowedRoots {
        &self.roots
    }

    fn live_get(&self, id: &str) -> Option<Arc<Live>> {
        lock(&self.live).get(id).cloned()
    }

    /// The start of every create: refused while shutting down; creates are
    /// serialised (the guard); a known non-empty `request_id` returns the
    /// session it created before. Returns the guard, the trimmed id and
    /// that session.
    async fn admit(
        &self,
        request_id: &str,
    ) -> Result<(tokio::sync::MutexGuard<'_, ()>, String, Option<Session>), ManagerError> {
        if self.shutting_down.load(Ordering::SeqCst) {
            return Err(ManagerError::Unavailable(
                "dynmeshd is shutting down".into(),
            ));
        }
        let guard = self.create_lock.lock().await;
        let request_id = request_id.trim().to_owned();
        let existing = if request_id.is_empty() {
            None
        } else {
            lock(&self.request_ids).get(&request_id).cloned()
        };
        let session = existing.map(|id| self.get(&id)).transpose()?;
        Ok((guard, request_id, session))
    }

    /// A source file given as `field`: under an allowed root and a file.
    /// Returns its canonical path and folder (where relative paths resolve).
    fn source_file(&self, field: &str, path: &str) -> Result<(PathBuf, PathBuf), ManagerError> {
        let p = PathBuf::from(path);
        let canon = self.roots.check_existing(field, &p)?;
        if !canon.is_file() {
            return Err(invalid(field, format!("{} is not a file", p.display())));
        }
        let base = canon
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("/"));
        Ok((canon, base))
    }

    /// `base_dir`: an existing folder under an allowed root (canonical).
    fn base_folder(&self, base_dir: &str) -> Result<PathBuf, ManagerError> {
        let b = PathBuf::from(base_dir.trim());
        let canon = self.roots.check_existing("base_dir", &b)?;
        if !canon.is_dir() {
            return Err(invalid("base_dir", format!("{} is not a folder", b.display())));
        }
        Ok(canon)
    }

    /// The request's `out_dir` (relative to `base`), under an allowed root.
    fn explicit_out_dir(&self, out_dir: &str, base: &Path) -> Result<PathBuf, ManagerError> {
        let o = PathBuf::from(out_dir.trim());
        let o = if o.is_absolute() { o } else { base.join(o) };
        Ok(self.roots.check("out_dir", &o)?)
    }

    /// Creates an analysis session and starts it (it waits QUEUED for a slot).
    pub async fn create_analysis(
        self: &Arc<Self>,
        req: CreateAnalysisRequest,
    ) -> Result<Session, ManagerError> {
        let (_guard, request_id, existing) = self.admit(&req.request_id).await?;
        if let Some(session) = existing {
            return Ok(session);
        }

        // where relative paths resolve, and how the config is loaded
        enum Src {
            File(PathBuf),
            Yaml(String, PathBuf),
        }
        let (src, base, default_label) = match req.config {
            None => return Err(invalid("config", "set config_path or config_yaml")),
            Some(create_analysis_request::Config::ConfigPath(p)) => {
                if p.trim().is_empty() {
                    return Err(invalid("config_path", "is empty"));
                }
                let (canon, base) = self.source_file("config_path", &p)?;
                let label = canon
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let label = match base.file_name() {
                    Some(d) => format!("{}/{label}", d.to_string_lossy()),
                    None => label,
                };
                (Src::File(canon), base, label)
            }
            Some(create_analysis_request::Config::ConfigYaml(text)) => {
                if req.base_dir.trim().is_empty() {
                    return Err(invalid(
                        "base_dir",
                        "required with config_yaml (an absolute folder under an allowed root)",
                    ));
                }
                let canon = self.base_folder(&req.base_dir)?;
                (
                    Src::Yaml(text, canon.clone()),
                    canon,
                    "config_yaml".to_owned(),
                )
            }
        };

        let runner = self.runner.clone();
        let batch = req.batch;
        let loaded = tokio::task::spawn_blocking(move || match &src {
            Src::File(p) => runner.load(ConfigSource::File(p), batch),
            Src::Yaml(t, b) => runner.load(
                ConfigSource::Yaml {
                    text: t,
                    base_dir: b,
                },
                batch,
            ),
        })
        .await
        .map_err(|e| ManagerError::Internal(format!("config loader failed: {e}")))?;
        let mut job = loaded?;

        self.roots
            .check("Data.path_str", &job.data_root())
            .map_err(|e| invalid("Data.path_str", format!("the data folder {}", e.message)))?;
        let out_root = if req.out_dir.trim().is_empty() {
            let o = job.out_root();
            self.roots.check("out_dir", &o).map_err(|e| {
                invalid(
                    "out_dir",
                    format!("the default output folder {}", e.message),
                )
            })?
        } else {
            self.explicit_out_dir(&req.out_dir, &base)?
        };
        job.set_out_root(out_root.clone());

        let mut session = Session {
            label: if req.label.trim().is_empty() {
                default_label
            } else {
                req.label.trim().to_owned()
            },
            out_dir: out_root.display().to_string(),
            config_yaml: job.config_yaml(),
            ..Default::default()
        };
        session.set_kind(SessionKind::Analysis);
        let job: Arc<dyn PreparedAnalysis> = Arc::from(job);
        Ok(self.start(session, request_id, Job::Analysis(job)))
    }

    /// Creates a virtual-lab experiment session and starts it (it waits
    /// QUEUED for a slot, on the same queue as analyses). The experiment
    /// file is parsed and checked here: a bad one is an INVALID_ARGUMENT
    /// naming the file and the key, and no session is created.
    pub async fn create_experiment(
        self: &Arc<Self>,
        req: CreateExperimentRequest,
    ) -> Result<Session, ManagerError> {
        let (_guard, request_id, existing) = self.admit(&req.request_id).await?;
        if let Some(session) = existing {
            return Ok(session);
        }

        enum Src {
            File(PathBuf),
            Yaml(String, PathBuf),
        }
        let (src, base, source_name) = match req.experiment {
            None => {
                return Err(invalid(
                    "experiment",
                    "set experiment_path or experiment_yaml",
                ));
            }
            Some(create_experiment_request::Experiment::ExperimentPath(p)) => {
                if p.trim().is_empty() {
                    return Err(invalid("experiment_path", "is empty"));
                }
                let (canon, base) = self.source_file("experiment_path", &p)?;
                let name = canon.display().to_string();
                (Src::File(canon), base, name)
            }
            Some(create_experiment_request::Experiment::ExperimentYaml(text)) => {
                let base = if req.base_dir.trim().is_empty() {
                    self.roots.roots().first().cloned().ok_or_else(|| {
                        invalid("base_dir", "required: the daemon has no allowed root")
                    })?
                } else {
                    self.base_folder(&req.base_dir)?
                };
                (
                    Src::Yaml(text, base.clone()),
                    base,
                    "experiment_yaml".to_owned(),
                )
            }
        };

        let runner = self.runner.clone();
        let loaded = tokio::task::spawn_blocking(move || match &src {
            Src::File(p) => runner.load_experiment(ConfigSource::File(p)),
            Src::Yaml(t, b) => runner.load_experiment(ConfigSource::Yaml {
                text: t,
                base_dir: b,
            }),
        })
        .await
        .map_err(|e| ManagerError::Internal(format!("experiment loader failed: {e}")))?;
        let job = loaded.map_err(|e| ManagerError::InvalidArgument {
            field: e.field.unwrap_or_else(|| "experiment".into()),
            message: e.message,
        })?;

        // a key of the file that names a path: "<file>: <key>: <problem>"
        let file_invalid = |field: &str, message: String| ManagerError::InvalidArgument {
            message: format!("{source_name}: {field}: {message}"),
            field: field.to_owned(),
        };
        if let Some(mesh) = job.mesh_file() {
            let canon = self
                .roots
                .check_existing("mesh", &mesh)
                .map_err(|e| file_invalid("mesh", format!("the mesh file {}", e.message)))?;
            if !canon.is_file() {
                return Err(file_invalid(
                    "mesh",
                    format!("the mesh file {} is not a file", mesh.display()),
                ));
            }
        }
        let out_root = if req.out_dir.trim().is_empty() {
            let o = job.output_root();
            let o = if o.is_absolute() { o } else { base.join(o) };
            self.roots.check("output_root", &o).map_err(|e| {
                file_invalid("output_root", format!("the output folder {}", e.message))
            })?
        } else {
            self.explicit_out_dir(&req.out_dir, &base)?
        };

        let exp_name = job.exp_name();
        let mut session = Session {
            label: if req.label.trim().is_empty() {
                exp_name.clone()
            } else {
                req.label.trim().to_owned()
            },
            out_dir: out_root.display().to_string(),
            config_yaml: job.yaml(),
            scenes: vec![SceneStatus {
                scene: exp_name,
                status: "pending".into(),
                ..Default::default()
            }],
            ..Default::default()
        };
        session.set_kind(SessionKind::Experiment);
        let job: Arc<dyn PreparedExperiment> = Arc::from(job);
        Ok(self.start(
            session,
            request_id,
            Job::Experiment {
                job,
                output_root: out_root,
            },
        ))
    }

    /// Gives `session` an id, records it QUEUED and spawns its run.
    fn start(self: &Arc<Self>, mut session: Session, request_id: String, job: Job) -> Session {
        let id = uuid::Uuid::new_v4().to_string();
        let now = creation_time_ms();
        session.id = id.clone();
        session.request_id = request_id.clone();
        session.created_unix_ms = now;
        session.updated_unix_ms = now;
        session.set_state(SessionState::Queued);
        let out_root = PathBuf::from(&session.out_dir);
        let kind = session.kind();

        let (tx, _) = broadcast::channel(BROADCAST_CAPACITY);
        let (done, _) = watch::channel(false);
        let live = Arc::new(Live {
            state: Mutex::new(LiveState {
                session,
                events: Vec::new(),
                stages: HashMap::new(),
            }),
            tx,
            cancel: CancelToken::new(),
            interrupt: AtomicBool::new(false),
            done,
        });
        live.apply(&self.writer, |_| {
            vec![state_payload(SessionState::Queued, "queued")]
        });
        lock(&self.live).insert(id.clone(), live.clone());
        if !request_id.is_empty() {
            lock(&self.request_ids).insert(request_id, id.clone());
        }
        tracing::info!(session = %id, kind = ?kind, out_root = %out_root.display(), "session created");

        // the answer is the session as created (QUEUED), whatever the run
        // does in the meantime
        let created = live.snapshot();
        let me = self.clone();
        tokio::spawn(async move { me.drive(live, job, out_root).await });
        created
    }

    /// Runs one session to its end.
    async fn drive(self: Arc<Self>, live: Arc<Live>, job: Job, out_root: PathBuf) {
        let permit = self.permits.clone().acquire_owned().await;
        let id = live.snapshot().id;
        let (state, message, report) = if permit.is_err() || live.cancel.is_cancelled() {
            if live.interrupt.load(Ordering::SeqCst) || permit.is_err() {
                (
                    SessionState::Interrupted,
                    "the daemon stopped before the session started".to_owned(),
                    None,
                )
            } else {
                (
                    SessionState::Cancelled,
                    "cancelled before it started".to_owned(),
                    None,
                )
            }
        } else {
            live.apply(&self.writer, |st| {
                st.session.set_state(SessionState::Running);
                vec![state_payload(SessionState::Running, "running")]
            });
            tracing::info!(session = %id, "session running");
            let sink = SessionSink {
                live: live.clone(),
                writer: self.writer.clone(),
                out_root: Mutex::new(out_root),
            };
            let cancel = live.cancel.clone();
            let res = tokio::task::spawn_blocking(move || match &job {
                Job::Analysis(j) => j.run(&sink, &cancel),
                Job::Experiment { job, output_root } => {
                    let mut on_run_dir = |dir: &Path| sink.set_run_dir(dir);
                    job.run(output_root, &sink, &cancel, &mut on_run_dir)
                }
            })
            .await;
            drop(permit);
            let interrupted = live.interrupt.load(Ordering::SeqCst);
            let cancelled = live.cancel.is_cancelled();
            match res {
                Err(e) => (
                    SessionState::Failed,
                    format!("the run stopped unexpectedly: {e}"),
                    None,
                ),
                Ok(Err(msg)) if interrupted => (
                    SessionState::Interrupted,
                    format!("the daemon stopped: {msg}"),
                    None,
                ),
                Ok(Err(msg)) if cancelled => {
                    (SessionState::Cancelled, format!("cancelled: {msg}"), None)
                }
                Ok(Err(msg)) => (SessionState::Failed, msg, None),
                Ok(Ok(r)) if interrupted => (
                    SessionState::Interrupted,
                    "the daemon stopped".to_owned(),
                    Some(r),
                ),
                Ok(Ok(r)) if cancelled || r.was_cancelled() => (
                    SessionState::Cancelled,
                    "cancelled by request".to_owned(),
                    Some(r),
                ),
                Ok(Ok(r)) if r.any_failed() => {
                    let msg = failed_scenes(&r);
                    (SessionState::Failed, msg, Some(r))
                }
                Ok(Ok(r)) => (SessionState::Completed, "completed".to_owned(), Some(r)),
            }
        };
        self.finish(&live, state, message, report.as_ref()).await;
    }

    async fn finish(
        &self,
        live: &Arc<Live>,
        state: SessionState,
        message: String,
        report: Option<&RunReport>,
    ) {
        let mut id = String::new();
        live.apply(&self.writer, |st| {
            if let Some(r) = report {
                for s in &r.scenes {
                    let sc = scene_mut(&mut st.session, &s.name);
                    if s.cancelled {
                        sc.status = "cancelled".into();
                    } else if let Some(e) = &s.error {
                        sc.status = "failed".into();
                        sc.error = e.clone();
                    } else {
                        sc.status = "completed".into();
                    }
                }
            }
            let left = match state {
                SessionState::Interrupted => "interrupted",
                _ => "cancelled",
            };
            for sc in &mut st.session.scenes {
                if sc.status == "running" || sc.status == "pending" {
                    sc.status = left.into();
                }
            }
            st.session.set_state(state);
            if matches!(state, SessionState::Failed | SessionState::Interrupted) {
                st.session.error = message.clone();
            }
            id = st.session.id.clone();
            vec![state_payload(state, message.clone())]
        });
        tracing::info!(session = %id, state = ?state, "session ended: {message}");
        if let Err(e) = self.writer.flush().await {
            tracing::error!(session = %id, error = %e, "could not persist the end of the session");
        }
        // from now on Get/Watch read the store
        lock(&self.live).remove(&id);
        let _ = live.done.send(true);
    }

    /// One session.
    pub fn get(&self, id: &str) -> Result<Session, ManagerError> {
        if let Some(l) = self.live_get(id) {
            return Ok(l.snapshot());
        }
        self.store
            .get_session(id)?
            .ok_or_else(|| ManagerError::NotFound(id.to_owned()))
    }

    /// All sessions, newest first.
    pub fn list(&self) -> Result<Vec<Session>, ManagerError> {
        let mut by_id: HashMap<String, Session> = self
            .store
            .list_sessions()?
            .into_iter()
            .map(|s| (s.id.clone(), s))
            .collect();
        let lives: Vec<Arc<Live>> = lock(&self.live).values().cloned().collect();
        for l in lives {
            let s = l.snapshot();
            by_id.insert(s.id.clone(), s);
        }
        let mut v: Vec<Session> = by_id.into_values().collect();
        v.sort_by(|a, b| {
            b.created_unix_ms
                .cmp(&a.created_unix_ms)
                .then_with(|| b.id.cmp(&a.id))
        });
        Ok(v)
    }

    /// Asks a queued or running session to stop.
    pub fn cancel(&self, id: &str) -> Result<Session, ManagerError> {
        if let Some(l) = self.live_get(id) {
            let s = l.snapshot();
            if s.state().is_terminal() {
                return Err(ManagerError::FailedPrecondition(format!(
                    "session {id} has already ended ({})",
                    s.state().as_str_name()
                )));
            }
            if !l.cancel.is_cancelled() {
                l.cancel.cancel();
                l.apply(&self.writer, |_| {
                    vec![log_payload("info", "", "cancel requested")]
                });
                tracing::info!(session = %id, "cancel requested");
            }
            return Ok(l.snapshot());
        }
        match self.store.get_session(id)? {
            Some(s) => Err(ManagerError::FailedPrecondition(format!(
                "session {id} has already ended ({})",
                s.state().as_str_name()
            ))),
            None => Err(ManagerError::NotFound(id.to_owned())),
        }
    }

    /// Starts a watch: events with `seq >= from_seq` so far, and a live
    /// receiver when the session has not ended.
    pub fn watch_start(&self, id: &str, from_seq: u64) -> Result<WatchStart, ManagerError> {
        if let Some(l) = self.live_get(id) {
            let st = lock(&l.state);
            let rx = l.tx.subscribe();
            let replay = st
                .events
                .iter()
                .filter(|e| e.seq >= from_seq)
                .cloned()
                .collect();
            return Ok(WatchStart {
                replay,
                live: Some(rx),
            });
        }
        if self.store.get_session(id)?.is_none() {
            return Err(ManagerError::NotFound(id.to_owned()));
        }
        Ok(WatchStart {
            replay: self.store.events(id, from_seq)?,
            live: None,
        })
    }

    /// Events with `seq >= from_seq` (for a watcher that lagged).
    pub fn events_since(&self, id: &str, from_seq: u64) -> Result<Vec<SessionEvent>, ManagerError> {
        if let Some(l) = self.live_get(id) {
            let st = lock(&l.state);
            return Ok(st
                .events
                .iter()
                .filter(|e| e.seq >= from_seq)
                .cloned()
                .collect());
        }
        Ok(self.store.events(id, from_seq)?)
    }

    /// The file behind an artifact path of a session, checked to lie inside
    /// the session's output root.
    pub fn artifact_file(&self, id: &str, path: &str) -> Result<PathBuf, ManagerError> {
        let s = self.get(id)?;
        let rel = paths::sanitize_relative("path", path)?;
        let out_root = PathBuf::from(&s.out_dir);
        if !out_root.join(&rel).exists() {
            return Err(ManagerError::NotFound(format!("{id}: artifact {path}")));
        }
        let full = paths::resolve_inside("path", &out_root, &rel)?;
        if !full.is_file() {
            return Err(invalid("path", format!("{path} is not a file")));
        }
        Ok(full)
    }

    /// Stops every live session (they end INTERRUPTED), waits up to `grace`
    /// for them, and flushes the store. New creates are refused from now on.
    pub async fn shutdown(&self, grace: Duration) {
        self.shutting_down.store(true, Ordering::SeqCst);
        let lives: Vec<Arc<Live>> = lock(&self.live).values().cloned().collect();
        if !lives.is_empty() {
            tracing::info!(sessions = lives.len(), "stopping live sessions");
        }
        for l in &lives {
            l.interrupt.store(true, Ordering::SeqCst);
            l.cancel.cancel();
        }
        let deadline = tokio::time::Instant::now() + grace;
        for l in lives {
            let mut rx = l.done.subscribe();
            if tokio::time::timeout_at(deadline, rx.wait_for(|d| *d))
                .await
                .is_err()
            {
                tracing::warn!(session = %l.snapshot().id, "session did not stop in time; it is marked INTERRUPTED on the next start");
            }
        }
        if let Err(e) = self.writer.flush().await {
            tracing::error!(error = %e, "could not flush the store");
        }
    }
}

fn failed_scenes(r: &RunReport) -> String {
    let parts: Vec<String> = r
        .scenes
        .iter()
        .filter_map(|s| s.error.as_ref().map(|e| format!("scene {}: {e}", s.name)))
        .collect();
    if parts.is_empty() {
        "failed".to_owned()
    } else {
        parts.join("; ")
    }
}

/// Creation times strictly increase within a process, so "newest first" is
/// well defined even for sessions created in the same millisecond.
fn creation_time_ms() -> i64 {
    use std::sync::atomic::{AtomicI64, Ordering};
    static LAST: AtomicI64 = AtomicI64::new(0);
    let now = now_ms();
    let mut prev = LAST.load(Ordering::SeqCst);
    loop {
        let next = now.max(prev + 1);
        match LAST.compare_exchange(prev, next, Ordering::SeqCst, Ordering::SeqCst) {
            Ok(_) => return next,
            Err(p) => prev = p,
        }
    }
}
