# dynmesh run --config examples/config.yaml
# The spec's config format. Data.path_str resolves against this file's folder;
# results go to Results/ beside it (examples/Results/scene1/...).
Data:
  path_str: './Mesh_models'

Basic_Geometry:
  compute_basicGeo: True
  plot_basicGeo: True
  metrics: 'all'

Functional_Map:
  matrix_tranformation: True
  diagonal_analysis: True
  isometric_analysis: True
  compute_physic_fields: True
  k_eigenfunctions: 20
  k_eigenvalues: 100
  descriptor: '0.6*WKS + 0.4*MKS'
  landmarks: 'auto'
  fm_params:
    symmetry_mode: 'landmarks+orientation+extrinsic'
    subsample_step: 4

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
