//! # dynmesh-spectral
//!
//! Sparse linear algebra on mesh operators: a sparse SPD factorisation
//! ([`Cholesky`], faer's simplicial `LLᵀ`), the matrix pencil helper
//! [`mass_plus_stiffness`], and the lowest eigenpairs of the
//! Laplace–Beltrami operator ([`eigenpairs`], [`eigenpairs_of`]) by a
//! shift-invert block Lanczos of our own (its shift inside the wanted
//! spectrum, an indefinite `LDLᵀ` written as `L̃ S L̃ᵀ`), with a
//! Sylvester-inertia count ([`count_below`]) so that no eigenvalue of a
//! cluster is silently missed.
//! [`Cholesky::factor_two_way`] (the virtual lab's preconditioners) orders
//! by nested dissection of the matrix graph (`dissection`) and solves the
//! two halves of its elimination tree on two threads.
//!
//! What it is for: the spectral embeddings, heat kernels and functional maps
//! of the other crates, on meshes of up to some 10⁵ vertices, one frame at a
//! time (the solver is sequential and bit-reproducible; parallelise across
//! frames). What it is not for: the top of the spectrum, non-symmetric
//! operators, or general dense eigenproblems.
//!
//! Conventions (those of `dynmesh-mesh`):
//! - `W` is the cotangent stiffness, symmetric **negative** semi-definite,
//!   `n × n`, stored in full CSR with its diagonal; `M = diag(mass)` is the
//!   lumped (barycentric) mass, `mass_i > 0`, units of area.
//! - The eigenproblem is `−W φ = λ M φ`, `λ ≥ 0` ascending (units 1/length²),
//!   `Φᵀ M Φ = I`. On a connected mesh `λ₀ ≈ 0` and `φ₀` is constant
//!   (`1/√area`).
//! - Dense blocks are `n × m` column-major slices (`x[i + n·j]`).
//!
//! The library never prints; every failure is a [`SpectralError`].

mod band;
mod cholesky;
mod dissection;
mod eigen;
mod vector;

pub use cholesky::{Cholesky, RoundedCholesky, mass_plus_stiffness};
pub use eigen::{EigenOptions, Eigenpairs, count_below, eigenpairs, eigenpairs_of};

/// Everything that can go wrong in this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectralError {
    /// The matrix is not square.
    #[error("matrix is {rows}×{cols}, not square")]
    NotSquare { rows: usize, cols: usize },
    /// A NaN or infinite value in the input.
    #[error("non-finite input: {0}")]
    NonFinite(String),
    /// A Cholesky pivot was not positive: the matrix is not symmetric positive definite.
    #[error(
        "matrix is not symmetric positive definite (non-positive pivot at elimination step {pivot})"
    )]
    NotPositiveDefinite { pivot: usize },
    /// Any other failure of a factorisation (zero pivot in LDLᵀ, memory, index range).
    #[error("factorisation failed: {0}")]
    Factorization(String),
    /// Arrays of inconsistent sizes.
    #[error("{what}: expected {expected} entries, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A mass entry that is not strictly positive (an unreferenced or degenerate vertex).
    #[error("mass entry {index} is {value}: every lumped mass must be > 0 (unreferenced vertex?)")]
    BadMass { index: usize, value: f64 },
    /// The number of requested eigenpairs is not in `1..n`.
    #[error("requested k = {k} eigenpairs of an n = {n} problem: need 1 ≤ k < n")]
    BadK { k: usize, n: usize },
    /// The solver stopped before the lowest `k` pairs converged.
    #[error("only {converged} of {k} eigenpairs converged after {iterations} block iterations")]
    NotConverged {
        converged: usize,
        k: usize,
        iterations: usize,
    },
    /// The inertia count disagrees with the eigenpairs found even after enlarging the search.
    #[error("eigenvalue count check failed: {counted} eigenvalues below {sigma}, {found} found")]
    CountMismatch {
        counted: usize,
        found: usize,
        sigma: f64,
    },
}
