//! Mesh repair: turns a triangle soup as read from a file into a closed,
//! manifold, consistently and outwardly oriented surface wherever that is
//! possible without resampling.
//!
//! [`repair`] runs, in order:
//! 1. **weld** vertices with bit-identical coordinates (`-0.0 == 0.0`);
//! 2. **degenerate faces**: faces with a repeated index are dropped; faces of
//!    zero area (`2A ≤ 1e-12 Σ|e|²`) whose shortest edge is tiny
//!    (`≤ 1e-9 ×` the longest) are *needles*, whose shortest edge is
//!    collapsed; the other zero-area faces (*caps*, a corner on the opposite
//!    edge) are dropped and their 3-vertex hole is closed by splitting the
//!    neighbouring face at the middle corner;
//! 3. **duplicate faces**: faces on the same vertex set as an earlier face
//!    (either orientation) are dropped;
//! 4. **non-manifold edges** (more than two faces): the faces around the edge
//!    are sorted by angle and every face is paired with the neighbour that
//!    bounds the same solid wedge (using the orientation the faces have and
//!    the sign of the total volume); unpaired faces are dropped;
//! 5. **non-manifold vertices**: the corners of every vertex are grouped into
//!    fans (corners linked through paired edges) and each extra fan gets its
//!    own copy of the vertex — a pinch becomes two vertices, two sheets
//!    touching along an edge become two edges;
//! 6. **consistent orientation**: faces are flipped, per connected component,
//!    to agree with the majority of their component (breadth-first over the
//!    paired edges);
//! 7. **holes**: every boundary loop is triangulated (dynamic programming over
//!    the loop minimising `Σ|e|²/q` of the new triangles without reusing an
//!    existing edge, loops of more than 200 vertices or loops with no valid
//!    triangulation get a fan around a new centre vertex);
//! 8. **outward orientation**: every component whose signed volume is
//!    negative is flipped;
//! 9. **unreferenced vertices** are removed (the others keep their order).
//!
//! Components are all kept (see `prepare_mesh` for keeping the largest one).

use std::collections::{HashMap, HashSet};

use dynmesh_mesh::topology::{find, union};
use dynmesh_mesh::{Topology, TriMesh};

use crate::error::PrepareError;
use crate::geom::{
    add, corners, cross, dot, norm, norm2, scale, signed_volume_about, sub, tri_normal2,
    tri_quality,
};

const NONE: u32 = u32::MAX;
/// Loops with more vertices than this are filled with a centre-vertex fan.
const MAX_DP_LOOP: usize = 200;

/// What [`repair`] did, in counts (plain data).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RepairReport {
    /// Vertices of the input.
    pub input_vertices: usize,
    /// Faces of the input.
    pub input_faces: usize,
    /// Vertices merged into another one with identical coordinates.
    pub vertices_welded: usize,
    /// Faces dropped because they had a repeated index or zero area.
    pub degenerate_faces_removed: usize,
    /// Needle edges collapsed (zero-area faces with two coincident corners).
    pub needle_edges_collapsed: usize,
    /// Faces dropped because another face had the same vertex set.
    pub duplicate_faces_removed: usize,
    /// Edges found in more than two faces (after removing duplicates).
    pub nonmanifold_edges_found: usize,
    /// Faces dropped to resolve non-manifold edges.
    pub nonmanifold_faces_removed: usize,
    /// Vertices that were split into several (pinches, touching sheets).
    pub nonmanifold_vertices_split: usize,
    /// Vertices created by those splits.
    pub vertices_added_by_split: usize,
    /// Faces flipped so that neighbouring faces agree in orientation.
    pub faces_reoriented: usize,
    /// Boundary loops triangulated.
    pub holes_filled: usize,
    /// Faces added by hole filling.
    pub hole_faces_added: usize,
    /// Vertices added by hole filling (centre vertices of large holes).
    pub hole_vertices_added: usize,
    /// Boundary loops that could not be traced or filled.
    pub holes_left_open: usize,
    /// Components flipped because their signed volume was negative.
    pub components_flipped: usize,
    /// Whether the largest component (by area) was flipped to face outwards.
    pub orientation_flipped: bool,
    /// Vertices dropped because no face uses them.
    pub unreferenced_vertices_removed: usize,
    /// Connected components of the result.
    pub components: usize,
    /// Whether the result is closed and manifold.
    pub watertight: bool,
    /// Euler characteristic `V − E + F` of the result.
    pub euler_characteristic: i64,
    /// Vertices of the result.
    pub output_vertices: usize,
    /// Faces of the result.
    pub output_faces: usize,
}

impl RepairReport {
    /// Whether the input needed no change at all.
    pub fn is_clean(&self) -> bool {
        self.vertices_welded == 0
            && self.degenerate_faces_removed == 0
            && self.duplicate_faces_removed == 0
            && self.nonmanifold_faces_removed == 0
            && self.nonmanifold_vertices_split == 0
            && self.faces_reoriented == 0
            && self.holes_filled == 0
            && self.components_flipped == 0
            && self.unreferenced_vertices_removed == 0
    }

    /// One line per non-zero item, for a human log.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!(
            "repair: {} vertices / {} faces in, {} / {} out",
            self.input_vertices, self.input_faces, self.output_vertices, self.output_faces
        )];
        let items: [(&str, usize); 15] = [
            (
                "vertices welded (identical coordinates)",
                self.vertices_welded,
            ),
            ("degenerate faces removed", self.degenerate_faces_removed),
            ("needle edges collapsed", self.needle_edges_collapsed),
            ("duplicate faces removed", self.duplicate_faces_removed),
            ("non-manifold edges found", self.nonmanifold_edges_found),
            (
                "faces removed at non-manifold edges",
                self.nonmanifold_faces_removed,
            ),
            (
                "non-manifold vertices split",
                self.nonmanifold_vertices_split,
            ),
            ("vertices added by splitting", self.vertices_added_by_split),
            ("faces reoriented for consistency", self.faces_reoriented),
            ("holes filled", self.holes_filled),
            ("faces added in holes", self.hole_faces_added),
            ("vertices added in holes", self.hole_vertices_added),
            ("holes left open", self.holes_left_open),
            ("components flipped outward", self.components_flipped),
            (
                "unreferenced vertices removed",
                self.unreferenced_vertices_removed,
            ),
        ];
        for (name, n) in items {
            if n > 0 {
                out.push(format!("  {name}: {n}"));
            }
        }
        out.push(format!(
            "  result: {} component(s), {}, Euler characteristic {}",
            self.components,
            if self.watertight {
                "closed manifold"
            } else {
                "NOT closed manifold"
            },
            self.euler_characteristic
        ));
        out
    }
}

/// Half-edges `3f + k` (from `f[k]` to `f[(k+1)%3]`) sorted by their
/// undirected edge; returns `(edge key, half-edge)` pairs.
pub(crate) fn sorted_halfedges(faces: &[[u32; 3]]) -> Vec<(u64, u32)> {
    let mut he: Vec<(u64, u32)> = Vec::with_capacity(3 * faces.len());
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if a != b {
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                he.push(((u64::from(lo) << 32) | u64::from(hi), (3 * fi + k) as u32));
            }
        }
    }
    he.sort_unstable();
    he
}

/// Twin half-edges of a face list whose edges have at most two faces
/// (edges with more faces get no twins). `NONE` for boundary half-edges.
pub(crate) fn simple_twins(faces: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let he = sorted_halfedges(faces);
    let mut twin = vec![NONE; 3 * faces.len()];
    let mut n_nm = 0;
    for group in he.chunk_by(|x, y| x.0 == y.0) {
        match group {
            [(_, h0), (_, h1)] => {
                twin[*h0 as usize] = *h1;
                twin[*h1 as usize] = *h0;
            }
            [_, _, _, ..] => n_nm += 1,
            _ => {}
        }
    }
    (twin, n_nm)
}

/// Pairs the faces around a non-manifold edge `(a, b)`, `a < b`.
/// `members` are half-edges. Returns the pairs; unpaired half-edges are the rest.
fn pair_around_edge(
    v: &[[f64; 3]],
    faces: &[[u32; 3]],
    a: u32,
    b: u32,
    members: &[u32],
    inverted: bool,
) -> Vec<(u32, u32)> {
    let pa = v[a as usize];
    let d = sub(v[b as usize], pa);
    let dl = norm(d);
    if dl.is_nan() || dl <= 0.0 {
        return Vec::new();
    }
    let d = scale(d, 1.0 / dl);
    // Any unit vector perpendicular to d.
    let helper = if d[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = {
        let t = cross(d, helper);
        scale(t, 1.0 / norm(t))
    };
    let w = cross(d, u);
    let mut items: Vec<(f64, bool, u32)> = members
        .iter()
        .map(|&h| {
            let f = faces[(h / 3) as usize];
            let k = (h % 3) as usize;
            let plus = f[k] == a; // runs a → b
            let c = v[f[(k + 2) % 3] as usize];
            let r = sub(c, pa);
            (dot(r, w).atan2(dot(r, u)), plus, h)
        })
        .collect();
    items.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.2.cmp(&y.2)));
    let n = items.len();
    let mut used = vec![false; n];
    let mut pairs = Vec::new();
    // A "+" face (a→b) has its normal towards increasing angle; the solid it
    // bounds lies towards decreasing angle, bounded there by the previous
    // face, which must run b→a. With an inverted (inward) orientation the
    // solid lies on the other side.
    for i in 0..n {
        if !items[i].1 || used[i] {
            continue;
        }
        let j = if inverted {
            (i + 1) % n
        } else {
            (i + n - 1) % n
        };
        if j != i && !items[j].1 && !used[j] {
            used[i] = true;
            used[j] = true;
            pairs.push((items[i].2, items[j].2));
        }
    }
    // Folds (e.g. `− − + +` around the edge): pair what is left with an
    // angular neighbour of the opposite direction among the unpaired faces.
    loop {
        let rest: Vec<usize> = (0..n).filter(|&i| !used[i]).collect();
        let m = rest.len();
        let mut found = None;
        for r in 0..m {
            let (i, j) = (rest[r], rest[(r + 1) % m]);
            if i != j && items[i].1 != items[j].1 {
                found = Some((i, j));
                break;
            }
        }
        let Some((i, j)) = found else { break };
        used[i] = true;
        used[j] = true;
        pairs.push((items[i].2, items[j].2));
    }
    pairs
}

/// Twins including the pairing at non-manifold edges, and the faces left
/// unpaired there (to drop).
fn paired_twins(
    v: &[[f64; 3]],
    faces: &[[u32; 3]],
    inverted: bool,
) -> (Vec<u32>, Vec<bool>, usize) {
    let he = sorted_halfedges(faces);
    let mut twin = vec![NONE; 3 * faces.len()];
    let mut drop = vec![false; faces.len()];
    let mut n_nm = 0;
    for group in he.chunk_by(|x, y| x.0 == y.0) {
        match group {
            [(_, h0), (_, h1)] => {
                twin[*h0 as usize] = *h1;
                twin[*h1 as usize] = *h0;
            }
            [(key, _), _, _, ..] => {
                n_nm += 1;
                let (a, b) = ((key >> 32) as u32, *key as u32);
                let members: Vec<u32> = group.iter().map(|x| x.1).collect();
                let pairs = pair_around_edge(v, faces, a, b, &members, inverted);
                let mut paired = HashSet::new();
                for (x, y) in pairs {
                    twin[x as usize] = y;
                    twin[y as usize] = x;
                    paired.insert(x);
                    paired.insert(y);
                }
                for &h in &members {
                    if !paired.contains(&h) {
                        drop[(h / 3) as usize] = true;
                    }
                }
            }
            _ => {}
        }
    }
    (twin, drop, n_nm)
}

/// Working state of the repair.
struct Work {
    v: Vec<[f64; 3]>,
    f: Vec<[u32; 3]>,
}

impl Work {
    fn total_area(&self) -> f64 {
        self.f
            .iter()
            .map(|&f| norm(tri_normal2(corners(&self.v, f))))
            .sum::<f64>()
            * 0.5
    }
}

fn weld(w: &mut Work, rep: &mut RepairReport) {
    let mut map: HashMap<[u64; 3], u32> = HashMap::with_capacity(w.v.len());
    let mut remap = vec![0u32; w.v.len()];
    for (i, p) in w.v.iter().enumerate() {
        let key = [
            (p[0] + 0.0).to_bits(),
            (p[1] + 0.0).to_bits(),
            (p[2] + 0.0).to_bits(),
        ];
        let id = *map.entry(key).or_insert(i as u32);
        remap[i] = id;
        if id != i as u32 {
            rep.vertices_welded += 1;
        }
    }
    for f in w.f.iter_mut() {
        for x in f.iter_mut() {
            *x = remap[*x as usize];
        }
    }
}

/// Drops faces with repeated indices, collapses needles, drops caps (their
/// 3-vertex holes are closed later by the hole filler).
fn remove_degenerate(w: &mut Work, rep: &mut RepairReport) {
    for _round in 0..8 {
        let mut parent: Vec<u32> = (0..w.v.len() as u32).collect();
        let mut collapsed = 0;
        let mut keep = Vec::with_capacity(w.f.len());
        for &f in &w.f {
            if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
                rep.degenerate_faces_removed += 1;
                continue;
            }
            let p = corners(&w.v, f);
            let e = [
                norm2(sub(p[1], p[0])),
                norm2(sub(p[2], p[1])),
                norm2(sub(p[0], p[2])),
            ];
            let s = e[0] + e[1] + e[2];
            let a2 = norm(tri_normal2(p));
            if a2 <= 1e-12 * s || s == 0.0 {
                // Zero area.
                let (mut kmin, mut kmax) = (0, 0);
                for k in 1..3 {
                    if e[k] < e[kmin] {
                        kmin = k;
                    }
                    if e[k] > e[kmax] {
                        kmax = k;
                    }
                }
                if e[kmin] <= 1e-18 * e[kmax] || e[kmax] == 0.0 {
                    union(&mut parent, f[kmin], f[(kmin + 1) % 3]);
                    collapsed += 1;
                    rep.needle_edges_collapsed += 1;
                }
                rep.degenerate_faces_removed += 1;
                continue;
            }
            keep.push(f);
        }
        w.f = keep;
        if collapsed == 0 {
            return;
        }
        for f in w.f.iter_mut() {
            for x in f.iter_mut() {
                *x = find(&mut parent, *x);
            }
        }
    }
}

fn remove_duplicates(w: &mut Work, rep: &mut RepairReport) {
    let mut seen: HashSet<[u32; 3]> = HashSet::with_capacity(w.f.len());
    let before = w.f.len();
    w.f.retain(|f| {
        let mut k = *f;
        k.sort_unstable();
        seen.insert(k)
    });
    rep.duplicate_faces_removed += before - w.f.len();
}

/// Steps 4–5: pair/drop at non-manifold edges, then split vertices into fans.
fn make_manifold(w: &mut Work, rep: &mut RepairReport, inverted: bool) {
    let mut first = true;
    for _outer in 0..6 {
        // Pair and drop until nothing is dropped.
        let twin;
        loop {
            let (t, drop, n_nm) = paired_twins(&w.v, &w.f, inverted);
            if first {
                rep.nonmanifold_edges_found += n_nm;
                first = false;
            }
            let n_drop = drop.iter().filter(|&&d| d).count();
            if n_drop == 0 {
                twin = t;
                break;
            }
            rep.nonmanifold_faces_removed += n_drop;
            let mut i = 0;
            w.f.retain(|_| {
                let k = !drop[i];
                i += 1;
                k
            });
        }
        // Fans: union the corners linked through twins.
        let nf = w.f.len();
        let mut parent: Vec<u32> = (0..3 * nf as u32).collect();
        for h in 0..3 * nf {
            let t = twin[h];
            if t == NONE || (t as usize) < h {
                continue;
            }
            let (f1, k1) = (h / 3, h % 3);
            let (f2, k2) = (t as usize / 3, t as usize % 3);
            let u = w.f[f1][k1];
            let c1u = 3 * f1 + k1;
            let c1v = 3 * f1 + (k1 + 1) % 3;
            let (c2u, c2v) = if w.f[f2][k2] == u {
                (3 * f2 + k2, 3 * f2 + (k2 + 1) % 3)
            } else {
                (3 * f2 + (k2 + 1) % 3, 3 * f2 + k2)
            };
            union(&mut parent, c1u as u32, c2u as u32);
            union(&mut parent, c1v as u32, c2v as u32);
        }
        // One vertex per fan: the first fan keeps the index.
        let nv = w.v.len();
        let mut root_vertex: HashMap<u32, u32> = HashMap::new();
        let mut fans_of = vec![0u32; nv];
        let mut new_faces = w.f.clone();
        for c in 0..3 * nf {
            let r = find(&mut parent, c as u32);
            let old = w.f[c / 3][c % 3];
            let id = match root_vertex.get(&r) {
                Some(&id) => id,
                None => {
                    fans_of[old as usize] += 1;
                    let id = if fans_of[old as usize] == 1 {
                        old
                    } else {
                        w.v.push(w.v[old as usize]);
                        rep.vertices_added_by_split += 1;
                        (w.v.len() - 1) as u32
                    };
                    root_vertex.insert(r, id);
                    id
                }
            };
            new_faces[c / 3][c % 3] = id;
        }
        rep.nonmanifold_vertices_split += fans_of.iter().filter(|&&n| n > 1).count();
        w.f = new_faces;
        // Re-check: after splitting every edge should have ≤ 2 faces. An edge
        // used twice by the same fan (a fold) survives the split: drop every
        // face on it; the next round splits the vertices, the hole filler
        // closes the gap.
        let he = sorted_halfedges(&w.f);
        let mut drop = vec![false; w.f.len()];
        let mut any = false;
        let mut i = 0;
        while i < he.len() {
            let mut j = i + 1;
            while j < he.len() && he[j].0 == he[i].0 {
                j += 1;
            }
            if j - i > 2 {
                any = true;
                for x in &he[i..j] {
                    drop[(x.1 / 3) as usize] = true;
                }
            }
            i = j;
        }
        if !any {
            return;
        }
        rep.nonmanifold_faces_removed += drop.iter().filter(|&&d| d).count();
        let mut i = 0;
        w.f.retain(|_| {
            let k = !drop[i];
            i += 1;
            k
        });
    }
}

/// Flips faces so that each component agrees with its majority.
fn orient_consistently(w: &mut Work, rep: &mut RepairReport) {
    let (twin, _) = simple_twins(&w.f);
    let nf = w.f.len();
    let mut flip = vec![false; nf];
    let mut seen = vec![false; nf];
    let mut queue = Vec::new();
    for seed in 0..nf {
        if seen[seed] {
            continue;
        }
        seen[seed] = true;
        let mut comp = vec![seed];
        queue.clear();
        queue.push(seed);
        while let Some(f) = queue.pop() {
            for k in 0..3 {
                let t = twin[3 * f + k];
                if t == NONE {
                    continue;
                }
                let g = t as usize / 3;
                if seen[g] {
                    continue;
                }
                let consistent = w.f[g][t as usize % 3] != w.f[f][k];
                flip[g] = flip[f] ^ !consistent;
                seen[g] = true;
                comp.push(g);
                queue.push(g);
            }
        }
        let n_flip = comp.iter().filter(|&&f| flip[f]).count();
        if 2 * n_flip > comp.len() {
            for &f in &comp {
                flip[f] = !flip[f];
            }
        }
    }
    for (f, fl) in w.f.iter_mut().zip(&flip) {
        if *fl {
            f.swap(1, 2);
            rep.faces_reoriented += 1;
        }
    }
}

/// Triangulates polygon `poly` (vertex ids, in the orientation the new faces
/// must have). Returns `None` if every triangulation reuses an existing edge.
fn triangulate_dp(
    v: &[[f64; 3]],
    poly: &[u32],
    edges: &HashSet<(u32, u32)>,
) -> Option<Vec<[u32; 3]>> {
    let n = poly.len();
    let key = |a: u32, b: u32| if a < b { (a, b) } else { (b, a) };
    let is_side = |i: usize, j: usize| j == i + 1 || (i == 0 && j == n - 1);
    let diag_ok = |i: usize, j: usize| is_side(i, j) || !edges.contains(&key(poly[i], poly[j]));
    let idx = |i: usize, j: usize| i * n + j;
    let mut cost = vec![f64::INFINITY; n * n];
    let mut arg = vec![usize::MAX; n * n];
    for i in 0..n - 1 {
        cost[idx(i, i + 1)] = 0.0;
    }
    for len in 2..n {
        for i in 0..n - len {
            let j = i + len;
            if !diag_ok(i, j) {
                continue;
            }
            for m in i + 1..j {
                let (c1, c2) = (cost[idx(i, m)], cost[idx(m, j)]);
                if !c1.is_finite() || !c2.is_finite() {
                    continue;
                }
                let p = [
                    v[poly[i] as usize],
                    v[poly[m] as usize],
                    v[poly[j] as usize],
                ];
                let s = norm2(sub(p[1], p[0])) + norm2(sub(p[2], p[1])) + norm2(sub(p[0], p[2]));
                let q = tri_quality(p).max(1e-3);
                let c = c1 + c2 + s / q;
                if c < cost[idx(i, j)] {
                    cost[idx(i, j)] = c;
                    arg[idx(i, j)] = m;
                }
            }
        }
    }
    if !cost[idx(0, n - 1)].is_finite() {
        return None;
    }
    let mut out = Vec::with_capacity(n - 2);
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j < i + 2 {
            continue;
        }
        let m = arg[idx(i, j)];
        if m == usize::MAX {
            return None;
        }
        out.push([poly[i], poly[m], poly[j]]);
        stack.push((i, m));
        stack.push((m, j));
    }
    Some(out)
}

fn fill_holes(w: &mut Work, rep: &mut RepairReport) {
    let (twin, _) = simple_twins(&w.f);
    let nf = w.f.len();
    // Outgoing boundary half-edge of every vertex.
    let mut out_he: HashMap<u32, u32> = HashMap::new();
    let mut multiple = HashSet::new();
    for h in 0..3 * nf {
        if twin[h] == NONE {
            let f = w.f[h / 3];
            if f[h % 3] == f[(h % 3 + 1) % 3] {
                continue;
            }
            if out_he.insert(f[h % 3], h as u32).is_some() {
                multiple.insert(f[h % 3]);
            }
        }
    }
    if out_he.is_empty() {
        return;
    }
    let mut edges: HashSet<(u32, u32)> = HashSet::with_capacity(3 * nf / 2);
    for f in &w.f {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            edges.insert(if a < b { (a, b) } else { (b, a) });
        }
    }
    let mut done: HashSet<u32> = HashSet::new();
    let mut starts: Vec<u32> = out_he.values().copied().collect();
    starts.sort_unstable();
    let mut new_faces: Vec<[u32; 3]> = Vec::new();
    let mut replaced: HashMap<usize, [[u32; 3]; 2]> = HashMap::new();
    for &h0 in &starts {
        if done.contains(&h0) {
            continue;
        }
        // Trace the loop.
        let mut lp: Vec<u32> = Vec::new();
        let mut hes: Vec<u32> = Vec::new();
        let mut h = h0;
        let mut bad = false;
        loop {
            if !done.insert(h) {
                bad |= h != h0;
                break;
            }
            let f = w.f[h as usize / 3];
            let (a, b) = (f[h as usize % 3], f[(h as usize % 3 + 1) % 3]);
            bad |= multiple.contains(&a);
            lp.push(a);
            hes.push(h);
            match out_he.get(&b) {
                Some(&next) => h = next,
                None => {
                    bad = true;
                    break;
                }
            }
            if lp.len() > 3 * nf + 3 {
                bad = true;
                break;
            }
        }
        let ok = !bad;
        if !ok || lp.len() < 3 {
            rep.holes_left_open += 1;
            continue;
        }
        // New faces run against the boundary half-edges: reversed loop.
        let poly: Vec<u32> = lp.iter().rev().copied().collect();
        let n = poly.len();
        if n == 3 {
            let p = [
                w.v[poly[0] as usize],
                w.v[poly[1] as usize],
                w.v[poly[2] as usize],
            ];
            if tri_quality(p) > 1e-9 {
                new_faces.push([poly[0], poly[1], poly[2]]);
            } else if let Some(split) = split_cap(w, &poly, &hes, &edges, &replaced) {
                replaced.insert(split.0, split.1);
                rep.hole_faces_added += 1;
                rep.holes_filled += 1;
                continue;
            } else {
                new_faces.push([poly[0], poly[1], poly[2]]);
            }
            rep.hole_faces_added += 1;
            rep.holes_filled += 1;
            continue;
        }
        let tris = if n <= MAX_DP_LOOP {
            triangulate_dp(&w.v, &poly, &edges)
        } else {
            None
        };
        match tris {
            Some(t) => {
                for tri in &t {
                    for k in 0..3 {
                        let (a, b) = (tri[k], tri[(k + 1) % 3]);
                        edges.insert(if a < b { (a, b) } else { (b, a) });
                    }
                }
                rep.hole_faces_added += t.len();
                new_faces.extend(t);
            }
            None => {
                let mut c = [0.0; 3];
                for &i in &poly {
                    c = add(c, w.v[i as usize]);
                }
                w.v.push(scale(c, 1.0 / n as f64));
                let ci = (w.v.len() - 1) as u32;
                rep.hole_vertices_added += 1;
                for i in 0..n {
                    new_faces.push([poly[i], poly[(i + 1) % n], ci]);
                }
                rep.hole_faces_added += n;
            }
        }
        rep.holes_filled += 1;
    }
    if !replaced.is_empty() {
        let mut keep = Vec::with_capacity(w.f.len() + replaced.len());
        for (i, &f) in w.f.iter().enumerate() {
            match replaced.get(&i) {
                Some(two) => keep.extend_from_slice(two),
                None => keep.push(f),
            }
        }
        w.f = keep;
    }
    w.f.extend(new_faces);
}

/// Closes a zero-area 3-vertex hole `x, m, y` (a dropped cap) by splitting the
/// face across its longest side at the middle corner.
fn split_cap(
    w: &Work,
    poly: &[u32],
    hes: &[u32],
    edges: &HashSet<(u32, u32)>,
    replaced: &HashMap<usize, [[u32; 3]; 2]>,
) -> Option<(usize, [[u32; 3]; 2])> {
    // The middle corner has the largest angle: it is opposite the longest side.
    let p = |i: u32| w.v[i as usize];
    let mut best = 0;
    let mut best_len = -1.0;
    for k in 0..3 {
        let l = norm2(sub(p(poly[(k + 1) % 3]), p(poly[(k + 2) % 3])));
        if l > best_len {
            best_len = l;
            best = k;
        }
    }
    let m = poly[best];
    // The boundary half-edge whose ends are the other two corners.
    let (x_, y_) = (poly[(best + 1) % 3], poly[(best + 2) % 3]);
    for &h in hes {
        let fi = h as usize / 3;
        let k = h as usize % 3;
        let f = w.f[fi];
        let (a, b) = (f[k], f[(k + 1) % 3]);
        if !((a == x_ && b == y_) || (a == y_ && b == x_)) {
            continue;
        }
        if replaced.contains_key(&fi) {
            return None;
        }
        let r = f[(k + 2) % 3];
        if r == m || edges.contains(&if m < r { (m, r) } else { (r, m) }) {
            return None;
        }
        // Face (a, b, r) becomes (a, m, r) and (m, b, r).
        return Some((fi, [[a, m, r], [m, b, r]]));
    }
    None
}

/// Flips every component whose signed volume is negative.
fn orient_outward(w: &mut Work, rep: &mut RepairReport) {
    let (twin, _) = simple_twins(&w.f);
    let nf = w.f.len();
    let mut comp = vec![u32::MAX; nf];
    let mut n_comp = 0u32;
    let mut stack = Vec::new();
    for s in 0..nf {
        if comp[s] != u32::MAX {
            continue;
        }
        comp[s] = n_comp;
        stack.push(s);
        while let Some(f) = stack.pop() {
            for k in 0..3 {
                let t = twin[3 * f + k];
                if t != NONE && comp[t as usize / 3] == u32::MAX {
                    comp[t as usize / 3] = n_comp;
                    stack.push(t as usize / 3);
                }
            }
        }
        n_comp += 1;
    }
    let nc = n_comp as usize;
    let mut origin = vec![None; nc];
    let mut vol = vec![0.0; nc];
    let mut area = vec![0.0; nc];
    for (fi, &f) in w.f.iter().enumerate() {
        let c = comp[fi] as usize;
        let o = *origin[c].get_or_insert(w.v[f[0] as usize]);
        let p = corners(&w.v, f);
        vol[c] += dot(sub(p[0], o), cross(sub(p[1], o), sub(p[2], o)));
        area[c] += norm(tri_normal2(p));
    }
    let largest = (0..nc).max_by(|&a, &b| area[a].total_cmp(&area[b]));
    for c in 0..nc {
        if vol[c] < 0.0 {
            rep.components_flipped += 1;
            if Some(c) == largest {
                rep.orientation_flipped = true;
            }
        }
    }
    for (fi, f) in w.f.iter_mut().enumerate() {
        if vol[comp[fi] as usize] < 0.0 {
            f.swap(1, 2);
        }
    }
}

fn compact(w: &mut Work, rep: &mut RepairReport) {
    let mut used = vec![u32::MAX; w.v.len()];
    let mut nv = 0u32;
    for f in &w.f {
        for &x in f {
            if used[x as usize] == u32::MAX {
                used[x as usize] = 0;
            }
        }
    }
    let mut new_v = Vec::with_capacity(w.v.len());
    for (i, u) in used.iter_mut().enumerate() {
        if *u != u32::MAX {
            *u = nv;
            nv += 1;
            new_v.push(w.v[i]);
        }
    }
    rep.unreferenced_vertices_removed = w.v.len() - new_v.len();
    for f in w.f.iter_mut() {
        for x in f.iter_mut() {
            *x = used[*x as usize];
        }
    }
    w.v = new_v;
}

/// Repairs `mesh` (see the module documentation for the steps) and says what
/// it did. Coordinates keep their units; vertices that survive keep their
/// relative order.
///
/// Errors: [`PrepareError::NoSurface`] when no face with a positive area is
/// left.
pub fn repair(mesh: &TriMesh) -> Result<(TriMesh, RepairReport), PrepareError> {
    let mut rep = RepairReport {
        input_vertices: mesh.n_vertices(),
        input_faces: mesh.n_faces(),
        ..Default::default()
    };
    let mut w = Work {
        v: mesh.vertices().to_vec(),
        f: mesh.faces().to_vec(),
    };
    weld(&mut w, &mut rep);
    remove_degenerate(&mut w, &mut rep);
    remove_duplicates(&mut w, &mut rep);
    let area = w.total_area();
    if w.f.is_empty() || area.is_nan() || area <= 0.0 {
        return Err(PrepareError::NoSurface(format!(
            "all {} faces are degenerate (repeated vertex or zero area) or repeated",
            mesh.n_faces()
        )));
    }
    let inverted = {
        let o = w.v[w.f[0][0] as usize];
        signed_volume_about(&w.v, &w.f, o) < 0.0
    };
    make_manifold(&mut w, &mut rep, inverted);
    if w.f.is_empty() {
        return Err(PrepareError::NoSurface(
            "no face is left after resolving the non-manifold edges".into(),
        ));
    }
    orient_consistently(&mut w, &mut rep);
    fill_holes(&mut w, &mut rep);
    orient_outward(&mut w, &mut rep);
    compact(&mut w, &mut rep);
    let out = TriMesh::new(w.v, w.f)?;
    let topo = Topology::new(&out);
    rep.components = topo.n_components();
    rep.watertight = topo.is_watertight();
    rep.euler_characteristic = topo.euler_number();
    rep.output_vertices = out.n_vertices();
    rep.output_faces = out.n_faces();
    Ok((out, rep))
}

/// Keeps only the connected component (through edges) of largest area.
/// Returns the mesh and the number of components dropped.
pub fn keep_largest_component(mesh: &TriMesh) -> Result<(TriMesh, usize), PrepareError> {
    let topo = Topology::new(mesh);
    let nc = topo.n_components();
    if nc <= 1 {
        return Ok((mesh.clone(), 0));
    }
    let v = mesh.vertices();
    let mut area = vec![0.0; nc];
    for &f in mesh.faces() {
        if let Some(c) = topo.vertex_component(f[0] as usize) {
            area[c] += norm(tri_normal2(corners(v, f)));
        }
    }
    let best = (0..nc)
        .max_by(|&a, &b| area[a].total_cmp(&area[b]))
        .unwrap_or(0);
    let faces: Vec<[u32; 3]> = mesh
        .faces()
        .iter()
        .copied()
        .filter(|f| topo.vertex_component(f[0] as usize) == Some(best))
        .collect();
    let mut w = Work {
        v: v.to_vec(),
        f: faces,
    };
    let mut rep = RepairReport::default();
    compact(&mut w, &mut rep);
    Ok((TriMesh::new(w.v, w.f)?, nc - 1))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::{shapes, signed_volume};

    fn check_closed(m: &TriMesh) -> Topology {
        let t = Topology::new(m);
        assert!(
            t.is_watertight(),
            "boundary {} nm {}",
            t.n_boundary_edges(),
            t.n_nonmanifold_edges()
        );
        assert!(signed_volume(m) > 0.0);
        t
    }

    #[test]
    fn clean_mesh_is_unchanged() {
        let m = shapes::icosphere(2, 1.0);
        let (r, rep) = repair(&m).unwrap();
        assert!(rep.is_clean(), "{rep:?}");
        assert_eq!(r, m);
    }

    #[test]
    fn inverted_mesh_is_flipped() {
        let m = shapes::icosphere(1, 1.0);
        let (v, f) = m.into_parts();
        let f: Vec<[u32; 3]> = f.into_iter().map(|t| [t[0], t[2], t[1]]).collect();
        let (r, rep) = repair(&TriMesh::new(v, f).unwrap()).unwrap();
        assert!(rep.orientation_flipped);
        assert_eq!(rep.components_flipped, 1);
        check_closed(&r);
    }

    #[test]
    fn inconsistent_faces_are_reoriented() {
        let m = shapes::icosphere(2, 1.0);
        let (v, mut f) = m.into_parts();
        for (i, t) in f.iter_mut().enumerate() {
            if i % 7 == 0 {
                t.swap(0, 1);
            }
        }
        let n_flipped = f.len().div_ceil(7);
        let (r, rep) = repair(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(rep.faces_reoriented, n_flipped);
        assert!(!rep.orientation_flipped);
        check_closed(&r);
    }

    #[test]
    fn duplicates_degenerates_and_unreferenced() {
        let m = shapes::icosphere(1, 1.0);
        let (mut v, mut f) = m.into_parts();
        let f0 = f[0];
        f.push(f0); // exact duplicate
        f.push([f[3][0], f[3][2], f[3][1]]); // duplicate with other orientation
        f.push([0, 0, 5]); // repeated index
        v.push([7.0, 7.0, 7.0]); // unreferenced
        let (r, rep) = repair(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(rep.duplicate_faces_removed, 2);
        assert_eq!(rep.degenerate_faces_removed, 1);
        assert_eq!(rep.unreferenced_vertices_removed, 1);
        assert_eq!(r.n_faces(), 80);
        assert_eq!(check_closed(&r).euler_number(), 2);
    }

    #[test]
    fn welded_vertices() {
        // A cube whose faces each have their own vertices (like an STL soup).
        let m = shapes::unit_cube();
        let mut v = Vec::new();
        let mut f = Vec::new();
        for t in m.faces() {
            let b = v.len() as u32;
            for &i in t {
                v.push(m.vertices()[i as usize]);
            }
            f.push([b, b + 1, b + 2]);
        }
        let (r, rep) = repair(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(rep.vertices_welded, 36 - 8);
        assert_eq!(r.n_vertices(), 8);
        assert_eq!(check_closed(&r).euler_number(), 2);
    }

    #[test]
    fn holes_are_filled() {
        let m = shapes::icosphere(3, 1.0);
        let (v, f) = m.into_parts();
        // Remove all faces touching vertex 0 (a hexagonal / pentagonal hole)
        // and, separately, a larger patch around vertex 5.
        let c5 = v[5];
        let f: Vec<[u32; 3]> = f
            .into_iter()
            .filter(|t| {
                !t.contains(&0) && !t.iter().all(|&i| norm2(sub(v[i as usize], c5)) < 0.3 * 0.3)
            })
            .collect();
        let before = TriMesh::new(v.clone(), f.clone()).unwrap();
        assert!(Topology::new(&before).n_boundary_edges() > 0);
        let (r, rep) = repair(&before).unwrap();
        assert_eq!(rep.holes_filled, 2, "{rep:?}");
        assert_eq!(rep.holes_left_open, 0);
        let t = check_closed(&r);
        assert_eq!(t.euler_number(), 2);
        assert!((signed_volume(&r) - signed_volume(&shapes::icosphere(3, 1.0))).abs() < 0.02);
    }

    #[test]
    fn pinched_vertex_is_split() {
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
        ];
        let f = vec![
            [0, 2, 1],
            [0, 1, 3],
            [0, 3, 2],
            [1, 2, 3],
            [0, 5, 4],
            [0, 4, 6],
            [0, 6, 5],
            [4, 5, 6],
        ];
        let (r, rep) = repair(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(rep.nonmanifold_vertices_split, 1);
        assert_eq!(rep.vertices_added_by_split, 1);
        assert_eq!(r.n_vertices(), 8);
        let t = check_closed(&r);
        assert_eq!(t.n_components(), 2);
        assert_eq!(t.euler_number(), 4);
    }

    #[test]
    fn edge_shared_by_two_solids_is_cut() {
        // Two tetrahedra sharing the edge (0, 1) and nothing else.
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.2],
            [0.5, 0.5, 1.0],
            [0.5, -1.0, 0.2],
            [0.5, -0.5, -1.0],
        ];
        let tet = |a: u32, b: u32, c: u32, d: u32| {
            let p = [v[a as usize], v[b as usize], v[c as usize], v[d as usize]];
            let vol = dot(sub(p[1], p[0]), cross(sub(p[2], p[0]), sub(p[3], p[0])));
            let (b, c) = if vol > 0.0 { (b, c) } else { (c, b) };
            // Outward faces of tetra (a,b,c,d) with positive orientation.
            vec![[a, c, b], [a, b, d], [b, c, d], [a, d, c]]
        };
        let mut f = tet(0, 1, 2, 3);
        f.extend(tet(0, 1, 4, 5));
        let m = TriMesh::new(v, f).unwrap();
        assert_eq!(Topology::new(&m).n_nonmanifold_edges(), 1);
        assert!(signed_volume(&m) > 0.0);
        let (r, rep) = repair(&m).unwrap();
        assert_eq!(rep.nonmanifold_edges_found, 1);
        assert_eq!(rep.nonmanifold_faces_removed, 0);
        assert_eq!(r.n_vertices(), 8);
        let t = check_closed(&r);
        assert_eq!(t.n_components(), 2);
        assert_eq!(t.euler_number(), 4);
    }

    #[test]
    fn fin_face_is_removed() {
        // A closed sphere plus one extra face hanging on an edge.
        let m = shapes::icosphere(1, 1.0);
        let (mut v, mut f) = m.into_parts();
        let [a, b, _] = f[0];
        let pa = v[a as usize];
        let pb = v[b as usize];
        v.push(scale(add(pa, pb), 1.5));
        let n = (v.len() - 1) as u32;
        f.push([a, b, n]);
        let (r, rep) = repair(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(rep.nonmanifold_edges_found, 1);
        assert!(rep.nonmanifold_faces_removed >= 1);
        let t = check_closed(&r);
        assert_eq!(t.euler_number(), 2);
    }

    #[test]
    fn all_degenerate_is_an_error() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        let e = repair(&TriMesh::new(v, vec![[0, 1, 2], [0, 0, 1]]).unwrap()).unwrap_err();
        assert!(matches!(e, PrepareError::NoSurface(_)), "{e}");
        assert!(e.to_string().contains("degenerate"));
    }

    #[test]
    fn cap_is_removed_and_hole_closed() {
        // Split one edge of an octahedron by a vertex on it, add the cap face
        // (zero area) and split only one side: a T-junction closed by a cap.
        let m = shapes::icosphere(0, 1.0);
        let (mut v, mut f) = m.into_parts();
        let [a, b, c] = f[0];
        let mid = scale(add(v[a as usize], v[b as usize]), 0.5);
        v.push(mid);
        let m_ = (v.len() - 1) as u32;
        f[0] = [a, m_, c];
        f.push([m_, b, c]);
        f.push([a, b, m_]); // cap: zero area, closes the T-junction wrongly
        let (r, rep) = repair(&TriMesh::new(v, f).unwrap()).unwrap();
        assert_eq!(rep.degenerate_faces_removed, 1);
        let t = check_closed(&r);
        assert_eq!(t.euler_number(), 2);
        assert!(crate::geom::QualityStats::of(&r).min > 0.01);
    }
}
