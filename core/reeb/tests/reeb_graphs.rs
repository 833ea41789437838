#![allow(clippy::unwrap_used)]
//! Reeb graph construction: binned and exact modes on analytic shapes.

use dynmesh_mesh::{TriMesh, Topology, shapes};
use dynmesh_reeb::{binned_reeb_graph, exact_reeb_graph};

fn map(mesh: &TriMesh, f: impl Fn([f64; 3]) -> [f64; 3]) -> TriMesh {
    TriMesh::new(mesh.vertices().iter().map(|&p| f(p)).collect(), mesh.faces().to_vec()).unwrap()
}

fn field(mesh: &TriMesh, f: impl Fn([f64; 3]) -> f64) -> Vec<f64> {
    mesh.vertices().iter().map(|&p| f(p)).collect()
}

fn degrees(g: &dynmesh_graph::ReebGraph) -> Vec<usize> {
    let mut d = vec![0; g.n_nodes()];
    for e in &g.edges {
        d[e[0]] += 1;
        d[e[1]] += 1;
    }
    d
}

/// Deterministic pseudo-random numbers in [0, 1).
fn lcg(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

/// Closed genus-2 surface: boundary of a 5×3×1 voxel slab with two square holes.
fn genus2() -> TriMesh {
    let (nx, ny, nz) = (5usize, 3usize, 1usize);
    let filled = |i: i64, j: i64, k: i64| {
        i >= 0 && j >= 0 && k >= 0 && (i as usize) < nx && (j as usize) < ny && (k as usize) < nz && !((i == 1 || i == 3) && j == 1)
    };
    let id = |i: usize, j: usize, k: usize| (i + (nx + 1) * (j + (ny + 1) * k)) as u32;
    let mut v = Vec::new();
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                v.push([i as f64, j as f64, k as f64]);
            }
        }
    }
    let mut f = Vec::new();
    for i in 0..nx as i64 {
        for j in 0..ny as i64 {
            for k in 0..nz as i64 {
                if !filled(i, j, k) {
                    continue;
                }
                for axis in 0..3 {
                    for side in [0i64, 1] {
                        let mut d = [0i64; 3];
                        d[axis] = if side == 1 { 1 } else { -1 };
                        if filled(i + d[0], j + d[1], k + d[2]) {
                            continue;
                        }
                        // Quad corners on the face, then orient outward.
                        let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
                        let mut c = [[0usize; 3]; 4];
                        let base = [i as usize, j as usize, k as usize];
                        for (q, (u, w)) in [(0, 0), (1, 0), (1, 1), (0, 1)].into_iter().enumerate() {
                            let mut p = base;
                            p[axis] += side as usize;
                            p[a1] += u;
                            p[a2] += w;
                            c[q] = p;
                        }
                        let q: Vec<u32> = c.iter().map(|p| id(p[0], p[1], p[2])).collect();
                        // (a1, a2, axis) is right-handed: counter-clockwise quad has normal +axis.
                        if side == 1 {
                            f.push([q[0], q[1], q[2]]);
                            f.push([q[0], q[2], q[3]]);
                        } else {
                            f.push([q[0], q[2], q[1]]);
                            f.push([q[0], q[3], q[2]]);
                        }
                    }
                }
            }
        }
    }
    TriMesh::new(v, f).unwrap()
}

#[test]
fn stretched_sphere_height_binned_is_a_path() {
    let m = map(&shapes::icosphere(3, 1.0), |p| [p[0], p[1], 3.0 * p[2]]);
    let z = field(&m, |p| p[2]);
    let g = binned_reeb_graph(&m, &z, 12).unwrap();
    assert_eq!(g.n_nodes(), 12);
    assert!(degrees(&g).iter().all(|&d| d <= 2));
    assert_eq!(g.n_components(), 1);
    assert_eq!(g.betti_1(), 0);
    for (i, nd) in g.nodes.iter().enumerate() {
        assert_eq!(nd.bin, i);
        assert_eq!(nd.n_vertices, nd.vertices.len());
    }
    assert!(g.nodes.windows(2).all(|w| w[0].f_value < w[1].f_value && w[0].pos[2] < w[1].pos[2]));
    assert_eq!(g.edges, (0..11).map(|i| [i, i + 1]).collect::<Vec<_>>());
    let total: usize = g.nodes.iter().map(|n| n.n_vertices).sum();
    assert_eq!(total, m.n_vertices());
}

#[test]
fn stretched_sphere_height_exact_is_one_arc() {
    let m = map(&shapes::icosphere(3, 1.0), |p| [p[0], p[1], 3.0 * p[2]]);
    for f in [field(&m, |p| p[2]), field(&m, |p| p[2] + 1e-3 * p[0] + 1e-4 * p[1])] {
        let g = exact_reeb_graph(&m, &f, 30).unwrap();
        assert_eq!(g.n_nodes(), 2, "{:?}", g.nodes.iter().map(|n| n.f_value).collect::<Vec<_>>());
        assert_eq!(g.edges, vec![[0, 1]]);
        assert!(g.nodes[0].f_value < g.nodes[1].f_value);
        assert_eq!(g.nodes[0].n_vertices, 1);
        assert_eq!(g.nodes[1].n_vertices, m.n_vertices() - 1);
        assert_eq!((g.nodes[0].bin, g.nodes[1].bin), (0, 29));
    }
}

fn upright_torus_res(nu: usize, nv: usize) -> TriMesh {
    // Axis z → x: the ring stands in the y–z plane.
    map(&shapes::torus(2.0, 0.6, nu, nv), |p| [p[2], p[0], p[1]])
}

fn upright_torus() -> TriMesh {
    upright_torus_res(48, 24)
}

#[test]
fn upright_torus_has_one_cycle_in_both_modes() {
    let m = upright_torus();
    let f = field(&m, |p| p[2] + 1e-3 * p[0] + 1e-4 * p[1]);
    let e = exact_reeb_graph(&m, &f, 0).unwrap();
    assert_eq!(e.betti_1(), 1);
    assert_eq!(e.n_nodes(), 4);
    assert_eq!(e.n_edges(), 4);
    // Two arcs between the two saddles.
    assert_eq!(e.edges, vec![[0, 1], [1, 2], [1, 2], [2, 3]]);
    // Binned mode needs bands wider than the edges along the field
    // (48×24 has ~0.3-long edges for 0.26-wide bands: spurious loops).
    let fine = upright_torus_res(96, 48);
    let f = field(&fine, |p| p[2] + 1e-3 * p[0] + 1e-4 * p[1]);
    assert_eq!(exact_reeb_graph(&fine, &f, 0).unwrap().betti_1(), 1);
    for bins in [20, 25, 30] {
        let b = binned_reeb_graph(&fine, &f, bins).unwrap();
        assert_eq!(b.betti_1(), 1, "bins = {bins}");
        assert_eq!(b.n_components(), 1);
    }
}

#[test]
fn torus_random_fields_exact_betti_is_genus() {
    let m = upright_torus();
    for seed in 0..5 {
        let f = lcg(seed, m.n_vertices());
        let g = exact_reeb_graph(&m, &f, 10).unwrap();
        assert_eq!(g.betti_1(), 1, "seed {seed}");
        assert_eq!(g.n_components(), 1);
        let total: usize = g.nodes.iter().map(|n| n.n_vertices).sum();
        assert_eq!(total, m.n_vertices());
    }
}

#[test]
fn genus_two_slab_exact_betti_is_two() {
    let m = genus2();
    let t = Topology::new(&m);
    assert!(t.is_watertight());
    assert_eq!(t.euler_number(), -2);
    let f = field(&m, |p| p[0] + 1e-3 * p[1] + 1e-4 * p[2]);
    let g = exact_reeb_graph(&m, &f, 0).unwrap();
    assert_eq!(g.betti_1(), 2);
    assert_eq!(g.n_components(), 1);
    // Other smooth directions (every saddle simple) also give the genus.
    for (a, b, c) in [(1.0, 0.3, 0.05), (0.2, 1.0, 0.01), (0.7, -0.7, 0.1), (1.0, 0.0, 1.0)] {
        let g = exact_reeb_graph(&m, &field(&m, |p| a * p[0] + b * p[1] + c * p[2] + 1e-4 * p[0] * p[1]), 0).unwrap();
        assert_eq!(g.betti_1(), 2, "direction {a} {b} {c}");
    }
    // Random fields create multi-saddles (a vertex whose lower link has ≥ 3
    // pieces) that the quotient merges into one node: never more loops than
    // the genus.
    for seed in 10..20 {
        let g = exact_reeb_graph(&m, &lcg(seed, m.n_vertices()), 0).unwrap();
        assert!(g.betti_1() <= 2, "seed {seed}");
        assert_eq!(g.n_components(), 1);
    }
    // Two tori side by side (disconnected): two components, betti 2.
    let two = shapes::concat(&[upright_torus(), shapes::translate(&upright_torus(), [0.0, 10.0, 0.0])]);
    let g = exact_reeb_graph(&two, &field(&two, |p| p[2] + 1e-3 * p[0] + 1e-4 * p[1]), 0).unwrap();
    assert_eq!((g.n_components(), g.betti_1()), (2, 2));
}

#[test]
fn open_surfaces_and_bad_input() {
    // Open cylinder along z: an interval (boundary circles are min/max sets).
    let c = shapes::open_cylinder(1.0, 3.0, 24, 10);
    let f = field(&c, |p| p[2] + 1e-3 * p[0] + 1e-4 * p[1]);
    let g = exact_reeb_graph(&c, &f, 0).unwrap();
    assert_eq!((g.n_components(), g.betti_1()), (1, 0));
    let g = binned_reeb_graph(&c, &f, 5).unwrap();
    assert_eq!((g.n_nodes(), g.n_edges()), (5, 4));
    // Constant field: one band, one node per component.
    let s = shapes::icosphere(2, 1.0);
    let g = binned_reeb_graph(&s, &vec![1.0; s.n_vertices()], 10).unwrap();
    assert_eq!((g.n_nodes(), g.n_edges()), (1, 0));
    let g = exact_reeb_graph(&s, &vec![1.0; s.n_vertices()], 10).unwrap();
    assert_eq!(g.betti_1(), 0);
    assert!(binned_reeb_graph(&s, &[0.0], 10).unwrap_err().to_string().contains("scalar field"));
    assert!(binned_reeb_graph(&s, &vec![0.0; s.n_vertices()], 0).unwrap_err().to_string().contains("bins"));
    let mut nan = vec![0.0; s.n_vertices()];
    nan[3] = f64::NAN;
    assert!(exact_reeb_graph(&s, &nan, 1).unwrap_err().to_string().contains("vertex 3"));
}

