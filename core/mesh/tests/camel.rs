//! Topology and global geometry of the ten camel frames of
//! `examples/Mesh_models/scene1`, measured as stored (no welding).
//!
//! What the data contain (found by analysis, hardcoded below):
//! - frames 2 and 5 are closed 2-manifolds of genus 0;
//! - frames 0, 1, 3, 4, 7, 8 contain repeated triangles (the same three
//!   indices, usually with both windings, frame 0 one triangle three times),
//!   which put their edges in four faces;
//! - frames 0 and 9 also have edges in four faces without repeated
//!   triangles (two sheets meeting along an edge);
//! - frames 1, 3, 4, 6, 7, 8 have a pinched vertex (non-manifold vertex on
//!   no non-manifold edge); frame 6 has nothing else wrong.
//!
//! No frame has a boundary edge, and every frame is one component.

#![allow(clippy::unwrap_used)]

mod support;

use dynmesh_mesh::{ALL_COLUMNS, Metric, Topology, global_geometry};
use std::collections::HashMap;
use support::obj::{camel_path, load_obj};

struct Expected {
    n_vertices: usize,
    n_faces: usize,
    n_edges: usize,
    /// Edges in more than two faces (all of them are in exactly four).
    n_nonmanifold_edges: usize,
    /// Groups of faces with the same vertex set (repeated triangles).
    n_repeated_triangles: usize,
    nonmanifold_vertices: &'static [usize],
    /// Non-manifold vertices on no non-manifold edge.
    pinched_vertices: &'static [usize],
    euler: i64,
}

const fn e(
    n_vertices: usize,
    n_edges: usize,
    n_nonmanifold_edges: usize,
    n_repeated_triangles: usize,
    nonmanifold_vertices: &'static [usize],
    pinched_vertices: &'static [usize],
    euler: i64,
) -> Expected {
    Expected {
        n_vertices,
        n_faces: 10000,
        n_edges,
        n_nonmanifold_edges,
        n_repeated_triangles,
        nonmanifold_vertices,
        pinched_vertices,
        euler,
    }
}

const EXPECTED: [Expected; 10] = [
    e(4999, 14995, 5, 1, &[4914, 4920, 4921, 4926, 4961, 4973, 4988], &[], 4),
    e(5001, 14999, 1, 1, &[4921, 4923, 4932], &[4923], 2),
    e(5002, 15000, 0, 0, &[], &[], 2),
    e(5001, 14998, 2, 2, &[4916, 4918, 4921, 4923, 4930], &[4921], 3),
    e(5001, 14998, 2, 2, &[4250, 4333, 4918, 4923, 4926], &[4926], 3),
    e(5002, 15000, 0, 0, &[], &[], 2),
    e(5001, 15000, 0, 0, &[4926], &[4926], 1),
    e(5001, 14999, 1, 1, &[4908, 4914, 4919], &[4914], 2),
    e(5001, 14999, 1, 1, &[4912, 4918, 4922], &[4922], 2),
    e(5000, 14999, 1, 0, &[4924, 4929], &[], 1),
];

#[test]
fn camel_topology_table() {
    for (frame, x) in EXPECTED.iter().enumerate() {
        let m = load_obj(&camel_path(frame)).unwrap();
        let t = Topology::new(&m);
        let counts = t.edge_face_counts();
        let c4 = counts.iter().filter(|&&c| c == 4).count();
        println!(
            "frame {frame}: V={} F={} E={} boundary={} nm_edges={} (in 4 faces: {c4}) nm_vertices={:?} components={} chi={} watertight={} genus={}",
            m.n_vertices(),
            m.n_faces(),
            t.n_edges(),
            t.n_boundary_edges(),
            t.n_nonmanifold_edges(),
            t.nonmanifold_vertices(),
            t.n_components(),
            t.euler_number(),
            t.is_watertight(),
            t.genus()
        );
        assert_eq!(m.n_vertices(), x.n_vertices, "frame {frame}");
        assert_eq!(t.n_referenced_vertices(), x.n_vertices, "frame {frame}");
        assert_eq!(m.n_faces(), x.n_faces, "frame {frame}");
        assert_eq!(t.n_edges(), x.n_edges, "frame {frame}");
        assert_eq!(t.n_boundary_edges(), 0, "frame {frame}");
        assert_eq!(t.n_nonmanifold_edges(), x.n_nonmanifold_edges, "frame {frame}");
        assert_eq!(c4, x.n_nonmanifold_edges, "frame {frame}: every non-manifold edge is in four faces");
        assert_eq!(t.nonmanifold_vertices(), x.nonmanifold_vertices, "frame {frame}");
        assert_eq!(t.n_components(), 1, "frame {frame}");
        assert_eq!(t.euler_number(), x.euler, "frame {frame}");

        let mut groups: HashMap<[u32; 3], usize> = HashMap::new();
        for f in m.faces() {
            let mut k = *f;
            k.sort_unstable();
            *groups.entry(k).or_default() += 1;
        }
        assert_eq!(groups.values().filter(|&&n| n > 1).count(), x.n_repeated_triangles, "frame {frame}");
        let on_nm_edge: Vec<usize> = t
            .edges()
            .iter()
            .zip(counts)
            .filter(|(_, c)| **c > 2)
            .flat_map(|(e, _)| [e[0] as usize, e[1] as usize])
            .collect();
        let pinched: Vec<usize> =
            t.nonmanifold_vertices().into_iter().filter(|v| !on_nm_edge.contains(v)).collect();
        assert_eq!(pinched, x.pinched_vertices, "frame {frame}");

        let watertight = frame == 2 || frame == 5;
        assert_eq!(t.is_watertight(), watertight, "frame {frame}");
        assert!(t.is_closed());
        assert_eq!(t.is_manifold(), watertight);
        if watertight {
            assert_eq!(t.genus(), 0.0);
        } else {
            assert!(t.genus().is_nan());
        }
    }
}

#[test]
fn camel_global_geometry_is_sane() {
    let mut previous = None;
    for frame in 0..10 {
        let m = load_obj(&camel_path(frame)).unwrap();
        let g = global_geometry(&m, &Metric::ALL);
        let cols = g.columns(&Metric::ALL, previous);
        assert_eq!(cols.iter().map(|c| c.0).collect::<Vec<_>>(), ALL_COLUMNS.to_vec());
        for (name, v) in &cols {
            if *name == "genus" && !g.is_watertight {
                assert!(v.is_nan());
            } else {
                assert!(v.is_finite(), "frame {frame}: {name} = {v}");
            }
        }
        assert!(g.volume > 0.0);
        assert!(g.sphericity > 0.0 && g.sphericity < 1.0);
        assert!(g.convexity > 0.0 && g.convexity < 1.0);
        assert!(g.mean_mean_curvature > 0.0);
        assert!(g.elongation >= 1.0 && g.flatness >= 1.0);
        if g.is_watertight {
            // Gauss–Bonnet on the genus-0 frames.
            assert!((g.mean_gaussian_curvature * g.area - 4.0 * std::f64::consts::PI).abs() < 1e-9);
        }
        if frame > 0 {
            let d = cols.iter().find(|c| c.0 == "cm_displacement").unwrap().1;
            assert!(d > 0.0 && d < 0.2, "frame {frame}: displacement {d}");
        }
        previous = Some(g.center);
    }
}
