//! Session manager and gRPC service tests with a fake runner (no engine work).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use dynmesh_engine::{CancelToken, Event, LogLevel, Sink};
use dynmesh_proto::v1::sessions_server::Sessions;
use dynmesh_proto::v1::{
    CreateAnalysisRequest, SessionEvent, SessionState, WatchRequest, create_analysis_request,
    session_event::Payload,
};
use dynmeshd::runner::{
    AnalysisRunner, ConfigProblem, ConfigSource, PreparedAnalysis, RunReport, SceneReport,
};
use dynmeshd::{AllowedRoots, Manager, ManagerConfig, ManagerError, SessionsService};
use tokio_stream::StreamExt;

/// Config text drives the fake: `frames: N`, `delay_ms: N`, `fail`, `bad`.
struct FakeRunner;

struct FakeJob {
    text: String,
    base: PathBuf,
    out: PathBuf,
}

fn num(text: &str, key: &str, default: u64) -> u64 {
    text.lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix(key)
                .and_then(|r| r.trim().parse().ok())
        })
        .unwrap_or(default)
}

impl PreparedAnalysis for FakeJob {
    fn data_root(&self) -> PathBuf {
        self.base.join("data")
    }
    fn out_root(&self) -> PathBuf {
        self.out.clone()
    }
    fn set_out_root(&mut self, out: PathBuf) {
        self.out = out;
    }
    fn config_yaml(&self) -> String {
        self.text.clone()
    }
    fn run(&self, sink: &dyn Sink, cancel: &CancelToken) -> Result<RunReport, String> {
        if self.text.contains("wholefail") {
            return Err("data root /nowhere does not exist".into());
        }
        let frames = num(&self.text, "frames:", 3);
        let delay = num(&self.text, "delay_ms:", 0);
        let scene = "scene1".to_owned();
        let stage = "Basic_Geometry".to_owned();
        sink.emit(Event::StageStarted {
            scene: scene.clone(),
            stage: stage.clone(),
            total: frames,
        });
        for i in 0..frames {
            if cancel.is_cancelled() {
                sink.emit(Event::SceneFinished {
                    scene: scene.clone(),
                    error: None,
                    cancelled: true,
                });
                return Ok(RunReport {
                    scenes: vec![SceneReport {
                        name: scene,
                        error: None,
                        cancelled: true,
                    }],
                });
            }
            std::thread::sleep(Duration::from_millis(delay));
            sink.emit(Event::MetricRow {
                scene: scene.clone(),
                table: stage.clone(),
                frame: format!("model_{i}.obj"),
                frame_index: i as usize,
                columns: vec!["area".into(), "volume".into()],
                values: vec![1.0 + i as f64, f64::NAN],
            });
            sink.emit(Event::Progress {
                scene: scene.clone(),
                stage: stage.clone(),
                done: i + 1,
                total: frames,
            });
        }
        let rel = PathBuf::from("scene1/Basic_Geometry/features_computed.csv");
        let full = self.out.join(&rel);
        std::fs::create_dir_all(full.parent().unwrap()).map_err(|e| e.to_string())?;
        std::fs::write(&full, "frame,area\nmodel_0.obj,1\n").map_err(|e| e.to_string())?;
        sink.emit(Event::Artifact {
            scene: scene.clone(),
            path: rel,
            kind: "csv".into(),
        });
        sink.emit(Event::Log {
            level: LogLevel::Info,
            scene: scene.clone(),
            message: "wrote table".into(),
        });
        sink.emit(Event::StageFinished {
            scene: scene.clone(),
            stage,
        });
        let error = self
            .text
            .contains("scenefail")
            .then(|| "bad mesh".to_owned());
        sink.emit(Event::SceneFinished {
            scene: scene.clone(),
            error: error.clone(),
            cancelled: false,
        });
        Ok(RunReport {
            scenes: vec![SceneReport {
                name: scene,
                error,
                cancelled: false,
            }],
        })
    }
}

impl AnalysisRunner for FakeRunner {
    fn load(
        &self,
        source: ConfigSource<'_>,
        _batch: bool,
    ) -> Result<Box<dyn PreparedAnalysis>, ConfigProblem> {
        let (text, base) = match source {
            ConfigSource::File(p) => (
                std::fs::read_to_string(p).unwrap(),
                p.parent().unwrap().to_path_buf(),
            ),
            ConfigSource::Yaml { text, base_dir } => (text.to_owned(), base_dir.to_path_buf()),
        };
        if text.contains("bad") {
            return Err(ConfigProblem {
                field: Some("Basic_Geometry.metrics".into()),
                message: "config.yaml: Basic_Geometry.metrics: expected 'all' or a list of metric names, found 3".into(),
            });
        }
        if text.contains("escape") {
            return Ok(Box::new(FakeJob {
                text,
                base: PathBuf::from("/"),
                out: PathBuf::from("/tmp/x"),
            }));
        }
        let out = base.join("Results");
        Ok(Box::new(FakeJob { text, base, out }))
    }
}

struct Env {
    root: tempfile::TempDir,
    data: tempfile::TempDir,
}

impl Env {
    fn new() -> Self {
        let root = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(root.path().join("data/scene1")).unwrap();
        Env {
            root,
            data: tempfile::tempdir().unwrap(),
        }
    }
    fn manager(&self, max: usize) -> Arc<Manager> {
        let roots = AllowedRoots::new(&[self.root.path().to_path_buf()]).unwrap();
        Manager::open(
            self.data.path(),
            roots,
            Arc::new(FakeRunner),
            &ManagerConfig {
                max_concurrent_runs: max,
            },
        )
        .unwrap()
    }
    fn config(&self, name: &str, text: &str) -> PathBuf {
        let p = self.root.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

fn from_path(p: &Path) -> CreateAnalysisRequest {
    CreateAnalysisRequest {
        config: Some(create_analysis_request::Config::ConfigPath(
            p.display().to_string(),
        )),
        ..Default::default()
    }
}

async fn watch_all(svc: &SessionsService, id: &str, from_seq: u64) -> Vec<SessionEvent> {
    let resp = svc
        .watch(tonic::Request::new(WatchRequest {
            id: id.into(),
            from_seq,
        }))
        .await
        .unwrap();
    let mut s = resp.into_inner();
    let mut out = Vec::new();
    let res = tokio::time::timeout(Duration::from_secs(30), async {
        while let Some(ev) = s.next().await {
            out.push(ev.unwrap());
        }
    })
    .await;
    assert!(res.is_ok(), "watch did not end");
    out
}

fn states(evs: &[SessionEvent]) -> Vec<SessionState> {
    evs.iter()
        .filter_map(|e| match &e.payload {
            Some(Payload::State(s)) => Some(s.state()),
            _ => None,
        })
        .collect()
}

#[tokio::test]
async fn session_runs_through_the_states_and_records_everything() {
    let env = Env::new();
    let m = env.manager(2);
    let svc = SessionsService::new(m.clone());
    let cfg = env.config("config.yaml", "frames: 4\n");
    let s = m.create_analysis(from_path(&cfg)).await.unwrap();
    assert_eq!(uuid::Uuid::parse_str(&s.id).unwrap().get_version_num(), 4);
    let evs = watch_all(&svc, &s.id, 0).await;
    assert_eq!(
        states(&evs),
        vec![
            SessionState::Queued,
            SessionState::Running,
            SessionState::Completed
        ]
    );
    let seqs: Vec<u64> = evs.iter().map(|e| e.seq).collect();
    assert_eq!(seqs, (1..=evs.len() as u64).collect::<Vec<_>>());
    let rows = evs
        .iter()
        .filter(|e| matches!(e.payload, Some(Payload::MetricRow(_))))
        .count();
    assert_eq!(rows, 4);
    let s = m.get(&s.id).unwrap();
    assert_eq!(s.state(), SessionState::Completed);
    assert_eq!(s.last_seq, evs.len() as u64);
    assert_eq!(s.scenes.len(), 1);
    assert_eq!(s.scenes[0].status, "completed");
    assert_eq!((s.scenes[0].frames_done, s.scenes[0].frames_total), (4, 4));
    assert_eq!(s.artifacts.len(), 1);
    assert_eq!(
        s.artifacts[0].path,
        "scene1/Basic_Geometry/features_computed.csv"
    );
    assert_eq!(s.artifacts[0].size_bytes, 25);
    assert_eq!(
        s.label,
        format!(
            "{}/config.yaml",
            env.root.path().file_name().unwrap().to_string_lossy()
        )
    );
    // replay from the middle
    let tail = watch_all(&svc, &s.id, 3).await;
    assert_eq!(tail.first().unwrap().seq, 3);
    assert_eq!(tail.len(), evs.len() - 2);
    // list, newest first
    let s2 = m.create_analysis(from_path(&cfg)).await.unwrap();
    let list = m.list().unwrap();
    assert_eq!(list[0].id, s2.id);
    assert_eq!(list[1].id, s.id);
}

#[tokio::test]
async fn failed_scene_and_failed_run_end_failed() {
    let env = Env::new();
    let m = env.manager(2);
    let svc = SessionsService::new(m.clone());
    let a = m
        .create_analysis(from_path(&env.config("a.yaml", "scenefail\n")))
        .await
        .unwrap();
    let b = m
        .create_analysis(from_path(&env.config("b.yaml", "wholefail\n")))
        .await
        .unwrap();
    let ea = watch_all(&svc, &a.id, 0).await;
    assert_eq!(states(&ea).last(), Some(&SessionState::Failed));
    let a = m.get(&a.id).unwrap();
    assert!(a.error.contains("bad mesh"), "{}", a.error);
    assert_eq!(a.scenes[0].status, "failed");
    watch_all(&svc, &b.id, 0).await;
    let b = m.get(&b.id).unwrap();
    assert_eq!(b.state(), SessionState::Failed);
    assert!(b.error.contains("/nowhere"));
}

#[tokio::test]
async fn cancel_ends_cancelled_and_then_is_a_failed_precondition() {
    let env = Env::new();
    let m = env.manager(2);
    let svc = SessionsService::new(m.clone());
    let s = m
        .create_analysis(from_path(
            &env.config("c.yaml", "frames: 1000\ndelay_ms: 5\n"),
        ))
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(100)).await;
    let c = m.cancel(&s.id).unwrap();
    assert!(matches!(
        c.state(),
        SessionState::Running | SessionState::Queued
    ));
    let evs = watch_all(&svc, &s.id, 0).await;
    assert_eq!(states(&evs).last(), Some(&SessionState::Cancelled));
    let s = m.get(&s.id).unwrap();
    assert_eq!(s.scenes[0].status, "cancelled");
    assert!(matches!(
        m.cancel(&s.id),
        Err(ManagerError::FailedPrecondition(_))
    ));
    assert!(matches!(
        m.cancel("no-such-id"),
        Err(ManagerError::NotFound(_))
    ));
    let st = tonic::Status::from(m.cancel(&s.id).unwrap_err());
    assert_eq!(st.code(), tonic::Code::FailedPrecondition);
}

#[tokio::test]
async fn sessions_beyond_the_limit_wait_queued() {
    let env = Env::new();
    let m = env.manager(1);
    let svc = SessionsService::new(m.clone());
    let cfg = env.config("q.yaml", "frames: 1000\ndelay_ms: 2\n");
    let a = m.create_analysis(from_path(&cfg)).await.unwrap();
    let b = m.create_analysis(from_path(&cfg)).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let (sa, sb) = (m.get(&a.id).unwrap().state(), m.get(&b.id).unwrap().state());
    // which one got the only slot is up to the scheduler
    let (running, queued) = match (sa, sb) {
        (SessionState::Running, SessionState::Queued) => (a.id, b.id),
        (SessionState::Queued, SessionState::Running) => (b.id, a.id),
        other => panic!("expected one running and one queued, got {other:?}"),
    };
    m.cancel(&queued).unwrap();
    m.cancel(&running).unwrap();
    watch_all(&svc, &running, 0).await;
    let eq = watch_all(&svc, &queued, 0).await;
    assert_eq!(
        states(&eq),
        vec![SessionState::Queued, SessionState::Cancelled]
    );
}

#[tokio::test]
async fn create_is_idempotent_by_request_id_also_after_restart() {
    let env = Env::new();
    let cfg = env.config("i.yaml", "frames: 1\n");
    let mut req = from_path(&cfg);
    req.request_id = "req-42".into();
    let id = {
        let m = env.manager(2);
        let a = m.create_analysis(req.clone()).await.unwrap();
        let b = m.create_analysis(req.clone()).await.unwrap();
        assert_eq!(a.id, b.id);
        assert_eq!(m.list().unwrap().len(), 1);
        let svc = SessionsService::new(m.clone());
        watch_all(&svc, &a.id, 0).await;
        m.shutdown(Duration::from_secs(5)).await;
        a.id
    };
    // give the old writer thread a moment to drop the database
    tokio::time::sleep(Duration::from_millis(100)).await;
    let m = env.manager(2);
    let c = m.create_analysis(req).await.unwrap();
    assert_eq!(c.id, id);
}

#[tokio::test]
async fn bad_config_and_paths_are_invalid_arguments_naming_the_field() {
    let env = Env::new();
    let m = env.manager(2);
    let e = m
        .create_analysis(from_path(&env.config("bad.yaml", "bad\n")))
        .await
        .unwrap_err();
    let st = tonic::Status::from(e);
    assert_eq!(st.code(), tonic::Code::InvalidArgument);
    assert!(
        st.message().contains("Basic_Geometry.metrics"),
        "{}",
        st.message()
    );
    assert_eq!(
        st.metadata().get("dynmesh-field").unwrap(),
        "Basic_Geometry.metrics"
    );

    let outside = tempfile::tempdir().unwrap();
    let p = outside.path().join("config.yaml");
    std::fs::write(&p, "frames: 1\n").unwrap();
    let st = tonic::Status::from(m.create_analysis(from_path(&p)).await.unwrap_err());
    assert_eq!(st.code(), tonic::Code::InvalidArgument);
    assert!(st.message().contains("config_path"), "{}", st.message());

    // symlink inside the root pointing outside
    let link = env.root.path().join("link.yaml");
    std::os::unix::fs::symlink(&p, &link).unwrap();
    let st = tonic::Status::from(m.create_analysis(from_path(&link)).await.unwrap_err());
    assert!(
        st.message().contains("config_path") && st.message().contains("outside"),
        "{}",
        st.message()
    );

    // `..` escape
    let name = outside
        .path()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let dotdot = env.root.path().join("..").join(name).join("config.yaml");
    let st = tonic::Status::from(m.create_analysis(from_path(&dotdot)).await.unwrap_err());
    assert_eq!(st.code(), tonic::Code::InvalidArgument);

    // yaml without base_dir / with base_dir outside
    let mut req = CreateAnalysisRequest {
        config: Some(create_analysis_request::Config::ConfigYaml(
            "frames: 1\n".into(),
        )),
        ..Default::default()
    };
    let st = tonic::Status::from(m.create_analysis(req.clone()).await.unwrap_err());
    assert!(st.message().contains("base_dir"));
    req.base_dir = outside.path().display().to_string();
    let st = tonic::Status::from(m.create_analysis(req.clone()).await.unwrap_err());
    assert!(st.message().contains("base_dir"));
    // yaml with a good base_dir works
    req.base_dir = env.root.path().display().to_string();
    m.create_analysis(req.clone()).await.unwrap();
    // out_dir outside
    req.out_dir = outside.path().join("Results").display().to_string();
    let st = tonic::Status::from(m.create_analysis(req).await.unwrap_err());
    assert!(st.message().contains("out_dir"), "{}", st.message());
    // a config whose data root is outside
    let st = tonic::Status::from(
        m.create_analysis(from_path(&env.config("e.yaml", "escape\n")))
            .await
            .unwrap_err(),
    );
    assert!(st.message().contains("Data.path_str"), "{}", st.message());
    // no config at all
    let st = tonic::Status::from(
        m.create_analysis(CreateAnalysisRequest::default())
            .await
            .unwrap_err(),
    );
    assert_eq!(st.code(), tonic::Code::InvalidArgument);
}

#[tokio::test]
async fn artifact_paths_are_confined_to_the_output_root() {
    let env = Env::new();
    let m = env.manager(2);
    let svc = SessionsService::new(m.clone());
    let s = m
        .create_analysis(from_path(&env.config("a.yaml", "frames: 1\n")))
        .await
        .unwrap();
    watch_all(&svc, &s.id, 0).await;
    std::fs::write(env.root.path().join("secret.txt"), "x").unwrap();
    m.artifact_file(&s.id, "scene1/Basic_Geometry/features_computed.csv")
        .unwrap();
    for bad in [
        "../secret.txt",
        "/etc/passwd",
        "scene1/../../secret.txt",
        "",
    ] {
        let st = tonic::Status::from(m.artifact_file(&s.id, bad).unwrap_err());
        assert_eq!(st.code(), tonic::Code::InvalidArgument, "{bad}");
    }
    let out = env.root.path().join("Results");
    std::os::unix::fs::symlink(env.root.path().join("secret.txt"), out.join("evil.txt")).unwrap();
    let st = tonic::Status::from(m.artifact_file(&s.id, "evil.txt").unwrap_err());
    assert_eq!(st.code(), tonic::Code::InvalidArgument);
    let st = tonic::Status::from(m.artifact_file(&s.id, "missing.csv").unwrap_err());
    assert_eq!(st.code(), tonic::Code::NotFound);
    let st = tonic::Status::from(m.artifact_file("nope", "x.csv").unwrap_err());
    assert_eq!(st.code(), tonic::Code::NotFound);
}

#[tokio::test]
async fn shutdown_interrupts_running_sessions_and_the_log_survives_a_restart() {
    let env = Env::new();
    let (id, n) = {
        let m = env.manager(2);
        let s = m
            .create_analysis(from_path(
                &env.config("s.yaml", "frames: 100000\ndelay_ms: 1\n"),
            ))
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(150)).await;
        m.shutdown(Duration::from_secs(10)).await;
        let s = m.get(&s.id).unwrap();
        assert_eq!(s.state(), SessionState::Interrupted);
        assert!(
            m.create_analysis(from_path(&env.config("t.yaml", "frames: 1\n")))
                .await
                .is_err()
        );
        (s.id, s.last_seq)
    };
    tokio::time::sleep(Duration::from_millis(100)).await;
    let m = env.manager(2);
    let s = m.get(&id).unwrap();
    assert_eq!(s.state(), SessionState::Interrupted);
    assert_eq!(s.last_seq, n);
    let svc = SessionsService::new(m.clone());
    let evs = watch_all(&svc, &id, 0).await;
    assert_eq!(evs.len() as u64, n);
    assert_eq!(
        states(&evs),
        vec![
            SessionState::Queued,
            SessionState::Running,
            SessionState::Interrupted
        ]
    );
    let st = svc
        .get(tonic::Request::new(dynmesh_proto::v1::GetSessionRequest {
            id: "unknown".into(),
        }))
        .await
        .unwrap_err();
    assert_eq!(st.code(), tonic::Code::NotFound);
}

#[tokio::test]
async fn slow_watchers_catch_up_from_the_log() {
    let env = Env::new();
    let m = env.manager(2);
    let svc = SessionsService::new(m.clone());
    let s = m
        .create_analysis(from_path(&env.config("l.yaml", "frames: 3000\n")))
        .await
        .unwrap();
    // several watchers; one does not read until the run has ended
    let slow = svc
        .watch(tonic::Request::new(WatchRequest {
            id: s.id.clone(),
            from_seq: 0,
        }))
        .await
        .unwrap();
    let fast = watch_all(&svc, &s.id, 0).await;
    assert_eq!(states(&fast).last(), Some(&SessionState::Completed));
    let mut slow = slow.into_inner();
    let mut got = Vec::new();
    while let Some(ev) = slow.next().await {
        got.push(ev.unwrap().seq);
    }
    assert_eq!(got, (1..=fast.len() as u64).collect::<Vec<_>>());
}
