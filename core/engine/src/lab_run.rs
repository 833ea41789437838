//! Runs one virtual-lab experiment (`dynmesh lab run`, and the daemon's
//! experiment sessions) and writes the spec's result tree:
//!
//! ```text
//! <output_root>/Experiment_<NNN>_<YYYYmmdd_HHMMSS>/
//!     log_output.txt                  every status line of the run
//!     <exp_name>/
//!         frame_0000.obj …            frames (simulation units, R_eq = 1)
//!         frame_0000_fields.npz …     their point fields (obj/ply/stl)
//!         metrics.csv                 one row per saved frame
//!         params.json                 parameters, settings, outcome
//!         log_output.txt              the experiment's status lines
//! ```
//!
//! Cancellation (the spec's press-Enter) stops after the current step: the
//! last state is saved as a frame, the metrics and `params.json` are
//! written with `interrupted_by_user: true` and the reached time.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use dynmesh_lab::{ConstitutiveParams, FieldValues, LabError, METRIC_COLUMNS, SimulationConfig, Simulator};
use dynmesh_mesh::TriMesh;
use dynmesh_remesh::{Normalization, prepare_mesh};
use dynmesh_trajectory::{Column, FrameFormat, MetricsWriter, PointField, write_frame};
use serde_json::json;

use crate::lab_config::{ExperimentConfig, MeshSource};
use crate::progress::{CancelToken, Event, LogLevel, Sink};

/// Name of the stage in progress events.
pub const LAB_STAGE: &str = "Virtual_lab";

/// Why an experiment could not run or stopped.
#[derive(Debug, thiserror::Error)]
pub enum LabRunError {
    /// The experiment file is wrong.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// The mesh file cannot be read.
    #[error("mesh: {0}")]
    Mesh(#[from] dynmesh_meshio::ReadError),
    /// `prepare_mesh` failed.
    #[error("prepare_mesh: {0}")]
    Prepare(#[from] dynmesh_remesh::PrepareError),
    /// The model refused the set-up or the integration stopped.
    #[error(transparent)]
    Lab(#[from] LabError),
    /// Writing a result file failed.
    #[error(transparent)]
    Trajectory(#[from] dynmesh_trajectory::TrajectoryError),
    /// Another file-system error.
    #[error("{path}: {reason}")]
    Io { path: PathBuf, reason: String },
}

/// How an experiment ended.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentOutcome {
    /// The run folder (`Experiment_<NNN>_<timestamp>`).
    pub run_dir: PathBuf,
    /// The experiment folder inside it.
    pub exp_dir: PathBuf,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time reached.
    pub time: f64,
    /// Stopped by a cancel (Ctrl-C, the daemon's Cancel).
    pub interrupted: bool,
    /// The integration stopped with this diagnostic (results so far are saved).
    pub failure: Option<String>,
    /// Frames written.
    pub frames: usize,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
}

/// Status lines to `log_output.txt` (run and experiment) and to the sink.
struct RunLog<'a> {
    files: Vec<std::fs::File>,
    sink: &'a dyn Sink,
    scene: String,
}

impl RunLog<'_> {
    fn line(&mut self, level: LogLevel, message: impl Into<String>) {
        let message = message.into();
        let stamp = timestamp(std::time::SystemTime::now(), true);
        for f in &mut self.files {
            let _ = writeln!(f, "[{stamp}] {}: {message}", level.as_str());
        }
        self.sink.emit(Event::Log { level, scene: self.scene.clone(), message });
    }
}

/// `YYYYmmdd_HHMMSS` (or `YYYY-mm-dd HH:MM:SS`), UTC.
pub fn timestamp(t: std::time::SystemTime, human: bool) -> String {
    let secs = t.duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let (hh, mm, ss) = (rem / 3600, rem % 3600 / 60, rem % 60);
    if human {
        format!("{y:04}-{m:02}-{d:02} {hh:02}:{mm:02}:{ss:02}")
    } else {
        format!("{y:04}{m:02}{d:02}_{hh:02}{mm:02}{ss:02}")
    }
}

/// Creates `<root>/Experiment_<NNN>_<timestamp>` with the next free `NNN`.
pub fn create_run_dir(root: &Path) -> Result<PathBuf, LabRunError> {
    let io = |path: &Path, e: std::io::Error| LabRunError::Io { path: path.to_path_buf(), reason: e.to_string() };
    std::fs::create_dir_all(root).map_err(|e| io(root, e))?;
    let mut next = 1u32;
    for entry in std::fs::read_dir(root).map_err(|e| io(root, e))?.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if let Some(n) = name.strip_prefix("Experiment_").and_then(|r| r.split('_').next()).and_then(|n| n.parse::<u32>().ok()) {
            next = next.max(n + 1);
        }
    }
    let stamp = timestamp(std::time::SystemTime::now(), false);
    loop {
        let dir = root.join(format!("Experiment_{next:03}_{stamp}"));
        match std::fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => next += 1,
            Err(e) => return Err(io(&dir, e)),
        }
    }
}

/// Builds the input surface of an experiment.
pub fn load_mesh(source: &MeshSource) -> Result<TriMesh, LabRunError> {
    Ok(match source {
        MeshSource::File(p) => dynmesh_meshio::read_mesh(p)?,
        MeshSource::Icosphere { subdivisions } => dynmesh_mesh::shapes::icosphere(*subdivisions, 1.0),
        MeshSource::Ellipsoid { subdivisions, axes } => {
            let s = dynmesh_mesh::shapes::icosphere(*subdivisions, 1.0);
            let v = s.vertices().iter().map(|p| [axes[0] * p[0], axes[1] * p[1], axes[2] * p[2]]).collect();
            TriMesh::new(v, s.faces().to_vec()).map_err(|e| LabError::InvalidMesh(e.to_string()))?
        }
    })
}

fn point_fields(sim: &Simulator) -> Vec<PointField> {
    dynmesh_lab::point_fields(sim)
        .into_iter()
        .map(|(name, v)| match v {
            FieldValues::Scalar(s) => PointField::scalar(name, s),
            FieldValues::Vector(v) => PointField::vector(name, v),
        })
        .collect()
}

/// Runs `cfg`; `output_root` overrides the file's `output_root`.
///
/// Returns `Err` only when nothing could run (bad file, unreadable mesh, a
/// refused set-up, an unwritable folder). An integration that stops (non-
/// finite velocities, `min_dt`) returns `Ok` with `failure` set, after
/// saving the last state.
pub fn run_experiment(
    cfg: &ExperimentConfig,
    output_root: Option<&Path>,
    sink: &dyn Sink,
    cancel: &CancelToken,
) -> Result<ExperimentOutcome, LabRunError> {
    run_experiment_with(cfg, output_root, sink, cancel, &mut |_| {})
}

/// [`run_experiment`], calling `on_run_dir` with the run folder as soon as
/// it is created, before any event that names a file in it (the daemon
/// records it as the session's output folder: artifact paths are relative
/// to it).
pub fn run_experiment_with(
    cfg: &ExperimentConfig,
    output_root: Option<&Path>,
    sink: &dyn Sink,
    cancel: &CancelToken,
    on_run_dir: &mut dyn FnMut(&Path),
) -> Result<ExperimentOutcome, LabRunError> {
    let scene = cfg.exp_name.clone();
    // Validate everything that can be validated before creating folders.
    let (params, param_warnings) = ConstitutiveParams::from_preset(cfg.preset.as_deref(), &cfg.params)?;
    let (config, config_warnings) = SimulationConfig::from_map(&cfg.config)?;
    let formats = FrameFormat::parse_list(cfg.save_formats.iter())?;
    let input = load_mesh(&cfg.mesh)?;

    let root = output_root.map(Path::to_path_buf).unwrap_or_else(|| cfg.output_root.clone());
    let run_dir = create_run_dir(&root)?;
    on_run_dir(&run_dir);
    let exp_dir = run_dir.join(&cfg.exp_name);
    std::fs::create_dir_all(&exp_dir).map_err(|e| LabRunError::Io { path: exp_dir.clone(), reason: e.to_string() })?;
    let open = |p: PathBuf| {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&p)
            .map_err(|e| LabRunError::Io { path: p.clone(), reason: e.to_string() })
    };
    let mut log = RunLog {
        files: vec![open(run_dir.join("log_output.txt"))?, open(exp_dir.join("log_output.txt"))?],
        sink,
        scene: scene.clone(),
    };
    log.line(LogLevel::Info, format!("experiment '{}' from {}", cfg.exp_name, cfg.source_name));
    for w in param_warnings.iter().chain(&config_warnings) {
        log.line(LogLevel::Warn, w.clone());
    }

    let (mesh, normalization, prepare_report) = match &cfg.prepare {
        Some(opts) => {
            let p = prepare_mesh(&input, opts)?;
            for l in p.report.lines() {
                log.line(LogLevel::Info, format!("prepare_mesh: {l}"));
            }
            (p.mesh, p.normalization, Some(p.report.lines()))
        }
        None => (input, Normalization::identity(), None),
    };
    log.line(LogLevel::Info, format!("mesh: {} vertices, {} faces", mesh.n_vertices(), mesh.n_faces()));
    let c0 = cfg.c0.as_ref().map(|f| f.evaluate(mesh.vertices())).transpose()?;
    let c_eq = cfg.c_eq.as_ref().map(|f| f.evaluate(mesh.vertices())).transpose()?;
    let mut sim = Simulator::new(&mesh, params.clone(), config.clone(), c0, c_eq, cfg.dt_max)?;
    for l in sim.drain_log() {
        log.line(LogLevel::Info, l);
    }
    log.line(LogLevel::Info, format!("dt_max = {:.4e}, total_time = {}", sim.dt_max(), cfg.total_time));

    // Metrics and frame 0.
    let columns: Vec<Column> = METRIC_COLUMNS
        .iter()
        .map(|c| if *c == "Step" || *c == "N_vertices" { Column::integer(*c) } else { Column::float(*c) })
        .collect();
    let metrics_path = exp_dir.join(dynmesh_trajectory::METRICS_FILE);
    let mut metrics = MetricsWriter::create_columns(&metrics_path, columns)?;
    let mut frames = 0usize;
    let save = |sim: &Simulator, dt: f64, metrics: &mut MetricsWriter, frames: &mut usize| -> Result<(), LabRunError> {
        let row = dynmesh_lab::metrics_row(sim, dt);
        metrics.write_row(&row)?;
        sink.emit(Event::MetricRow {
            scene: scene.clone(),
            table: "metrics".into(),
            frame: dynmesh_trajectory::frame_stem(*frames),
            frame_index: *frames,
            columns: METRIC_COLUMNS.iter().map(|s| s.to_string()).collect(),
            values: row,
        });
        if cfg.save_frames {
            let m = sim.mesh()?;
            let fields = if config.store_fields { point_fields(sim) } else { Vec::new() };
            let written = write_frame(&exp_dir, *frames, &m, &fields, &formats, config.store_fields)?;
            for p in written {
                let rel = p.strip_prefix(&run_dir).unwrap_or(&p).to_path_buf();
                sink.emit(Event::Artifact { scene: scene.clone(), path: rel, kind: "frame".into() });
            }
        }
        *frames += 1;
        Ok(())
    };
    save(&sim, 0.0, &mut metrics, &mut frames)?;

    sink.emit(Event::StageStarted { scene: scene.clone(), stage: LAB_STAGE.into(), total: 1000 });
    let started = Instant::now();
    let mut last_report = Instant::now();
    let mut interrupted = false;
    let mut failure = None;
    let mut saved_at = 0u64;
    let mut last_dt = 0.0;
    let end = cfg.total_time * (1.0 - 1e-12);
    while sim.state().time < end {
        if cancel.is_cancelled() {
            interrupted = true;
            break;
        }
        match sim.step_until(cfg.total_time) {
            Ok(r) => {
                last_dt = r.dt;
                for l in sim.drain_log() {
                    log.line(LogLevel::Info, l);
                }
                if r.refined > 0 {
                    log.line(LogLevel::Info, format!("t = {:.4}: refined, +{} vertices", r.time, r.refined));
                }
            }
            Err(e) => {
                log.line(LogLevel::Error, e.to_string());
                failure = Some(e.to_string());
                break;
            }
        }
        let step = sim.state().step;
        if step % cfg.save_every as u64 == 0 {
            save(&sim, last_dt, &mut metrics, &mut frames)?;
            saved_at = step;
        }
        if last_report.elapsed().as_secs_f64() >= 0.1 || sim.state().time >= end {
            last_report = Instant::now();
            let el = started.elapsed().as_secs_f64();
            sink.emit(Event::SimProgress {
                scene: scene.clone(),
                step,
                time: sim.state().time,
                total_time: cfg.total_time,
                dt: last_dt,
                steps_per_second: if el > 0.0 { step as f64 / el } else { 0.0 },
            });
        }
    }
    let wall = started.elapsed().as_secs_f64();
    if sim.state().step != saved_at {
        save(&sim, last_dt, &mut metrics, &mut frames)?;
    }
    sink.emit(Event::StageFinished { scene: scene.clone(), stage: LAB_STAGE.into() });
    let steps = sim.state().step;
    let rate = if wall > 0.0 { steps as f64 / wall } else { 0.0 };
    let status = if failure.is_some() {
        "failed"
    } else if interrupted {
        "interrupted_by_user"
    } else {
        "completed"
    };
    let t = sim.timings();
    let params_json = json!({
        "exp_name": cfg.exp_name,
        "source": cfg.source_name,
        "preset": cfg.preset,
        "params": params,
        "config": config,
        "total_time": cfg.total_time,
        "dt_max": sim.dt_max(),
        "save_every": cfg.save_every,
        "save_frames": cfg.save_frames,
        "save_formats": cfg.save_formats,
        "mesh": format!("{:?}", cfg.mesh),
        "prepare": prepare_report,
        "normalization": { "scale": normalization.scale, "center": normalization.center,
            "note": "physical = simulated / scale + center" },
        "initial_vertices": sim.initial_vertices,
        "final_vertices": sim.state().positions.len(),
        "steps": steps,
        "reached_time": sim.state().time,
        "interrupted_by_user": interrupted,
        "status": status,
        "failure": failure,
        "frames": frames,
        "wall_seconds": wall,
        "steps_per_second": rate,
        "solver": { "factorizations": sim.solver_stats().0, "solves": sim.solver_stats().1,
            "cg_iterations": sim.solver_stats().2 },
        "phase_seconds": t.phases().iter().map(|(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "warnings": param_warnings.iter().chain(&config_warnings).collect::<Vec<_>>(),
        "dynmesh_version": env!("CARGO_PKG_VERSION"),
    });
    let pj = exp_dir.join("params.json");
    let text = serde_json::to_string_pretty(&params_json).map_err(|e| LabRunError::Io { path: pj.clone(), reason: e.to_string() })?;
    std::fs::write(&pj, text + "\n").map_err(|e| LabRunError::Io { path: pj.clone(), reason: e.to_string() })?;
    for p in [pj, metrics_path] {
        let rel = p.strip_prefix(&run_dir).unwrap_or(&p).to_path_buf();
        sink.emit(Event::Artifact { scene: scene.clone(), path: rel, kind: "table".into() });
    }
    let msg = format!("{status}: {steps} steps, t = {:.6}, {frames} frames, {rate:.1} steps/s", sim.state().time);
    log.line(if failure.is_some() { LogLevel::Error } else if interrupted { LogLevel::Warn } else { LogLevel::Info }, msg);
    sink.emit(Event::SceneFinished { scene, error: failure.clone(), cancelled: interrupted });
    Ok(ExperimentOutcome { run_dir, exp_dir, steps, time: sim.state().time, interrupted, failure, frames, wall_seconds: wall })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_civil_dates() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_797_500_000);
        assert_eq!(timestamp(t, true), "2026-12-17 09:33:20");
        assert_eq!(timestamp(t, false), "20261217_093320");
        assert_eq!(timestamp(std::time::UNIX_EPOCH, false), "19700101_000000");
    }
}
