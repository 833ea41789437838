"""End-to-end tests against a real dynmeshd (see conftest.py: they fail when
the binary is missing)."""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import pytest

from dynmesh import Client, DynmeshError, MetricRowEvent, ProgressEvent, StateEvent
from dynmesh.tables import parse_csv_records

from conftest import EXAMPLE_SCENE, N_FRAMES, obj_vertex_count

CSV_PATH = "scene1/Basic_Geometry/features_computed.csv"
PNG_PATH = "scene1/Basic_Geometry/mesh_evolution_summary.png"
TIMEOUT = 180


@pytest.fixture(scope="module")
def completed(daemon, root):
    """One finished run_pipeline session and the events its watch yielded."""
    old = os.getcwd()
    os.chdir(root)
    try:
        with Client(daemon) as c:
            session = c.run_pipeline(
                path_str="Mesh_models",
                compute_basicGeo=True,
                metrics="all",
                plot_basicGeo=True,
                out_dir=root / "out_round_trip",
                label="round trip",
            )
            events = list(session.watch(from_seq=0, timeout=TIMEOUT))
            state = session.wait(timeout=TIMEOUT)
            yield c, session, events, state
    finally:
        os.chdir(old)


def test_round_trip_completes(completed, daemon, root):
    client, session, events, state = completed
    assert state == "COMPLETED", session.error
    assert session.state == "COMPLETED"
    info = session.info()
    assert info.label == "round trip"
    assert info.out_dir == str(root / "out_round_trip")
    # Data.path_str was sent absolute.
    assert str(root / "Mesh_models") in info.config_yaml
    # The session is listed and can be looked up.
    assert session.id in [s.id for s in client.sessions()]
    again = client.session(session.id)
    assert again.state == "COMPLETED" and again.id == session.id


def test_watch_yields_progress_and_metric_rows(completed):
    _, session, events, _ = completed
    seqs = [e.seq for e in events]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs) and seqs[0] >= 1
    kinds = {e.kind for e in events}
    assert {"state", "progress", "metric_row"} <= kinds, kinds
    assert isinstance(events[-1], StateEvent) and events[-1].state == "COMPLETED"
    progress = [e for e in events if isinstance(e, ProgressEvent)]
    assert all(p.total == N_FRAMES for p in progress if p.stage == "Basic_Geometry")
    assert max(p.done for p in progress) == N_FRAMES
    rows = [e for e in events if isinstance(e, MetricRowEvent)]
    assert len(rows) == N_FRAMES
    assert {r.frame for r in rows} == {f"model_{i}.obj" for i in range(N_FRAMES)}
    for r in rows:
        assert r.scene == "scene1" and r.table == "Basic_Geometry"
        assert len(r.columns) == len(r.values)
        for col in ("n_vertices", "n_faces", "area", "volume", "is_watertight", "genus"):
            assert col in r.columns, (col, r.columns)
        assert r["n_vertices"] == obj_vertex_count(EXAMPLE_SCENE / r.frame)
    # Replay from the middle gives the tail of the log.
    tail = list(session.watch(from_seq=seqs[len(seqs) // 2], timeout=TIMEOUT))
    assert [e.seq for e in tail] == seqs[len(seqs) // 2 :]


def _check_table_rows(rows):
    assert len(rows) == N_FRAMES
    for row in rows:
        frame = row["frame"]
        assert row["n_vertices"] == obj_vertex_count(EXAMPLE_SCENE / frame), frame
        assert isinstance(row["is_watertight"], bool)
        if row["is_watertight"]:
            assert not math.isnan(row["genus"]), frame
            assert row["n_boundary_edges"] == 0
        else:
            assert math.isnan(row["genus"]), frame


def test_result_table(completed):
    _, session, events, _ = completed
    df = session.result_table("Basic_Geometry")
    try:
        import pandas as pd
    except ImportError:
        pd = None
    if pd is not None:
        assert isinstance(df, pd.DataFrame)
        cols = list(df.columns)
        assert cols[0] == "frame"
        for col in ("n_vertices", "n_faces", "area", "volume", "sphericity", "convexity",
                    "is_watertight", "genus", "n_boundary_edges", "n_components"):
            assert col in cols, (col, cols)
        assert df["is_watertight"].dtype == bool
        records = df.to_dict("records")
        # Same columns as the metric_row events (plus the frame label).
        row_ev = next(e for e in events if isinstance(e, MetricRowEvent))
        assert cols[1:] == list(row_ev.columns)
    else:
        records = df
    _check_table_rows([{k: (bool(v) if k == "is_watertight" else v) for k, v in r.items()} for r in records])
    # The same table without pandas.
    _check_table_rows(parse_csv_records(session.fetch_bytes(CSV_PATH)))
    assert session.result_table("Basic_Geometry", scene="scene1") is not None
    with pytest.raises(KeyError):
        session.result_table("Basic_Geometry", scene="nope")


def test_fetch_and_fetch_all(completed, tmp_path):
    _, session, _, _ = completed
    arts = session.artifacts()
    assert CSV_PATH in arts and PNG_PATH in arts, arts
    written = session.fetch_all(tmp_path / "all")
    assert sorted(written) == sorted(tmp_path / "all" / p for p in arts)
    sizes = {a.path: a.size_bytes for a in session.artifact_infos()}
    for p in arts:
        assert (tmp_path / "all" / p).stat().st_size == sizes[p], p
    png = (tmp_path / "all" / PNG_PATH).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    csv_text = (tmp_path / "all" / CSV_PATH).read_text()
    assert csv_text.startswith("frame,")
    (tmp_path / "one").mkdir()
    one = session.fetch(CSV_PATH, tmp_path / "one")
    assert one == tmp_path / "one" / "features_computed.csv"
    assert one.read_text() == csv_text
    with pytest.raises(DynmeshError) as info:
        session.fetch_bytes("scene1/does_not_exist.csv")
    assert info.value.code in ("NOT_FOUND", "INVALID_ARGUMENT")


def test_bad_metric_is_invalid_argument(client, root):
    with pytest.raises(DynmeshError) as info:
        client.run_pipeline(path_str=root / "Mesh_models", metrics=["volume", "bogus_metric"],
                            out_dir=root / "out_bad")
    err = info.value
    assert err.code == "INVALID_ARGUMENT", err
    assert "bogus_metric" in err.message and "metrics" in err.message, err.message


def test_unknown_session_is_not_found(client):
    with pytest.raises(DynmeshError) as info:
        client.session("00000000-0000-0000-0000-000000000000")
    assert info.value.code == "NOT_FOUND"


def test_request_id_is_idempotent(client, root):
    kw = dict(path_str=root / "Mesh_models", metrics=["n_vertices"], plot_basicGeo=False,
              out_dir=root / "out_idem", request_id="python-idempotent-1")
    a = client.run_pipeline(**kw)
    b = client.run_pipeline(**kw)
    assert a.id == b.id
    assert a.wait(timeout=TIMEOUT) == "COMPLETED"


def test_submit_config(client, root):
    cfg = root / "config.yaml"
    cfg.write_text(
        "Data:\n  path_str: './Mesh_models'\n\n"
        "Basic_Geometry:\n  compute_basicGeo: True\n  plot_basicGeo: False\n"
        "  metrics: ['volume', 'topology']\n"
    )
    session = client.submit_config("config.yaml", out_dir=root / "out_cfg")
    assert session.wait(timeout=TIMEOUT) == "COMPLETED", session.error
    rows = session.result_table()
    n = len(rows)
    assert n == N_FRAMES


def test_cancel(client, root):
    # A longer scene (hard links of the example frames) so the run is still
    # going when the cancel arrives.
    scene = root / "Long" / "scene1"
    scene.mkdir(parents=True)
    frames = sorted(EXAMPLE_SCENE.glob("model_*.obj"))
    for i in range(300):
        src = frames[i % len(frames)]
        dst = scene / f"frame_{i:04d}.obj"
        try:
            os.link(src, dst)
        except OSError:
            shutil.copyfile(src, dst)
    session = client.run_pipeline(path_str=root / "Long", out_dir=root / "out_cancel")
    try:
        session.cancel()
        cancelled = True
    except DynmeshError as e:  # it finished before the cancel arrived
        assert e.code == "FAILED_PRECONDITION", e
        cancelled = False
    state = session.wait(timeout=TIMEOUT, raise_on_failure=False)
    if cancelled:
        assert state == "CANCELLED", (state, session.error)
        events = list(session.watch())
        assert events[-1].kind == "state" and events[-1].state == "CANCELLED"
        # (A cancel that arrives after the last frame, while the outputs are
        # written, still ends the session as CANCELLED.)
        assert session.refresh().state == "CANCELLED"
    else:
        assert state == "COMPLETED"
    with pytest.raises(DynmeshError) as info:
        session.cancel()
    assert info.value.code == "FAILED_PRECONDITION"
