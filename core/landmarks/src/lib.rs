//! # dynmesh-landmarks
//!
//! The landmark correspondences of the spec's functional maps ("Landmark
//! Options", "Automatic landmarks", "Symmetry-Aware Mapping") and the
//! landmark-localised descriptors that carry them into the map ("Landmarks."
//! in "Mathematical Construction Details").
//!
//! Conventions:
//! - pair `p` (0-based) is the transformation `T{p} → T{p+1}`, i.e. the
//!   spec's pair `(i−1, i)`: **mesh 1 = source = frame `t_{i−1}`**, **mesh 2
//!   = target = frame `t_i`**;
//! - a landmark pair is `(vertex of mesh 1, vertex of mesh 2)`, 0-based
//!   `u32` ([`Pair`]);
//! - dense per-vertex blocks are `n × c` **column-major** slices
//!   (`x[i + n·j]`), like the eigenvectors of `dynmesh-spectral`;
//! - geodesic distances are shortest edge paths (Dijkstra on the edge graph,
//!   the metric of `dynmesh_reeb::dijkstra_distance`), `+∞` between
//!   components;
//! - relative distances are fractions of the bounding-box diagonal of mesh 1.
//!
//! Modules:
//! - [`spec`]: [`LandmarkSpec`] (`None | 'precomputed' | 'auto' |` the four
//!   list shapes), its parser from a generic nested list [`Nested`]
//!   (errors name the element: `landmarks[2][1]: expected a vertex index ≥ 0`),
//!   and per-pair resolution and range checks;
//! - [`precomputed`]: [`PrecomputedLandmarks`], `landmark.npy` (object or
//!   integer arrays) to per-pair lists;
//! - [`auto`]: [`LandmarkParams`] (the spec's `landmark_params`),
//!   [`auto_landmarks`] (farthest-point sampling, matching, rejection) with
//!   its report [`AutoLandmarks`];
//! - [`localized`]: [`localized_descriptors`] `L_{l,s}(x) = Σ_k g_s(λ_k)
//!   φ_k(x_l) φ_k(x)`.
//!
//! One pair of meshes, as the engine runs it:
//! ```
//! use dynmesh_landmarks::{LandmarkParams, LandmarkSpec, MatchMode, Nested, auto_landmarks};
//!
//! // Explicit `(m,2,n)` landmarks: pair 0 has two, later pairs none.
//! let value = Nested::from(vec![vec![vec![0i64, 0], vec![5, 5]]]);
//! let spec = LandmarkSpec::from_nested(&value, "landmarks")?;
//! assert_eq!(spec.check(0, 100, 100, "landmarks")?, Some(vec![(0, 0), (5, 5)]));
//! assert_eq!(spec.check(1, 100, 100, "landmarks")?, None);
//!
//! // Automatic landmarks between two frames sharing the connectivity.
//! let m1 = dynmesh_mesh::shapes::torus(1.0, 0.4, 32, 12);
//! let m2 = m1.clone();
//! let params = LandmarkParams { match_mode: MatchMode::Identity, ..LandmarkParams::default() };
//! let auto = auto_landmarks(&m1, &m2, &params, None)?;
//! assert_eq!(auto.pairs.len(), 12);
//! # Ok::<(), dynmesh_landmarks::LandmarkError>(())
//! ```
//!
//! The library never prints: warnings are returned as strings
//! ([`AutoLandmarks::warnings`], [`LandmarkSpec::coverage_warnings`]), and
//! every failure is a [`LandmarkError`].

pub mod auto;
mod error;
mod graph;
pub mod localized;
pub mod precomputed;
pub mod spec;

pub use auto::{
    AutoLandmarks, Candidate, CandidateStatus, DescriptorRows, LANDMARK_PARAM_KEYS, LandmarkParams,
    MatchMode, Rejection, auto_landmarks, farthest_point_sampling, filter_candidates, filter_pairs,
    match_landmarks,
};
pub use error::LandmarkError;
pub use graph::EdgeGraph;
pub use localized::{append_with_energy, localized_descriptor_pair, localized_descriptors};
pub use precomputed::{PRECOMPUTED_FILE, PrecomputedLandmarks, precomputed_path};
pub use spec::{LandmarkSpec, Nested, Pair};
