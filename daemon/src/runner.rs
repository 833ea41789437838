//! What the session manager runs: an [`AnalysisRunner`] loads a config into a
//! [`PreparedAnalysis`], which runs on a blocking thread and reports through
//! a [`Sink`]. [`EngineRunner`] drives `dynmesh_engine`; tests use fakes.

use std::path::{Path, PathBuf};

use dynmesh_engine::{CancelToken, RunConfig, Sink};

/// Where a config comes from.
#[derive(Debug, Clone, Copy)]
pub enum ConfigSource<'a> {
    /// A YAML file; relative paths in it resolve against its folder.
    File(&'a Path),
    /// YAML text; relative paths in it resolve against `base_dir`.
    Yaml { text: &'a str, base_dir: &'a Path },
}

/// A config that does not load: `field` is the key path when known.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ConfigProblem {
    pub field: Option<String>,
    pub message: String,
}

/// How one scene of a run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneReport {
    pub name: String,
    pub error: Option<String>,
    pub cancelled: bool,
}

/// How a whole run ended (when it did not fail as a whole).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunReport {
    pub scenes: Vec<SceneReport>,
}

impl RunReport {
    pub fn any_failed(&self) -> bool {
        self.scenes
            .iter()
            .any(|s| s.error.is_some() && !s.cancelled)
    }
    pub fn was_cancelled(&self) -> bool {
        self.scenes.iter().any(|s| s.cancelled)
    }
}

/// A loaded config, ready to run.
pub trait PreparedAnalysis: Send + Sync {
    /// Absolute folder of scene folders.
    fn data_root(&self) -> PathBuf;
    /// Absolute output root.
    fn out_root(&self) -> PathBuf;
    fn set_out_root(&mut self, out: PathBuf);
    /// The config as YAML text, for the record.
    fn config_yaml(&self) -> String;
    /// Runs to the end (blocking). `Err` is a whole-run failure.
    fn run(&self, sink: &dyn Sink, cancel: &CancelToken) -> Result<RunReport, String>;
}

/// Loads configs.
pub trait AnalysisRunner: Send + Sync + 'static {
    fn load(
        &self,
        source: ConfigSource<'_>,
        batch: bool,
    ) -> Result<Box<dyn PreparedAnalysis>, ConfigProblem>;
}

/// The real runner: `dynmesh_engine::run`.
#[derive(Debug, Default, Clone, Copy)]
pub struct EngineRunner;

struct EngineJob(RunConfig);

impl PreparedAnalysis for EngineJob {
    fn data_root(&self) -> PathBuf {
        self.0.data_root().to_path_buf()
    }
    fn out_root(&self) -> PathBuf {
        self.0.out_root().to_path_buf()
    }
    fn set_out_root(&mut self, out: PathBuf) {
        self.0.set_out_root(out);
    }
    fn config_yaml(&self) -> String {
        self.0.to_yaml()
    }
    fn run(&self, sink: &dyn Sink, cancel: &CancelToken) -> Result<RunReport, String> {
        match dynmesh_engine::run(&self.0, sink, cancel) {
            Ok(summary) => Ok(RunReport {
                scenes: summary
                    .scenes
                    .into_iter()
                    .map(|s| SceneReport {
                        name: s.name,
                        error: s.error,
                        cancelled: s.cancelled,
                    })
                    .collect(),
            }),
            Err(e) => Err(e.to_string()),
        }
    }
}

impl AnalysisRunner for EngineRunner {
    fn load(
        &self,
        source: ConfigSource<'_>,
        batch: bool,
    ) -> Result<Box<dyn PreparedAnalysis>, ConfigProblem> {
        let cfg = match source {
            ConfigSource::File(p) => RunConfig::from_file(p, batch),
            ConfigSource::Yaml { text, base_dir } => {
                RunConfig::from_yaml_str(text, base_dir, batch, "config_yaml")
            }
        };
        match cfg {
            Ok(c) => Ok(Box::new(EngineJob(c))),
            Err(e) => Err(ConfigProblem {
                field: e.field().map(str::to_owned),
                message: e.to_string(),
            }),
        }
    }
}
