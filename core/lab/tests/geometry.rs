//! Discrete geometry of the simulated surface against the analytic sphere
//! and the Gauss–Bonnet theorem.

mod common;

use std::f64::consts::PI;

use dynmesh_lab::{ConstitutiveParams, Connectivity, Geometry, METRIC_COLUMNS, SimulationConfig, Simulator, metrics_row};
use dynmesh_mesh::TriMesh;
use dynmesh_mesh::shapes::icosphere;

fn col(name: &str) -> usize {
    METRIC_COLUMNS.iter().position(|c| *c == name).expect("column")
}

#[test]
fn gauss_bonnet_holds_on_a_noisy_closed_genus_0_mesh() {
    let s = icosphere(3, 1.0);
    let mut seed = 5u64;
    let v: Vec<[f64; 3]> = s
        .vertices()
        .iter()
        .map(|p| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let r = 1.0 + 0.3 * (((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5);
            [2.0 * p[0] * r, p[1] * r, 0.5 * p[2] * r]
        })
        .collect();
    let m = TriMesh::new(v, s.faces().to_vec()).expect("mesh");
    let conn = Connectivity::new(&m).expect("connectivity");
    let g = Geometry::new(&conn, m.vertices()).expect("geometry");
    let total: f64 = g.gaussian_curvature.iter().zip(&g.vertex_area).map(|(k, a)| k * a).sum();
    assert!((total - 4.0 * PI).abs() < 1e-10, "Σ K A = {total}");
}

#[test]
fn a_sphere_has_h_equal_one_over_r_and_bending_energy_8_pi_kappa() {
    for radius in [0.5, 1.0, 3.0] {
        let m = icosphere(4, radius);
        let mut p = ConstitutiveParams::default();
        p.kappa_b = 0.7;
        let sim = Simulator::new(&m, p, SimulationConfig::default(), None, None, Some(0.01)).expect("sim");
        let g = sim.geometry();
        let mut err: Vec<f64> = g.mean_curvature.iter().map(|h| (h * radius - 1.0).abs()).collect();
        err.sort_by(f64::total_cmp);
        // 99% of the vertices within 0.5%; the 12 valence-5 vertices of the
        // geodesic sphere are the known outliers of the cotangent formula.
        let p99 = err[err.len() * 99 / 100];
        assert!(p99 < 5e-3, "R = {radius}: 99th percentile of |H R − 1| = {p99}");
        let (mean, _) = g.weighted_mean_std(&g.mean_curvature);
        assert!((mean * radius - 1.0).abs() < 1e-3, "R = {radius}: mean H R = {}", mean * radius);
        let row = metrics_row(&sim, 0.0);
        let e = row[col("Bending_Energy")];
        assert!((e / (8.0 * PI * 0.7) - 1.0).abs() < 5e-3, "R = {radius}: bending energy {e}");
        assert!((row[col("Sphericity")] - 1.0).abs() < 2e-3);
        let gb = row[col("Gaussian_Energy")];
        assert_eq!(gb, 0.0, "κ_g = 0");
    }
}
