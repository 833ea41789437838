# A contractile cortex on an elongated cell: a myosin cap on one pole and
# the viscoelastic cell shell (cell_contraction = cortical_contraction +
# CELL_SHELL). The ellipsoid is rescaled to R_eq = 1 by prepare_mesh.
exp_name: cell_contraction
mesh: {ellipsoid: {subdivisions: 4, axes: [1.3, 1.0, 0.85]}}
prepare: {remesh: none}
params: cell_contraction
c0: {gaussian_cap: {center: [1.2, 0.0, 0.0], width: 0.5, amplitude: 1.0, background: 0.2}}
total_time: 1.0
dt_max: 0.01
save_every: 10
save_formats: [obj, vtp]
