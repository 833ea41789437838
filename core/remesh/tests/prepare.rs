//! End-to-end tests of `prepare_mesh` and the remeshers on synthetic and
//! real (camel) meshes.

use std::f64::consts::PI;
use std::path::PathBuf;

use dynmesh_mesh::{Topology, TriMesh, shapes, signed_volume};
use dynmesh_remesh::{
    Normalization, PrepareError, PrepareOptions, PreparedMesh, RemeshMethod, face_quality,
    prepare_mesh, remesh_acvd, remesh_implicit, repair,
};

fn lcg(s: &mut u64) -> f64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*s >> 11) as f64) / ((1u64 << 53) as f64)
}

/// icosphere(4, 1) with deterministic noise on every coordinate.
fn noisy_icosphere(amp: f64) -> TriMesh {
    let m = shapes::icosphere(4, 1.0);
    let mut s = 12345u64;
    let v = m
        .vertices()
        .iter()
        .map(|p| [0, 1, 2].map(|k| p[k] + amp * (2.0 * lcg(&mut s) - 1.0)))
        .collect();
    m.with_vertices(v).expect("finite")
}

fn camel_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/Mesh_models/scene1")
}

fn camel(i: usize) -> TriMesh {
    dynmesh_meshio::read_mesh(&camel_dir().join(format!("model_{i}.obj"))).expect("camel frame")
}

fn volume_centroid(m: &TriMesh) -> [f64; 3] {
    let mut c = [0.0; 3];
    let mut v6 = 0.0;
    for f in m.faces() {
        let p = [
            m.vertices()[f[0] as usize],
            m.vertices()[f[1] as usize],
            m.vertices()[f[2] as usize],
        ];
        let d = p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1])
            - p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0])
            + p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
        v6 += d;
        for k in 0..3 {
            c[k] += d * (p[0][k] + p[1][k] + p[2][k]);
        }
    }
    c.map(|x| x / (4.0 * v6))
}

/// Everything a prepared mesh must satisfy, whatever the method.
fn check_prepared(p: &PreparedMesh, euler: i64) {
    let m = &p.mesh;
    let t = Topology::new(m);
    assert!(t.is_watertight(), "not watertight: {:?}", p.report.lines());
    assert_eq!(t.n_components(), 1);
    assert_eq!(t.euler_number(), euler, "{:?}", p.report.lines());
    assert_eq!(t.n_referenced_vertices(), m.n_vertices());
    let vol = signed_volume(m);
    assert!(vol > 0.0, "inward orientation");
    let r_eq = (3.0 * vol / (4.0 * PI)).cbrt();
    assert!((r_eq - 1.0).abs() < 1e-9, "R_eq = {r_eq}");
    let c = volume_centroid(m);
    assert!(c.iter().all(|x| x.abs() < 1e-9), "centroid {c:?}");
    assert!(p.report.watertight);
    assert_eq!(p.report.euler_characteristic, euler);
    assert_eq!(p.report.output_vertices, m.n_vertices());
    // Reported quality is the actual one.
    let q = face_quality(m);
    let qmin = q.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((qmin - p.report.quality_output.min).abs() < 1e-12);
    assert_eq!(p.report.quality_target_met, qmin >= 0.3);
    assert!(!p.report.lines().is_empty());
}

fn within(n: usize, target: usize, tol: f64) -> bool {
    (n as f64 / target as f64 - 1.0).abs() <= tol
}

#[test]
fn noisy_icosphere_through_every_method() {
    let m = noisy_icosphere(0.01);
    assert!(face_quality(&m).iter().copied().fold(1.0, f64::min) < 0.9);
    let target = 1500;
    for (method, used, tol) in [
        (RemeshMethod::Auto, RemeshMethod::Acvd, 0.10),
        (RemeshMethod::Acvd, RemeshMethod::Acvd, 0.10),
        (RemeshMethod::Implicit, RemeshMethod::Implicit, 0.20),
    ] {
        let opts = PrepareOptions {
            target_vertices: Some(target),
            remesh: method,
            ..Default::default()
        };
        let p = prepare_mesh(&m, &opts).unwrap_or_else(|e| panic!("{method}: {e}"));
        check_prepared(&p, 2);
        assert_eq!(p.report.method_used, used);
        assert!(
            within(p.mesh.n_vertices(), target, tol),
            "{method}: {} vertices",
            p.mesh.n_vertices()
        );
        assert!(
            p.report.quality_target_met,
            "{method}: {:?}",
            p.report.lines()
        );
        // Still a sphere of radius 1: every vertex within 5 % of it.
        for v in p.mesh.vertices() {
            let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!((r - 1.0).abs() < 0.05, "{method}: radius {r}");
        }
    }
    // Keep the connectivity.
    for method in [RemeshMethod::None, RemeshMethod::Auto] {
        let opts = PrepareOptions {
            remesh: method,
            ..Default::default()
        };
        let p = prepare_mesh(&m, &opts).expect("none");
        check_prepared(&p, 2);
        assert_eq!(p.report.method_used, RemeshMethod::None);
        assert_eq!(p.mesh.n_vertices(), m.n_vertices());
        assert!(p.report.quality_target_met);
    }
}

#[test]
fn physical_units_round_trip() {
    // A sphere of radius 3 centred at (10, -5, 2), in "micrometres".
    let m = shapes::translate(&shapes::icosphere(3, 3.0), [10.0, -5.0, 2.0]);
    let p = prepare_mesh(&m, &PrepareOptions::with_target(500)).expect("prepare");
    check_prepared(&p, 2);
    let n = p.normalization;
    assert!((1.0 / n.scale - 3.0).abs() < 0.03, "R_eq {}", 1.0 / n.scale);
    assert!(
        (n.center[0] - 10.0).abs() < 0.01
            && (n.center[1] + 5.0).abs() < 0.01
            && (n.center[2] - 2.0).abs() < 0.01
    );
    // to_physical ∘ to_simulation = identity (and the other way round).
    let back = p.to_physical_units(&p.to_simulation_units(m.vertices()));
    for (a, b) in m.vertices().iter().zip(&back) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-12 * 10.0);
        }
    }
    let sim = p.mesh.vertices();
    let again = n.to_simulation_units(&n.to_physical_units(sim));
    for (a, b) in sim.iter().zip(&again) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-12);
        }
    }
    // The physical frame has the reported physical volume and lies on the input sphere.
    let phys = TriMesh::new(p.to_physical_units(sim), p.mesh.faces().to_vec()).expect("mesh");
    assert!(
        (signed_volume(&phys) - p.report.physical_volume).abs() < 1e-9 * p.report.physical_volume
    );
    for v in phys.vertices() {
        let r = ((v[0] - 10.0).powi(2) + (v[1] + 5.0).powi(2) + (v[2] - 2.0).powi(2)).sqrt();
        assert!((r - 3.0).abs() < 0.03, "{r}");
    }
}

#[test]
fn normalize_size_false_keeps_units() {
    let m = shapes::translate(&shapes::icosphere(3, 2.0), [1.0, 2.0, 3.0]);
    let opts = PrepareOptions {
        target_vertices: Some(400),
        normalize_size: false,
        ..Default::default()
    };
    let p = prepare_mesh(&m, &opts).expect("prepare");
    assert_eq!(p.normalization, Normalization::identity());
    let vol = signed_volume(&p.mesh);
    assert!((vol - signed_volume(&m)).abs() / vol < 0.02);
    assert!((vol - p.report.physical_volume).abs() < 1e-9 * vol);
    let c = volume_centroid(&p.mesh);
    assert!((c[0] - 1.0).abs() < 1e-3 && (c[1] - 2.0).abs() < 1e-3 && (c[2] - 3.0).abs() < 1e-3);
}

#[test]
fn inverted_input_is_oriented_outward() {
    let m = noisy_icosphere(0.005);
    let (v, f) = m.into_parts();
    let m = TriMesh::new(v, f.into_iter().map(|t| [t[0], t[2], t[1]]).collect()).expect("mesh");
    assert!(signed_volume(&m) < 0.0);
    let p = prepare_mesh(&m, &PrepareOptions::default()).expect("prepare");
    assert!(p.report.orientation_flipped);
    check_prepared(&p, 2);
}

#[test]
fn torus_keeps_its_genus_with_acvd() {
    let m = shapes::torus(2.0, 0.8, 60, 24);
    let p = prepare_mesh(
        &m,
        &PrepareOptions {
            target_vertices: Some(1200),
            remesh: RemeshMethod::Acvd,
            ..Default::default()
        },
    )
    .expect("acvd torus");
    check_prepared(&p, 0);
    assert_eq!(p.report.genus, 1);
    assert!(within(p.mesh.n_vertices(), 1200, 0.10));
}

#[test]
fn holey_non_manifold_input_is_repaired() {
    // icosphere with a hole, a duplicated face (other orientation) and a fin.
    let m = shapes::icosphere(4, 1.0);
    let (mut v, mut f) = m.into_parts();
    f.retain(|t| !t.contains(&7));
    let g = f[10];
    f.push([g[0], g[2], g[1]]);
    let h = f[100];
    v.push([2.0, 2.0, 2.0]);
    f.push([h[0], h[1], (v.len() - 1) as u32]);
    let m = TriMesh::new(v, f).expect("mesh");
    let t = Topology::new(&m);
    assert!(t.n_boundary_edges() > 0 && t.n_nonmanifold_edges() > 0);
    for method in [
        RemeshMethod::Auto,
        RemeshMethod::Acvd,
        RemeshMethod::Implicit,
    ] {
        let p = prepare_mesh(
            &m,
            &PrepareOptions {
                target_vertices: Some(800),
                remesh: method,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{method}: {e}"));
        check_prepared(&p, 2);
        assert!(p.report.repair.holes_filled >= 1);
        assert!(p.report.repair.duplicate_faces_removed >= 1);
        assert!(p.report.repair.nonmanifold_edges_found >= 1);
    }
    // Connectivity kept: repaired mesh, unreferenced fin tip removed.
    let p = prepare_mesh(&m, &PrepareOptions::default()).expect("none");
    check_prepared(&p, 2);
}

#[test]
fn bad_input_gives_clear_errors() {
    // All faces degenerate.
    let v = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let m = TriMesh::new(v, vec![[0, 1, 2], [0, 0, 3], [3, 3, 3]]).expect("mesh");
    let e = prepare_mesh(&m, &PrepareOptions::default()).unwrap_err();
    assert!(matches!(e, PrepareError::NoSurface(_)), "{e}");
    assert!(e.to_string().contains("degenerate"), "{e}");
    assert!(repair(&m).is_err());
    // Target too small / too large.
    let s = shapes::icosphere(2, 1.0);
    for t in [0, 5, 11, 10_000_000] {
        let e = prepare_mesh(&s, &PrepareOptions::with_target(t)).unwrap_err();
        assert!(matches!(e, PrepareError::TargetOutOfRange { .. }), "{e}");
        assert!(e.to_string().contains(&t.to_string()));
        assert!(remesh_acvd(&s, t).is_err());
        assert!(remesh_implicit(&s, t).is_err());
    }
    assert!(prepare_mesh(&s, &PrepareOptions::with_target(12)).is_ok());
    // Bad quality target.
    let e = prepare_mesh(
        &s,
        &PrepareOptions {
            min_quality: 1.5,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("min_quality"), "{e}");
    // Unknown method name.
    let e = "marching".parse::<RemeshMethod>().unwrap_err();
    assert!(e.to_string().contains("marching") && e.to_string().contains("'acvd'"));
    // A flat sheet encloses no volume.
    let g = shapes::planar_grid(5, 5, 1.0);
    let e = prepare_mesh(&g, &PrepareOptions::with_target(100)).unwrap_err();
    assert!(matches!(e, PrepareError::NoVolume { .. }), "{e}");
    // A single triangle neither.
    let t = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .expect("mesh");
    assert!(prepare_mesh(&t, &PrepareOptions::default()).is_err());
}

#[test]
fn camel_frames_auto() {
    let target = 2562;
    for i in 0..10 {
        let m = camel(i);
        let p = prepare_mesh(&m, &PrepareOptions::with_target(target))
            .unwrap_or_else(|e| panic!("frame {i}: {e}"));
        check_prepared(&p, 2);
        let tol = if p.report.method_used == RemeshMethod::Acvd {
            0.10
        } else {
            0.20
        };
        assert_ne!(p.report.method_used, RemeshMethod::None);
        assert!(
            within(p.mesh.n_vertices(), target, tol),
            "frame {i}: {}",
            p.mesh.n_vertices()
        );
        assert!(
            p.report.quality_target_met,
            "frame {i}: {:?}",
            p.report.lines()
        );
        // The size is that of the input: R_eq of the raw frame.
        let r_in = (3.0 * signed_volume(&m).abs() / (4.0 * PI)).cbrt();
        assert!(
            (p.report.physical_radius / r_in - 1.0).abs() < 0.03,
            "frame {i}"
        );
    }
}

#[test]
fn camel_frames_each_method() {
    // Frame 0 has duplicate faces and a tetrahedron glued to the surface,
    // frame 6 a pinched vertex, frame 9 a folded non-manifold edge.
    for i in [0, 6, 9] {
        let m = camel(i);
        for (method, tol) in [(RemeshMethod::Acvd, 0.10), (RemeshMethod::Implicit, 0.20)] {
            let opts = PrepareOptions {
                target_vertices: Some(1500),
                remesh: method,
                ..Default::default()
            };
            let p = prepare_mesh(&m, &opts).unwrap_or_else(|e| panic!("frame {i} {method}: {e}"));
            check_prepared(&p, 2);
            assert_eq!(p.report.method_used, method);
            assert!(
                within(p.mesh.n_vertices(), 1500, tol),
                "frame {i} {method}: {}",
                p.mesh.n_vertices()
            );
        }
        let p = prepare_mesh(
            &m,
            &PrepareOptions {
                remesh: RemeshMethod::None,
                ..Default::default()
            },
        )
        .expect("none");
        check_prepared(&p, 2);
        assert!(p.mesh.n_vertices().abs_diff(m.n_vertices()) <= 4);
    }
    // The raw frames really are broken.
    assert!(Topology::new(&camel(0)).n_nonmanifold_edges() > 0);
    assert!(Topology::new(&camel(6)).n_nonmanifold_vertices() > 0);
    assert!(Topology::new(&camel(9)).n_nonmanifold_edges() > 0);
}
