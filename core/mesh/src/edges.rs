//! Sort-based extraction of the unique undirected edges of a face list.
//!
//! Half-edge `h = 3f + k` of face `f = [v0, v1, v2]` goes from `v_k` to
//! `v_{(k+1) % 3}`. Half-edges are sorted by `(smaller vertex, larger
//! vertex)` with two stable counting sorts (by the larger vertex, then by the
//! smaller one): linear time, no comparisons. The edge list comes out sorted
//! lexicographically by `(i, j)`, `i < j`, and the half-edges of each edge are
//! contiguous (in increasing half-edge order).

/// Marker for a half-edge whose two ends are the same vertex (a degenerate
/// face such as `[a, a, b]`): it belongs to no edge.
pub(crate) const NO_EDGE: u32 = u32::MAX;

/// The unique undirected edges of a face list.
#[derive(Debug, Clone)]
pub(crate) struct EdgeIndex {
    /// Unique edges `[i, j]`, `i < j`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// Edge of every half-edge (`3 · n_faces` entries), [`NO_EDGE`] for self-loops.
    pub halfedge_edge: Vec<u32>,
    /// Number of half-edges on each edge (= incident face slots).
    pub edge_face_count: Vec<u32>,
    /// Half-edges grouped by edge: those of edge `e` are
    /// `sorted_halfedges[edge_ptr[e]..edge_ptr[e + 1]]`.
    pub sorted_halfedges: Vec<u32>,
    pub edge_ptr: Vec<u32>,
}

impl EdgeIndex {
    pub fn new(n_vertices: usize, faces: &[[u32; 3]]) -> Self {
        let n = n_vertices;
        let n_he = faces.len() * 3;
        let mut start_lo = vec![0u32; n + 1];
        let mut start_hi = vec![0u32; n + 1];
        for f in faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                if a != b {
                    start_lo[a.min(b) as usize + 1] += 1;
                    start_hi[a.max(b) as usize + 1] += 1;
                }
            }
        }
        for i in 0..n {
            start_lo[i + 1] += start_lo[i];
            start_hi[i + 1] += start_hi[i];
        }
        let total = start_lo[n] as usize;
        // Pass 1: (lo, h) bucketed by hi.
        let mut by_hi = vec![0u64; total];
        {
            let mut pos: Vec<u32> = start_hi[..n].to_vec();
            for (fi, f) in faces.iter().enumerate() {
                for k in 0..3 {
                    let (a, b) = (f[k], f[(k + 1) % 3]);
                    if a != b {
                        let hi = a.max(b) as usize;
                        by_hi[pos[hi] as usize] = (u64::from(a.min(b)) << 32) | (3 * fi + k) as u64;
                        pos[hi] += 1;
                    }
                }
            }
        }
        // Pass 2: (hi, h) bucketed by lo, stable: sorted by (lo, hi, h).
        let mut sorted = vec![0u64; total];
        {
            let mut pos: Vec<u32> = start_lo[..n].to_vec();
            for hi in 0..n {
                for &x in &by_hi[start_hi[hi] as usize..start_hi[hi + 1] as usize] {
                    let lo = (x >> 32) as usize;
                    sorted[pos[lo] as usize] = ((hi as u64) << 32) | (x & 0xffff_ffff);
                    pos[lo] += 1;
                }
            }
        }
        drop(by_hi);
        let mut halfedge_edge = vec![NO_EDGE; n_he];
        let mut edges: Vec<[u32; 2]> = Vec::with_capacity(total / 2 + 1);
        let mut edge_ptr: Vec<u32> = Vec::with_capacity(total / 2 + 2);
        let mut sorted_halfedges: Vec<u32> = Vec::with_capacity(total);
        for lo in 0..n {
            let mut prev = u32::MAX;
            for &x in &sorted[start_lo[lo] as usize..start_lo[lo + 1] as usize] {
                let hi = (x >> 32) as u32;
                let h = x as u32;
                if hi != prev {
                    edge_ptr.push(sorted_halfedges.len() as u32);
                    edges.push([lo as u32, hi]);
                    prev = hi;
                }
                halfedge_edge[h as usize] = (edges.len() - 1) as u32;
                sorted_halfedges.push(h);
            }
        }
        edge_ptr.push(sorted_halfedges.len() as u32);
        let edge_face_count = edge_ptr.windows(2).map(|w| w[1] - w[0]).collect();
        Self { edges, halfedge_edge, edge_face_count, sorted_halfedges, edge_ptr }
    }
}
