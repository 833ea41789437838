//! A viscoelastic shell with curvature memory keeps its input shape: no
//! force at t = 0 and a shape drift below 1% of R over one time unit.

mod common;

use dynmesh_lab::{ConstitutiveParams, SimulationConfig, Simulator};
use dynmesh_mesh::vec3::norm;

fn shell_params() -> ConstitutiveParams {
    let (mut p, _) = ConstitutiveParams::from_preset(Some("cell_passive"), &Default::default()).expect("preset");
    // A pure shell: no surface tension pulling the shape toward a sphere.
    p.gamma_0 = 0.0;
    p
}

fn exact_memory() -> SimulationConfig {
    SimulationConfig { curvature_memory_smoothing: 0.0, ..SimulationConfig::default() }
}

#[test]
fn a_shell_is_force_free_at_t0() {
    let mesh = common::ellipsoid(4, 1.5, 1.0, 0.6);
    let sim = Simulator::new(&mesh, shell_params(), exact_memory(), None, None, Some(0.01)).expect("sim");
    let f = sim.forces();
    let worst = f.total.iter().map(|v| norm(*v)).fold(0.0, f64::max);
    assert!(worst < 1e-9, "largest force density at t = 0: {worst:e}");
    // Without the memory the same surface is far from equilibrium.
    let mut fluid = shell_params();
    fluid.curvature_memory = false;
    let sim = Simulator::new(&mesh, fluid, exact_memory(), None, None, Some(0.01)).expect("sim");
    let f = sim.forces();
    let worst_fluid = f.total.iter().map(|v| norm(*v)).fold(0.0, f64::max);
    assert!(worst_fluid > 1e-2, "{worst_fluid}");
}

/// Distance from `x` to the triangle `p` (closest point by regions).
fn point_triangle(x: [f64; 3], p: [[f64; 3]; 3]) -> f64 {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (a, b, c) = (p[0], p[1], p[2]);
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(x, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    let at = |u: f64, v: f64| -> f64 {
        let q = [a[0] + u * ab[0] + v * ac[0], a[1] + u * ab[1] + v * ac[1], a[2] + u * ab[2] + v * ac[2]];
        norm(sub(x, q))
    };
    if d1 <= 0.0 && d2 <= 0.0 {
        return at(0.0, 0.0);
    }
    let bp = sub(x, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return at(1.0, 0.0);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return at(d1 / (d1 - d3), 0.0);
    }
    let cp = sub(x, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return at(0.0, 1.0);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return at(0.0, d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return at(1.0 - w, w);
    }
    let denom = 1.0 / (va + vb + vc);
    at(vb * denom, vc * denom)
}

/// Largest distance of the current vertices from the initial surface (the
/// shape drift; tangential sliding of the vertices does not count).
fn max_drift(initial: &[[f64; 3]], faces: &[[u32; 3]], now: &[[f64; 3]]) -> f64 {
    now.iter()
        .map(|x| {
            faces
                .iter()
                .map(|f| point_triangle(*x, [initial[f[0] as usize], initial[f[1] as usize], initial[f[2] as usize]]))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_cell_shell_keeps_its_shape_for_one_time_unit() {
    // A lumpy cell: an ellipsoid with a bulge.
    let base = common::ellipsoid(4, 1.4, 1.0, 0.75);
    let v: Vec<[f64; 3]> = base
        .vertices()
        .iter()
        .map(|p| {
            let bump = 1.0 + 0.25 * (-((p[0] - 1.2).powi(2) + p[1].powi(2) + p[2].powi(2)) / 0.2).exp();
            [p[0] * bump, p[1] * bump, p[2] * bump]
        })
        .collect();
    let mesh = dynmesh_mesh::TriMesh::new(v, base.faces().to_vec()).expect("mesh");
    let mut sim = Simulator::new(&mesh, shell_params(), exact_memory(), None, None, Some(0.01)).expect("sim");
    let r = common::equivalent_radius(sim.initial_volume);
    let x0 = sim.state().positions.clone();
    while sim.state().time < 1.0 - 1e-12 {
        sim.step_until(1.0).expect("step");
    }
    let drift = max_drift(&x0, mesh.faces(), &sim.state().positions);
    eprintln!("drift {drift:.3e}");
    assert!(drift < 0.01 * r, "shape drift {drift:.2e} (R = {r:.3})");
}
