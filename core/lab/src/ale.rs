//! ALE tangential regularisation (spec "Material update and ALE
//! regularisation").
//!
//! After the material move, every vertex is moved by the tangential part of
//! a Laplacian (umbrella) smoothing, `u_i = λ (X̄_N(i) − X_i)_∥`, projected on
//! the vertex tangent plane, plus the second-order normal correction
//! `−½ H_i |u_i|² n_i` that keeps it on the (osculating) surface: without it
//! every pass inflates convex regions by `½ H|u|²`, a shape drift of several
//! percent of R per time unit on a cell. One pass runs every step (λ =
//! `regularize_mesh` > 0); extra passes run while the minimum triangle
//! quality is below `quality_threshold`, up to `max_regularize_passes`.
//!
//! This motion is not a material motion, so the carried fields are
//! corrected semi-Lagrangian. The node that moves by `u` now sits where the
//! material value is `f(X + u) ≈ f + u·∇f` (the spec writes the same
//! correction as `f − u·∇f` with `u` the displacement of the material
//! relative to the mesh). Every corrected value is clipped to its old
//! one-ring range. The total `∫ c dA` of the surface density `c` is then
//! restored exactly by a uniform factor. The elastic rest state is carried
//! with the mesh: the strain `ℓ/ℓ0` of every edge and `A_f/A0_f` of every
//! face is the same after the move as before, and the reference curvature
//! carries its strain `C0 − 2H` (transported like a field), so the mesh
//! motion creates no elastic or bending stress.

use dynmesh_mesh::vec3::{add, dot, scale, sub};

use crate::LabError;
use crate::geometry::{Connectivity, Geometry};
use crate::simulator::{Simulator, State};

/// Applies the regularisation passes to the simulator's state; returns how
/// many passes ran. `first_done` says that the caller already ran the
/// first pass (the simulator runs it beside the regulator update).
pub fn regularize(sim: &mut Simulator, first_done: bool) -> Result<usize, LabError> {
    let (state, conn, geom, config) = sim.parts_mut();
    let lambda = config.regularize_mesh;
    if lambda <= 0.0 {
        return Ok(0);
    }
    let max_passes = config.max_regularize_passes.max(1);
    let threshold = config.quality_threshold;
    let mut passes = usize::from(first_done);
    loop {
        let min_q = geom.quality.iter().cloned().fold(f64::INFINITY, f64::min);
        if passes >= 1 && (min_q >= threshold || passes >= max_passes) {
            break;
        }
        *geom = Pass::plan(conn, geom, &state.positions, lambda).run(conn, geom, state, |_| Ok(()))?;
        passes += 1;
    }
    Ok(passes)
}

/// One regularisation pass: the tangential displacement of every vertex
/// and the new positions.
#[derive(Debug)]
pub struct Pass {
    u: Vec<[f64; 3]>,
    /// The positions after the pass.
    new_x: Vec<[f64; 3]>,
}

impl Pass {
    /// Plans a pass on the current geometry. A tangential step leaves a
    /// curved surface by `½ κ_n |u|²` (outward on a convex surface); it is
    /// taken back along the normal with the mean curvature as the normal
    /// curvature, so that the regularisation moves vertices within the
    /// surface to second order.
    pub fn plan(conn: &Connectivity, geom: &Geometry, x: &[[f64; 3]], lambda: f64) -> Self {
        let u = tangential_smoothing(conn, geom, x, lambda);
        let new_x = x
            .iter()
            .zip(&u)
            .zip(geom.vertex_normal.iter().zip(&geom.mean_curvature))
            .map(|((x, d), (nn, h))| add(add(*x, *d), scale(*nn, -0.5 * h * dot(*d, *d))))
            .collect();
        Self { u, new_x }
    }

    /// Runs the pass planned on `geom`: the geometry of the new positions
    /// is computed beside `beside(state)` (work on the old geometry that
    /// must precede the transport; the simulator's regulator update) and
    /// the transport of the carried fields; then the state is moved over.
    /// Returns the new geometry.
    pub fn run(
        self,
        conn: &Connectivity,
        geom: &Geometry,
        state: &mut State,
        beside: impl FnOnce(&mut State) -> Result<(), LabError> + Send,
    ) -> Result<Geometry, LabError> {
        let (g_new, rest) = rayon::join(
            || Geometry::new(conn, &self.new_x),
            || -> Result<_, LabError> {
                beside(state)?;
                let before = geom.integral(&state.c);
                Ok((self.transport(conn, geom, state), before))
            },
        );
        let (strain, before) = rest?;
        let g_new = g_new?;
        self.finish(state, geom, &g_new, strain, before);
        Ok(g_new)
    }

    /// Transports `c` and `c_eq` on the old geometry, and returns the
    /// transported curvature strain `C0 − 2H` when there is a `C0` field
    /// (the rest lengths carry `ℓ/ℓ0` the same way: the mesh motion moves
    /// no material and must not create bending stress).
    fn transport(&self, conn: &Connectivity, geom: &Geometry, state: &mut State) -> Option<Vec<f64>> {
        transport(conn, geom, &self.u, &mut state.c);
        transport(conn, geom, &self.u, &mut state.c_eq);
        state.c0_field.as_ref().map(|c0| {
            let mut strain: Vec<f64> = c0.iter().zip(&geom.mean_curvature).map(|(c, h)| c - 2.0 * h).collect();
            transport(conn, geom, &self.u, &mut strain);
            strain
        })
    }

    /// Moves the state from the geometry `geom` to the new positions, whose
    /// geometry is `g_new`: `C0` from the transported strain, `∫ c dA`
    /// restored to `before` by a uniform factor, the rest lengths and areas
    /// scaled with the mesh.
    fn finish(self, state: &mut State, geom: &Geometry, g_new: &Geometry, strain: Option<Vec<f64>>, before: f64) {
        if let (Some(c0), Some(strain)) = (state.c0_field.as_mut(), strain) {
            for ((c, s), h) in c0.iter_mut().zip(&strain).zip(&g_new.mean_curvature) {
                *c = 2.0 * h + s;
            }
        }
        let after = g_new.integral(&state.c);
        if after > 0.0 && before > 0.0 {
            let r = before / after;
            for c in state.c.iter_mut() {
                *c *= r;
            }
        }
        for ((l0, &l_old), &l_new) in state.rest_length.iter_mut().zip(&geom.edge_length).zip(&g_new.edge_length) {
            if l_old > 0.0 {
                *l0 *= l_new / l_old;
            }
        }
        for ((a0, &a_old), &a_new) in state.rest_area.iter_mut().zip(&geom.face_area).zip(&g_new.face_area) {
            if a_old > 0.0 {
                *a0 *= a_new / a_old;
            }
        }
        state.positions = self.new_x;
    }
}

/// `u_i = λ (mean of the neighbours − X_i)`, minus its normal part.
pub fn tangential_smoothing(conn: &Connectivity, g: &Geometry, x: &[[f64; 3]], lambda: f64) -> Vec<[f64; 3]> {
    let n = conn.n_vertices;
    let mut sum = vec![[0.0; 3]; n];
    let mut count = vec![0u32; n];
    for &[a, b] in &conn.edges {
        let (a, b) = (a as usize, b as usize);
        sum[a] = add(sum[a], x[b]);
        sum[b] = add(sum[b], x[a]);
        count[a] += 1;
        count[b] += 1;
    }
    (0..n)
        .map(|i| {
            if count[i] == 0 {
                return [0.0; 3];
            }
            let d = scale(sub(scale(sum[i], 1.0 / count[i] as f64), x[i]), lambda);
            let nn = g.vertex_normal[i];
            sub(d, scale(nn, dot(d, nn)))
        })
        .collect()
}

/// `f ← f + u·∇f`, clipped to the one-ring range of the old values.
pub fn transport(conn: &Connectivity, g: &Geometry, u: &[[f64; 3]], f: &mut [f64]) {
    if f.iter().all(|&v| v == f[0]) {
        return; // a uniform field is unchanged by any mesh motion
    }
    let grad = g.gradient(conn, f);
    let mut lo = f.to_vec();
    let mut hi = f.to_vec();
    for &[a, b] in &conn.edges {
        let (a, b) = (a as usize, b as usize);
        lo[a] = lo[a].min(f[b]);
        hi[a] = hi[a].max(f[b]);
        lo[b] = lo[b].min(f[a]);
        hi[b] = hi[b].max(f[a]);
    }
    for i in 0..f.len() {
        f[i] = (f[i] + dot(u[i], grad[i])).clamp(lo[i], hi[i]);
    }
}
