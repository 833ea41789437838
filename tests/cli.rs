//! End-to-end tests of the local CLI: `dynmesh run --config`,
//! `dynmesh convert` and `dynmesh lab run`, run as the built binary on temporary copies of the
//! bundled camel frames. The binaries are built by `cargo build --bins`
//! (the test command does it first).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `target/<profile>/` of this test executable.
fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent().and_then(|d| d.parent()).expect("target/<profile>/deps").to_path_buf()
}

fn dynmesh() -> Command {
    let bin = bin_dir().join("dynmesh");
    assert!(bin.exists(), "{} is missing: run `cargo build --bins` first (scripts/test.sh does)", bin.display());
    Command::new(bin)
}

fn camel(i: usize) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../examples/Mesh_models/scene1/model_{i}.obj"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A data tree `<tmp>/Mesh_models/<scene>/` with the given camel frames under the given names.
fn tree(scenes: &[(&str, &[(usize, &str)])]) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for (scene, frames) in scenes {
        let dir = d.path().join("Mesh_models").join(scene);
        std::fs::create_dir_all(&dir).unwrap();
        for (i, name) in *frames {
            std::fs::copy(camel(*i), dir.join(name)).unwrap();
        }
    }
    d
}

const CONFIG: &str = "Data:\n  path_str: './Mesh_models'\n\nBasic_Geometry:\n  compute_basicGeo: True\n  plot_basicGeo: True\n  metrics: 'all'\n";

const ALL_COLUMNS: &str = "frame,n_vertices,n_faces,area,volume,is_watertight,sphericity,convexity,cm_x,cm_y,cm_z,cm_displacement,\
mean_gaussian_curvature,mean_abs_gaussian_curvature,total_abs_gaussian_curvature,gaussian_curvature_std,\
mean_mean_curvature,mean_abs_mean_curvature,willmore_energy,euler_number,genus,n_boundary_edges,n_components,\
bbox_dx,bbox_dy,bbox_dz,bbox_diagonal,elongation,flatness,surface_to_volume,radius_of_gyration";

fn read_csv(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines().map(|l| l.split(',').map(str::to_string).collect()).collect()
}

fn count_prefix(path: &Path, prefix: &str) -> usize {
    std::fs::read_to_string(path).unwrap().lines().filter(|l| l.starts_with(prefix)).count()
}

#[test]
fn run_writes_the_spec_table_and_plot_in_natural_frame_order() {
    let d = tree(&[("scene1", &[(2, "model_2.obj"), (5, "model_10.obj"), (0, "model_1.obj")])]);
    std::fs::write(d.path().join("config.yaml"), CONFIG).unwrap();
    let o = dynmesh().arg("run").arg("--config").arg(d.path().join("config.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let dir = d.path().join("Results/scene1/Basic_Geometry");
    let rows = read_csv(&dir.join("features_computed.csv"));
    assert_eq!(rows[0].join(","), ALL_COLUMNS);
    let frames: Vec<&str> = rows[1..].iter().map(|r| r[0].as_str()).collect();
    assert_eq!(frames, ["model_1.obj", "model_2.obj", "model_10.obj"]);
    // n_vertices / n_faces are the files' own counts (nothing welded or dropped).
    for (row, src) in rows[1..].iter().zip([0, 2, 5]) {
        assert_eq!(row[1].parse::<usize>().unwrap(), count_prefix(&camel(src), "v "));
        assert_eq!(row[2].parse::<usize>().unwrap(), count_prefix(&camel(src), "f "));
    }
    // Frames 2 and 5 of the camel are closed manifolds of genus 0; frame 0 is not.
    let col = |name: &str| rows[0].iter().position(|c| c == name).unwrap();
    assert_eq!(rows[1][col("is_watertight")], "False");
    assert_eq!(rows[1][col("genus")].to_lowercase(), "nan");
    for r in &rows[2..] {
        assert_eq!(r[col("is_watertight")], "True");
        assert_eq!(r[col("genus")].parse::<f64>().unwrap(), 0.0);
        assert_eq!(r[col("euler_number")], "2");
    }
    assert_eq!(rows[1][col("cm_displacement")].parse::<f64>().unwrap(), 0.0);
    assert!(rows[2][col("cm_displacement")].parse::<f64>().unwrap() > 0.0);
    let png = std::fs::read(dir.join("mesh_evolution_summary.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn a_bad_frame_fails_its_scene_but_keeps_every_other_result() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj")]), ("scene2", &[(3, "model_0.obj"), (4, "model_2.obj")])]);
    std::fs::write(d.path().join("Mesh_models/scene2/model_1.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n").unwrap();
    std::fs::write(d.path().join("config.yaml"), CONFIG).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("config.yaml")).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("model_1.obj:4"), "the error names the file and line: {err}");
    let good = read_csv(&d.path().join("Results/scene1/Basic_Geometry/features_computed.csv"));
    assert_eq!(good.len(), 3);
    let partial = read_csv(&d.path().join("Results/scene2/Basic_Geometry/features_computed.csv"));
    let frames: Vec<&str> = partial[1..].iter().map(|r| r[0].as_str()).collect();
    assert_eq!(frames, ["model_0.obj", "model_2.obj"]);
    // The frame after the missing one has no predecessor to move from.
    let c = partial[0].iter().position(|c| c == "cm_displacement").unwrap();
    assert_eq!(partial[2][c].to_lowercase(), "nan");
}

#[test]
fn config_errors_name_the_key_and_exit_non_zero() {
    let d = tree(&[("scene1", &[(0, "model_0.obj")])]);
    for (yaml, needle) in [
        ("Data: {path_str: './Mesh_models'}\nBasic_Geometry: {compute_basicGeo: True, metrics: ['area', 'volumes']}\n", "Basic_Geometry.metrics[1]"),
        ("Data: {path_str: './Mesh_models'}\nBasic_Geometry: {compute_basicGeo: maybe}\n", "Basic_Geometry.compute_basicGeo"),
        ("Data: {path_str: './nowhere'}\n", "Data.path_str"),
        ("Data: {path_str: './Mesh_models'}\nFunctional_Map: {matrix_tranformation: True, descriptor: '0.7*WKS + 0.3*MSK'}\n", "Functional_Map.descriptor"),
    ] {
        std::fs::write(d.path().join("bad.yaml"), yaml).unwrap();
        let o = dynmesh().args(["run", "--config"]).arg(d.path().join("bad.yaml")).output().unwrap();
        assert!(!o.status.success());
        assert!(stderr(&o).contains(needle), "{needle}: {}", stderr(&o));
    }
    assert!(!d.path().join("Results").exists(), "nothing is written for a bad config");
}

#[test]
fn out_flag_and_metric_subset_and_batch_form() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj")]), ("scene2", &[(2, "model_0.obj")])]);
    let batch = "Data:\n  path_str: './Mesh_models'\nscene1:\n  Basic_Geometry:\n    compute_basicGeo: True\n    metrics: ['volume', 'n_faces']\nscene2:\n  Basic_Geometry:\n    compute_basicGeo: True\n    plot_basicGeo: True\n    metrics: ['topology']\n";
    std::fs::write(d.path().join("batch.yaml"), batch).unwrap();
    let out = d.path().join("elsewhere");
    let o = dynmesh().args(["run", "--batch", "--config"]).arg(d.path().join("batch.yaml")).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let s1 = read_csv(&out.join("scene1/Basic_Geometry/features_computed.csv"));
    assert_eq!(s1[0], ["frame", "n_faces", "volume", "is_watertight"]);
    assert!(!out.join("scene1/Basic_Geometry/mesh_evolution_summary.png").exists());
    let s2 = read_csv(&out.join("scene2/Basic_Geometry/features_computed.csv"));
    assert_eq!(s2[0], ["frame", "euler_number", "genus", "n_boundary_edges", "n_components"]);
    assert!(out.join("scene2/Basic_Geometry/mesh_evolution_summary.png").exists());
}

#[test]
fn convert_turns_mat_meshes_into_obj_and_image_stacks_into_tiff() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../core/meshio/tests/fixtures");
    let d = tempfile::tempdir().unwrap();
    let src = d.path().join("mats");
    std::fs::create_dir_all(&src).unwrap();
    for f in ["v73_surface_gzip.mat", "v5_surface.mat", "image_u8_v5.mat"] {
        std::fs::copy(fixtures.join(f), src.join(f)).unwrap();
    }
    std::fs::write(src.join("broken.mat"), b"MATLAB 5.0 MAT-file, but nothing after").unwrap();
    let out = d.path().join("converted");
    let o = dynmesh().arg("convert").arg(&src).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "a broken file makes the exit non-zero: {}", stderr(&o));
    assert!(stderr(&o).contains("broken.mat"), "{}", stderr(&o));
    for f in ["v73_surface_gzip.obj", "v5_surface.obj", "image_u8_v5.tiff"] {
        assert!(out.join(f).exists(), "{f} missing: {}", stderr(&o));
    }
    // The converted mesh reads back with the same connectivity as the .mat.
    let from_mat = dynmesh_meshio::read_mesh(&src.join("v73_surface_gzip.mat")).unwrap();
    let from_obj = dynmesh_meshio::read_mesh(&out.join("v73_surface_gzip.obj")).unwrap();
    assert_eq!(from_mat, from_obj);
}

const REEB_CONFIG: &str = "Data:\n  path_str: './Mesh_models'\n\nReeb_Graph:\n  compute_reeb: True\n  time_graph_analysis: True\n  reeb_scalar: 'geodesic'\n  bins: 30\n  scalar_args:\n    vertex_ref_index: [4896]\n\nGraph_similarity:\n    graph_sim: True\n    graph_metrics: all\n";

#[test]
fn reeb_run_writes_graphs_fields_time_analysis_and_similarity() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj"), (2, "model_2.obj")])]);
    std::fs::write(d.path().join("config.yaml"), REEB_CONFIG).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("config.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let scene = d.path().join("Results/scene1");
    for i in 0..3 {
        let json = std::fs::read_to_string(scene.join(format!("Reeb_Graphs/Reeb_T{i:04}.json"))).unwrap();
        assert!(json.contains("\"f_value\"") && json.contains("\"vertices\""), "{json:.200}");
        let npy = std::fs::read(scene.join(format!("Reeb_Graphs/Scalar_T{i:04}.npy"))).unwrap();
        assert_eq!(&npy[..6], b"\x93NUMPY");
        // One float64 per vertex of the frame.
        let header_len = u16::from_le_bytes([npy[8], npy[9]]) as usize;
        assert_eq!((npy.len() - 10 - header_len) / 8, count_prefix(&camel(i), "v "));
    }
    let time = read_csv(&scene.join("Graph_time_analysis/graph_time_analysis.csv"));
    assert_eq!(time.len(), 4);
    for c in ["n_nodes", "n_edges", "betti_1", "lcc_diameter", "wasserstein_distance", "spectral_laplacian_distance", "graph_edit_distance", "ged_exact"] {
        assert!(time[0].iter().any(|h| h == c), "{c} missing in {:?}", time[0]);
    }
    for p in ["structure.png", "distances.png", "cycles_diameter.png"] {
        assert!(scene.join("Graph_time_analysis").join(p).exists(), "{p}");
    }
    let sim = read_csv(&scene.join("Graph_analysis/graph_similarity.csv"));
    assert_eq!(sim.len(), 3, "one row per consecutive pair");
    for c in [
        "degree_wasserstein",
        "spectral_laplacian",
        "interleaving_distance",
        "labeled_interleaving_distance",
        "function_distortion_distance",
        "branch_decomposition_distance",
        "extended_persistence_bottleneck",
    ] {
        assert!(sim[0].iter().any(|h| h == c), "{c} missing in {:?}", sim[0]);
    }
    assert!(scene.join("Graph_analysis/graph_similarity.png").exists());

    // The same analysis run on the folder of graphs gives the same table.
    let again = d.path().join("again");
    let o = dynmesh().args(["reeb", "analyze"]).arg(scene.join("Reeb_Graphs")).arg("--out").arg(&again).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read_to_string(again.join("graph_time_analysis.csv")).unwrap();
    let b = std::fs::read_to_string(scene.join("Graph_time_analysis/graph_time_analysis.csv")).unwrap();
    assert_eq!(a.lines().skip(1).map(|l| l.split_once(',').map(|x| x.1).unwrap_or("")).collect::<Vec<_>>(),
               b.lines().skip(1).map(|l| l.split_once(',').map(|x| x.1).unwrap_or("")).collect::<Vec<_>>());
}

#[test]
fn reeb_parameter_errors_name_the_parameter() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj")])]);
    for (args, needle) in [
        ("reeb_scalar: 'geodesic'\n  vertex_ref_index: [7000]", "vertex_ref_index"),
        ("reeb_scalar: 'no_such_field'", "no_such_field"),
        ("reeb_scalar: 'harmonic'\n  source_idx: 'somewhere'", "Reeb_Graph.source_idx"),
        ("reeb_scalar: 'geodesic'\n  bins: 0", "Reeb_Graph.bins"),
        ("reeb_scalar: 'geodesic'\n  source_follow: 'map'", "FMV_T0001_T0000.npy"),
        ("reeb_scalar: 'normal_displacement'", "FMV_T0001_T0000.npy"),
    ] {
        let yaml = format!("Data: {{path_str: './Mesh_models'}}\nReeb_Graph:\n  compute_reeb: True\n  {args}\n");
        std::fs::write(d.path().join("bad.yaml"), &yaml).unwrap();
        let o = dynmesh().args(["run", "--config"]).arg(d.path().join("bad.yaml")).output().unwrap();
        assert!(!o.status.success(), "{yaml}");
        assert!(stderr(&o).contains(needle), "{needle}: {}", stderr(&o));
    }
}

/// Frame 0: an icosphere; frame 1: the same sphere inflated by 5 % with its
/// vertices shuffled, and the point-to-point map between them in the spec's
/// `Transform_Matrices/FMV_T0001_T0000.npy`. Returns (tree, perm) where new
/// vertex j is old vertex perm[j].
fn mapped_spheres() -> (tempfile::TempDir, Vec<u32>) {
    let d = tempfile::tempdir().unwrap();
    let s = dynmesh_mesh::shapes::icosphere(3, 1.0);
    let n = s.n_vertices() as u32;
    let perm: Vec<u32> = (0..n).map(|j| (j * 7 + 3) % n).collect();
    let mut inverse = vec![0u32; n as usize];
    for (j, &o) in perm.iter().enumerate() {
        inverse[o as usize] = j as u32;
    }
    let moved = dynmesh_mesh::TriMesh::new(
        perm.iter().map(|&o| s.vertices()[o as usize].map(|c| c * 1.05)).collect(),
        s.faces().iter().map(|f| f.map(|v| inverse[v as usize])).collect(),
    )
    .unwrap();
    let scene = d.path().join("Mesh_models/cell");
    std::fs::create_dir_all(&scene).unwrap();
    dynmesh_meshio::write_mesh(&scene.join("t_0.obj"), &s).unwrap();
    dynmesh_meshio::write_mesh(&scene.join("t_1.obj"), &moved).unwrap();
    let maps = d.path().join("Results/cell/Transform_Matrices");
    std::fs::create_dir_all(&maps).unwrap();
    let map: Vec<i64> = perm.iter().map(|&v| i64::from(v)).collect();
    dynmesh_report::npy::write_npy_i64(&maps.join("FMV_T0001_T0000.npy"), &[map.len()], &map).unwrap();
    (d, perm)
}

fn read_field(path: &Path) -> Vec<f64> {
    match dynmesh_report::npy::read_npy(path).unwrap() {
        dynmesh_report::npy::NpyArray::F64 { data, .. } => data,
        other => panic!("{}: {other:?}", path.display()),
    }
}

#[test]
fn source_follow_carries_the_first_frames_vertex_through_the_map() {
    let (d, perm) = mapped_spheres();
    let yaml = "Data: {path_str: './Mesh_models'}\nReeb_Graph:\n  compute_reeb: True\n  reeb_scalar: 'geodesic'\n  geodesic_solver: 'dijkstra'\n  vertex_ref_index: [5]\n  source_follow: 'map'\n  bins: 8\n";
    std::fs::write(d.path().join("c.yaml"), yaml).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let f0 = read_field(&d.path().join("Results/cell/Reeb_Graphs/Scalar_T0000.npy"));
    let f1 = read_field(&d.path().join("Results/cell/Reeb_Graphs/Scalar_T0001.npy"));
    assert_eq!(f0[5], 0.0);
    let carried = perm.iter().position(|&o| o == 5).unwrap();
    assert_ne!(carried, 5);
    assert_eq!(f1[carried], 0.0, "frame 1 starts from the same material point");
    // Same material point, same (scaled) distances.
    for (j, &o) in perm.iter().enumerate() {
        assert!((f1[j] - 1.05 * f0[o as usize]).abs() < 1e-9);
    }
}

#[test]
fn normal_displacement_measures_the_protrusion_through_the_map() {
    let (d, _) = mapped_spheres();
    let yaml = "Data: {path_str: './Mesh_models'}\nReeb_Graph:\n  compute_reeb: True\n  reeb_scalar: 'normal_displacement'\n  bins: 4\n";
    std::fs::write(d.path().join("c.yaml"), yaml).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let f0 = read_field(&d.path().join("Results/cell/Reeb_Graphs/Scalar_T0000.npy"));
    assert!(f0.iter().all(|&v| v == 0.0), "the first frame has no previous one");
    let f1 = read_field(&d.path().join("Results/cell/Reeb_Graphs/Scalar_T0001.npy"));
    for v in f1 {
        assert!((v - 0.05).abs() < 2e-3, "{v}");
    }
}

#[test]
fn a_rerun_never_mixes_in_graphs_of_frames_it_did_not_write() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj"), (2, "model_2.obj")])]);
    std::fs::write(d.path().join("config.yaml"), REEB_CONFIG).unwrap();
    let run = || dynmesh().args(["run", "--config"]).arg(d.path().join("config.yaml")).output().unwrap();
    assert!(run().status.success());
    std::fs::remove_file(d.path().join("Mesh_models/scene1/model_2.obj")).unwrap();
    let o = run();
    assert!(o.status.success(), "{}", stderr(&o));
    let graphs = d.path().join("Results/scene1/Reeb_Graphs");
    assert!(!graphs.join("Reeb_T0002.json").exists() && !graphs.join("Scalar_T0002.npy").exists());
    assert_eq!(read_csv(&d.path().join("Results/scene1/Graph_time_analysis/graph_time_analysis.csv")).len(), 3);
}

/// The `.npy` array at `path` as (shape, f64 values) or (shape, i64 values).
fn npy(path: &Path) -> dynmesh_report::npy::NpyArray {
    dynmesh_report::npy::read_npy(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn obj_vertices(path: &Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().filter(|l| l.starts_with("v ")).count()
}

const FMAP_CONFIG: &str = "Data: {path_str: './Mesh_models'}\nFunctional_Map:\n  matrix_tranformation: True\n  diagonal_analysis: True\n  isometric_analysis: True\n  compute_physic_fields: True\n  k_eigenfunctions: (12, 10)\n  k_eigenvalues: 40\n  descriptor: '0.6*WKS + 0.4*MKS'\n  landmarks: 'auto'\n  fm_params:\n    symmetry_mode: 'landmarks+orientation+extrinsic'\n    subsample_step: 4\n    refine: (4, 5)\n";

#[test]
fn functional_map_run_writes_every_spec_output() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj"), (2, "model_2.obj")])]);
    std::fs::write(d.path().join("c.yaml"), FMAP_CONFIG).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let res = d.path().join("Results/scene1");
    let n: Vec<usize> = (0..3).map(|i| obj_vertices(&d.path().join(format!("Mesh_models/scene1/model_{i}.obj")))).collect();
    for t in 0..2 {
        // C: (k2 + 20) x (k1 + 20) after four ZoomOut steps of 5.
        let c = npy(&res.join(format!("Transform_Matrices/FMC_T{t:04}_T{:04}.npy", t + 1)));
        assert_eq!(c.shape(), [30, 32]);
        let c = c.as_f64().unwrap().to_vec();
        assert!(c.iter().all(|x| x.is_finite()));
        assert!((c[0].abs() - 1.0).abs() < 0.05, "constant function maps to the constant: {}", c[0]);
        let v = npy(&res.join(format!("Transform_Matrices/FMV_T{:04}_T{t:04}.npy", t + 1)));
        assert_eq!(v.shape(), [n[t + 1]]);
        let v = v.as_i64().unwrap();
        assert!(v.iter().all(|&x| x >= 0 && (x as usize) < n[t]));
        let lm = npy(&res.join(format!("Landmarks/landmarks_T{t:04}_T{:04}.npy", t + 1)));
        assert_eq!(lm.shape().len(), 2);
        assert_eq!(lm.shape()[1], 2);
        assert!(lm.shape()[0] >= 4, "auto landmarks kept on an aligned camel pair");
        assert!(res.join(format!("Diagonal_analysis/FMC_T{t:04}_T{:04}.png", t + 1)).exists());
    }
    let table = read_csv(&res.join("Transform_Matrices/functional_maps.csv"));
    assert_eq!(table.len(), 3);
    assert_eq!(table[1][0], "T0000_T0001");
    let diag = read_csv(&res.join("Diagonal_analysis/diagonal_metrics.csv"));
    assert_eq!(diag.len(), 3);
    let mi = diag[0].iter().position(|c| c == "moment_of_inertia").unwrap();
    for row in &diag[1..] {
        let x: f64 = row[mi].parse().unwrap();
        assert!(x > 0.9 && x <= 1.0, "near-isometric camel pairs have near-diagonal maps: {x}");
    }
    assert_eq!(read_csv(&res.join("Isometric_analysis/heatmap_similarity.csv")).len(), 2);
    for i in 0..3 {
        assert!(res.join(format!("Physical_fields/frame_{i:04}.npz")).exists());
    }
    let phys = read_csv(&res.join("Physical_fields/global_physical_metrics.csv"));
    assert_eq!(phys.len(), 3);
    assert!(phys[0].contains(&"p2p_injectivity".to_string()) && phys[0].contains(&"collapsed_faces_fraction".to_string()));
    // Deterministic eigenvector signs and bases: a second run writes the
    // same maps and the same map-similarity table, byte for byte.
    let keep = |rel: &str| std::fs::read(res.join(rel)).unwrap();
    let first: Vec<Vec<u8>> = ["Transform_Matrices/FMC_T0000_T0001.npy", "Transform_Matrices/FMV_T0002_T0001.npy", "Isometric_analysis/heatmap_similarity.csv"]
        .iter()
        .map(|r| keep(r))
        .collect();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    for (r, before) in ["Transform_Matrices/FMC_T0000_T0001.npy", "Transform_Matrices/FMV_T0002_T0001.npy", "Isometric_analysis/heatmap_similarity.csv"].iter().zip(&first) {
        assert_eq!(&keep(r), before, "{r} differs between two runs");
    }
    // The figures can be drawn again from the CSV alone.
    let plots = res.join("Physical_fields/Plots");
    std::fs::remove_dir_all(&plots).unwrap();
    let o = dynmesh().args(["plot", "physical"]).arg(res.join("Physical_fields/global_physical_metrics.csv")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(plots.join("global_physical_metrics.png").exists());
}

#[test]
fn a_shuffled_copy_is_recovered_and_its_map_feeds_the_reeb_options() {
    let d = tempfile::tempdir().unwrap();
    let mesh = dynmesh_meshio::read_mesh(&camel(0)).unwrap();
    let n = mesh.n_vertices() as u32;
    let perm: Vec<u32> = (0..n).map(|j| (j * 7919 + 13) % n).collect();
    let mut inverse = vec![0u32; n as usize];
    for (j, &o) in perm.iter().enumerate() {
        inverse[o as usize] = j as u32;
    }
    let shuffled = dynmesh_mesh::TriMesh::new(
        perm.iter().map(|&o| mesh.vertices()[o as usize]).collect(),
        mesh.faces().iter().map(|f| f.map(|v| inverse[v as usize])).collect(),
    )
    .unwrap();
    let scene = d.path().join("Mesh_models/camel");
    std::fs::create_dir_all(&scene).unwrap();
    dynmesh_meshio::write_mesh(&scene.join("t_0.obj"), &mesh).unwrap();
    dynmesh_meshio::write_mesh(&scene.join("t_1.obj"), &shuffled).unwrap();
    let yaml = "Data: {path_str: './Mesh_models'}\nFunctional_Map:\n  matrix_tranformation: True\n  k_eigenfunctions: 20\n  descriptor: '0.6*WKS + 0.4*MKS'\n  fm_params: {symmetry_mode: 'orientation+extrinsic'}\nReeb_Graph:\n  compute_reeb: True\n  reeb_scalar: 'normal_displacement'\n  bins: 4\n";
    std::fs::write(d.path().join("c.yaml"), yaml).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let v = npy(&d.path().join("Results/camel/Transform_Matrices/FMV_T0001_T0000.npy"));
    let v = v.as_i64().unwrap();
    let exact = v.iter().zip(&perm).filter(|(a, b)| **a == i64::from(**b)).count();
    assert!(exact as f64 > 0.99 * f64::from(n), "{exact} of {n} vertices matched exactly");
    // The Reeb stage ran after the map and read it: no displacement where the map is exact.
    let f1 = read_field(&d.path().join("Results/camel/Reeb_Graphs/Scalar_T0001.npy"));
    let zero = f1.iter().filter(|x| x.abs() < 1e-12).count();
    assert!(zero >= exact, "{zero} zero displacements, {exact} exact matches");
}

#[test]
fn a_bad_frame_fails_only_the_pairs_it_belongs_to() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj"), (2, "model_2.obj")])]);
    std::fs::write(d.path().join("Mesh_models/scene1/model_3.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n").unwrap();
    let yaml = "Data: {path_str: './Mesh_models'}\nFunctional_Map:\n  matrix_tranformation: True\n  diagonal_analysis: True\n  k_eigenfunctions: 10\n  k_eigenvalues: 20\n  fm_params: {refine: none}\n";
    std::fs::write(d.path().join("c.yaml"), yaml).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("model_3.obj:4"), "the error names the file and line: {}", stderr(&o));
    let maps = d.path().join("Results/scene1/Transform_Matrices");
    assert!(maps.join("FMC_T0000_T0001.npy").exists() && maps.join("FMC_T0001_T0002.npy").exists());
    assert!(!maps.join("FMC_T0002_T0003.npy").exists());
    assert_eq!(read_csv(&maps.join("functional_maps.csv")).len(), 3);
    assert_eq!(npy(&maps.join("FMC_T0000_T0001.npy")).shape(), [10, 10], "refine: none keeps the fitted size");
    assert_eq!(read_csv(&d.path().join("Results/scene1/Diagonal_analysis/diagonal_metrics.csv")).len(), 3);
}

#[test]
fn precomputed_landmarks_are_read_from_the_results_folder_and_used() {
    let d = tree(&[("scene1", &[(0, "model_0.obj"), (1, "model_1.obj"), (2, "model_2.obj")])]);
    let results = d.path().join("Results/scene1");
    std::fs::create_dir_all(&results).unwrap();
    let landmarks = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/landmarks/landmark.npy");
    std::fs::copy(&landmarks, results.join("landmark.npy")).unwrap();
    let yaml = "Data: {path_str: './Mesh_models'}\nFunctional_Map:\n  matrix_tranformation: True\n  k_eigenfunctions: (10,10)\n  k_eigenvalues: 30\n  descriptor: 'WKS+HKS'\n  landmarks: 'precomputed'\n  fm_params: {refine: none, subsample_step: 5}\n";
    std::fs::write(d.path().join("c.yaml"), yaml).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // The object array (9 transformations x 17 pairs) as the int64 copy has it.
    let expected = npy(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/landmarks/landmark_int64.npy"));
    assert_eq!(expected.shape(), [9, 17, 2]);
    let expected = expected.as_i64().unwrap();
    for t in 0..2 {
        let used = npy(&results.join(format!("Landmarks/landmarks_T{t:04}_T{:04}.npy", t + 1)));
        assert_eq!(used.shape(), [17, 2]);
        assert_eq!(used.as_i64().unwrap(), &expected[t * 34..(t + 1) * 34]);
    }
    let table = read_csv(&results.join("Transform_Matrices/functional_maps.csv"));
    let c = table[0].iter().position(|c| c == "n_landmarks").unwrap();
    assert_eq!(table[1][c], "17");
    // Without the file the run stops with an error naming it.
    std::fs::remove_file(results.join("landmark.npy")).unwrap();
    let o = dynmesh().args(["run", "--config"]).arg(d.path().join("c.yaml")).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("landmark.npy"), "{}", stderr(&o));
}

const TINY_EXPERIMENT: &str = "exp_name: tiny\nmesh: {icosphere: {subdivisions: 2}}\nparams: passive_relaxation\ntotal_time: 0.05\ndt_max: 0.01\nsave_formats: [obj, vtp]\n";

/// The `Experiment_*` folders of `root`, sorted.
fn run_folders(root: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("Experiment_"))
        .collect();
    v.sort();
    v
}

#[test]
fn lab_run_writes_the_experiment_folder() {
    let d = tempfile::tempdir().unwrap();
    let exp = d.path().join("tiny.yaml");
    std::fs::write(&exp, TINY_EXPERIMENT).unwrap();
    let out = d.path().join("lab");
    let o = dynmesh().args(["lab", "run"]).arg(&exp).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let runs = run_folders(&out);
    assert_eq!(runs.len(), 1, "{runs:?}");
    assert!(runs[0].file_name().unwrap().to_string_lossy().starts_with("Experiment_001_"));
    let exp_dir = runs[0].join("tiny");
    // the last line names the experiment folder
    assert_eq!(stderr(&o).lines().last().unwrap(), exp_dir.display().to_string());
    // frame 0 and one per step (save_every 1, 5 steps of dt_max)
    for k in 0..6 {
        for ext in ["obj", "vtp"] {
            assert!(exp_dir.join(format!("frame_{k:04}.{ext}")).is_file(), "frame {k} {ext}");
        }
        assert!(exp_dir.join(format!("frame_{k:04}_fields.npz")).is_file(), "side-car {k}");
    }
    assert!(!exp_dir.join("frame_0006.obj").exists());
    assert_eq!(obj_vertices(&exp_dir.join("frame_0005.obj")), 162);
    let metrics = read_csv(&exp_dir.join("metrics.csv"));
    assert_eq!(metrics.len(), 7);
    assert_eq!(metrics[0][..5], ["Time", "Step", "dt", "Area", "Volume"]);
    assert_eq!(metrics[6][0].parse::<f64>().unwrap(), 0.05);
    let params = std::fs::read_to_string(exp_dir.join("params.json")).unwrap();
    assert!(params.contains("\"interrupted_by_user\": false"), "{params}");
    assert!(params.contains("\"status\": \"completed\""), "{params}");
    for log in [runs[0].join("log_output.txt"), exp_dir.join("log_output.txt")] {
        let text = std::fs::read_to_string(&log).unwrap();
        assert!(text.contains("completed: 5 steps"), "{}: {text}", log.display());
    }
    // a second run gets the next number; without --out the file's
    // output_root (default Results/Virtual_lab) is relative to the working directory
    let o = dynmesh().args(["lab", "run"]).arg(&exp).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let runs = run_folders(&out);
    assert_eq!(runs.len(), 2);
    assert!(runs[1].file_name().unwrap().to_string_lossy().starts_with("Experiment_002_"));
    let o = dynmesh().args(["lab", "run", "tiny.yaml"]).current_dir(d.path()).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(run_folders(&d.path().join("Results/Virtual_lab")).len(), 1);
}

#[test]
fn lab_run_of_a_bad_experiment_names_the_file_and_the_key_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("lab");
    for (yaml, needle) in [
        ("mesh: {icosphere: {subdivisions: 2}}\ntotal_time: soon\n", "total_time"),
        ("mesh: {icosphere: {subdivisions: 2}}\nsave_formats: [gif]\n", "save_formats"),
        ("mesh: {icosphere: {subdivisions: 2}}\nwobble: 1\n", "wobble"),
        ("mesh: {icosphere: {subdivisions: 2}}\nc0: {gaussian_cap: {width: wide}}\n", "c0.gaussian_cap.width"),
        ("total_time: 1\n", "mesh"),
        ("mesh: {icosphere: {subdivisions: 2}}\nparams: no_such_preset\n", "no_such_preset"),
        ("mesh: missing.obj\n", "missing.obj"),
    ] {
        let exp = d.path().join("bad.yaml");
        std::fs::write(&exp, yaml).unwrap();
        let o = dynmesh().args(["lab", "run"]).arg(&exp).arg("--out").arg(&out).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{yaml}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains("bad.yaml") && err.contains(needle), "{needle}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{yaml}: a bad experiment must not create the output folder");
    }
    let o = dynmesh().args(["lab", "run"]).arg(d.path().join("nowhere.yaml")).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("nowhere.yaml"), "{}", stderr(&o));
}
