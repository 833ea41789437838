//! Combinatorial structure of a mesh as stored: edges, boundary, manifoldness,
//! connected components, Euler characteristic and genus.
//!
//! Nothing is welded or deduplicated: two triangles with the same three
//! indices are two faces, and two vertices at the same position are two
//! vertices. An "edge" is an unordered pair of distinct vertex indices that
//! appear consecutively in at least one face; half-edges of degenerate faces
//! whose two ends are the same index (e.g. `[a, a, b]`) belong to no edge.

use crate::edges::{EdgeIndex, NO_EDGE};
use crate::trimesh::TriMesh;

/// Topology of a [`TriMesh`], computed once by [`Topology::new`].
///
/// Counting conventions:
/// - `V` ([`Topology::n_referenced_vertices`]) counts the vertices used by at
///   least one face; unreferenced (isolated) vertices are ignored everywhere.
/// - `E` ([`Topology::n_edges`]) counts unique undirected edges.
/// - `F` counts every face, repeated faces as often as they appear.
/// - χ = V − E + F ([`Topology::euler_number`]); for a mesh without
///   unreferenced vertices this is exactly the spec's `V − E + F`.
#[derive(Debug, Clone)]
pub struct Topology {
    n_vertices: usize,
    n_faces: usize,
    edges: EdgeIndex,
    /// Vertex → incident faces, CSR (a face appears once per corner at the vertex).
    vf_ptr: Vec<usize>,
    vf_idx: Vec<u32>,
    /// Edge → incident faces, CSR (one entry per half-edge on the edge).
    ef_ptr: Vec<usize>,
    ef_idx: Vec<u32>,
    referenced: Vec<bool>,
    n_referenced: usize,
    nonmanifold_vertex: Vec<bool>,
    n_boundary_edges: usize,
    n_nonmanifold_edges: usize,
    n_components: usize,
    /// Component id of every vertex (`u32::MAX` for unreferenced vertices).
    component: Vec<u32>,
}

/// Disjoint-set root of `x` in the parent array `parent` (path halving).
pub fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = parent[x as usize];
    }
    x
}

/// Merges the sets of `a` and `b`; the smaller root becomes the root, so
/// the roots do not depend on the order of the merges.
pub fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        // Attach the larger root under the smaller one: deterministic roots.
        if ra < rb {
            parent[rb as usize] = ra;
        } else {
            parent[ra as usize] = rb;
        }
    }
}

impl Topology {
    /// Analyses the connectivity of `mesh` (positions are not used).
    ///
    /// Runs in `O(F)` time (counting sort of the half-edges by their smaller
    /// vertex, union-find for fans and components).
    pub fn new(mesh: &TriMesh) -> Self {
        Self::from_faces(mesh.n_vertices(), mesh.faces())
    }

    /// Same as [`Topology::new`] from raw arrays; face indices must be `< n_vertices`.
    pub(crate) fn from_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Self {
        let n_faces = faces.len();
        let edges = EdgeIndex::new(n_vertices, faces);
        let n_edges = edges.edges.len();

        // Vertex → face adjacency.
        let mut vf_ptr = vec![0usize; n_vertices + 1];
        for f in faces {
            for &v in f {
                vf_ptr[v as usize + 1] += 1;
            }
        }
        for i in 0..n_vertices {
            vf_ptr[i + 1] += vf_ptr[i];
        }
        let mut fill = vf_ptr.clone();
        let mut vf_idx = vec![0u32; 3 * n_faces];
        for (fi, f) in faces.iter().enumerate() {
            for &v in f {
                vf_idx[fill[v as usize]] = fi as u32;
                fill[v as usize] += 1;
            }
        }
        let referenced: Vec<bool> = (0..n_vertices).map(|v| vf_ptr[v + 1] > vf_ptr[v]).collect();
        let n_referenced = referenced.iter().filter(|&&r| r).count();

        // Edge → face adjacency: the half-edges are already grouped by edge.
        let ef_ptr: Vec<usize> = edges.edge_ptr.iter().map(|&p| p as usize).collect();
        let ef_idx: Vec<u32> = edges.sorted_halfedges.iter().map(|&h| h / 3).collect();

        let n_boundary_edges = edges.edge_face_count.iter().filter(|&&c| c == 1).count();
        let n_nonmanifold_edges = edges.edge_face_count.iter().filter(|&&c| c > 2).count();

        // Fans: union-find over corners (corner 3f+k sits at faces[f][k]).
        // For every edge with exactly two half-edges, the corners of the two
        // faces at each end of the edge are joined.
        let mut corner_parent: Vec<u32> = (0..3 * n_faces as u32).collect();
        let mut nonmanifold_vertex = vec![false; n_vertices];
        for e in 0..n_edges {
            let count = edges.edge_face_count[e];
            if count > 2 {
                let [a, b] = edges.edges[e];
                nonmanifold_vertex[a as usize] = true;
                nonmanifold_vertex[b as usize] = true;
                continue;
            }
            if count != 2 {
                continue;
            }
            let p = edges.edge_ptr[e] as usize;
            let h0 = edges.sorted_halfedges[p] as usize;
            let h1 = edges.sorted_halfedges[p + 1] as usize;
            let (f0, k0) = (h0 / 3, h0 % 3);
            let (f1, k1) = (h1 / 3, h1 % 3);
            // Corners at the two ends of each half-edge: (f,k) and (f,k+1).
            let c0a = 3 * f0 + k0;
            let c0b = 3 * f0 + (k0 + 1) % 3;
            let c1a = 3 * f1 + k1;
            let c1b = 3 * f1 + (k1 + 1) % 3;
            // Match corners by vertex (the half-edges may run either way).
            let (m_a, m_b) = if faces[f1][k1] == faces[f0][k0] { (c1a, c1b) } else { (c1b, c1a) };
            union(&mut corner_parent, c0a as u32, m_a as u32);
            union(&mut corner_parent, c0b as u32, m_b as u32);
        }
        let mut fans = vec![0u32; n_vertices];
        for c in 0..3 * n_faces {
            if find(&mut corner_parent, c as u32) == c as u32 {
                let v = faces[c / 3][c % 3] as usize;
                fans[v] += 1;
            }
        }
        for v in 0..n_vertices {
            if fans[v] > 1 {
                nonmanifold_vertex[v] = true;
            }
        }

        // Components of referenced vertices linked by edges.
        let mut parent: Vec<u32> = (0..n_vertices as u32).collect();
        for &[a, b] in &edges.edges {
            union(&mut parent, a, b);
        }
        let mut component = vec![u32::MAX; n_vertices];
        let mut root_id = vec![u32::MAX; n_vertices];
        let mut n_components = 0usize;
        for v in 0..n_vertices {
            if !referenced[v] {
                continue;
            }
            let r = find(&mut parent, v as u32) as usize;
            if root_id[r] == u32::MAX {
                root_id[r] = n_components as u32;
                n_components += 1;
            }
            component[v] = root_id[r];
        }

        Self {
            n_vertices,
            n_faces,
            edges,
            vf_ptr,
            vf_idx,
            ef_ptr,
            ef_idx,
            referenced,
            n_referenced,
            nonmanifold_vertex,
            n_boundary_edges,
            n_nonmanifold_edges,
            n_components,
            component,
        }
    }

    /// Number of vertices of the mesh, referenced or not.
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }
    /// Number of faces, repeats included.
    pub fn n_faces(&self) -> usize {
        self.n_faces
    }
    /// Number of vertices used by at least one face (the `V` of χ).
    pub fn n_referenced_vertices(&self) -> usize {
        self.n_referenced
    }
    /// Whether vertex `v` is used by at least one face.
    pub fn is_referenced(&self, v: usize) -> bool {
        self.referenced.get(v).copied().unwrap_or(false)
    }
    /// Unique undirected edges `[i, j]` with `i < j`, sorted lexicographically.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges.edges
    }
    /// Number of unique undirected edges (the `E` of χ).
    pub fn n_edges(&self) -> usize {
        self.edges.edges.len()
    }
    /// For every edge of [`Topology::edges`], the number of incident faces
    /// (repeated faces count each time).
    pub fn edge_face_counts(&self) -> &[u32] {
        &self.edges.edge_face_count
    }
    /// Edge index of half-edge `3f + k` (from `faces[f][k]` to
    /// `faces[f][(k+1) % 3]`); `None` for a degenerate half-edge `a → a`.
    pub fn halfedge_edge(&self, face: usize, k: usize) -> Option<usize> {
        let e = *self.edges.halfedge_edge.get(3 * face + k)?;
        (e != NO_EDGE).then_some(e as usize)
    }
    /// Faces incident to edge `e` (one entry per half-edge: a face listed twice
    /// uses the edge twice).
    pub fn edge_faces(&self, e: usize) -> &[u32] {
        &self.ef_idx[self.ef_ptr[e]..self.ef_ptr[e + 1]]
    }
    /// Faces incident to vertex `v` (a degenerate face with `v` at two corners
    /// is listed twice).
    pub fn vertex_faces(&self, v: usize) -> &[u32] {
        &self.vf_idx[self.vf_ptr[v]..self.vf_ptr[v + 1]]
    }
    /// The vertex → face adjacency as CSR arrays `(ptr, faces)`, `ptr` having
    /// `n_vertices + 1` entries.
    pub fn vertex_face_csr(&self) -> (&[usize], &[u32]) {
        (&self.vf_ptr, &self.vf_idx)
    }
    /// Face adjacency through edges as CSR `(ptr, faces)`: for each face, the
    /// other faces sharing one of its edges (sorted, without duplicates; on a
    /// non-manifold edge every other incident face is a neighbour).
    pub fn face_adjacency(&self) -> (Vec<usize>, Vec<u32>) {
        let mut ptr = vec![0usize; self.n_faces + 1];
        let mut idx: Vec<u32> = Vec::with_capacity(3 * self.n_faces);
        let mut scratch: Vec<u32> = Vec::new();
        for f in 0..self.n_faces {
            scratch.clear();
            for k in 0..3 {
                if let Some(e) = self.halfedge_edge(f, k) {
                    scratch.extend(self.edge_faces(e).iter().copied().filter(|&g| g as usize != f));
                }
            }
            scratch.sort_unstable();
            scratch.dedup();
            idx.extend_from_slice(&scratch);
            ptr[f + 1] = idx.len();
        }
        (ptr, idx)
    }
    /// Number of edges with exactly one incident face.
    pub fn n_boundary_edges(&self) -> usize {
        self.n_boundary_edges
    }
    /// Number of edges with more than two incident faces.
    pub fn n_nonmanifold_edges(&self) -> usize {
        self.n_nonmanifold_edges
    }
    /// Indices of the non-manifold vertices, increasing.
    ///
    /// A referenced vertex is manifold iff it touches no non-manifold edge
    /// (one in more than two faces) and its incident faces form a single fan:
    /// they are connected when linked through the edges at the vertex that lie
    /// in exactly two faces. A pinched vertex (two cones sharing a tip) or a
    /// vertex where two open sheets touch is non-manifold. Boundary vertices
    /// with one fan are manifold.
    pub fn nonmanifold_vertices(&self) -> Vec<usize> {
        (0..self.n_vertices).filter(|&v| self.nonmanifold_vertex[v]).collect()
    }
    /// Number of non-manifold vertices.
    pub fn n_nonmanifold_vertices(&self) -> usize {
        self.nonmanifold_vertex.iter().filter(|&&b| b).count()
    }
    /// Number of connected components of the referenced vertices, two vertices
    /// being linked when they share an edge. Parts that touch only at a vertex
    /// (a pinch) are therefore ONE component; parts that merely sit at the same
    /// position without sharing an index are separate.
    pub fn n_components(&self) -> usize {
        self.n_components
    }
    /// Component id (`0..n_components`, numbered by smallest vertex) of every
    /// vertex; `None` for unreferenced vertices.
    pub fn vertex_component(&self, v: usize) -> Option<usize> {
        let c = *self.component.get(v)?;
        (c != u32::MAX).then_some(c as usize)
    }
    /// Euler characteristic χ = V − E + F (see the struct doc for what is counted).
    pub fn euler_number(&self) -> i64 {
        self.n_referenced as i64 - self.n_edges() as i64 + self.n_faces as i64
    }
    /// No boundary edge (every edge in at least two faces).
    pub fn is_closed(&self) -> bool {
        self.n_boundary_edges == 0
    }
    /// Every edge in one or two faces and every vertex a single fan
    /// (a manifold, possibly with boundary).
    pub fn is_manifold(&self) -> bool {
        self.n_nonmanifold_edges == 0 && !self.nonmanifold_vertex.iter().any(|&b| b)
    }
    /// Closed and manifold: every edge in exactly two faces and no
    /// non-manifold vertex. This is the spec's `is_watertight`.
    pub fn is_watertight(&self) -> bool {
        self.is_closed() && self.is_manifold()
    }
    /// Genus `(2·n_components − χ) / 2` when the mesh is watertight, NaN otherwise.
    pub fn genus(&self) -> f64 {
        if self.is_watertight() {
            (2.0 * self.n_components as f64 - self.euler_number() as f64) / 2.0
        } else {
            f64::NAN
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    fn concat(a: &TriMesh, b: &TriMesh) -> TriMesh {
        shapes::concat(&[a.clone(), b.clone()])
    }

    #[test]
    fn icosphere_is_a_sphere() {
        for s in 0..4 {
            let m = shapes::icosphere(s, 1.0);
            let t = Topology::new(&m);
            assert_eq!(t.euler_number(), 2);
            assert_eq!(t.genus(), 0.0);
            assert!(t.is_watertight());
            assert_eq!(t.n_components(), 1);
            assert_eq!(t.n_edges(), 3 * m.n_faces() / 2);
            assert!(t.edges().windows(2).all(|w| w[0] < w[1]));
            assert!(t.edges().iter().all(|e| e[0] < e[1]));
        }
    }

    #[test]
    fn torus_genus_one() {
        let t = Topology::new(&shapes::torus(2.0, 0.5, 24, 12));
        assert_eq!(t.euler_number(), 0);
        assert_eq!(t.genus(), 1.0);
        assert!(t.is_watertight());
    }

    #[test]
    fn open_cylinder_has_boundary() {
        let (nu, nv) = (16, 5);
        let t = Topology::new(&shapes::open_cylinder(1.0, 2.0, nu, nv));
        assert_eq!(t.n_boundary_edges(), 2 * nu);
        assert!(!t.is_watertight());
        assert!(t.is_manifold());
        assert!(t.genus().is_nan());
        assert_eq!(t.euler_number(), 0);
        assert!(t.nonmanifold_vertices().is_empty());
    }

    #[test]
    fn two_disjoint_spheres() {
        let a = shapes::icosphere(2, 1.0);
        let b = shapes::translate(&a, [5.0, 0.0, 0.0]);
        let t = Topology::new(&concat(&a, &b));
        assert_eq!(t.n_components(), 2);
        assert_eq!(t.euler_number(), 4);
        assert_eq!(t.genus(), 0.0);
        assert!(t.is_watertight());
    }

    #[test]
    fn touching_cubes_not_welded() {
        let a = shapes::unit_cube();
        let b = shapes::translate(&a, [1.0, 0.0, 0.0]);
        let m = concat(&a, &b);
        assert_eq!((m.n_vertices(), m.n_faces()), (16, 24));
        let t = Topology::new(&m);
        assert!(t.is_watertight());
        assert_eq!(t.n_components(), 2);
        assert_eq!(t.genus(), 0.0);
    }

    #[test]
    fn repeated_face_breaks_watertightness() {
        let m = shapes::unit_cube();
        let (v, mut f) = m.into_parts();
        f.push(f[0]);
        let t = Topology::new(&TriMesh::new(v, f).unwrap());
        assert!(t.edge_face_counts().contains(&3));
        assert_eq!(t.n_nonmanifold_edges(), 3);
        assert!(!t.is_watertight());
        assert!(t.is_closed());
        assert!(t.genus().is_nan());
        assert_eq!(t.n_nonmanifold_vertices(), 3);
    }

    #[test]
    fn pinched_vertex() {
        // Two tetrahedra sharing vertex 0.
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
        ];
        let f = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 5, 4], [0, 4, 6], [0, 6, 5], [4, 5, 6]];
        let t = Topology::new(&TriMesh::new(v, f).unwrap());
        assert_eq!(t.nonmanifold_vertices(), vec![0]);
        assert_eq!(t.n_components(), 1);
        assert!(t.is_closed());
        assert_eq!(t.n_nonmanifold_edges(), 0);
        assert!(!t.is_watertight());
        assert!(t.genus().is_nan());
        assert_eq!(t.euler_number(), 3);
    }

    #[test]
    fn bowtie_of_open_triangles_and_isolated_vertices() {
        // Two triangles sharing only vertex 0, plus an unreferenced vertex 5.
        let v = vec![[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, -1.0, 0.0], [9.0; 3]];
        let t = Topology::new(&TriMesh::new(v, vec![[0, 1, 2], [0, 3, 4]]).unwrap());
        assert_eq!(t.nonmanifold_vertices(), vec![0]);
        assert_eq!(t.n_referenced_vertices(), 5);
        assert_eq!(t.euler_number(), 5 - 6 + 2);
        assert_eq!(t.n_components(), 1);
        assert_eq!(t.vertex_component(5), None);
        assert_eq!(t.n_boundary_edges(), 6);
        let (p, a) = t.face_adjacency();
        assert_eq!(p, vec![0, 0, 0]);
        assert!(a.is_empty());
    }

    #[test]
    fn degenerate_faces_do_not_panic() {
        let v = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let t = Topology::new(&TriMesh::new(v, vec![[0, 0, 1], [1, 1, 1], [0, 1, 2]]).unwrap());
        assert_eq!(t.n_edges(), 3);
        assert_eq!(t.halfedge_edge(1, 0), None);
        assert_eq!(t.n_components(), 1);
    }

    #[test]
    fn face_adjacency_of_cube() {
        let t = Topology::new(&shapes::unit_cube());
        let (p, a) = t.face_adjacency();
        for f in 0..12 {
            assert_eq!(p[f + 1] - p[f], 3);
            assert!(!a[p[f]..p[f + 1]].contains(&(f as u32)));
        }
    }
}
