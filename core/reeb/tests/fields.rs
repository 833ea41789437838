#![allow(clippy::unwrap_used)]
//! Scalar fields: accuracy against exact values, conventions, validation.

use dynmesh_mesh::{TriMesh, cotan_laplacian, shapes, vertex_areas};
use dynmesh_reeb::*;

fn eucl(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
fn planar_grid_geodesics() {
    let n = 40;
    let m = shapes::planar_grid(n, n, 1.0);
    let src = (n / 2 * (n + 1) + n / 2) as u32;
    let p = m.vertices();
    let ps = p[src as usize];
    let d = dijkstra_distance(&m, &[src]).unwrap();
    let mut worst_dij: f64 = 0.0;
    for (i, &di) in d.iter().enumerate() {
        let e = eucl(p[i], ps);
        assert!(di >= e - 1e-12, "Dijkstra below Euclidean at {i}");
        if e > 0.1 {
            worst_dij = worst_dij.max(di / e - 1.0);
        }
    }
    let h = heat_method_distance(&m, &[src]).unwrap();
    let mut worst_heat: f64 = 0.0;
    for (i, &hi) in h.iter().enumerate() {
        let e = eucl(p[i], ps);
        if e > 0.1 {
            worst_heat = worst_heat.max((hi - e).abs() / e);
        }
    }
    eprintln!("grid: dijkstra worst {worst_dij:.4}, heat worst {worst_heat:.4}");
    // Alternating diagonals: graph paths are at most ~8.3 % longer (octagonal metric).
    assert!(worst_dij <= 0.09, "dijkstra {worst_dij}");
    assert!(worst_heat <= 0.05, "heat {worst_heat}");
    assert_eq!(h[src as usize], 0.0);
    let r = geodesic_distance(&m, &[src], GeodesicSolver::Heat).unwrap();
    assert_eq!(r.solver_used, Some(GeodesicSolver::Heat));
    assert!(r.notes.is_empty());
}

#[test]
fn sphere_geodesics() {
    let m = shapes::icosphere(4, 1.0);
    let p = m.vertices();
    let src = 0u32;
    let exact: Vec<f64> = p.iter().map(|q| {
        let c = q[0] * p[0][0] + q[1] * p[0][1] + q[2] * p[0][2];
        c.clamp(-1.0, 1.0).acos()
    }).collect();
    let d = dijkstra_distance(&m, &[src]).unwrap();
    let h = heat_method_distance(&m, &[src]).unwrap();
    let (mut wd, mut wh, mut md, mut cnt): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..p.len() {
        assert!(d[i] >= exact[i] * (1.0 - 1e-3) - 1e-12, "Dijkstra below exact at {i}");
        if exact[i] > 0.3 {
            wd = wd.max((d[i] - exact[i]).abs() / exact[i]);
            wh = wh.max((h[i] - exact[i]).abs() / exact[i]);
            md += (d[i] - exact[i]) / exact[i];
            cnt += 1.0;
        }
    }
    md /= cnt;
    eprintln!("sphere: dijkstra worst {wd:.4} mean {md:.4}, heat worst {wh:.4}");
    // Edge paths on the icosphere zig-zag in some directions: ~10 % on average, ≤ 25 % worst.
    assert!(md <= 0.10 && wd <= 0.25, "dijkstra mean {md} worst {wd}");
    assert!(wh <= 0.05, "heat {wh}");
    // Several references: distance to the nearest.
    let two = dijkstra_distance(&m, &[0, 5]).unwrap();
    let five = dijkstra_distance(&m, &[5]).unwrap();
    for i in 0..p.len() {
        assert!((two[i] - d[i].min(five[i])).abs() < 1e-12);
    }
}

#[test]
fn geodesic_fallback_and_unreachable() {
    // Two spheres: heat cannot reach the second one → the result is checked,
    // and Dijkstra fills unreachable vertices with the largest distance.
    let a = shapes::icosphere(2, 1.0);
    let m = shapes::concat(&[a.clone(), shapes::translate(&a, [5.0, 0.0, 0.0])]);
    let r = geodesic_distance(&m, &[0], GeodesicSolver::Dijkstra).unwrap();
    assert!(r.values.iter().all(|x| x.is_finite()));
    assert!(r.notes.iter().any(|n| n.contains("not connected")));
    let r = compute_field(&m, &ScalarField::Geodesic { refs: vec![0], solver: GeodesicSolver::Heat }).unwrap();
    assert!(r.values.iter().all(|x| x.is_finite() && *x >= 0.0));
    // A mesh with an unreferenced vertex: the heat factorisation fails (zero mass) → Dijkstra.
    let (mut v, f) = shapes::icosphere(2, 1.0).into_parts();
    v.push([9.0, 9.0, 9.0]);
    let m = TriMesh::new(v, f).unwrap();
    let r = geodesic_distance(&m, &[0], GeodesicSolver::Heat).unwrap();
    assert_eq!(r.solver_used, Some(GeodesicSolver::Dijkstra));
    assert!(r.notes.iter().any(|n| n.contains("fell back to Dijkstra")), "{:?}", r.notes);
    assert!(r.values.iter().all(|x| x.is_finite()));
}

#[test]
fn harmonic_field_is_harmonic() {
    let m = shapes::icosphere(3, 1.0);
    let p = m.vertices();
    let sink = (0..p.len()).max_by(|&a, &b| eucl(p[a], p[0]).total_cmp(&eucl(p[b], p[0]))).unwrap() as u32;
    let r = harmonic_field(&m, 0, sink).unwrap();
    let u = &r.values;
    assert_eq!(u[0], 0.0);
    assert_eq!(u[sink as usize], 1.0);
    assert!(u.iter().all(|&x| (-1e-12..=1.0 + 1e-12).contains(&x)));
    let wu = cotan_laplacian(&m).mul_vec(u);
    for (i, &x) in wu.iter().enumerate() {
        if i != 0 && i != sink as usize {
            assert!(x.abs() <= 1e-9, "(W u)_{i} = {x}");
        }
    }
    // Default sink = last vertex.
    let f = ScalarField::from_name("harmonic", &FieldParams { source_idx: Some(vec![3]), ..Default::default() }).unwrap();
    assert_eq!(f, ScalarField::Harmonic { source: 3, sink: LAST_VERTEX });
    let r = compute_field(&m, &f).unwrap();
    assert_eq!(r.values[p.len() - 1], 1.0);
    // Errors name the parameter.
    let e = harmonic_field(&m, 0, 7000).unwrap_err().to_string();
    assert!(e.starts_with("sink_idx: vertex 7000 is out of range"), "{e}");
    let e = harmonic_field(&m, 9999, 1).unwrap_err().to_string();
    assert!(e.starts_with("source_idx"), "{e}");
    assert!(harmonic_field(&m, 4, 4).unwrap_err().to_string().starts_with("sink_idx"));
}

#[test]
fn heat_diffusion_conserves_mass_and_matern_peaks_at_source() {
    let m = shapes::icosphere(2, 1.0);
    let mass = vertex_areas(&m);
    for t in [HeatTime::Auto, HeatTime::Fixed(0.05)] {
        let f = ScalarField::HeatDiffusion { source: vec![0, 17], t, k_eigen: 161 };
        let u = compute_field(&m, &f).unwrap().values;
        let total: f64 = u.iter().zip(&mass).map(|(a, b)| a * b).sum();
        assert!((total - 2.0).abs() < 1e-8, "Σ M u = {total}");
    }
    let f = ScalarField::MaternKernel { nu: 1.5, lengthscale: 0.5, source: vec![0], k_eigen: 100 };
    let k = compute_field(&m, &f).unwrap().values;
    let arg = (0..k.len()).max_by(|&a, &b| k[a].total_cmp(&k[b])).unwrap();
    assert_eq!(arg, 0);
    assert!(f.equalize_by_default());
    // lb_eigen_1 on a stretched sphere follows the long axis.
    let s = TriMesh::new(m.vertices().iter().map(|p| [p[0], p[1], 3.0 * p[2]]).collect(), m.faces().to_vec()).unwrap();
    let phi = compute_field(&s, &ScalarField::from_name("lb_eigen_1", &FieldParams::default()).unwrap()).unwrap().values;
    let z: Vec<f64> = s.vertices().iter().map(|p| p[2]).collect();
    let c = corr(&phi, &z);
    assert!(c.abs() > 0.95, "corr {c}");
}

fn corr(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn curvature_fields_and_spatial_fields() {
    let m = shapes::icosphere(4, 2.0);
    let si = compute_field(&m, &ScalarField::ShapeIndex).unwrap().values;
    let (min, mean) = (si.iter().copied().fold(1.0, f64::min), si.iter().sum::<f64>() / si.len() as f64);
    eprintln!("sphere shape index: min {min}, mean {mean}");
    // +1 for a convex cap; discretisation noise in H² − K lowers a few vertices.
    assert!(min > 0.5 && mean > 0.9, "convex cap is +1");
    let cv = compute_field(&m, &ScalarField::Curvedness).unwrap().values;
    let cmean = cv.iter().sum::<f64>() / cv.len() as f64;
    assert!((cmean - 0.5).abs() < 0.01 && cv.iter().all(|&x| (x - 0.5).abs() < 0.15), "curvedness 1/R");
    assert_eq!(fields::shape_index_of(1.0, 1.0), 1.0);
    assert_eq!(fields::shape_index_of(-1.0, 1.0), -1.0);
    assert!(fields::shape_index_of(0.0, -1.0).abs() < 1e-12);
    let t = shapes::translate(&m, [1.0, 2.0, 3.0]);
    let sz = compute_field(&t, &ScalarField::SignedDist(Axis::Z)).unwrap().values;
    for (v, s) in t.vertices().iter().zip(&sz) {
        assert!((v[2] - 3.0 - s).abs() < 1e-9);
    }
    let dc = compute_field(&t, &ScalarField::DistCentroid).unwrap().values;
    assert!(dc.iter().all(|&d| (d - 2.0).abs() < 1e-9));
    let dz = compute_field(&t, &ScalarField::DistAxis(Axis::Z)).unwrap().values;
    for (v, d) in t.vertices().iter().zip(&dz) {
        assert!((((v[0] - 1.0).powi(2) + (v[1] - 2.0).powi(2)).sqrt() - d).abs() < 1e-9);
    }
    let g = shapes::planar_grid(10, 10, 1.0);
    assert_eq!(mass_center_vertex(&g), 60);
    let mc = compute_field(&g, &ScalarField::MassCenterGeodesic { solver: GeodesicSolver::Dijkstra }).unwrap();
    assert_eq!(mc.values[60], 0.0);
    assert!(matches!(compute_field(&g, &ScalarField::NormalDisplacement), Err(FieldError::NeedsFunctionalMap)));
}

#[test]
fn multi_pca_follows_its_inputs() {
    let m = shapes::icosphere(3, 1.0);
    let p = FieldParams { fields: Some(vec!["x".into(), "x".into(), "mean_curvature".into()]), ..Default::default() };
    let f = ScalarField::from_name("multi_pca", &p).unwrap();
    let r = compute_field(&m, &f).unwrap();
    let x: Vec<f64> = m.vertices().iter().map(|v| v[0]).collect();
    assert!(corr(&r.values, &x) > 0.99);
    let m2 = TriMesh::new(m.vertices().iter().map(|v| [v[0], 2.0 * v[1], v[2]]).collect(), m.faces().to_vec()).unwrap();
    let p = FieldParams { fields: Some(vec!["z".into(), "y".into()]), ..Default::default() };
    let r = compute_field(&m2, &ScalarField::from_name("multi_pca", &p).unwrap()).unwrap();
    assert!(r.values.iter().all(|v| v.is_finite()));
    assert!(corr(&r.values, &m2.vertices().iter().map(|v| v[2]).collect::<Vec<_>>()) > 0.0);
}

#[test]
fn equalized_fields_are_ranks() {
    let e = equalize_histogram(&[3.0, 1.0, 2.0, 2.0, 10.0]);
    assert_eq!(e, vec![0.75, 0.0, 0.375, 0.375, 1.0]);
    assert_eq!(equalize_histogram(&[5.0; 4]), vec![0.5; 4]);
    assert_eq!(equalize_histogram(&[7.0]), vec![0.0]);
    assert!(equalize_histogram(&[]).is_empty());
    let m = shapes::icosphere(3, 1.0);
    let z: Vec<f64> = m.vertices().iter().map(|v| v[2]).collect();
    let q = equalize_histogram(&z);
    assert_eq!(q.iter().copied().fold(f64::INFINITY, f64::min), 0.0);
    assert_eq!(q.iter().copied().fold(0.0, f64::max), 1.0);
    // The exact Reeb graph only depends on the order.
    assert_eq!(exact_reeb_graph(&m, &z, 0).unwrap().edges, exact_reeb_graph(&m, &q, 0).unwrap().edges);
}

#[test]
fn names_parse_and_bad_parameters_are_named() {
    for name in FIELD_NAMES {
        let f = ScalarField::from_name(name, &FieldParams { fields: Some(vec!["x".into()]), ..Default::default() }).unwrap();
        assert_eq!(f.name(), name);
        assert_eq!(FieldName::parse(name).unwrap().name(), name);
    }
    assert_eq!(FieldName::parse("lb_eigen_7").unwrap(), FieldName::LbEigen(Some(7)));
    assert_eq!(ScalarField::from_name("lb_eigen_3", &FieldParams::default()).unwrap(), ScalarField::LbEigen { n: 3 });
    assert_eq!(
        ScalarField::from_name("lb_eigen_n", &FieldParams { n: Some(4), ..Default::default() }).unwrap(),
        ScalarField::LbEigen { n: 4 }
    );
    let e = FieldName::parse("lb_eigen_0").unwrap_err().to_string();
    assert!(e.contains("geodesic") && e.contains("harmonic"), "{e}");
    let e = ScalarField::from_name("curvature", &FieldParams::default()).unwrap_err().to_string();
    assert!(e.contains("unknown scalar field 'curvature'") && e.contains("mean_curvature"));
    let bad = |name: &str, p: FieldParams, param: &str| {
        let e = ScalarField::from_name(name, &p).unwrap_err().to_string();
        assert!(e.starts_with(param), "{e}");
    };
    bad("matern_kernel", FieldParams { nu: Some(0.0), ..Default::default() }, "nu");
    bad("matern_kernel", FieldParams { lengthscale: Some(-1.0), ..Default::default() }, "lengthscale");
    bad("heat_diffusion", FieldParams { t: Some(HeatTime::Fixed(0.0)), ..Default::default() }, "t");
    bad("multi_pca", FieldParams::default(), "fields");
    assert_eq!(GeodesicSolver::parse("Dijkstra").unwrap(), GeodesicSolver::Dijkstra);
    assert!(GeodesicSolver::parse("fast").unwrap_err().to_string().starts_with("geodesic_solver"));
    let m = shapes::icosphere(2, 1.0);
    let e = compute_field(&m, &ScalarField::Geodesic { refs: vec![1, 7000], solver: GeodesicSolver::Dijkstra }).unwrap_err();
    assert_eq!(e.to_string(), "vertex_ref_index: vertex 7000 is out of range (the mesh has 162 vertices)");
    let e = compute_field(&m, &ScalarField::HeatDiffusion { source: vec![500], t: HeatTime::Auto, k_eigen: 10 }).unwrap_err();
    assert!(e.to_string().starts_with("source_idx: vertex 500"));
    let e = compute_field(&m, &ScalarField::MaternKernel { nu: 1.0, lengthscale: 1.0, source: vec![162], k_eigen: 10 }).unwrap_err();
    assert!(e.to_string().starts_with("source_idx"));
    assert!(!ScalarField::Coordinate(Axis::Z).equalize_by_default());
}
