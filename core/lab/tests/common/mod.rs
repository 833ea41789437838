//! Shared helpers of the lab's validation tests.
#![allow(dead_code)]

use dynmesh_lab::{ConstitutiveParams, SimulationConfig, Simulator};
use dynmesh_mesh::TriMesh;
use dynmesh_mesh::shapes::icosphere;

/// An icosphere scaled along the axes (an ellipsoid with semi-axes a, b, c).
pub fn ellipsoid(subdivisions: u32, a: f64, b: f64, c: f64) -> TriMesh {
    let s = icosphere(subdivisions, 1.0);
    let v = s.vertices().iter().map(|p| [a * p[0], b * p[1], c * p[2]]).collect();
    TriMesh::new(v, s.faces().to_vec()).expect("ellipsoid")
}

/// The volume-equivalent radius.
pub fn equivalent_radius(volume: f64) -> f64 {
    (3.0 * volume / (4.0 * std::f64::consts::PI)).cbrt()
}

/// A simulator with the given parameter overrides on the defaults.
pub fn simulator(
    mesh: &TriMesh,
    params: ConstitutiveParams,
    config: SimulationConfig,
    c: Option<Vec<f64>>,
    dt: f64,
) -> Simulator {
    Simulator::new(mesh, params, config, c, None, Some(dt)).expect("simulator")
}
