//! Observables (spec "Observables and outputs"): the `metrics.csv` columns
//! and the per-frame point fields.

use dynmesh_mesh::metrics::symmetric_eigenvalues3;
use dynmesh_mesh::vec3::{dot, norm, scale, sub};

use crate::simulator::{Simulator, centroid};

/// Column names of `metrics.csv`, in order. `Time`, `Step` and `dt` lead;
/// the rest are the spec's names.
pub const METRIC_COLUMNS: [&str; 32] = [
    "Time",
    "Step",
    "dt",
    "Area",
    "Volume",
    "Area_ratio",
    "Volume_ratio",
    "Pressure",
    "Max_Velocity",
    "Mean_Speed",
    "Retrograde_Flow",
    "Sphericity",
    "Aspect_Ratio",
    "Centroid_Displacement",
    "H_mean",
    "H_std",
    "c_mean",
    "c_max",
    "c_std",
    "Stimulus_max",
    "N_vertices",
    "Max_Edge_Ratio",
    "Min_Triangle_Quality",
    "Bending_Energy",
    "Gaussian_Energy",
    "Tension_Energy",
    "Helfrich_Energy",
    "Active_Tension_Integral",
    "Mean_Edge",
    "Min_Edge",
    "Max_Edge",
    "Elastic_Energy",
];

/// One metrics row for the current state (`dt` of the last step, 0 before
/// the first). Values are in the order of [`METRIC_COLUMNS`].
///
/// Definitions: area-weighted means and deviations; `Retrograde_Flow` the
/// area-weighted mean tangential speed; `Sphericity` `π^{1/3}(6V)^{2/3}/A`;
/// `Aspect_Ratio` `√(λ_max/λ_min)` of the area-weighted second-moment
/// tensor of the vertices about the centroid (the ratio of the extreme
/// principal axes); `Centroid_Displacement` the distance of the
/// area-weighted centroid from its initial position; `Max_Edge_Ratio` the
/// longest edge over the initial mean edge; energies
/// `κ/2 ∫(2H − C0)² dA`, `κ_g ∫K dA`, `γ_H A`, their sum, `∫ζφ dA`;
/// `Elastic_Energy` `Σ E_shear (ℓ−ℓ0)²/2 + Σ E_area (A_f−A0_f)²/(2A0_f)`.
pub fn metrics_row(sim: &Simulator, dt: f64) -> Vec<f64> {
    let g = sim.geometry();
    let st = sim.state();
    let p = sim.params();
    let last = sim.last_step();
    let n = st.positions.len();
    let area = g.area;
    let volume = g.volume;
    let speeds: Vec<f64> = last.velocity.iter().map(|v| norm(*v)).collect();
    let tangential: Vec<f64> = last
        .velocity
        .iter()
        .zip(&g.vertex_normal)
        .map(|(v, nn)| norm(sub(*v, scale(*nn, dot(*v, *nn)))))
        .collect();
    let max_v = speeds.iter().cloned().fold(0.0, f64::max);
    let (mean_speed, _) = g.weighted_mean_std(&speeds);
    let (retro, _) = g.weighted_mean_std(&tangential);
    let sphericity = std::f64::consts::PI.cbrt() * (6.0 * volume).max(0.0).powf(2.0 / 3.0) / area;
    let c = centroid(g, &st.positions);
    let mut m = [[0.0; 3]; 3];
    for (x, &a) in st.positions.iter().zip(&g.vertex_area) {
        let d = sub(*x, c);
        for r in 0..3 {
            for s in 0..3 {
                m[r][s] += a * d[r] * d[s];
            }
        }
    }
    let ev = symmetric_eigenvalues3(m);
    let (lo, hi) = (ev.iter().cloned().fold(f64::INFINITY, f64::min), ev.iter().cloned().fold(0.0, f64::max));
    let aspect = if lo > 0.0 { (hi / lo).sqrt() } else { f64::INFINITY };
    let disp = norm(sub(c, sim.initial_centroid));
    let (h_mean, h_std) = g.weighted_mean_std(&g.mean_curvature);
    let (c_mean, c_std) = g.weighted_mean_std(&st.c);
    let c_max = st.c.iter().cloned().fold(0.0, f64::max);
    let max_edge = g.edge_length.iter().cloned().fold(0.0, f64::max);
    let min_edge = g.edge_length.iter().cloned().fold(f64::INFINITY, f64::min);
    let min_q = g.quality.iter().cloned().fold(f64::INFINITY, f64::min);
    let c0 = |i: usize| st.c0_field.as_ref().map_or(p.c0, |f| f[i]);
    let bending: f64 = (0..n)
        .map(|i| 0.5 * p.kappa_b * (2.0 * g.mean_curvature[i] - c0(i)).powi(2) * g.vertex_area[i])
        .sum();
    let gaussian = p.kappa_g * g.integral(&g.gaussian_curvature);
    let tension_e = p.gamma_0 * area;
    let active: f64 = (0..n).map(|i| p.zeta * p.drive(st.c[i].max(0.0)) * g.vertex_area[i]).sum();
    let mut elastic = 0.0;
    if p.e_shear > 0.0 {
        for (l, l0) in g.edge_length.iter().zip(&st.rest_length) {
            elastic += 0.5 * p.e_shear * (l - l0).powi(2);
        }
    }
    if p.e_area > 0.0 {
        for (a, a0) in g.face_area.iter().zip(&st.rest_area) {
            if *a0 > 0.0 {
                elastic += 0.5 * p.e_area * (a - a0).powi(2) / a0;
            }
        }
    }
    vec![
        st.time,
        st.step as f64,
        dt,
        area,
        volume,
        area / sim.initial_area,
        volume / sim.initial_volume,
        last.pressure,
        max_v,
        mean_speed,
        retro,
        sphericity,
        aspect,
        disp,
        h_mean,
        h_std,
        c_mean,
        c_max,
        c_std,
        0.0,
        n as f64,
        max_edge / sim.initial_mean_edge,
        min_q,
        bending,
        gaussian,
        tension_e,
        bending + gaussian + tension_e,
        active,
        g.mean_edge,
        min_edge,
        max_edge,
        elastic,
    ]
}

/// A per-vertex field of a frame.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldValues {
    /// One value per vertex.
    Scalar(Vec<f64>),
    /// One 3-vector per vertex.
    Vector(Vec<[f64; 3]>),
}

/// The point fields of the current state, by the spec's names:
/// concentration, mean_curvature, gaussian_curvature, velocity, speed,
/// normal_velocity, active_tension, active_torque, tension, normal_force,
/// strain_rate, stimulus and, for shells, reference_curvature (plus c_eq as
/// `target_pattern`).
pub fn point_fields(sim: &Simulator) -> Vec<(&'static str, FieldValues)> {
    let g = sim.geometry();
    let st = sim.state();
    let last = sim.last_step();
    let n = st.positions.len();
    let speed: Vec<f64> = last.velocity.iter().map(|v| norm(*v)).collect();
    let vn: Vec<f64> = last.velocity.iter().zip(&g.vertex_normal).map(|(v, nn)| dot(*v, *nn)).collect();
    let mut out = vec![
        ("concentration", FieldValues::Scalar(st.c.clone())),
        ("target_pattern", FieldValues::Scalar(st.c_eq.clone())),
        ("mean_curvature", FieldValues::Scalar(g.mean_curvature.clone())),
        ("gaussian_curvature", FieldValues::Scalar(g.gaussian_curvature.clone())),
        ("velocity", FieldValues::Vector(last.velocity.clone())),
        ("speed", FieldValues::Scalar(speed)),
        ("normal_velocity", FieldValues::Scalar(vn)),
        ("active_tension", FieldValues::Scalar(last.active_tension.clone())),
        ("active_torque", FieldValues::Scalar(last.active_torque.clone())),
        ("tension", FieldValues::Scalar(last.tension.clone())),
        ("normal_force", FieldValues::Scalar(last.normal_force.clone())),
        ("strain_rate", FieldValues::Scalar(last.strain_rate.clone())),
        ("stimulus", FieldValues::Scalar(vec![0.0; n])),
    ];
    if let Some(c0) = &st.c0_field {
        out.push(("reference_curvature", FieldValues::Scalar(c0.clone())));
    }
    out
}
