//! How a run reports what it does, and how it is told to stop.
//!
//! The engine never prints: every stage, progress step, result row, log line
//! and written file goes to a [`Sink`]. The CLI's sink draws progress bars;
//! the daemon's sink appends to the session's event log.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Severity of a [`Event::Log`] line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    Error,
    Warn,
    Info,
    Debug,
}

impl LogLevel {
    /// Lower-case name ("error", "warn", "info", "debug").
    pub fn as_str(self) -> &'static str {
        match self {
            LogLevel::Error => "error",
            LogLevel::Warn => "warn",
            LogLevel::Info => "info",
            LogLevel::Debug => "debug",
        }
    }
}

/// One thing that happened during a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// A scene's stage started (e.g. `Basic_Geometry`) with `total` units of work.
    StageStarted { scene: String, stage: String, total: u64 },
    /// `done` of `total` units of a stage are finished.
    Progress { scene: String, stage: String, done: u64, total: u64 },
    /// A stage of a scene finished (successfully or not).
    StageFinished { scene: String, stage: String },
    /// One row of a result table (one frame of `features_computed.csv`).
    /// `values` are NaN where undefined; booleans are 0/1.
    MetricRow {
        scene: String,
        table: String,
        frame: String,
        frame_index: usize,
        columns: Vec<String>,
        values: Vec<f64>,
    },
    /// A log line; `scene` is empty when the line is not about one scene.
    Log { level: LogLevel, scene: String, message: String },
    /// A result file was written. `path` is relative to the run's output root.
    Artifact { scene: String, path: PathBuf, kind: String },
    /// A simulation step finished (virtual lab; at most ~10 per second).
    SimProgress { scene: String, step: u64, time: f64, total_time: f64, dt: f64, steps_per_second: f64 },
    /// A scene ended; `error` is `None` when it completed.
    SceneFinished { scene: String, error: Option<String>, cancelled: bool },
}

/// Receives the events of a run. Called from worker threads.
pub trait Sink: Send + Sync {
    fn emit(&self, event: Event);
}

/// A sink that drops everything.
pub struct NullSink;

impl Sink for NullSink {
    fn emit(&self, _event: Event) {}
}

/// A sink that keeps every event, for tests and for callers that inspect them afterwards.
#[derive(Default)]
pub struct CollectingSink {
    events: std::sync::Mutex<Vec<Event>>,
}

impl CollectingSink {
    /// All events received so far, in arrival order.
    pub fn events(&self) -> Vec<Event> {
        match self.events.lock() {
            Ok(g) => g.clone(),
            Err(p) => p.into_inner().clone(),
        }
    }
}

impl Sink for CollectingSink {
    fn emit(&self, event: Event) {
        match self.events.lock() {
            Ok(mut g) => g.push(event),
            Err(p) => p.into_inner().push(event),
        }
    }
}

/// Cooperative cancellation: the run checks it between frames and stops there.
/// Clones share the flag.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks the run to stop at the next frame boundary.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}
