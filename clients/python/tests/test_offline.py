"""Tests that need no daemon: config text, events, tables, errors."""

from __future__ import annotations

import math
import os

import grpc
import pytest

import dynmesh
from dynmesh import DynmeshError, build_config
from dynmesh._yaml import dump
from dynmesh.events import from_proto
from dynmesh.tables import parse_csv, parse_csv_records
from dynmesh.v1 import sessions_pb2 as pb


def test_build_config_matches_the_spec_layout(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = build_config("Mesh_models", compute_basicGeo=True, metrics="all", plot_basicGeo=False)
    assert text == (
        "Data:\n"
        f'  path_str: "{os.path.join(str(tmp_path), "Mesh_models")}"\n'
        "Basic_Geometry:\n"
        "  compute_basicGeo: true\n"
        "  plot_basicGeo: false\n"
        '  metrics: "all"\n'
    )
    text = build_config(tmp_path, metrics=["volume", "topology"])
    assert '  metrics: ["volume", "topology"]\n' in text


def test_extra_sections_are_dicts():
    text = build_config(
        "/data",
        Functional_Map={
            "k_eigenfunctions": (10, 10),
            "landmarks": None,
            "fm_params": {"symmetry_mode": "landmarks", "landmark_params": {"n_landmarks": 12}},
        },
    )
    assert "Functional_Map:\n  k_eigenfunctions: [10, 10]\n  landmarks: null\n" in text
    assert "  fm_params:\n    symmetry_mode: \"landmarks\"\n    landmark_params:\n      n_landmarks: 12\n" in text
    # The spec's flat keywords build the same section.
    flat = build_config("/data", matrix_tranformation=True, k_eigenfunctions=(10, 10), descriptor="WKS+HKS")
    assert "Functional_Map:\n  matrix_tranformation: true\n  k_eigenfunctions: [10, 10]\n  descriptor: \"WKS+HKS\"\n" in flat
    with pytest.raises(TypeError, match="matrix_tranformations"):
        build_config("/data", matrix_tranformations=True)
    with pytest.raises(TypeError, match="built from the keywords"):
        build_config("/data", matrix_tranformation=True, Functional_Map={"k_eigenvalues": 50})
    with pytest.raises(TypeError, match="Data"):
        build_config("/data", Data={"path_str": "x"})


def test_yaml_scalars_and_nesting():
    text = dump(
        {
            "s": 'quote " and: colon',
            "f": 0.1,
            "nan": math.nan,
            "inf": -math.inf,
            "empty": {},
            "list": [{"a": 1, "b": [1, 2]}, 3],
            "weird key": True,
        }
    )
    assert text == (
        's: "quote \\" and: colon"\n'
        "f: 0.1\n"
        "nan: .nan\n"
        "inf: -.inf\n"
        "empty: {}\n"
        "list:\n"
        "  - a: 1\n"
        "    b: [1, 2]\n"
        "  - 3\n"
        '"weird key": true\n'
    )
    with pytest.raises(TypeError):
        dump({"x": object()})


def test_events_from_proto():
    ev = from_proto(pb.SessionEvent(seq=3, time_unix_ms=5, state=pb.StateChanged(state=pb.SESSION_STATE_RUNNING)))
    assert (ev.kind, ev.seq, ev.state, ev.is_final) == ("state", 3, "RUNNING", False)
    ev = from_proto(pb.SessionEvent(seq=4, progress=pb.Progress(scene="s", stage="Basic_Geometry", done=1, total=4, eta_seconds=-1)))
    assert ev.kind == "progress" and ev.eta_seconds is None and ev.fraction == 0.25
    ev = from_proto(
        pb.SessionEvent(seq=5, metric_row=pb.MetricRow(scene="s", table="t", frame="f.obj", columns=["a", "b"], values=[1.0, math.nan]))
    )
    assert ev.kind == "metric_row" and ev["a"] == 1.0 and math.isnan(ev.as_dict()["b"])
    ev = from_proto(pb.SessionEvent(seq=6, log=pb.LogLine(level="warn", message="m")))
    assert (ev.kind, ev.level) == ("log", "warn")
    ev = from_proto(pb.SessionEvent(seq=7, artifact=pb.Artifact(path="s/x.csv", size_bytes=9, kind="csv")))
    assert (ev.kind, ev.path, ev.artifact_kind) == ("artifact", "s/x.csv", "csv")
    assert from_proto(pb.SessionEvent(seq=8)).kind == "unknown"


CSV = b"frame,n_vertices,volume,is_watertight,genus\nmodel_0.obj,4999,0.5,True,0\nmodel_1.obj,5001,1e-3,False,nan\n"


def test_csv_records_without_pandas():
    rows = parse_csv_records(CSV)
    assert rows[0] == {"frame": "model_0.obj", "n_vertices": 4999, "volume": 0.5, "is_watertight": True, "genus": 0}
    assert rows[1]["is_watertight"] is False and math.isnan(rows[1]["genus"])


def test_csv_with_pandas():
    pd = pytest.importorskip("pandas")
    df = parse_csv(CSV)
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["frame", "n_vertices", "volume", "is_watertight", "genus"]
    assert df["is_watertight"].dtype == bool
    assert df["n_vertices"].tolist() == [4999, 5001]
    assert math.isnan(df["genus"][1])


def test_error_carries_code_name():
    class FakeRpcError(grpc.RpcError):
        def code(self):
            return grpc.StatusCode.INVALID_ARGUMENT

        def details(self):
            return "Basic_Geometry.metrics[0]: unknown metric 'bogus'"

    e = DynmeshError.from_rpc_error(FakeRpcError())
    assert e.code == "INVALID_ARGUMENT" and "bogus" in e.message
    assert str(e).startswith("INVALID_ARGUMENT: ")


def test_client_address_from_env(monkeypatch):
    monkeypatch.setenv("DYNMESH_ADDR", "127.0.0.1:1")
    with dynmesh.Client() as c:
        assert c.addr == "127.0.0.1:1"
        with pytest.raises(DynmeshError) as info:
            c._unary("List", pb.ListSessionsRequest(), timeout=2)
        assert info.value.code in ("UNAVAILABLE", "DEADLINE_EXCEEDED")
    monkeypatch.delenv("DYNMESH_ADDR")
    assert dynmesh.Client().addr == dynmesh.DEFAULT_ADDR
