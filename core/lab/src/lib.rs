//! # dynmesh-lab
//!
//! The physics core of the virtual lab: the active-surface model of
//! Salbreux & Jülicher (2017) with the elastic shell terms, integrated
//! semi-implicitly on a closed triangle mesh (spec "Virtual Lab": "Discrete
//! geometry of the surface" to "Compute backend").
//!
//! Units are the spec's simulation units: lengths in `R_eq`, tensions and
//! 2-D moduli in the reference tension `γ`, time in `ξ R_eq²/γ`. A sphere
//! of radius `R` has `H = 1/R > 0`; normals point outward; forces are
//! densities (per unit area), positive along the outward normal.
//!
//! Data flows one way:
//! - [`params`]: the constitutive model, the numerical settings, presets;
//! - [`geometry`]: the operators of the moving surface (the shared
//!   cotangent stiffness of `dynmesh-mesh`, curvatures, gradients);
//! - [`model`]: the force densities;
//! - [`operator`]: the semi-implicit velocity operator and its factorisation;
//! - [`simulator`]: the step (solve, volume constraint, adaptive `Δt`,
//!   material move, regulator transport/diffusion/turnover, remodelling);
//! - [`ale`] and [`refine`]: mesh regularisation and refinement;
//! - [`observables`]: metrics and per-frame fields;
//! - [`initial`]: initial regulator fields and the expression language.
//!
//! What it is not: a file writer (see `dynmesh-trajectory`), a mesh
//! preparer (see `dynmesh-remesh`) or an experiment runner (see
//! `dynmesh-engine`). It never prints; log lines are returned to the caller
//! ([`Simulator::drain_log`]).

// Index loops mirror the formulas; `!(x > 0.0)` deliberately rejects NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod ale;
pub mod geometry;
pub mod initial;
pub mod model;
pub mod observables;
pub mod operator;
pub mod params;
pub mod refine;
pub mod simulator;

pub use geometry::{Connectivity, Geometry};
pub use initial::{Expr, FieldSpec};
pub use observables::{FieldValues, METRIC_COLUMNS, metrics_row, point_fields};
pub use params::{ConstitutiveParams, GpuMode, SimulationConfig, VolumeConstraint, CELL_PRESETS, FLUID_PRESETS};
pub use simulator::{Simulator, State, StepReport};

/// Errors of the lab.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// A parameter or setting is out of range or of the wrong type.
    #[error("invalid parameter '{field}': {message}")]
    InvalidParameter { field: String, message: String },
    /// The mesh cannot be simulated as given.
    #[error("invalid mesh: {message}", message = .0)]
    InvalidMesh(String),
    /// A linear solve failed.
    #[error("linear solve failed: {0}")]
    Solver(String),
    /// The integration cannot continue (non-finite velocities, `min_dt`).
    #[error("simulation stopped at t = {time:.6} (step {step}): {message}")]
    Unstable { time: f64, step: u64, message: String },
    /// A broken invariant inside the lab (a bug).
    #[error("internal error: {0}")]
    Internal(String),
}
