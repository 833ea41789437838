//! # dynmeshd
//!
//! The dynmesh daemon: the `dynmesh.v1.Sessions` gRPC service over the
//! analysis engine (analyses and virtual-lab experiments), sessions and
//! their event logs persisted in redb, plus
//! `grpc.health.v1` and server reflection (v1 and v1alpha).
//!
//! ```no_run
//! # async fn f() -> Result<(), dynmeshd::DaemonError> {
//! let config = dynmeshd::DaemonConfig::new("127.0.0.1:0".parse().unwrap(), "/tmp/dynmesh".into());
//! let daemon = dynmeshd::Daemon::bind(config).await?;
//! println!("listening on {}", daemon.local_addr());
//! daemon.serve(async { let _ = tokio::signal::ctrl_c().await; }).await
//! # }
//! ```

pub mod manager;
pub mod paths;
pub mod runner;
pub mod service;
pub mod store;

use std::future::Future;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use dynmesh_proto::v1::sessions_server::SessionsServer;
use tokio::net::TcpListener;
use tokio_stream::wrappers::TcpListenerStream;

pub use manager::{Manager, ManagerConfig, ManagerError};
pub use paths::AllowedRoots;
pub use runner::{AnalysisRunner, EngineRunner, PreparedExperiment};
pub use service::SessionsService;

/// A failure to start or run the daemon.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error("{0}")]
    Roots(std::io::Error),
    #[error(transparent)]
    Manager(#[from] ManagerError),
    #[error("reflection: {0}")]
    Reflection(#[from] tonic_reflection::server::Error),
    #[error("gRPC server: {0}")]
    Transport(#[from] tonic::transport::Error),
    #[error("io: {0}")]
    Io(#[from] std::io::Error),
}

/// How the daemon is set up.
#[derive(Debug, Clone)]
pub struct DaemonConfig {
    pub listen: SocketAddr,
    /// Holds `dynmesh.redb`.
    pub data_dir: PathBuf,
    /// Folders under which clients may name paths; empty means the working directory.
    pub allow_roots: Vec<PathBuf>,
    pub max_concurrent_runs: usize,
    /// How long shutdown waits for running sessions to stop.
    pub shutdown_grace: Duration,
}

impl DaemonConfig {
    pub fn new(listen: SocketAddr, data_dir: PathBuf) -> Self {
        Self {
            listen,
            data_dir,
            allow_roots: Vec::new(),
            max_concurrent_runs: 2,
            shutdown_grace: Duration::from_secs(30),
        }
    }
}

/// A bound, not yet serving daemon.
pub struct Daemon {
    listener: TcpListener,
    addr: SocketAddr,
    manager: Arc<Manager>,
    grace: Duration,
}

impl Daemon {
    /// Opens the store and binds the listener, with the real engine.
    pub async fn bind(config: DaemonConfig) -> Result<Daemon, DaemonError> {
        Self::bind_with_runner(config, Arc::new(EngineRunner)).await
    }

    /// Like [`bind`](Self::bind) with another runner (tests).
    pub async fn bind_with_runner(
        config: DaemonConfig,
        runner: Arc<dyn AnalysisRunner>,
    ) -> Result<Daemon, DaemonError> {
        let roots = if config.allow_roots.is_empty() {
            vec![std::env::current_dir()?]
        } else {
            config.allow_roots.clone()
        };
        let roots = AllowedRoots::new(&roots).map_err(DaemonError::Roots)?;
        let mc = ManagerConfig {
            max_concurrent_runs: config.max_concurrent_runs,
        };
        let data_dir = config.data_dir.clone();
        let manager =
            tokio::task::spawn_blocking(move || Manager::open(&data_dir, roots, runner, &mc))
                .await
                .map_err(|e| DaemonError::Io(std::io::Error::other(e.to_string())))??;
        let listener =
            TcpListener::bind(config.listen)
                .await
                .map_err(|source| DaemonError::Bind {
                    addr: config.listen,
                    source,
                })?;
        let addr = listener.local_addr()?;
        Ok(Daemon {
            listener,
            addr,
            manager,
            grace: config.shutdown_grace,
        })
    }

    /// The address actually bound (useful with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    pub fn manager(&self) -> Arc<Manager> {
        self.manager.clone()
    }

    /// Serves until `shutdown` completes; then stops the live sessions (they
    /// end INTERRUPTED), flushes the store and returns.
    pub async fn serve<F>(self, shutdown: F) -> Result<(), DaemonError>
    where
        F: Future<Output = ()> + Send + 'static,
    {
        let (health, health_svc) = tonic_health::server::health_reporter();
        health
            .set_serving::<SessionsServer<SessionsService>>()
            .await;

        let reflection = || {
            tonic_reflection::server::Builder::configure()
                .register_encoded_file_descriptor_set(dynmesh_proto::FILE_DESCRIPTOR_SET)
                .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        };
        let refl_v1 = reflection().build_v1()?;
        let refl_v1alpha = reflection().build_v1alpha()?;

        let manager = self.manager.clone();
        let grace = self.grace;
        let signal = async move {
            shutdown.await;
            tracing::info!("shutting down");
            health
                .set_not_serving::<SessionsServer<SessionsService>>()
                .await;
            health
                .set_service_status("", tonic_health::ServingStatus::NotServing)
                .await;
            manager.shutdown(grace).await;
        };
        tracing::info!(addr = %self.addr, "dynmeshd listening on {}", self.addr);
        tonic::transport::Server::builder()
            .add_service(health_svc)
            .add_service(refl_v1)
            .add_service(refl_v1alpha)
            .add_service(SessionsServer::new(SessionsService::new(
                self.manager.clone(),
            )))
            .serve_with_incoming_shutdown(TcpListenerStream::new(self.listener), signal)
            .await?;
        Ok(())
    }
}

/// Binds per `config` and serves until `shutdown` completes.
pub async fn serve<F>(config: DaemonConfig, shutdown: F) -> Result<(), DaemonError>
where
    F: Future<Output = ()> + Send + 'static,
{
    Daemon::bind(config).await?.serve(shutdown).await
}
