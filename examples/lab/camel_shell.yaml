# A real, non-manifold camel frame prepared for simulation (repair, ACVD
# remesh to 2,562 vertices, relaxation, R_eq = 1), held by a passive shell
# with curvature memory and no surface tension: force-free at t = 0, it
# stays at rest for one time unit. (Beyond t ≈ 1 a mode at the sharpest,
# under-resolved vertices, the ear tips, grows; see "What is not there yet"
# in the README.)
exp_name: camel_shell
mesh: ../Mesh_models/scene1/model_1.obj
prepare: {target_vertices: 2562, remesh: acvd}
params: {preset: cell_passive, gamma_0: 0.0}
# The exact input curvature as the reference (no smoothing): force-free at t = 0.
config: {curvature_memory_smoothing: 0.0}
total_time: 1.0
dt_max: 0.01
save_every: 10
save_formats: [vtp]
