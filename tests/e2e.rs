//! End-to-end: the real daemon in-process on 127.0.0.1:0, driven by the Rust
//! client and by the `dynmesh` CLI, over real camel frames.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::time::Duration;

use dynmesh_client::v1::{SessionEvent, SessionState, session_event::Payload};
use dynmesh_client::{CreateOptions, DynmeshClient, final_state};
use tokio::sync::oneshot;

const EXAMPLES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../examples/Mesh_models/scene1"
);

const GOOD_CONFIG: &str = "Data: {path_str: './Mesh_models'}\n\
Basic_Geometry: {compute_basicGeo: True, plot_basicGeo: True, metrics: 'all'}\n";

/// A temp folder with `Mesh_models/scene1/model_{i}.obj` (copies of the
/// example camel frames) and `config.yaml`.
fn scene(frames: usize) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("Mesh_models/scene1");
    std::fs::create_dir_all(&s).unwrap();
    for i in 0..frames {
        let src = Path::new(EXAMPLES).join(format!("model_{}.obj", i % 10));
        let dst = s.join(format!("model_{i}.obj"));
        // hard links keep long scenes cheap; copy across file systems
        if std::fs::hard_link(&src, &dst).is_err() {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
    let cfg = dir.path().join("config.yaml");
    std::fs::write(&cfg, GOOD_CONFIG).unwrap();
    (dir, cfg)
}

struct TestDaemon {
    addr: String,
    stop: Option<oneshot::Sender<()>>,
    handle: tokio::task::JoinHandle<Result<(), dynmeshd::DaemonError>>,
}

impl TestDaemon {
    async fn start(data_dir: &Path, root: &Path) -> TestDaemon {
        let mut cfg =
            dynmeshd::DaemonConfig::new("127.0.0.1:0".parse().unwrap(), data_dir.to_path_buf());
        cfg.allow_roots = vec![root.to_path_buf()];
        let d = dynmeshd::Daemon::bind(cfg).await.unwrap();
        let addr = format!("http://{}", d.local_addr());
        let (tx, rx) = oneshot::channel::<()>();
        let handle = tokio::spawn(d.serve(async move {
            let _ = rx.await;
        }));
        TestDaemon {
            addr,
            stop: Some(tx),
            handle,
        }
    }

    async fn client(&self) -> DynmeshClient {
        DynmeshClient::connect(self.addr.clone()).await.unwrap()
    }

    async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        tokio::time::timeout(Duration::from_secs(60), &mut self.handle)
            .await
            .unwrap()
            .unwrap()
            .unwrap();
    }
}

async fn watch_to_end(c: &DynmeshClient, id: &str) -> (Vec<SessionEvent>, SessionState) {
    let mut s = c.watch(id, 0).await.unwrap();
    let mut evs = Vec::new();
    let mut fin = None;
    let r = tokio::time::timeout(Duration::from_secs(300), async {
        while let Some(ev) = s.next().await {
            let ev = ev.unwrap();
            if let Some(f) = final_state(&ev) {
                fin = Some(f);
            }
            evs.push(ev);
        }
    })
    .await;
    assert!(r.is_ok(), "watch timed out");
    (evs, fin.expect("no final state"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn analysis_completes_with_rows_and_byte_identical_artifacts() {
    let (root, cfg) = scene(3);
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let c = d.client().await;
    let s = c
        .create_analysis_from_path(&cfg, &CreateOptions::default())
        .await
        .unwrap();
    assert_eq!(s.state(), SessionState::Queued);
    let (evs, fin) = watch_to_end(&c, &s.id).await;
    let s = c.get(&s.id).await.unwrap();
    assert_eq!(fin, SessionState::Completed, "error: {}", s.error);
    let mut frames: Vec<u64> = evs
        .iter()
        .filter_map(|e| match &e.payload {
            Some(Payload::MetricRow(r)) => Some(r.frame_index),
            _ => None,
        })
        .collect();
    frames.sort_unstable();
    assert_eq!(frames, vec![0, 1, 2]);
    assert_eq!(s.scenes.len(), 1);
    assert_eq!(s.scenes[0].status, "completed");
    assert_eq!(s.scenes[0].frames_total, 3);
    let csv = s
        .artifacts
        .iter()
        .find(|a| a.path.ends_with("Basic_Geometry/features_computed.csv"))
        .unwrap_or_else(|| panic!("no features_computed.csv in {:?}", s.artifacts));
    let on_disk = std::fs::read(Path::new(&s.out_dir).join(&csv.path)).unwrap();
    assert_eq!(csv.size_bytes, on_disk.len() as u64);
    let dest = root.path().join("fetched.csv");
    let n = c.fetch_artifact(&s.id, &csv.path, &dest).await.unwrap();
    assert_eq!(n, on_disk.len() as u64);
    assert_eq!(std::fs::read(&dest).unwrap(), on_disk);
    // every artifact, keeping relative paths
    let all = tempfile::tempdir().unwrap();
    let files = c.fetch_all(&s.id, all.path()).await.unwrap();
    assert_eq!(files.len(), s.artifacts.len());
    for a in &s.artifacts {
        let got = std::fs::read(all.path().join(&a.path)).unwrap();
        assert_eq!(
            got,
            std::fs::read(Path::new(&s.out_dir).join(&a.path)).unwrap(),
            "{}",
            a.path
        );
    }
    // traversal is refused
    let e = c
        .fetch_artifact(&s.id, "../config.yaml", root.path().join("x"))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Some(tonic::Code::InvalidArgument));
    // A local `dynmesh run` of the same config writes the same table, byte for byte.
    let local_out = root.path().join("local-results");
    let o = std::process::Command::new(dynmesh_bin())
        .args(["run", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&local_out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(local_out.join(&csv.path)).unwrap(), on_disk);
    d.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_config_and_outside_paths_are_invalid_arguments() {
    let (root, _cfg) = scene(1);
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let c = d.client().await;
    let bad = root.path().join("bad.yaml");
    std::fs::write(
        &bad,
        "Data: {path_str: './Mesh_models'}\nBasic_Geometry: {compute_basicGeo: True, metrics: 3}\n",
    )
    .unwrap();
    let e = c
        .create_analysis_from_path(&bad, &CreateOptions::default())
        .await
        .unwrap_err();
    assert_eq!(e.code(), Some(tonic::Code::InvalidArgument), "{e}");
    assert!(e.to_string().contains("Basic_Geometry.metrics"), "{e}");
    // the same as YAML text
    let yaml = std::fs::read_to_string(&bad).unwrap();
    let e = c
        .create_analysis_from_yaml(yaml, root.path(), &CreateOptions::default())
        .await
        .unwrap_err();
    assert!(e.to_string().contains("Basic_Geometry.metrics"), "{e}");
    // a config outside the allowed root
    let outside = tempfile::tempdir().unwrap();
    let p = outside.path().join("config.yaml");
    std::fs::write(&p, GOOD_CONFIG).unwrap();
    let e = c
        .create_analysis_from_path(&p, &CreateOptions::default())
        .await
        .unwrap_err();
    assert_eq!(e.code(), Some(tonic::Code::InvalidArgument));
    assert!(e.to_string().contains("config_path"), "{e}");
    // an output folder outside it
    let opts = CreateOptions {
        out_dir: Some(outside.path().join("Results")),
        ..Default::default()
    };
    let e = c
        .create_analysis_from_path(root.path().join("config.yaml"), &opts)
        .await
        .unwrap_err();
    assert_eq!(e.code(), Some(tonic::Code::InvalidArgument));
    assert!(e.to_string().contains("out_dir"), "{e}");
    d.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_of_a_long_session_ends_cancelled() {
    let (root, cfg) = scene(400);
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let c = d.client().await;
    let s = c
        .create_analysis_from_path(&cfg, &CreateOptions::default())
        .await
        .unwrap();
    // wait until it is really running (a metric row or progress arrived), then cancel
    let mut w = c.watch(&s.id, 0).await.unwrap();
    while let Some(ev) = w.next().await {
        match ev.unwrap().payload {
            Some(Payload::MetricRow(_)) => break,
            Some(Payload::Progress(p)) if p.done > 0 => break,
            _ => {}
        }
    }
    let after = c.cancel(&s.id).await.unwrap();
    assert!(
        matches!(after.state(), SessionState::Running | SessionState::Queued),
        "{:?}",
        after.state()
    );
    let (_, fin) = watch_to_end(&c, &s.id).await;
    assert_eq!(fin, SessionState::Cancelled);
    let s = c.get(&s.id).await.unwrap();
    assert_eq!(s.state(), SessionState::Cancelled);
    let e = c.cancel(&s.id).await.unwrap_err();
    assert_eq!(e.code(), Some(tonic::Code::FailedPrecondition));
    d.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_ids_are_not_found() {
    let root = tempfile::tempdir().unwrap();
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let c = d.client().await;
    let id = "00000000-0000-4000-8000-000000000000";
    assert_eq!(
        c.get(id).await.unwrap_err().code(),
        Some(tonic::Code::NotFound)
    );
    assert_eq!(
        c.cancel(id).await.unwrap_err().code(),
        Some(tonic::Code::NotFound)
    );
    assert_eq!(
        c.watch(id, 0).await.err().and_then(|e| e.code()),
        Some(tonic::Code::NotFound)
    );
    let e = c
        .fetch_artifact(id, "a.csv", root.path().join("a.csv"))
        .await
        .unwrap_err();
    assert_eq!(e.code(), Some(tonic::Code::NotFound));
    d.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sessions_and_their_events_survive_a_restart() {
    let (root, cfg) = scene(2);
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let c = d.client().await;
    let s = c
        .create_analysis_from_path(
            &cfg,
            &CreateOptions {
                label: Some("restart".into()),
                ..Default::default()
            },
        )
        .await
        .unwrap();
    let (before, fin) = watch_to_end(&c, &s.id).await;
    assert_eq!(fin, SessionState::Completed);
    drop(c);
    d.stop().await;

    let d = TestDaemon::start(data.path(), root.path()).await;
    let c = d.client().await;
    let list = c.list().await.unwrap();
    let again = list
        .iter()
        .find(|x| x.id == s.id)
        .expect("session listed after restart");
    assert_eq!(again.state(), SessionState::Completed);
    assert_eq!(again.label, "restart");
    let (after, fin) = watch_to_end(&c, &s.id).await;
    assert_eq!(fin, SessionState::Completed);
    // NaN != NaN, so compare the printed form
    assert_eq!(format!("{after:?}"), format!("{before:?}"));
    // replay from the middle
    let mut w = c.watch(&s.id, 3).await.unwrap();
    let first = w.next().await.unwrap().unwrap();
    assert_eq!(first.seq, 3);
    d.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_serves_and_reflection_lists_the_service() {
    use tonic_health::pb::{
        HealthCheckRequest, health_check_response::ServingStatus, health_client::HealthClient,
    };
    let root = tempfile::tempdir().unwrap();
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let channel = tonic::transport::Endpoint::from_shared(d.addr.clone())
        .unwrap()
        .connect()
        .await
        .unwrap();

    let mut h = HealthClient::new(channel.clone());
    for service in ["", "dynmesh.v1.Sessions"] {
        let r = h
            .check(HealthCheckRequest {
                service: service.into(),
            })
            .await
            .unwrap()
            .into_inner();
        assert_eq!(r.status(), ServingStatus::Serving, "{service:?}");
    }

    {
        use tonic_reflection::pb::v1::{
            ServerReflectionRequest, server_reflection_client::ServerReflectionClient,
            server_reflection_request::MessageRequest, server_reflection_response::MessageResponse,
        };
        let mut r = ServerReflectionClient::new(channel.clone());
        let req = ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::ListServices(String::new())),
        };
        let mut resp = r
            .server_reflection_info(tokio_stream::iter(vec![req]))
            .await
            .unwrap()
            .into_inner();
        let msg = resp.message().await.unwrap().unwrap();
        let Some(MessageResponse::ListServicesResponse(list)) = msg.message_response else {
            panic!("{msg:?}")
        };
        let names: Vec<String> = list.service.into_iter().map(|s| s.name).collect();
        assert!(
            names.iter().any(|n| n == "dynmesh.v1.Sessions"),
            "{names:?}"
        );
        assert!(
            names.iter().any(|n| n == "grpc.health.v1.Health"),
            "{names:?}"
        );
        // and the file defining it can be fetched
        let req = ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::FileContainingSymbol(
                "dynmesh.v1.Sessions".into(),
            )),
        };
        let mut resp = r
            .server_reflection_info(tokio_stream::iter(vec![req]))
            .await
            .unwrap()
            .into_inner();
        let msg = resp.message().await.unwrap().unwrap();
        assert!(
            matches!(
                msg.message_response,
                Some(MessageResponse::FileDescriptorResponse(_))
            ),
            "{msg:?}"
        );
    }
    {
        use tonic_reflection::pb::v1alpha::{
            ServerReflectionRequest, server_reflection_client::ServerReflectionClient,
            server_reflection_request::MessageRequest, server_reflection_response::MessageResponse,
        };
        let mut r = ServerReflectionClient::new(channel);
        let req = ServerReflectionRequest {
            host: String::new(),
            message_request: Some(MessageRequest::ListServices(String::new())),
        };
        let mut resp = r
            .server_reflection_info(tokio_stream::iter(vec![req]))
            .await
            .unwrap()
            .into_inner();
        let msg = resp.message().await.unwrap().unwrap();
        let Some(MessageResponse::ListServicesResponse(list)) = msg.message_response else {
            panic!("{msg:?}")
        };
        assert!(list.service.iter().any(|s| s.name == "dynmesh.v1.Sessions"));
    }
    d.stop().await;
}

/// `target/<profile>/dynmesh` next to this test executable, built first
/// (cargo does not build other packages' binaries for this test).
fn dynmesh_bin() -> PathBuf {
    built_bin("dynmesh-client", "dynmesh")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cli_submit_watch_fetch_ls() {
    let bin = dynmesh_bin();
    let (root, cfg) = scene(2);
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let addr = d.addr.clone();
    let run = move |args: Vec<String>| {
        let bin = bin.clone();
        let addr = addr.clone();
        tokio::task::spawn_blocking(move || {
            std::process::Command::new(&bin)
                .arg("--addr")
                .arg(&addr)
                .args(&args)
                .output()
                .unwrap()
        })
    };
    let out = run(vec![
        "submit".into(),
        "--config".into(),
        cfg.display().to_string(),
    ])
    .await
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let id = stdout.lines().last().unwrap().trim().to_owned();
    assert_eq!(id.len(), 36, "{stdout}");

    let out = run(vec!["watch".into(), id.clone()]).await.unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("COMPLETED"), "{text}");
    assert!(text.contains("row scene1"), "{text}");

    let dest = root.path().join("fetched");
    let out = run(vec![
        "fetch".into(),
        id.clone(),
        "--out".into(),
        dest.display().to_string(),
    ])
    .await
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c = d.client().await;
    let s = c.get(&id).await.unwrap();
    for a in &s.artifacts {
        assert_eq!(
            std::fs::read(dest.join(&a.path)).unwrap(),
            std::fs::read(Path::new(&s.out_dir).join(&a.path)).unwrap()
        );
    }

    let out = run(vec!["ls".into()]).await.unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains(&id));

    // a cancelled/ended session: cancel fails with a clear message
    let out = run(vec!["cancel".into(), id.clone()]).await.unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("FAILED_PRECONDITION"));

    // nothing listening: a clear error, no panic
    let out = tokio::task::spawn_blocking({
        let bin = dynmesh_bin();
        move || {
            std::process::Command::new(bin)
                .args(["--addr", "http://127.0.0.1:1", "ls"])
                .output()
                .unwrap()
        }
    })
    .await
    .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot connect") && err.contains("127.0.0.1:1"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    d.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cli_lab_submit_watch_get_fetch_of_an_experiment() {
    let bin = dynmesh_bin();
    let root = tempfile::tempdir().unwrap();
    let exp = root.path().join("tiny.yaml");
    std::fs::write(
        &exp,
        "exp_name: tiny\nmesh: {icosphere: {subdivisions: 2}}\nparams: passive_relaxation\n\
         total_time: 0.05\ndt_max: 0.01\n",
    )
    .unwrap();
    let data = tempfile::tempdir().unwrap();
    let d = TestDaemon::start(data.path(), root.path()).await;
    let addr = d.addr.clone();
    let run = move |args: Vec<String>| {
        let bin = bin.clone();
        let addr = addr.clone();
        tokio::task::spawn_blocking(move || {
            std::process::Command::new(&bin)
                .arg("--addr")
                .arg(&addr)
                .args(&args)
                .output()
                .unwrap()
        })
    };
    let out_root = root.path().join("lab");
    let out = run(vec![
        "lab".into(),
        "submit".into(),
        exp.display().to_string(),
        "--out".into(),
        out_root.display().to_string(),
        "--label".into(),
        "cli experiment".into(),
    ])
    .await
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let id = stdout.lines().last().unwrap().trim().to_owned();
    assert_eq!(id.len(), 36, "{stdout}");

    let out = run(vec!["watch".into(), id.clone()]).await.unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("COMPLETED"), "{text}");
    assert!(
        text.contains("progress tiny Virtual_lab 1000/1000"),
        "{text}"
    );
    assert!(text.contains("row tiny metrics #5 frame_0005"), "{text}");
    assert!(text.contains("artifact tiny/frame_0005.obj"), "{text}");

    let out = run(vec!["get".into(), id.clone()]).await.unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(text.contains("kind:     experiment"), "{text}");
    assert!(text.contains("label:    cli experiment"), "{text}");

    let dest = root.path().join("fetched");
    let out = run(vec![
        "fetch".into(),
        id.clone(),
        "--out".into(),
        dest.display().to_string(),
    ])
    .await
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = d.client().await.get(&id).await.unwrap();
    assert!(
        Path::new(&s.out_dir).starts_with(&out_root),
        "{}",
        s.out_dir
    );
    assert!(s.artifacts.iter().any(|a| a.path == "tiny/metrics.csv"));
    for a in &s.artifacts {
        assert_eq!(
            std::fs::read(dest.join(&a.path)).unwrap(),
            std::fs::read(Path::new(&s.out_dir).join(&a.path)).unwrap()
        );
    }

    // a bad experiment file: INVALID_ARGUMENT naming the file and the key
    let bad = root.path().join("bad.yaml");
    std::fs::write(
        &bad,
        "mesh: {icosphere: {subdivisions: 2}}\ntotal_time: soon\n",
    )
    .unwrap();
    let out = run(vec![
        "lab".into(),
        "submit".into(),
        bad.display().to_string(),
    ])
    .await
    .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("INVALID_ARGUMENT") && err.contains("bad.yaml") && err.contains("total_time"),
        "{err}"
    );
    d.stop().await;
}

/// `target/<profile>/<name>` of package `pkg`, built first.
fn built_bin(pkg: &str, name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(Path::parent).unwrap().to_path_buf();
    let profile = match profile_dir.file_name().and_then(|n| n.to_str()) {
        Some("debug") | None => "dev".to_owned(),
        Some(other) => other.to_owned(),
    };
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let _ = std::process::Command::new(cargo)
        .args([
            "build",
            "-q",
            "-p",
            pkg,
            "--bin",
            name,
            "--profile",
            &profile,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status();
    let bin = profile_dir.join(name);
    assert!(bin.exists(), "no {}", bin.display());
    bin
}

#[test]
fn daemon_binary_prints_its_address_and_stops_on_sigterm() {
    use std::io::{BufRead, BufReader};
    let bin = built_bin("dynmeshd", "dynmeshd");
    let root = tempfile::tempdir().unwrap();
    let data = root.path().join("data");
    let mut child = std::process::Command::new(bin)
        .args(["--listen", "127.0.0.1:0", "--data-dir"])
        .arg(&data)
        .arg("--allow-root")
        .arg(root.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut lines = BufReader::new(stderr).lines();
    let addr = loop {
        let line = lines
            .next()
            .expect("dynmeshd exited before listening")
            .unwrap();
        if let Some(a) = line.strip_prefix("dynmeshd listening on ") {
            break a.trim().to_owned();
        }
    };
    let sock: std::net::SocketAddr = addr.parse().unwrap();
    assert_ne!(sock.port(), 0);
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        let c = DynmeshClient::connect(format!("http://{addr}"))
            .await
            .unwrap();
        assert!(c.list().await.unwrap().is_empty());
    });
    let st = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    // drain stderr so the child never blocks on a full pipe
    std::thread::spawn(move || for _ in lines {});
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{status:?}");
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "dynmeshd did not stop on SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(data.join("dynmesh.redb").exists());
}
