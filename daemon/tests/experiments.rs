//! Virtual-lab experiment sessions with the real engine, on small generated
//! meshes (an icosphere of 162 vertices: a few milliseconds per step).
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use dynmesh_proto::v1::sessions_server::Sessions;
use dynmesh_proto::v1::{
    CreateExperimentRequest, FetchArtifactRequest, Session, SessionEvent, SessionKind,
    SessionState, WatchRequest, create_experiment_request, session_event::Payload,
};
use dynmeshd::{AllowedRoots, EngineRunner, Manager, ManagerConfig, SessionsService};
use tokio_stream::StreamExt;

const TINY: &str = "exp_name: tiny
mesh: {icosphere: {subdivisions: 2}}
params: passive_relaxation
total_time: 0.05
dt_max: 0.01
save_formats: [obj, vtp]
";

struct Env {
    root: tempfile::TempDir,
    data: tempfile::TempDir,
}

impl Env {
    fn new() -> Self {
        Env {
            root: tempfile::tempdir().unwrap(),
            data: tempfile::tempdir().unwrap(),
        }
    }
    fn root(&self) -> PathBuf {
        std::fs::canonicalize(self.root.path()).unwrap()
    }
    fn manager(&self) -> Arc<Manager> {
        let roots = AllowedRoots::new(&[self.root.path().to_path_buf()]).unwrap();
        Manager::open(
            self.data.path(),
            roots,
            Arc::new(EngineRunner),
            &ManagerConfig {
                max_concurrent_runs: 2,
            },
        )
        .unwrap()
    }
    fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.root.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

fn from_yaml(text: &str, out_dir: &Path) -> CreateExperimentRequest {
    CreateExperimentRequest {
        experiment: Some(create_experiment_request::Experiment::ExperimentYaml(
            text.into(),
        )),
        out_dir: out_dir.display().to_string(),
        ..Default::default()
    }
}

fn from_path(p: &Path) -> CreateExperimentRequest {
    CreateExperimentRequest {
        experiment: Some(create_experiment_request::Experiment::ExperimentPath(
            p.display().to_string(),
        )),
        ..Default::default()
    }
}

async fn watch_all(svc: &SessionsService, id: &str) -> Vec<SessionEvent> {
    let resp = svc
        .watch(tonic::Request::new(WatchRequest {
            id: id.into(),
            from_seq: 0,
        }))
        .await
        .unwrap();
    let mut s = resp.into_inner();
    let mut out = Vec::new();
    let res = tokio::time::timeout(Duration::from_secs(120), async {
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

async fn fetch(svc: &SessionsService, id: &str, path: &str) -> Vec<u8> {
    let resp = svc
        .fetch_artifact(tonic::Request::new(FetchArtifactRequest {
            id: id.into(),
            path: path.into(),
        }))
        .await
        .unwrap();
    let mut s = resp.into_inner();
    let mut out = Vec::new();
    while let Some(chunk) = s.next().await {
        out.extend_from_slice(&chunk.unwrap().data);
    }
    out
}

fn params_json(s: &Session) -> serde_json::Value {
    let exp = &s.scenes[0].scene;
    let text =
        std::fs::read_to_string(Path::new(&s.out_dir).join(exp).join("params.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn experiment_session_completes_streams_progress_rows_and_serves_its_frames() {
    let env = Env::new();
    let m = env.manager();
    let svc = SessionsService::new(m.clone());
    let out = env.root().join("lab");
    let s = m.create_experiment(from_yaml(TINY, &out)).await.unwrap();
    assert_eq!(s.kind(), SessionKind::Experiment);
    assert_eq!(s.label, "tiny");
    assert_eq!(s.out_dir, out.display().to_string());
    assert_eq!(s.scenes[0].scene, "tiny");
    assert!(s.config_yaml.contains("passive_relaxation"));

    let evs = watch_all(&svc, &s.id).await;
    assert_eq!(
        states(&evs),
        vec![
            SessionState::Queued,
            SessionState::Running,
            SessionState::Completed
        ]
    );
    let progress: Vec<_> = evs
        .iter()
        .filter_map(|e| match &e.payload {
            Some(Payload::Progress(p)) => Some(p.clone()),
            _ => None,
        })
        .collect();
    assert!(!progress.is_empty());
    assert!(
        progress
            .iter()
            .all(|p| p.stage == "Virtual_lab" && p.total == 1000 && p.scene == "tiny")
    );
    assert_eq!(progress.last().unwrap().done, 1000, "{progress:?}");
    let rows: Vec<_> = evs
        .iter()
        .filter_map(|e| match &e.payload {
            Some(Payload::MetricRow(r)) => Some(r.clone()),
            _ => None,
        })
        .collect();
    // frame 0 and one per step (save_every 1, 5 steps)
    assert_eq!(rows.len(), 6);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!((r.table.as_str(), r.frame_index), ("metrics", k as u64));
        assert_eq!(r.columns.len(), r.values.len());
        let vol = r.columns.iter().position(|c| c == "Volume").unwrap();
        assert!(
            r.values[vol] > 3.0 && r.values[vol] < 4.5,
            "{}",
            r.values[vol]
        );
    }
    let time = rows[5].columns.iter().position(|c| c == "Time").unwrap();
    assert!((rows[5].values[time] - 0.05).abs() < 1e-9);
    assert!(evs.iter().any(|e| matches!(&e.payload,
        Some(Payload::Log(l)) if l.message.contains("completed: 5 steps"))));

    let s = m.get(&s.id).unwrap();
    assert_eq!(s.state(), SessionState::Completed);
    assert_eq!(s.scenes[0].status, "completed");
    // the run folder is the session's output directory
    let run_dir = PathBuf::from(&s.out_dir);
    assert_eq!(run_dir.parent(), Some(out.as_path()));
    assert!(
        run_dir
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("Experiment_001_")
    );
    let paths: Vec<&str> = s.artifacts.iter().map(|a| a.path.as_str()).collect();
    for want in [
        "tiny/frame_0000.obj",
        "tiny/frame_0000_fields.npz",
        "tiny/frame_0005.vtp",
        "tiny/metrics.csv",
        "tiny/params.json",
    ] {
        assert!(paths.contains(&want), "{want} not in {paths:?}");
    }
    for a in &s.artifacts {
        let on_disk = std::fs::read(run_dir.join(&a.path)).unwrap();
        assert_eq!(a.size_bytes, on_disk.len() as u64, "{}", a.path);
    }
    // FetchArtifact serves the experiment's files
    let got = fetch(&svc, &s.id, "tiny/frame_0005.vtp").await;
    assert_eq!(
        got,
        std::fs::read(run_dir.join("tiny/frame_0005.vtp")).unwrap()
    );
    let csv = String::from_utf8(fetch(&svc, &s.id, "tiny/metrics.csv").await).unwrap();
    assert!(csv.starts_with("Time,Step,dt,Area,Volume,"));
    assert_eq!(csv.lines().count(), 7);
    let p = params_json(&s);
    assert_eq!(p["interrupted_by_user"], serde_json::json!(false));
    assert_eq!(p["status"], serde_json::json!("completed"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn experiment_file_with_a_relative_mesh_and_the_default_output_root() {
    let env = Env::new();
    let m = env.manager();
    let svc = SessionsService::new(m.clone());
    // a mesh file beside the experiment file
    let mesh = dynmesh_meshio::encode_obj(&dynmesh_mesh::shapes::icosphere(1, 1.0));
    std::fs::create_dir_all(env.root.path().join("meshes")).unwrap();
    std::fs::write(env.root.path().join("meshes/ball.obj"), mesh).unwrap();
    let p = env.file(
        "ball.yaml",
        "exp_name: ball\nmesh: meshes/ball.obj\nparams: passive_relaxation\ntotal_time: 0.02\ndt_max: 0.01\n",
    );
    let mut req = from_path(&p);
    req.request_id = "ball-1".into();
    let s = m.create_experiment(req.clone()).await.unwrap();
    let again = m.create_experiment(req).await.unwrap();
    assert_eq!(s.id, again.id);
    let root_name = env
        .root()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    assert_eq!(s.label, "ball");
    assert_eq!(
        s.out_dir,
        env.root().join("Results/Virtual_lab").display().to_string()
    );
    let evs = watch_all(&svc, &s.id).await;
    assert_eq!(states(&evs).last(), Some(&SessionState::Completed));
    let s = m.get(&s.id).unwrap();
    assert!(
        s.out_dir
            .starts_with(&env.root().join("Results/Virtual_lab").display().to_string()),
        "{} ({root_name})",
        s.out_dir
    );
    let frame = PathBuf::from(&s.out_dir).join("ball/frame_0000.obj");
    assert_eq!(dynmesh_meshio::read_mesh(&frame).unwrap().n_vertices(), 42);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_stops_the_simulation_saves_it_and_ends_cancelled() {
    let env = Env::new();
    let m = env.manager();
    let svc = SessionsService::new(m.clone());
    let yaml = "exp_name: long
mesh: {icosphere: {subdivisions: 2}}
params: passive_relaxation
total_time: 1000.0
dt_max: 0.01
save_every: 50
";
    let s = m
        .create_experiment(from_yaml(yaml, &env.root().join("lab")))
        .await
        .unwrap();
    // wait until the simulation has taken steps, then cancel
    let mut stream = svc
        .watch(tonic::Request::new(WatchRequest {
            id: s.id.clone(),
            from_seq: 0,
        }))
        .await
        .unwrap()
        .into_inner();
    let seen = tokio::time::timeout(Duration::from_secs(60), async {
        while let Some(ev) = stream.next().await {
            if let Some(Payload::Progress(p)) = ev.unwrap().payload
                && p.stage == "Virtual_lab"
                && p.done > 0
            {
                return true;
            }
        }
        false
    })
    .await
    .unwrap();
    assert!(seen, "no progress before the end");
    m.cancel(&s.id).unwrap();
    let evs = watch_all(&svc, &s.id).await;
    assert_eq!(states(&evs).last(), Some(&SessionState::Cancelled));
    let s = m.get(&s.id).unwrap();
    assert_eq!(s.state(), SessionState::Cancelled);
    assert_eq!(s.scenes[0].status, "cancelled");
    let p = params_json(&s);
    assert_eq!(p["interrupted_by_user"], serde_json::json!(true));
    assert!(p["reached_time"].as_f64().unwrap() < 1000.0);
    // the last state was saved as a frame and listed
    assert!(
        s.artifacts
            .iter()
            .any(|a| a.path == "long/params.json" && a.size_bytes > 0)
    );
    let frames = s
        .artifacts
        .iter()
        .filter(|a| a.path.ends_with(".obj"))
        .count();
    assert!(frames >= 2, "{frames} frames");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_integration_failure_ends_failed_with_the_diagnostic() {
    let env = Env::new();
    let m = env.manager();
    let svc = SessionsService::new(m.clone());
    // a CFL limit no step can meet above min_dt
    let yaml = "exp_name: unstable
mesh: {ellipsoid: {subdivisions: 2, axes: [1.5, 1.0, 0.7]}}
params: passive_relaxation
config: {cfl: 0.0001, min_dt: 0.005}
total_time: 0.05
dt_max: 0.01
";
    let s = m
        .create_experiment(from_yaml(yaml, &env.root().join("lab")))
        .await
        .unwrap();
    let evs = watch_all(&svc, &s.id).await;
    assert_eq!(states(&evs).last(), Some(&SessionState::Failed));
    let s = m.get(&s.id).unwrap();
    assert!(s.error.contains("min_dt"), "{}", s.error);
    assert_eq!(s.scenes[0].status, "failed");
    let p = params_json(&s);
    assert_eq!(p["status"], serde_json::json!("failed"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_experiment_is_an_invalid_argument_naming_the_file_and_the_key() {
    let env = Env::new();
    let m = env.manager();
    let out = env.root().join("lab");
    let check = |e: dynmeshd::ManagerError, needles: &[&str], field: &str| {
        let st = tonic::Status::from(e);
        assert_eq!(st.code(), tonic::Code::InvalidArgument, "{}", st.message());
        for n in needles {
            assert!(st.message().contains(n), "{n}: {}", st.message());
        }
        assert_eq!(st.metadata().get("dynmesh-field").unwrap(), field);
    };
    // inline YAML: the source is experiment_yaml
    for (yaml, field) in [
        (
            "mesh: {icosphere: {subdivisions: 2}}\ntotal_time: -1\n",
            "total_time",
        ),
        (
            "mesh: {icosphere: {subdivisions: 2}}\nwobble: 1\n",
            "wobble",
        ),
        ("total_time: 1\n", "mesh"),
        (
            "mesh: {icosphere: {subdivisions: 2}}\nconfig: {cfl: fast}\n",
            "config.cfl",
        ),
    ] {
        let e = m
            .create_experiment(from_yaml(yaml, &out))
            .await
            .unwrap_err();
        check(e, &["experiment_yaml", field], field);
    }
    // a file: the message names it
    let p = env.file(
        "bad.yaml",
        "mesh: {icosphere: {subdivisions: 2}}\nparams: no_such_preset\n",
    );
    let e = m.create_experiment(from_path(&p)).await.unwrap_err();
    check(
        e,
        &["bad.yaml", "params", "no_such_preset"],
        "params.preset",
    );
    let p = env.file("syntax.yaml", "mesh: [unclosed\n");
    let st = tonic::Status::from(m.create_experiment(from_path(&p)).await.unwrap_err());
    assert_eq!(st.code(), tonic::Code::InvalidArgument);
    assert!(st.message().contains("syntax.yaml"), "{}", st.message());
    assert_eq!(st.metadata().get("dynmesh-field").unwrap(), "experiment");
    // a missing mesh file, one outside the roots
    let p = env.file("nomesh.yaml", "mesh: nowhere.obj\n");
    let e = m.create_experiment(from_path(&p)).await.unwrap_err();
    check(e, &["nomesh.yaml", "mesh", "does not exist"], "mesh");
    let outside = tempfile::tempdir().unwrap();
    let ext = outside.path().join("ball.obj");
    std::fs::write(&ext, b"v 0 0 0\n").unwrap();
    let p = env.file("outside.yaml", &format!("mesh: {}\n", ext.display()));
    let e = m.create_experiment(from_path(&p)).await.unwrap_err();
    check(e, &["outside.yaml", "mesh", "outside"], "mesh");
    // output folders outside the roots
    let e = m
        .create_experiment(from_yaml(TINY, &outside.path().join("lab")))
        .await
        .unwrap_err();
    check(e, &["out_dir", "outside"], "out_dir");
    let yaml = format!("{TINY}output_root: {}\n", outside.path().display());
    let e = m
        .create_experiment(from_yaml(&yaml, Path::new("")))
        .await
        .unwrap_err();
    check(e, &["experiment_yaml", "output_root"], "output_root");
    // no experiment at all, an experiment file outside the roots
    let e = m
        .create_experiment(CreateExperimentRequest::default())
        .await
        .unwrap_err();
    check(e, &["experiment"], "experiment");
    let ext_yaml = outside.path().join("e.yaml");
    std::fs::write(&ext_yaml, TINY).unwrap();
    let e = m.create_experiment(from_path(&ext_yaml)).await.unwrap_err();
    check(e, &["experiment_path", "outside"], "experiment_path");
    // nothing was created
    assert!(m.list().unwrap().is_empty());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_experiment_is_interrupted_by_a_shutdown_and_stays_so_after_a_restart() {
    let env = Env::new();
    let yaml = "exp_name: long
mesh: {icosphere: {subdivisions: 2}}
params: passive_relaxation
total_time: 1000.0
dt_max: 0.01
save_every: 100
";
    let id = {
        let m = env.manager();
        let s = m
            .create_experiment(from_yaml(yaml, &env.root().join("lab")))
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(300)).await;
        m.shutdown(Duration::from_secs(20)).await;
        let s = m.get(&s.id).unwrap();
        assert_eq!(s.state(), SessionState::Interrupted);
        s.id
    };
    tokio::time::sleep(Duration::from_millis(100)).await;
    let m = env.manager();
    let s = m.get(&id).unwrap();
    assert_eq!(s.state(), SessionState::Interrupted);
    assert_eq!(s.kind(), SessionKind::Experiment);
}
