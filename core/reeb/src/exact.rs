//! Exact Reeb graph of the piecewise-linear (PL) interpolation of a vertex
//! field on any triangle complex (manifold or not, with or without boundary).
//!
//! # Algorithm
//! Ties are broken by vertex index (simulation of simplicity): vertices are
//! totally ordered by `(f, index)` and only that order is used.
//!
//! 1. **Critical vertices.** For every vertex the lower (upper) link is the
//!    set of neighbours before (after) it in the order, joined by the link
//!    edges of its triangles. A vertex whose lower and upper links are both
//!    connected is regular (one contour enters, one leaves); every other
//!    vertex (minimum, maximum, saddle, boundary extremum, non-manifold
//!    junction) is a candidate node.
//! 2. **Arcs.** Between two consecutive candidates `c_g < c_{g+1}` the open
//!    slab `f⁻¹(c_g, c_{g+1})` is a disjoint union of cylinders, one per Reeb
//!    arc of that interval. Its components are computed by union-find over
//!    the mesh edges that meet the slab (two such edges are joined when they
//!    share a triangle, whose intersection with the slab is convex, or a
//!    regular vertex inside the slab). A slab component is attached to `c_g`
//!    (`c_{g+1}`) when it holds an edge starting (ending) there; a component
//!    that does not touch `c_g` continues the component of the slab below
//!    that shares an edge spanning `c_g`, and the two are chained. Each chain
//!    is one Reeb arc from its lowest to its highest attached candidate.
//! 3. **Simplification.** Candidates with exactly one arc below and one above
//!    (e.g. a saddle whose two lower pieces belong to the same contour, as on
//!    a pinched ring) are regular in the Reeb graph and are removed, their
//!    two arcs merged.
//!
//! Cost: `O((E + F) · s + V log V)` with `s` the mean number of candidate
//! intervals an edge spans (close to 1 for smooth fields).
//!
//! # Result
//! A multigraph (an upright torus has two arcs between its saddles); for a
//! closed orientable surface of genus `g` and a field whose saddles are all
//! simple (lower link in two pieces), `betti_1 = g`. A multi-saddle (lower
//! link in ≥ 3 pieces, common for noisy fields on coarse meshes) is one
//! node of the quotient space, and it can absorb a loop: `betti_1 ≤ g`. Nodes are ordered
//! by `(f, vertex index)`. Node attributes: `pos` = the critical vertex's
//! position, `f_value` = its value, `bin` = its band among `bins`
//! equal-width bands over `[min f, max f]` as in the binned mode (`bins` ≤ 1:
//! band 0), `vertices` = the critical vertex **plus every regular vertex of
//! the arcs arriving at it from below** (so a minimum holds only itself),
//! sorted; `n_vertices` = their count. Unreferenced vertices are ignored.

use crate::adjacency::{Adjacency, UnionFind};
use crate::error::ReebError;
use crate::graph_build::{band_of, check_field};
use dynmesh_graph::{ReebGraph, ReebNode};
use dynmesh_mesh::TriMesh;

const NONE: u32 = u32::MAX;

/// Exact Reeb graph of the PL field `f`; `bins` only sets the nodes' `bin`.
/// See the module documentation.
pub fn exact_reeb_graph(mesh: &TriMesh, f: &[f64], bins: usize) -> Result<ReebGraph, ReebError> {
    exact_impl(mesh, f, bins, false)
}

/// `all_candidates`: treat every vertex as a candidate (augmented graph
/// before simplification; used to cross-check the link test).
#[doc(hidden)]
pub fn exact_impl(mesh: &TriMesh, f: &[f64], bins: usize, all_candidates: bool) -> Result<ReebGraph, ReebError> {
    check_field(mesh, f)?;
    let n = mesh.n_vertices();
    let faces = mesh.faces();
    let adj = Adjacency::new(mesh);

    // Total order on referenced vertices.
    let mut referenced = vec![false; n];
    for t in faces {
        for &v in t {
            referenced[v as usize] = true;
        }
    }
    let mut order: Vec<u32> = (0..n as u32).filter(|&v| referenced[v as usize]).collect();
    order.sort_unstable_by(|&a, &b| f[a as usize].total_cmp(&f[b as usize]).then(a.cmp(&b)));
    let mut rank = vec![NONE; n];
    for (r, &v) in order.iter().enumerate() {
        rank[v as usize] = r as u32;
    }

    // Vertex → faces (faces with three distinct corners only).
    let mut vf_off = vec![0usize; n + 1];
    let distinct = |t: &[u32; 3]| t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
    for t in faces.iter().filter(|t| distinct(t)) {
        for &v in t {
            vf_off[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        vf_off[i + 1] += vf_off[i];
    }
    let mut vf = vec![0u32; vf_off[n]];
    let mut fill = vf_off.clone();
    for (fi, t) in faces.iter().enumerate().filter(|(_, t)| distinct(t)) {
        for &v in t {
            vf[fill[v as usize]] = fi as u32;
            fill[v as usize] += 1;
        }
    }

    // 1. Candidate (critical) vertices.
    let mut is_crit = vec![false; n];
    let mut local = UnionFind::new(0);
    for &v in &order {
        let vi = v as usize;
        let nb = adj.of(vi);
        let rv = rank[vi];
        local = reset(local, nb.len());
        let (mut lower, mut upper) = (0usize, 0usize);
        for &w in nb {
            if rank[w as usize] < rv { lower += 1 } else { upper += 1 }
        }
        for &fi in &vf[vf_off[vi]..vf_off[vi + 1]] {
            let t = faces[fi as usize];
            let k = if t[0] == v { 0 } else if t[1] == v { 1 } else { 2 };
            let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            let (la, lb) = (rank[a as usize] < rv, rank[b as usize] < rv);
            if la != lb {
                continue;
            }
            let (Ok(pa), Ok(pb)) = (nb.binary_search(&a), nb.binary_search(&b)) else { continue };
            let (ra, rb) = (local.find(pa as u32), local.find(pb as u32));
            if ra != rb {
                local.union(ra, rb);
                if la { lower -= 1 } else { upper -= 1 }
            }
        }
        is_crit[vi] = all_candidates || !(lower == 1 && upper == 1);
    }
    let crit: Vec<u32> = order.iter().copied().filter(|&v| is_crit[v as usize]).collect();
    let m = crit.len();
    let n_ref = order.len();
    // gap_of_rank[r] = index of the last candidate with rank ≤ r.
    let mut gap_of_rank = vec![0u32; n_ref];
    {
        let mut g: i64 = -1;
        for (r, &v) in order.iter().enumerate() {
            if is_crit[v as usize] {
                g += 1;
            }
            gap_of_rank[r] = g.max(0) as u32;
        }
    }

    // Edge slots: an edge (CSR position p from its lower-index end) has one
    // slot per candidate interval it meets.
    let nnz = adj.neighbors.len();
    let mut e_lo = vec![0u32; nnz];
    let mut e_hi = vec![0u32; nnz];
    let mut e_g0 = vec![0u32; nnz];
    let mut e_g1 = vec![0u32; nnz];
    let mut e_base = vec![NONE; nnz];
    let mut n_slots = 0usize;
    let mut slot_gap: Vec<u32> = Vec::new();
    for v in 0..n {
        for p in adj.offsets[v]..adj.offsets[v + 1] {
            let w = adj.neighbors[p] as usize;
            if w <= v {
                continue;
            }
            let (lo, hi) = (rank[v].min(rank[w]), rank[v].max(rank[w]));
            let (g0, g1) = (gap_of_rank[lo as usize], gap_of_rank[hi as usize - 1]);
            e_lo[p] = lo;
            e_hi[p] = hi;
            e_g0[p] = g0;
            e_g1[p] = g1;
            e_base[p] = n_slots as u32;
            for g in g0..=g1 {
                slot_gap.push(g);
            }
            n_slots += (g1 - g0 + 1) as usize;
        }
    }
    let edge_pos = |a: u32, b: u32| -> usize {
        let (s, t) = (a.min(b) as usize, a.max(b));
        let nb = adj.of(s);
        adj.offsets[s] + nb.binary_search(&t).unwrap_or(0)
    };
    let g_last = |p: usize| e_g1[p];
    let slot = |p: usize, g: u32| -> Option<u32> {
        (e_base[p] != NONE && e_g0[p] <= g && g <= e_g1[p]).then(|| e_base[p] + (g - e_g0[p]))
    };

    // 2a. Slab components.
    let mut uf = UnionFind::new(n_slots);
    for t in faces.iter().filter(|t| distinct(t)) {
        let mut c = *t;
        c.sort_unstable_by_key(|&v| rank[v as usize]);
        let (pab, pbc, pac) = (edge_pos(c[0], c[1]), edge_pos(c[1], c[2]), edge_pos(c[0], c[2]));
        let (g0, g1) = (e_g0[pac], g_last(pac));
        for g in g0..=g1 {
            let Some(s) = slot(pac, g) else { continue };
            if let Some(o) = slot(pab, g) {
                uf.union(s, o);
            }
            if let Some(o) = slot(pbc, g) {
                uf.union(s, o);
            }
        }
    }
    for &v in &order {
        let vi = v as usize;
        if is_crit[vi] {
            continue;
        }
        let g = gap_of_rank[rank[vi] as usize];
        let mut first: Option<u32> = None;
        for &w in adj.of(vi) {
            if let Some(s) = slot(edge_pos(v, w), g) {
                match first {
                    None => first = Some(s),
                    Some(s0) => uf.union(s0, s),
                }
            }
        }
    }
    // Attachments.
    let mut touch_bottom = vec![false; n_slots];
    let mut touch_top = vec![false; n_slots];
    let crit_rank: Vec<u32> = crit.iter().map(|&c| rank[c as usize]).collect();
    for v in 0..n {
        for p in adj.offsets[v]..adj.offsets[v + 1] {
            if e_base[p] == NONE {
                continue;
            }
            let (g0, g1) = (e_g0[p], g_last(p));
            if crit_rank[g0 as usize] == e_lo[p] {
                let r = uf.find(e_base[p]);
                touch_bottom[r as usize] = true;
            }
            if (g1 as usize + 1) < m && crit_rank[g1 as usize + 1] == e_hi[p] {
                let r = uf.find(e_base[p] + g1 - g0);
                touch_top[r as usize] = true;
            }
        }
    }
    // 2b. Chain components across candidates they do not touch.
    let mut arcs_uf = UnionFind::new(n_slots);
    for v in 0..n {
        for p in adj.offsets[v]..adj.offsets[v + 1] {
            if e_base[p] == NONE {
                continue;
            }
            let (g0, g1) = (e_g0[p], g_last(p));
            for g in g0 + 1..=g1 {
                let ra = uf.find(e_base[p] + g - 1 - g0);
                let rb = uf.find(e_base[p] + g - g0);
                if !touch_top[ra as usize] && !touch_bottom[rb as usize] {
                    arcs_uf.union(ra, rb);
                }
            }
        }
    }
    // Arcs: chain class → (bottom candidate, top candidate).
    let mut bottom = vec![NONE; n_slots];
    let mut top = vec![NONE; n_slots];
    for s in 0..n_slots as u32 {
        if uf.find(s) != s {
            continue;
        }
        let c = arcs_uf.find(s) as usize;
        let g = slot_gap[s as usize];
        if touch_bottom[s as usize] {
            if bottom[c] != NONE && bottom[c] != g {
                return Err(ReebError::Internal(format!("arc with two lower ends ({} and {g})", bottom[c])));
            }
            bottom[c] = g;
        }
        if touch_top[s as usize] {
            if top[c] != NONE && top[c] != g + 1 {
                return Err(ReebError::Internal(format!("arc with two upper ends ({} and {})", top[c], g + 1)));
            }
            top[c] = g + 1;
        }
    }
    let mut arc_id = vec![NONE; n_slots];
    let mut arcs: Vec<[usize; 2]> = Vec::new();
    for s in 0..n_slots as u32 {
        if uf.find(s) != s || arcs_uf.find(s) != s {
            continue;
        }
        let (b, t) = (bottom[s as usize], top[s as usize]);
        if b == NONE || t == NONE {
            return Err(ReebError::Internal(format!("arc in interval {} without both ends", slot_gap[s as usize])));
        }
        arc_id[s as usize] = arcs.len() as u32;
        arcs.push([b as usize, t as usize]);
    }

    // Node vertices: critical vertex + regular vertices of arcs arriving from below.
    let mut members: Vec<Vec<u32>> = crit.iter().map(|&c| vec![c]).collect();
    for &v in &order {
        let vi = v as usize;
        if is_crit[vi] {
            continue;
        }
        let g = gap_of_rank[rank[vi] as usize];
        let Some(&w) = adj.of(vi).first() else { continue };
        let Some(s) = slot(edge_pos(v, w), g) else { continue };
        let r = uf.find(s);
        let a = arc_id[arcs_uf.find(r) as usize];
        if a != NONE {
            members[arcs[a as usize][1]].push(v);
        }
    }

    // 3. Remove Reeb-regular candidates (one arc down, one up).
    let mut down: Vec<Vec<usize>> = vec![Vec::new(); m];
    let mut up: Vec<Vec<usize>> = vec![Vec::new(); m];
    for (i, a) in arcs.iter().enumerate() {
        up[a[0]].push(i);
        down[a[1]].push(i);
    }
    let mut alive_arc = vec![true; arcs.len()];
    let mut alive_node = vec![true; m];
    for x in 0..m {
        if down[x].len() == 1 && up[x].len() == 1 {
            let (d, u) = (down[x][0], up[x][0]);
            let b = arcs[u][1];
            arcs[d][1] = b;
            alive_arc[u] = false;
            for e in down[b].iter_mut() {
                if *e == u {
                    *e = d;
                }
            }
            alive_node[x] = false;
            let moved = std::mem::take(&mut members[x]);
            members[b].extend(moved);
        }
    }

    // Output.
    let (lo, hi) = (f[order[0] as usize], f[order[n_ref - 1] as usize]);
    let mut new_id = vec![usize::MAX; m];
    let mut nodes = Vec::new();
    let verts = mesh.vertices();
    for x in 0..m {
        if !alive_node[x] {
            continue;
        }
        new_id[x] = nodes.len();
        let c = crit[x] as usize;
        let mut vs = std::mem::take(&mut members[x]);
        vs.sort_unstable();
        nodes.push(ReebNode {
            pos: verts[c],
            bin: if bins <= 1 { 0 } else { band_of(f[c], lo, hi, bins) },
            f_value: f[c],
            n_vertices: vs.len(),
            vertices: vs,
            label: None,
        });
    }
    let mut edges: Vec<[usize; 2]> = arcs
        .iter()
        .zip(&alive_arc)
        .filter(|(_, a)| **a)
        .map(|(a, _)| {
            let (p, q) = (new_id[a[0]], new_id[a[1]]);
            [p.min(q), p.max(q)]
        })
        .collect();
    edges.sort_unstable();
    Ok(ReebGraph { nodes, edges })
}

fn reset(mut uf: UnionFind, n: usize) -> UnionFind {
    uf.reset(n);
    uf
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::shapes;

    #[test]
    fn augmented_and_simplified_agree() {
        let m = shapes::torus(2.0, 0.6, 12, 8);
        for seed in 0..20u64 {
            let mut s = seed;
            let f: Vec<f64> = (0..m.n_vertices())
                .map(|_| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    (s >> 11) as f64
                })
                .collect();
            let a = exact_impl(&m, &f, 0, true).unwrap();
            let b = exact_impl(&m, &f, 0, false).unwrap();
            assert_eq!((a.betti_1(), b.betti_1()), (1, 1), "seed {seed}");
        }
    }
}
