//! The spec's "Global Geometry" metrics of one mesh (one frame), with the
//! formulas of `DEFINITIONS.md`.
//!
//! Selection: a [`Metric`] names a group of CSV columns (see
//! [`Metric::columns`]); [`global_geometry`] computes only what the selection
//! needs (the convex hull only for `convexity`, the Laplacian only for
//! `mean_curvature`, …) and leaves the rest NaN. [`GlobalGeometry::columns`]
//! returns the selected columns in the canonical order [`ALL_COLUMNS`].
//!
//! The mesh is measured as stored (never welded or reoriented). Volumes use
//! the divergence theorem on the original faces whether or not the mesh is
//! watertight; `is_watertight` says whether that value is exact.

use crate::hull::convex_hull_volume;
use crate::operators::{angle_defect, face_areas, mean_curvature, signed_volume, vertex_areas};
use crate::topology::Topology;
use crate::trimesh::TriMesh;
use crate::vec3::{add, cross, dot, scale, sub};

/// A selectable group of global-geometry columns (the spec's metric names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Metric {
    NVertices,
    NFaces,
    Area,
    Volume,
    Sphericity,
    Convexity,
    CenterMass,
    GaussianCurvature,
    MeanCurvature,
    Topology,
    BoundingBox,
    Shape,
}

/// Every column in canonical (CSV) order, as produced by
/// [`GlobalGeometry::columns`] when every metric is selected. The engine
/// prepends its own `frame` column.
pub const ALL_COLUMNS: [&str; 30] = [
    "n_vertices",
    "n_faces",
    "area",
    "volume",
    "is_watertight",
    "sphericity",
    "convexity",
    "cm_x",
    "cm_y",
    "cm_z",
    "cm_displacement",
    "mean_gaussian_curvature",
    "mean_abs_gaussian_curvature",
    "total_abs_gaussian_curvature",
    "gaussian_curvature_std",
    "mean_mean_curvature",
    "mean_abs_mean_curvature",
    "willmore_energy",
    "euler_number",
    "genus",
    "n_boundary_edges",
    "n_components",
    "bbox_dx",
    "bbox_dy",
    "bbox_dz",
    "bbox_diagonal",
    "elongation",
    "flatness",
    "surface_to_volume",
    "radius_of_gyration",
];

impl Metric {
    /// Every metric, in the spec's order.
    pub const ALL: [Metric; 12] = [
        Metric::NVertices,
        Metric::NFaces,
        Metric::Area,
        Metric::Volume,
        Metric::Sphericity,
        Metric::Convexity,
        Metric::CenterMass,
        Metric::GaussianCurvature,
        Metric::MeanCurvature,
        Metric::Topology,
        Metric::BoundingBox,
        Metric::Shape,
    ];

    /// The spec's name (`'n_vertices'`, …, `'shape'`).
    pub fn name(self) -> &'static str {
        match self {
            Metric::NVertices => "n_vertices",
            Metric::NFaces => "n_faces",
            Metric::Area => "area",
            Metric::Volume => "volume",
            Metric::Sphericity => "sphericity",
            Metric::Convexity => "convexity",
            Metric::CenterMass => "center_mass",
            Metric::GaussianCurvature => "gaussian_curvature",
            Metric::MeanCurvature => "mean_curvature",
            Metric::Topology => "topology",
            Metric::BoundingBox => "bounding_box",
            Metric::Shape => "shape",
        }
    }

    /// The metric of a spec name (exact, case-sensitive); `None` if unknown.
    pub fn from_name(name: &str) -> Option<Metric> {
        Metric::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The columns this metric owns, in canonical order. `is_watertight` is
    /// owned by `volume`; it is also emitted when only `sphericity`,
    /// `convexity` or `shape` is selected (see [`selected_columns`]).
    pub fn columns(self) -> &'static [&'static str] {
        match self {
            Metric::NVertices => &ALL_COLUMNS[0..1],
            Metric::NFaces => &ALL_COLUMNS[1..2],
            Metric::Area => &ALL_COLUMNS[2..3],
            Metric::Volume => &ALL_COLUMNS[3..5],
            Metric::Sphericity => &ALL_COLUMNS[5..6],
            Metric::Convexity => &ALL_COLUMNS[6..7],
            Metric::CenterMass => &ALL_COLUMNS[7..11],
            Metric::GaussianCurvature => &ALL_COLUMNS[11..15],
            Metric::MeanCurvature => &ALL_COLUMNS[15..18],
            Metric::Topology => &ALL_COLUMNS[18..22],
            Metric::BoundingBox => &ALL_COLUMNS[22..26],
            Metric::Shape => &ALL_COLUMNS[26..30],
        }
    }
}

/// Whether a column belongs to a selection: its owner is selected, or it is
/// `is_watertight` and any volume-based metric (volume, sphericity,
/// convexity, shape) is selected.
fn column_selected(col: &str, metrics: &[Metric]) -> bool {
    if col == "is_watertight" {
        return metrics
            .iter()
            .any(|m| matches!(m, Metric::Volume | Metric::Sphericity | Metric::Convexity | Metric::Shape));
    }
    metrics.iter().any(|m| m.columns().contains(&col))
}

/// The column names of a selection, in canonical order, without duplicates
/// (the order of `metrics` does not matter). `is_watertight` is included
/// whenever volume, sphericity, convexity or shape is selected.
pub fn selected_columns(metrics: &[Metric]) -> Vec<&'static str> {
    ALL_COLUMNS.iter().copied().filter(|c| column_selected(c, metrics)).collect()
}

/// Every global-geometry value of one mesh. Values not computed for the
/// selection are NaN (floats), `false` (`is_watertight`) or 0 (counts); use
/// [`GlobalGeometry::columns`] to read only the selected ones.
///
/// Units: lengths in the file's units `u`, `area` in `u²`, `volume` in `u³`,
/// Gaussian curvatures in `u⁻²`, mean curvatures in `u⁻¹`;
/// `total_abs_gaussian_curvature`, `willmore_energy`, `sphericity`,
/// `convexity`, `elongation`, `flatness` are dimensionless.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalGeometry {
    pub n_vertices: usize,
    pub n_faces: usize,
    /// Total area `Σ` face areas (repeats included).
    pub area: f64,
    /// Signed divergence-theorem volume `Σ p0·(p1×p2)/6` (positive for outward faces).
    pub volume: f64,
    /// Closed, every edge in exactly two faces, no non-manifold vertex.
    pub is_watertight: bool,
    /// `π^{1/3} (6|V|)^{2/3} / A` (|V| so that an inward-oriented mesh still scores its shape).
    pub sphericity: f64,
    /// `V / V_hull` (signed V; NaN when the hull is degenerate).
    pub convexity: f64,
    /// Volume centroid when watertight (and V ≠ 0), else the area-weighted
    /// centroid of the faces.
    pub center: [f64; 3],
    /// `Σ K_i A_i / A`.
    pub mean_gaussian_curvature: f64,
    /// `Σ |K_i| A_i / A`.
    pub mean_abs_gaussian_curvature: f64,
    /// `Σ |K_i| A_i`.
    pub total_abs_gaussian_curvature: f64,
    /// `√(Σ A_i (K_i − K̄)² / Σ A_i)`, `K̄` the area-weighted mean.
    pub gaussian_curvature_std: f64,
    /// `Σ H_i A_i / A`.
    pub mean_mean_curvature: f64,
    /// `Σ |H_i| A_i / A`.
    pub mean_abs_mean_curvature: f64,
    /// `Σ H_i² A_i` (4π for a sphere).
    pub willmore_energy: f64,
    /// χ = V − E + F (V = referenced vertices).
    pub euler_number: i64,
    /// `(2·n_components − χ)/2` when watertight, NaN otherwise.
    pub genus: f64,
    pub n_boundary_edges: usize,
    pub n_components: usize,
    /// Axis-aligned bounding-box extents of all vertices.
    pub bbox: [f64; 3],
    pub bbox_diagonal: f64,
    /// `√(λ1/λ2)` of the area-weighted surface covariance.
    pub elongation: f64,
    /// `√(λ2/λ3)`.
    pub flatness: f64,
    /// `A / V` (signed V).
    pub surface_to_volume: f64,
    /// `√(λ1 + λ2 + λ3)`.
    pub radius_of_gyration: f64,
}

impl GlobalGeometry {
    fn unset(mesh: &TriMesh) -> Self {
        let nan = f64::NAN;
        Self {
            n_vertices: mesh.n_vertices(),
            n_faces: mesh.n_faces(),
            area: nan,
            volume: nan,
            is_watertight: false,
            sphericity: nan,
            convexity: nan,
            center: [nan; 3],
            mean_gaussian_curvature: nan,
            mean_abs_gaussian_curvature: nan,
            total_abs_gaussian_curvature: nan,
            gaussian_curvature_std: nan,
            mean_mean_curvature: nan,
            mean_abs_mean_curvature: nan,
            willmore_energy: nan,
            euler_number: 0,
            genus: nan,
            n_boundary_edges: 0,
            n_components: 0,
            bbox: [nan; 3],
            bbox_diagonal: nan,
            elongation: nan,
            flatness: nan,
            surface_to_volume: nan,
            radius_of_gyration: nan,
        }
    }

    /// The value of one column by name (`None` for an unknown name);
    /// `is_watertight` as 0/1, counts as f64, `cm_displacement` as in
    /// [`GlobalGeometry::columns`].
    pub fn column(&self, name: &str, previous_center: Option<[f64; 3]>) -> Option<f64> {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        Some(match name {
            "n_vertices" => self.n_vertices as f64,
            "n_faces" => self.n_faces as f64,
            "area" => self.area,
            "volume" => self.volume,
            "is_watertight" => b(self.is_watertight),
            "sphericity" => self.sphericity,
            "convexity" => self.convexity,
            "cm_x" => self.center[0],
            "cm_y" => self.center[1],
            "cm_z" => self.center[2],
            "cm_displacement" => match previous_center {
                Some(p) => {
                    let d = sub(self.center, p);
                    dot(d, d).sqrt()
                }
                None => 0.0,
            },
            "mean_gaussian_curvature" => self.mean_gaussian_curvature,
            "mean_abs_gaussian_curvature" => self.mean_abs_gaussian_curvature,
            "total_abs_gaussian_curvature" => self.total_abs_gaussian_curvature,
            "gaussian_curvature_std" => self.gaussian_curvature_std,
            "mean_mean_curvature" => self.mean_mean_curvature,
            "mean_abs_mean_curvature" => self.mean_abs_mean_curvature,
            "willmore_energy" => self.willmore_energy,
            "euler_number" => self.euler_number as f64,
            "genus" => self.genus,
            "n_boundary_edges" => self.n_boundary_edges as f64,
            "n_components" => self.n_components as f64,
            "bbox_dx" => self.bbox[0],
            "bbox_dy" => self.bbox[1],
            "bbox_dz" => self.bbox[2],
            "bbox_diagonal" => self.bbox_diagonal,
            "elongation" => self.elongation,
            "flatness" => self.flatness,
            "surface_to_volume" => self.surface_to_volume,
            "radius_of_gyration" => self.radius_of_gyration,
            _ => return None,
        })
    }

    /// The selected columns in canonical order ([`selected_columns`]), as
    /// `(name, value)`: bools as 0/1, counts as f64, `cm_displacement` =
    /// `|center − previous_center|`, or 0.0 when `previous_center` is `None`
    /// (first frame).
    pub fn columns(&self, metrics: &[Metric], previous_center: Option<[f64; 3]>) -> Vec<(&'static str, f64)> {
        selected_columns(metrics)
            .into_iter()
            .map(|c| (c, self.column(c, previous_center).unwrap_or(f64::NAN)))
            .collect()
    }
}

/// Eigenvalues of a symmetric 3×3 matrix, decreasing (cyclic Jacobi).
#[allow(clippy::needless_range_loop)]
pub fn symmetric_eigenvalues3(m: [[f64; 3]; 3]) -> [f64; 3] {
    let mut a = m;
    for _ in 0..64 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        let diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if off <= 1e-30 * diag || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ A J with the rotation in the (p, q) plane.
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
        }
    }
    let mut e = [a[0][0], a[1][1], a[2][2]];
    e.sort_by(|x, y| y.total_cmp(x));
    e
}

/// Computes the values needed by `metrics` (see [`GlobalGeometry`] for each
/// definition); everything else stays NaN / 0 / false.
///
/// Conventions beyond `DEFINITIONS.md`:
/// - Vertex areas `A_i` are barycentric; vertices with `A_i = 0` contribute
///   nothing to the curvature sums (their K and H are 0 and weigh 0).
/// - `sphericity` uses `|V|`; `convexity` and `surface_to_volume` use the signed `V`.
/// - `center_mass` on a watertight mesh with `V = 0` falls back to the
///   area-weighted centroid.
/// - `shape` uses the exact second moment of every triangle
///   (`∫ x xᵀ dA = A/12 (Σ v vᵀ + (Σ v)(Σ v)ᵀ)`), not a face-centroid
///   approximation; eigenvalues are clamped at 0 and ratios with a zero
///   denominator are `inf` (or NaN for 0/0).
/// - The bounding box is over all vertices, referenced or not.
pub fn global_geometry(mesh: &TriMesh, metrics: &[Metric]) -> GlobalGeometry {
    let has = |m: Metric| metrics.contains(&m);
    let mut g = GlobalGeometry::unset(mesh);
    let need_topology = has(Metric::Topology)
        || has(Metric::Volume)
        || has(Metric::Sphericity)
        || has(Metric::Convexity)
        || has(Metric::Shape)
        || has(Metric::CenterMass);
    let need_volume = has(Metric::Volume)
        || has(Metric::Sphericity)
        || has(Metric::Convexity)
        || has(Metric::Shape)
        || has(Metric::CenterMass);
    let need_face_areas = has(Metric::Area)
        || has(Metric::Sphericity)
        || has(Metric::Shape)
        || has(Metric::CenterMass)
        || has(Metric::GaussianCurvature)
        || has(Metric::MeanCurvature);

    let verts = mesh.vertices();
    let faces = mesh.faces();
    let fa = if need_face_areas { face_areas(mesh) } else { Vec::new() };
    let total_area: f64 = fa.iter().sum();
    if need_face_areas {
        g.area = total_area;
    }
    if need_topology {
        let t = Topology::new(mesh);
        g.is_watertight = t.is_watertight();
        if has(Metric::Topology) {
            g.euler_number = t.euler_number();
            g.genus = t.genus();
            g.n_boundary_edges = t.n_boundary_edges();
            g.n_components = t.n_components();
        }
    }
    let volume = if need_volume { signed_volume(mesh) } else { f64::NAN };
    if need_volume {
        g.volume = volume;
    }
    if has(Metric::Sphericity) {
        g.sphericity = std::f64::consts::PI.cbrt() * (6.0 * volume.abs()).powf(2.0 / 3.0) / total_area;
    }
    if has(Metric::Convexity) {
        let hv = convex_hull_volume(verts);
        g.convexity = if hv > 0.0 { volume / hv } else { f64::NAN };
    }

    // Area centroid and second moment, relative to the first vertex.
    let o = verts[0];
    if has(Metric::CenterMass) || has(Metric::Shape) {
        let mut c_area = [0.0; 3];
        let mut c_vol = [0.0; 3];
        let mut vol6 = 0.0;
        let mut second = [[0.0; 3]; 3];
        for (f, &a) in faces.iter().zip(&fa) {
            let p0 = sub(verts[f[0] as usize], o);
            let p1 = sub(verts[f[1] as usize], o);
            let p2 = sub(verts[f[2] as usize], o);
            let s = add(add(p0, p1), p2);
            c_area = add(c_area, scale(s, a / 3.0));
            let v6 = dot(p0, cross(p1, p2));
            vol6 += v6;
            c_vol = add(c_vol, scale(s, v6 / 4.0));
            if has(Metric::Shape) {
                for i in 0..3 {
                    for j in i..3 {
                        let vv = p0[i] * p0[j] + p1[i] * p1[j] + p2[i] * p2[j];
                        second[i][j] += a / 12.0 * (vv + s[i] * s[j]);
                    }
                }
            }
        }
        let area_centroid = scale(c_area, 1.0 / total_area);
        if has(Metric::CenterMass) {
            let local = if g.is_watertight && vol6 != 0.0 { scale(c_vol, 1.0 / vol6) } else { area_centroid };
            g.center = add(local, o);
        }
        if has(Metric::Shape) {
            let mut cov = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in i..3 {
                    let c = second[i][j] / total_area - area_centroid[i] * area_centroid[j];
                    cov[i][j] = c;
                    cov[j][i] = c;
                }
            }
            let l = symmetric_eigenvalues3(cov).map(|x| x.max(0.0));
            g.elongation = (l[0] / l[1]).sqrt();
            g.flatness = (l[1] / l[2]).sqrt();
            g.radius_of_gyration = (l[0] + l[1] + l[2]).sqrt();
            g.surface_to_volume = total_area / volume;
        }
    }

    if has(Metric::GaussianCurvature) || has(Metric::MeanCurvature) {
        let va = vertex_areas(mesh);
        let sum_a: f64 = va.iter().sum();
        if has(Metric::GaussianCurvature) {
            let defect = angle_defect(mesh);
            let k: Vec<f64> = defect.iter().zip(&va).map(|(&d, &a)| if a > 0.0 { d / a } else { 0.0 }).collect();
            let (mut s, mut sa) = (0.0, 0.0);
            for (&ki, &ai) in k.iter().zip(&va) {
                s += ki * ai;
                sa += ki.abs() * ai;
            }
            let mean = s / sum_a;
            let var: f64 = k.iter().zip(&va).map(|(&ki, &ai)| ai * (ki - mean) * (ki - mean)).sum::<f64>() / sum_a;
            g.mean_gaussian_curvature = s / total_area;
            g.mean_abs_gaussian_curvature = sa / total_area;
            g.total_abs_gaussian_curvature = sa;
            g.gaussian_curvature_std = var.max(0.0).sqrt();
        }
        if has(Metric::MeanCurvature) {
            let h = mean_curvature(mesh);
            let (mut s, mut sa, mut w) = (0.0, 0.0, 0.0);
            for (&hi, &ai) in h.iter().zip(&va) {
                s += hi * ai;
                sa += hi.abs() * ai;
                w += hi * hi * ai;
            }
            g.mean_mean_curvature = s / total_area;
            g.mean_abs_mean_curvature = sa / total_area;
            g.willmore_energy = w;
        }
    }

    if has(Metric::BoundingBox) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in verts {
            for (k, &x) in p.iter().enumerate() {
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
        g.bbox = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        g.bbox_diagonal = dot(g.bbox, g.bbox).sqrt();
    }
    g
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;
    use std::f64::consts::PI;

    fn col(cols: &[(&str, f64)], name: &str) -> f64 {
        cols.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).unwrap()
    }

    #[test]
    fn names_and_columns() {
        for m in Metric::ALL {
            assert_eq!(Metric::from_name(m.name()), Some(m));
        }
        assert_eq!(Metric::from_name("volumes"), None);
        let all: Vec<&str> = Metric::ALL.iter().flat_map(|m| m.columns().iter().copied()).collect();
        assert_eq!(all, ALL_COLUMNS.to_vec());
        assert_eq!(selected_columns(&Metric::ALL), ALL_COLUMNS.to_vec());
        assert_eq!(selected_columns(&[Metric::Sphericity, Metric::Area]), vec!["area", "is_watertight", "sphericity"]);
        assert_eq!(selected_columns(&[Metric::Topology, Metric::NVertices, Metric::Topology]).len(), 5);
        assert_eq!(Metric::Volume.columns(), &["volume", "is_watertight"]);
        assert_eq!(Metric::CenterMass.columns(), &["cm_x", "cm_y", "cm_z", "cm_displacement"]);
    }

    #[test]
    fn only_selected_values_are_computed() {
        let g = global_geometry(&shapes::unit_cube(), &[Metric::Area]);
        assert_eq!(g.area, 6.0);
        assert!(g.volume.is_nan() && g.convexity.is_nan() && g.willmore_energy.is_nan());
        let c = g.columns(&[Metric::Area], None);
        assert_eq!(c, vec![("area", 6.0)]);
    }

    #[test]
    fn sphere_metrics() {
        let r = 1.5;
        let m = shapes::icosphere(5, r);
        let g = global_geometry(&m, &Metric::ALL);
        assert!((g.area - 4.0 * PI * r * r).abs() / (4.0 * PI * r * r) < 1e-3);
        assert!((g.volume - 4.0 / 3.0 * PI * r.powi(3)).abs() / (4.0 / 3.0 * PI * r.powi(3)) < 2e-3);
        assert!((g.sphericity - 1.0).abs() < 1e-3);
        assert!((g.convexity - 1.0).abs() < 1e-9);
        assert!(g.is_watertight);
        assert_eq!((g.euler_number, g.genus, g.n_boundary_edges, g.n_components), (2, 0.0, 0, 1));
        assert!((g.mean_gaussian_curvature * g.area - 4.0 * PI).abs() < 1e-9);
        assert!((g.total_abs_gaussian_curvature - 4.0 * PI).abs() < 1e-9);
        assert!((g.mean_mean_curvature * r - 1.0).abs() < 0.01);
        assert!((g.willmore_energy - 4.0 * PI).abs() / (4.0 * PI) < 0.01);
        assert!(g.center.iter().all(|c| c.abs() < 1e-12));
        assert!((g.elongation - 1.0).abs() < 1e-3 && (g.flatness - 1.0).abs() < 1e-3);
        // Sphere shell: covariance r²/3 per axis.
        assert!((g.radius_of_gyration - r).abs() / r < 1e-3);
        assert!((g.surface_to_volume - 3.0 / r).abs() < 0.01);
        assert!((g.bbox_diagonal - 2.0 * r * 3f64.sqrt()).abs() < 1e-2);
        let cols = g.columns(&Metric::ALL, Some([0.0, 0.0, 1.0]));
        assert_eq!(cols.len(), 30);
        assert!((col(&cols, "cm_displacement") - 1.0).abs() < 1e-12);
        assert_eq!(col(&cols, "is_watertight"), 1.0);
        assert_eq!(g.columns(&Metric::ALL, None)[10], ("cm_displacement", 0.0));
    }

    #[test]
    fn touching_cubes_volume_exact() {
        let a = shapes::unit_cube();
        let m = shapes::concat(&[a.clone(), shapes::translate(&a, [1.0, 0.0, 0.0])]);
        let g = global_geometry(&m, &Metric::ALL);
        assert!((g.volume - 2.0).abs() < 1e-12);
        assert!(g.is_watertight);
        assert_eq!(g.n_components, 2);
        assert!((g.convexity - 1.0).abs() < 1e-12);
        assert!((g.center[0] - 1.0).abs() < 1e-12 && (g.center[1] - 0.5).abs() < 1e-12);
        assert_eq!(g.bbox, [2.0, 1.0, 1.0]);
    }

    #[test]
    fn open_and_translated_shapes() {
        let m = shapes::translate(&shapes::open_cylinder(1.0, 4.0, 64, 16), [0.0, 0.0, -2.0]);
        let g = global_geometry(&m, &Metric::ALL);
        assert!(!g.is_watertight);
        assert!(g.genus.is_nan());
        assert_eq!(g.n_boundary_edges, 128);
        assert!(g.center.iter().all(|c| c.abs() < 1e-12), "{:?}", g.center);
        // Cylinder shell of radius 1, height 4: variance 1/2 across, 16/12 along.
        assert!((g.elongation - (4.0f64 / 3.0 / 0.5).sqrt()).abs() < 0.01, "{}", g.elongation);
        assert!((g.flatness - 1.0).abs() < 1e-6);
        assert!(g.mean_mean_curvature > 0.0);
        let t = global_geometry(&shapes::torus(3.0, 1.0, 96, 48), &Metric::ALL);
        assert_eq!((t.euler_number, t.genus), (0, 1.0));
        assert!(t.mean_gaussian_curvature.abs() < 1e-9);
        assert!(t.convexity < 1.0 && t.convexity > 0.0);
        // Volume 2π²Rr².
        assert!((t.volume - 2.0 * PI * PI * 3.0).abs() / t.volume < 0.01);
    }

    #[test]
    fn degenerate_mesh_does_not_panic() {
        let m = TriMesh::new(vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], vec![[0, 1, 2], [0, 0, 0]]).unwrap();
        let g = global_geometry(&m, &Metric::ALL);
        assert_eq!(g.area, 0.0);
        assert!(g.convexity.is_nan());
        let _ = g.columns(&Metric::ALL, None);
    }

    #[test]
    fn eigen_solver() {
        let e = symmetric_eigenvalues3([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 5.0]]);
        assert!((e[0] - 5.0).abs() < 1e-14 && (e[1] - 3.0).abs() < 1e-14 && (e[2] - 1.0).abs() < 1e-14);
        let e = symmetric_eigenvalues3([[4.0, -2.0, 1.0], [-2.0, 3.0, 0.5], [1.0, 0.5, 1.0]]);
        let tr = 8.0;
        assert!((e.iter().sum::<f64>() - tr).abs() < 1e-12);
        // det = 4(3-0.25) + 2(-2-0.5) + 1(-1-3) = 11 - 5 - 4 = 2.
        assert!((e[0] * e[1] * e[2] - 2.0).abs() < 1e-12);
        // Sum of principal 2×2 minors = (12-4) + (4-1) + (3-0.25) = 13.75.
        assert!((e[0] * e[1] + e[0] * e[2] + e[1] * e[2] - 13.75).abs() < 1e-12);
        assert!(e[0] >= e[1] && e[1] >= e[2]);
    }
}
