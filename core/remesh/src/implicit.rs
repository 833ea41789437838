//! Implicit remeshing: an inside/outside test of the input on a regular
//! grid, a signed distance near the surface, marching cubes, the largest
//! component.
//!
//! - **Inside test** (robust to holes, duplicate sheets and non-manifold
//!   input): along every grid line of each of the three axes, the signed
//!   crossings of the triangles (`±1` by the side of the normal) are counted
//!   from both ends of the line; the six resulting winding-number estimates
//!   (3 axes × 2 directions) are averaged and a grid point is inside when
//!   the average exceeds ½. For a closed, consistently oriented surface every
//!   estimate is the exact winding number. Ray/triangle tests use a
//!   symbolic perturbation of the ray (simulation of simplicity, edge
//!   functions evaluated in a canonical vertex order), so a ray through an
//!   edge or a vertex is counted exactly once.
//! - **Signed distance**: at the grid points next to a sign change, the
//!   distance to the closest input triangle, negative inside.
//! - **Marching cubes** with a table derived from first principles: on every
//!   cube face the crossing points are joined so that inside corners are
//!   separated (the rule depends on the face alone, so neighbouring cubes
//!   agree), the segments are chained into loops and each loop is fanned.
//!   The result is a closed 2-manifold by construction. Edges shorter than
//!   `h/5` are then collapsed (link condition: the topology is kept) and
//!   valence-3 vertices removed, which takes out most slivers.
//! - **Grid spacing** `h = √(1.5 A / N)` (a marching-cubes surface has about
//!   `1.5 A / h²` vertices), corrected by `√(N_got / N)` until the largest
//!   component has the target within 5 % (at most six grids).

use std::collections::HashMap;
use std::sync::OnceLock;

use dynmesh_mesh::{Topology, TriMesh};

use crate::bvh::SurfaceProjector;
use crate::cleanup::simplify;
use crate::error::PrepareError;
use crate::geom::{bbox, total_area};
use crate::options::check_target;
use crate::repair::{keep_largest_component, repair};

/// Largest number of grid points allowed.
pub const MAX_GRID_POINTS: usize = 40_000_000;
const MAX_GRIDS: usize = 6;

/// Local cube edge `e` (0..12): axis `e / 4`, start corner [`edge_start`].
/// Corner `c` is at `(c & 1, (c >> 1) & 1, (c >> 2) & 1)`.
fn edge_start(e: usize) -> usize {
    let a = e / 4;
    let j = e % 4;
    match a {
        0 => 2 * (j & 1) + 4 * (j >> 1),
        1 => (j & 1) + 4 * (j >> 1),
        _ => (j & 1) + 2 * (j >> 1),
    }
}

fn corner_pos(c: usize) -> [f64; 3] {
    [(c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64]
}

fn edge_of(c0: usize, c1: usize) -> usize {
    let d = c0 ^ c1;
    let a = d.trailing_zeros() as usize;
    let lo = c0.min(c1);
    let j = match a {
        0 => ((lo >> 1) & 1) + 2 * ((lo >> 2) & 1),
        1 => (lo & 1) + 2 * ((lo >> 2) & 1),
        _ => (lo & 1) + 2 * ((lo >> 1) & 1),
    };
    4 * a + j
}

fn edge_mid(e: usize) -> [f64; 3] {
    let c0 = edge_start(e);
    let mut p = corner_pos(c0);
    p[e / 4] = 0.5;
    p
}

/// Triangles (local edge triples) of every cube configuration (bit `c` set
/// when corner `c` is inside).
fn mc_table() -> &'static Vec<Vec<[u8; 3]>> {
    static TABLE: OnceLock<Vec<Vec<[u8; 3]>>> = OnceLock::new();
    TABLE.get_or_init(build_table)
}

fn build_table() -> Vec<Vec<[u8; 3]>> {
    let mut table = Vec::with_capacity(256);
    for cfg in 0..256usize {
        let inside = |c: usize| cfg >> c & 1 == 1;
        // Directed segments (from edge, to edge).
        let mut next = [u8::MAX; 12];
        for a in 0..3 {
            for side in 0..2 {
                let (u, v) = ((a + 1) % 3, (a + 2) % 3);
                // Corners counter-clockwise seen from +e_a.
                let q: Vec<usize> = [(0, 0), (1, 0), (1, 1), (0, 1)]
                    .iter()
                    .map(|&(du, dv)| (side << a) | (du << u) | (dv << v))
                    .collect();
                let normal = {
                    let mut n = [0.0; 3];
                    n[a] = if side == 1 { 1.0 } else { -1.0 };
                    n
                };
                let crossing: Vec<usize> = (0..4)
                    .filter(|&m| inside(q[m]) != inside(q[(m + 1) % 4]))
                    .collect();
                let mut segs: Vec<(usize, usize, usize)> = Vec::new(); // (edge, edge, inside corner)
                let ed = |m: usize| edge_of(q[m], q[(m + 1) % 4]);
                if crossing.len() == 2 {
                    let c_in = (0..4).map(|m| q[m]).find(|&c| inside(c));
                    if let Some(c_in) = c_in {
                        segs.push((ed(crossing[0]), ed(crossing[1]), c_in));
                    }
                } else if crossing.len() == 4 {
                    for m in 0..4 {
                        if inside(q[m]) {
                            segs.push((ed((m + 3) % 4), ed(m), q[m]));
                        }
                    }
                }
                for (e1, e2, c_in) in segs {
                    let (p, r, c) = (edge_mid(e1), edge_mid(e2), corner_pos(c_in));
                    let d = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
                    let w = [c[0] - p[0], c[1] - p[1], c[2] - p[2]];
                    let x = [
                        d[1] * w[2] - d[2] * w[1],
                        d[2] * w[0] - d[0] * w[2],
                        d[0] * w[1] - d[1] * w[0],
                    ];
                    let left = x[0] * normal[0] + x[1] * normal[1] + x[2] * normal[2] > 0.0;
                    let (from, to) = if left { (e1, e2) } else { (e2, e1) };
                    next[from] = to as u8;
                }
            }
        }
        let mut tris = Vec::new();
        let mut used = [false; 12];
        for start in 0..12 {
            if next[start] == u8::MAX || used[start] {
                continue;
            }
            let mut lp = vec![start as u8];
            used[start] = true;
            let mut cur = next[start] as usize;
            let mut ok = true;
            while cur != start {
                if cur >= 12 || used[cur] || lp.len() > 12 {
                    ok = false;
                    break;
                }
                used[cur] = true;
                lp.push(cur as u8);
                cur = next[cur] as usize;
            }
            if !ok {
                continue;
            }
            for i in 1..lp.len().saturating_sub(1) {
                // Loops run with the inside on the left seen from outside
                // the cube, i.e. clockwise seen from outside the solid:
                // reverse for outward triangles.
                tris.push([lp[0], lp[i + 1], lp[i]]);
            }
        }
        table.push(tris);
    }
    table
}

struct Grid {
    origin: [f64; 3],
    h: f64,
    n: [usize; 3],
}

impl Grid {
    #[inline]
    fn idx(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.n[0] * (j + self.n[1] * k)
    }
    #[inline]
    fn pos(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        [
            self.origin[0] + i as f64 * self.h,
            self.origin[1] + j as f64 * self.h,
            self.origin[2] + k as f64 * self.h,
        ]
    }
    fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
}

/// Sign of the edge function of the canonical edge `u → v` at `p` (2-D),
/// with the symbolic perturbation `p + (ε, ε²)`; 0 only for `u == v`.
#[inline]
fn edge_sign(u: [f64; 2], v: [f64; 2], p: [f64; 2]) -> (f64, i8) {
    let d = [v[0] - u[0], v[1] - u[1]];
    let e = d[0] * (p[1] - u[1]) - d[1] * (p[0] - u[0]);
    let s = if e > 0.0 {
        1
    } else if e < 0.0 {
        -1
    } else if d[1] != 0.0 {
        if -d[1] > 0.0 { 1 } else { -1 }
    } else if d[0] > 0.0 {
        1
    } else if d[0] < 0.0 {
        -1
    } else {
        0
    };
    (e, s)
}

/// Average winding-number estimate at every grid point (see the module doc).
fn winding_field(g: &Grid, v: &[[f64; 3]], f: &[[u32; 3]]) -> Vec<f32> {
    let mut field = vec![0f32; g.len()];
    for a in 0..3 {
        let (u, w) = ((a + 1) % 3, (a + 2) % 3);
        let (nu, nw) = (g.n[u], g.n[w]);
        let mut hits: Vec<(u32, f64, i8)> = Vec::new();
        for t in f {
            let p3 = [v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]];
            let p2 = [
                [p3[0][u], p3[0][w]],
                [p3[1][u], p3[1][w]],
                [p3[2][u], p3[2][w]],
            ];
            let o2 = (p2[1][0] - p2[0][0]) * (p2[2][1] - p2[0][1])
                - (p2[1][1] - p2[0][1]) * (p2[2][0] - p2[0][0]);
            if o2 == 0.0 || !o2.is_finite() {
                continue;
            }
            let sg: i8 = if o2 > 0.0 { 1 } else { -1 };
            let lo_u = p2.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
            let hi_u = p2.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
            let lo_w = p2.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
            let hi_w = p2.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
            let j0 = (((lo_u - g.origin[u]) / g.h).floor().max(0.0)) as usize;
            let j1 = ((((hi_u - g.origin[u]) / g.h).ceil()) as usize).min(nu.saturating_sub(1));
            let k0 = (((lo_w - g.origin[w]) / g.h).floor().max(0.0)) as usize;
            let k1 = ((((hi_w - g.origin[w]) / g.h).ceil()) as usize).min(nw.saturating_sub(1));
            for k in k0..=k1 {
                for j in j0..=j1 {
                    let p = [g.origin[u] + j as f64 * g.h, g.origin[w] + k as f64 * g.h];
                    let mut es = [0.0f64; 3];
                    let mut inside = true;
                    for m in 0..3 {
                        let (x, y) = (m, (m + 1) % 3);
                        let (e, s) = if t[x] < t[y] {
                            edge_sign(p2[x], p2[y], p)
                        } else {
                            let (e, s) = edge_sign(p2[y], p2[x], p);
                            (-e, -s)
                        };
                        if s != sg {
                            inside = false;
                            break;
                        }
                        // Edge function of edge (x, y) is the barycentric
                        // weight of the opposite corner.
                        es[(m + 2) % 3] = e;
                    }
                    if !inside {
                        continue;
                    }
                    let sum = es[0] + es[1] + es[2];
                    let t_hit = if sum != 0.0 {
                        (es[0] * p3[0][a] + es[1] * p3[1][a] + es[2] * p3[2][a]) / sum
                    } else {
                        (p3[0][a] + p3[1][a] + p3[2][a]) / 3.0
                    };
                    hits.push(((j + nu * k) as u32, t_hit, sg));
                }
            }
        }
        hits.sort_unstable_by(|x, y| x.0.cmp(&y.0).then(x.1.total_cmp(&y.1)));
        let na = g.n[a];
        let mut s = 0;
        while s < hits.len() {
            let line = hits[s].0;
            let mut e = s;
            let mut total = 0i32;
            while e < hits.len() && hits[e].0 == line {
                total += i32::from(hits[e].2);
                e += 1;
            }
            let (j, k) = (line as usize % nu, line as usize / nu);
            let mut prefix = 0i32;
            let mut c = s;
            for i in 0..na {
                let x = g.origin[a] + i as f64 * g.h;
                while c < e && hits[c].1 < x {
                    prefix += i32::from(hits[c].2);
                    c += 1;
                }
                let wv = 0.5 * f64::from(total) - f64::from(prefix);
                if wv != 0.0 {
                    let mut ijk = [0usize; 3];
                    ijk[a] = i;
                    ijk[u] = j;
                    ijk[w] = k;
                    field[g.idx(ijk[0], ijk[1], ijk[2])] += wv as f32;
                }
            }
            s = e;
        }
    }
    for x in field.iter_mut() {
        *x /= 3.0;
    }
    field
}

/// One marching-cubes extraction at spacing `h`; returns the largest
/// component, `None` when no grid point is inside.
fn extract(
    input: &TriMesh,
    proj: &SurfaceProjector,
    lo: [f64; 3],
    hi: [f64; 3],
    h: f64,
) -> Result<Option<TriMesh>, PrepareError> {
    let fail = |reason: String| PrepareError::RemeshFailed {
        method: "implicit",
        reason,
    };
    let mut n = [0usize; 3];
    let mut origin = [0.0; 3];
    for k in 0..3 {
        let cells = (((hi[k] - lo[k]) / h).ceil() as usize).saturating_add(4);
        n[k] = cells.saturating_add(1);
        // Centre the box; the irrational offset keeps grid lines off the
        // input's coordinates.
        origin[k] =
            0.5 * (lo[k] + hi[k]) - 0.5 * cells as f64 * h + std::f64::consts::FRAC_1_PI * 1e-3 * h;
    }
    let total = n[0].saturating_mul(n[1]).saturating_mul(n[2]);
    if total > MAX_GRID_POINTS {
        return Err(fail(format!(
            "the grid would need {total} points (more than {MAX_GRID_POINTS}); ask for fewer vertices"
        )));
    }
    let g = Grid { origin, h, n };
    let wind = winding_field(&g, input.vertices(), input.faces());
    let inside: Vec<bool> = wind.iter().map(|&x| x > 0.5).collect();
    // Signed distance next to the sign changes.
    let mut sdf: Vec<f32> = inside.iter().map(|&b| if b { -1.0 } else { 1.0 }).collect();
    let (nx, ny, nz) = (n[0], n[1], n[2]);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let id = g.idx(i, j, k);
                let me = inside[id];
                let mut near = false;
                if i > 0 && inside[id - 1] != me || i + 1 < nx && inside[id + 1] != me {
                    near = true;
                }
                if !near && (j > 0 && inside[id - nx] != me || j + 1 < ny && inside[id + nx] != me)
                {
                    near = true;
                }
                if !near
                    && (k > 0 && inside[id - nx * ny] != me
                        || k + 1 < nz && inside[id + nx * ny] != me)
                {
                    near = true;
                }
                if !near {
                    continue;
                }
                let p = g.pos(i, j, k);
                let d = proj
                    .closest_within(p, 4.0 * h * h)
                    .map_or(h, |c| c.dist2.sqrt())
                    .max(1e-6 * h)
                    / h;
                sdf[id] = if me { -(d as f32) } else { d as f32 };
            }
        }
    }
    let table = mc_table();
    let mut vid: HashMap<u64, u32> = HashMap::new();
    let mut verts: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let mut cfg = 0usize;
                for c in 0..8 {
                    let id = g.idx(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
                    if inside[id] {
                        cfg |= 1 << c;
                    }
                }
                if cfg == 0 || cfg == 255 {
                    continue;
                }
                for tri in &table[cfg] {
                    let mut out = [0u32; 3];
                    for (m, &e) in tri.iter().enumerate() {
                        let e = e as usize;
                        let a = e / 4;
                        let c0 = edge_start(e);
                        let (i0, j0, k0) = (i + (c0 & 1), j + ((c0 >> 1) & 1), k + ((c0 >> 2) & 1));
                        let p0 = g.idx(i0, j0, k0);
                        let key = 3 * p0 as u64 + a as u64;
                        let id = *vid.entry(key).or_insert_with(|| {
                            let mut ijk1 = [i0, j0, k0];
                            ijk1[a] += 1;
                            let p1 = g.idx(ijk1[0], ijk1[1], ijk1[2]);
                            let (d0, d1) = (f64::from(sdf[p0]), f64::from(sdf[p1]));
                            let t = if d0 != d1 {
                                (d0 / (d0 - d1)).clamp(0.0, 1.0)
                            } else {
                                0.5
                            };
                            let mut p = g.pos(i0, j0, k0);
                            p[a] += t * h;
                            verts.push(p);
                            (verts.len() - 1) as u32
                        });
                        out[m] = id;
                    }
                    faces.push(out);
                }
            }
        }
    }
    if faces.is_empty() {
        return Ok(None);
    }
    let raw = TriMesh::new(verts, faces)?;
    let (largest, _) = keep_largest_component(&raw)?;
    // Marching-cubes slivers: collapse edges shorter than a fifth of the
    // spacing, drop valence-3 vertices.
    let (v, f) = largest.into_parts();
    let (v, f) = simplify(v, f, 0.2 * h);
    Ok(Some(TriMesh::new(v, f)?))
}

/// Remeshes `mesh` into about `target` vertices through an implicit
/// representation (see the module documentation). Works on any input,
/// including open, non-manifold or inconsistently oriented meshes, as long
/// as it bounds a volume. The result is a closed, outward-oriented manifold
/// (the largest component of the extracted surface), in the input's units;
/// features thinner than about one grid spacing (`√(1.5 A / target)`) may be
/// lost or merged.
///
/// Errors: [`PrepareError::TargetOutOfRange`], [`PrepareError::RemeshFailed`]
/// when nothing is inside or the grid would be too large.
pub fn remesh_implicit(mesh: &TriMesh, target: usize) -> Result<TriMesh, PrepareError> {
    check_target(target)?;
    let fail = |reason: String| PrepareError::RemeshFailed {
        method: "implicit",
        reason,
    };
    let v = mesh.vertices();
    let f = mesh.faces();
    let area = total_area(v, f);
    let Some((lo, hi)) = bbox(v) else {
        return Err(fail("the mesh has no vertex".into()));
    };
    if area.is_nan() || area <= 0.0 {
        return Err(fail("the mesh has zero area".into()));
    }
    let proj = SurfaceProjector::new(v, f);
    let mut h = (1.5 * area / target as f64).sqrt();
    let mut best: Option<(f64, TriMesh)> = None;
    let mut empty = 0;
    for _ in 0..MAX_GRIDS + 4 {
        let Some(m) = extract(mesh, &proj, lo, hi, h)? else {
            // Too coarse for the shape: nothing inside.
            empty += 1;
            if empty > 4 {
                break;
            }
            h *= 0.5;
            continue;
        };
        let ratio = m.n_vertices() as f64 / target as f64;
        let err = (ratio - 1.0).abs();
        if best.as_ref().is_none_or(|(e, _)| err < *e) {
            best = Some((err, m));
        }
        if err < 0.05 {
            break;
        }
        h *= ratio.sqrt().clamp(0.5, 2.0);
    }
    let Some((err, m)) = best else {
        return Err(fail(
            "no grid point is inside the surface, even on fine grids: the input encloses no volume"
                .into(),
        ));
    };
    if err > 0.2 {
        return Err(fail(format!(
            "could not get within 20 % of {target} vertices (best {}): the target is too coarse or too fine for this shape",
            m.n_vertices()
        )));
    }
    let t = Topology::new(&m);
    if !t.is_watertight() {
        // Should not happen; repair as a safety net.
        let (r, _) = repair(&m)?;
        return Ok(r);
    }
    Ok(m)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::{shapes, signed_volume};

    #[test]
    fn table_loops_are_closed() {
        let t = mc_table();
        assert!(t[0].is_empty() && t[255].is_empty());
        for cfg in 1..255usize {
            // Every crossing edge appears in the triangles of the config.
            let mut crossing = 0;
            for e in 0..12 {
                let c0 = edge_start(e);
                let c1 = c0 | (1 << (e / 4));
                if (cfg >> c0 & 1) != (cfg >> c1 & 1) {
                    crossing += 1;
                    assert!(
                        t[cfg].iter().any(|tri| tri.contains(&(e as u8))),
                        "cfg {cfg} edge {e}"
                    );
                }
            }
            assert!(!t[cfg].is_empty());
            // Euler: a set of disk-like loops -> triangles = Σ (len - 2).
            assert!(t[cfg].len() >= crossing - 2 * (crossing / 3));
        }
    }

    #[test]
    fn sphere_from_grid() {
        let m = shapes::icosphere(4, 1.0);
        let r = remesh_implicit(&m, 1000).unwrap();
        let t = Topology::new(&r);
        assert!(t.is_watertight());
        assert_eq!(t.euler_number(), 2);
        assert!(signed_volume(&r) > 0.0);
        let n = r.n_vertices() as f64;
        assert!((n / 1000.0 - 1.0).abs() < 0.2, "{n}");
        let vol = signed_volume(&r);
        assert!((vol - signed_volume(&m)).abs() / vol < 0.05, "{vol}");
    }

    #[test]
    fn open_sphere_still_works() {
        // Remove a cap of faces: the robust inside test still sees a ball.
        let m = shapes::icosphere(3, 1.0);
        let (v, f) = m.into_parts();
        let f: Vec<[u32; 3]> = f
            .into_iter()
            .filter(|t| v[t[0] as usize][2] < 0.8)
            .collect();
        let r = remesh_implicit(&TriMesh::new(v, f).unwrap(), 600).unwrap();
        let t = Topology::new(&r);
        assert!(t.is_watertight());
        assert_eq!(t.euler_number(), 2);
        assert!(signed_volume(&r) > 3.0);
    }
}
