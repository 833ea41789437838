#![allow(clippy::unwrap_used)]
//! Speed sanity on a real frame (non-manifold camel): everything runs and is finite.

use dynmesh_reeb::*;
use std::path::Path;

#[test]
fn camel_frame_fields_and_graphs() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/Mesh_models/scene1/model_0.obj");
    let m = dynmesh_meshio::read_mesh(&path).unwrap();
    let names = [
        "x", "y", "z", "dist_centroid", "signed_dist_x", "dist_y_axis", "mean_curvature", "gaussian_curvature",
        "shape_index", "curvedness", "mass_center_geodesic", "geodesic", "harmonic", "heat_diffusion", "matern_kernel",
        "lb_eigen_2", "multi_pca",
    ];
    let params = FieldParams {
        vertex_ref_index: Some(vec![4896]),
        source_idx: Some(vec![4896]),
        k_eigen: Some(30),
        fields: Some(vec!["z".into(), "dist_centroid".into()]),
        ..Default::default()
    };
    for name in names {
        let f = ScalarField::from_name(name, &params).unwrap();
        let r = compute_field(&m, &f).unwrap();
        assert_eq!(r.values.len(), m.n_vertices());
        assert!(r.values.iter().all(|x| x.is_finite()), "{name}");
        let v = if f.equalize_by_default() { equalize_histogram(&r.values) } else { r.values };
        let b = binned_reeb_graph(&m, &v, 30).unwrap();
        let e = exact_reeb_graph(&m, &v, 30).unwrap();
        assert!(b.n_nodes() >= 1 && e.n_nodes() >= 2, "{name}");
    }
    let d = geodesic_distance(&m, &[4896], GeodesicSolver::Dijkstra).unwrap();
    let h = geodesic_distance(&m, &[4896], GeodesicSolver::Heat).unwrap();
    assert!(d.values.iter().zip(&h.values).all(|(a, b)| a.is_finite() && b.is_finite()));
}
