//! The discrete geometry of the moving surface (`DiscreteGeometryEngine`),
//! rebuilt after every move.
//!
//! [`Connectivity`] holds what depends only on the faces (unique edges, the
//! cotangent pattern of `dynmesh_mesh::CotanAssembly`, one-rings) and is
//! rebuilt only when the topology changes (refinement). [`Geometry`] holds
//! what depends on the positions: face and vertex areas, unit normals, the
//! cotangent stiffness `W` (the same operator as every other part of
//! dynmesh: negative semi-definite, `Δ = M⁻¹W`), mean and Gaussian
//! curvature, per-face gradient bases, edge lengths, quality, volume.
//!
//! Conventions: faces counter-clockwise seen from outside, normals outward,
//! `H = −(M⁻¹WX)·n/2` (`+1/R` on a sphere), `K_i` = angle defect / `A_i`
//! (so `Σ K_i A_i = 2πχ` to rounding), quality `q_f = 4√3 A_f / Σ|e|²`.

use std::f64::consts::PI;

use dynmesh_mesh::{CotanAssembly, CsrMatrix, Topology, TriMesh};

use crate::LabError;
use dynmesh_mesh::vec3::{add, cross, dot, norm, scale, sub};

/// What depends on the faces only.
#[derive(Debug, Clone)]
pub struct Connectivity {
    /// Faces, counter-clockwise from outside.
    pub faces: Vec<[u32; 3]>,
    /// Unique edges `(i, j)`, `i < j`.
    pub edges: Vec<[u32; 2]>,
    /// Edge of the side `(f[k], f[(k+1)%3])` of every face.
    pub face_edges: Vec<[u32; 3]>,
    /// Number of vertices.
    pub n_vertices: usize,
    assembly: CotanAssembly,
}

impl Connectivity {
    /// Analyses the faces of `mesh`.
    ///
    /// Errors: [`LabError::InvalidMesh`] when the surface is not closed and
    /// manifold (the model needs an enclosed volume and a normal field; run
    /// `prepare_mesh` on such input), or has unreferenced vertices.
    pub fn new(mesh: &TriMesh) -> Result<Self, LabError> {
        let topo = Topology::new(mesh);
        if topo.n_boundary_edges() > 0 || topo.n_nonmanifold_edges() > 0 {
            return Err(LabError::InvalidMesh(format!(
                "the surface must be closed and manifold: {} boundary and {} non-manifold edges (prepare the mesh first)",
                topo.n_boundary_edges(),
                topo.n_nonmanifold_edges()
            )));
        }
        if topo.n_referenced_vertices() != mesh.n_vertices() {
            return Err(LabError::InvalidMesh(format!(
                "{} of {} vertices belong to no face (prepare the mesh first)",
                mesh.n_vertices() - topo.n_referenced_vertices(),
                mesh.n_vertices()
            )));
        }
        let mut face_edges = Vec::with_capacity(mesh.n_faces());
        for f in 0..mesh.n_faces() {
            let mut fe = [0u32; 3];
            for (k, slot) in fe.iter_mut().enumerate() {
                let e = topo.halfedge_edge(f, k).ok_or_else(|| {
                    LabError::InvalidMesh(format!("face {f} has a degenerate side (a repeated vertex)"))
                })?;
                *slot = e as u32;
            }
            face_edges.push(fe);
        }
        // Make sure the side k of topology is (f[k], f[k+1]).
        let edges = topo.edges().to_vec();
        for (f, fe) in mesh.faces().iter().zip(&face_edges) {
            for k in 0..3 {
                let (a, b) = (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]));
                if edges[fe[k] as usize] != [a, b] {
                    return Err(LabError::Internal("topology half-edge convention changed".into()));
                }
            }
        }
        Ok(Self {
            faces: mesh.faces().to_vec(),
            edges,
            face_edges,
            n_vertices: mesh.n_vertices(),
            assembly: CotanAssembly::new(mesh),
        })
    }

    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }
}

/// What depends on the positions.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Face areas `A_f`.
    pub face_area: Vec<f64>,
    /// Unit face normals (outward).
    pub face_normal: Vec<[f64; 3]>,
    /// Gradients of the three hat functions on every face, `∇φ_k = n × e_k / 2A`.
    pub face_grad: Vec<[[f64; 3]; 3]>,
    /// Barycentric vertex areas `A_i` (the lumped mass).
    pub vertex_area: Vec<f64>,
    /// Unit vertex normals (area-weighted face normals).
    pub vertex_normal: Vec<[f64; 3]>,
    /// Cotangent stiffness `W` (negative semi-definite).
    pub w: CsrMatrix,
    /// Mean curvature `H_i`.
    pub mean_curvature: Vec<f64>,
    /// Gaussian curvature `K_i`.
    pub gaussian_curvature: Vec<f64>,
    /// Edge lengths (per unique edge).
    pub edge_length: Vec<f64>,
    /// Mean edge length.
    pub mean_edge: f64,
    /// Robust short edge: the 5th percentile of the edge lengths.
    pub short_edge: f64,
    /// Per-face quality `4√3 A / Σ|e|²`.
    pub quality: Vec<f64>,
    /// Total area.
    pub area: f64,
    /// Enclosed volume by the divergence theorem.
    pub volume: f64,
}

impl Geometry {
    /// Computes everything for positions `x` on `conn`.
    pub fn new(conn: &Connectivity, x: &[[f64; 3]]) -> Result<Self, LabError> {
        Self::build(conn, x, true)
    }

    /// The geometry of an intermediate state (the moved surface before the
    /// ALE pass): everything but the interior angles, so
    /// `gaussian_curvature` and `quality` are empty and `volume` and
    /// `short_edge` are NaN.
    pub(crate) fn intermediate(conn: &Connectivity, x: &[[f64; 3]]) -> Result<Self, LabError> {
        Self::build(conn, x, false)
    }

    fn build(conn: &Connectivity, x: &[[f64; 3]], complete: bool) -> Result<Self, LabError> {
        let n = conn.n_vertices;
        if x.len() != n {
            return Err(LabError::Internal(format!("{} positions for {} vertices", x.len(), n)));
        }
        // The face loop and the stiffness/edge part are independent: they
        // run side by side on two threads.
        let (faces, edges) = rayon::join(|| face_pass(conn, x, complete), || edge_pass(conn, x, complete));
        let FacePass { face_area, face_normal, face_grad, quality, vertex_area, nacc, angle_sum, volume } = faces;
        let EdgePass { w, wx, edge_length, mean_edge, short_edge } = edges?;
        let vertex_normal: Vec<[f64; 3]> = nacc
            .iter()
            .map(|v| {
                let l = norm(*v);
                if l > 0.0 { scale(*v, 1.0 / l) } else { [0.0; 3] }
            })
            .collect();
        let mut mean_curvature = vec![0.0; n];
        let mut gaussian_curvature = vec![0.0; if complete { n } else { 0 }];
        for i in 0..n {
            if vertex_area[i] > 0.0 {
                mean_curvature[i] = -0.5 * dot(wx[i], vertex_normal[i]) / vertex_area[i];
                if complete {
                    gaussian_curvature[i] = (2.0 * PI - angle_sum[i]) / vertex_area[i];
                }
            }
        }
        let area = face_area.iter().sum();
        Ok(Self {
            face_area,
            face_normal,
            face_grad,
            vertex_area,
            vertex_normal,
            w,
            mean_curvature,
            gaussian_curvature,
            edge_length,
            mean_edge,
            short_edge,
            quality,
            area,
            volume,
        })
    }

    /// Laplace–Beltrami `Δf = M⁻¹ W f` of a vertex field.
    pub fn laplacian(&self, f: &[f64]) -> Vec<f64> {
        let wf = self.w.mul_vec(f);
        wf.iter().zip(&self.vertex_area).map(|(&v, &a)| if a > 0.0 { v / a } else { 0.0 }).collect()
    }

    /// Tangential gradient of a vertex field: the area-weighted mean of the
    /// constant face gradients, projected on the vertex tangent plane.
    pub fn gradient(&self, conn: &Connectivity, f: &[f64]) -> Vec<[f64; 3]> {
        let n = conn.n_vertices;
        let mut acc = vec![[0.0; 3]; n];
        for ((face, g), &a) in conn.faces.iter().zip(&self.face_grad).zip(&self.face_area) {
            let mut gf = [0.0; 3];
            for k in 0..3 {
                gf = add(gf, scale(g[k], f[face[k] as usize]));
            }
            let gf = scale(gf, a);
            for &i in face {
                acc[i as usize] = add(acc[i as usize], gf);
            }
        }
        for i in 0..n {
            let wsum = 3.0 * self.vertex_area[i];
            if wsum > 0.0 {
                let g = scale(acc[i], 1.0 / wsum);
                let nn = self.vertex_normal[i];
                acc[i] = sub(g, scale(nn, dot(g, nn)));
            } else {
                acc[i] = [0.0; 3];
            }
        }
        acc
    }

    /// Area-weighted mean and standard deviation of a vertex field.
    pub fn weighted_mean_std(&self, f: &[f64]) -> (f64, f64) {
        let total: f64 = self.vertex_area.iter().sum();
        if total <= 0.0 {
            return (f64::NAN, f64::NAN);
        }
        let mean = f.iter().zip(&self.vertex_area).map(|(v, a)| v * a).sum::<f64>() / total;
        let var = f.iter().zip(&self.vertex_area).map(|(v, a)| (v - mean).powi(2) * a).sum::<f64>() / total;
        (mean, var.max(0.0).sqrt())
    }

    /// `∫ f dA = Σ f_i A_i`.
    pub fn integral(&self, f: &[f64]) -> f64 {
        f.iter().zip(&self.vertex_area).map(|(v, a)| v * a).sum()
    }
}

/// Per-face quantities and their sums on the vertices.
struct FacePass {
    face_area: Vec<f64>,
    face_normal: Vec<[f64; 3]>,
    face_grad: Vec<[[f64; 3]; 3]>,
    quality: Vec<f64>,
    vertex_area: Vec<f64>,
    /// Sums of the area-weighted face normals.
    nacc: Vec<[f64; 3]>,
    /// Sums of the interior angles.
    angle_sum: Vec<f64>,
    volume: f64,
}

/// A sum of angles in `[0, π]` kept as a complex product and a count of
/// turns: `Σθ = arg(re + i·im) + 2π·turns`.
#[derive(Debug, Clone, Copy)]
struct Turn {
    re: f64,
    im: f64,
    turns: u32,
}

impl Default for Turn {
    fn default() -> Self {
        Self { re: 1.0, im: 0.0, turns: 0 }
    }
}

impl Turn {
    /// Adds the angle `θ = atan2(sin, cos)` of `(cos, sin)` (`sin ≥ 0`, any
    /// length; a zero vector adds 0), scaled to a length in `[1/√2, 1]`.
    #[inline(always)]
    fn add(&mut self, cos: f64, sin: f64) {
        let l = cos.abs() + sin;
        if !(l > 0.0) {
            return;
        }
        let inv = 1.0 / l;
        let (c, s) = (cos * inv, sin * inv);
        let (re, im) = (self.re * c - self.im * s, self.re * s + self.im * c);
        // From the upper half-plane (argument in [0, π]) an angle of at
        // most π reaches the lower one, or 2π itself, only by passing π.
        if self.im >= 0.0 && (im < 0.0 || (im == 0.0 && self.re < 0.0 && re > 0.0)) {
            self.turns += 1;
        }
        self.re = re;
        self.im = im;
    }

    fn angle(&self) -> f64 {
        let a = self.im.atan2(self.re);
        // After a turn the argument is in (−π, 0); without one it is in [0, π].
        a + 2.0 * PI * self.turns as f64
    }
}

/// Without `angles`: no quality, angle sums or volume (empty, NaN).
fn face_pass(conn: &Connectivity, x: &[[f64; 3]], angles: bool) -> FacePass {
    let n = conn.n_vertices;
    let nf = conn.faces.len();
    let mut face_area = Vec::with_capacity(nf);
    let mut face_normal = Vec::with_capacity(nf);
    let mut face_grad = Vec::with_capacity(nf);
    let mut quality = Vec::with_capacity(if angles { nf } else { 0 });
    let mut vertex_area = vec![0.0; n];
    let mut nacc = vec![[0.0; 3]; n];
    // The corner angles at a vertex, summed as the argument of the product
    // of `(cos θ + i sin θ)·r` (`r > 0`), with the turns past π counted:
    // one `atan2` per vertex instead of one per corner.
    let mut turn = vec![Turn::default(); if angles { n } else { 0 }];
    let mut volume = 0.0;
    let o = x.first().copied().unwrap_or([0.0; 3]);
    for f in &conn.faces {
        let p = [x[f[0] as usize], x[f[1] as usize], x[f[2] as usize]];
        let e = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])]; // e_k opposite corner k
        let nn = cross(e[2], sub(p[2], p[0]));
        let dbl = norm(nn);
        let a = 0.5 * dbl;
        let unit = if dbl > 0.0 { scale(nn, 1.0 / dbl) } else { [0.0; 3] };
        let mut g = [[0.0; 3]; 3];
        if dbl > 0.0 {
            for k in 0..3 {
                g[k] = scale(cross(unit, e[k]), 1.0 / dbl);
            }
        }
        for &i in f {
            vertex_area[i as usize] += a / 3.0;
            nacc[i as usize] = add(nacc[i as usize], nn);
        }
        if angles {
            let l2: f64 = e.iter().map(|v| dot(*v, *v)).sum();
            quality.push(if l2 > 0.0 { (4.0 * 3f64.sqrt() * a / l2).clamp(0.0, 1.0) } else { 0.0 });
            // Interior angles: at corner k between the sides to k+1 and k+2,
            // `θ = arg(u·v + i|u × v|)` with `|u × v| = 2A` at every corner.
            for k in 0..3 {
                turn[f[k] as usize].add(-dot(e[(k + 1) % 3], e[(k + 2) % 3]), dbl);
            }
            volume += dot(sub(p[0], o), cross(sub(p[1], o), sub(p[2], o)));
        }
        face_area.push(a);
        face_normal.push(unit);
        face_grad.push(g);
    }
    let volume = if angles { volume / 6.0 } else { f64::NAN };
    let angle_sum = turn.iter().map(Turn::angle).collect();
    FacePass { face_area, face_normal, face_grad, quality, vertex_area, nacc, angle_sum, volume }
}

/// The stiffness, `W x`, and the edge lengths with their statistics.
struct EdgePass {
    w: CsrMatrix,
    wx: Vec<[f64; 3]>,
    edge_length: Vec<f64>,
    mean_edge: f64,
    short_edge: f64,
}

/// Without `statistics`: `short_edge` is NaN.
/// The stiffness and `W x`, and the edge lengths, side by side.
fn edge_pass(conn: &Connectivity, x: &[[f64; 3]], statistics: bool) -> Result<EdgePass, LabError> {
    let (w, (edge_length, mean_edge, short_edge)) = rayon::join(
        || {
            conn.assembly
                .stiffness(x)
                .map(|w| {
                    let wx = w.mul_vec3(x);
                    (w, wx)
                })
                .ok_or_else(|| LabError::Internal("stiffness assembly size mismatch".into()))
        },
        || {
            let edge_length: Vec<f64> =
                conn.edges.iter().map(|&[a, b]| norm(sub(x[a as usize], x[b as usize]))).collect();
            let mean_edge = edge_length.iter().sum::<f64>() / edge_length.len().max(1) as f64;
            let short_edge = if statistics { percentile(&edge_length, 0.05) } else { f64::NAN };
            (edge_length, mean_edge, short_edge)
        },
    );
    let (w, wx) = w?;
    Ok(EdgePass { w, wx, edge_length, mean_edge, short_edge })
}

/// The `q`-quantile (0..1) of `values` by selection (NaN-free input).
pub fn percentile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    let (_, x, _) = v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *x
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::operators;
    use dynmesh_mesh::shapes::icosphere;

    #[test]
    fn matches_the_shared_operators_and_gauss_bonnet() {
        let m = icosphere(3, 1.7);
        let conn = Connectivity::new(&m).unwrap();
        let g = Geometry::new(&conn, m.vertices()).unwrap();
        let h = operators::mean_curvature(&m);
        let k = operators::gaussian_curvature(&m);
        let a = operators::vertex_areas(&m);
        for i in 0..m.n_vertices() {
            assert!((g.mean_curvature[i] - h[i]).abs() < 1e-12);
            assert!((g.gaussian_curvature[i] - k[i]).abs() < 1e-9);
            assert!((g.vertex_area[i] - a[i]).abs() < 1e-14);
        }
        let gb: f64 = g.gaussian_curvature.iter().zip(&g.vertex_area).map(|(k, a)| k * a).sum();
        assert!((gb - 4.0 * PI).abs() < 1e-10, "{gb}");
        assert!((g.volume - operators::signed_volume(&m)).abs() < 1e-12);
        let (hm, _) = g.weighted_mean_std(&g.mean_curvature);
        assert!((hm - 1.0 / 1.7).abs() < 0.01, "{hm}");
    }

    #[test]
    fn angle_sums_by_complex_products_match_the_direct_sums_past_every_turn() {
        // Pseudo-random corners in [0, π], sums from 0 to beyond 4π, with
        // arbitrary lengths, a zero vector (adds 0) and exact 0 and π.
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for count in [1usize, 2, 5, 6, 7, 9, 14] {
            for _ in 0..200 {
                let mut t = Turn::default();
                let mut direct = 0.0;
                for _ in 0..count {
                    let theta = PI * next();
                    let r = 1e-3 + 10.0 * next();
                    t.add(r * theta.cos(), r * theta.sin());
                    direct += theta;
                }
                assert!((t.angle() - direct).abs() < 1e-13, "{count} corners: {} vs {direct}", t.angle());
            }
        }
        let mut t = Turn::default();
        t.add(0.0, 0.0);
        t.add(-2.0, 0.0);
        t.add(3.0, 0.0);
        t.add(-1.0, 0.0);
        assert!((t.angle() - 2.0 * PI).abs() < 1e-15, "{}", t.angle());
    }

    #[test]
    fn the_intermediate_geometry_is_the_full_one_without_the_angles() {
        let m = icosphere(3, 1.0);
        let x: Vec<[f64; 3]> = m.vertices().iter().map(|p| [p[0], 0.8 * p[1], 1.3 * p[2]]).collect();
        let conn = Connectivity::new(&m).unwrap();
        let full = Geometry::new(&conn, &x).unwrap();
        let part = Geometry::intermediate(&conn, &x).unwrap();
        assert_eq!(part.vertex_area, full.vertex_area);
        assert_eq!(part.vertex_normal, full.vertex_normal);
        assert_eq!(part.mean_curvature, full.mean_curvature);
        assert_eq!(part.face_grad, full.face_grad);
        assert_eq!(part.edge_length, full.edge_length);
        assert_eq!(part.w.values(), full.w.values());
        assert!(part.gaussian_curvature.is_empty() && part.quality.is_empty());
        assert!(part.volume.is_nan() && part.short_edge.is_nan());
    }

    #[test]
    fn gradient_of_a_linear_field_is_its_tangential_part() {
        let m = icosphere(4, 1.0);
        let conn = Connectivity::new(&m).unwrap();
        let g = Geometry::new(&conn, m.vertices()).unwrap();
        let f: Vec<f64> = m.vertices().iter().map(|p| p[2]).collect();
        let gr = g.gradient(&conn, &f);
        let mut worst = 0.0f64;
        for (p, gv) in m.vertices().iter().zip(&gr) {
            // ∇_S z = e_z − (e_z·n) n with n = p on the unit sphere.
            let expect = sub([0.0, 0.0, 1.0], scale(*p, p[2]));
            worst = worst.max(norm(sub(*gv, expect)));
        }
        assert!(worst < 0.02, "{worst}");
    }

    #[test]
    fn open_surfaces_are_refused_with_a_reason() {
        let m = dynmesh_mesh::shapes::planar_grid(4, 4, 1.0);
        let e = Connectivity::new(&m).unwrap_err();
        assert!(e.to_string().contains("boundary"), "{e}");
    }
}
