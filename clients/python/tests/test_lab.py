"""Virtual-lab experiments: daemon sessions from the client (against a real
dynmeshd, see conftest.py) and the numpy readers of dynmesh.lab."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np
import pytest

from dynmesh import DynmeshError, MetricRowEvent, ProgressEvent, StateEvent
from dynmesh.lab import TrajectoryError, load_trajectory, read_metrics

TIMEOUT = 180

TINY = {
    "exp_name": "tiny",
    "mesh": {"icosphere": {"subdivisions": 2}},
    "params": "passive_relaxation",
    "total_time": 0.05,
    "dt_max": 0.01,
    "save_formats": ["obj", "vtp"],
}
N_TINY = 162  # vertices of the icosphere with 2 subdivisions


@pytest.fixture(scope="module")
def tiny(daemon, root):
    """One finished experiment session and the events its watch yielded."""
    from dynmesh import Client

    with Client(daemon) as c:
        session = c.create_experiment(yaml=TINY, out_dir=root / "lab_out", label="tiny run")
        assert session.kind == "experiment"
        assert session.state == "QUEUED"
        events = list(session.watch(timeout=TIMEOUT))
        state = session.wait(timeout=TIMEOUT)
        yield c, session, events, state


def test_experiment_session_completes_with_progress_and_rows(tiny, root):
    _, session, events, state = tiny
    assert state == "COMPLETED", session.error
    info = session.info()
    assert info.label == "tiny run"
    assert isinstance(events[-1], StateEvent) and events[-1].state == "COMPLETED"
    progress = [e for e in events if isinstance(e, ProgressEvent)]
    assert progress and all(p.stage == "Virtual_lab" and p.total == 1000 for p in progress)
    assert progress[-1].done == 1000
    rows = [e for e in events if isinstance(e, MetricRowEvent)]
    assert [r.frame_index for r in rows] == list(range(6))
    assert all(r.table == "metrics" and r.scene == "tiny" for r in rows)
    # the run folder is the session's output directory
    run_dir = Path(session.out_dir)
    assert run_dir.parent == root / "lab_out" and run_dir.name.startswith("Experiment_")
    assert session.experiment_dir == run_dir / "tiny"
    arts = session.artifacts()
    assert "tiny/frame_0000.obj" in arts and "tiny/metrics.csv" in arts, arts


def test_load_trajectory_reads_the_frames_and_fields(tiny):
    _, session, events, _ = tiny
    exp_dir = session.experiment_dir
    frames = load_trajectory(exp_dir)  # VTP
    assert [f["index"] for f in frames] == list(range(6))
    assert [f["time"] for f in frames] == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04, 0.05])
    for f in frames:
        assert f["path"].suffix == ".vtp"
        assert f["vertices"].shape == (N_TINY, 3) and f["vertices"].dtype == np.float64
        assert f["faces"].shape == (320, 3) and f["faces"].dtype == np.int64
        fields = f["fields"]
        assert fields["concentration"].shape == (N_TINY,)
        assert fields["mean_curvature"].shape == (N_TINY,)
        assert fields["velocity"].shape == (N_TINY, 3)
        # a unit sphere: mean curvature about 1
        assert abs(float(np.mean(fields["mean_curvature"])) - 1.0) < 0.05
    # OBJ frames with their .npz side-cars hold the same numbers
    objs = load_trajectory(exp_dir, fmt="obj")
    assert len(objs) == len(frames)
    for a, b in zip(frames, objs):
        assert b["path"].suffix == ".obj"
        np.testing.assert_array_equal(a["vertices"], b["vertices"])
        np.testing.assert_array_equal(a["faces"], b["faces"])
        assert set(a["fields"]) == set(b["fields"])
        for name in a["fields"]:
            np.testing.assert_array_equal(a["fields"][name], b["fields"][name])
    # the run folder works too
    assert len(load_trajectory(exp_dir.parent)) == 6
    with pytest.raises(TrajectoryError):
        load_trajectory(exp_dir, fmt="ply")


def test_metrics_have_the_volume_column_and_match_the_rows(tiny):
    _, session, events, _ = tiny
    m = read_metrics(session.experiment_dir)
    assert list(m)[:5] == ["Time", "Step", "dt", "Area", "Volume"]
    assert m["Volume"].shape == (6,)
    rows = [e for e in events if isinstance(e, MetricRowEvent)]
    np.testing.assert_allclose(m["Volume"], [r["Volume"] for r in rows], rtol=1e-15)
    assert 3.9 < m["Volume"][0] < 4.2  # an icosphere of radius 1
    np.testing.assert_array_equal(m["Step"], np.arange(6.0))


def test_trajectory_through_the_daemon(tiny, tmp_path):
    _, session, _, _ = tiny
    fetched = session.trajectory(dest=tmp_path / "dl")
    local = load_trajectory(session.experiment_dir)
    assert len(fetched) == len(local)
    for a, b in zip(fetched, local):
        np.testing.assert_array_equal(a["vertices"], b["vertices"])
        np.testing.assert_array_equal(a["fields"]["velocity"], b["fields"]["velocity"])
        assert a["time"] == b["time"]


def test_experiment_file_and_its_default_output_root(client, root):
    exp = root / "experiments" / "ball.yaml"
    exp.parent.mkdir(exist_ok=True)
    exp.write_text(
        "exp_name: ball\nmesh: {icosphere: {subdivisions: 1}}\nparams: passive_relaxation\n"
        "total_time: 0.02\ndt_max: 0.01\nsave_every: 2\n"
    )
    s = client.create_experiment(path=exp, request_id="py-ball-1")
    assert client.create_experiment(path=exp, request_id="py-ball-1").id == s.id
    assert s.out_dir == str(root / "experiments" / "Results" / "Virtual_lab")
    assert s.wait(timeout=TIMEOUT) == "COMPLETED", s.error
    frames = load_trajectory(s.experiment_dir)
    assert [f["index"] for f in frames] == [0, 1]
    assert frames[-1]["vertices"].shape == (42, 3)
    assert frames[-1]["time"] == pytest.approx(0.02)


def test_bad_experiment_is_invalid_argument_naming_the_file_and_key(client, root):
    with pytest.raises(DynmeshError) as info:
        client.create_experiment(yaml="mesh: {icosphere: {subdivisions: 2}}\ntotal_time: -1\n")
    assert info.value.code == "INVALID_ARGUMENT"
    assert "experiment_yaml" in info.value.message and "total_time" in info.value.message
    bad = root / "bad_experiment.yaml"
    bad.write_text("mesh: {icosphere: {subdivisions: 2}}\nsave_formats: [gif]\n")
    with pytest.raises(DynmeshError) as info:
        client.create_experiment(path=bad)
    assert info.value.code == "INVALID_ARGUMENT"
    assert "bad_experiment.yaml" in info.value.message and "save_formats" in info.value.message
    with pytest.raises(TypeError):
        client.create_experiment()


def test_cancel_saves_and_ends_cancelled(client, root):
    long = dict(TINY, exp_name="long", total_time=1000.0, save_every=50, save_formats=["obj"])
    s = client.create_experiment(yaml=long, out_dir=root / "lab_cancel")
    for ev in s.watch(timeout=TIMEOUT):
        if isinstance(ev, ProgressEvent) and ev.done > 0:
            break
    s.cancel()
    assert s.wait(timeout=TIMEOUT) == "CANCELLED"
    params = json.loads((s.experiment_dir / "params.json").read_text())
    assert params["interrupted_by_user"] is True
    assert params["reached_time"] < 1000.0
    frames = load_trajectory(s.experiment_dir)
    assert len(frames) >= 2 and frames[-1]["time"] == pytest.approx(params["reached_time"])


# -- the readers on hand-written files -------------------------------------


def _b64_array(values, header="<Q", together=True):
    raw = struct.pack(f"<{len(values)}d", *values)
    head = struct.pack(header, len(raw))
    if together:
        return base64.b64encode(head + raw).decode()
    return base64.b64encode(head).decode() + base64.b64encode(raw).decode()


def _vtp(point_data: str, header_type: str = "UInt64") -> str:
    return f"""<?xml version="1.0"?>
<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="{header_type}">
  <PolyData>
    <Piece NumberOfPoints="4" NumberOfPolys="2">
      <PointData>{point_data}</PointData>
      <Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">
        0 0 0  1 0 0  1 1 0  0 1 0</DataArray></Points>
      <Polys>
        <DataArray type="Int64" Name="connectivity" format="ascii">0 1 2 3</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">4</DataArray>
      </Polys>
    </Piece>
  </PolyData>
</VTKFile>
"""


def test_vtp_base64_arrays_with_nan_and_polygons(tmp_path):
    vals = [1.0, float("nan"), float("inf"), -2.5]
    vel = [float(i) for i in range(12)]
    pd = (
        f'<DataArray type="Float64" Name="c" format="binary">{_b64_array(vals)}</DataArray>'
        f'<DataArray type="Float64" Name="velocity" NumberOfComponents="3" format="binary">'
        f"{_b64_array(vel, together=False)}</DataArray>"
    )
    (tmp_path / "frame_0000.vtp").write_text(_vtp(pd))
    pd32 = f'<DataArray type="Float64" Name="c" format="binary">{_b64_array(vals, "<I")}</DataArray>'
    (tmp_path / "frame_0001.vtp").write_text(_vtp(pd32, "UInt32"))
    (tmp_path / "metrics.csv").write_text("Time,Volume\n0.0,1.5\nnan,2.0\n")
    frames = load_trajectory(tmp_path)
    assert [f["index"] for f in frames] == [0, 1]
    assert frames[0]["time"] == 0.0 and frames[1]["time"] is None
    np.testing.assert_array_equal(frames[0]["faces"], [[0, 1, 2], [0, 2, 3]])
    for f in frames:
        np.testing.assert_array_equal(f["fields"]["c"], vals)
    np.testing.assert_array_equal(frames[0]["fields"]["velocity"], np.arange(12.0).reshape(4, 3))
    m = read_metrics(tmp_path)
    assert np.isnan(m["Time"][1]) and list(m["Volume"]) == [1.5, 2.0]


def test_reader_errors_name_the_file(tmp_path):
    with pytest.raises(TrajectoryError, match="no frame_XXXX"):
        load_trajectory(tmp_path)
    (tmp_path / "frame_0000.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    with pytest.raises(TrajectoryError, match=r"frame_0000\.obj:4"):
        load_trajectory(tmp_path)
    (tmp_path / "frame_0000.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    np.savez(tmp_path / "frame_0000_fields.npz", c=np.zeros(5))
    with pytest.raises(TrajectoryError, match=r"frame_0000_fields\.npz.*'c'"):
        load_trajectory(tmp_path)
    np.savez(tmp_path / "frame_0000_fields.npz", c=np.arange(3.0), v=np.ones((3, 3)))
    (f,) = load_trajectory(tmp_path)
    assert f["time"] is None and f["fields"]["v"].shape == (3, 3)
    (tmp_path / "frame_0.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(TrajectoryError, match="stored twice"):
        load_trajectory(tmp_path)
    (tmp_path / "metrics.csv").write_text("Time,Volume\n0.0\n")
    with pytest.raises(TrajectoryError, match=r"metrics\.csv:2"):
        read_metrics(tmp_path)
