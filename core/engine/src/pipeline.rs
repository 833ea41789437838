//! A run: every scene of a config, one after the other; inside a scene the
//! frames run in parallel (rayon). A scene that fails does not stop the
//! others; a frame that fails does not lose the other frames of its scene.

use std::path::PathBuf;

use crate::basic_geometry;
use crate::config::RunConfig;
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
    /// Errors of single frames or files; the stage wrote what it could.
    pub errors: Vec<String>,
    pub cancelled: bool,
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
    if scene.frames.is_empty() {
        outcome.error = Some(format!(
            "scene '{}' is named in the config but {} holds no such folder with mesh files",
            scene.name,
            config.data_root().display()
        ));
        sink.emit(Event::Log { level: LogLevel::Error, scene: scene.name.clone(), message: outcome.error.clone().unwrap_or_default() });
        return outcome;
    }
    let mut errors = Vec::new();
    if let Some(bg) = params.basic_geometry.as_ref().filter(|b| b.compute) {
        let out = basic_geometry::run(scene, bg, config.out_root(), sink, cancel);
        outcome.artifacts.extend(out.artifacts);
        errors.extend(out.errors);
        outcome.cancelled |= out.cancelled;
    } else {
        sink.emit(Event::Log {
            level: LogLevel::Warn,
            scene: scene.name.clone(),
            message: "nothing to compute for this scene (every analysis is off)".into(),
        });
    }
    if !errors.is_empty() {
        outcome.error = Some(errors.join("; "));
    }
    outcome
}
