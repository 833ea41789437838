//! The per-vertex fields of one transition `t_{i-1} → t_i`.

use dynmesh_mesh::TriMesh;

use crate::FieldsError;
use crate::deformation::{StretchMeasures, triangle_stretch};
use crate::geometry::FrameGeometry;
use crate::metrics::GlobalMetrics;
use crate::vec3::{cross, dot, norm, scale, sub};

/// A pulled-back edge counts as collapsed when its reference length is at
/// most this fraction of the bounding-box diagonal of the previous frame
/// (or when both ends map to the same source vertex).
pub const EDGE_COLLAPSE_EPS: f64 = 1e-12;

/// Names of the scalar per-vertex fields, as written in the `.npz` files,
/// in the order of [`VertexFields::scalar_fields`].
pub const SCALAR_FIELD_NAMES: [&str; 17] = [
    "velocity",
    "acceleration",
    "strain",
    "area_strain",
    "normal_flow",
    "tangential_flow",
    "normal_rotation",
    "curvature_change",
    "stretch_max",
    "stretch_min",
    "principal_strain_max",
    "principal_strain_min",
    "shear_anisotropy",
    "max_shear_strain",
    "elastic_energy_density",
    "area_ratio",
    "dilatation_log",
];

/// The scalar fields of one frame, one value per vertex of `M_{t_i}`, named
/// as in the spec.
///
/// `d_j = v_j^{t_i} − v_{p2p(j)}^{t_{i-1}}` is the displacement (`u`), `N_j`
/// the unit vertex normal of `M_{t_i}`. Lengths are in the mesh unit `u`,
/// time in the unit of `dt`.
///
/// NaN marks a value that is undefined at that vertex (never a spurious
/// infinity): the edge and deformation fields of a vertex none of whose
/// incident edges / faces is valid (every pulled-back element collapsed),
/// the flows and the rotation where a vertex normal is undefined (vertex in
/// no non-degenerate face), the curvature change where a vertex area is 0.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexFields {
    /// `‖d_j‖ / dt`, `u / time`.
    pub velocity: Vec<f64>,
    /// `‖d_j^{t_i} − d_{p2p(j)}^{t_{i-1}}‖ / dt²`, `u / time²`; 0 on the
    /// first transition (there is no earlier displacement to compare with)
    /// and on the reference frame.
    pub acceleration: Vec<f64>,
    /// Edge strain `(l_t − l_ref)/l_ref` of the unique edges of `M_{t_i}`,
    /// the reference length taken between the matched vertices on
    /// `M_{t_{i-1}}`; the plain mean over the valid incident edges.
    pub strain: Vec<f64>,
    /// Face strain `(A_t − A_ref)/A_ref`, the reference being the face pulled
    /// back through the map; reference-area-weighted mean over the valid
    /// incident faces.
    pub area_strain: Vec<f64>,
    /// Signed normal displacement `d_j · N_j`, `u` (positive outwards for an
    /// outward-oriented mesh). A displacement per transition, not divided by dt.
    pub normal_flow: Vec<f64>,
    /// Tangential displacement `‖d_j − (d_j·N_j) N_j‖`, `u`.
    pub tangential_flow: Vec<f64>,
    /// Angle between `N_j^{t_i}` and `N_{p2p(j)}^{t_{i-1}}`, radians in
    /// `[0, π]` (computed as `atan2(‖N×N'‖, N·N')`, equal to the clamped
    /// `arccos(N·N')` but accurate for small angles).
    pub normal_rotation: Vec<f64>,
    /// `ΔH_j = H_j^{t_i} − H_{p2p(j)}^{t_{i-1}}`, `u⁻¹`, cotangent mean
    /// curvature with `H > 0` on convex regions of an outward-oriented mesh
    /// (`+1/R` on a sphere): positive = becoming more convex.
    pub curvature_change: Vec<f64>,
    /// `λ1`, largest principal stretch of the deformation gradient.
    pub stretch_max: Vec<f64>,
    /// `λ2 ≤ λ1`, smallest principal stretch.
    pub stretch_min: Vec<f64>,
    /// `½(λ1² − 1)`, largest Green–Lagrange principal strain.
    pub principal_strain_max: Vec<f64>,
    /// `½(λ2² − 1)`, smallest Green–Lagrange principal strain.
    pub principal_strain_min: Vec<f64>,
    /// `log(λ1/λ2)` (natural log), 0 for a pure dilation.
    pub shear_anisotropy: Vec<f64>,
    /// `½(ε1 − ε2)`, maximum in-plane shear strain.
    pub max_shear_strain: Vec<f64>,
    /// `(λ1 − 1)² + (λ2 − 1)²`, energy per unit reference area.
    pub elastic_energy_density: Vec<f64>,
    /// `λ1 λ2 = A_t / A_ref`.
    pub area_ratio: Vec<f64>,
    /// `log(λ1 λ2)` (natural log).
    pub dilatation_log: Vec<f64>,
}

impl VertexFields {
    /// The fields of the reference frame (frame 0), where everything is
    /// trivial by construction: zero kinematics, strains, flows, rotation and
    /// curvature change; unit stretches and area ratio; zero logs and energy.
    pub fn reference(n_vertices: usize) -> Self {
        let zero = vec![0.0; n_vertices];
        let one = vec![1.0; n_vertices];
        VertexFields {
            velocity: zero.clone(),
            acceleration: zero.clone(),
            strain: zero.clone(),
            area_strain: zero.clone(),
            normal_flow: zero.clone(),
            tangential_flow: zero.clone(),
            normal_rotation: zero.clone(),
            curvature_change: zero.clone(),
            stretch_max: one.clone(),
            stretch_min: one.clone(),
            principal_strain_max: zero.clone(),
            principal_strain_min: zero.clone(),
            shear_anisotropy: zero.clone(),
            max_shear_strain: zero.clone(),
            elastic_energy_density: zero.clone(),
            area_ratio: one,
            dilatation_log: zero,
        }
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.velocity.len()
    }

    /// Replaces every undefined (NaN) value by the neutral value of its
    /// field, the one of the reference frame: 1 for `stretch_max`,
    /// `stretch_min` and `area_ratio`, 0 for every other field. For viewers
    /// that cannot show NaN; the computed fields keep NaN so that "no valid
    /// element here" stays distinguishable from "no deformation".
    pub fn fill_undefined(&mut self) {
        let ones = [
            &mut self.stretch_max,
            &mut self.stretch_min,
            &mut self.area_ratio,
        ];
        for field in ones {
            field
                .iter_mut()
                .filter(|v| v.is_nan())
                .for_each(|v| *v = 1.0);
        }
        let zeros = [
            &mut self.velocity,
            &mut self.acceleration,
            &mut self.strain,
            &mut self.area_strain,
            &mut self.normal_flow,
            &mut self.tangential_flow,
            &mut self.normal_rotation,
            &mut self.curvature_change,
            &mut self.principal_strain_max,
            &mut self.principal_strain_min,
            &mut self.shear_anisotropy,
            &mut self.max_shear_strain,
            &mut self.elastic_energy_density,
            &mut self.dilatation_log,
        ];
        for field in zeros {
            field
                .iter_mut()
                .filter(|v| v.is_nan())
                .for_each(|v| *v = 0.0);
        }
    }

    /// Every scalar field with its spec name, in the order of
    /// [`SCALAR_FIELD_NAMES`].
    pub fn scalar_fields(&self) -> [(&'static str, &[f64]); 17] {
        [
            (SCALAR_FIELD_NAMES[0], &self.velocity),
            (SCALAR_FIELD_NAMES[1], &self.acceleration),
            (SCALAR_FIELD_NAMES[2], &self.strain),
            (SCALAR_FIELD_NAMES[3], &self.area_strain),
            (SCALAR_FIELD_NAMES[4], &self.normal_flow),
            (SCALAR_FIELD_NAMES[5], &self.tangential_flow),
            (SCALAR_FIELD_NAMES[6], &self.normal_rotation),
            (SCALAR_FIELD_NAMES[7], &self.curvature_change),
            (SCALAR_FIELD_NAMES[8], &self.stretch_max),
            (SCALAR_FIELD_NAMES[9], &self.stretch_min),
            (SCALAR_FIELD_NAMES[10], &self.principal_strain_max),
            (SCALAR_FIELD_NAMES[11], &self.principal_strain_min),
            (SCALAR_FIELD_NAMES[12], &self.shear_anisotropy),
            (SCALAR_FIELD_NAMES[13], &self.max_shear_strain),
            (SCALAR_FIELD_NAMES[14], &self.elastic_energy_density),
            (SCALAR_FIELD_NAMES[15], &self.area_ratio),
            (SCALAR_FIELD_NAMES[16], &self.dilatation_log),
        ]
    }

    /// The field named `name` (one of [`SCALAR_FIELD_NAMES`]).
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.scalar_fields()
            .into_iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
    }
}

/// The fields of the reference frame of `mesh` ([`VertexFields::reference`]).
pub fn reference_fields(mesh: &TriMesh) -> VertexFields {
    VertexFields::reference(mesh.n_vertices())
}

/// Per-face results of the deformation gradient, one entry per face of
/// `M_{t_i}`.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceDeformation {
    /// Whether the face is excluded: two corners matched to the same source
    /// vertex, a degenerate pulled-back triangle, or a degenerate face.
    pub collapsed: Vec<bool>,
    /// Area of the pulled-back triangle, `u²` (0 for collapsed faces).
    pub reference_area: Vec<f64>,
    /// `λ1` of the face (NaN for collapsed faces).
    pub stretch_max: Vec<f64>,
    /// `λ2` of the face (NaN for collapsed faces).
    pub stretch_min: Vec<f64>,
}

impl FaceDeformation {
    /// Number of collapsed faces.
    pub fn n_collapsed(&self) -> usize {
        self.collapsed.iter().filter(|c| **c).count()
    }
}

/// Everything computed for one transition.
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionFields {
    /// The per-vertex fields (vertices of `M_{t_i}`).
    pub fields: VertexFields,
    /// `d_j`, `u`, one vector per vertex of `M_{t_i}` (the next transition's
    /// `prev_displacement`).
    pub displacement: Vec<[f64; 3]>,
    /// Per-face deformation-gradient results.
    pub faces: FaceDeformation,
    /// Number of unique edges of `M_{t_i}` and how many of them collapsed.
    pub n_edges: usize,
    /// Edges excluded from the edge strain.
    pub n_collapsed_edges: usize,
    /// The transition's row of `global_physical_metrics.csv`.
    pub metrics: GlobalMetrics,
}

/// Checks `dt` (finite, > 0).
pub(crate) fn check_dt(dt: f64) -> Result<(), FieldsError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(FieldsError::BadDt(dt))
    }
}

/// Checks that `p2p` has one entry per vertex of the current frame and that
/// every entry is a vertex of the previous one.
pub(crate) fn check_map(
    p2p: &[u32],
    n_prev: usize,
    n_cur: usize,
    transition: &str,
) -> Result<(), FieldsError> {
    if p2p.len() != n_cur {
        return Err(FieldsError::MapLength {
            transition: transition.to_string(),
            got: p2p.len(),
            expected: n_cur,
        });
    }
    if let Some((entry, &value)) = p2p.iter().enumerate().find(|(_, p)| **p as usize >= n_prev) {
        return Err(FieldsError::MapEntry {
            transition: transition.to_string(),
            entry,
            value,
            n_prev,
        });
    }
    Ok(())
}

/// The fields of the transition `prev → cur`.
///
/// - `p2p[j]` is the vertex of `prev` matched to vertex `j` of `cur` (the
///   spec's `FMV` vector); it must have `cur.n_vertices()` entries, each
///   `< prev.n_vertices()`.
/// - `prev_displacement` is the displacement of the previous transition
///   (one vector per vertex of `prev`, [`TransitionFields::displacement`]),
///   `None` on the first transition (acceleration 0).
/// - `dt` (finite, > 0) is the time between the frames; it scales the
///   velocity (`/dt`) and the acceleration (`/dt²`) only.
///
/// Recomputes the geometry of both meshes; a sequence should use
/// [`crate::PhysicsStepper`] or [`compute_transition_with_geometry`] to
/// compute each frame's geometry once.
pub fn compute_transition(
    prev: &TriMesh,
    cur: &TriMesh,
    p2p: &[u32],
    prev_displacement: Option<&[[f64; 3]]>,
    dt: f64,
) -> Result<TransitionFields, FieldsError> {
    let label = "prev → cur";
    check_dt(dt)?;
    check_map(p2p, prev.n_vertices(), cur.n_vertices(), label)?;
    let pg = FrameGeometry::new(prev);
    let cg = FrameGeometry::new(cur);
    transition_impl(&pg, cur, &cg, p2p, prev_displacement, dt, label)
}

/// [`compute_transition`] with the geometry of both frames already computed
/// (`prev_geometry = FrameGeometry::new(prev)`, `cur_geometry =
/// FrameGeometry::new(cur)`), so that a frame's geometry is computed once for
/// its two transitions. The map is checked against `prev_geometry`'s vertex
/// count; a `cur_geometry` whose vertex count is not `cur`'s is
/// [`FieldsError::GeometryMismatch`].
pub fn compute_transition_with_geometry(
    prev_geometry: &FrameGeometry,
    cur: &TriMesh,
    cur_geometry: &FrameGeometry,
    p2p: &[u32],
    prev_displacement: Option<&[[f64; 3]]>,
    dt: f64,
) -> Result<TransitionFields, FieldsError> {
    transition_labelled(
        prev_geometry,
        cur,
        cur_geometry,
        p2p,
        prev_displacement,
        dt,
        "prev → cur",
    )
}

pub(crate) fn transition_labelled(
    prev: &FrameGeometry,
    cur: &TriMesh,
    cur_geometry: &FrameGeometry,
    p2p: &[u32],
    prev_displacement: Option<&[[f64; 3]]>,
    dt: f64,
    label: &str,
) -> Result<TransitionFields, FieldsError> {
    check_dt(dt)?;
    check_map(p2p, prev.n_vertices(), cur.n_vertices(), label)?;
    if cur_geometry.n_vertices() != cur.n_vertices() {
        return Err(FieldsError::GeometryMismatch {
            transition: label.to_string(),
            got: cur_geometry.n_vertices(),
            expected: cur.n_vertices(),
        });
    }
    transition_impl(prev, cur, cur_geometry, p2p, prev_displacement, dt, label)
}

/// Number of per-vertex accumulators of the face (reference-area-weighted)
/// averages.
const N_FACE_ACC: usize = 10;

fn transition_impl(
    prev: &FrameGeometry,
    cur: &TriMesh,
    cg: &FrameGeometry,
    p2p: &[u32],
    prev_displacement: Option<&[[f64; 3]]>,
    dt: f64,
    label: &str,
) -> Result<TransitionFields, FieldsError> {
    let n = cur.n_vertices();
    let n_prev = prev.n_vertices();
    if let Some(pd) = prev_displacement
        && pd.len() != n_prev
    {
        return Err(FieldsError::DisplacementLength {
            transition: label.to_string(),
            got: pd.len(),
            expected: n_prev,
        });
    }
    let w = &prev.vertices;
    let v = cur.vertices();
    let src = |j: usize| p2p[j] as usize;

    // ---- kinematics (per vertex)
    let displacement: Vec<[f64; 3]> = (0..n).map(|j| sub(v[j], w[src(j)])).collect();
    let inv_dt = 1.0 / dt;
    let velocity: Vec<f64> = displacement.iter().map(|d| norm(*d) * inv_dt).collect();
    let acceleration: Vec<f64> = match prev_displacement {
        Some(pd) => (0..n)
            .map(|j| norm(sub(displacement[j], pd[src(j)])) * inv_dt * inv_dt)
            .collect(),
        None => vec![0.0; n],
    };
    let mut normal_flow = vec![f64::NAN; n];
    let mut tangential_flow = vec![f64::NAN; n];
    let mut normal_rotation = vec![f64::NAN; n];
    let mut curvature_change = vec![f64::NAN; n];
    for j in 0..n {
        let nj = cg.vertex_normals[j];
        let np = prev.vertex_normals[src(j)];
        let d = displacement[j];
        let has_n = dot(nj, nj) > 0.0;
        if has_n {
            let dn = dot(d, nj);
            normal_flow[j] = dn;
            tangential_flow[j] = norm(sub(d, scale(nj, dn)));
            if dot(np, np) > 0.0 {
                normal_rotation[j] = norm(cross(nj, np)).atan2(dot(nj, np));
            }
        }
        if cg.vertex_areas[j] > 0.0 && prev.vertex_areas[src(j)] > 0.0 {
            curvature_change[j] = cg.mean_curvature[j] - prev.mean_curvature[src(j)];
        }
    }

    // ---- edge strain over the unique edges of the current frame
    let faces = cur.faces();
    let mut keys: Vec<u64> = Vec::with_capacity(3 * faces.len());
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if a != b {
                keys.push((u64::from(a.min(b)) << 32) | u64::from(a.max(b)));
            }
        }
    }
    keys.sort_unstable();
    keys.dedup();
    let len_eps = EDGE_COLLAPSE_EPS * prev.bbox_diagonal;
    let mut strain_sum = vec![0.0; n];
    let mut strain_cnt = vec![0u32; n];
    let (mut abs_dl_sum, mut lref_sum) = (0.0, 0.0);
    let mut n_collapsed_edges = 0;
    for key in &keys {
        let (a, b) = ((key >> 32) as usize, (key & 0xffff_ffff) as usize);
        let (pa, pb) = (src(a), src(b));
        let lref = norm(sub(w[pa], w[pb]));
        if pa == pb || lref.is_nan() || lref <= len_eps {
            n_collapsed_edges += 1;
            continue;
        }
        let l = norm(sub(v[a], v[b]));
        let eps = (l - lref) / lref;
        strain_sum[a] += eps;
        strain_sum[b] += eps;
        strain_cnt[a] += 1;
        strain_cnt[b] += 1;
        abs_dl_sum += (l - lref).abs();
        lref_sum += lref;
    }
    let strain: Vec<f64> = strain_sum
        .iter()
        .zip(&strain_cnt)
        .map(|(&s, &c)| if c > 0 { s / f64::from(c) } else { f64::NAN })
        .collect();

    // ---- deformation gradient per face
    let m = faces.len();
    let mut collapsed = vec![false; m];
    let mut ref_area = vec![0.0; m];
    let mut face_l1 = vec![f64::NAN; m];
    let mut face_l2 = vec![f64::NAN; m];
    let mut acc = vec![[0.0; N_FACE_ACC]; n];
    let mut wsum = vec![0.0; n];
    let (mut a_ref_sum, mut energy_sum, mut abs_area_strain_sum, mut aniso_sum) =
        (0.0, 0.0, 0.0, 0.0);
    for (fi, f) in faces.iter().enumerate() {
        let [a, b, c] = [f[0] as usize, f[1] as usize, f[2] as usize];
        let (pa, pb, pc) = (src(a), src(b), src(c));
        let stretch = if pa == pb || pb == pc || pa == pc {
            None
        } else {
            triangle_stretch(&[w[pa], w[pb], w[pc]], &[v[a], v[b], v[c]])
        };
        let Some(t) = stretch else {
            collapsed[fi] = true;
            continue;
        };
        let ms = StretchMeasures::new(t.stretch_max, t.stretch_min);
        let ar = t.reference_area;
        ref_area[fi] = ar;
        face_l1[fi] = t.stretch_max;
        face_l2[fi] = t.stretch_min;
        let area_strain = ms.area_ratio - 1.0;
        a_ref_sum += ar;
        energy_sum += ar * ms.elastic_energy_density;
        abs_area_strain_sum += ar * area_strain.abs();
        aniso_sum += ar * ms.shear_anisotropy;
        let q = [
            area_strain,
            ms.stretch_max,
            ms.stretch_min,
            ms.principal_strain_max,
            ms.principal_strain_min,
            ms.shear_anisotropy,
            ms.max_shear_strain,
            ms.elastic_energy_density,
            ms.area_ratio,
            ms.dilatation_log,
        ];
        for &i in &[a, b, c] {
            wsum[i] += ar;
            for (s, x) in acc[i].iter_mut().zip(&q) {
                *s += ar * x;
            }
        }
    }
    let mut cols: Vec<Vec<f64>> = vec![vec![f64::NAN; n]; N_FACE_ACC];
    for i in 0..n {
        if wsum[i] > 0.0 {
            let inv = 1.0 / wsum[i];
            for (col, s) in cols.iter_mut().zip(&acc[i]) {
                col[i] = s * inv;
            }
        }
    }
    let mut cols = cols.into_iter();
    let mut next = || cols.next().unwrap_or_default();
    let area_strain = next();
    let stretch_max = next();
    let stretch_min = next();
    let principal_strain_max = next();
    let principal_strain_min = next();
    let shear_anisotropy = next();
    let max_shear_strain = next();
    let elastic_energy_density = next();
    let area_ratio = next();
    let dilatation_log = next();

    // ---- global metrics
    let va = &cg.vertex_areas;
    let weighted_mean = |x: &[f64], f: fn(f64) -> f64| {
        let (mut s, mut wt) = (0.0, 0.0);
        for (xi, ai) in x.iter().zip(va) {
            if !xi.is_nan() {
                s += ai * f(*xi);
                wt += ai;
            }
        }
        if wt > 0.0 { s / wt } else { f64::NAN }
    };
    let ratio = |num: f64, den: f64| if den != 0.0 { num / den } else { f64::NAN };
    let mut reached = vec![false; n_prev];
    for &p in p2p {
        reached[p as usize] = true;
    }
    let n_reached = reached.iter().filter(|r| **r).count();
    let n_collapsed_faces = collapsed.iter().filter(|c| **c).count();
    let metrics = GlobalMetrics {
        area_ratio: ratio(cg.area, prev.area),
        volume_ratio: ratio(cg.volume, prev.volume),
        mean_speed: weighted_mean(&velocity, |x| x),
        max_speed: velocity.iter().copied().fold(0.0, f64::max),
        total_elastic_energy: energy_sum,
        mean_elastic_energy_density: ratio(energy_sum, a_ref_sum),
        mean_abs_strain: ratio(abs_dl_sum, lref_sum),
        mean_abs_area_strain: ratio(abs_area_strain_sum, a_ref_sum),
        mean_shear_anisotropy: ratio(aniso_sum, a_ref_sum),
        mean_normal_flow: weighted_mean(&normal_flow, |x| x),
        mean_tangential_flow: weighted_mean(&tangential_flow, |x| x),
        mean_normal_rotation_deg: weighted_mean(&normal_rotation, f64::to_degrees),
        mean_abs_curvature_change: weighted_mean(&curvature_change, f64::abs),
        p2p_injectivity: n_reached as f64 / n_prev as f64,
        collapsed_faces_fraction: n_collapsed_faces as f64 / m as f64,
    };

    Ok(TransitionFields {
        fields: VertexFields {
            velocity,
            acceleration,
            strain,
            area_strain,
            normal_flow,
            tangential_flow,
            normal_rotation,
            curvature_change,
            stretch_max,
            stretch_min,
            principal_strain_max,
            principal_strain_min,
            shear_anisotropy,
            max_shear_strain,
            elastic_energy_density,
            area_ratio,
            dilatation_log,
        },
        displacement,
        faces: FaceDeformation {
            collapsed,
            reference_area: ref_area,
            stretch_max: face_l1,
            stretch_min: face_l2,
        },
        n_edges: keys.len(),
        n_collapsed_edges,
        metrics,
    })
}
