//! Convergence of the integrator: first order in Δt, resolution-independent
//! macroscopic observables, and refinement and ALE passes that conserve
//! what they must.

mod common;

use dynmesh_lab::{ConstitutiveParams, FieldSpec, METRIC_COLUMNS, SimulationConfig, Simulator, ale, metrics_row, refine};

fn col(name: &str) -> usize {
    METRIC_COLUMNS.iter().position(|c| *c == name).expect("column")
}

fn relax(subdiv: u32, dt: f64, total: f64) -> Vec<f64> {
    let mesh = common::ellipsoid(subdiv, 1.25, 1.0, 0.85);
    let (p, _) = ConstitutiveParams::from_preset(Some("passive_relaxation"), &Default::default()).expect("preset");
    // A generous CFL bound keeps the step fixed (the comparison is of fixed steps).
    let config = SimulationConfig { cfl: 5.0, ..SimulationConfig::default() };
    let mut sim = common::simulator(&mesh, p, config, None, dt);
    while sim.state().time < total - 1e-12 {
        let r = sim.step_until(total).expect("step");
        assert_eq!(r.resolves, 0, "the CFL rule must not change the step in this test");
    }
    metrics_row(&sim, dt)
}

#[test]
fn halving_dt_halves_the_error_of_a_relaxation() {
    let total = 0.4;
    let observable = |row: &[f64]| row[col("Aspect_Ratio")];
    let reference = observable(&relax(3, 0.0025, total));
    let e1 = (observable(&relax(3, 0.02, total)) - reference).abs();
    let e2 = (observable(&relax(3, 0.01, total)) - reference).abs();
    let order = (e1 / e2).log2();
    assert!(e1 > 1e-6, "the error must be measurable: {e1:e}");
    // First order: e(dt)/e(dt/2) is 2 against the exact solution and
    // (1 − 1/8)/(1/2 − 1/8) = 7/3 against a reference at dt/8, so log2 of
    // the ratio is in [1, 1.22]; second order would give ≥ 2.
    eprintln!("observed order {order:.3} (errors {e1:.3e}, {e2:.3e})");
    assert!((0.8..=1.4).contains(&order), "observed order {order:.3} (errors {e1:.3e}, {e2:.3e})");
}

#[test]
fn refining_the_mesh_changes_macroscopic_observables_by_less_than_2_percent() {
    let coarse = relax(3, 0.01, 0.5);
    let fine = relax(4, 0.01, 0.5);
    for name in ["Area", "Volume", "Sphericity", "Aspect_Ratio", "Bending_Energy"] {
        let (a, b) = (coarse[col(name)], fine[col(name)]);
        assert!(((a - b) / b).abs() < 0.02, "{name}: 642 vertices {a}, 2,562 vertices {b}");
    }
}

fn stretched_sim(refine_ratio: f64) -> Simulator {
    // An ellipsoid from an icosphere: its edges differ in length, so some
    // are longer than refine_ratio × the mean edge.
    let mesh = common::ellipsoid(3, 2.2, 1.0, 0.6);
    let c = FieldSpec::GaussianCap { center: [2.0, 0.0, 0.0], width: 0.6, amplitude: 1.0, background: 0.1 }
        .evaluate(mesh.vertices())
        .expect("field");
    let (p, _) = ConstitutiveParams::from_preset(Some("cell_contraction"), &Default::default()).expect("preset");
    let config = SimulationConfig { refine_ratio, ..SimulationConfig::default() };
    Simulator::new(&mesh, p, config, Some(c), None, Some(0.01)).expect("sim")
}

#[test]
fn refinement_keeps_area_volume_and_the_amount_of_regulator() {
    let mut sim = stretched_sim(1.2);
    let g = sim.geometry();
    let (a0, v0, q0) = (g.area, g.volume, g.integral(&sim.state().c));
    let n0 = sim.state().positions.len();
    let added = refine::refine(&mut sim).expect("refine");
    assert!(added > 0, "some edges must be refined");
    let g = sim.geometry();
    let n = sim.state().positions.len();
    assert_eq!(n, n0 + added);
    assert!(n as f64 <= sim.config().max_vertex_factor * n0 as f64);
    let (a1, v1, q1) = (g.area, g.volume, g.integral(&sim.state().c));
    assert!(((a1 - a0) / a0).abs() < 1e-12, "area {a0} → {a1}");
    assert!(((v1 - v0) / v0).abs() < 1e-12, "volume {v0} → {v1}");
    assert!(((q1 - q0) / q0).abs() < 1e-12, "Σ c A {q0} → {q1}");
    // The rest state follows the inheritance rules: per-edge and per-face
    // arrays match the new topology, child faces share the parent's A0.
    assert_eq!(sim.state().rest_length.len(), sim.connectivity().edges.len());
    assert_eq!(sim.state().rest_area.len(), sim.connectivity().n_faces());
    let total_rest: f64 = sim.state().rest_area.iter().sum();
    assert!(((total_rest - a0) / a0).abs() < 1e-12, "Σ A0 {total_rest} vs {a0}");
    // And the run goes on with the refined mesh.
    sim.step().expect("step after refinement");
}

#[test]
fn refinement_respects_the_vertex_budget() {
    let mut sim = stretched_sim(1.01);
    let n0 = sim.state().positions.len();
    for _ in 0..20 {
        refine::refine(&mut sim).expect("refine");
    }
    assert!(sim.state().positions.len() <= (3.0 * n0 as f64) as usize);
}

#[test]
fn ale_conserves_the_amount_of_every_surface_density() {
    let mut sim = stretched_sim(0.0);
    for _ in 0..3 {
        sim.step().expect("step");
    }
    let before = sim.geometry().integral(&sim.state().c);
    let passes = ale::regularize(&mut sim, false).expect("ale");
    assert!(passes >= 1);
    let after = sim.geometry().integral(&sim.state().c);
    assert!(((after - before) / before).abs() < 1e-12, "∫c dA {before} → {after}");
}
