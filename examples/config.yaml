# dynmesh run --config examples/config.yaml
# The spec's config format. Data.path_str resolves against this file's folder;
# results go to Results/ beside it (examples/Results/scene1/...).
# The spec's Functional_Map section is not implemented yet in this version.
Data:
  path_str: './Mesh_models'

Basic_Geometry:
  compute_basicGeo: True
  plot_basicGeo: True
  metrics: 'all'

Reeb_Graph:
  compute_reeb: True
  time_graph_analysis: True
  reeb_scalar: 'geodesic'
  bins: 30
  scalar_args:
    vertex_ref_index: [4896]

Graph_similarity:
    graph_sim: True
    graph_metrics: all
