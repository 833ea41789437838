//! Passive relaxation: an ellipsoid becomes a sphere at constant volume and
//! its Helfrich energy never increases.

mod common;

use dynmesh_lab::{ConstitutiveParams, SimulationConfig, metrics_row, METRIC_COLUMNS};

fn col(name: &str) -> usize {
    METRIC_COLUMNS.iter().position(|c| *c == name).expect("column")
}

#[test]
fn ellipsoid_relaxes_to_a_sphere_with_volume_held() {
    let mesh = common::ellipsoid(3, 1.4, 1.0, 0.7);
    let (params, _) = ConstitutiveParams::from_preset(Some("passive_relaxation"), &Default::default()).expect("preset");
    let mut sim = common::simulator(&mesh, params, SimulationConfig::default(), None, 0.01);
    let v0 = sim.initial_volume;
    let mut last_e = f64::INFINITY;
    let mut row = metrics_row(&sim, 0.0);
    let mut steps = 0;
    while sim.state().time < 6.0 {
        let r = sim.step_until(6.0).expect("step");
        row = metrics_row(&sim, r.dt);
        let e = row[col("Helfrich_Energy")];
        assert!(e <= last_e * (1.0 + 1e-9), "energy rose from {last_e} to {e} at t = {}", r.time);
        last_e = e;
        let v = row[col("Volume")];
        assert!(((v - v0) / v0).abs() < 1e-4, "volume drifted to {v} (V0 = {v0}) at t = {}", r.time);
        steps += 1;
    }
    let sph = row[col("Sphericity")];
    assert!(sph > 0.995, "sphericity {sph} after {steps} steps");
}
