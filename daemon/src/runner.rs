//! What the session manager runs: an [`AnalysisRunner`] loads a config into a
//! [`PreparedAnalysis`] (or an experiment file into a
//! [`PreparedExperiment`]), which runs on a blocking thread and reports
//! through a [`Sink`]. [`EngineRunner`] drives `dynmesh_engine`; tests use
//! fakes.

use std::path::{Path, PathBuf};

use dynmesh_engine::{CancelToken, ExperimentConfig, MeshSource, RunConfig, Sink};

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

/// A loaded and checked experiment file, ready to run.
pub trait PreparedExperiment: Send + Sync {
    /// The experiment's folder name (`exp_name`), the scene of its events.
    fn exp_name(&self) -> String;
    /// The experiment file as YAML text, for the record.
    fn yaml(&self) -> String;
    /// The mesh file it reads, when it reads one (absolute).
    fn mesh_file(&self) -> Option<PathBuf>;
    /// Root of the run folders as the file gives it (may be relative).
    fn output_root(&self) -> PathBuf;
    /// Runs to the end (blocking), writing
    /// `<output_root>/Experiment_<NNN>_<timestamp>/<exp_name>/`. `on_run_dir`
    /// gets the run folder as soon as it exists, before any event that names
    /// a file in it (artifact paths are relative to it). `Err` is a failure
    /// before anything ran (unreadable mesh, refused set-up).
    fn run(
        &self,
        output_root: &Path,
        sink: &dyn Sink,
        cancel: &CancelToken,
        on_run_dir: &mut dyn FnMut(&Path),
    ) -> Result<RunReport, String>;
}

/// Loads configs.
pub trait AnalysisRunner: Send + Sync + 'static {
    fn load(
        &self,
        source: ConfigSource<'_>,
        batch: bool,
    ) -> Result<Box<dyn PreparedAnalysis>, ConfigProblem>;

    /// Loads and checks an experiment file (the real engine unless a runner
    /// overrides it).
    fn load_experiment(
        &self,
        source: ConfigSource<'_>,
    ) -> Result<Box<dyn PreparedExperiment>, ConfigProblem> {
        load_engine_experiment(source)
    }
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

struct EngineExperiment {
    cfg: ExperimentConfig,
    yaml: String,
}

impl PreparedExperiment for EngineExperiment {
    fn exp_name(&self) -> String {
        self.cfg.exp_name.clone()
    }
    fn yaml(&self) -> String {
        self.yaml.clone()
    }
    fn mesh_file(&self) -> Option<PathBuf> {
        match &self.cfg.mesh {
            MeshSource::File(p) => Some(p.clone()),
            MeshSource::Icosphere { .. } | MeshSource::Ellipsoid { .. } => None,
        }
    }
    fn output_root(&self) -> PathBuf {
        self.cfg.output_root.clone()
    }
    fn run(
        &self,
        output_root: &Path,
        sink: &dyn Sink,
        cancel: &CancelToken,
        on_run_dir: &mut dyn FnMut(&Path),
    ) -> Result<RunReport, String> {
        match dynmesh_engine::run_experiment_with(
            &self.cfg,
            Some(output_root),
            sink,
            cancel,
            on_run_dir,
        ) {
            Ok(outcome) => Ok(RunReport {
                scenes: vec![SceneReport {
                    name: self.cfg.exp_name.clone(),
                    error: outcome.failure,
                    cancelled: outcome.interrupted,
                }],
            }),
            Err(e) => Err(e.to_string()),
        }
    }
}

/// Parses an experiment file with `dynmesh_engine` and checks what can be
/// checked without running: the constitutive parameters (`params`) and the
/// numerical settings (`config`). Errors name the source and the key.
pub fn load_engine_experiment(
    source: ConfigSource<'_>,
) -> Result<Box<dyn PreparedExperiment>, ConfigProblem> {
    let (text, base_dir, source_name) = match source {
        ConfigSource::File(p) => {
            let source_name = p.display().to_string();
            let text = std::fs::read_to_string(p).map_err(|e| ConfigProblem {
                field: None,
                message: format!("{source_name}: cannot read the experiment file: {e}"),
            })?;
            let base = match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            (text, base, source_name)
        }
        ConfigSource::Yaml { text, base_dir } => (
            text.to_owned(),
            base_dir.to_path_buf(),
            "experiment_yaml".to_owned(),
        ),
    };
    let cfg = ExperimentConfig::from_yaml_str(&text, &base_dir, &source_name).map_err(|e| {
        ConfigProblem {
            field: e.field().map(str::to_owned),
            message: e.to_string(),
        }
    })?;
    let lab_problem = |block: &str, e: dynmesh_lab::LabError| {
        let (field, message) = match e {
            dynmesh_lab::LabError::InvalidParameter { field, message } => {
                let field = if block == "params" && field == "preset" {
                    "params.preset".to_owned()
                } else {
                    format!("{block}.{field}")
                };
                (field, message)
            }
            other => (block.to_owned(), other.to_string()),
        };
        ConfigProblem {
            message: format!("{source_name}: {field}: {message}"),
            field: Some(field),
        }
    };
    dynmesh_lab::ConstitutiveParams::from_preset(cfg.preset.as_deref(), &cfg.params)
        .map_err(|e| lab_problem("params", e))?;
    dynmesh_lab::SimulationConfig::from_map(&cfg.config).map_err(|e| lab_problem("config", e))?;
    Ok(Box::new(EngineExperiment { cfg, yaml: text }))
}
