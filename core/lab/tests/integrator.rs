//! The integrator's options and failure modes: adaptive step, normal-only
//! motion, volume constraint modes, the stop diagnostic, gpu settings.

mod common;

use dynmesh_lab::{ConstitutiveParams, FieldSpec, GpuMode, LabError, SimulationConfig, Simulator, VolumeConstraint};
use dynmesh_mesh::vec3::{cross, norm};

fn contraction() -> ConstitutiveParams {
    ConstitutiveParams::from_preset(Some("cortical_contraction"), &Default::default()).expect("preset").0
}

fn cap(mesh: &dynmesh_mesh::TriMesh) -> Vec<f64> {
    FieldSpec::GaussianCap { center: [0.0, 0.0, 1.0], width: 0.4, amplitude: 3.0, background: 0.0 }
        .evaluate(mesh.vertices())
        .expect("field")
}

#[test]
fn the_cfl_rule_shrinks_the_step_and_re_solves() {
    let mesh = common::ellipsoid(3, 1.0, 1.0, 1.0);
    let config = SimulationConfig { cfl: 0.02, ..SimulationConfig::default() };
    let mut sim = Simulator::new(&mesh, contraction(), config, Some(cap(&mesh)), None, Some(0.05)).expect("sim");
    let h = sim.geometry().short_edge;
    let r = sim.step().expect("step");
    assert!(r.resolves > 0 && r.dt < 0.05, "{r:?}");
    assert!(r.max_speed * r.dt <= 0.02 * h * (1.0 + 1e-6), "v_max Δt = {} > cfl h = {}", r.max_speed * r.dt, 0.02 * h);
}

#[test]
fn without_tangential_flow_vertices_move_along_their_normals() {
    let mesh = common::ellipsoid(3, 1.0, 1.0, 1.0);
    let config = SimulationConfig { tangential_flow: false, regularize_mesh: 0.0, ..SimulationConfig::default() };
    let mut sim = Simulator::new(&mesh, contraction(), config, Some(cap(&mesh)), None, Some(0.01)).expect("sim");
    let normals = sim.geometry().vertex_normal.clone();
    sim.step().expect("step");
    let v = &sim.last_step().velocity;
    let worst = v.iter().zip(&normals).map(|(v, n)| norm(cross(*v, *n))).fold(0.0, f64::max);
    let vmax = v.iter().map(|v| norm(*v)).fold(0.0, f64::max);
    assert!(vmax > 1e-3 && worst <= 1e-12 * vmax.max(1.0), "tangential part {worst:e} of {vmax:e}");
    // With tangential flow the same surface flows toward the cap.
    let mut sim = Simulator::new(&mesh, contraction(), SimulationConfig::default(), Some(cap(&mesh)), None, Some(0.01)).expect("sim");
    sim.step().expect("step");
    let t: f64 = sim
        .last_step()
        .velocity
        .iter()
        .zip(&normals)
        .map(|(v, n)| norm(cross(*v, *n)))
        .fold(0.0, f64::max);
    assert!(t > 1e-3, "{t}");
}

#[test]
fn volume_constraint_modes() {
    let mesh = common::ellipsoid(3, 1.3, 1.0, 0.8);
    let run = |mode: VolumeConstraint, total: f64| -> f64 {
        let mut p = ConstitutiveParams::from_preset(Some("passive_relaxation"), &Default::default()).expect("preset").0;
        p.volume_constraint = mode;
        p.k_v = 50.0;
        let mut sim = Simulator::new(&mesh, p, SimulationConfig::default(), None, None, Some(0.01)).expect("sim");
        while sim.state().time < total - 1e-12 {
            sim.step_until(total).expect("step");
        }
        sim.geometry().volume / sim.initial_volume
    };
    let lagrange = run(VolumeConstraint::Lagrange, 1.0);
    let penalty = run(VolumeConstraint::Penalty, 1.0);
    // Free volume: the tension shrinks a sphere as R² = R0² − 4γt/ξ (it
    // would vanish at t ≈ 0.5), so only a short run.
    let none = run(VolumeConstraint::None, 0.2);
    assert!((lagrange - 1.0).abs() < 1e-4, "lagrange {lagrange}");
    assert!((penalty - 1.0).abs() < 0.05 && (penalty - 1.0).abs() > (lagrange - 1.0).abs(), "penalty {penalty}");
    assert!(none < 0.9, "tension shrinks a free volume: {none}");
}

#[test]
fn an_impossible_run_stops_with_a_diagnostic() {
    let mesh = common::ellipsoid(3, 1.0, 1.0, 1.0);
    // A step floor above anything the CFL rule allows for this flow.
    let config = SimulationConfig { cfl: 1e-4, min_dt: 1e-3, ..SimulationConfig::default() };
    let mut sim = Simulator::new(&mesh, contraction(), config, Some(cap(&mesh)), None, Some(0.01)).expect("sim");
    let e = sim.step().expect_err("must stop");
    let msg = e.to_string();
    assert!(matches!(e, LabError::Unstable { .. }), "{msg}");
    assert!(msg.contains("min_dt") && msg.contains("quality") && msg.contains("Try"), "{msg}");
    // The state is untouched by the failed step.
    assert_eq!(sim.state().step, 0);
}

#[test]
fn gpu_settings() {
    let mesh = common::ellipsoid(2, 1.0, 1.0, 1.0);
    let on = SimulationConfig { gpu: GpuMode::On, ..SimulationConfig::default() };
    let e = Simulator::new(&mesh, contraction(), on, None, None, Some(0.01)).expect_err("gpu on");
    assert!(e.to_string().contains("gpu"), "{e}");
    let mut sim = Simulator::new(&mesh, contraction(), SimulationConfig::default(), None, None, Some(0.01)).expect("auto");
    let log = sim.drain_log().join("\n");
    assert!(log.contains("CPU") && log.contains("auto"), "{log}");
}

#[test]
fn bad_initial_fields_are_refused() {
    let mesh = common::ellipsoid(2, 1.0, 1.0, 1.0);
    let n = mesh.n_vertices();
    for (c, what) in [(vec![1.0; n - 1], "values for"), (vec![-1.0; n], "vertex 0")] {
        let e = Simulator::new(&mesh, contraction(), SimulationConfig::default(), Some(c), None, Some(0.01)).expect_err("bad c");
        assert!(e.to_string().contains("c0") && e.to_string().contains(what), "{e}");
    }
    // Inverted faces: negative volume.
    let inv: Vec<[u32; 3]> = mesh.faces().iter().map(|f| [f[0], f[2], f[1]]).collect();
    let m = dynmesh_mesh::TriMesh::new(mesh.vertices().to_vec(), inv).expect("mesh");
    let e = Simulator::new(&m, contraction(), SimulationConfig::default(), None, None, Some(0.01)).expect_err("inverted");
    assert!(e.to_string().contains("counter-clockwise"), "{e}");
}

#[test]
fn a_run_gives_the_same_bits_on_one_and_two_threads() {
    // Large enough for the two-way factors and several row blocks.
    let mesh = dynmesh_mesh::shapes::icosphere(4, 1.0);
    let (params, _) = ConstitutiveParams::from_preset(Some("cell_contraction"), &Default::default()).expect("preset");
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| {
            let mut sim =
                Simulator::new(&mesh, params.clone(), SimulationConfig::default(), Some(cap(&mesh)), None, Some(0.01))
                    .expect("sim");
            for _ in 0..12 {
                sim.step().expect("step");
            }
            (sim.state().positions.clone(), sim.state().c.clone(), sim.solver_stats())
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.2.0 > 2 && one.2.2 > 0, "refactorisations and iterations ran: {:?}", one.2);
    assert_eq!(one, two);
}
