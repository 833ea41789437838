//! Isotropic remeshing by approximated centroidal Voronoi diagrams (ACVD,
//! Valette & Chassery 2004; the vertex-clustering variant of `pyacvd`).
//!
//! [`remesh_acvd`]:
//! 1. repairs the input if it is not a closed manifold (see [`repair`](crate::repair()));
//! 2. subdivides it (1-to-4 midpoint subdivision, the geometry is unchanged)
//!    until it has at least [`SAMPLES_PER_CLUSTER`] vertices per requested
//!    vertex;
//! 3. seeds `target` clusters by farthest-point sampling along the edges and
//!    grows them by multi-source Dijkstra (connected, nearly equal areas);
//! 4. minimises the ACVD energy `Σ_k (Σ_{i∈k} w_i|x_i|² − |Σ_{i∈k} w_i x_i|²/Σ_{i∈k} w_i)`
//!    (`w_i` = vertex area) by moving vertices across cluster borders, one
//!    edge at a time, while the move lowers the energy, keeps both clusters
//!    locally connected and never empties a cluster;
//! 5. reassigns the pieces of clusters that ended up in several parts;
//! 6. builds the dual triangulation: one triangle (with the input's
//!    orientation) for every subdivided face whose three vertices lie in three
//!    different clusters, the cluster centroids projected onto the input
//!    surface as vertices;
//! 7. where the dual is not a closed manifold (a cluster triple seen with both
//!    orientations, an edge in one or three triangles, a pinched vertex —
//!    typically a thin part spanned by only two clusters), splits the clusters
//!    involved in two and resumes the minimisation, for at most
//!    8 rounds and `target/16` extra clusters;
//! 8. cleans the remaining non-manifold leftovers with
//!    [`repair`](crate::repair()), drops pinched-off fragments when they hold at
//!    most 1 % of the vertices, and checks that the result is a closed
//!    manifold with the input's Euler characteristic and number of
//!    components and within 10 % of the target vertex count — otherwise it
//!    fails (and `prepare_mesh` in `auto` mode falls back to the implicit
//!    remesher).
//!
//! The result has `target` vertices plus the split clusters, minus the
//! clusters that touch fewer than three others: on the camel frames at 2,562
//! vertices, +0 % to +3 %. A target too coarse for the thin parts of the shape
//! (the camel at a few hundred vertices) fails the topology or count check.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap, HashSet};

use dynmesh_mesh::{Topology, TriMesh};

use crate::bvh::SurfaceProjector;
use crate::error::PrepareError;
use crate::geom::{add, area_centroid, corners, norm, norm2, scale, sub, tri_normal2};
use crate::options::check_target;
use crate::repair::{keep_largest_component, repair};

/// Minimum number of (subdivided) input vertices per cluster.
pub const SAMPLES_PER_CLUSTER: usize = 6;
/// Subdivision stops before the mesh would exceed this many vertices.
const MAX_SUBDIVIDED_VERTICES: usize = 6_000_000;
/// Maximum number of passes over the edges in the energy minimisation.
const MAX_PASSES: usize = 100;
/// Passes after splitting the clusters of a non-manifold dual.
const FIX_PASSES: usize = 30;
/// Rounds of splitting clusters where the dual is not a manifold.
const MAX_FIX_ROUNDS: usize = 8;

/// The dual triangles (one per face with three different clusters, first
/// occurrence of each cluster triple) and the clusters where the dual is not
/// a closed manifold: on a triple seen with both orientations, on an edge
/// with one or more than two triangles, or at a vertex with several fans.
fn build_dual(faces: &[[u32; 3]], label: &[u32], k: usize) -> (Vec<[u32; 3]>, Vec<u32>) {
    let mut seen: HashMap<[u32; 3], [u32; 3]> = HashMap::new();
    let mut dual: Vec<[u32; 3]> = Vec::new();
    let mut bad: HashSet<u32> = HashSet::new();
    let even =
        |l: [u32; 3], r: [u32; 3]| (0..3).any(|s| l == [r[s], r[(s + 1) % 3], r[(s + 2) % 3]]);
    for &t in faces {
        let l = [
            label[t[0] as usize],
            label[t[1] as usize],
            label[t[2] as usize],
        ];
        if l[0] == l[1] || l[1] == l[2] || l[0] == l[2] {
            continue;
        }
        let mut key = l;
        key.sort_unstable();
        match seen.get(&key) {
            Some(&first) => {
                if !even(l, first) {
                    bad.extend(l);
                }
            }
            None => {
                seen.insert(key, l);
                dual.push(l);
            }
        }
    }
    if !dual.is_empty() {
        let mut cv = vec![[0.0; 3]; k];
        // Positions do not matter for the topology.
        for (i, p) in cv.iter_mut().enumerate() {
            p[0] = i as f64;
        }
        if let Ok(m) = TriMesh::new(cv, dual.clone()) {
            let t = Topology::new(&m);
            for (e, &c) in t.edge_face_counts().iter().enumerate() {
                if c != 2 {
                    bad.extend(t.edges()[e]);
                }
            }
            bad.extend(t.nonmanifold_vertices().into_iter().map(|v| v as u32));
        }
    }
    let mut out: Vec<u32> = bad.into_iter().collect();
    out.sort_unstable();
    (dual, out)
}

/// Splits cluster `c` in two (by distance to two far-apart members); the
/// second half gets label `new`.
fn split_cluster(pos: &[[f64; 3]], label: &mut [u32], c: u32, new: u32) {
    let members: Vec<usize> = (0..label.len()).filter(|&i| label[i] == c).collect();
    if members.len() < 2 {
        return;
    }
    let far = |from: [f64; 3]| {
        members
            .iter()
            .copied()
            .max_by(|&a, &b| norm2(sub(pos[a], from)).total_cmp(&norm2(sub(pos[b], from))))
    };
    let Some(a) = far(pos[members[0]]) else {
        return;
    };
    let Some(b) = far(pos[a]) else { return };
    for &i in &members {
        if norm2(sub(pos[i], pos[b])) < norm2(sub(pos[i], pos[a])) {
            label[i] = new;
        }
    }
}

/// 1-to-4 midpoint subdivision (positions of the old vertices unchanged).
pub(crate) fn subdivide(v: &[[f64; 3]], f: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut nv = v.to_vec();
    let mut mid: HashMap<u64, u32> = HashMap::with_capacity(3 * f.len() / 2);
    let mut get = |a: u32, b: u32, nv: &mut Vec<[f64; 3]>| -> u32 {
        let key = if a < b {
            (u64::from(a) << 32) | u64::from(b)
        } else {
            (u64::from(b) << 32) | u64::from(a)
        };
        *mid.entry(key).or_insert_with(|| {
            nv.push(scale(add(nv[a as usize], nv[b as usize]), 0.5));
            (nv.len() - 1) as u32
        })
    };
    let mut nf = Vec::with_capacity(4 * f.len());
    for &[a, b, c] in f {
        let ab = get(a, b, &mut nv);
        let bc = get(b, c, &mut nv);
        let ca = get(c, a, &mut nv);
        nf.push([a, ab, ca]);
        nf.push([ab, b, bc]);
        nf.push([ca, bc, c]);
        nf.push([ab, bc, ca]);
    }
    (nv, nf)
}

/// Vertex adjacency as CSR plus, for manifold vertices, the neighbours in
/// cyclic order.
struct Rings {
    ptr: Vec<usize>,
    idx: Vec<u32>,
    /// Whether the ring of the vertex is a single closed cycle.
    ordered: Vec<bool>,
}

impl Rings {
    fn new(nv: usize, f: &[[u32; 3]]) -> Self {
        // Corner pairs (next → prev) per vertex.
        let mut cnt = vec![0usize; nv + 1];
        for t in f {
            for &x in t {
                cnt[x as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            cnt[i + 1] += cnt[i];
        }
        let mut pairs = vec![(0u32, 0u32); cnt[nv]];
        let mut fill = cnt.clone();
        for t in f {
            for k in 0..3 {
                let x = t[k] as usize;
                pairs[fill[x]] = (t[(k + 1) % 3], t[(k + 2) % 3]);
                fill[x] += 1;
            }
        }
        let mut ptr = vec![0usize; nv + 1];
        let mut idx = Vec::with_capacity(cnt[nv]);
        let mut ordered = vec![false; nv];
        let mut used = Vec::new();
        for x in 0..nv {
            let ps = &pairs[cnt[x]..cnt[x + 1]];
            let start = idx.len();
            let mut ok = !ps.is_empty();
            if ok {
                used.clear();
                used.resize(ps.len(), false);
                used[0] = true;
                idx.push(ps[0].0);
                let mut cur = ps[0].1;
                let first = ps[0].0;
                let mut steps = 1;
                while cur != first {
                    match (0..ps.len()).find(|&j| !used[j] && ps[j].0 == cur) {
                        Some(j) => {
                            used[j] = true;
                            idx.push(cur);
                            cur = ps[j].1;
                            steps += 1;
                        }
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                if steps != ps.len() {
                    ok = false;
                }
            }
            if !ok {
                // Fall back to the unordered, deduplicated neighbour set.
                idx.truncate(start);
                let mut s: Vec<u32> = ps.iter().flat_map(|p| [p.0, p.1]).collect();
                s.sort_unstable();
                s.dedup();
                idx.extend(s);
            }
            ordered[x] = ok;
            ptr[x + 1] = idx.len();
        }
        Self { ptr, idx, ordered }
    }

    #[inline]
    fn ring(&self, v: usize) -> &[u32] {
        &self.idx[self.ptr[v]..self.ptr[v + 1]]
    }

    /// Number of maximal runs of ring neighbours with `label == l` (cyclic).
    fn runs(&self, v: usize, labels: &[u32], l: u32) -> usize {
        let r = self.ring(v);
        let n = r.len();
        let mut runs = 0;
        for j in 0..n {
            let cur = labels[r[j] as usize] == l;
            let prev = labels[r[(j + n - 1) % n] as usize] == l;
            if cur && !prev {
                runs += 1;
            }
        }
        if runs == 0 && n > 0 && labels[r[0] as usize] == l {
            1 // the whole ring
        } else {
            runs
        }
    }
}

#[derive(PartialEq)]
struct MinItem(f64, u32);
impl Eq for MinItem {}
impl PartialOrd for MinItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for MinItem {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
#[derive(PartialEq)]
struct MaxItem(f64, u32);
impl Eq for MaxItem {}
impl PartialOrd for MaxItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for MaxItem {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
    }
}

/// Farthest-point seeds + multi-source Dijkstra over the edges: a label per
/// vertex in `0..k` (every component gets at least one seed).
fn initial_clusters(v: &[[f64; 3]], rings: &Rings, k: usize) -> Vec<u32> {
    let nv = v.len();
    let mut dist = vec![f64::INFINITY; nv];
    let mut label = vec![u32::MAX; nv];
    let mut far: BinaryHeap<MaxItem> = BinaryHeap::new();
    let mut heap: BinaryHeap<MinItem> = BinaryHeap::new();
    let mut n_seeds = 0u32;
    let mut next_unreached = 0usize;
    while (n_seeds as usize) < k {
        // Next seed: an unreached vertex first (other components), else the farthest.
        let mut seed = None;
        while next_unreached < nv {
            if dist[next_unreached].is_infinite() {
                seed = Some(next_unreached);
                break;
            }
            next_unreached += 1;
        }
        if seed.is_none() {
            while let Some(MaxItem(d, x)) = far.pop() {
                if d == dist[x as usize] && d > 0.0 {
                    seed = Some(x as usize);
                    break;
                }
            }
        }
        let Some(s) = seed else { break };
        dist[s] = 0.0;
        label[s] = n_seeds;
        heap.push(MinItem(0.0, s as u32));
        while let Some(MinItem(d, x)) = heap.pop() {
            if d > dist[x as usize] {
                continue;
            }
            far.push(MaxItem(d, x));
            for &y in rings.ring(x as usize) {
                let nd = d + norm(sub(v[y as usize], v[x as usize]));
                if nd < dist[y as usize] {
                    dist[y as usize] = nd;
                    label[y as usize] = label[x as usize];
                    heap.push(MinItem(nd, y));
                }
            }
        }
        n_seeds += 1;
    }
    label
}

struct Clusters {
    s: Vec<[f64; 3]>,
    w: Vec<f64>,
    n: Vec<u32>,
}

impl Clusters {
    fn new(k: usize, pos: &[[f64; 3]], w: &[f64], label: &[u32]) -> Self {
        let mut c = Self {
            s: vec![[0.0; 3]; k],
            w: vec![0.0; k],
            n: vec![0; k],
        };
        for i in 0..pos.len() {
            let l = label[i] as usize;
            c.s[l] = add(c.s[l], scale(pos[i], w[i]));
            c.w[l] += w[i];
            c.n[l] += 1;
        }
        c
    }
}

#[inline]
fn energy(s: [f64; 3], w: f64) -> f64 {
    if w > 0.0 { norm2(s) / w } else { 0.0 }
}

/// Energy-minimising swaps; returns the number of passes run.
#[allow(clippy::too_many_arguments)]
fn minimise(
    pos: &[[f64; 3]],
    w: &[f64],
    rings: &Rings,
    edges: &[[u32; 2]],
    label: &mut [u32],
    k: usize,
    tol: f64,
    max_passes: usize,
) -> usize {
    let mut passes = 0;
    for _ in 0..max_passes {
        passes += 1;
        let mut c = Clusters::new(k, pos, w, label);
        let mut moves = 0usize;
        for &[i, j] in edges {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (label[i], label[j]);
            if a == b {
                continue;
            }
            let (au, bu) = (a as usize, b as usize);
            let e0 = energy(c.s[au], c.w[au]) + energy(c.s[bu], c.w[bu]);
            // Move i from a to b.
            let mut best = (tol, 0u8);
            if c.n[au] > 1 && rings.ordered[i] {
                let wx = scale(pos[i], w[i]);
                let e1 = energy(sub(c.s[au], wx), c.w[au] - w[i])
                    + energy(add(c.s[bu], wx), c.w[bu] + w[i])
                    - e0;
                if e1 > best.0 && rings.runs(i, label, a) <= 1 && rings.runs(i, label, b) <= 1 {
                    best = (e1, 1);
                }
            }
            if c.n[bu] > 1 && rings.ordered[j] {
                let wx = scale(pos[j], w[j]);
                let e2 = energy(sub(c.s[bu], wx), c.w[bu] - w[j])
                    + energy(add(c.s[au], wx), c.w[au] + w[j])
                    - e0;
                if e2 > best.0 && rings.runs(j, label, b) <= 1 && rings.runs(j, label, a) <= 1 {
                    best = (e2, 2);
                }
            }
            let (x, from, to) = match best.1 {
                1 => (i, au, bu),
                2 => (j, bu, au),
                _ => continue,
            };
            let wx = scale(pos[x], w[x]);
            c.s[from] = sub(c.s[from], wx);
            c.w[from] -= w[x];
            c.n[from] -= 1;
            c.s[to] = add(c.s[to], wx);
            c.w[to] += w[x];
            c.n[to] += 1;
            label[x] = to as u32;
            moves += 1;
        }
        if moves == 0 {
            break;
        }
    }
    passes
}

/// Reassigns every piece of a cluster but its largest to the neighbouring
/// cluster it shares most edges with. Returns the number of vertices moved.
fn fix_disconnected(rings: &Rings, label: &mut [u32], k: usize) -> usize {
    let nv = label.len();
    let mut moved = 0;
    for _round in 0..10 {
        let mut piece = vec![u32::MAX; nv];
        let mut piece_size: Vec<usize> = Vec::new();
        let mut piece_label: Vec<u32> = Vec::new();
        let mut stack = Vec::new();
        for s in 0..nv {
            if piece[s] != u32::MAX {
                continue;
            }
            let id = piece_size.len() as u32;
            piece[s] = id;
            stack.push(s);
            let mut size = 0;
            while let Some(x) = stack.pop() {
                size += 1;
                for &y in rings.ring(x) {
                    if piece[y as usize] == u32::MAX && label[y as usize] == label[s] {
                        piece[y as usize] = id;
                        stack.push(y as usize);
                    }
                }
            }
            piece_size.push(size);
            piece_label.push(label[s]);
        }
        let mut biggest = vec![u32::MAX; k];
        for (p, (&sz, &l)) in piece_size.iter().zip(&piece_label).enumerate() {
            let b = &mut biggest[l as usize];
            if *b == u32::MAX || piece_size[*b as usize] < sz {
                *b = p as u32;
            }
        }
        let mut changed = 0;
        // Votes of each stray piece for its neighbouring clusters.
        let mut votes: HashMap<u32, HashMap<u32, usize>> = HashMap::new();
        for x in 0..nv {
            let p = piece[x];
            if biggest[label[x] as usize] == p {
                continue;
            }
            for &y in rings.ring(x) {
                if label[y as usize] != label[x] {
                    *votes
                        .entry(p)
                        .or_default()
                        .entry(label[y as usize])
                        .or_default() += 1;
                }
            }
        }
        let mut target: HashMap<u32, u32> = HashMap::new();
        for (p, vs) in votes {
            if let Some((&l, _)) = vs.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0))) {
                target.insert(p, l);
            }
        }
        for x in 0..nv {
            if let Some(&l) = target.get(&piece[x]) {
                label[x] = l;
                changed += 1;
            }
        }
        moved += changed;
        if changed == 0 {
            break;
        }
    }
    moved
}

/// Diagnostics of one ACVD run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AcvdReport {
    /// Subdivision levels applied to the input.
    pub subdivisions: usize,
    /// Vertices of the clustered (subdivided) mesh.
    pub samples: usize,
    /// Passes of the energy minimisation.
    pub passes: usize,
    /// Vertices reassigned because their cluster was split in pieces.
    pub reassigned: usize,
    /// Dual triangles before cleaning.
    pub dual_faces: usize,
    /// Clusters with no dual triangle (dropped).
    pub clusters_dropped: usize,
    /// Final number of clusters (the target plus the splits).
    pub clusters: usize,
    /// Rounds of cluster splitting where the dual was not a manifold.
    pub fix_rounds: usize,
    /// Clusters split in those rounds.
    pub clusters_split: usize,
    /// Small pieces (at most 1 % of the vertices) pinched off by the dual and
    /// dropped.
    pub fragments_dropped: usize,
}

/// Remeshes `mesh` into about `target` vertices by ACVD clustering (see the
/// module documentation). The result is a closed, outward-oriented manifold
/// with the Euler characteristic and number of components of the (repaired)
/// input, in the input's units, within 10 % of `target` vertices. Every
/// component gets clusters in proportion to its area, so a component too
/// small for one cluster makes it fail: keep the largest component first
/// ([`keep_largest_component`]) as `prepare_mesh` does.
///
/// Errors: [`PrepareError::TargetOutOfRange`] for a target outside
/// `12..=2_000_000`; [`PrepareError::RemeshFailed`] when the input cannot be
/// repaired into a closed manifold or the clustering does not give a closed
/// manifold of the same topology within 10 % of the target.
pub fn remesh_acvd(mesh: &TriMesh, target: usize) -> Result<TriMesh, PrepareError> {
    remesh_acvd_with_report(mesh, target).map(|(m, _)| m)
}

/// [`remesh_acvd`] with its diagnostics.
pub fn remesh_acvd_with_report(
    mesh: &TriMesh,
    target: usize,
) -> Result<(TriMesh, AcvdReport), PrepareError> {
    check_target(target)?;
    let fail = |reason: String| PrepareError::RemeshFailed {
        method: "acvd",
        reason,
    };
    let topo = Topology::new(mesh);
    let owned;
    let input: &TriMesh = if topo.is_watertight()
        && topo.n_referenced_vertices() == mesh.n_vertices()
    {
        mesh
    } else {
        let (r, _) = repair(mesh)?;
        let t = Topology::new(&r);
        if !t.is_watertight() {
            return Err(fail(format!(
                "the input is not a closed manifold even after repair ({} boundary, {} non-manifold edges)",
                t.n_boundary_edges(),
                t.n_nonmanifold_edges()
            )));
        }
        owned = r;
        &owned
    };
    let in_topo = Topology::new(input);
    let chi = in_topo.euler_number();
    let n_comp = in_topo.n_components();
    let mut rep = AcvdReport::default();

    // Work relative to the area centroid (better conditioned sums).
    let origin = area_centroid(input.vertices(), input.faces()).unwrap_or([0.0; 3]);
    let mut pos: Vec<[f64; 3]> = input.vertices().iter().map(|&p| sub(p, origin)).collect();
    let mut faces = input.faces().to_vec();
    while pos.len() < SAMPLES_PER_CLUSTER * target && 4 * pos.len() <= MAX_SUBDIVIDED_VERTICES {
        let (v2, f2) = subdivide(&pos, &faces);
        pos = v2;
        faces = f2;
        rep.subdivisions += 1;
    }
    let nv = pos.len();
    rep.samples = nv;
    if target > nv {
        return Err(fail(format!(
            "cannot sample {target} clusters from {nv} vertices"
        )));
    }
    // Vertex areas.
    let mut w = vec![0.0; nv];
    for &t in &faces {
        let a = norm(tri_normal2(corners(&pos, t))) / 6.0;
        for &x in &t {
            w[x as usize] += a;
        }
    }
    let rings = Rings::new(nv, &faces);
    let mut edges: Vec<[u32; 2]> = Vec::with_capacity(3 * faces.len() / 2);
    for x in 0..nv {
        for &y in rings.ring(x) {
            if (x as u32) < y {
                edges.push([x as u32, y]);
            }
        }
    }
    let mut label = initial_clusters(&pos, &rings, target);
    let k = target;
    if label.contains(&u32::MAX) {
        return Err(fail(
            "some vertices could not be reached from the seeds".into(),
        ));
    }
    let ext = pos.iter().fold(0.0f64, |m, p| m.max(norm2(*p)));
    let tol = 1e-13 * w.iter().sum::<f64>() * ext.max(f64::MIN_POSITIVE);
    rep.passes = minimise(&pos, &w, &rings, &edges, &mut label, k, tol, MAX_PASSES);
    rep.reassigned = fix_disconnected(&rings, &mut label, k);
    if rep.reassigned > 0 {
        rep.passes += minimise(&pos, &w, &rings, &edges, &mut label, k, tol, MAX_PASSES);
        rep.reassigned += fix_disconnected(&rings, &mut label, k);
    }

    // Dual triangulation; clusters where it is not a manifold (typically
    // thin parts spanned by only two clusters) are split and the clustering
    // resumed, a few rounds at most.
    let mut k = target;
    let max_k = target + target / 16;
    let mut dual;
    loop {
        let (d, problems) = build_dual(&faces, &label, k);
        dual = d;
        if problems.is_empty() || rep.fix_rounds >= MAX_FIX_ROUNDS || k + problems.len() > max_k {
            break;
        }
        rep.fix_rounds += 1;
        rep.clusters_split += problems.len();
        for &c in &problems {
            split_cluster(&pos, &mut label, c, k as u32);
            k += 1;
        }
        rep.reassigned += fix_disconnected(&rings, &mut label, k);
        rep.passes += minimise(&pos, &w, &rings, &edges, &mut label, k, tol, FIX_PASSES);
        rep.reassigned += fix_disconnected(&rings, &mut label, k);
    }
    let c = Clusters::new(k, &pos, &w, &label);
    let proj = SurfaceProjector::new(input.vertices(), input.faces());
    let cv: Vec<[f64; 3]> = (0..k)
        .map(|i| {
            let p = if c.w[i] > 0.0 {
                add(scale(c.s[i], 1.0 / c.w[i]), origin)
            } else {
                origin
            };
            proj.closest(p).map_or(p, |cl| cl.point)
        })
        .collect();
    rep.clusters = k;
    rep.dual_faces = dual.len();
    if dual.is_empty() {
        return Err(fail("the clustering produced no triangle".into()));
    }
    let raw = TriMesh::new(cv, dual)?;
    let used: HashSet<u32> = raw.faces().iter().flatten().copied().collect();
    rep.clusters_dropped = k - used.len();
    let (mut out, _) = repair(&raw)?;
    let t = Topology::new(&out);
    if t.n_components() > n_comp {
        // Tiny fragments pinched off where the clustering could not be fixed.
        let (largest, dropped) = keep_largest_component(&out)?;
        if n_comp == 1 && 100 * (out.n_vertices() - largest.n_vertices()) <= out.n_vertices() {
            rep.fragments_dropped = dropped;
            out = largest;
        }
    }
    let t = Topology::new(&out);
    if !t.is_watertight() {
        return Err(fail(format!(
            "the dual triangulation is not a closed manifold ({} boundary, {} non-manifold edges)",
            t.n_boundary_edges(),
            t.n_nonmanifold_edges()
        )));
    }
    let got = out.n_vertices();
    if 10 * got.abs_diff(target) > target {
        return Err(fail(format!(
            "the dual triangulation has {got} vertices, more than 10 % away from the target {target} (the target is too coarse for the thin parts of this shape)"
        )));
    }
    if t.euler_number() != chi || t.n_components() != n_comp {
        return Err(fail(format!(
            "the dual triangulation changed the topology (Euler characteristic {} → {}, components {} → {})",
            chi,
            t.euler_number(),
            n_comp,
            t.n_components()
        )));
    }
    Ok((out, rep))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::{shapes, signed_volume};

    #[test]
    fn subdivision_keeps_the_surface() {
        let m = shapes::icosphere(1, 1.0);
        let (v, f) = subdivide(m.vertices(), m.faces());
        assert_eq!(f.len(), 4 * m.n_faces());
        let s = TriMesh::new(v, f).unwrap();
        let t = Topology::new(&s);
        assert!(t.is_watertight());
        assert_eq!(t.euler_number(), 2);
        assert!((signed_volume(&s) - signed_volume(&m)).abs() < 1e-12);
    }

    #[test]
    fn rings_are_cycles() {
        let m = shapes::icosphere(2, 1.0);
        let r = Rings::new(m.n_vertices(), m.faces());
        assert!(r.ordered.iter().all(|&o| o));
        // consecutive ring vertices are adjacent
        let t = Topology::new(&m);
        let set: HashSet<[u32; 2]> = t.edges().iter().copied().collect();
        for v in 0..m.n_vertices() {
            let ring = r.ring(v);
            for j in 0..ring.len() {
                let (a, b) = (ring[j], ring[(j + 1) % ring.len()]);
                assert!(set.contains(&[a.min(b), a.max(b)]));
            }
        }
    }

    #[test]
    fn sphere_to_target() {
        let m = shapes::icosphere(3, 1.0);
        for target in [100, 642, 1500] {
            let (r, rep) = remesh_acvd_with_report(&m, target).unwrap();
            let t = Topology::new(&r);
            assert!(t.is_watertight());
            assert_eq!(t.euler_number(), 2);
            let n = r.n_vertices() as f64;
            assert!(
                (n / target as f64 - 1.0).abs() < 0.1,
                "{n} for {target}: {rep:?}"
            );
            assert!(signed_volume(&r) > 0.0);
            for p in r.vertices() {
                assert!((norm(*p) - 1.0).abs() < 0.01);
            }
        }
    }
}
