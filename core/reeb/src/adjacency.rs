//! Vertex adjacency of a mesh's edge graph in CSR form (unique undirected
//! edges taken from the faces; repeated faces and degenerate corners add
//! nothing twice, self-pairs are dropped).

use dynmesh_mesh::TriMesh;

/// CSR adjacency: the neighbours of vertex `v` are
/// `neighbors[offsets[v]..offsets[v + 1]]`, sorted ascending, no duplicates.
#[derive(Debug, Clone)]
pub struct Adjacency {
    pub offsets: Vec<usize>,
    pub neighbors: Vec<u32>,
}

impl Adjacency {
    /// Builds the adjacency from the faces (counting sort, no hash maps).
    pub fn new(mesh: &TriMesh) -> Self {
        let n = mesh.n_vertices();
        let faces = mesh.faces();
        let mut deg = vec![0usize; n + 1];
        for f in faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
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
        offsets.push(0);
        for v in 0..n {
            let s = &mut raw[deg[v]..deg[v + 1]];
            s.sort_unstable();
            let mut last = u32::MAX;
            for &w in s.iter() {
                if w != last {
                    neighbors.push(w);
                    last = w;
                }
            }
            offsets.push(neighbors.len());
        }
        Self { offsets, neighbors }
    }

    /// Neighbours of `v`.
    #[inline]
    pub fn of(&self, v: usize) -> &[u32] {
        &self.neighbors[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Connected component label of every vertex (labels `0..count` in order
    /// of the smallest vertex), and the count. Isolated vertices are their
    /// own component.
    pub fn components(&self) -> (Vec<u32>, usize) {
        let n = self.n_vertices();
        let mut label = vec![u32::MAX; n];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for s in 0..n {
            if label[s] != u32::MAX {
                continue;
            }
            label[s] = count;
            stack.push(s as u32);
            while let Some(v) = stack.pop() {
                for &w in self.of(v as usize) {
                    if label[w as usize] == u32::MAX {
                        label[w as usize] = count;
                        stack.push(w);
                    }
                }
            }
            count += 1;
        }
        (label, count as usize)
    }
}

/// Union-find with path halving and union by index (the smaller root wins,
/// which keeps results deterministic).
#[derive(Debug, Clone)]
pub(crate) struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        Self { parent: (0..n as u32).collect() }
    }
    /// Re-initialises to `n` singletons, reusing the allocation.
    pub(crate) fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n as u32);
    }
    #[inline]
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = p;
            x = p;
        }
        x
    }
    #[inline]
    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi as usize] = lo;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynmesh_mesh::shapes;

    #[test]
    fn adjacency_and_components() {
        let c = shapes::unit_cube();
        let a = Adjacency::new(&c);
        assert_eq!(a.neighbors.len(), 2 * 18);
        assert!(a.of(0).windows(2).all(|w| w[0] < w[1]));
        let two = shapes::concat(&[c.clone(), shapes::translate(&c, [2.0, 0.0, 0.0])]);
        let (label, count) = Adjacency::new(&two).components();
        assert_eq!(count, 2);
        assert_eq!((label[0], label[8]), (0, 1));
        let mut uf = UnionFind::new(4);
        uf.union(3, 1);
        assert_eq!(uf.find(3), 1);
        uf.reset(2);
        assert_eq!(uf.find(1), 1);
    }
}
