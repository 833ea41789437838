//! # dynmesh-engine
//!
//! The only crate that knows about configs, scenes and runs. It reads the
//! spec's YAML (`Data`, `Basic_Geometry`, …, and the per-scene `--batch`
//! form), finds the scenes and their frames, runs the requested pipelines
//! frame-parallel and writes the spec's result tree. The CLI (`dynmesh run`)
//! and the daemon (`dynmeshd`) both drive it, so they write the same files.
//!
//! It never prints: it reports through a [`Sink`] and stops at the next frame
//! boundary when its [`CancelToken`] is cancelled.

mod basic_geometry;
pub mod config;
pub mod graph_stage;
pub mod lab_config;
pub mod lab_run;
pub mod pipeline;
mod preflight;
pub mod progress;
mod reeb_stage;
pub mod reeb_config;
pub mod fmap_config;
pub mod fmap_stage;
pub mod scenes;

pub use config::{BasicGeometryParams, ConfigError, RunConfig, SceneParams};
pub use pipeline::{EngineError, RunSummary, SceneOutcome, run};
pub use basic_geometry::{CSV_NAME as BASIC_GEOMETRY_CSV, PLOT_NAME as BASIC_GEOMETRY_PLOT, STAGE as BASIC_GEOMETRY};
pub use reeb_config::{GeodesicSolverChoice, GraphSimilarityParams, HeatTimeChoice, ReebMethod, ReebParams, VertexChoice};
pub use lab_config::{ExperimentConfig, MeshSource};
pub use lab_run::{ExperimentOutcome, LabRunError, run_experiment, run_experiment_with};
pub use progress::{CancelToken, CollectingSink, Event, LogLevel, NullSink, Sink};
