//! # dynmesh-client
//!
//! A typed async client for `dynmeshd` (the `dynmesh.v1.Sessions` service:
//! analyses and virtual-lab experiments), and the `dynmesh` CLI
//! (`src/main.rs`).
//!
//! ```no_run
//! # async fn f() -> Result<(), dynmesh_client::ClientError> {
//! use dynmesh_client::{DynmeshClient, CreateOptions};
//! let client = DynmeshClient::connect("http://127.0.0.1:50051").await?;
//! let s = client.create_analysis_from_path("/data/exp/config.yaml", &CreateOptions::default()).await?;
//! let mut events = client.watch(&s.id, 0).await?;
//! while let Some(ev) = events.next().await { println!("{:?}", ev?); }
//! # Ok(()) }
//! ```

use std::path::{Component, Path, PathBuf};
use std::pin::Pin;
use std::task::{Context, Poll};

pub use dynmesh_proto::v1;
use dynmesh_proto::v1::sessions_client::SessionsClient;
use dynmesh_proto::v1::{
    CancelRequest, CreateAnalysisRequest, CreateExperimentRequest, FetchArtifactRequest,
    GetSessionRequest, ListSessionsRequest, Session, SessionEvent, SessionState, WatchRequest,
    create_analysis_request, create_experiment_request, session_event,
};
use tokio::io::AsyncWriteExt;
use tokio_stream::Stream;
use tonic::transport::{Channel, Endpoint};

/// A failure of a client call.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("invalid daemon address {addr:?}: {reason}")]
    InvalidAddress { addr: String, reason: String },
    #[error("cannot connect to dynmeshd at {addr}: {reason}")]
    Connect { addr: String, reason: String },
    #[error("{}: {}", code_name(.0.code()), .0.message())]
    Status(#[from] tonic::Status),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Protocol(String),
}

fn code_name(c: tonic::Code) -> &'static str {
    use tonic::Code::*;
    match c {
        Ok => "OK",
        Cancelled => "CANCELLED",
        Unknown => "UNKNOWN",
        InvalidArgument => "INVALID_ARGUMENT",
        DeadlineExceeded => "DEADLINE_EXCEEDED",
        NotFound => "NOT_FOUND",
        AlreadyExists => "ALREADY_EXISTS",
        PermissionDenied => "PERMISSION_DENIED",
        ResourceExhausted => "RESOURCE_EXHAUSTED",
        FailedPrecondition => "FAILED_PRECONDITION",
        Aborted => "ABORTED",
        OutOfRange => "OUT_OF_RANGE",
        Unimplemented => "UNIMPLEMENTED",
        Internal => "INTERNAL",
        Unavailable => "UNAVAILABLE",
        DataLoss => "DATA_LOSS",
        Unauthenticated => "UNAUTHENTICATED",
    }
}

impl ClientError {
    /// The gRPC code when the daemon answered with an error status.
    pub fn code(&self) -> Option<tonic::Code> {
        match self {
            ClientError::Status(s) => Some(s.code()),
            _ => None,
        }
    }
}

/// Options of a create call.
#[derive(Debug, Clone, Default)]
pub struct CreateOptions {
    /// The per-scene form of the config (the spec's `--batch`).
    pub batch: bool,
    /// Output root on the daemon's machine; `None` is the spec's default.
    pub out_dir: Option<PathBuf>,
    pub label: Option<String>,
    /// Makes creation idempotent.
    pub request_id: Option<String>,
}

/// Options of a create-experiment call.
#[derive(Debug, Clone, Default)]
pub struct ExperimentOptions {
    /// Root of the run folders on the daemon's machine; `None` is the
    /// file's `output_root` (default `Results/Virtual_lab` beside the file).
    pub out_dir: Option<PathBuf>,
    pub label: Option<String>,
    /// Makes creation idempotent.
    pub request_id: Option<String>,
}

/// The final state carried by `ev`, when it is a terminal state change.
pub fn final_state(ev: &SessionEvent) -> Option<SessionState> {
    match &ev.payload {
        Some(session_event::Payload::State(s)) if s.state().is_terminal() => Some(s.state()),
        _ => None,
    }
}

/// The events of a Watch, as a [`Stream`]; also [`next`](Self::next).
pub struct EventStream {
    inner: tonic::Streaming<SessionEvent>,
}

impl EventStream {
    /// The next event; `None` when the daemon closed the stream (after the
    /// final state change).
    pub async fn next(&mut self) -> Option<Result<SessionEvent, ClientError>> {
        match self.inner.message().await {
            Ok(Some(ev)) => Some(Ok(ev)),
            Ok(None) => None,
            Err(s) => Some(Err(ClientError::Status(s))),
        }
    }
}

impl Stream for EventStream {
    type Item = Result<SessionEvent, ClientError>;
    fn poll_next(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Self::Item>> {
        Pin::new(&mut self.inner)
            .poll_next(cx)
            .map(|o| o.map(|r| r.map_err(ClientError::Status)))
    }
}

/// A connected client. Cheap to clone.
#[derive(Debug, Clone)]
pub struct DynmeshClient {
    inner: SessionsClient<Channel>,
    addr: String,
}

impl DynmeshClient {
    /// Connects to `addr` (`http://host:port`; a bare `host:port` gets `http://`).
    pub async fn connect(addr: impl Into<String>) -> Result<Self, ClientError> {
        let addr = addr.into();
        let url = if addr.contains("://") {
            addr.clone()
        } else {
            format!("http://{addr}")
        };
        let ep = Endpoint::from_shared(url.clone())
            .map_err(|e| ClientError::InvalidAddress {
                addr: addr.clone(),
                reason: e.to_string(),
            })?
            .connect_timeout(std::time::Duration::from_secs(10));
        let channel = ep.connect().await.map_err(|e| ClientError::Connect {
            addr: url.clone(),
            reason: error_chain(&e),
        })?;
        Ok(Self {
            inner: SessionsClient::new(channel).max_decoding_message_size(16 * 1024 * 1024),
            addr: url,
        })
    }

    /// The daemon address this client talks to.
    pub fn addr(&self) -> &str {
        &self.addr
    }

    /// The underlying channel, for other services on the same daemon (health, reflection).
    pub fn sessions(&self) -> SessionsClient<Channel> {
        self.inner.clone()
    }

    fn request(
        opts: &CreateOptions,
        config: create_analysis_request::Config,
        base_dir: String,
    ) -> CreateAnalysisRequest {
        CreateAnalysisRequest {
            request_id: opts.request_id.clone().unwrap_or_default(),
            config: Some(config),
            base_dir,
            batch: opts.batch,
            out_dir: opts
                .out_dir
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            label: opts.label.clone().unwrap_or_default(),
        }
    }

    /// Creates a session from a config file on the daemon's machine.
    pub async fn create_analysis_from_path(
        &self,
        config_path: impl AsRef<Path>,
        opts: &CreateOptions,
    ) -> Result<Session, ClientError> {
        let p = config_path.as_ref().display().to_string();
        let req = Self::request(
            opts,
            create_analysis_request::Config::ConfigPath(p),
            String::new(),
        );
        Ok(self.inner.clone().create_analysis(req).await?.into_inner())
    }

    /// Creates a session from YAML text; relative paths resolve against
    /// `base_dir` (on the daemon's machine).
    pub async fn create_analysis_from_yaml(
        &self,
        yaml: impl Into<String>,
        base_dir: impl AsRef<Path>,
        opts: &CreateOptions,
    ) -> Result<Session, ClientError> {
        let req = Self::request(
            opts,
            create_analysis_request::Config::ConfigYaml(yaml.into()),
            base_dir.as_ref().display().to_string(),
        );
        Ok(self.inner.clone().create_analysis(req).await?.into_inner())
    }

    fn experiment_request(
        opts: &ExperimentOptions,
        experiment: create_experiment_request::Experiment,
        base_dir: String,
    ) -> CreateExperimentRequest {
        CreateExperimentRequest {
            request_id: opts.request_id.clone().unwrap_or_default(),
            experiment: Some(experiment),
            base_dir,
            out_dir: opts
                .out_dir
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            label: opts.label.clone().unwrap_or_default(),
        }
    }

    /// Creates a virtual-lab experiment session from an experiment file on
    /// the daemon's machine (the file of `dynmesh lab run`).
    pub async fn create_experiment_from_path(
        &self,
        experiment_path: impl AsRef<Path>,
        opts: &ExperimentOptions,
    ) -> Result<Session, ClientError> {
        let p = experiment_path.as_ref().display().to_string();
        let req = Self::experiment_request(
            opts,
            create_experiment_request::Experiment::ExperimentPath(p),
            String::new(),
        );
        Ok(self
            .inner
            .clone()
            .create_experiment(req)
            .await?
            .into_inner())
    }

    /// Creates an experiment session from YAML text; relative paths resolve
    /// against `base_dir` (on the daemon's machine; `None`: the daemon's first
    /// allowed root).
    pub async fn create_experiment_from_yaml(
        &self,
        yaml: impl Into<String>,
        base_dir: Option<&Path>,
        opts: &ExperimentOptions,
    ) -> Result<Session, ClientError> {
        let req = Self::experiment_request(
            opts,
            create_experiment_request::Experiment::ExperimentYaml(yaml.into()),
            base_dir
                .map(|b| b.display().to_string())
                .unwrap_or_default(),
        );
        Ok(self
            .inner
            .clone()
            .create_experiment(req)
            .await?
            .into_inner())
    }

    pub async fn get(&self, id: &str) -> Result<Session, ClientError> {
        Ok(self
            .inner
            .clone()
            .get(GetSessionRequest { id: id.into() })
            .await?
            .into_inner())
    }

    /// All sessions, newest first.
    pub async fn list(&self) -> Result<Vec<Session>, ClientError> {
        Ok(self
            .inner
            .clone()
            .list(ListSessionsRequest {})
            .await?
            .into_inner()
            .sessions)
    }

    /// Replays events from `from_seq` (0 or 1: all) and follows until the session ends.
    pub async fn watch(&self, id: &str, from_seq: u64) -> Result<EventStream, ClientError> {
        let inner = self
            .inner
            .clone()
            .watch(WatchRequest {
                id: id.into(),
                from_seq,
            })
            .await?
            .into_inner();
        Ok(EventStream { inner })
    }

    /// Asks the session to stop; it ends CANCELLED.
    pub async fn cancel(&self, id: &str) -> Result<Session, ClientError> {
        Ok(self
            .inner
            .clone()
            .cancel(CancelRequest { id: id.into() })
            .await?
            .into_inner())
    }

    /// Downloads one artifact (`path` relative to the session's out_dir) to
    /// `dest`, creating parent folders. Returns the number of bytes.
    pub async fn fetch_artifact(
        &self,
        id: &str,
        path: &str,
        dest: impl AsRef<Path>,
    ) -> Result<u64, ClientError> {
        let dest = dest.as_ref();
        let mut stream = self
            .inner
            .clone()
            .fetch_artifact(FetchArtifactRequest {
                id: id.into(),
                path: path.into(),
            })
            .await?
            .into_inner();
        let io = |source| ClientError::Io {
            path: dest.to_path_buf(),
            source,
        };
        if let Some(parent) = dest.parent().filter(|p| !p.as_os_str().is_empty()) {
            tokio::fs::create_dir_all(parent).await.map_err(io)?;
        }
        let mut tmp_name = dest.as_os_str().to_os_string();
        tmp_name.push(".part");
        let tmp = PathBuf::from(tmp_name);
        let mut file = tokio::fs::File::create(&tmp).await.map_err(io)?;
        let mut written = 0u64;
        let mut total = None;
        let res: Result<(), ClientError> = async {
            while let Some(chunk) = stream.message().await? {
                if chunk.offset != written {
                    return Err(ClientError::Protocol(format!(
                        "{path}: chunk at offset {} but {written} bytes received",
                        chunk.offset
                    )));
                }
                total = Some(chunk.total_size);
                file.write_all(&chunk.data).await.map_err(io)?;
                written += chunk.data.len() as u64;
            }
            file.flush().await.map_err(io)?;
            if let Some(t) = total.filter(|t| *t != written) {
                return Err(ClientError::Protocol(format!(
                    "{path}: got {written} of {t} bytes"
                )));
            }
            Ok(())
        }
        .await;
        drop(file);
        if let Err(e) = res {
            let _ = tokio::fs::remove_file(&tmp).await;
            return Err(e);
        }
        tokio::fs::rename(&tmp, dest).await.map_err(io)?;
        Ok(written)
    }

    /// Downloads every artifact of the session into `out_dir`, keeping their
    /// relative paths. Returns the files written.
    pub async fn fetch_all(
        &self,
        id: &str,
        out_dir: impl AsRef<Path>,
    ) -> Result<Vec<PathBuf>, ClientError> {
        let out_dir = out_dir.as_ref();
        let session = self.get(id).await?;
        let mut written = Vec::new();
        for a in &session.artifacts {
            let rel = safe_relative(&a.path).ok_or_else(|| {
                ClientError::Protocol(format!("refusing artifact path {:?}", a.path))
            })?;
            let dest = out_dir.join(rel);
            self.fetch_artifact(id, &a.path, &dest).await?;
            written.push(dest);
        }
        Ok(written)
    }
}

/// `path` as a relative path without `..` or a root, or `None`.
fn safe_relative(path: &str) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in Path::new(path).components() {
        match c {
            Component::Normal(n) => out.push(n),
            Component::CurDir => {}
            _ => return None,
        }
    }
    if out.as_os_str().is_empty() {
        None
    } else {
        Some(out)
    }
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let m = c.to_string();
        if !s.contains(&m) {
            s.push_str(": ");
            s.push_str(&m);
        }
        cur = c.source();
    }
    s
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn safe_relative_rejects_escapes() {
        assert!(safe_relative("../x").is_none());
        assert!(safe_relative("/etc/passwd").is_none());
        assert!(safe_relative("").is_none());
        assert_eq!(safe_relative("a/./b.csv"), Some(PathBuf::from("a/b.csv")));
    }

    #[tokio::test]
    async fn connect_error_names_the_address() {
        // port 1 on loopback: nothing listens there
        let e = DynmeshClient::connect("127.0.0.1:1").await.unwrap_err();
        let m = e.to_string();
        assert!(m.contains("127.0.0.1:1"), "{m}");
    }
}
