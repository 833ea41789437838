//! Steps per second of the integrator on a cell with `cell_contraction`
//! (the membrane-code format: vertices, steps/s, seconds per 10⁶
//! vertex-steps, threads: rayon's pool, which runs the two-thread
//! triangular solves and the independent halves of a step). Run:
//! `cargo bench -p dynmesh-lab --bench steps`; `RAYON_NUM_THREADS=1` for
//! one thread. The time per phase and the solver counts go to stderr.

use std::time::Instant;

use dynmesh_lab::{ConstitutiveParams, FieldSpec, SimulationConfig, Simulator};
use dynmesh_mesh::shapes::icosphere;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    println!("{:>9} {:>10} {:>12} {:>22} {:>8}", "vertices", "steps", "steps/s", "s per 1e6 vertex-steps", "threads");
    for (subdiv, steps) in [(4u32, 300usize), (5, 100)] {
        let steps = if quick { steps / 10 } else { steps };
        let mesh = icosphere(subdiv, 1.0);
        let (params, _) = ConstitutiveParams::from_preset(Some("cell_contraction"), &Default::default()).expect("preset");
        let c = FieldSpec::GaussianCap { center: [0.0, 0.0, 1.0], width: 0.5, amplitude: 1.0, background: 0.2 }
            .evaluate(mesh.vertices())
            .expect("field");
        let mut sim = Simulator::new(&mesh, params, SimulationConfig::default(), Some(c), None, Some(0.01)).expect("sim");
        sim.step().expect("warm-up step");
        let t0 = Instant::now();
        for _ in 0..steps {
            sim.step().expect("step");
        }
        let s = t0.elapsed().as_secs_f64();
        let (nf, ns, it) = sim.solver_stats();
        let t = sim.timings();
        let per = |x: f64| x / t.steps as f64 * 1e3;
        eprintln!(
            "  ms per step: {}",
            t.phases().iter().map(|(k, v)| format!("{k} {:.2}", per(*v))).collect::<Vec<_>>().join(", ")
        );
        eprintln!("factorisations {nf} of {ns} solves ({it} CG iterations), dt {:.4}, t {:.3}", sim.last_dt(), sim.state().time);
        let n = mesh.n_vertices();
        println!(
            "{:>9} {:>10} {:>12.1} {:>22.3} {:>8}",
            n,
            steps,
            steps as f64 / s,
            s / (steps as f64 * n as f64) * 1e6,
            rayon::current_num_threads()
        );
    }
}
