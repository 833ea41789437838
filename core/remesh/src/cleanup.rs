//! Local simplification of closed manifold meshes: collapse of short edges
//! (with the link condition, so the topology never changes) and removal of
//! valence-3 vertices. Used on marching-cubes output, whose triangles
//! degenerate where the surface passes close to a grid corner.

use std::collections::HashSet;

use crate::geom::{add, corners, dot, norm2, scale, sub, tri_normal2, tri_quality};

struct EditMesh {
    v: Vec<[f64; 3]>,
    f: Vec<[u32; 3]>,
    f_alive: Vec<bool>,
    v_alive: Vec<bool>,
    vf: Vec<Vec<u32>>,
}

impl EditMesh {
    fn new(v: Vec<[f64; 3]>, f: Vec<[u32; 3]>) -> Self {
        let mut vf = vec![Vec::new(); v.len()];
        for (i, t) in f.iter().enumerate() {
            for &x in t {
                vf[x as usize].push(i as u32);
            }
        }
        let n = f.len();
        let nv = v.len();
        Self {
            v,
            f,
            f_alive: vec![true; n],
            v_alive: vec![true; nv],
            vf,
        }
    }

    fn neighbours(&self, a: u32) -> HashSet<u32> {
        let mut s = HashSet::new();
        for &fi in &self.vf[a as usize] {
            for &x in &self.f[fi as usize] {
                if x != a {
                    s.insert(x);
                }
            }
        }
        s
    }

    /// Collapses edge `(a, b)` into `b` at the midpoint when that keeps the
    /// mesh a manifold with the same topology and flips no face.
    fn collapse(&mut self, a: u32, b: u32, min_q: f64) -> bool {
        let shared: Vec<u32> = self.vf[a as usize]
            .iter()
            .copied()
            .filter(|&fi| self.f[fi as usize].contains(&b))
            .collect();
        if shared.len() != 2 {
            return false;
        }
        let opp: Vec<u32> = shared
            .iter()
            .filter_map(|&fi| {
                self.f[fi as usize]
                    .iter()
                    .copied()
                    .find(|&x| x != a && x != b)
            })
            .collect();
        if opp.len() != 2 || opp[0] == opp[1] {
            return false;
        }
        let na = self.neighbours(a);
        let nb = self.neighbours(b);
        let common: Vec<u32> = na.intersection(&nb).copied().collect();
        if common.len() != 2 || !common.contains(&opp[0]) || !common.contains(&opp[1]) {
            return false; // link condition
        }
        // The merged vertex has |N(a)| + |N(b)| − 4 neighbours; keep at least 4.
        if na.len() + nb.len() < 8 {
            return false;
        }
        for &c in &opp {
            if self.vf[c as usize].len() <= 3 {
                return false;
            }
        }
        let p = scale(add(self.v[a as usize], self.v[b as usize]), 0.5);
        // No flipped or too poor face.
        for &x in &[a, b] {
            for &fi in &self.vf[x as usize] {
                let t = self.f[fi as usize];
                if t.contains(&a) && t.contains(&b) {
                    continue;
                }
                let old = tri_normal2(corners(&self.v, t));
                let mut pts = corners(&self.v, t);
                for k in 0..3 {
                    if t[k] == x {
                        pts[k] = p;
                    }
                }
                let new = tri_normal2(pts);
                if dot(old, new) <= 0.0 || tri_quality(pts) < min_q {
                    return false;
                }
            }
        }
        for &fi in &shared {
            self.f_alive[fi as usize] = false;
        }
        let moved: Vec<u32> = self.vf[a as usize]
            .iter()
            .copied()
            .filter(|fi| !shared.contains(fi))
            .collect();
        for &fi in &moved {
            for x in self.f[fi as usize].iter_mut() {
                if *x == a {
                    *x = b;
                }
            }
        }
        let mut nbf: Vec<u32> = self.vf[b as usize]
            .iter()
            .copied()
            .filter(|fi| !shared.contains(fi))
            .collect();
        nbf.extend(moved);
        self.vf[b as usize] = nbf;
        self.vf[a as usize].clear();
        self.v_alive[a as usize] = false;
        for &c in &opp {
            self.vf[c as usize].retain(|fi| !shared.contains(fi));
        }
        self.v[b as usize] = p;
        true
    }

    /// Replaces the three faces of a valence-3 vertex by one.
    fn remove_valence3(&mut self, x: u32) -> bool {
        let fs = self.vf[x as usize].clone();
        if fs.len() != 3 {
            return false;
        }
        // Ring order: for face (x, p, q) the ring goes p → q.
        let mut next = Vec::new();
        for &fi in &fs {
            let t = self.f[fi as usize];
            let Some(k) = (0..3).find(|&k| t[k] == x) else {
                return false;
            };
            next.push((t[(k + 1) % 3], t[(k + 2) % 3]));
        }
        let a = next[0].0;
        let b = next[0].1;
        let Some(&(_, c)) = next.iter().find(|e| e.0 == b) else {
            return false;
        };
        if c == a || !next.iter().any(|e| e.0 == c && e.1 == a) {
            return false;
        }
        for &y in &[a, b, c] {
            if self.vf[y as usize].len() <= 3 {
                return false;
            }
        }
        // The new face must not exist already.
        let exists = self.vf[a as usize].iter().any(|&fi| {
            let t = self.f[fi as usize];
            !fs.contains(&fi) && t.contains(&b) && t.contains(&c)
        });
        if exists {
            return false;
        }
        for &fi in &fs {
            self.f_alive[fi as usize] = false;
        }
        let keep = fs[0];
        self.f[keep as usize] = [a, b, c];
        self.f_alive[keep as usize] = true;
        for &y in &[a, b, c] {
            self.vf[y as usize].retain(|fi| !fs.contains(fi));
            self.vf[y as usize].push(keep);
        }
        self.vf[x as usize].clear();
        self.v_alive[x as usize] = false;
        true
    }

    fn into_parts(self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut map = vec![u32::MAX; self.v.len()];
        let mut v = Vec::new();
        for (i, &alive) in self.v_alive.iter().enumerate() {
            if alive && !self.vf[i].is_empty() {
                map[i] = v.len() as u32;
                v.push(self.v[i]);
            }
        }
        let f = self
            .f
            .iter()
            .zip(&self.f_alive)
            .filter(|(_, a)| **a)
            .map(|(t, _)| [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]])
            .filter(|t| t.iter().all(|&x| x != u32::MAX))
            .collect();
        (v, f)
    }
}

/// Collapses every edge shorter than `min_len` (shortest first) whose
/// collapse keeps the topology and flips no face, then removes the valence-3
/// vertices. Input must be a closed manifold; returns the new arrays.
pub(crate) fn simplify(
    v: Vec<[f64; 3]>,
    f: Vec<[u32; 3]>,
    min_len: f64,
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut m = EditMesh::new(v, f);
    let mut edges: Vec<(f64, u32, u32)> = Vec::new();
    for t in &m.f {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a < b {
                let l = norm2(sub(m.v[a as usize], m.v[b as usize]));
                if l < min_len * min_len {
                    edges.push((l, a, b));
                }
            }
        }
    }
    edges.sort_by(|x, y| x.0.total_cmp(&y.0));
    for &(_, a, b) in &edges {
        if !m.v_alive[a as usize] || !m.v_alive[b as usize] {
            continue;
        }
        if norm2(sub(m.v[a as usize], m.v[b as usize])) >= min_len * min_len {
            continue;
        }
        m.collapse(a, b, 0.05);
    }
    for x in 0..m.v.len() as u32 {
        if m.v_alive[x as usize] && m.vf[x as usize].len() == 3 {
            m.remove_valence3(x);
        }
    }
    m.into_parts()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::{Topology, TriMesh, shapes};

    #[test]
    fn collapses_keep_topology() {
        let m = shapes::icosphere(3, 1.0);
        // Every edge is "short": collapse as many as allowed.
        let (v, f) = simplify(m.vertices().to_vec(), m.faces().to_vec(), 0.2);
        let r = TriMesh::new(v, f).unwrap();
        assert!(r.n_vertices() < m.n_vertices());
        let t = Topology::new(&r);
        assert!(t.is_watertight());
        assert_eq!(t.euler_number(), 2);
        assert!(dynmesh_mesh::signed_volume(&r) > 0.0);
    }

    #[test]
    fn valence3_removed() {
        // Octahedron with one face split by a centre vertex.
        let m = shapes::icosphere(0, 1.0);
        let (mut v, mut f) = m.into_parts();
        let [a, b, c] = f[0];
        let p = scale(
            add(add(v[a as usize], v[b as usize]), v[c as usize]),
            1.0 / 3.0,
        );
        v.push(p);
        let x = (v.len() - 1) as u32;
        f[0] = [a, b, x];
        f.push([b, c, x]);
        f.push([c, a, x]);
        let (v2, f2) = simplify(v, f, 0.0);
        assert_eq!(v2.len(), 12);
        assert_eq!(f2.len(), 20);
        assert!(Topology::new(&TriMesh::new(v2, f2).unwrap()).is_watertight());
    }
}
