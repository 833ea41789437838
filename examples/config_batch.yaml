# dynmesh run --batch --config examples/config_batch.yaml
# One block of parameters per scene folder under Data.path_str.
Data:
  path_str: './Mesh_models'

scene1:
  Basic_Geometry:
    compute_basicGeo: True
    plot_basicGeo: True
    metrics: ['volume', 'sphericity', 'convexity', 'topology', 'center_mass']
