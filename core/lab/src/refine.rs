//! Adaptive refinement by edge bisection (spec "Adaptive refinement").
//!
//! Edges longer than `refine_ratio · h0` (`h0` the initial mean edge) are
//! bisected at their midpoint, longest first; both adjacent faces are split
//! (no T-junctions) and every face is split at most once per pass. Inheritance:
//! vertex fields are interpolated linearly at the midpoint; the two halves of
//! the split edge get `ℓ0/2`; the new edge to the opposite vertex gets its
//! current length divided by the mean stretch `ℓ/ℓ0` of the parent face; each
//! child face gets `A0_f/2`. The midpoint lies on the chord, so area, volume
//! and `Σ c_i A_i` (the integral of the piecewise-linear density) are
//! unchanged. The vertex count never exceeds `max_vertex_factor` times the
//! initial count.

use std::collections::HashMap;

use dynmesh_mesh::TriMesh;
use dynmesh_mesh::vec3::{add, norm, scale, sub};

use crate::LabError;
use crate::geometry::{Connectivity, Geometry};
use crate::simulator::Simulator;

/// Runs up to `max_refine_passes` bisection passes; returns the number of
/// vertices added.
pub fn refine(sim: &mut Simulator) -> Result<usize, LabError> {
    let h0 = sim.initial_mean_edge;
    let max_vertices = (sim.config().max_vertex_factor * sim.initial_vertices as f64).floor() as usize;
    let passes = sim.config().max_refine_passes;
    let ratio = sim.config().refine_ratio;
    let mut added = 0;
    for _ in 0..passes {
        let (state, conn, geom, _) = sim.parts_mut();
        let threshold = ratio * h0;
        let mut long: Vec<usize> = (0..conn.edges.len()).filter(|&e| geom.edge_length[e] > threshold).collect();
        if long.is_empty() || state.positions.len() >= max_vertices {
            break;
        }
        long.sort_by(|&a, &b| geom.edge_length[b].total_cmp(&geom.edge_length[a]).then(a.cmp(&b)));
        // Faces of every edge (the mesh is closed and manifold: two each).
        let mut edge_faces = vec![[u32::MAX; 2]; conn.edges.len()];
        for (f, fe) in conn.face_edges.iter().enumerate() {
            for &e in fe {
                let slot = &mut edge_faces[e as usize];
                if slot[0] == u32::MAX { slot[0] = f as u32 } else { slot[1] = f as u32 }
            }
        }
        let mut rest: HashMap<(u32, u32), f64> =
            conn.edges.iter().zip(&state.rest_length).map(|(&[a, b], &l)| ((a, b), l)).collect();
        let key = |a: u32, b: u32| (a.min(b), a.max(b));
        let stretch = |f: usize| -> f64 {
            let fe = conn.face_edges[f];
            let s: f64 = fe
                .iter()
                .map(|&e| {
                    let l0 = state.rest_length[e as usize];
                    if l0 > 0.0 { geom.edge_length[e as usize] / l0 } else { 1.0 }
                })
                .sum();
            s / 3.0
        };
        let mut faces = state.faces.clone();
        let mut rest_area = state.rest_area.clone();
        let mut used = vec![false; faces.len()];
        let mut pass_added = 0;
        for &e in &long {
            if state.positions.len() >= max_vertices {
                break;
            }
            let [f1, f2] = edge_faces[e];
            if f1 == u32::MAX || f2 == u32::MAX || used[f1 as usize] || used[f2 as usize] {
                continue;
            }
            let [a, b] = conn.edges[e];
            let m = state.positions.len() as u32;
            let xm = scale(add(state.positions[a as usize], state.positions[b as usize]), 0.5);
            state.positions.push(xm);
            let mid = |v: &mut Vec<f64>| {
                let x = 0.5 * (v[a as usize] + v[b as usize]);
                v.push(x);
            };
            mid(&mut state.c);
            mid(&mut state.c_eq);
            if let Some(c0) = state.c0_field.as_mut() {
                mid(c0);
            }
            let l0 = rest.remove(&key(a, b)).unwrap_or(geom.edge_length[e]);
            rest.insert(key(a, m), 0.5 * l0);
            rest.insert(key(m, b), 0.5 * l0);
            for f in [f1 as usize, f2 as usize] {
                let face = faces[f];
                // Rotate so that the split side is (face[0], face[1]).
                let k = (0..3)
                    .find(|&k| key(face[k], face[(k + 1) % 3]) == key(a, b))
                    .ok_or_else(|| LabError::Internal("edge-face incidence".into()))?;
                let (p, q, o) = (face[k], face[(k + 1) % 3], face[(k + 2) % 3]);
                faces[f] = [p, m, o];
                faces.push([m, q, o]);
                let half = 0.5 * rest_area[f];
                rest_area[f] = half;
                rest_area.push(half);
                used[f] = true;
                used.push(true);
                let s = stretch(f);
                let lmo = norm(sub(xm, state.positions[o as usize]));
                rest.insert(key(m, o), if s > 0.0 { lmo / s } else { lmo });
            }
            pass_added += 1;
        }
        if pass_added == 0 {
            break;
        }
        added += pass_added;
        let mesh = TriMesh::new(state.positions.clone(), faces.clone())
            .map_err(|e| LabError::Internal(format!("refined mesh: {e}")))?;
        let new_conn = Connectivity::new(&mesh)?;
        let new_geom = Geometry::new(&new_conn, &state.positions)?;
        state.rest_length = new_conn
            .edges
            .iter()
            .enumerate()
            .map(|(i, &[a, b])| rest.get(&(a, b)).copied().unwrap_or(new_geom.edge_length[i]))
            .collect();
        state.rest_area = rest_area;
        state.faces = faces;
        *conn = new_conn;
        *geom = new_geom;
        sim.topology_changed();
    }
    Ok(added)
}
