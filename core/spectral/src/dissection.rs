//! A nested-dissection ordering of the graph of a sparse symmetric matrix,
//! by breadth-first level structures (George's automatic nested
//! dissection).
//!
//! A connected set of vertices is cut by the level set, around the median
//! vertex, of a breadth-first search from a pseudo-peripheral vertex: on a
//! surface mesh such a level set is a ring of about √n vertices (a parallel
//! of latitude on a sphere, an arc across a disc), and no edge joins the
//! levels below it to those above. The two sides are ordered first,
//! recursively, and the ring last. Small sets keep their breadth-first
//! order. The elimination tree of the result forks at every ring, so its
//! two halves are nearly equal (see `two_way_order`), and on mesh matrices
//! the fill is lower than the approximate minimum degree's.
//!
//! Deterministic: the order depends only on the pattern.

/// Sets of at most this many vertices are not cut further.
const LEAF: usize = 24;

/// The order (`order[k]` = vertex at position `k`) of the `n` vertices of
/// the graph given by the CSR pattern `row_ptr`/`col_idx` (symmetric; the
/// diagonal and any self-loop are ignored).
pub(crate) fn nested_dissection(row_ptr: &[usize], col_idx: &[u32]) -> Vec<usize> {
    let n = row_ptr.len().saturating_sub(1);
    let mut d = Dissection {
        row_ptr,
        col_idx,
        // The set each vertex belongs to while it is being cut; `u32::MAX`
        // once it is ordered.
        set: vec![0; n],
        level: vec![u32::MAX; n],
        order: Vec::with_capacity(n),
        next_set: 1,
    };
    let all: Vec<usize> = (0..n).collect();
    d.cut(all, 0);
    d.order
}

struct Dissection<'a> {
    row_ptr: &'a [usize],
    col_idx: &'a [u32],
    set: Vec<u32>,
    level: Vec<u32>,
    order: Vec<usize>,
    next_set: u32,
}

impl Dissection<'_> {
    /// Breadth-first search from `root` within the set `id`; returns the
    /// vertices in visiting order and leaves their levels in `self.level`.
    fn bfs(&mut self, root: usize, id: u32, members: usize) -> Vec<usize> {
        let mut queue = Vec::with_capacity(members);
        queue.push(root);
        self.level[root] = 0;
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head];
            head += 1;
            let next = self.level[v] + 1;
            for k in self.row_ptr[v]..self.row_ptr[v + 1] {
                let u = self.col_idx[k] as usize;
                if u != v && self.set[u] == id && self.level[u] == u32::MAX {
                    self.level[u] = next;
                    queue.push(u);
                }
            }
        }
        queue
    }

    fn clear_levels(&mut self, vertices: &[usize]) {
        for &v in vertices {
            self.level[v] = u32::MAX;
        }
    }

    /// Orders the vertices of `s` (all in set `id`): each connected
    /// component in turn, cut by its median level set.
    fn cut(&mut self, s: Vec<usize>, id: u32) {
        if s.len() <= LEAF {
            // Breadth-first within the small set (components one by one).
            for i in 0..s.len() {
                let v = s[i];
                if self.set[v] == id && self.level[v] == u32::MAX {
                    let visit = self.bfs(v, id, s.len());
                    for &u in &visit {
                        self.set[u] = u32::MAX;
                    }
                    self.clear_levels(&visit);
                    self.order.extend(visit);
                }
            }
            return;
        }
        let mut start = 0;
        while start < s.len() {
            let v = s[start];
            start += 1;
            if self.set[v] != id {
                continue; // ordered with an earlier component
            }
            let comp = self.bfs(v, id, s.len());
            self.clear_levels(&comp);
            let comp_id = self.fresh_set(&comp);
            self.cut_component(comp, comp_id);
        }
    }

    fn fresh_set(&mut self, vertices: &[usize]) -> u32 {
        let id = self.next_set;
        self.next_set += 1;
        for &v in vertices {
            self.set[v] = id;
        }
        id
    }

    /// Cuts one connected set.
    fn cut_component(&mut self, comp: Vec<usize>, id: u32) {
        let m = comp.len();
        if m <= LEAF {
            self.cut(comp, id);
            return;
        }
        // A pseudo-peripheral root: the last vertex reached from the
        // previous root, while that lengthens the search.
        let mut root = comp[0];
        let mut eccentricity = 0;
        for _ in 0..4 {
            let visit = self.bfs(root, id, m);
            let last = visit[visit.len() - 1];
            let d = self.level[last];
            self.clear_levels(&visit);
            if d <= eccentricity {
                break;
            }
            eccentricity = d;
            root = last;
        }
        let visit = self.bfs(root, id, m);
        // The level holding the median vertex of the breadth-first order.
        let cut_level = self.level[visit[m / 2]];
        let (mut below, mut ring, mut above) = (Vec::new(), Vec::new(), Vec::new());
        for &v in &visit {
            let l = self.level[v];
            if l < cut_level {
                below.push(v);
            } else if l == cut_level {
                ring.push(v);
            } else {
                above.push(v);
            }
        }
        self.clear_levels(&visit);
        if below.is_empty() || above.is_empty() {
            // No cut (a clique-like set): keep the breadth-first order.
            for &v in &visit {
                self.set[v] = u32::MAX;
            }
            self.order.extend(visit);
            return;
        }
        for &v in &ring {
            self.set[v] = u32::MAX; // out of both sides while they are cut
        }
        let below_id = self.fresh_set(&below);
        self.cut(below, below_id);
        let above_id = self.fresh_set(&above);
        self.cut(above, above_id);
        self.order.extend(ring);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::{cotan_laplacian, shapes::icosphere};

    fn assert_permutation(order: &[usize], n: usize) {
        assert_eq!(order.len(), n);
        let mut seen = vec![false; n];
        for &v in order {
            assert!(!seen[v], "vertex {v} twice");
            seen[v] = true;
        }
    }

    #[test]
    fn orders_every_vertex_once_and_the_first_ring_last() {
        for subdiv in [0u32, 2, 4] {
            let w = cotan_laplacian(&icosphere(subdiv, 1.0));
            let n = w.n_rows();
            let order = nested_dissection(w.row_ptr(), w.col_idx());
            assert_permutation(&order, n);
            if n > LEAF {
                // The last vertices of the order are the first ring: the
                // shortest tail whose removal disconnects the rest has at
                // most a fifth of the vertices, and the two sides before
                // it share no edge.
                let mut pos = vec![0; n];
                for (k, &v) in order.iter().enumerate() {
                    pos[v] = k;
                }
                let ring = (1..n / 5)
                    .find(|&t| {
                        let cut = n - t;
                        // Every vertex before the tail reaches the tail or
                        // only one side of some split point `s`.
                        (1..cut).any(|s| {
                            (0..n).all(|v| {
                                pos[v] >= cut
                                    || w.col_idx()[w.row_ptr()[v]..w.row_ptr()[v + 1]].iter().all(|&u| {
                                        let pu = pos[u as usize];
                                        pu >= cut || (pu < s) == (pos[v] < s)
                                    })
                            })
                        })
                    })
                    .expect("a ring separates the two sides");
                assert!(ring >= 3, "ring of {ring}");
            }
        }
    }

    #[test]
    fn handles_isolated_vertices_several_components_and_the_empty_graph() {
        assert!(nested_dissection(&[0], &[]).is_empty());
        // Two disjoint icospheres and an isolated vertex (a diagonal entry only).
        let w = cotan_laplacian(&icosphere(2, 1.0));
        let n1 = w.n_rows();
        let (mut rp, mut ci) = (vec![0usize], Vec::new());
        for copy in 0..2 {
            for v in 0..n1 {
                for &u in &w.col_idx()[w.row_ptr()[v]..w.row_ptr()[v + 1]] {
                    ci.push(u + (copy * n1) as u32);
                }
                rp.push(ci.len());
            }
        }
        ci.push((2 * n1) as u32);
        rp.push(ci.len());
        let order = nested_dissection(&rp, &ci);
        assert_permutation(&order, 2 * n1 + 1);
    }
}
