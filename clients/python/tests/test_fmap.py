"""Functional maps through the daemon with the spec's run_pipeline keywords:
maps, point-to-point maps, landmarks and physical fields load in numpy with
the documented shapes and dtypes, the per-pair rows stream, the analysis
tables come back as tables, and bad parameters are INVALID_ARGUMENT."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from dynmesh import DynmeshError, MetricRowEvent

from conftest import EXAMPLE_SCENE, N_FRAMES, obj_vertex_count

TIMEOUT = 300
K = (12, 10)  # k1 (source), k2 (target): C is k2 x k1 before refinement


@pytest.fixture(scope="module")
def fmap_session(daemon, root):
    import os

    from dynmesh import Client

    old = os.getcwd()
    os.chdir(root)
    try:
        with Client(daemon) as c:
            s = c.run_pipeline(
                path_str="Mesh_models",
                compute_basicGeo=False,
                out_dir=root / "out_fmap",
                matrix_tranformation=True,
                diagonal_analysis=True,
                isometric_analysis=True,
                compute_physic_fields=True,
                k_eigenfunctions=K,
                k_eigenvalues=60,
                descriptor="0.6*WKS + 0.4*MKS",
                landmarks="auto",
                fm_params={
                    "symmetry_mode": "landmarks+orientation+extrinsic",
                    "subsample_step": 4,
                    "refine": (4, 5),
                    "dt": 0.5,
                },
            )
            events = list(s.watch(from_seq=0, timeout=TIMEOUT))
            assert s.wait(timeout=TIMEOUT) == "COMPLETED", s.error
            yield c, s, events
    finally:
        os.chdir(old)


def n_vertices(i: int) -> int:
    return obj_vertex_count(EXAMPLE_SCENE / f"model_{i}.obj")


def test_maps_and_p2p_load_in_numpy(fmap_session):
    _, s, _ = fmap_session
    maps = s.functional_maps()
    assert [(m["source"], m["target"]) for m in maps] == [(i, i + 1) for i in range(N_FRAMES - 1)]
    for m in maps:
        c, p2p = m["C"], m["p2p"]
        assert c.dtype == np.float64 and p2p.dtype == np.int64
        # ZoomOut (4 iterations of step 5) grows both sides by 20.
        assert c.shape == (K[1] + 20, K[0] + 20)
        assert np.isfinite(c).all()
        assert p2p.shape == (n_vertices(m["target"]),)
        assert p2p.min() >= 0 and p2p.max() < n_vertices(m["source"])
        # Consecutive camel frames are close to isometric: C is nearly
        # orthogonal and strongly diagonal.
        assert abs(abs(c[0, 0]) - 1.0) < 0.05
        assert (np.abs(np.diag(c)) ** 2).sum() / (c**2).sum() > 0.5


def test_landmarks_and_physical_fields(fmap_session):
    _, s, _ = fmap_session
    for t in range(N_FRAMES - 1):
        lm = np.load(io.BytesIO(s.fetch_bytes(f"scene1/Landmarks/landmarks_T{t:04d}_T{t + 1:04d}.npy")))
        assert lm.dtype == np.int64 and lm.ndim == 2 and lm.shape[1] == 2
        assert lm.shape[0] == 0 or lm.shape[0] >= 4  # min_landmarks, or none
    for i in range(N_FRAMES):
        f = s.physical_fields(i)
        assert f["vertices"].shape == (n_vertices(i), 3)
        assert f["faces"].dtype == np.int64 and f["faces"].shape[1] == 3
        for name in (
            "velocity",
            "acceleration",
            "strain",
            "area_strain",
            "normal_flow",
            "tangential_flow",
            "normal_rotation",
            "curvature_change",
            "stretch_max",
            "stretch_min",
            "principal_strain_max",
            "principal_strain_min",
            "shear_anisotropy",
            "max_shear_strain",
            "elastic_energy_density",
            "area_ratio",
            "dilatation_log",
        ):
            assert f[name].shape == (n_vertices(i),), name
        assert f["color_transfer"].shape == (n_vertices(i), 3)
        if i == 0:  # the reference frame is trivial
            assert np.all(f["velocity"] == 0) and np.allclose(f["stretch_max"], 1.0)
    g = s.result_table("Physical_fields")
    assert len(g) == N_FRAMES - 1
    assert {"p2p_injectivity", "collapsed_faces_fraction", "mean_speed", "total_elastic_energy"} <= set(g.columns)
    # A point-to-point map between different triangulations is not a
    # bijection; with a 30-function basis a good part of the source is reached.
    assert ((g["p2p_injectivity"] > 0.3) & (g["p2p_injectivity"] <= 1.0)).all()


def test_analysis_tables_and_rows_stream_per_pair(fmap_session):
    _, s, events = fmap_session
    rows = [e for e in events if isinstance(e, MetricRowEvent) and e.table == "Functional_Map"]
    assert sorted(r.frame_index for r in rows) == list(range(1, N_FRAMES))
    assert {"k1", "k2", "n_landmarks", "p2p_injectivity"} <= set(rows[0].columns)
    d = s.result_table("Diagonal_analysis")
    assert len(d) == N_FRAMES - 1
    assert ((d["moment_of_inertia"] > 0) & (d["moment_of_inertia"] <= 1)).all()
    iso = s.result_table("Isometric_analysis")
    assert len(iso) == N_FRAMES - 2
    assert ((iso["jensen_shannon"] >= 0) & (iso["jensen_shannon"] <= 1)).all()
    assert not any(math.isnan(x) for x in iso["pearson"])


def test_functional_map_config_errors(client):
    with pytest.raises(DynmeshError) as e:
        client.run_pipeline(path_str="Mesh_models", compute_basicGeo=False, matrix_tranformation=True, descriptor="0.7*WKS + 0.3*MSK")
    assert e.value.code == "INVALID_ARGUMENT"
    assert "Functional_Map.descriptor" in str(e.value) and "MSK" in str(e.value)
    with pytest.raises(DynmeshError) as e:
        client.run_pipeline(
            path_str="Mesh_models",
            compute_basicGeo=False,
            matrix_tranformation=True,
            fm_params={"symmetry_mode": "mirror"},
        )
    assert e.value.code == "INVALID_ARGUMENT"
    assert "Functional_Map.fm_params.symmetry_mode" in str(e.value)
    # An explicit landmark index past the vertices of a frame is checked before the run.
    with pytest.raises(DynmeshError) as e:
        client.run_pipeline(path_str="Mesh_models", compute_basicGeo=False, matrix_tranformation=True, landmarks=[[1, 10**6]])
    assert e.value.code == "INVALID_ARGUMENT"
    assert "Functional_Map.landmarks" in str(e.value)
