//! # dynmesh-maps
//!
//! The descriptor stage of the functional maps of the spec's "Functional
//! Map" section: the point signatures built from the Laplace–Beltrami
//! spectrum (HKS, WKS, MKS), the low-pass extrinsic families (XYZ, NRM),
//! the descriptor string grammar (`'0.7*WKS + 0.3*MKS'`, lists, dicts) and
//! the per-family energy normalisation that turns the weights into energy
//! shares.
//!
//! What it is for: producing, for one mesh and its eigenpairs
//! (`dynmesh-spectral`), the descriptor matrix `Ψ` whose spectral
//! coefficients `A = Φᵀ M Ψ` enter the descriptor term `E_desc` of the map
//! energy. What it is **not** (yet) for: fitting the map `C`, the
//! commutativity / orientation operators, landmarks, ZoomOut / ICP
//! refinement or point-to-point conversion.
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
//!   [`Descriptors`].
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

pub use descriptor_spec::{
    DescriptorParams, DescriptorSpec, Descriptors, FamilyBlock, SpecError, compute_descriptors,
};
pub use descriptors::{
    Family, hks, hks_at, hks_default_times, l2_sqnorm_columns, lowpass, mks, mks_at,
    mks_default_lengthscales, nrm_lowpass, subsample_columns, wks, wks_at, wks_default_energies,
    xyz_lowpass,
};

/// Everything that can go wrong while computing descriptors.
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
}
