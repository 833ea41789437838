"""Reeb graphs through the daemon with the spec's run_pipeline keywords:
graphs load in networkx, fields in numpy, and the time analysis and graph
similarity tables come back as tables."""

from __future__ import annotations

import io
import math

import networkx as nx
import numpy as np
import pytest

from dynmesh import DynmeshError, MetricRowEvent

from conftest import EXAMPLE_SCENE, N_FRAMES, obj_vertex_count

TIMEOUT = 180


@pytest.fixture(scope="module")
def reeb_session(daemon, root):
    import os

    from dynmesh import Client

    old = os.getcwd()
    os.chdir(root)
    try:
        with Client(daemon) as c:
            s = c.run_pipeline(
                path_str="Mesh_models",
                compute_basicGeo=False,
                out_dir=root / "out_reeb",
                compute_reeb=True,
                time_graph_analysis=True,
                reeb_scalar="geodesic",
                bins=30,
                vertex_ref_index=[4896],
                graph_sim=True,
                graph_metrics="all",
            )
            events = list(s.watch(from_seq=0, timeout=TIMEOUT))
            assert s.wait(timeout=TIMEOUT) == "COMPLETED", s.error
            yield c, s, events
    finally:
        os.chdir(old)


def test_graphs_load_in_networkx_with_their_attributes(reeb_session):
    _, s, _ = reeb_session
    graphs = s.reeb_graphs()
    assert len(graphs) == N_FRAMES
    for i, g in enumerate(graphs):
        assert isinstance(g, nx.MultiGraph)
        assert g.number_of_nodes() > 1
        n_vertices = obj_vertex_count(EXAMPLE_SCENE / f"model_{i}.obj")
        covered = set()
        for _, data in g.nodes(data=True):
            assert {"pos", "bin", "f_value", "n_vertices", "vertices"} <= set(data)
            assert len(data["pos"]) == 3
            assert 0 <= data["bin"] < 30
            assert data["n_vertices"] == len(data["vertices"])
            covered.update(data["vertices"])
        # Binned mode: every vertex belongs to exactly one node.
        assert sum(d["n_vertices"] for _, d in g.nodes(data=True)) == len(covered) == n_vertices


def test_fields_load_in_numpy_and_rows_stream_per_frame(reeb_session):
    _, s, events = reeb_session
    for i in range(N_FRAMES):
        f = np.load(io.BytesIO(s.fetch_bytes(f"scene1/Reeb_Graphs/Scalar_T{i:04d}.npy")))
        assert f.dtype == np.float64
        assert f.shape == (obj_vertex_count(EXAMPLE_SCENE / f"model_{i}.obj"),)
        assert np.isfinite(f).all() and f.min() == 0.0  # distance 0 at the reference vertex
        assert f[4896] == 0.0
    scene = s.info(refresh=True).scenes[0]
    assert (scene.status, scene.frames_done, scene.frames_total) == ("completed", N_FRAMES, N_FRAMES)
    rows = [e for e in events if isinstance(e, MetricRowEvent) and e.table == "Reeb_Graph"]
    assert sorted(r.frame_index for r in rows) == list(range(N_FRAMES))
    assert {"n_nodes", "n_edges", "betti_1"} <= set(rows[0].columns)


def test_time_analysis_and_similarity_tables(reeb_session):
    _, s, _ = reeb_session
    t = s.result_table("Graph_time_analysis")
    assert list(t["frame"]) == [f"T{i:04d}" for i in range(N_FRAMES)]
    assert math.isnan(t["graph_edit_distance"][0]) and t["graph_edit_distance"][1] >= 0
    assert (t["betti_1"] == t["n_edges"] - t["n_nodes"] + 1).all()  # connected graphs
    sim = s.result_table("Graph_analysis")
    assert list(sim["pair"]) == [f"T{i:04d}_T{i + 1:04d}" for i in range(N_FRAMES - 1)]
    assert "extended_persistence_bottleneck" in sim.columns
    # A distance: finite and non-negative.
    assert np.isfinite(sim["extended_persistence_bottleneck"]).all()
    assert (sim["extended_persistence_bottleneck"] >= 0).all()


def test_reeb_config_errors(client):
    with pytest.raises(DynmeshError) as e:
        client.run_pipeline(path_str="Mesh_models", compute_basicGeo=False, compute_reeb=True, reeb_scalar="nope")
    assert e.value.code == "INVALID_ARGUMENT"
    assert "Reeb_Graph.reeb_scalar" in str(e.value)
    # An index out of range is checked against the frames before the run starts.
    with pytest.raises(DynmeshError) as e:
        client.run_pipeline(path_str="Mesh_models", compute_basicGeo=False, compute_reeb=True, vertex_ref_index=[10**6])
    assert e.value.code == "INVALID_ARGUMENT"
    assert "Reeb_Graph.vertex_ref_index" in str(e.value) and "model_0.obj" in str(e.value)
