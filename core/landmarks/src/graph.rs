//! The edge graph of a mesh (CSR, Euclidean edge lengths) and Dijkstra on
//! it: the same metric as `dynmesh_reeb::dijkstra_distance` (shortest edge
//! path, `+∞` where unreachable), built once per mesh and with an early stop
//! once a given set of vertices is settled.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use dynmesh_mesh::TriMesh;

pub struct EdgeGraph {
    offsets: Vec<usize>,
    neighbors: Vec<u32>,
    lengths: Vec<f64>,
    /// Vertex is used by at least one face.
    pub(crate) referenced: Vec<bool>,
}

impl EdgeGraph {
    /// The graph of `mesh`'s edges (each undirected edge once per endpoint).
    pub fn new(mesh: &TriMesh) -> Self {
        let n = mesh.n_vertices();
        let faces = mesh.faces();
        let p = mesh.vertices();
        let mut referenced = vec![false; n];
        let mut deg = vec![0usize; n + 1];
        for f in faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                referenced[a as usize] = true;
                if a != b {
                    deg[a as usize + 1] += 1;
                    deg[b as usize + 1] += 1;
                }
            }
        }
        for i in 0..n {
            deg[i + 1] += deg[i];
        }
        let mut fill = deg.clone();
        let mut raw = vec![0u32; deg[n]];
        for f in faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                if a != b {
                    raw[fill[a as usize]] = b;
                    fill[a as usize] += 1;
                    raw[fill[b as usize]] = a;
                    fill[b as usize] += 1;
                }
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut neighbors = Vec::with_capacity(raw.len() / 2 + 1);
        let mut lengths = Vec::with_capacity(raw.len() / 2 + 1);
        offsets.push(0);
        for v in 0..n {
            let s = &mut raw[deg[v]..deg[v + 1]];
            s.sort_unstable();
            let mut last = u32::MAX;
            for &w in s.iter() {
                if w != last {
                    neighbors.push(w);
                    lengths.push(dist(p[v], p[w as usize]));
                    last = w;
                }
            }
            offsets.push(neighbors.len());
        }
        Self {
            offsets,
            neighbors,
            lengths,
            referenced,
        }
    }

    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.referenced.len()
    }

    /// Connected components of the referenced vertices: per vertex its
    /// component id (`u32::MAX` for unreferenced vertices) and the size of
    /// every component.
    pub(crate) fn components(&self) -> (Vec<u32>, Vec<usize>) {
        let n = self.n();
        let mut comp = vec![u32::MAX; n];
        let mut sizes = Vec::new();
        let mut stack = Vec::new();
        for s in 0..n {
            if comp[s] != u32::MAX || !self.referenced[s] {
                continue;
            }
            let id = sizes.len() as u32;
            let mut size = 0usize;
            comp[s] = id;
            stack.push(s as u32);
            while let Some(v) = stack.pop() {
                size += 1;
                let v = v as usize;
                for &w in &self.neighbors[self.offsets[v]..self.offsets[v + 1]] {
                    if comp[w as usize] == u32::MAX {
                        comp[w as usize] = id;
                        stack.push(w);
                    }
                }
            }
            sizes.push(size);
        }
        (comp, sizes)
    }

    /// Single-source Dijkstra from `source`. With `stop_at`, the search ends
    /// as soon as every listed vertex is settled (the other entries may then
    /// be over-estimates or `+∞`); without it the whole reachable set is
    /// settled. Unreachable vertices keep `+∞`.
    pub fn dijkstra(&self, source: u32, stop_at: Option<&[u32]>) -> Vec<f64> {
        let n = self.n();
        let mut d = vec![f64::INFINITY; n];
        let mut wanted = vec![false; if stop_at.is_some() { n } else { 0 }];
        let mut remaining = 0usize;
        if let Some(t) = stop_at {
            for &v in t {
                if let Some(w) = wanted.get_mut(v as usize)
                    && !*w
                {
                    *w = true;
                    remaining += 1;
                }
            }
            if remaining == 0 {
                return d;
            }
        }
        let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
        let Some(slot) = d.get_mut(source as usize) else {
            return d;
        };
        *slot = 0.0;
        heap.push(Reverse((0, source)));
        // Non-negative f64 bit patterns order like the values.
        while let Some(Reverse((bits, v))) = heap.pop() {
            let dv = f64::from_bits(bits);
            let vi = v as usize;
            if dv > d[vi] {
                continue;
            }
            if !wanted.is_empty() && wanted[vi] {
                wanted[vi] = false;
                remaining -= 1;
                if remaining == 0 {
                    break;
                }
            }
            let (lo, hi) = (self.offsets[vi], self.offsets[vi + 1]);
            for (&w, &len) in self.neighbors[lo..hi].iter().zip(&self.lengths[lo..hi]) {
                let nd = dv + len;
                if nd < d[w as usize] {
                    d[w as usize] = nd;
                    heap.push(Reverse((nd.to_bits(), w)));
                }
            }
        }
        d
    }
}

pub(crate) fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    dist2(a, b).sqrt()
}

pub(crate) fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    x * x + y * y + z * z
}

/// Length of the diagonal of the axis-aligned bounding box of the vertices.
pub(crate) fn bbox_diagonal(points: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if points.is_empty() { 0.0 } else { dist(lo, hi) }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::shapes;

    #[test]
    fn dijkstra_matches_reeb_and_early_stop_is_exact_on_targets() {
        let m = shapes::concat(&[
            shapes::torus(1.0, 0.4, 24, 12),
            shapes::translate(&shapes::icosphere(2, 0.5), [5.0, 0.0, 0.0]),
        ]);
        let g = EdgeGraph::new(&m);
        let (comp, sizes) = g.components();
        assert_eq!(sizes.len(), 2);
        assert_eq!(sizes[0] + sizes[1], m.n_vertices());
        assert_ne!(comp[0], comp[m.n_vertices() - 1]);
        for src in [0u32, 17, 300] {
            let mine = g.dijkstra(src, None);
            let reeb = dynmesh_reeb::dijkstra_distance(&m, &[src]).unwrap();
            for (a, b) in mine.iter().zip(&reeb) {
                assert!(a == b || (a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
            }
            let targets = [5u32, 100, 250, (m.n_vertices() - 1) as u32];
            let early = g.dijkstra(src, Some(&targets));
            for &t in &targets {
                assert_eq!(early[t as usize], mine[t as usize]);
            }
        }
        // Across components: +∞.
        let d = g.dijkstra(0, None);
        assert!(d[m.n_vertices() - 1].is_infinite());
        assert!(bbox_diagonal(m.vertices()) > 5.0);
    }
}
