# dynmesh run --config examples/config.yaml
# The spec's config format. Data.path_str resolves against this file's folder;
# results go to Results/ beside it (examples/Results/scene1/Basic_Geometry/).
Data:
  path_str: './Mesh_models'

Basic_Geometry:
  compute_basicGeo: True
  plot_basicGeo: True
  metrics: 'all'
