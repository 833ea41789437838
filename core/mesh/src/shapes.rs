//! Analytic test shapes, built exactly (no randomness), with faces
//! counter-clockwise seen from outside (outward normals, positive volume).
//!
//! Public so that the tests of other crates can reuse them. Parameters below
//! their minimum are raised to it (e.g. fewer than 3 segments around), so
//! every function returns a valid, non-empty mesh.

use crate::trimesh::TriMesh;
use std::collections::HashMap;
use std::f64::consts::PI;

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Flips every face whose winding normal points against `outward(centroid)`.
fn orient(vertices: &[[f64; 3]], faces: &mut [[u32; 3]], outward: impl Fn([f64; 3]) -> [f64; 3]) {
    for f in faces.iter_mut() {
        let [a, b, c] = [vertices[f[0] as usize], vertices[f[1] as usize], vertices[f[2] as usize]];
        let n = cross(sub(b, a), sub(c, a));
        let centroid = [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0, (a[2] + b[2] + c[2]) / 3.0];
        if dot(n, outward(centroid)) < 0.0 {
            f.swap(1, 2);
        }
    }
}

/// Icosphere of radius `radius` centred at the origin: the icosahedron with
/// every triangle split in four `subdivisions` times, new vertices projected
/// onto the sphere. `10·4^s + 2` vertices, `20·4^s` faces, genus 0.
pub fn icosphere(subdivisions: u32, radius: f64) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let normalize = |p: [f64; 3]| {
        let n = dot(p, p).sqrt();
        [p[0] / n, p[1] / n, p[2] / n]
    };
    for p in v.iter_mut() {
        *p = normalize(*p);
    }
    for _ in 0..subdivisions.min(8) {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut nf = Vec::with_capacity(f.len() * 4);
        for tri in &f {
            let mut m = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                m[k] = *mid.entry(key).or_insert_with(|| {
                    let (pa, pb) = (v[a as usize], v[b as usize]);
                    v.push(normalize([pa[0] + pb[0], pa[1] + pb[1], pa[2] + pb[2]]));
                    (v.len() - 1) as u32
                });
            }
            nf.push([tri[0], m[0], m[2]]);
            nf.push([tri[1], m[1], m[0]]);
            nf.push([tri[2], m[2], m[1]]);
            nf.push([m[0], m[1], m[2]]);
        }
        f = nf;
    }
    for p in v.iter_mut() {
        *p = [p[0] * radius, p[1] * radius, p[2] * radius];
    }
    orient(&v, &mut f, |c| c);
    TriMesh::from_parts_unchecked(v, f)
}

/// Torus around the z axis: tube centre circle of radius `major` in the
/// z = 0 plane, tube radius `minor`; `nu ≥ 3` segments around the axis,
/// `nv ≥ 3` around the tube. `nu·nv` vertices, `2·nu·nv` faces, genus 1.
pub fn torus(major: f64, minor: f64, nu: usize, nv: usize) -> TriMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut v = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = 2.0 * PI * i as f64 / nu as f64;
        for j in 0..nv {
            let w = 2.0 * PI * j as f64 / nv as f64;
            let r = major + minor * w.cos();
            v.push([r * u.cos(), r * u.sin(), minor * w.sin()]);
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut f = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    orient(&v, &mut f, |c| {
        let rho = (c[0] * c[0] + c[1] * c[1]).sqrt().max(f64::MIN_POSITIVE);
        [c[0] - major * c[0] / rho, c[1] - major * c[1] / rho, c[2]]
    });
    TriMesh::from_parts_unchecked(v, f)
}

/// Open cylinder (no caps) of radius `radius` around the z axis from z = 0 to
/// z = `height`: `nu ≥ 3` segments around, `nv ≥ 1` segments along the axis.
/// `nu·(nv+1)` vertices, `2·nu·nv` faces, `2·nu` boundary edges.
pub fn open_cylinder(radius: f64, height: f64, nu: usize, nv: usize) -> TriMesh {
    let (nu, nv) = (nu.max(3), nv.max(1));
    let mut v = Vec::with_capacity(nu * (nv + 1));
    for k in 0..=nv {
        let z = height * k as f64 / nv as f64;
        for i in 0..nu {
            let u = 2.0 * PI * i as f64 / nu as f64;
            v.push([radius * u.cos(), radius * u.sin(), z]);
        }
    }
    let id = |k: usize, i: usize| (k * nu + i % nu) as u32;
    let mut f = Vec::with_capacity(2 * nu * nv);
    for k in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (id(k, i), id(k, i + 1), id(k + 1, i + 1), id(k + 1, i));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    orient(&v, &mut f, |c| [c[0], c[1], 0.0]);
    TriMesh::from_parts_unchecked(v, f)
}

/// The unit cube `[0, 1]³`: 8 vertices, 12 triangles, volume 1, area 6.
pub fn unit_cube() -> TriMesh {
    let mut v = Vec::with_capacity(8);
    for i in 0..8u32 {
        v.push([f64::from(i & 1), f64::from((i >> 1) & 1), f64::from((i >> 2) & 1)]);
    }
    let mut f: Vec<[u32; 3]> = vec![
        [0, 1, 3],
        [0, 3, 2],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 3, 7],
        [1, 7, 5],
    ];
    orient(&v, &mut f, |c| [c[0] - 0.5, c[1] - 0.5, c[2] - 0.5]);
    TriMesh::from_parts_unchecked(v, f)
}

/// A flat grid over `[0, size]²` in the z = 0 plane with `nx × ny` cells
/// (`nx, ny ≥ 1`), each split into two triangles, normals along +z.
/// Vertex `(i, j)` has index `j·(nx+1) + i`.
pub fn planar_grid(nx: usize, ny: usize, size: f64) -> TriMesh {
    let (nx, ny) = (nx.max(1), ny.max(1));
    let mut v = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            v.push([size * i as f64 / nx as f64, size * j as f64 / ny as f64, 0.0]);
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut f = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            // Alternate the diagonal so that the grid is not biased.
            if (i + j) % 2 == 0 {
                f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            } else {
                f.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                f.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    TriMesh::from_parts_unchecked(v, f)
}

/// The mesh moved by `offset` (same connectivity).
pub fn translate(mesh: &TriMesh, offset: [f64; 3]) -> TriMesh {
    let v = mesh.vertices().iter().map(|p| [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]]).collect();
    TriMesh::from_parts_unchecked(v, mesh.faces().to_vec())
}

/// All meshes in one, vertex indices of later meshes shifted; nothing is
/// welded (coincident vertices stay distinct). An empty slice gives a single
/// degenerate triangle at the origin, so that the result is always a valid mesh.
pub fn concat(meshes: &[TriMesh]) -> TriMesh {
    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut f: Vec<[u32; 3]> = Vec::new();
    for m in meshes {
        let off = v.len() as u32;
        v.extend_from_slice(m.vertices());
        f.extend(m.faces().iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
    }
    if f.is_empty() {
        return TriMesh::from_parts_unchecked(vec![[0.0; 3]], vec![[0, 0, 0]]);
    }
    TriMesh::from_parts_unchecked(v, f)
}
