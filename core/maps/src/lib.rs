//! # dynmesh-maps
//!
//! The functional maps of the spec's "Functional Map" section: the point
//! signatures built from the Laplace–Beltrami spectrum (HKS, WKS, MKS),
//! the low-pass extrinsic families (XYZ, NRM), the descriptor string
//! grammar (`'0.7*WKS + 0.3*MKS'`, lists, dicts) with the per-family energy
//! normalisation; the reduced-basis operators (descriptor multiplication,
//! orientation); the exact fit of the map `C`; the point-to-point
//! conversion; and the ZoomOut / ICP refinement.
//!
//! What it is for: given two meshes with their eigenpairs
//! (`dynmesh-spectral`) — mesh 1 the source (frame `t_{i−1}`), mesh 2 the
//! target (frame `t_i`) — computing the descriptor matrices `Ψ`, the map
//! `C` (`k2 × k1`, carrying coefficients of mesh 1 onto mesh 2: `C·A ≈ B`)
//! that minimises the spec's energy, its refinement, and the vertex map
//! `p2p_21` (one entry per vertex of mesh 2: the vertex of mesh 1 matched
//! to it, the spec's `FMV_T0001_T0000`). What it is not for: landmark
//! selection (the landmark descriptors are ordinary descriptor columns
//! appended by the caller), the analyses of the map, or its files.
//!
//! Conventions (those of `dynmesh-spectral`):
//! - eigenvalues `λ ≥ 0` ascending, units 1/length²; eigenvectors `Φ`
//!   `n × k` **column-major** (`φ_j(i) = evecs[i + n·j]`), M-orthonormal;
//!   `λ₁` means `evals[1]` (the first non-zero eigenvalue of a connected
//!   mesh), `λ_K` the last one supplied;
//! - `M = diag(mass)`, the barycentric lumped mass, units of area;
//! - every descriptor matrix is `n_vertices × n_columns`, **column-major**
//!   (`ψ_c(i) = data[i + n·c]`), like the eigenvectors.
//!
//! Modules:
//! - [`descriptors`]: the families themselves ([`hks`], [`wks`], [`mks`],
//!   [`xyz_lowpass`], [`nrm_lowpass`], [`subsample_columns`]) and their
//!   explicit-scale variants;
//! - [`descriptor_spec`]: [`DescriptorSpec`] (grammar and weights),
//!   [`DescriptorParams`], [`compute_descriptors`] and the result
//!   [`Descriptors`];
//! - [`operators`]: [`spectral_coefficients`] `Φᵀ M Ψ`,
//!   [`descriptor_operators`] and [`orientation_operators`] (`k × k`);
//! - [`fit`]: [`FitWeights`] (the spec's `fit_params`), [`MapSide`],
//!   [`FitProblem`] (energy, gradient, exact solve) and
//!   [`fit_functional_map`], giving a [`FunctionalMap`];
//! - [`p2p`]: [`fm_to_p2p`], [`p2p_to_fm`] and the exact GEMM-shaped
//!   [`nearest_neighbors`];
//! - [`zoomout`]: [`Refine`] (`'auto' | 'icp' | (nit, step)`), [`refine`],
//!   [`zoomout()`], [`icp`], [`auto_schedule`], [`required_eigenpairs`].
//!
//! A whole pair, as the engine runs it:
//! ```
//! use dynmesh_maps::{
//!     DescriptorParams, DescriptorSpec, FitWeights, MapSide, Refine, RefineOptions,
//!     compute_descriptors, fit_functional_map, refine, required_eigenpairs,
//! };
//! use dynmesh_spectral::{EigenOptions, eigenpairs};
//!
//! let m1 = dynmesh_mesh::shapes::torus(1.0, 0.4, 24, 12);
//! let m2 = m1.clone();
//! let (k, schedule) = (10, Refine::ZoomOut { nit: 5, step: 2 });
//! let n_ev = required_eigenpairs(&schedule, k, k, m1.n_vertices()).max(40);
//! let ep1 = eigenpairs(&m1, n_ev, &EigenOptions::default())?;
//! let ep2 = eigenpairs(&m2, n_ev, &EigenOptions::default())?;
//! let spec = DescriptorSpec::parse("0.6*WKS + 0.4*MKS")?;
//! let params = DescriptorParams { n_descr: 20, subsample_step: 2, ..Default::default() };
//! let d1 = compute_descriptors(&m1, &ep1, &spec, &params)?;
//! let d2 = compute_descriptors(&m2, &ep2, &spec, &params)?;
//! let c = fit_functional_map(
//!     MapSide { mesh: &m1, eigenpairs: &ep1, k, descriptors: &d1.data },
//!     MapSide { mesh: &m2, eigenpairs: &ep2, k, descriptors: &d2.data },
//!     &FitWeights::default(),
//! )?;
//! assert_eq!((c.k2, c.k1), (10, 10));
//! let r = refine(&c, &m1, &ep1, &ep2, &schedule, &RefineOptions::default())?;
//! assert_eq!((r.map.k2, r.map.k1), (20, 20));
//! assert_eq!(r.p2p_21.len(), m2.n_vertices());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ```
//! use dynmesh_maps::{DescriptorParams, DescriptorSpec, compute_descriptors};
//! use dynmesh_spectral::{EigenOptions, eigenpairs};
//!
//! let mesh = dynmesh_mesh::shapes::torus(1.0, 0.4, 24, 12);
//! let ep = eigenpairs(&mesh, 40, &EigenOptions::default())?;
//! let spec = DescriptorSpec::parse("0.7*WKS + 0.3*MKS")?;
//! let params = DescriptorParams { n_descr: 20, subsample_step: 2, ..Default::default() };
//! let d = compute_descriptors(&mesh, &ep, &spec, &params)?;
//! assert_eq!(d.n_columns, 20); // 10 WKS + 10 MKS columns
//! assert!((d.block_energy(0, &ep.mass)? - 0.7).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The library never prints and never panics on user input; every failure
//! is a [`MapsError`] (or a [`SpecError`] for the grammar).

pub mod descriptor_spec;
pub mod descriptors;
pub mod filters;
pub mod fit;
mod kdtree;
pub mod operators;
pub mod p2p;
pub mod zoomout;

#[cfg(any(test, feature = "fixtures"))]
pub mod fixtures;

pub use descriptor_spec::{
    DescriptorParams, DescriptorSpec, Descriptors, FamilyBlock, SpecError, compute_descriptors,
};
pub use descriptors::{
    Family, hks, hks_at, hks_default_times, l2_sqnorm_columns, lowpass, mks, mks_at,
    mks_default_lengthscales, nrm_lowpass, subsample_columns, wks, wks_at, wks_default_energies,
    xyz_lowpass,
};
pub use filters::spectral_filters;
pub use fit::{
    DIRECT_MAX_UNKNOWNS, EnergyTerms, FitProblem, FitWeights, FunctionalMap, MapSide, Orientation,
    Solver, fit_functional_map,
};
pub use operators::{
    ReducedOperators, descriptor_operators, orientation_operators, spectral_coefficients,
};
pub use p2p::{fm_to_p2p, nearest_neighbors, p2p_to_fm};
pub use zoomout::{
    AUTO_MAX_ITERATIONS, AUTO_MAX_K, AUTO_VERTICES_PER_EIGENFUNCTION, EXTRINSIC_DEFAULT_WEIGHT,
    EXTRINSIC_POLISH_ITERATIONS, ExtrinsicTerm, ICP_MAX_ITERATIONS, NnSearch, Refine,
    RefineOptions, RefinedMap, auto_schedule, auto_target, icp, refine, refine_extrinsic,
    required_eigenpairs, zoomout, zoomout_extrinsic,
};

/// Everything that can go wrong while computing descriptors, fitting,
/// converting or refining maps.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapsError {
    /// Arrays of inconsistent sizes.
    #[error("{what}: expected {expected} entries, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// Too few eigenpairs for the requested quantity.
    #[error("{what} needs at least {needed} eigenpairs, {got} given")]
    TooFewEigenpairs {
        what: &'static str,
        needed: usize,
        got: usize,
    },
    /// The first non-zero eigenvalue `λ₁ = evals[1]` is not positive
    /// (a disconnected mesh, or eigenvalues not sorted ascending).
    #[error(
        "λ₁ = {lambda1} is not positive relative to λ_K = {lambda_max}: the mesh is disconnected or the eigenvalues are not ascending"
    )]
    DegenerateSpectrum { lambda1: f64, lambda_max: f64 },
    /// A parameter out of its range (the message says which and why).
    #[error("invalid parameter {name} = {value}: {reason}")]
    BadParameter {
        name: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A non-finite value in an input array.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    /// A family whose block has zero energy and so cannot be normalised.
    #[error("descriptor family {0} has zero energy and cannot be normalised to its share")]
    ZeroEnergy(Family),
    /// An invalid descriptor specification.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A dense factorisation (eigen / SVD) did not converge.
    #[error("linear algebra failure: {0}")]
    Solver(&'static str),
}
