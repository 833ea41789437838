//! The scalar-field catalogue of the spec: names, parameters and computation.
//!
//! Every field is one value per vertex (`n_vertices` entries, finite).
//! Parameters arrive already resolved to concrete per-frame values (vertex
//! indices, numbers); the engine resolves per-mesh lists, `None` holes,
//! `'precomputed'` files and `'mass_center'` (with [`mass_center_vertex`]).
//!
//! Units and conventions:
//! - `x`, `y`, `z`, distances: mesh length units.
//! - `mean_curvature`: `+1/R` on a sphere with outward normals (convex > 0).
//! - `gaussian_curvature`: angle defect / barycentric area, `u⁻²`.
//! - `shape_index` `= (2/π)·atan((k1+k2)/(k1−k2))`, `k1 ≥ k2 = H ± √max(H²−K, 0)`:
//!   **+1 for a convex cap** (sphere with outward normals), −1 for a cup, 0
//!   for a symmetric saddle or a flat point; `k1 = k2` gives ±1 by the sign
//!   of `H` (0 when `H = 0`). Dimensionless, in `[−1, 1]`.
//! - `curvedness` `= √((k1² + k2²)/2)`, `u⁻¹`.
//! - Geodesic fields: 0 at the references; harmonic: 0 at the source, 1 at
//!   the sink; heat/Matérn: largest at the sources.

use crate::error::FieldError;
use crate::geodesic::{check_vertices, geodesic_distance};
use crate::harmonic::harmonic_field;
use crate::spectral_fields::{heat_kernel, lb_eigen, matern_kernel};
use dynmesh_mesh::{Metric, TriMesh, gaussian_curvature, global_geometry, mean_curvature};

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// Geodesic solver (`geodesic_solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum GeodesicSolver {
    /// Heat method, falling back to Dijkstra when it fails (the spec's default).
    #[default]
    Heat,
    /// Dijkstra on the edge graph (exact on the graph, stable among frames).
    Dijkstra,
}

impl GeodesicSolver {
    /// Parses `'heat'` or `'dijkstra'`.
    pub fn parse(s: &str) -> Result<Self, FieldError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "heat" => Ok(Self::Heat),
            "dijkstra" => Ok(Self::Dijkstra),
            other => Err(FieldError::InvalidParameter {
                param: "geodesic_solver",
                message: format!("unknown solver '{other}'; valid: 'heat', 'dijkstra'"),
            }),
        }
    }
    /// `"heat"` or `"dijkstra"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Heat => "heat",
            Self::Dijkstra => "dijkstra",
        }
    }
}

/// Diffusion time of `heat_diffusion`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum HeatTime {
    /// `t = 1/√(λ_1 λ_K)` (the spec's default `t='auto'`).
    #[default]
    Auto,
    /// A fixed time in squared mesh units (> 0).
    Fixed(f64),
}

/// Stand-in for "the last vertex (n − 1)" in [`ScalarField::Harmonic`]'s
/// `sink` (the spec's default `sink_idx = max(index)`).
pub const LAST_VERTEX: u32 = u32::MAX;

/// Default number of eigenpairs of the spectral kernels.
pub const DEFAULT_K_EIGEN: usize = 100;
/// Default Matérn smoothness ν.
pub const DEFAULT_NU: f64 = 1.5;
/// Default Matérn length scale ℓ (mesh units).
pub const DEFAULT_LENGTHSCALE: f64 = 1.0;

/// One scalar field with its parameters, resolved for one frame.
#[derive(Debug, Clone, PartialEq)]
pub enum ScalarField {
    /// `x`, `y` or `z`.
    Coordinate(Axis),
    /// `dist_centroid`: Euclidean distance to the centre of mass.
    DistCentroid,
    /// `signed_dist_x|y|z`: coordinate − centroid coordinate (signed distance
    /// to the plane through the centroid normal to the axis).
    SignedDist(Axis),
    /// `dist_x_axis|y|z`: distance to the line through the centroid parallel
    /// to the axis.
    DistAxis(Axis),
    /// `mean_curvature` (+1/R on a sphere).
    MeanCurvature,
    /// `gaussian_curvature`.
    GaussianCurvature,
    /// `shape_index` (+1 convex cap).
    ShapeIndex,
    /// `curvedness`.
    Curvedness,
    /// `normal_displacement`: needs the previous frame and a point-to-point
    /// map, so [`compute_field`] answers [`FieldError::NeedsFunctionalMap`];
    /// compute it with [`crate::normal_displacement`].
    NormalDisplacement,
    /// `lb_eigen_n`: the n-th non-trivial Laplace–Beltrami eigenfunction (n ≥ 1).
    LbEigen { n: usize },
    /// `mass_center_geodesic`: geodesic distance from [`mass_center_vertex`].
    MassCenterGeodesic { solver: GeodesicSolver },
    /// `multi_pca`: first principal component of the z-scored fields.
    MultiPca { fields: Vec<ScalarField> },
    /// `matern_kernel` from the sources.
    MaternKernel { nu: f64, lengthscale: f64, source: Vec<u32>, k_eigen: usize },
    /// `heat_diffusion` from the sources.
    HeatDiffusion { source: Vec<u32>, t: HeatTime, k_eigen: usize },
    /// `harmonic`: 0 at `source`, 1 at `sink` ([`LAST_VERTEX`] = n − 1).
    Harmonic { source: u32, sink: u32 },
    /// `geodesic`: distance to the nearest reference vertex.
    Geodesic { refs: Vec<u32>, solver: GeodesicSolver },
}

/// The field names, without parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldName {
    X,
    Y,
    Z,
    DistCentroid,
    SignedDistX,
    SignedDistY,
    SignedDistZ,
    DistXAxis,
    DistYAxis,
    DistZAxis,
    MeanCurvature,
    GaussianCurvature,
    ShapeIndex,
    Curvedness,
    NormalDisplacement,
    /// `lb_eigen_n` (index from the parameter `n`) or `lb_eigen_<n>` (index in the name).
    LbEigen(Option<usize>),
    MassCenterGeodesic,
    MultiPca,
    MaternKernel,
    HeatDiffusion,
    Harmonic,
    Geodesic,
}

/// Every valid `reeb_scalar` name (`lb_eigen_<n>` with a number is accepted too).
pub const FIELD_NAMES: [&str; 22] = [
    "x",
    "y",
    "z",
    "dist_centroid",
    "signed_dist_x",
    "signed_dist_y",
    "signed_dist_z",
    "dist_x_axis",
    "dist_y_axis",
    "dist_z_axis",
    "mean_curvature",
    "gaussian_curvature",
    "shape_index",
    "curvedness",
    "normal_displacement",
    "lb_eigen_n",
    "mass_center_geodesic",
    "multi_pca",
    "matern_kernel",
    "heat_diffusion",
    "harmonic",
    "geodesic",
];

impl FieldName {
    /// Parses a `reeb_scalar` name (exact, lower case; `lb_eigen_<n>` with
    /// `n ≥ 1` gives `LbEigen(Some(n))`). Unknown names are an error listing
    /// [`FIELD_NAMES`].
    pub fn parse(name: &str) -> Result<Self, FieldError> {
        use FieldName::*;
        Ok(match name {
            "x" => X,
            "y" => Y,
            "z" => Z,
            "dist_centroid" => DistCentroid,
            "signed_dist_x" => SignedDistX,
            "signed_dist_y" => SignedDistY,
            "signed_dist_z" => SignedDistZ,
            "dist_x_axis" => DistXAxis,
            "dist_y_axis" => DistYAxis,
            "dist_z_axis" => DistZAxis,
            "mean_curvature" => MeanCurvature,
            "gaussian_curvature" => GaussianCurvature,
            "shape_index" => ShapeIndex,
            "curvedness" => Curvedness,
            "normal_displacement" => NormalDisplacement,
            "lb_eigen_n" => LbEigen(None),
            "mass_center_geodesic" => MassCenterGeodesic,
            "multi_pca" => MultiPca,
            "matern_kernel" => MaternKernel,
            "heat_diffusion" => HeatDiffusion,
            "harmonic" => Harmonic,
            "geodesic" => Geodesic,
            other => match other.strip_prefix("lb_eigen_").and_then(|d| d.parse::<usize>().ok()) {
                Some(k) if k >= 1 => LbEigen(Some(k)),
                _ => {
                    return Err(FieldError::UnknownField {
                        name: other.to_string(),
                        valid: format!("{} (or lb_eigen_<n> with n ≥ 1)", FIELD_NAMES.join(", ")),
                    });
                }
            },
        })
    }

    /// The canonical name (`lb_eigen_n` for every `LbEigen`).
    pub fn name(self) -> &'static str {
        use FieldName::*;
        let i = match self {
            X => 0,
            Y => 1,
            Z => 2,
            DistCentroid => 3,
            SignedDistX => 4,
            SignedDistY => 5,
            SignedDistZ => 6,
            DistXAxis => 7,
            DistYAxis => 8,
            DistZAxis => 9,
            MeanCurvature => 10,
            GaussianCurvature => 11,
            ShapeIndex => 12,
            Curvedness => 13,
            NormalDisplacement => 14,
            LbEigen(_) => 15,
            MassCenterGeodesic => 16,
            MultiPca => 17,
            MaternKernel => 18,
            HeatDiffusion => 19,
            Harmonic => 20,
            Geodesic => 21,
        };
        FIELD_NAMES[i]
    }
}

/// Raw parameters for [`ScalarField::from_name`]; `None` = the default.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FieldParams {
    /// `n` of `lb_eigen_n` (default 1).
    pub n: Option<usize>,
    /// `nu` of `matern_kernel` (default [`DEFAULT_NU`], > 0).
    pub nu: Option<f64>,
    /// `lengthscale` of `matern_kernel` (default [`DEFAULT_LENGTHSCALE`], > 0).
    pub lengthscale: Option<f64>,
    /// `source_idx` of `matern_kernel`/`heat_diffusion` (default `[0]`) and
    /// `harmonic` (first entry; default 0).
    pub source_idx: Option<Vec<u32>>,
    /// `sink_idx` of `harmonic` (default [`LAST_VERTEX`]).
    pub sink_idx: Option<u32>,
    /// `t` of `heat_diffusion` (default auto; fixed values > 0).
    pub t: Option<HeatTime>,
    /// Eigenpairs of the spectral kernels (default [`DEFAULT_K_EIGEN`]).
    pub k_eigen: Option<usize>,
    /// `vertex_ref_index` of `geodesic` (default `[0]`).
    pub vertex_ref_index: Option<Vec<u32>>,
    /// `geodesic_solver` (default heat).
    pub geodesic_solver: Option<GeodesicSolver>,
    /// `fields` of `multi_pca` (names; each with the other parameters here).
    pub fields: Option<Vec<String>>,
}

impl ScalarField {
    /// Builds a field from its `reeb_scalar` name and parameters, checking the
    /// parameter values (not vertex ranges, which need the mesh: see
    /// [`ScalarField::validate`]).
    pub fn from_name(name: &str, p: &FieldParams) -> Result<ScalarField, FieldError> {
        use FieldName as N;
        let solver = p.geodesic_solver.unwrap_or_default();
        let k_eigen = p.k_eigen.unwrap_or(DEFAULT_K_EIGEN);
        let sources = || p.source_idx.clone().unwrap_or_else(|| vec![0]);
        let f = match FieldName::parse(name)? {
            N::X => ScalarField::Coordinate(Axis::X),
            N::Y => ScalarField::Coordinate(Axis::Y),
            N::Z => ScalarField::Coordinate(Axis::Z),
            N::DistCentroid => ScalarField::DistCentroid,
            N::SignedDistX => ScalarField::SignedDist(Axis::X),
            N::SignedDistY => ScalarField::SignedDist(Axis::Y),
            N::SignedDistZ => ScalarField::SignedDist(Axis::Z),
            N::DistXAxis => ScalarField::DistAxis(Axis::X),
            N::DistYAxis => ScalarField::DistAxis(Axis::Y),
            N::DistZAxis => ScalarField::DistAxis(Axis::Z),
            N::MeanCurvature => ScalarField::MeanCurvature,
            N::GaussianCurvature => ScalarField::GaussianCurvature,
            N::ShapeIndex => ScalarField::ShapeIndex,
            N::Curvedness => ScalarField::Curvedness,
            N::NormalDisplacement => ScalarField::NormalDisplacement,
            N::LbEigen(k) => ScalarField::LbEigen { n: k.or(p.n).unwrap_or(1) },
            N::MassCenterGeodesic => ScalarField::MassCenterGeodesic { solver },
            N::MultiPca => {
                let names = p.fields.clone().unwrap_or_default();
                if names.is_empty() {
                    return Err(FieldError::InvalidParameter { param: "fields", message: "multi_pca needs a non-empty list of field names".into() });
                }
                let mut fields = Vec::with_capacity(names.len());
                for n in &names {
                    if n == "multi_pca" {
                        return Err(FieldError::InvalidParameter { param: "fields", message: "multi_pca cannot contain multi_pca".into() });
                    }
                    fields.push(ScalarField::from_name(n, p)?);
                }
                ScalarField::MultiPca { fields }
            }
            N::MaternKernel => ScalarField::MaternKernel {
                nu: p.nu.unwrap_or(DEFAULT_NU),
                lengthscale: p.lengthscale.unwrap_or(DEFAULT_LENGTHSCALE),
                source: sources(),
                k_eigen,
            },
            N::HeatDiffusion => ScalarField::HeatDiffusion { source: sources(), t: p.t.unwrap_or_default(), k_eigen },
            N::Harmonic => ScalarField::Harmonic {
                source: p.source_idx.as_ref().and_then(|s| s.first().copied()).unwrap_or(0),
                sink: p.sink_idx.unwrap_or(LAST_VERTEX),
            },
            N::Geodesic => ScalarField::Geodesic { refs: p.vertex_ref_index.clone().unwrap_or_else(|| vec![0]), solver },
        };
        f.check_params()?;
        Ok(f)
    }

    /// The field's `reeb_scalar` name.
    pub fn name(&self) -> &'static str {
        match self {
            ScalarField::Coordinate(Axis::X) => "x",
            ScalarField::Coordinate(Axis::Y) => "y",
            ScalarField::Coordinate(Axis::Z) => "z",
            ScalarField::DistCentroid => "dist_centroid",
            ScalarField::SignedDist(Axis::X) => "signed_dist_x",
            ScalarField::SignedDist(Axis::Y) => "signed_dist_y",
            ScalarField::SignedDist(Axis::Z) => "signed_dist_z",
            ScalarField::DistAxis(Axis::X) => "dist_x_axis",
            ScalarField::DistAxis(Axis::Y) => "dist_y_axis",
            ScalarField::DistAxis(Axis::Z) => "dist_z_axis",
            ScalarField::MeanCurvature => "mean_curvature",
            ScalarField::GaussianCurvature => "gaussian_curvature",
            ScalarField::ShapeIndex => "shape_index",
            ScalarField::Curvedness => "curvedness",
            ScalarField::NormalDisplacement => "normal_displacement",
            ScalarField::LbEigen { .. } => "lb_eigen_n",
            ScalarField::MassCenterGeodesic { .. } => "mass_center_geodesic",
            ScalarField::MultiPca { .. } => "multi_pca",
            ScalarField::MaternKernel { .. } => "matern_kernel",
            ScalarField::HeatDiffusion { .. } => "heat_diffusion",
            ScalarField::Harmonic { .. } => "harmonic",
            ScalarField::Geodesic { .. } => "geodesic",
        }
    }

    /// The spec's default of `equalize_histogram`: true for `heat_diffusion`
    /// and `matern_kernel`, false otherwise.
    pub fn equalize_by_default(&self) -> bool {
        matches!(self, ScalarField::HeatDiffusion { .. } | ScalarField::MaternKernel { .. })
    }

    /// Whether the field needs the Laplace–Beltrami eigenpairs.
    pub fn needs_spectrum(&self) -> bool {
        match self {
            ScalarField::LbEigen { .. } | ScalarField::MaternKernel { .. } | ScalarField::HeatDiffusion { .. } => true,
            ScalarField::MultiPca { fields } => fields.iter().any(|f| f.needs_spectrum()),
            _ => false,
        }
    }

    /// Checks the mesh-independent parameters (ν > 0, ℓ > 0, t > 0, n ≥ 1, k_eigen ≥ 1).
    pub fn check_params(&self) -> Result<(), FieldError> {
        let positive = |param: &'static str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(FieldError::InvalidParameter { param, message: format!("must be a finite number > 0 (got {x})") })
            }
        };
        match self {
            ScalarField::LbEigen { n } if *n == 0 => {
                Err(FieldError::InvalidParameter { param: "n", message: "lb_eigen_n needs n ≥ 1 (φ_0 is constant)".into() })
            }
            ScalarField::MaternKernel { nu, lengthscale, k_eigen, .. } => {
                positive("nu", *nu)?;
                positive("lengthscale", *lengthscale)?;
                check_k(*k_eigen)
            }
            ScalarField::HeatDiffusion { t, k_eigen, .. } => {
                if let HeatTime::Fixed(t) = t {
                    positive("t", *t)?;
                }
                check_k(*k_eigen)
            }
            ScalarField::MultiPca { fields } => {
                if fields.is_empty() {
                    return Err(FieldError::InvalidParameter { param: "fields", message: "multi_pca needs at least one field".into() });
                }
                fields.iter().try_for_each(|f| f.check_params())
            }
            _ => Ok(()),
        }
    }

    /// Checks every parameter against `mesh` (vertex indices in range; the
    /// error names `source_idx`, `sink_idx` or `vertex_ref_index`).
    pub fn validate(&self, mesh: &TriMesh) -> Result<(), FieldError> {
        self.check_params()?;
        let n = mesh.n_vertices();
        match self {
            ScalarField::MaternKernel { source, .. } | ScalarField::HeatDiffusion { source, .. } => {
                check_vertices(mesh, source, "source_idx")
            }
            ScalarField::Geodesic { refs, .. } => check_vertices(mesh, refs, "vertex_ref_index"),
            ScalarField::Harmonic { source, sink } => {
                check_vertices(mesh, &[*source], "source_idx")?;
                let sink = resolve_sink(*sink, n);
                check_vertices(mesh, &[sink], "sink_idx")?;
                if sink == *source {
                    return Err(FieldError::InvalidParameter {
                        param: "sink_idx",
                        message: format!("must differ from source_idx (both are vertex {sink})"),
                    });
                }
                Ok(())
            }
            ScalarField::MultiPca { fields } => fields.iter().try_for_each(|f| f.validate(mesh)),
            _ => Ok(()),
        }
    }
}

fn check_k(k: usize) -> Result<(), FieldError> {
    if k == 0 {
        Err(FieldError::InvalidParameter { param: "k_eigen", message: "needs at least 1 eigenpair".into() })
    } else {
        Ok(())
    }
}

fn resolve_sink(sink: u32, n: usize) -> u32 {
    if sink == LAST_VERTEX { n.saturating_sub(1) as u32 } else { sink }
}

/// A computed field.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldResult {
    /// One value per vertex.
    pub values: Vec<f64>,
    /// For geodesic fields: the solver that produced `values` (Dijkstra after
    /// a fallback from the heat method).
    pub solver_used: Option<GeodesicSolver>,
    /// Human-readable notes for the engine's log (fallbacks, unreachable
    /// vertices, skipped constant inputs…).
    pub notes: Vec<String>,
}

impl FieldResult {
    fn plain(values: Vec<f64>) -> Self {
        Self { values, solver_used: None, notes: Vec::new() }
    }
}

/// Centre of mass as the spec defines it (`GlobalGeometry::center`: the
/// volume centroid of a watertight mesh, else the area centroid).
pub fn mass_center(mesh: &TriMesh) -> [f64; 3] {
    let c = global_geometry(mesh, &[Metric::CenterMass]).center;
    if c.iter().all(|x| x.is_finite()) {
        return c;
    }
    // Degenerate (zero-area) mesh: the vertex mean.
    let n = mesh.n_vertices() as f64;
    let mut m = [0.0; 3];
    for p in mesh.vertices() {
        m = [m[0] + p[0] / n, m[1] + p[1] / n, m[2] + p[2] / n];
    }
    m
}

/// The vertex nearest (Euclidean) to [`mass_center`], among the vertices
/// referenced by a face (ties: smallest index). This is what
/// `'mass_center'` resolves to for `source_idx` / `vertex_ref_index`.
pub fn mass_center_vertex(mesh: &TriMesh) -> u32 {
    let c = mass_center(mesh);
    let mut referenced = vec![false; mesh.n_vertices()];
    for t in mesh.faces() {
        for &v in t {
            referenced[v as usize] = true;
        }
    }
    let mut best = (f64::INFINITY, 0u32);
    for (i, p) in mesh.vertices().iter().enumerate() {
        if !referenced[i] {
            continue;
        }
        let d = (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2);
        if d < best.0 {
            best = (d, i as u32);
        }
    }
    best.1
}

/// Principal curvatures `(k1, k2)`, `k1 ≥ k2`, from H and K.
fn principal(h: f64, k: f64) -> (f64, f64) {
    let r = (h * h - k).max(0.0).sqrt();
    (h + r, h - r)
}

/// Shape index from H and K (see the module documentation).
pub fn shape_index_of(h: f64, k: f64) -> f64 {
    let (k1, k2) = principal(h, k);
    let d = k1 - k2;
    if d <= 1e-12 * (k1.abs() + k2.abs()) || d == 0.0 {
        return if h > 0.0 {
            1.0
        } else if h < 0.0 {
            -1.0
        } else {
            0.0
        };
    }
    std::f64::consts::FRAC_2_PI * ((k1 + k2) / d).atan()
}

/// Curvedness from H and K.
pub fn curvedness_of(h: f64, k: f64) -> f64 {
    let (k1, k2) = principal(h, k);
    ((k1 * k1 + k2 * k2) / 2.0).sqrt()
}

/// Computes `field` on `mesh` (validating its parameters first).
pub fn compute_field(mesh: &TriMesh, field: &ScalarField) -> Result<FieldResult, FieldError> {
    field.validate(mesh)?;
    let p = mesh.vertices();
    Ok(match field {
        ScalarField::Coordinate(a) => FieldResult::plain(p.iter().map(|v| v[a.index()]).collect()),
        ScalarField::DistCentroid => {
            let c = mass_center(mesh);
            FieldResult::plain(p.iter().map(|v| ((v[0] - c[0]).powi(2) + (v[1] - c[1]).powi(2) + (v[2] - c[2]).powi(2)).sqrt()).collect())
        }
        ScalarField::SignedDist(a) => {
            let c = mass_center(mesh)[a.index()];
            FieldResult::plain(p.iter().map(|v| v[a.index()] - c).collect())
        }
        ScalarField::DistAxis(a) => {
            let c = mass_center(mesh);
            let (i, j) = match a {
                Axis::X => (1, 2),
                Axis::Y => (0, 2),
                Axis::Z => (0, 1),
            };
            FieldResult::plain(p.iter().map(|v| ((v[i] - c[i]).powi(2) + (v[j] - c[j]).powi(2)).sqrt()).collect())
        }
        ScalarField::MeanCurvature => FieldResult::plain(mean_curvature(mesh)),
        ScalarField::GaussianCurvature => FieldResult::plain(gaussian_curvature(mesh)),
        ScalarField::ShapeIndex | ScalarField::Curvedness => {
            let (h, k) = (mean_curvature(mesh), gaussian_curvature(mesh));
            let g = if matches!(field, ScalarField::ShapeIndex) { shape_index_of } else { curvedness_of };
            FieldResult::plain(h.iter().zip(&k).map(|(&h, &k)| g(h, k)).collect())
        }
        ScalarField::NormalDisplacement => return Err(FieldError::NeedsFunctionalMap),
        ScalarField::LbEigen { n } => FieldResult::plain(lb_eigen(mesh, *n)?),
        ScalarField::MassCenterGeodesic { solver } => geodesic_distance(mesh, &[mass_center_vertex(mesh)], *solver)?,
        ScalarField::Geodesic { refs, solver } => geodesic_distance(mesh, refs, *solver)?,
        ScalarField::Harmonic { source, sink } => harmonic_field(mesh, *source, resolve_sink(*sink, mesh.n_vertices()))?,
        ScalarField::HeatDiffusion { source, t, k_eigen } => FieldResult::plain(heat_kernel(mesh, source, *t, *k_eigen)?),
        ScalarField::MaternKernel { nu, lengthscale, source, k_eigen } => {
            FieldResult::plain(matern_kernel(mesh, source, *nu, *lengthscale, *k_eigen)?)
        }
        ScalarField::MultiPca { fields } => crate::pca::multi_pca(mesh, fields)?,
    })
}
