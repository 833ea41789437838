//! A run: every scene of a config, one after the other; inside a scene the
//! frames run in parallel (rayon). A scene that fails does not stop the
//! others; a frame that fails does not lose the other frames of its scene.

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use dynmesh_mesh::TriMesh;
use rayon::prelude::*;

use crate::basic_geometry::BasicGeometryStage;
use crate::config::RunConfig;
use crate::fmap_stage::FunctionalMapStage;
use crate::graph_stage;
use crate::reeb_stage::ReebStage;
use crate::progress::{CancelToken, Event, LogLevel, Sink};
use crate::scenes::{self, Scene, SceneError};

/// A failure of the whole run (nothing could be started).
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error(transparent)]
    Scenes(#[from] SceneError),
    #[error("{path}: cannot create the output folder: {reason}")]
    Output { path: PathBuf, reason: String },
}

/// What happened to each scene of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Absolute output root.
    pub out_root: PathBuf,
    pub scenes: Vec<SceneOutcome>,
}

impl RunSummary {
    /// Whether any scene failed (a bad frame or file fails its scene).
    pub fn any_failed(&self) -> bool {
        self.scenes.iter().any(|s| s.error.is_some())
    }

    /// Whether the run was cancelled before every scene finished.
    pub fn was_cancelled(&self) -> bool {
        self.scenes.iter().any(|s| s.cancelled)
    }
}

/// One scene's result.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOutcome {
    pub name: String,
    /// `None` when every requested stage completed for every frame.
    pub error: Option<String>,
    /// The run was cancelled during or before this scene.
    pub cancelled: bool,
    /// Files written, relative to the output root.
    pub artifacts: Vec<PathBuf>,
}

/// What a stage of one scene produced.
pub(crate) struct StageOutput {
    pub artifacts: Vec<PathBuf>,
    /// Errors of the stage; it wrote what it could.
    pub errors: Vec<String>,
}

/// A stage that works frame by frame: each mesh is read once per scene and
/// handed to every such stage.
pub(crate) trait FrameStage: Sync {
    /// The stage's name (`Basic_Geometry`), also its result folder.
    fn name(&self) -> &'static str;
    /// Called from worker threads, once per frame, with the frame's mesh or
    /// the error that made it unreadable (already logged).
    fn on_frame(&self, index: usize, mesh: Result<&TriMesh, &str>);
    /// Called once after the frames (all of them, or those done before a cancel).
    fn finish(self: Box<Self>) -> StageOutput;
}

/// Runs every scene of `config`. Blocking; parallel inside a scene.
pub fn run(config: &RunConfig, sink: &dyn Sink, cancel: &CancelToken) -> Result<RunSummary, EngineError> {
    let out_root = config.out_root().to_path_buf();
    let mut found = scenes::discover(config.data_root())?;
    if config.is_batch() {
        // Batch form: the config names the scenes; a named scene that is not on
        // disk fails, a scene on disk that the config does not name is skipped.
        let configured = config.configured_scenes();
        for s in &found {
            if !configured.contains(&s.name) {
                sink.emit(Event::Log {
                    level: LogLevel::Info,
                    scene: s.name.clone(),
                    message: format!("scene '{}' is not in the batch config; skipped", s.name),
                });
            }
        }
        found.retain(|s| configured.contains(&s.name));
        for name in configured {
            if !found.iter().any(|s| s.name == name) {
                found.push(Scene { name, dir: config.data_root().to_path_buf(), frames: Vec::new() });
            }
        }
    }
    std::fs::create_dir_all(&out_root)
        .map_err(|e| EngineError::Output { path: out_root.clone(), reason: e.to_string() })?;

    let mut outcomes = Vec::with_capacity(found.len());
    for scene in &found {
        let outcome = if cancel.is_cancelled() {
            SceneOutcome { name: scene.name.clone(), error: None, cancelled: true, artifacts: Vec::new() }
        } else {
            run_scene(config, scene, sink, cancel)
        };
        sink.emit(Event::SceneFinished {
            scene: outcome.name.clone(),
            error: outcome.error.clone(),
            cancelled: outcome.cancelled,
        });
        outcomes.push(outcome);
    }
    Ok(RunSummary { out_root, scenes: outcomes })
}

fn run_scene(config: &RunConfig, scene: &Scene, sink: &dyn Sink, cancel: &CancelToken) -> SceneOutcome {
    let mut outcome = SceneOutcome { name: scene.name.clone(), error: None, cancelled: false, artifacts: Vec::new() };
    let Some(params) = config.params_for(&scene.name) else {
        return outcome;
    };
    let log = |level, message: String| sink.emit(Event::Log { level, scene: scene.name.clone(), message });
    if scene.frames.is_empty() {
        let e = format!(
            "scene '{}' is named in the config but {} holds no such folder with mesh files",
            scene.name,
            config.data_root().display()
        );
        log(LogLevel::Error, e.clone());
        outcome.error = Some(e);
        return outcome;
    }
    let out_root = config.out_root();
    let mut errors = Vec::new();
    // The maps come first: the Reeb options that follow them read their files.
    let fmap = params.functional_map.as_ref().filter(|f| f.any());
    if let Some(fp) = fmap {
        let (out, cancelled) = FunctionalMapStage::new(scene, fp, out_root, sink, cancel).run();
        outcome.artifacts.extend(out.artifacts);
        errors.extend(out.errors);
        if cancelled {
            outcome.cancelled = true;
            outcome.error = (!errors.is_empty()).then(|| errors.join("; "));
            return outcome;
        }
    }
    let mut stages: Vec<Box<dyn FrameStage + '_>> = Vec::new();
    if let Some(bg) = params.basic_geometry.as_ref().filter(|b| b.compute) {
        stages.push(Box::new(BasicGeometryStage::new(scene, bg, out_root, sink)));
    }
    let reeb = params.reeb.as_ref().filter(|r| r.compute);
    if let Some(rp) = reeb {
        match ReebStage::new(scene, rp, out_root, sink) {
            Ok(stage) => stages.push(Box::new(stage)),
            Err(e) => {
                log(LogLevel::Error, e.clone());
                errors.push(e);
                outcome.error = Some(errors.join("; "));
                return outcome;
            }
        }
    }
    let graph_analysis = graph_stage::GraphAnalysis::requested(params);
    if stages.is_empty() && graph_analysis.is_none() && fmap.is_none() {
        log(LogLevel::Warn, "nothing to compute for this scene (every analysis is off)".into());
        return outcome;
    }

    if !stages.is_empty() {
        let (read_errors, cancelled) = run_frames(scene, &stages, sink, cancel);
        errors.extend(read_errors);
        outcome.cancelled = cancelled;
        for stage in stages {
            let out = stage.finish();
            outcome.artifacts.extend(out.artifacts);
            errors.extend(out.errors);
        }
    }
    if let Some(analysis) = graph_analysis {
        if cancel.is_cancelled() {
            outcome.cancelled = true;
        } else {
            let out = analysis.run(scene, out_root, sink);
            outcome.artifacts.extend(out.artifacts);
            errors.extend(out.errors);
        }
    }
    if !errors.is_empty() {
        outcome.error = Some(errors.join("; "));
    }
    outcome
}

/// Reads every frame once (in parallel) and hands it to every stage.
/// Returns the read errors and whether the run was cancelled before all
/// frames were done.
fn run_frames(scene: &Scene, stages: &[Box<dyn FrameStage + '_>], sink: &dyn Sink, cancel: &CancelToken) -> (Vec<String>, bool) {
    let total = scene.frames.len() as u64;
    for s in stages {
        sink.emit(Event::StageStarted { scene: scene.name.clone(), stage: s.name().into(), total });
    }
    let done = AtomicU64::new(0);
    let errors = Mutex::new(Vec::new());
    (0..scene.frames.len()).into_par_iter().for_each(|i| {
        if cancel.is_cancelled() {
            return;
        }
        let mesh = dynmesh_meshio::read_mesh(&scene.frames[i]).map_err(|e| e.to_string());
        if let Err(e) = &mesh {
            sink.emit(Event::Log { level: LogLevel::Error, scene: scene.name.clone(), message: e.clone() });
            match errors.lock() {
                Ok(mut g) => g.push((i, e.clone())),
                Err(p) => p.into_inner().push((i, e.clone())),
            }
        }
        for s in stages {
            s.on_frame(i, mesh.as_ref().map_err(String::as_str));
        }
        let d = done.fetch_add(1, Ordering::SeqCst) + 1;
        for s in stages {
            sink.emit(Event::Progress { scene: scene.name.clone(), stage: s.name().into(), done: d, total });
        }
    });
    let finished = done.load(Ordering::SeqCst);
    let cancelled = finished < total;
    if cancelled {
        sink.emit(Event::Log {
            level: LogLevel::Warn,
            scene: scene.name.clone(),
            message: format!("cancelled: {} of {total} frames were not processed; the results hold the others", total - finished),
        });
    }
    for s in stages {
        sink.emit(Event::StageFinished { scene: scene.name.clone(), stage: s.name().into() });
    }
    let mut errors = match errors.into_inner() {
        Ok(e) => e,
        Err(p) => p.into_inner(),
    };
    errors.sort_by_key(|(i, _)| *i);
    (errors.into_iter().map(|(_, e)| e).collect(), cancelled)
}
