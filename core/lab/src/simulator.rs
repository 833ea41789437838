//! The time integrator (`ActiveSurfaceSimulator`): one overdamped force
//! balance per step, solved semi-implicitly (spec "Time integration").
//!
//! A step, on the geometry of the current positions:
//! 1. force densities ([`crate::model::forces`]);
//! 2. `𝒜(Δt) V = M F` and `𝒜(Δt) V_p = M n` with one factorisation for the
//!    four right-hand sides (three components and the unit pressure);
//! 3. the pressure: `lagrange` picks `p` so that `∫ v_n dA = −α (V − V0)/Δt`,
//!    `penalty` uses `p = −k_V (V − V0)/V0`, `none` uses 0; `V ← V_F + p V_p`;
//! 4. the CFL rule `v_max Δt ≤ cfl · h₅%`: a smaller step is re-solved
//!    (`𝒜` depends on `Δt`); non-finite velocities or `Δt < min_dt` stop
//!    with [`LabError::Unstable`] and a diagnostic;
//! 5. the material move `X ← X + Δt V` (normal part only without
//!    tangential flow), the regulator (dilution, implicit diffusion,
//!    turnover), Maxwell remodelling of the reference state, the ALE
//!    regularisation ([`crate::ale`]) and the adaptive refinement
//!    ([`crate::refine`]).
//!
//! The state is plain data ([`State`]) so that a run can be checkpointed and
//! resumed, and later chemistry, stimuli and events act on it between steps.

use dynmesh_mesh::TriMesh;
use dynmesh_mesh::vec3::{add, dot, norm, scale, sub};
use dynmesh_spectral::{Cholesky, mass_plus_stiffness};

use crate::LabError;
use crate::ale;
use crate::geometry::{Connectivity, Geometry};
use crate::model::{self, Forces, Material};
use crate::operator::{self, StiffOperator, VelocitySolver};
use crate::params::{ConstitutiveParams, GpuMode, SimulationConfig, VolumeConstraint};
use crate::refine;

/// Everything that evolves: positions, faces, carried fields, the elastic
/// reference and the clock.
#[derive(Debug, Clone)]
pub struct State {
    /// Vertex positions (simulation units).
    pub positions: Vec<[f64; 3]>,
    /// Faces (counter-clockwise from outside).
    pub faces: Vec<[u32; 3]>,
    /// Regulator density `c` per vertex (a surface density).
    pub c: Vec<f64>,
    /// Target pattern `c_eq` of the turnover (material attached, intensive).
    pub c_eq: Vec<f64>,
    /// Spontaneous-curvature field of the curvature memory.
    pub c0_field: Option<Vec<f64>>,
    /// Rest length of every edge (in the order of the connectivity's edges).
    pub rest_length: Vec<f64>,
    /// Rest area of every face.
    pub rest_area: Vec<f64>,
    /// Simulation time.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
}

/// What the last step produced (the outputs read it).
#[derive(Debug, Clone, Default)]
pub struct StepFields {
    /// Velocity per vertex.
    pub velocity: Vec<[f64; 3]>,
    /// Normal force density `f_n + p`.
    pub normal_force: Vec<f64>,
    /// Tension `s`.
    pub tension: Vec<f64>,
    /// `ζφ`.
    pub active_tension: Vec<f64>,
    /// `ζ_cφ`.
    pub active_torque: Vec<f64>,
    /// Area strain rate `∇·v = (1/A) dA/dt` of the material move.
    pub strain_rate: Vec<f64>,
    /// Pressure of the step.
    pub pressure: f64,
}

/// Summary of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Time step taken.
    pub dt: f64,
    /// Simulation time after the step.
    pub time: f64,
    /// How many times the step was shrunk by the CFL rule and re-solved.
    pub resolves: usize,
    /// ALE relaxation passes applied.
    pub ale_passes: usize,
    /// Vertices added by refinement in this step.
    pub refined: usize,
    /// Largest speed.
    pub max_speed: f64,
}

/// Weight of the shell moduli in the implicit operator: `𝒜` gets
/// `−θΔt · SHELL_STIFFNESS_FACTOR · (E_shear + E_area) · W`. The spec writes
/// `(E_shear + E_area) h W` (h the mean edge); an edge spring of modulus `E`
/// has a stiffness per vertex of order `E`, i.e. `E W` in this operator, so
/// the spec's factor `h` makes the stabilisation `1/h` times weaker than the
/// forces it stabilises (measured: the camel shell blew up within 0.003 time
/// units). dynmesh uses `E W`; it is first order in `Δt` like every other
/// stabilisation term and vanishes as `Δt → 0`.
pub const SHELL_STIFFNESS_FACTOR: f64 = 1.0;

/// Relative residual of the diffusion solves (Jacobi conjugate gradients;
/// a Cholesky factorisation when they do not converge).
pub const DIFFUSION_TOLERANCE: f64 = 1e-12;

/// The integrator and the state it advances.
#[derive(Debug)]
pub struct Simulator {
    params: ConstitutiveParams,
    config: SimulationConfig,
    state: State,
    conn: Connectivity,
    geom: Geometry,
    solver: VelocitySolver,
    diffusion: Diffusion,
    dt_max: f64,
    /// Initial volume `V0` (the constraint's target).
    pub initial_volume: f64,
    /// Initial area (`A0` of the area penalty and of `Area_ratio`).
    pub initial_area: f64,
    /// Initial mean edge `h0`.
    pub initial_mean_edge: f64,
    /// Initial vertex count.
    pub initial_vertices: usize,
    /// Initial area-weighted centroid.
    pub initial_centroid: [f64; 3],
    last: StepFields,
    last_dt: f64,
    timings: PhaseTimings,
    log: Vec<String>,
}

impl Simulator {
    /// Sets up a run on `mesh` (closed, manifold, outward; ideally prepared
    /// with `R_eq = 1`) with the initial regulator `c` (`None` = 0) and the
    /// target pattern `c_eq` (`None` = the initial `c`). `dt_max = None`
    /// picks the automatic explicit estimate (at least 0.01 with
    /// stabilisation).
    ///
    /// Errors: an open or non-manifold mesh, fields of the wrong length or
    /// with negative/non-finite values, `gpu: on` (no GPU backend yet).
    pub fn new(
        mesh: &TriMesh,
        params: ConstitutiveParams,
        config: SimulationConfig,
        c: Option<Vec<f64>>,
        c_eq: Option<Vec<f64>>,
        dt_max: Option<f64>,
    ) -> Result<Self, LabError> {
        params.validate()?;
        config.validate()?;
        let mut log = Vec::new();
        match config.gpu {
            GpuMode::On => {
                return Err(LabError::InvalidParameter {
                    field: "gpu".into(),
                    message: "'on' needs a GPU backend, which this build does not have; use 'auto' or 'off'".into(),
                });
            }
            GpuMode::Auto => log.push(format!(
                "compute backend: CPU (sparse Cholesky); gpu='auto' found no GPU backend in this build (would engage above {} vertices)",
                config.gpu_min_vertices
            )),
            GpuMode::Off => log.push("compute backend: CPU (sparse Cholesky); gpu='off'".into()),
        }
        let conn = Connectivity::new(mesh)?;
        let n = mesh.n_vertices();
        let c = c.unwrap_or_else(|| vec![0.0; n]);
        check_field("c0", &c, n)?;
        let c_eq = c_eq.unwrap_or_else(|| c.clone());
        check_field("c_eq", &c_eq, n)?;
        let x = mesh.vertices().to_vec();
        let geom = Geometry::new(&conn, &x)?;
        if geom.volume <= 0.0 {
            return Err(LabError::InvalidMesh(format!(
                "the enclosed volume is {} ≤ 0: the faces must be counter-clockwise seen from outside (prepare the mesh first)",
                geom.volume
            )));
        }
        let c0_field = if params.curvature_memory {
            Some(reference_curvature(&geom, config.curvature_memory_smoothing * geom.mean_edge)?)
        } else {
            None
        };
        let state = State {
            positions: x,
            faces: mesh.faces().to_vec(),
            c,
            c_eq,
            c0_field,
            rest_length: geom.edge_length.clone(),
            rest_area: geom.face_area.clone(),
            time: 0.0,
            step: 0,
        };
        let initial_centroid = centroid(&geom, &state.positions);
        let mut sim = Self {
            initial_volume: geom.volume,
            initial_area: geom.area,
            initial_mean_edge: geom.mean_edge,
            initial_vertices: n,
            initial_centroid,
            params,
            config,
            state,
            conn,
            geom,
            solver: VelocitySolver::default(),
            diffusion: Diffusion::default(),
            dt_max: 0.0,
            last: StepFields::default(),
            last_dt: 0.0,
            timings: PhaseTimings::default(),
            log,
        };
        sim.dt_max = match dt_max {
            Some(d) if d.is_finite() && d > 0.0 => d,
            Some(d) => {
                return Err(LabError::InvalidParameter { field: "dt_max".into(), message: format!("must be > 0, got {d}") });
            }
            None => sim.automatic_dt(),
        };
        sim.last = sim.static_fields();
        Ok(sim)
    }

    /// The explicit stability estimate of the step, raised to at least 0.01
    /// when the stiff operators are implicit (`stabilization > 0`).
    fn automatic_dt(&self) -> f64 {
        let m = self.material();
        let f = model::forces(&self.params, &self.conn, &self.geom, &m, &self.state.positions);
        let h = self.geom.short_edge.max(1e-12);
        let xi = self.params.eta_drag;
        let stiff = f.s_max + self.params.e_shear + self.params.e_area;
        let mut dt = f64::INFINITY;
        if stiff > 0.0 {
            dt = dt.min(0.25 * xi * h * h / stiff);
        }
        if f.kappa_max > 0.0 {
            dt = dt.min(xi * h.powi(4) / (16.0 * f.kappa_max));
        }
        if !dt.is_finite() {
            dt = 0.01;
        }
        if self.config.stabilization > 0.0 { dt.max(0.01) } else { dt }
    }

    /// The parameters in force.
    pub fn params(&self) -> &ConstitutiveParams {
        &self.params
    }

    /// Replaces the constitutive parameters (a `ParameterStep`).
    pub fn set_params(&mut self, params: ConstitutiveParams) -> Result<(), LabError> {
        params.validate()?;
        if params.curvature_memory && self.state.c0_field.is_none() {
            self.state.c0_field = Some(reference_curvature(
                &self.geom,
                self.config.curvature_memory_smoothing * self.geom.mean_edge,
            )?);
        }
        self.params = params;
        Ok(())
    }

    /// Wall-clock time spent in each phase of the steps so far.
    pub fn timings(&self) -> &PhaseTimings {
        &self.timings
    }

    /// The time step of the last step (0 before the first).
    pub fn last_dt(&self) -> f64 {
        self.last_dt
    }

    /// `(factorisations, solves, conjugate-gradient iterations)` of the
    /// velocity operator so far.
    pub fn solver_stats(&self) -> (u64, u64, u64) {
        (self.solver.factorizations, self.solver.solves, self.solver.iterations)
    }

    /// The numerical settings.
    pub fn config(&self) -> &SimulationConfig {
        &self.config
    }

    /// The maximum time step.
    pub fn dt_max(&self) -> f64 {
        self.dt_max
    }

    /// The state (positions, fields, reference, clock).
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Mutable access to the carried fields between steps (chemistry,
    /// events). The geometry is not affected.
    pub fn regulator_mut(&mut self) -> (&mut Vec<f64>, &mut Vec<f64>) {
        (&mut self.state.c, &mut self.state.c_eq)
    }

    /// The current geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geom
    }

    /// The connectivity (faces, edges).
    pub fn connectivity(&self) -> &Connectivity {
        &self.conn
    }

    /// Fields of the last step.
    pub fn last_step(&self) -> &StepFields {
        &self.last
    }

    /// Takes the log lines written since the last call.
    pub fn drain_log(&mut self) -> Vec<String> {
        std::mem::take(&mut self.log)
    }

    /// The current surface as a mesh.
    pub fn mesh(&self) -> Result<TriMesh, LabError> {
        TriMesh::new(self.state.positions.clone(), self.state.faces.clone())
            .map_err(|e| LabError::Internal(format!("current mesh: {e}")))
    }

    fn material(&self) -> Material<'_> {
        Material {
            c: &self.state.c,
            c0_field: self.state.c0_field.as_deref(),
            rest_length: if self.params.e_shear > 0.0 { &self.state.rest_length } else { &[] },
            rest_area: if self.params.e_area > 0.0 { &self.state.rest_area } else { &[] },
            reference_area: self.initial_area,
        }
    }

    /// The force-derived fields of the current state with zero velocity
    /// (what frame 0 reports before any step).
    fn static_fields(&self) -> StepFields {
        let f = model::forces(&self.params, &self.conn, &self.geom, &self.material(), &self.state.positions);
        let n = self.conn.n_vertices;
        StepFields {
            velocity: vec![[0.0; 3]; n],
            normal_force: f.normal,
            tension: f.tension,
            active_tension: f.active_tension,
            active_torque: f.active_torque,
            strain_rate: vec![0.0; n],
            pressure: 0.0,
        }
    }

    /// Force densities on the current state (for tests and read-outs).
    pub fn forces(&self) -> Forces {
        model::forces(&self.params, &self.conn, &self.geom, &self.material(), &self.state.positions)
    }

    /// Advances one step of at most `min(dt_max, until − time)`.
    pub fn step_until(&mut self, until: f64) -> Result<StepReport, LabError> {
        let remaining = until - self.state.time;
        let dt_cap = if remaining > 0.0 { self.dt_max.min(remaining) } else { self.dt_max };
        self.step_with(dt_cap)
    }

    /// Advances one step of at most `dt_max`.
    pub fn step(&mut self) -> Result<StepReport, LabError> {
        self.step_with(self.dt_max)
    }

    fn step_with(&mut self, dt_cap: f64) -> Result<StepReport, LabError> {
        if rayon::current_thread_index().is_some() {
            return self.step_on_worker(dt_cap);
        }
        // The step forks often (geometry, ALE, factorisations, triangular
        // solves); from a worker thread of the pool each fork is a cheap
        // hand-off instead of a cross-thread injection.
        rayon::join(|| self.step_on_worker(dt_cap), || ()).0
    }

    fn step_on_worker(&mut self, dt_cap: f64) -> Result<StepReport, LabError> {
        let mut clock = PhaseClock::start();
        let f = self.forces();
        clock.lap(&mut self.timings.forces);
        let theta = self.config.stabilization;
        let xi = self.params.eta_drag;
        let v0 = self.initial_volume;
        // The pressure of the previous step is applied with the forces;
        // only its change goes through the unit-pressure response.
        let p_known = match self.params.volume_constraint {
            VolumeConstraint::Lagrange => self.last.pressure,
            VolumeConstraint::Penalty => -self.params.k_v * (self.geom.volume - v0) / v0,
            VolumeConstraint::None => 0.0,
        };
        // By rows: `M F + p M n` (F capped at max_force) and the unit
        // pressure column `M n`.
        let (b, mn): (Vec<[f64; 4]>, Vec<[f64; 4]>) = f
            .total
            .iter()
            .zip(self.geom.vertex_area.iter().zip(&self.geom.vertex_normal))
            .map(|(&fi, (&a, nn))| {
                let fi = match (self.config.max_force, norm(fi)) {
                    (Some(cap), l) if l > cap => scale(fi, cap / l),
                    _ => fi,
                };
                let m = scale(*nn, a);
                let r = add(scale(fi, a), scale(m, p_known));
                ([r[0], r[1], r[2], 0.0], [m[0], m[1], m[2], 0.0])
            })
            .unzip();
        clock.lap(&mut self.timings.forces);
        let mut dt = dt_cap;
        let mut resolves = 0usize;
        let (velocity, pressure, max_speed) = loop {
            let c1 = -self.params.eta_s
                - theta * dt * f.s_max
                - theta * dt * SHELL_STIFFNESS_FACTOR * (self.params.e_shear + self.params.e_area);
            let c2 = theta * dt * f.kappa_max;
            let a = StiffOperator { w: &self.geom.w, mass: &self.geom.vertex_area, xi, c1, c2 };
            clock.lap(&mut self.timings.assemble);
            let solved = self.solver.solve_lanes(&a, &b, &mn);
            let (sol, vp) = match solved {
                Ok(s) => s,
                Err(e) => return Err(self.unstable(&format!("{e}"))),
            };
            clock.lap(&mut self.timings.solve);
            let flux = |v: &[[f64; 4]]| -> f64 { v.iter().zip(&mn).map(|(v, m)| v[0] * m[0] + v[1] * m[1] + v[2] * m[2]).sum() };
            let mut dp = 0.0;
            if self.params.volume_constraint == VolumeConstraint::Lagrange {
                let target = -self.config.volume_relaxation * (self.geom.volume - v0) / dt;
                let fp = flux(vp);
                dp = if fp > 0.0 { (target - flux(sol)) / fp } else { 0.0 };
            }
            let tangential = self.config.tangential_flow;
            let mut vmax = 0.0f64;
            let v: Vec<[f64; 3]> = sol
                .iter()
                .zip(vp)
                .zip(&self.geom.vertex_normal)
                .map(|((s, q), nn)| {
                    let v = [s[0] + dp * q[0], s[1] + dp * q[1], s[2] + dp * q[2]];
                    let v = if tangential { v } else { scale(*nn, dot(v, *nn)) };
                    vmax = max_or_nan(vmax, norm(v));
                    v
                })
                .collect();
            let p = p_known + dp;
            if !vmax.is_finite() || !p.is_finite() {
                return Err(self.unstable("non-finite velocities"));
            }
            let limit = self.config.cfl * self.geom.short_edge;
            if vmax * dt > limit * (1.0 + 1e-9) && resolves < 8 {
                let shrunk = 0.98 * limit / vmax;
                if shrunk < self.config.min_dt {
                    return Err(self.unstable(&format!(
                        "the time step {shrunk:.3e} needed by the CFL rule is below min_dt = {:.1e}",
                        self.config.min_dt
                    )));
                }
                dt = shrunk;
                resolves += 1;
                continue;
            }
            break (v, p, vmax);
        };
        clock.lap(&mut self.timings.solve);
        // Material move.
        let old_area = self.geom.vertex_area.clone();
        for (x, v) in self.state.positions.iter_mut().zip(&velocity) {
            *x = add(*x, scale(*v, dt));
        }
        // With ALE, the moved surface is only an intermediate state: its
        // geometry skips what the first pass does not read (angles, Gaussian
        // curvature, quality, volume, edge statistics).
        let lambda = self.config.regularize_mesh;
        let moved = if lambda > 0.0 {
            Geometry::intermediate(&self.conn, &self.state.positions)?
        } else {
            Geometry::new(&self.conn, &self.state.positions)?
        };
        let strain_rate: Vec<f64> = old_area
            .iter()
            .zip(&moved.vertex_area)
            .map(|(&a0, &a1)| if a1 > 0.0 { (a1 - a0) / (dt * a1) } else { 0.0 })
            .collect();
        // Regulator: dilution (exact in the Lagrangian frame), diffusion, turnover.
        for ((c, &a0), &a1) in self.state.c.iter_mut().zip(&old_area).zip(&moved.vertex_area) {
            if a1 > 0.0 {
                *c *= a0 / a1;
            }
        }
        clock.lap(&mut self.timings.geometry);
        // The regulator update (diffusion, turnover, remodelling) runs beside
        // the new geometry of the first ALE pass, which does not read it.
        let first_pass = if lambda > 0.0 {
            let pass = ale::Pass::plan(&self.conn, &moved, &self.state.positions, lambda);
            let (params, diffusion) = (&self.params, &mut self.diffusion);
            self.geom = pass.run(&self.conn, &moved, &mut self.state, |state| regulate(params, &moved, state, diffusion, dt))?;
            true
        } else {
            self.geom = moved;
            regulate(&self.params, &self.geom, &mut self.state, &mut self.diffusion, dt)?;
            clock.lap(&mut self.timings.regulator);
            false
        };
        self.state.time += dt;
        self.state.step += 1;
        let ale_passes = ale::regularize(self, first_pass)?;
        clock.lap(&mut self.timings.ale);
        let mut refined = 0;
        if self.config.refine_ratio > 0.0 && self.state.step.is_multiple_of(self.config.refine_every as u64) {
            refined = refine::refine(self)?;
        }
        let mut normal_force = f.normal;
        for x in normal_force.iter_mut() {
            *x += pressure;
        }
        self.last = StepFields {
            velocity,
            normal_force,
            tension: f.tension,
            active_tension: f.active_tension,
            active_torque: f.active_torque,
            strain_rate,
            pressure,
        };
        if refined > 0 {
            // Step fields are per vertex: extend by midpoint averages is not
            // meaningful for velocities of a finished step; recompute the
            // static part and keep the pressure.
            let p = self.last.pressure;
            let mut s = self.static_fields();
            s.pressure = p;
            self.last = s;
        }
        clock.lap(&mut self.timings.refine);
        self.last_dt = dt;
        self.timings.steps += 1;
        Ok(StepReport { dt, time: self.state.time, resolves, ale_passes, refined, max_speed })
    }

    /// The stop diagnostic: mesh quality and what to try.
    fn unstable(&self, what: &str) -> LabError {
        let qmin = self.geom.quality.iter().cloned().fold(f64::INFINITY, f64::min);
        let ratio = self.geom.edge_length.iter().cloned().fold(0.0, f64::max) / self.initial_mean_edge;
        LabError::Unstable {
            time: self.state.time,
            step: self.state.step,
            message: format!(
                "{what}; minimum triangle quality {qmin:.3}, longest edge {ratio:.2}× the initial mean edge. \
                 Try: a smaller dt_max or cfl, stabilization ≥ 1, regularize_mesh > 0, refine_ratio ≈ 1.6, \
                 a finite c_saturation, or a prepared (remeshed) input"
            ),
        }
    }

    // Crate-internal access for the ALE and refinement passes.
    pub(crate) fn parts_mut(&mut self) -> (&mut State, &mut Connectivity, &mut Geometry, &SimulationConfig) {
        (&mut self.state, &mut self.conn, &mut self.geom, &self.config)
    }

    /// Called after a topology change: rebuilds the operator pattern and drops
    /// the symbolic analyses.
    pub(crate) fn topology_changed(&mut self) {
        self.solver.invalidate();
        self.diffusion = Diffusion::default();
    }

    /// Mean distance to `axis` (through the centroid) of the vertices within
    /// `width/2` of the equatorial plane normal to it (furrow radius).
    pub fn furrow_radius(&self, axis: [f64; 3], width: f64) -> f64 {
        let l = norm(axis);
        if l <= 0.0 {
            return f64::NAN;
        }
        let a = scale(axis, 1.0 / l);
        let c = centroid(&self.geom, &self.state.positions);
        let (mut sum, mut count) = (0.0, 0usize);
        for x in &self.state.positions {
            let d = sub(*x, c);
            let h = dot(d, a);
            if h.abs() <= 0.5 * width {
                sum += norm(sub(d, scale(a, h)));
                count += 1;
            }
        }
        if count == 0 { f64::NAN } else { sum / count as f64 }
    }
}

/// Seconds spent in each phase of the steps (for benchmarks and the log).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PhaseTimings {
    /// Steps measured.
    pub steps: u64,
    /// Force densities and right-hand sides.
    pub forces: f64,
    /// Operator set-up.
    pub assemble: f64,
    /// Factorisations and solves of the velocity operator, pressure.
    pub solve: f64,
    /// Material move and the geometry of the moved surface.
    pub geometry: f64,
    /// Diffusion, turnover, remodelling, when no ALE pass runs (with ALE
    /// they run beside its first pass and count there).
    pub regulator: f64,
    /// ALE regularisation (and, beside its first pass, the regulator update).
    pub ale: f64,
    /// Adaptive refinement.
    pub refine: f64,
}

impl PhaseTimings {
    /// `(phase, seconds)` in order.
    pub fn phases(&self) -> [(&'static str, f64); 7] {
        [
            ("forces", self.forces),
            ("assemble", self.assemble),
            ("solve", self.solve),
            ("geometry", self.geometry),
            ("regulator", self.regulator),
            ("ale", self.ale),
            ("refine", self.refine),
        ]
    }
}

struct PhaseClock(std::time::Instant);

impl PhaseClock {
    fn start() -> Self {
        Self(std::time::Instant::now())
    }
    fn lap(&mut self, into: &mut f64) {
        let now = std::time::Instant::now();
        *into += (now - self.0).as_secs_f64();
        self.0 = now;
    }
}

/// What the diffusion solves keep between steps: the factorisation used
/// when the conjugate gradients do not converge, and the last change
/// `c⁺ − c` of the solve (the next one starts from `c` plus it: the change
/// varies slowly from step to step, so the start is closer than `c`).
#[derive(Debug, Default)]
struct Diffusion {
    factor: Option<Cholesky>,
    change: Vec<f64>,
}

/// The regulator update of a step on the moved geometry: implicit,
/// mass-conserving diffusion `(M − Δt D W) c⁺ = M c`, exact linear
/// turnover toward `c_eq`, and Maxwell remodelling of the reference
/// (rest lengths, rest areas, `C0`) toward the current shape.
fn regulate(
    params: &ConstitutiveParams,
    geom: &Geometry,
    state: &mut State,
    diffusion: &mut Diffusion,
    dt: f64,
) -> Result<(), LabError> {
    let d = params.d_chem;
    if d > 0.0 {
        let (w, mass, n) = (&geom.w, &geom.vertex_area, state.c.len());
        let b: Vec<f64> = state.c.iter().zip(mass).map(|(c, a)| c * a).collect();
        let mut x: Vec<f64> = if diffusion.change.len() == n {
            state.c.iter().zip(&diffusion.change).map(|(c, dc)| c + dc).collect()
        } else {
            state.c.clone()
        };
        if operator::screened_cg(w, mass, -dt * d, &b, &mut x, DIFFUSION_TOLERANCE, 200).is_none() {
            let a = mass_plus_stiffness(w, mass, 1.0, -dt * d);
            let chol = operator::factor(diffusion.factor.as_ref(), &a)?;
            x.copy_from_slice(&b);
            chol.solve_in_place(&mut x);
            diffusion.factor = Some(chol);
        }
        diffusion.change = x.iter().zip(&state.c).map(|(x, c)| x - c).collect();
        for (c, v) in state.c.iter_mut().zip(x) {
            *c = v.max(0.0);
        }
    }
    if params.k_turn > 0.0 {
        let decay = (-params.k_turn * dt).exp();
        for (c, &ceq) in state.c.iter_mut().zip(&state.c_eq) {
            *c = (ceq + (*c - ceq) * decay).max(0.0);
        }
    }
    if params.tau_remodel.is_finite() {
        let r = (-dt / params.tau_remodel).exp();
        for (l0, &l) in state.rest_length.iter_mut().zip(&geom.edge_length) {
            *l0 = l + (*l0 - l) * r;
        }
        for (a0, &a) in state.rest_area.iter_mut().zip(&geom.face_area) {
            *a0 = a + (*a0 - a) * r;
        }
        if let Some(c0) = state.c0_field.as_mut() {
            for (c, &h) in c0.iter_mut().zip(&geom.mean_curvature) {
                *c = 2.0 * h + (*c - 2.0 * h) * r;
            }
        }
    }
    Ok(())
}

/// The larger of `a` and `b`, NaN when either is (`f64::max` drops a NaN,
/// which would hide a non-finite velocity from the stop check).
fn max_or_nan(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

/// Area-weighted centroid of the vertices.
pub fn centroid(g: &Geometry, x: &[[f64; 3]]) -> [f64; 3] {
    let mut c = [0.0; 3];
    let mut w = 0.0;
    for (p, &a) in x.iter().zip(&g.vertex_area) {
        c = add(c, scale(*p, a));
        w += a;
    }
    if w > 0.0 { scale(c, 1.0 / w) } else { c }
}

/// The curvature-memory field: `(M − ℓ_s² W) C0 = M · 2H0`.
pub fn reference_curvature(g: &Geometry, smoothing_length: f64) -> Result<Vec<f64>, LabError> {
    let two_h: Vec<f64> = g.mean_curvature.iter().map(|h| 2.0 * h).collect();
    if smoothing_length <= 0.0 {
        return Ok(two_h);
    }
    let a = mass_plus_stiffness(&g.w, &g.vertex_area, 1.0, -smoothing_length * smoothing_length);
    let chol = operator::factor(None, &a)?;
    let mut b: Vec<f64> = two_h.iter().zip(&g.vertex_area).map(|(h, a)| h * a).collect();
    chol.solve_in_place(&mut b);
    Ok(b)
}

fn check_field(name: &str, f: &[f64], n: usize) -> Result<(), LabError> {
    if f.len() != n {
        return Err(LabError::InvalidParameter {
            field: name.into(),
            message: format!("has {} values for {} vertices", f.len(), n),
        });
    }
    if let Some(i) = f.iter().position(|v| !v.is_finite() || *v < 0.0) {
        return Err(LabError::InvalidParameter {
            field: name.into(),
            message: format!("value {} at vertex {i} is not a finite density ≥ 0", f[i]),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::max_or_nan;

    #[test]
    fn the_largest_speed_keeps_a_nan() {
        let fold = |v: &[f64]| v.iter().fold(0.0, |m, &x| max_or_nan(m, x));
        assert_eq!(fold(&[0.5, 2.0, 1.0]), 2.0);
        assert_eq!(fold(&[0.5, f64::INFINITY, 1.0]), f64::INFINITY);
        assert!(fold(&[0.5, f64::NAN, 1.0]).is_nan(), "f64::max would give 1.0");
        assert!(fold(&[f64::NAN, 3.0]).is_nan());
    }
}
