//! # dynmesh-fields
//!
//! The spec's "Physical Features and Map Transformation Models": physical
//! fields of a triangle-mesh time sequence computed through the
//! point-to-point maps between consecutive frames, and their global metrics.
//!
//! ## Inputs and conventions
//!
//! - Frames `M_0 … M_T` ([`dynmesh_mesh::TriMesh`], used as stored: nothing
//!   is welded or repaired; non-manifold edges and vertices are fine).
//! - For each transition `t-1 → t`, the map `p2p_t`: `p2p_t[j]` is the vertex
//!   of `M_{t-1}` matched to vertex `j` of `M_t` (the spec's `FMV` file), so
//!   it has one entry per vertex of `M_t`.
//! - `dt` (the spec's `fm_params['dt']`, default 1) scales velocities
//!   (`/dt`) and accelerations (`/dt²`) only.
//! - Units: lengths in the mesh unit `u`, areas `u²`, curvatures `u⁻¹`,
//!   angles in radians (the global `mean_normal_rotation_deg` in degrees),
//!   logarithms natural.
//!
//! Every field is a value per vertex of `M_t` (see [`VertexFields`] for the
//! formulas), computed from the displacement `d_j = v_j^t − v_{p2p(j)}^{t-1}`
//! and, for the deformation measures, from each face of `M_t` pulled back to
//! `M_{t-1}` through the map (the reference triangle). Frame 0 is the
//! reference frame, where all fields are trivial ([`VertexFields::reference`]).
//!
//! *Collapsed elements.* A face whose reference triangle collapses (two of its
//! corners matched to the same source vertex, or a degenerate reference
//! triangle, [`TRIANGLE_DEGENERATE_EPS`]) — or which is itself degenerate —
//! is excluded from every face-based average and counted in
//! `collapsed_faces_fraction`; likewise an edge whose ends map to the same
//! source vertex (or to points closer than [`EDGE_COLLAPSE_EPS`] × the
//! bounding-box diagonal) is excluded from the edge strain. A vertex none of
//! whose faces (edges) is valid gets NaN in those fields; NaN never enters a
//! global metric. [`VertexFields::fill_undefined`] swaps NaN for the neutral
//! (reference-frame) values where a consumer cannot show NaN.
//!
//! *Deformation gradient.* Per face, `F` maps the reference triangle onto the
//! deformed one in 2-D orthonormal frames of each triangle; its singular
//! values are the principal stretches `λ1 ≥ λ2` ([`triangle_stretch`]). The
//! per-face measures ([`StretchMeasures`]) are averaged on the vertices
//! weighted by the reference areas.
//!
//! *Colour transfer.* Frame 0 gets [`reference_colors`] (positions normalised
//! to the bounding box, as RGB) and each later frame the colour of its
//! matched vertex: `color_t[j] = color_{t-1}[p2p_t[j]]`.
//!
//! ## Entry points
//!
//! - [`compute_transition`] (one pair), [`compute_transition_with_geometry`]
//!   (reusing [`FrameGeometry`]), [`reference_fields`];
//! - [`PhysicsStepper`] (frame by frame, constant memory) and
//!   [`compute_sequence`] (all frames);
//! - [`write_physical_fields`] (the whole `Physical_fields/` folder),
//!   [`write_frame_npz`], [`write_global_metrics_csv`],
//!   [`plot_global_physical_metrics`] (the figures from a CSV),
//!   [`read_global_metrics_csv`].
//!
//! The library never prints; errors are [`FieldsError`].

mod deformation;
mod error;
mod geometry;
mod metrics;
mod output;
mod sequence;
mod transition;
mod vec3;

pub use deformation::{
    StretchMeasures, TRIANGLE_DEGENERATE_EPS, TriangleStretch, is_degenerate, triangle_stretch,
};
pub use error::FieldsError;
pub use geometry::FrameGeometry;
pub use metrics::{
    FRAME_FROM_COLUMN, FRAME_TO_COLUMN, GlobalMetrics, LABEL_HEADER, METRIC_COLUMNS,
    global_metrics_table, transition_label,
};
pub use output::{
    GLOBAL_METRICS_CSV, GlobalMetricsCsv, PHYSICAL_FIELDS_DIR, PLOTS_DIR, PhysicalFiles,
    SUMMARY_PLOT, frame_file_name, plot_global_physical_metrics, read_global_metrics_csv,
    write_frame_npz, write_global_metrics_csv, write_physical_fields,
};
pub use sequence::{
    FrameFields, PhysicalSequence, PhysicsStepper, compute_sequence, reference_colors,
    transfer_colors,
};
pub use transition::{
    EDGE_COLLAPSE_EPS, FaceDeformation, SCALAR_FIELD_NAMES, TransitionFields, VertexFields,
    compute_transition, compute_transition_with_geometry, reference_fields,
};
