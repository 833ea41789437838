//! Linear stability of the active sphere (spec Eq. 57–58): with a uniform
//! drive the shape mode `l` evolves as `exp(σ_l t)` with
//! `σ_l = −[s (l−1)(l+2) + κ l(l+1)(l−1)(l+2)/R²] / (ξ R²)`, `s = γ_H + ζφ`:
//! it grows when `|s|(l−1)(l+2) > κ l(l+1)(l−1)(l+2)/R²` (with `s < 0`)
//! and decays below. The test perturbs a 2,562-vertex sphere by a small
//! `P_l(cos θ)` and fits the growth rate of that mode.

mod common;

use dynmesh_lab::{ConstitutiveParams, SimulationConfig, Simulator};
use dynmesh_mesh::TriMesh;
use dynmesh_mesh::shapes::icosphere;

fn legendre(l: u32, x: f64) -> f64 {
    match l {
        2 => 0.5 * (3.0 * x * x - 1.0),
        3 => 0.5 * (5.0 * x * x * x - 3.0 * x),
        _ => panic!("l = {l} not tabulated"),
    }
}

/// Amplitude of the `P_l` mode of the radius about the centroid.
fn amplitude(sim: &Simulator, l: u32) -> f64 {
    let g = sim.geometry();
    let x = &sim.state().positions;
    let c = dynmesh_lab::simulator::centroid(g, x);
    let (mut num, mut den) = (0.0, 0.0);
    for (p, &a) in x.iter().zip(&g.vertex_area) {
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let pl = legendre(l, d[2] / r);
        num += a * r * pl;
        den += a * pl * pl;
    }
    num / den
}

/// Fitted growth rate of mode `l` for effective tension `s` and rigidity `kappa`.
fn measured_rate(l: u32, s: f64, kappa: f64, total: f64) -> (f64, f64) {
    let base = icosphere(4, 1.0);
    let eps = 2e-3;
    let v: Vec<[f64; 3]> = base
        .vertices()
        .iter()
        .map(|p| {
            let f = 1.0 + eps * legendre(l, p[2]);
            [p[0] * f, p[1] * f, p[2] * f]
        })
        .collect();
    let mesh = TriMesh::new(v, base.faces().to_vec()).expect("mesh");
    assert!(mesh.n_vertices() >= 2500);
    let mut p = ConstitutiveParams::default();
    p.kappa_b = kappa;
    p.gamma_0 = 0.1;
    // Uniform drive: c = c_eq = 1 held by a fast turnover, so ζφ = s − γ_H.
    p.zeta = s - p.gamma_0;
    p.k_turn = 1000.0;
    let n = mesh.n_vertices();
    let mut sim = Simulator::new(&mesh, p, SimulationConfig::default(), Some(vec![1.0; n]), None, Some(0.002))
        .expect("simulator");
    let (mut ts, mut ys) = (vec![0.0], vec![amplitude(&sim, l).abs().ln()]);
    while sim.state().time < total - 1e-12 {
        sim.step_until(total).expect("step");
        ts.push(sim.state().time);
        ys.push(amplitude(&sim, l).abs().ln());
    }
    // Least-squares slope of ln|a| against t.
    let m = ts.len() as f64;
    let (st, sy) = (ts.iter().sum::<f64>() / m, ys.iter().sum::<f64>() / m);
    let cov: f64 = ts.iter().zip(&ys).map(|(t, y)| (t - st) * (y - sy)).sum();
    let var: f64 = ts.iter().map(|t| (t - st) * (t - st)).sum();
    let rate = cov / var;
    let ll = l as f64;
    let predicted = -(s * (ll - 1.0) * (ll + 2.0) + kappa * ll * (ll + 1.0) * (ll - 1.0) * (ll + 2.0));
    (rate, predicted)
}

fn check(l: u32, s: f64, grows: bool) {
    let kappa = 0.01;
    let (rate, predicted) = measured_rate(l, s, kappa, 0.6);
    assert_eq!(predicted > 0.0, grows, "test set-up: l = {l}, s = {s}");
    assert!(
        (rate - predicted).abs() <= 0.1 * predicted.abs(),
        "l = {l}, s = {s}: measured σ = {rate:.4}, predicted {predicted:.4}"
    );
    assert_eq!(rate > 0.0, grows);
    eprintln!("l = {l}, s = {s}: measured σ = {rate:.4}, predicted {predicted:.4}");
}

#[test]
fn l2_decays_below_the_threshold() {
    // Threshold s* = −κ l(l+1) = −0.06.
    check(2, -0.02, false);
}

#[test]
fn l2_grows_above_the_threshold() {
    check(2, -0.4, true);
}

#[test]
fn l3_decays_below_the_threshold() {
    // Threshold s* = −0.12.
    check(3, -0.05, false);
}

#[test]
fn l3_grows_above_the_threshold() {
    check(3, -0.4, true);
}
