//! Map refinement: ZoomOut (Melzi et al. 2019, pyFM's `zoomout_refine`)
//! and ICP (pyFM's `icp_refine`), selected by [`Refine`] (the spec's
//! `fm_params['refine']`: `'auto' | 'icp' | (nit, step)`).
//!
//! # ZoomOut
//! From `C` (`k2 × k1`), `nit` times: the point-to-point map `p2p_21` of
//! the current `C`, then `C ← Φ2[:, :k2+step]ᵀ M2 Φ1[p2p_21, :k1+step]`; the
//! result is the final `C` (`(k2 + nit·step) × (k1 + nit·step)`) and the
//! exact point-to-point map of that final `C`.
//!
//! The first and the final nearest-neighbour searches are exact
//! ([`crate::p2p`]). The `nit − 1` intermediate ones are, by default
//! ([`NnSearch::WarmStart`]), a greedy descent on mesh 1's vertex graph
//! started from the previous iteration's match: move to the best vertex of
//! the 1-ring while it is closer in the embedding, and when none is, try the
//! 2-ring before stopping. Between two ZoomOut steps the embedding changes
//! by one coordinate, so the previous match is almost always in the basin of
//! the new nearest neighbour; the descent costs a few dozen distance
//! evaluations per vertex instead of `n1`. [`NnSearch::Exact`] runs the
//! exact search every time (pyFM's behaviour, ~10× slower).
//!
//! # `'auto'` ([`auto_schedule`])
//! Target size `k* = min(100, ⌊n_min / 50⌋)` (at least 50 vertices per
//! eigenfunction; `n_min` the smaller vertex count), capped by the
//! eigenpairs available; growth `g = k* − max(k1, k2)` (none if `g ≤ 0`);
//! `step = ⌈g / 20⌉`, `nit = ⌊g / step⌋` — at most 20 iterations
//! (20 → 100: step 4, 20 iterations). [`required_eigenpairs`] reports
//! `max(k*, k1, k2)` for a mesh of `n` vertices so that the caller can
//! extend `k_eigenvalues`.
//!
//! # Extrinsic refinement ([`refine_extrinsic`])
//! For frames of one sequence (aligned in space), every nearest-neighbour
//! search of the schedule above is made in a joint embedding: the spectral
//! rows scaled by `√(A2/k)` (so that a row has norm ≈ 1) followed by the
//! vertex coordinates scaled by `w/√A2`, mesh 1's coordinates first moved
//! by the mass-weighted rigid fit (Kabsch: rotation + translation, no
//! reflection) of the current point-to-point map onto mesh 2 (`realign`).
//! The functional map is still the projection `Φ2ᵀ M2 Φ1[p2p]`; only the
//! matches see the positions, which removes the residual sliding of a
//! purely spectral map along the surface and any left/right flip left by
//! the fit. `w = 0` is exactly [`refine`].
//!
//! # Deformation polish (`ExtrinsicTerm::polish`)
//! After that schedule (any but [`Refine::None`]), `polish` rounds (default
//! [`EXTRINSIC_POLISH_ITERATIONS`]) of a smooth non-rigid registration: the
//! displacement `d_j = x1[p2p(j)] − x2_j` of every vertex of mesh 2 is
//! low-passed on mesh 2's first `k2` eigenfunctions,
//! `d̃ = Φ2 Φ2ᵀ M2 d` (so rigid motions and smooth bending pass, the
//! one-edge jitter of a spectral match does not), and every vertex of mesh 2
//! is matched to the vertex of mesh 1 nearest to `x2_j + d̃_j` in space,
//! until the map stops changing (an exact k-d tree search, ties to the
//! lowest index: 3–4 % of a recommended run's wall time). The spectral
//! map places a point to within
//! a few edges; this puts it on the vertex under it. `C` is then the
//! projection of the final map. Measured on the camel: at the 153
//! hand-picked correspondences the error falls from 0.024 to 0.015·√area
//! (about one edge, the picking's own uncertainty), and on every known-truth
//! case of `core/engine/benches/fmap_accuracy.rs` it falls too (README).
//!
//! # ICP
//! At fixed size: `p2p_21` of `C` (exact), `C' = Φ2ᵀ M2 Φ1[p2p_21]`, and
//! `C ← U·eye(k2, k1)·Vᵀ` for the SVD `C' = U S Vᵀ` (the nearest
//! orthogonal map), until the point-to-point map stops changing (or
//! `max_iter` iterations); the result's `p2p_21` is that of the final `C`.

use crate::MapsError;
use crate::descriptors::lowpass;
use crate::fit::FunctionalMap;
use crate::kdtree::KdTree3;
use crate::p2p::{
    Rows, basis_rows, check_p2p, embed_rows, embed_rows_f32, nn_exact, p2p_to_fm, p2p_to_fm_rows,
};
use dynmesh_mesh::TriMesh;
use dynmesh_spectral::Eigenpairs;
use faer::Mat;
use rayon::prelude::*;

/// Largest target size of the `'auto'` schedule.
pub const AUTO_MAX_K: usize = 100;
/// Vertices per eigenfunction required by the `'auto'` schedule.
pub const AUTO_VERTICES_PER_EIGENFUNCTION: usize = 50;
/// Most iterations of the `'auto'` schedule.
pub const AUTO_MAX_ITERATIONS: usize = 20;
/// Default iteration cap of ICP.
pub const ICP_MAX_ITERATIONS: usize = 50;

/// The refinement of the spec's `fm_params['refine']`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Refine {
    /// No refinement: the fitted `C` and its point-to-point map.
    None,
    /// ZoomOut with the schedule of [`auto_schedule`] (the default).
    #[default]
    Auto,
    /// ZoomOut with `nit` iterations growing both sizes by `step`.
    ZoomOut {
        /// Iterations.
        nit: usize,
        /// Growth of `k1` and `k2` per iteration.
        step: usize,
    },
    /// ICP at fixed size, at most `max_iter` iterations.
    Icp {
        /// Iteration cap ([`ICP_MAX_ITERATIONS`] by default).
        max_iter: usize,
    },
}

impl std::str::FromStr for Refine {
    type Err = MapsError;
    /// `auto`, `icp`, `none`, or `(nit, step)` / `[nit, step]` / `nit, step`
    /// (ASCII case-insensitive, blanks free).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let lower = t.to_ascii_lowercase();
        match lower.as_str() {
            "auto" => return Ok(Refine::Auto),
            "icp" => {
                return Ok(Refine::Icp {
                    max_iter: ICP_MAX_ITERATIONS,
                });
            }
            "none" | "" => return Ok(Refine::None),
            _ => {}
        }
        let inner = t
            .trim_start_matches(['(', '['])
            .trim_end_matches([')', ']']);
        let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
        let bad = || MapsError::BadParameter {
            name: "refine",
            value: s.to_string(),
            reason: "expected 'auto', 'icp', 'none' or (nit, step)",
        };
        if parts.len() != 2 {
            return Err(bad());
        }
        let nit = parts[0].parse::<usize>().map_err(|_| bad())?;
        let step = parts[1].parse::<usize>().map_err(|_| bad())?;
        Ok(Refine::ZoomOut { nit, step })
    }
}

/// How the intermediate ZoomOut nearest neighbours are searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NnSearch {
    /// Graph descent from the previous match (module doc; the default).
    #[default]
    WarmStart,
    /// Exact search at every iteration.
    Exact,
}

/// Options of [`refine`] / [`zoomout`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RefineOptions {
    /// Intermediate nearest-neighbour search of ZoomOut.
    pub search: NnSearch,
}

/// A refined map: `C`, its exact point-to-point map, and the iterations run.
#[derive(Debug, Clone, PartialEq)]
pub struct RefinedMap {
    /// The final functional map (mesh 1 → mesh 2).
    pub map: FunctionalMap,
    /// `p2p_21[j]`: the vertex of mesh 1 matched to vertex `j` of mesh 2.
    pub p2p_21: Vec<u32>,
    /// Iterations performed.
    pub iterations: usize,
}

/// Target size of the `'auto'` schedule for meshes whose smaller vertex
/// count is `n_min`, before the cap by the eigenpairs available.
pub fn auto_target(n_min: usize) -> usize {
    AUTO_MAX_K.min(n_min / AUTO_VERTICES_PER_EIGENFUNCTION)
}

/// The ZoomOut `(nit, step)` of the `'auto'` rule (module doc) for a map of
/// size `k2 × k1`, `available` eigenpairs (the smaller count of the two
/// meshes) and `n_min` vertices (the smaller mesh). `(0, 1)` means no growth.
pub fn auto_schedule(k1: usize, k2: usize, available: usize, n_min: usize) -> (usize, usize) {
    let target = auto_target(n_min).min(available);
    let k = k1.max(k2);
    if target <= k {
        return (0, 1);
    }
    let g = target - k;
    let step = g.div_ceil(AUTO_MAX_ITERATIONS).max(1);
    (g / step, step)
}

/// Eigenpairs a mesh of `n_vertices` vertices needs for a refinement of a
/// `k2 × k1` map: `max(k1, k2) + nit·step` for ZoomOut,
/// `max(k1, k2, auto_target(n_vertices))` for `'auto'` (computing that many
/// on each mesh of a pair covers the target of the smaller one),
/// `max(k1, k2)` otherwise.
pub fn required_eigenpairs(refine: &Refine, k1: usize, k2: usize, n_vertices: usize) -> usize {
    let k = k1.max(k2);
    match *refine {
        Refine::None | Refine::Icp { .. } => k,
        Refine::Auto => k.max(auto_target(n_vertices)),
        Refine::ZoomOut { nit, step } => k.saturating_add(nit.saturating_mul(step)),
    }
}

/// Vertex adjacency of a mesh, CSR (sorted, without duplicates or self loops).
pub(crate) fn vertex_adjacency(mesh: &TriMesh) -> (Vec<usize>, Vec<u32>) {
    let n = mesh.n_vertices();
    let mut deg = vec![0usize; n + 1];
    for f in mesh.faces() {
        for &v in f {
            deg[v as usize + 1] += 2;
        }
    }
    for i in 0..n {
        deg[i + 1] += deg[i];
    }
    let mut fill = deg.clone();
    let mut items = vec![0u32; deg[n]];
    for f in mesh.faces() {
        for c in 0..3 {
            let v = f[c] as usize;
            for o in [f[(c + 1) % 3], f[(c + 2) % 3]] {
                items[fill[v]] = o;
                fill[v] += 1;
            }
        }
    }
    let mut ptr = vec![0usize; n + 1];
    let mut adj = Vec::with_capacity(items.len() / 2);
    for v in 0..n {
        let s = &mut items[deg[v]..deg[v + 1]];
        s.sort_unstable();
        let mut last = u32::MAX;
        for &o in s.iter() {
            if o != last && o as usize != v {
                adj.push(o);
            }
            last = o;
        }
        ptr[v + 1] = adj.len();
    }
    (ptr, adj)
}

/// The vertices at graph distance exactly 2, CSR (sorted).
pub(crate) fn second_ring(graph: &(Vec<usize>, Vec<u32>)) -> (Vec<usize>, Vec<u32>) {
    let (ptr, adj) = graph;
    let n = ptr.len() - 1;
    let mut out_ptr = vec![0usize; n + 1];
    let mut out = Vec::new();
    let mut mark = vec![usize::MAX; n];
    let mut buf: Vec<u32> = Vec::new();
    for v in 0..n {
        mark[v] = v;
        for &o in &adj[ptr[v]..ptr[v + 1]] {
            mark[o as usize] = v;
        }
        buf.clear();
        for &o in &adj[ptr[v]..ptr[v + 1]] {
            for &o2 in &adj[ptr[o as usize]..ptr[o as usize + 1]] {
                if mark[o2 as usize] != v {
                    mark[o2 as usize] = v;
                    buf.push(o2);
                }
            }
        }
        buf.sort_unstable();
        out.extend_from_slice(&buf);
        out_ptr[v + 1] = out.len();
    }
    (out_ptr, out)
}

/// The graphs of the warm-started search: 1-ring and exact 2-ring.
pub(crate) struct SearchGraph {
    ring1: (Vec<usize>, Vec<u32>),
    ring2: (Vec<usize>, Vec<u32>),
}

impl SearchGraph {
    pub(crate) fn new(mesh: &TriMesh) -> Self {
        let ring1 = vertex_adjacency(mesh);
        let ring2 = second_ring(&ring1);
        Self { ring1, ring2 }
    }
}

/// `‖a − b‖²` in `f32`, lane-wise (vectorises).
#[inline]
fn sqdist32(a: &[f32], b: &[f32]) -> f32 {
    const L: usize = 8;
    let mut acc = [0f32; L];
    let ca = a.chunks_exact(L);
    let cb = b.chunks_exact(L);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..L {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    let mut s: f32 = acc.iter().sum();
    for (x, y) in ra.iter().zip(rb) {
        s += (x - y) * (x - y);
    }
    s
}

/// Greedy descent on the graph of the points from `init` (module doc), in
/// `f32`: `points` is `n1 × dim` row-major (stride `dim`), `queries`
/// `n2 × ≥dim` row-major with stride `qstride`.
fn nn_descent(
    points: &[f32],
    dim: usize,
    queries: &[f32],
    qstride: usize,
    graph: &SearchGraph,
    init: &[u32],
) -> Vec<u32> {
    let (ptr, adj) = &graph.ring1;
    let (ptr2, adj2) = &graph.ring2;
    let row = |i: usize| &points[i * dim..(i + 1) * dim];
    init.par_iter()
        .enumerate()
        .map(|(j, &start)| {
            let q = &queries[j * qstride..j * qstride + dim];
            let mut cur = start as usize;
            let mut dc = sqdist32(q, row(cur));
            loop {
                let mut best = cur;
                let mut db = dc;
                for &o in &adj[ptr[cur]..ptr[cur + 1]] {
                    let d = sqdist32(q, row(o as usize));
                    if d < db || (d == db && (o as usize) < best) {
                        db = d;
                        best = o as usize;
                    }
                }
                if best == cur {
                    // Stuck in the 1-ring: look one ring further.
                    for &o2 in &adj2[ptr2[cur]..ptr2[cur + 1]] {
                        let d = sqdist32(q, row(o2 as usize));
                        if d < db || (d == db && (o2 as usize) < best) {
                            db = d;
                            best = o2 as usize;
                        }
                    }
                    if best == cur {
                        break;
                    }
                }
                cur = best;
                dc = db;
            }
            cur as u32
        })
        .collect()
}

fn check_sizes(
    c: &FunctionalMap,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
    mesh1: &TriMesh,
) -> Result<(), MapsError> {
    c.check()?;
    if mesh1.n_vertices() != ep1.n {
        return Err(MapsError::LengthMismatch {
            what: "mesh 1 vertices vs eigenpairs rows",
            expected: ep1.n,
            got: mesh1.n_vertices(),
        });
    }
    if ep2.mass.len() != ep2.n {
        return Err(MapsError::LengthMismatch {
            what: "mass of mesh 2",
            expected: ep2.n,
            got: ep2.mass.len(),
        });
    }
    Ok(())
}

/// ZoomOut from `c` with `nit` iterations of growth `step` (module doc).
/// `mesh1` (the source) provides the vertex graph of the warm-started
/// search. Errors: fewer than `k + nit·step` eigenpairs on either mesh,
/// inconsistent sizes.
pub fn zoomout(
    c: &FunctionalMap,
    mesh1: &TriMesh,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
    nit: usize,
    step: usize,
    opts: &RefineOptions,
) -> Result<RefinedMap, MapsError> {
    check_sizes(c, ep1, ep2, mesh1)?;
    let grow = nit.checked_mul(step).ok_or(MapsError::BadParameter {
        name: "refine",
        value: format!("({nit}, {step})"),
        reason: "nit·step overflows",
    })?;
    let kmax1 = c.k1.saturating_add(grow);
    let kmax2 = c.k2.saturating_add(grow);
    if ep1.k < kmax1 {
        return Err(MapsError::TooFewEigenpairs {
            what: "ZoomOut (mesh 1)",
            needed: kmax1,
            got: ep1.k,
        });
    }
    if ep2.k < kmax2 {
        return Err(MapsError::TooFewEigenpairs {
            what: "ZoomOut (mesh 2)",
            needed: kmax2,
            got: ep2.k,
        });
    }
    let phi1 = basis_rows(ep1, kmax1)?;
    let phi2 = basis_rows(ep2, kmax2)?;
    let (n1, n2) = (ep1.n, ep2.n);
    let warm = opts.search == NnSearch::WarmStart && nit > 1;
    let graph = if warm {
        Some(SearchGraph::new(mesh1))
    } else {
        None
    };
    let phi1_32: Vec<f32> = if warm {
        phi1.iter().map(|&x| x as f32).collect()
    } else {
        Vec::new()
    };
    let phi2_32: Vec<f32> = if warm {
        phi2.iter().map(|&x| x as f32).collect()
    } else {
        Vec::new()
    };
    let mut cur = c.clone();
    let mut p2p: Vec<u32> = Vec::new();
    for it in 0..nit {
        p2p = match &graph {
            Some(g) if it > 0 => {
                let e = embed_rows_f32(&cur, &phi1_32, n1, kmax1);
                nn_descent(&e, cur.k2, &phi2_32, kmax2, g, &p2p)
            }
            _ => {
                let e = embed_rows(&cur, &phi1, n1, kmax1);
                nn_exact(
                    Rows {
                        data: &e,
                        n: n1,
                        dim: cur.k2,
                        stride: cur.k2,
                    },
                    Rows {
                        data: &phi2,
                        n: n2,
                        dim: cur.k2,
                        stride: kmax2,
                    },
                )
            }
        };
        cur = p2p_to_fm_rows(&p2p, &phi1, kmax1, cur.k1 + step, ep2, cur.k2 + step);
    }
    let e = embed_rows(&cur, &phi1, n1, kmax1);
    let p2p = nn_exact(
        Rows {
            data: &e,
            n: n1,
            dim: cur.k2,
            stride: cur.k2,
        },
        Rows {
            data: &phi2,
            n: n2,
            dim: cur.k2,
            stride: kmax2,
        },
    );
    check_p2p(&p2p, n1, n2)?;
    Ok(RefinedMap {
        map: cur,
        p2p_21: p2p,
        iterations: nit,
    })
}

/// `U · eye(k2, k1) · Vᵀ` for the SVD of `c`.
fn nearest_orthogonal(c: &FunctionalMap) -> Result<FunctionalMap, MapsError> {
    let (k1, k2) = (c.k1, c.k2);
    let m = Mat::<f64>::from_fn(k2, k1, |i, j| c.c[i + k2 * j]);
    let svd = m
        .svd()
        .map_err(|_| MapsError::Solver("SVD of the functional map did not converge"))?;
    let (u, v) = (svd.U(), svd.V());
    let r = k1.min(k2);
    let mut out = vec![0.0; k2 * k1];
    for j in 0..k1 {
        for i in 0..k2 {
            out[i + k2 * j] = (0..r).map(|t| u[(i, t)] * v[(j, t)]).sum();
        }
    }
    Ok(FunctionalMap { k1, k2, c: out })
}

/// ICP refinement at fixed size (module doc).
pub fn icp(
    c: &FunctionalMap,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
    max_iter: usize,
) -> Result<RefinedMap, MapsError> {
    c.check()?;
    let phi1 = basis_rows(ep1, c.k1)?;
    let phi2 = basis_rows(ep2, c.k2)?;
    let (n1, n2) = (ep1.n, ep2.n);
    let nn = |m: &FunctionalMap| {
        let e = embed_rows(m, &phi1, n1, m.k1);
        nn_exact(
            Rows {
                data: &e,
                n: n1,
                dim: m.k2,
                stride: m.k2,
            },
            Rows {
                data: &phi2,
                n: n2,
                dim: m.k2,
                stride: m.k2,
            },
        )
    };
    let mut cur = c.clone();
    let mut p2p = nn(&cur);
    let mut iterations = 0;
    for _ in 0..max_iter {
        let proj = p2p_to_fm_rows(&p2p, &phi1, c.k1, c.k1, ep2, c.k2);
        cur = nearest_orthogonal(&proj)?;
        iterations += 1;
        let next = nn(&cur);
        let same = next == p2p;
        p2p = next;
        if same {
            break;
        }
    }
    Ok(RefinedMap {
        map: cur,
        p2p_21: p2p,
        iterations,
    })
}

/// Refines `c` as `refine` says (module doc) and returns the final map with
/// its exact point-to-point map. `mesh1` is the source mesh (its vertex
/// graph serves the warm-started search).
pub fn refine(
    c: &FunctionalMap,
    mesh1: &TriMesh,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
    refine: &Refine,
    opts: &RefineOptions,
) -> Result<RefinedMap, MapsError> {
    match *refine {
        Refine::None => zoomout(c, mesh1, ep1, ep2, 0, 1, opts),
        Refine::ZoomOut { nit, step } => zoomout(c, mesh1, ep1, ep2, nit, step, opts),
        Refine::Auto => {
            let (nit, step) = auto_schedule(c.k1, c.k2, ep1.k.min(ep2.k), ep1.n.min(ep2.n));
            zoomout(c, mesh1, ep1, ep2, nit, step, opts)
        }
        Refine::Icp { max_iter } => icp(c, ep1, ep2, max_iter),
    }
}

/// Default weight of the aligned coordinates in the joint embedding of
/// [`refine_extrinsic`] (module doc, "Extrinsic refinement"). On the
/// known-truth checks of `core/engine/benches/fmap_accuracy.rs` it cuts the
/// error of a smoothly deformed copy of a camel frame from 0.0036 to 0.0016
/// and of a remeshed copy from 0.014 to 0.008 (per √area) and leaves the
/// consecutive camel frames as intrinsic as before; larger weights pull
/// the map towards the 3-D nearest vertex.
pub const EXTRINSIC_DEFAULT_WEIGHT: f64 = 1.0;

/// Default rounds of the deformation polish of [`refine_extrinsic`]
/// (module doc); the camel pairs settle in 3–5.
pub const EXTRINSIC_POLISH_ITERATIONS: usize = 5;

/// The extrinsic term of [`refine_extrinsic`]: how much the aligned vertex
/// coordinates weigh in the nearest-neighbour searches of the refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtrinsicTerm {
    /// Weight `w` of the coordinates (relative to √area) against the
    /// spectral rows (relative to `√(k/area)`); `0` disables the term (the
    /// result is then exactly [`refine`]'s). Default
    /// [`EXTRINSIC_DEFAULT_WEIGHT`].
    pub weight: f64,
    /// Re-align mesh 1 rigidly onto mesh 2 (mass-weighted Kabsch fit of the
    /// current point-to-point map, rotation + translation, no reflection)
    /// before every search (default `true`). Off, the frames are used as
    /// given.
    pub realign: bool,
    /// Most rounds of the deformation polish after the schedule (module
    /// doc; default [`EXTRINSIC_POLISH_ITERATIONS`], `0` = none). Not run
    /// when `weight == 0` or with [`Refine::None`].
    pub polish: usize,
}

impl Default for ExtrinsicTerm {
    fn default() -> Self {
        Self {
            weight: EXTRINSIC_DEFAULT_WEIGHT,
            realign: true,
            polish: EXTRINSIC_POLISH_ITERATIONS,
        }
    }
}

/// The deformation polish (module doc): at most `rounds` rounds starting
/// from `p2p_21`, the displacement low-passed on the first `k2`
/// eigenfunctions of mesh 2. Returns the final map and the rounds run.
fn polish_extrinsic(
    mut p2p: Vec<u32>,
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    ep2: &Eigenpairs,
    k2: usize,
    rounds: usize,
) -> Result<(Vec<u32>, usize), MapsError> {
    let (x1, x2) = (mesh1.vertices(), mesh2.vertices());
    let n2 = x2.len();
    check_p2p(&p2p, x1.len(), n2)?;
    let tree = KdTree3::new(x1);
    let mut done = 0;
    let mut d = vec![0.0; 3 * n2];
    for _ in 0..rounds {
        // d (n2 × 3, column-major), then Φ2 Φ2ᵀ M2 d.
        for (j, (&i, y)) in p2p.iter().zip(x2).enumerate() {
            let x = x1[i as usize];
            for t in 0..3 {
                d[j + n2 * t] = x[t] - y[t];
            }
        }
        let smooth = lowpass(&d, &ep2.vectors, &ep2.mass, k2)?;
        let queries: Vec<[f64; 3]> = x2
            .iter()
            .enumerate()
            .map(|(j, y)| std::array::from_fn(|t| y[t] + smooth[j + n2 * t]))
            .collect();
        if queries.iter().flatten().any(|q| !q.is_finite()) {
            return Err(MapsError::NonFinite("deformation polish"));
        }
        let next = tree.nearest_all(&queries);
        done += 1;
        let same = next == p2p;
        p2p = next;
        if same {
            break;
        }
    }
    Ok((p2p, done))
}

/// The joint (spectral + aligned coordinates) embedding of both meshes.
struct Joint<'a> {
    x1: &'a [[f64; 3]],
    x2: &'a [[f64; 3]],
    mass2: &'a [f64],
    area2: f64,
    /// `w / √area2`.
    wx: f64,
    realign: bool,
    rot: [[f64; 3]; 3],
    tr: [f64; 3],
}

impl<'a> Joint<'a> {
    fn new(
        mesh1: &'a TriMesh,
        mesh2: &'a TriMesh,
        ep2: &'a Eigenpairs,
        term: &ExtrinsicTerm,
    ) -> Result<Self, MapsError> {
        if !(term.weight.is_finite() && term.weight >= 0.0) {
            return Err(MapsError::BadParameter {
                name: "extrinsic weight",
                value: term.weight.to_string(),
                reason: "expected a finite number ≥ 0",
            });
        }
        if mesh2.n_vertices() != ep2.n {
            return Err(MapsError::LengthMismatch {
                what: "mesh 2 vertices vs eigenpairs rows",
                expected: ep2.n,
                got: mesh2.n_vertices(),
            });
        }
        let area2: f64 = ep2.mass.iter().sum();
        if !(area2.is_finite() && area2 > 0.0) {
            return Err(MapsError::BadParameter {
                name: "mass of mesh 2",
                value: area2.to_string(),
                reason: "the total area must be positive",
            });
        }
        Ok(Self {
            x1: mesh1.vertices(),
            x2: mesh2.vertices(),
            mass2: &ep2.mass,
            area2,
            wx: term.weight / area2.sqrt(),
            realign: term.realign,
            rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            tr: [0.0; 3],
        })
    }

    /// `n × (k + 3)` row-major: `√(area2/k)·spec_i, wx·x_i` (`x` moved by
    /// the current rigid alignment when `moved`).
    fn rows(&self, spec: &[f64], stride: usize, k: usize, x: &[[f64; 3]], moved: bool) -> Vec<f64> {
        let n = x.len();
        let d = k + 3;
        let s = (self.area2 / k.max(1) as f64).sqrt();
        let mut out = vec![0.0; n * d];
        out.par_chunks_mut(d).enumerate().for_each(|(i, r)| {
            for (o, &v) in r[..k].iter_mut().zip(&spec[i * stride..i * stride + k]) {
                *o = s * v;
            }
            let p = x[i];
            let q = if moved {
                let m = &self.rot;
                [0, 1, 2].map(|a| m[a][0] * p[0] + m[a][1] * p[1] + m[a][2] * p[2] + self.tr[a])
            } else {
                p
            };
            for a in 0..3 {
                r[k + a] = self.wx * q[a];
            }
        });
        out
    }

    /// Mass-weighted rigid fit `x2_j ≈ R x1_{p2p[j]} + t` (proper rotation).
    fn fit_rigid(&mut self, p2p: &[u32]) -> Result<(), MapsError> {
        if !self.realign {
            return Ok(());
        }
        let (mut c1, mut c2, mut wsum) = ([0.0; 3], [0.0; 3], 0.0);
        for (j, &i) in p2p.iter().enumerate() {
            let w = self.mass2[j];
            let (a, b) = (self.x1[i as usize], self.x2[j]);
            for t in 0..3 {
                c1[t] += w * a[t];
                c2[t] += w * b[t];
            }
            wsum += w;
        }
        for t in 0..3 {
            c1[t] /= wsum;
            c2[t] /= wsum;
        }
        let mut h = [[0.0; 3]; 3];
        for (j, &i) in p2p.iter().enumerate() {
            let w = self.mass2[j];
            let (a, b) = (self.x1[i as usize], self.x2[j]);
            for r in 0..3 {
                for c in 0..3 {
                    h[r][c] += w * (a[r] - c1[r]) * (b[c] - c2[c]);
                }
            }
        }
        let m = Mat::<f64>::from_fn(3, 3, |r, c| h[r][c]);
        let svd = m
            .svd()
            .map_err(|_| MapsError::Solver("SVD of the rigid alignment did not converge"))?;
        let (u, v) = (svd.U(), svd.V());
        // R = V diag(1, 1, d) Uᵀ, d = sign det(V Uᵀ).
        let mut r0 = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                r0[a][b] = (0..3).map(|t| v[(a, t)] * u[(b, t)]).sum();
            }
        }
        let det = r0[0][0] * (r0[1][1] * r0[2][2] - r0[1][2] * r0[2][1])
            - r0[0][1] * (r0[1][0] * r0[2][2] - r0[1][2] * r0[2][0])
            + r0[0][2] * (r0[1][0] * r0[2][1] - r0[1][1] * r0[2][0]);
        let dsign = if det < 0.0 { -1.0 } else { 1.0 };
        let mut rot = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                rot[a][b] = v[(a, 0)] * u[(b, 0)]
                    + v[(a, 1)] * u[(b, 1)]
                    + dsign * v[(a, 2)] * u[(b, 2)];
            }
        }
        if rot.iter().flatten().any(|x| !x.is_finite()) {
            return Ok(());
        }
        let tr = [0, 1, 2].map(|a| c2[a] - (rot[a][0] * c1[0] + rot[a][1] * c1[1] + rot[a][2] * c1[2]));
        self.rot = rot;
        self.tr = tr;
        Ok(())
    }
}

/// The point-to-point map of `c` in the joint embedding (exact search, or
/// the graph descent from `init`).
#[allow(clippy::too_many_arguments)]
fn joint_p2p(
    joint: &Joint<'_>,
    c: &FunctionalMap,
    phi1: &[f64],
    stride1: usize,
    phi2: &[f64],
    stride2: usize,
    descent: Option<(&SearchGraph, &[u32])>,
) -> Vec<u32> {
    let (n1, n2) = (joint.x1.len(), joint.x2.len());
    let e = embed_rows(c, phi1, n1, stride1);
    let src = joint.rows(&e, c.k2, c.k2, joint.x1, true);
    let tgt = joint.rows(phi2, stride2, c.k2, joint.x2, false);
    let d = c.k2 + 3;
    match descent {
        Some((g, init)) => {
            let s32: Vec<f32> = src.iter().map(|&x| x as f32).collect();
            let t32: Vec<f32> = tgt.iter().map(|&x| x as f32).collect();
            nn_descent(&s32, d, &t32, d, g, init)
        }
        None => nn_exact(
            Rows {
                data: &src,
                n: n1,
                dim: d,
                stride: d,
            },
            Rows {
                data: &tgt,
                n: n2,
                dim: d,
                stride: d,
            },
        ),
    }
}

/// ZoomOut whose nearest-neighbour searches are made in the joint
/// embedding `[√(A2/k)·CΦ1ᵀ, (w/√A2)·(R x1 + t)]` vs
/// `[√(A2/k)·Φ2ᵀ, (w/√A2)·x2]` (module doc, "Extrinsic refinement");
/// `nit = 0` gives the joint point-to-point map of `c` itself.
#[allow(clippy::too_many_arguments)]
pub fn zoomout_extrinsic(
    c: &FunctionalMap,
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
    nit: usize,
    step: usize,
    opts: &RefineOptions,
    term: &ExtrinsicTerm,
) -> Result<RefinedMap, MapsError> {
    check_sizes(c, ep1, ep2, mesh1)?;
    let mut joint = Joint::new(mesh1, mesh2, ep2, term)?;
    let grow = nit.checked_mul(step).ok_or(MapsError::BadParameter {
        name: "refine",
        value: format!("({nit}, {step})"),
        reason: "nit·step overflows",
    })?;
    let kmax1 = c.k1.saturating_add(grow);
    let kmax2 = c.k2.saturating_add(grow);
    if ep1.k < kmax1 {
        return Err(MapsError::TooFewEigenpairs {
            what: "ZoomOut (mesh 1)",
            needed: kmax1,
            got: ep1.k,
        });
    }
    if ep2.k < kmax2 {
        return Err(MapsError::TooFewEigenpairs {
            what: "ZoomOut (mesh 2)",
            needed: kmax2,
            got: ep2.k,
        });
    }
    let phi1 = basis_rows(ep1, kmax1)?;
    let phi2 = basis_rows(ep2, kmax2)?;
    let graph = (opts.search == NnSearch::WarmStart && nit > 1).then(|| SearchGraph::new(mesh1));
    let mut cur = c.clone();
    let mut p2p = joint_p2p(&joint, &cur, &phi1, kmax1, &phi2, kmax2, None);
    if joint.realign {
        joint.fit_rigid(&p2p)?;
        p2p = joint_p2p(&joint, &cur, &phi1, kmax1, &phi2, kmax2, None);
    }
    for it in 0..nit {
        cur = p2p_to_fm_rows(&p2p, &phi1, kmax1, cur.k1 + step, ep2, cur.k2 + step);
        joint.fit_rigid(&p2p)?;
        let descent = match &graph {
            Some(g) if it + 1 < nit => Some((g, p2p.as_slice())),
            _ => None,
        };
        p2p = joint_p2p(&joint, &cur, &phi1, kmax1, &phi2, kmax2, descent);
    }
    check_p2p(&p2p, ep1.n, ep2.n)?;
    Ok(RefinedMap {
        map: cur,
        p2p_21: p2p,
        iterations: nit,
    })
}

/// ICP at fixed size with the searches in the joint embedding.
#[allow(clippy::too_many_arguments)]
fn icp_extrinsic(
    c: &FunctionalMap,
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
    max_iter: usize,
    term: &ExtrinsicTerm,
) -> Result<RefinedMap, MapsError> {
    check_sizes(c, ep1, ep2, mesh1)?;
    let mut joint = Joint::new(mesh1, mesh2, ep2, term)?;
    let phi1 = basis_rows(ep1, c.k1)?;
    let phi2 = basis_rows(ep2, c.k2)?;
    let mut cur = c.clone();
    let mut p2p = joint_p2p(&joint, &cur, &phi1, c.k1, &phi2, c.k2, None);
    let mut iterations = 0;
    for _ in 0..max_iter {
        let proj = p2p_to_fm_rows(&p2p, &phi1, c.k1, c.k1, ep2, c.k2);
        cur = nearest_orthogonal(&proj)?;
        joint.fit_rigid(&p2p)?;
        iterations += 1;
        let next = joint_p2p(&joint, &cur, &phi1, c.k1, &phi2, c.k2, None);
        let same = next == p2p;
        p2p = next;
        if same {
            break;
        }
    }
    Ok(RefinedMap {
        map: cur,
        p2p_21: p2p,
        iterations,
    })
}

/// [`refine`] with the extrinsic term (module doc, "Extrinsic
/// refinement"): the same schedule (`'auto'`, `(nit, step)`, `'icp'`,
/// `none`), every nearest-neighbour search made in the joint embedding of
/// the spectral rows and the aligned vertex coordinates of both meshes
/// (the frames of a sequence are aligned). `term.weight == 0` is exactly
/// [`refine`]. The result's `p2p_21` is the joint map of the final `C`
/// (not the purely spectral one).
#[allow(clippy::too_many_arguments)]
pub fn refine_extrinsic(
    c: &FunctionalMap,
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
    refine_choice: &Refine,
    opts: &RefineOptions,
    term: &ExtrinsicTerm,
) -> Result<RefinedMap, MapsError> {
    if term.weight == 0.0 {
        return refine(c, mesh1, ep1, ep2, refine_choice, opts);
    }
    let scheduled = match *refine_choice {
        Refine::None => zoomout_extrinsic(c, mesh1, mesh2, ep1, ep2, 0, 1, opts, term),
        Refine::ZoomOut { nit, step } => {
            zoomout_extrinsic(c, mesh1, mesh2, ep1, ep2, nit, step, opts, term)
        }
        Refine::Auto => {
            let (nit, step) = auto_schedule(c.k1, c.k2, ep1.k.min(ep2.k), ep1.n.min(ep2.n));
            zoomout_extrinsic(c, mesh1, mesh2, ep1, ep2, nit, step, opts, term)
        }
        Refine::Icp { max_iter } => icp_extrinsic(c, mesh1, mesh2, ep1, ep2, max_iter, term),
    }?;
    // No refinement asked, no polish: 'none' keeps the fitted C.
    if term.polish == 0 || *refine_choice == Refine::None {
        return Ok(scheduled);
    }
    let RefinedMap {
        map,
        p2p_21,
        iterations,
    } = scheduled;
    let (p2p, rounds) = polish_extrinsic(p2p_21, mesh1, mesh2, ep2, map.k2, term.polish)?;
    Ok(RefinedMap {
        map: p2p_to_fm(&p2p, ep1, map.k1, ep2, map.k2)?,
        p2p_21: p2p,
        iterations: iterations + rounds,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fit::{FitWeights, MapSide, fit_functional_map};
    use crate::p2p::fm_to_p2p;
    use crate::fixtures::{camel, deformed, mean_error, permutation, permuted};
    use crate::{DescriptorParams, DescriptorSpec, compute_descriptors};
    use dynmesh_spectral::{EigenOptions, eigenpairs};

    #[test]
    fn schedules_and_parsing() {
        assert_eq!(auto_schedule(20, 20, 100, 5000), (20, 4));
        assert_eq!(auto_schedule(20, 20, 200, 5000), (20, 4));
        assert_eq!(auto_schedule(20, 20, 60, 5000), (20, 2));
        assert_eq!(auto_schedule(30, 20, 100, 5000), (17, 4));
        assert_eq!(auto_schedule(20, 20, 100, 642), (0, 1));
        assert_eq!(auto_schedule(10, 10, 100, 1500), (20, 1));
        assert_eq!(
            required_eigenpairs(&Refine::ZoomOut { nit: 8, step: 10 }, 20, 15, 5000),
            100
        );
        assert_eq!(required_eigenpairs(&Refine::Auto, 20, 20, 5000), 100);
        assert_eq!(required_eigenpairs(&Refine::Auto, 20, 20, 1500), 30);
        assert_eq!(required_eigenpairs(&Refine::Auto, 20, 20, 642), 20);
        assert_eq!(required_eigenpairs(&Refine::Auto, 120, 20, 5000), 120);
        assert_eq!(
            required_eigenpairs(&Refine::Icp { max_iter: 5 }, 20, 30, 5000),
            30
        );
        assert_eq!("auto".parse::<Refine>().unwrap(), Refine::Auto);
        assert_eq!(
            " ICP ".parse::<Refine>().unwrap(),
            Refine::Icp {
                max_iter: ICP_MAX_ITERATIONS
            }
        );
        assert_eq!(
            "(10, 2)".parse::<Refine>().unwrap(),
            Refine::ZoomOut { nit: 10, step: 2 }
        );
        assert_eq!(
            "[4,5]".parse::<Refine>().unwrap(),
            Refine::ZoomOut { nit: 4, step: 5 }
        );
        assert!("(1, 2, 3)".parse::<Refine>().is_err());
        assert!("zoom".parse::<Refine>().is_err());
    }

    #[test]
    fn zoomout_and_icp_keep_the_identity_of_a_camel_frame() {
        let mesh = camel(0);
        let ep = eigenpairs(&mesh, 40, &EigenOptions::default()).unwrap();
        let id: Vec<u32> = (0..ep.n as u32).collect();
        for search in [NnSearch::WarmStart, NnSearch::Exact] {
            let r = zoomout(
                &FunctionalMap::identity(20, 20),
                &mesh,
                &ep,
                &ep,
                4,
                5,
                &RefineOptions { search },
            )
            .unwrap();
            assert_eq!((r.map.k2, r.map.k1), (40, 40));
            assert_eq!(r.p2p_21, id);
            let err = r
                .map
                .c
                .iter()
                .zip(&FunctionalMap::identity(40, 40).c)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-9, "{err}");
        }
        // ICP from a perturbed identity converges back to it.
        let mut c = FunctionalMap::identity(15, 15);
        c.c[1 + 15 * 2] = 0.2;
        c.c[5 + 15 * 5] = 0.8;
        let r = icp(&c, &ep, &ep, 20).unwrap();
        assert_eq!(r.p2p_21, id);
        assert!(r.iterations <= 10, "icp iterations {}", r.iterations);
        assert!(
            r.map
                .c
                .iter()
                .zip(&FunctionalMap::identity(15, 15).c)
                .all(|(a, b)| (a - b).abs() < 1e-9)
        );
        assert!(zoomout(&c, &mesh, &ep, &ep, 6, 5, &RefineOptions::default()).is_err());
    }

    #[test]
    fn shuffled_deformed_camel_is_recovered() {
        let m1 = camel(0);
        let perm = permutation(m1.n_vertices(), 42);
        let m2 = permuted(&deformed(&m1, 0.03), &perm);
        let ep1 = eigenpairs(&m1, 60, &EigenOptions::default()).unwrap();
        let ep2 = eigenpairs(&m2, 60, &EigenOptions::default()).unwrap();
        let spec = DescriptorSpec::parse("0.6*WKS+0.4*MKS").unwrap();
        let params = DescriptorParams {
            n_descr: 100,
            subsample_step: 4,
            ..Default::default()
        };
        let d1 = compute_descriptors(&m1, &ep1, &spec, &params).unwrap();
        let d2 = compute_descriptors(&m2, &ep2, &spec, &params).unwrap();
        let k = 20;
        let c = fit_functional_map(
            MapSide {
                mesh: &m1,
                eigenpairs: &ep1,
                k,
                descriptors: &d1.data,
            },
            MapSide {
                mesh: &m2,
                eigenpairs: &ep2,
                k,
                descriptors: &d2.data,
            },
            &FitWeights::default(),
        )
        .unwrap();
        let e_fit = mean_error(&m1, &fm_to_p2p(&c, &ep1, &ep2).unwrap(), &perm);
        let warm = zoomout(&c, &m1, &ep1, &ep2, 20, 2, &RefineOptions::default()).unwrap();
        let exact = zoomout(
            &c,
            &m1,
            &ep1,
            &ep2,
            20,
            2,
            &RefineOptions {
                search: NnSearch::Exact,
            },
        )
        .unwrap();
        let e_warm = mean_error(&m1, &warm.p2p_21, &perm);
        let e_exact = mean_error(&m1, &exact.p2p_21, &perm);
        assert!(
            e_fit < 0.05 && e_warm < 0.01 && e_exact < 0.01,
            "fit {e_fit}, zoomout warm {e_warm}, exact {e_exact}"
        );
        assert!(
            e_warm < e_fit && e_warm < 1.5 * e_exact + 1e-3,
            "fit {e_fit}, warm {e_warm}, exact {e_exact}"
        );
        // The final map is the exact point-to-point map of the final C.
        assert_eq!(warm.p2p_21, fm_to_p2p(&warm.map, &ep1, &ep2).unwrap());
        // ICP at fixed size does not make it worse.
        let r = icp(&c, &ep1, &ep2, ICP_MAX_ITERATIONS).unwrap();
        assert!(mean_error(&m1, &r.p2p_21, &perm) < e_fit * 1.05);
        // The extrinsic term: weight 0 is plain ZoomOut; the default weight
        // removes most of the remaining error, also after a rigid motion of
        // mesh 2 (the re-alignment undoes it; the eigenpairs do not change).
        let zo = Refine::ZoomOut { nit: 20, step: 2 };
        let opts = RefineOptions::default();
        let off = ExtrinsicTerm {
            weight: 0.0,
            ..Default::default()
        };
        let run = |m2: &TriMesh, term: &ExtrinsicTerm| {
            refine_extrinsic(&c, &m1, m2, &ep1, &ep2, &zo, &opts, term)
        };
        let plain = run(&m2, &off).unwrap();
        assert_eq!(plain.p2p_21, warm.p2p_21);
        let ext = run(&m2, &ExtrinsicTerm::default()).unwrap();
        let e_ext = mean_error(&m1, &ext.p2p_21, &perm);
        assert!(e_ext < 0.7 * e_warm, "extrinsic {e_ext}, zoomout {e_warm}");
        // The deformation polish puts the matches on the vertices under
        // them: without it the error is larger; its C is the projection of
        // its point-to-point map.
        let unpolished = ExtrinsicTerm {
            polish: 0,
            ..Default::default()
        };
        let raw = run(&m2, &unpolished).unwrap();
        let e_raw = mean_error(&m1, &raw.p2p_21, &perm);
        assert!(e_ext < 0.8 * e_raw, "polished {e_ext}, unpolished {e_raw}");
        assert!(
            ext.iterations > raw.iterations
                && ext.iterations <= raw.iterations + EXTRINSIC_POLISH_ITERATIONS
        );
        // 'none' is no refinement: the fitted C, and no polish.
        let none = refine_extrinsic(
            &c,
            &m1,
            &m2,
            &ep1,
            &ep2,
            &Refine::None,
            &opts,
            &ExtrinsicTerm::default(),
        )
        .unwrap();
        assert_eq!((&none.map, none.iterations), (&c, 0));
        assert_eq!(
            ext.map,
            p2p_to_fm(&ext.p2p_21, &ep1, ext.map.k1, &ep2, ext.map.k2).unwrap()
        );
        let (ca, sa) = (0.5f64.cos(), 0.5f64.sin());
        let moved: Vec<[f64; 3]> = m2
            .vertices()
            .iter()
            .map(|p| {
                [
                    ca * p[0] - sa * p[1] + 0.3,
                    sa * p[0] + ca * p[1] - 0.1,
                    p[2] + 0.2,
                ]
            })
            .collect();
        let m2_moved = m2.with_vertices(moved).unwrap();
        let ext_moved = run(&m2_moved, &ExtrinsicTerm::default()).unwrap();
        let e_moved = mean_error(&m1, &ext_moved.p2p_21, &perm);
        assert!(e_moved < e_warm, "moved: extrinsic {e_moved}, zoomout {e_warm}");
        let nan = ExtrinsicTerm {
            weight: f64::NAN,
            ..Default::default()
        };
        assert!(run(&m2, &nan).is_err());
        // The ground-truth map is a fixed point of ZoomOut's projection, up to the basis truncation.
        let truth: Vec<u32> = perm.iter().map(|&i| i as u32).collect();
        let ct = p2p_to_fm(&truth, &ep1, 40, &ep2, 40).unwrap();
        let back = fm_to_p2p(&ct, &ep1, &ep2).unwrap();
        assert!(mean_error(&m1, &back, &perm) < 0.01);
    }
}
