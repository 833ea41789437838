//! The `dynmesh.v1.Sessions` gRPC service over the [`Manager`].

use std::sync::Arc;

use dynmesh_proto::v1::sessions_server::Sessions;
use dynmesh_proto::v1::{
    ArtifactChunk, CancelRequest, CreateAnalysisRequest, CreateExperimentRequest,
    FetchArtifactRequest, GetSessionRequest, ListSessionsRequest, ListSessionsResponse, Session,
    SessionEvent, WatchRequest,
};
use tokio::io::AsyncReadExt;
use tokio::sync::{broadcast, mpsc};
use tokio_stream::wrappers::ReceiverStream;
use tonic::{Request, Response, Status};

use crate::manager::{Manager, WatchStart, is_final_event};

/// Largest chunk FetchArtifact sends.
pub const CHUNK_SIZE: usize = 2 * 1024 * 1024;

/// The service implementation.
#[derive(Clone)]
pub struct SessionsService {
    manager: Arc<Manager>,
}

impl SessionsService {
    pub fn new(manager: Arc<Manager>) -> Self {
        Self { manager }
    }
}

fn check_id(id: &str) -> Result<(), Status> {
    if id.trim().is_empty() {
        return Err(Status::invalid_argument("id: is empty"));
    }
    Ok(())
}

#[tonic::async_trait]
impl Sessions for SessionsService {
    async fn create_analysis(
        &self,
        request: Request<CreateAnalysisRequest>,
    ) -> Result<Response<Session>, Status> {
        let s = self.manager.create_analysis(request.into_inner()).await?;
        Ok(Response::new(s))
    }

    async fn create_experiment(
        &self,
        request: Request<CreateExperimentRequest>,
    ) -> Result<Response<Session>, Status> {
        let s = self.manager.create_experiment(request.into_inner()).await?;
        Ok(Response::new(s))
    }

    async fn get(&self, request: Request<GetSessionRequest>) -> Result<Response<Session>, Status> {
        let id = request.into_inner().id;
        check_id(&id)?;
        Ok(Response::new(self.manager.get(&id)?))
    }

    async fn list(
        &self,
        _request: Request<ListSessionsRequest>,
    ) -> Result<Response<ListSessionsResponse>, Status> {
        Ok(Response::new(ListSessionsResponse {
            sessions: self.manager.list()?,
        }))
    }

    type WatchStream = ReceiverStream<Result<SessionEvent, Status>>;

    async fn watch(
        &self,
        request: Request<WatchRequest>,
    ) -> Result<Response<Self::WatchStream>, Status> {
        let req = request.into_inner();
        check_id(&req.id)?;
        let from_seq = req.from_seq.max(1);
        let start = self.manager.watch_start(&req.id, from_seq)?;
        let (tx, rx) = mpsc::channel(64);
        let manager = self.manager.clone();
        tokio::spawn(async move { follow(manager, req.id, from_seq, start, tx).await });
        Ok(Response::new(ReceiverStream::new(rx)))
    }

    async fn cancel(&self, request: Request<CancelRequest>) -> Result<Response<Session>, Status> {
        let id = request.into_inner().id;
        check_id(&id)?;
        Ok(Response::new(self.manager.cancel(&id)?))
    }

    type FetchArtifactStream = ReceiverStream<Result<ArtifactChunk, Status>>;

    async fn fetch_artifact(
        &self,
        request: Request<FetchArtifactRequest>,
    ) -> Result<Response<Self::FetchArtifactStream>, Status> {
        let req = request.into_inner();
        check_id(&req.id)?;
        let path = self.manager.artifact_file(&req.id, &req.path)?;
        let mut file = tokio::fs::File::open(&path)
            .await
            .map_err(|e| Status::internal(format!("{}: {e}", req.path)))?;
        let total_size = file
            .metadata()
            .await
            .map_err(|e| Status::internal(format!("{}: {e}", req.path)))?
            .len();
        let (tx, rx) = mpsc::channel(4);
        let name = req.path.clone();
        tokio::spawn(async move {
            let mut offset = 0u64;
            loop {
                let mut buf = vec![0u8; CHUNK_SIZE];
                let mut filled = 0;
                while filled < CHUNK_SIZE {
                    match file.read(&mut buf[filled..]).await {
                        Ok(0) => break,
                        Ok(n) => filled += n,
                        Err(e) => {
                            let _ = tx.send(Err(Status::internal(format!("{name}: {e}")))).await;
                            return;
                        }
                    }
                }
                buf.truncate(filled);
                let last = filled < CHUNK_SIZE;
                // an empty file still gets one (empty) chunk carrying total_size
                if filled > 0 || offset == 0 {
                    let chunk = ArtifactChunk {
                        data: buf,
                        offset,
                        total_size,
                    };
                    if tx.send(Ok(chunk)).await.is_err() {
                        return;
                    }
                }
                offset += filled as u64;
                if last {
                    return;
                }
            }
        });
        Ok(Response::new(ReceiverStream::new(rx)))
    }
}

/// Sends the replay, then live events, until the final state change. A
/// watcher that lags behind the broadcast re-reads the log.
async fn follow(
    manager: Arc<Manager>,
    id: String,
    from_seq: u64,
    start: WatchStart,
    tx: mpsc::Sender<Result<SessionEvent, Status>>,
) {
    let mut next = from_seq;
    for ev in start.replay {
        if ev.seq < next {
            continue;
        }
        next = ev.seq + 1;
        let fin = is_final_event(&ev);
        if tx.send(Ok(ev)).await.is_err() || fin {
            return;
        }
    }
    let Some(mut rx) = start.live else { return };
    loop {
        let batch = match rx.recv().await {
            Ok(ev) => vec![ev],
            Err(broadcast::error::RecvError::Lagged(n)) => {
                tracing::debug!(session = %id, skipped = n, "watcher lagged; catching up from the log");
                match manager.events_since(&id, next) {
                    Ok(v) => v,
                    Err(e) => {
                        let _ = tx.send(Err(e.into())).await;
                        return;
                    }
                }
            }
            Err(broadcast::error::RecvError::Closed) => match manager.events_since(&id, next) {
                Ok(v) => {
                    for ev in v {
                        if ev.seq < next {
                            continue;
                        }
                        next = ev.seq + 1;
                        let fin = is_final_event(&ev);
                        if tx.send(Ok(ev)).await.is_err() || fin {
                            return;
                        }
                    }
                    return;
                }
                Err(e) => {
                    let _ = tx.send(Err(e.into())).await;
                    return;
                }
            },
        };
        for ev in batch {
            if ev.seq < next {
                continue;
            }
            next = ev.seq + 1;
            let fin = is_final_event(&ev);
            if tx.send(Ok(ev)).await.is_err() || fin {
                return;
            }
        }
    }
}
