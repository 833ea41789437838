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
//! `max(100, k1, k2)` for it so that the caller can extend `k_eigenvalues`.
//!
//! # ICP
//! At fixed size: `p2p_21` of `C` (exact), `C' = Φ2ᵀ M2 Φ1[p2p_21]`, and
//! `C ← U·eye(k2, k1)·Vᵀ` for the SVD `C' = U S Vᵀ` (the nearest
//! orthogonal map), until the point-to-point map stops changing (or
//! `max_iter` iterations); the result's `p2p_21` is that of the final `C`.

use crate::MapsError;
use crate::fit::FunctionalMap;
use crate::p2p::{
    Rows, basis_rows, check_p2p, embed_rows, embed_rows_f32, nn_exact, p2p_to_fm_rows,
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

/// The ZoomOut `(nit, step)` of the `'auto'` rule (module doc) for a map of
/// size `k2 × k1`, `available` eigenpairs (the smaller count of the two
/// meshes) and `n_min` vertices (the smaller mesh). `(0, 1)` means no growth.
pub fn auto_schedule(k1: usize, k2: usize, available: usize, n_min: usize) -> (usize, usize) {
    let target = AUTO_MAX_K
        .min(n_min / AUTO_VERTICES_PER_EIGENFUNCTION)
        .min(available);
    let k = k1.max(k2);
    if target <= k {
        return (0, 1);
    }
    let g = target - k;
    let step = g.div_ceil(AUTO_MAX_ITERATIONS).max(1);
    (g / step, step)
}

/// Eigenpairs each mesh needs for a refinement of a `k2 × k1` map:
/// `max(k1, k2) + nit·step` for ZoomOut, `max(100, k1, k2)` for `'auto'`
/// (its target is capped at run time by what is available), `max(k1, k2)`
/// otherwise.
pub fn required_eigenpairs(refine: &Refine, k1: usize, k2: usize) -> usize {
    let k = k1.max(k2);
    match *refine {
        Refine::None | Refine::Icp { .. } => k,
        Refine::Auto => k.max(AUTO_MAX_K),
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fit::{FitWeights, MapSide, fit_functional_map};
    use crate::p2p::{fm_to_p2p, p2p_to_fm};
    use crate::test_util::{camel, deformed, mean_error, permutation, permuted};
    use crate::{DescriptorParams, DescriptorSpec, compute_descriptors};
    use dynmesh_spectral::{EigenOptions, eigenpairs};

    #[test]
    fn schedules_and_parsing() {
        assert_eq!(auto_schedule(20, 20, 100, 5000), (20, 4));
        assert_eq!(auto_schedule(20, 20, 60, 5000), (20, 2));
        assert_eq!(auto_schedule(30, 20, 100, 5000), (17, 4));
        assert_eq!(auto_schedule(20, 20, 100, 642), (0, 1));
        assert_eq!(auto_schedule(10, 10, 100, 1500), (20, 1));
        assert_eq!(
            required_eigenpairs(&Refine::ZoomOut { nit: 8, step: 10 }, 20, 15),
            100
        );
        assert_eq!(required_eigenpairs(&Refine::Auto, 20, 20), 100);
        assert_eq!(required_eigenpairs(&Refine::Auto, 120, 20), 120);
        assert_eq!(
            required_eigenpairs(&Refine::Icp { max_iter: 5 }, 20, 30),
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
        // The ground-truth map is a fixed point of ZoomOut's projection, up to the basis truncation.
        let truth: Vec<u32> = perm.iter().map(|&i| i as u32).collect();
        let ct = p2p_to_fm(&truth, &ep1, 40, &ep2, 40).unwrap();
        let back = fm_to_p2p(&ct, &ep1, &ep2).unwrap();
        assert!(mean_error(&m1, &back, &perm) < 0.01);
    }
}
