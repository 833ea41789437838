//! `run_experiment`: the result tree, the files' contents, cancellation and
//! a stopped integration.

use std::path::Path;

use dynmesh_engine::{CancelToken, CollectingSink, Event, ExperimentConfig, run_experiment};

fn config(yaml: &str) -> ExperimentConfig {
    ExperimentConfig::from_yaml_str(yaml, Path::new("."), "test.yaml").expect("config")
}

const SMALL: &str = "
exp_name: small
mesh: {ellipsoid: {subdivisions: 2, axes: [1.2, 1.0, 0.9]}}
prepare: {remesh: none}
params: {preset: cortical_contraction, not_a_parameter: 1}
c0: {gaussian_cap: {center: [0, 0, 1], width: 0.5, amplitude: 1.0, background: 0.2}}
total_time: 0.05
dt_max: 0.01
save_every: 2
save_formats: [obj, vtp]
";

#[test]
fn a_run_writes_the_spec_tree() {
    let out = tempfile::tempdir().expect("tmp");
    let sink = CollectingSink::default();
    let o = run_experiment(&config(SMALL), Some(out.path()), &sink, &CancelToken::new()).expect("run");
    assert!(!o.interrupted && o.failure.is_none());
    assert_eq!(o.steps, 5);
    let run_name = o.run_dir.file_name().and_then(|n| n.to_str()).expect("name").to_string();
    assert!(run_name.starts_with("Experiment_001_"), "{run_name}");
    assert!(o.run_dir.join("log_output.txt").is_file());
    for f in ["metrics.csv", "params.json", "log_output.txt", "frame_0000.obj", "frame_0000.vtp", "frame_0000_fields.npz"] {
        assert!(o.exp_dir.join(f).is_file(), "{f}");
    }
    // Frames 0 (t = 0), steps 2 and 4, and the last step 5.
    assert_eq!(o.frames, 4);
    let frames = dynmesh_trajectory::load_trajectory(&o.exp_dir, Some(dynmesh_trajectory::FrameFormat::Vtp)).expect("load");
    assert_eq!(frames.len(), 4);
    let last = frames.last().expect("frame");
    assert_eq!(last.time, Some(o.time));
    for name in ["concentration", "mean_curvature", "velocity", "tension", "normal_force", "strain_rate"] {
        assert!(last.field(name).is_some(), "{name}");
    }
    assert!(last.field("velocity").and_then(|f| f.as_vector()).is_some());
    let (cols, rows) = dynmesh_trajectory::read_metrics(&o.exp_dir.join("metrics.csv")).expect("metrics");
    assert_eq!(rows.len(), 4);
    let vol = cols.iter().position(|c| c == "Volume_ratio").expect("Volume_ratio");
    assert!(rows.iter().all(|r| (r[vol] - 1.0).abs() < 1e-3));
    let params: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.exp_dir.join("params.json")).expect("read")).expect("json");
    assert_eq!(params["status"], "completed");
    assert_eq!(params["interrupted_by_user"], false);
    assert_eq!(params["params"]["zeta"], 1.0);
    assert!(params["warnings"][0].as_str().unwrap_or("").contains("not_a_parameter"));
    let events = sink.events();
    assert!(events.iter().any(|e| matches!(e, Event::SimProgress { .. })));
    assert_eq!(events.iter().filter(|e| matches!(e, Event::MetricRow { .. })).count(), 4);
    assert!(events.iter().any(|e| matches!(e, Event::SceneFinished { error: None, cancelled: false, .. })));
    // A second run gets the next number.
    let o2 = run_experiment(&config(SMALL), Some(out.path()), &CollectingSink::default(), &CancelToken::new()).expect("run");
    assert!(o2.run_dir.to_string_lossy().contains("Experiment_002_"));
}

#[test]
fn a_cancelled_run_saves_its_state() {
    let out = tempfile::tempdir().expect("tmp");
    let cancel = CancelToken::new();
    cancel.cancel();
    let o = run_experiment(&config(SMALL), Some(out.path()), &CollectingSink::default(), &cancel).expect("run");
    assert!(o.interrupted);
    let params: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.exp_dir.join("params.json")).expect("read")).expect("json");
    assert_eq!(params["interrupted_by_user"], true);
    assert_eq!(params["reached_time"], 0.0);
    assert!(o.exp_dir.join("frame_0000.obj").is_file());
}

#[test]
fn a_stopped_integration_keeps_what_was_computed() {
    let out = tempfile::tempdir().expect("tmp");
    let yaml = SMALL.replace("total_time: 0.05", "total_time: 0.05\nconfig: {cfl: 0.0001, min_dt: 0.001}");
    let o = run_experiment(&config(&yaml), Some(out.path()), &CollectingSink::default(), &CancelToken::new()).expect("run");
    let f = o.failure.expect("failure");
    assert!(f.contains("min_dt"), "{f}");
    let params: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.exp_dir.join("params.json")).expect("read")).expect("json");
    assert_eq!(params["status"], "failed");
    assert!(o.exp_dir.join("metrics.csv").is_file());
}

#[test]
fn a_bad_setup_fails_before_writing() {
    let out = tempfile::tempdir().expect("tmp");
    let yaml = SMALL.replace("params: {preset: cortical_contraction, not_a_parameter: 1}", "params: {preset: no_such_preset}");
    let e = run_experiment(&config(&yaml), Some(out.path()), &CollectingSink::default(), &CancelToken::new()).expect_err("bad preset");
    assert!(e.to_string().contains("cortical_contraction"), "{e}");
    assert_eq!(std::fs::read_dir(out.path()).expect("dir").count(), 0, "nothing written");
}

/// The example's real camel frame (prepared: repaired, remeshed to 2,562
/// vertices, `R_eq = 1`), held by a passive shell with exact curvature
/// memory, is force-free at t = 0 and stays at rest for one time unit: the
/// time step stays at `dt_max` and no vertex moves faster than 10⁻², with
/// the volume held. (With the discrete `K` used unclamped in the normal
/// force, a mode at the ear tips, where `K ≫ H²`, grows from rounding
/// to speeds of 10⁴ by t ≈ 0.24.)
#[test]
fn the_prepared_camel_shell_stays_at_rest_for_one_time_unit() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/lab/camel_shell.yaml");
    let cfg = ExperimentConfig::from_file(&path).expect("example");
    assert_eq!(cfg.total_time, 1.0, "the example's total_time changed");
    let out = tempfile::tempdir().expect("tmp");
    let o = run_experiment(&cfg, Some(out.path()), &CollectingSink::default(), &CancelToken::new()).expect("run");
    assert!(o.failure.is_none(), "{:?}", o.failure);
    assert!((o.time - 1.0).abs() < 1e-9 && o.steps == 100, "t {} after {} steps", o.time, o.steps);
    let (cols, rows) = dynmesh_trajectory::read_metrics(&o.exp_dir.join("metrics.csv")).expect("metrics");
    let col = |name: &str| cols.iter().position(|c| c == name).expect(name);
    let (v, vol) = (col("Max_Velocity"), col("Volume_ratio"));
    for r in &rows {
        assert!(r[v] < 1e-2, "max speed {} at t = {}", r[v], r[0]);
        assert!((r[vol] - 1.0).abs() < 1e-3, "volume ratio {}", r[vol]);
    }
}
