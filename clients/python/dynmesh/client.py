"""The dynmesh client: talks to the daemon ``dynmeshd`` over gRPC
(service ``dynmesh.v1.Sessions``)."""

from __future__ import annotations

import os
import re
import posixpath
import tempfile
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Optional, Union

import grpc

from . import _yaml
from .errors import DynmeshError, SessionFailedError
from .events import FINAL_STATES, Event, StateEvent, from_proto, state_name
from .tables import parse_csv
from .v1 import sessions_pb2 as pb
from .v1 import sessions_pb2_grpc as pb_grpc

#: Address used when neither the argument nor DYNMESH_ADDR gives one.
DEFAULT_ADDR = "127.0.0.1:50051"

#: The CSV file of each table (the spec's result tree).
TABLE_FILES = {
    "Basic_Geometry": "features_computed.csv",
    "Graph_time_analysis": "graph_time_analysis.csv",
    "Graph_analysis": "graph_similarity.csv",
    "Diagonal_analysis": "diagonal_metrics.csv",
    "Isometric_analysis": "heatmap_similarity.csv",
    "Physical_fields": "global_physical_metrics.csv",
    "Transform_Matrices": "functional_maps.csv",
}

PathLike = Union[str, "os.PathLike[str]"]


def _abs(p: PathLike) -> str:
    return os.path.abspath(os.fspath(p))


#: The spec's ``run_pipeline`` keywords of the ``Reeb_Graph`` block
#: (``compute_reeb``, ``reeb_scalar``, ``bins`` and the scalar-field arguments).
REEB_KEYWORDS = (
    "compute_reeb",
    "time_graph_analysis",
    "reeb_scalar",
    "bins",
    "reeb_method",
    "equalize_histogram",
    "geodesic_solver",
    "source_idx",
    "sink_idx",
    "vertex_ref_index",
    "nu",
    "lengthscale",
    "t",
    "fields",
    "n",
    "k_eigen",
    "source_follow",
)
#: The spec's ``run_pipeline`` keywords of the ``Graph_similarity`` block.
GRAPH_SIMILARITY_KEYWORDS = ("graph_sim", "graph_metrics")
#: The spec's ``run_pipeline`` keywords of the ``Functional_Map`` block.
FUNCTIONAL_MAP_KEYWORDS = (
    "matrix_tranformation",
    "diagonal_analysis",
    "isometric_analysis",
    "compute_physic_fields",
    "k_eigenfunctions",
    "k_eigenvalues",
    "descriptor",
    "landmarks",
    "fm_params",
)


def build_config(
    path_str: PathLike,
    *,
    compute_basicGeo: bool = True,
    metrics: Union[str, Sequence[str]] = "all",
    plot_basicGeo: bool = True,
    **keywords: Any,
) -> str:
    """The YAML config text of ``Client.run_pipeline`` (the spec's format):
    ``Data.path_str`` is the absolute ``path_str``, a ``Basic_Geometry``
    section from the keywords, ``Functional_Map`` / ``Reeb_Graph`` /
    ``Graph_similarity`` sections from the spec's flat keywords
    (``matrix_tranformation=True, k_eigenfunctions=(10, 10), descriptor='0.6*WKS
    + 0.4*MKS', landmarks='auto', fm_params={...}, compute_reeb=True,
    reeb_scalar='geodesic', bins=30, graph_sim=True, ...``), and one section
    per extra keyword given as a dict (``Functional_Map={...}``)."""
    if isinstance(metrics, str):
        metrics_value: Any = metrics
    else:
        metrics_value = [str(m) for m in metrics]
    doc: dict[str, Any] = {
        "Data": {"path_str": _abs(path_str)},
        "Basic_Geometry": {
            "compute_basicGeo": bool(compute_basicGeo),
            "plot_basicGeo": bool(plot_basicGeo),
            "metrics": metrics_value,
        },
    }
    reeb = {k: keywords.pop(k) for k in REEB_KEYWORDS if k in keywords}
    graph_sim = {k: keywords.pop(k) for k in GRAPH_SIMILARITY_KEYWORDS if k in keywords}
    fmap = {k: keywords.pop(k) for k in FUNCTIONAL_MAP_KEYWORDS if k in keywords}
    for name, block in (("Functional_Map", fmap), ("Reeb_Graph", reeb), ("Graph_similarity", graph_sim)):
        if block:
            doc[name] = _plain(block)
    for name, section in keywords.items():
        if not isinstance(section, Mapping):
            raise TypeError(
                f"run_pipeline: unknown keyword {name!r}; a config section must be given as a dict "
                f"(e.g. {name}={{...}}), got {type(section).__name__}"
            )
        if name in doc:
            raise TypeError(f"run_pipeline: section {name!r} is built from the keywords")
        doc[name] = _plain(dict(section))
    return _yaml.dump(doc)


def _plain(v: Any) -> Any:
    """Tuples and numpy values as plain lists and numbers, for the YAML text."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if hasattr(v, "tolist"):
        return _plain(v.tolist())
    return v


class Client:
    """A connection to a dynmesh daemon.

    ``addr`` is ``host:port``; without it ``$DYNMESH_ADDR``, else
    ``127.0.0.1:50051``. ``timeout`` (seconds) bounds each unary call;
    ``token`` is sent as a bearer token when given. Use it as a context
    manager or call ``close()``.
    """

    def __init__(
        self,
        addr: Optional[str] = None,
        *,
        timeout: Optional[float] = 30.0,
        token: Optional[str] = None,
        options: Optional[Sequence[tuple[str, Any]]] = None,
    ):
        self.addr = addr or os.environ.get("DYNMESH_ADDR") or DEFAULT_ADDR
        self.timeout = timeout
        self._metadata: tuple[tuple[str, str], ...] = (
            (("authorization", f"Bearer {token}"),) if token else ()
        )
        opts = [
            ("grpc.max_receive_message_length", 16 * 1024 * 1024),
            *(options or ()),
        ]
        self._channel = grpc.insecure_channel(self.addr, options=opts)
        self._stub = pb_grpc.SessionsStub(self._channel)

    # -- plumbing ---------------------------------------------------------

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Client({self.addr!r})"

    def _unary(self, method: str, request: Any, timeout: Optional[float] = None) -> Any:
        fn = getattr(self._stub, method)
        try:
            return fn(
                request,
                timeout=timeout if timeout is not None else self.timeout,
                metadata=self._metadata or None,
            )
        except grpc.RpcError as e:
            raise DynmeshError.from_rpc_error(e) from None

    def _stream(self, method: str, request: Any, timeout: Optional[float] = None) -> Iterator[Any]:
        fn = getattr(self._stub, method)
        call = fn(request, timeout=timeout, metadata=self._metadata or None)
        try:
            yield from call
        except grpc.RpcError as e:
            raise DynmeshError.from_rpc_error(e) from None
        finally:
            call.cancel()

    # -- sessions ---------------------------------------------------------

    def run_pipeline(
        self,
        path_str: PathLike,
        compute_basicGeo: bool = True,
        metrics: Union[str, Sequence[str]] = "all",
        plot_basicGeo: bool = True,
        out_dir: Optional[PathLike] = None,
        batch: bool = False,
        label: Optional[str] = None,
        request_id: Optional[str] = None,
        **keywords: Any,
    ) -> "Session":
        """Starts an analysis session, as the spec's ``run_pipeline``.

        ``path_str`` is the folder of the scenes (sent as an absolute path);
        ``metrics`` is ``'all'`` or a list of metric names; any other spec
        section can be passed as a dict keyword (``Functional_Map={...}``),
        which the daemon accepts or rejects. ``out_dir`` defaults to the
        spec's ``Results/`` beside ``path_str``. Relative paths resolve
        against the current directory. Returns at once; use
        ``Session.wait()`` or ``Session.watch()``.
        """
        yaml_text = build_config(
            path_str,
            compute_basicGeo=compute_basicGeo,
            metrics=metrics,
            plot_basicGeo=plot_basicGeo,
            **keywords,
        )
        req = pb.CreateAnalysisRequest(
            config_yaml=yaml_text,
            base_dir=os.getcwd(),
            batch=batch,
            out_dir=_abs(out_dir) if out_dir is not None else "",
            label=label or "",
            request_id=request_id or "",
        )
        return Session(self, self._unary("CreateAnalysis", req))

    def submit_config(
        self,
        config_path: PathLike,
        batch: bool = False,
        out_dir: Optional[PathLike] = None,
        label: Optional[str] = None,
        request_id: Optional[str] = None,
    ) -> "Session":
        """Starts an analysis session from a YAML config file on the daemon's
        machine (sent as an absolute path), as ``dynmesh run --config``."""
        req = pb.CreateAnalysisRequest(
            config_path=_abs(config_path),
            batch=batch,
            out_dir=_abs(out_dir) if out_dir is not None else "",
            label=label or "",
            request_id=request_id or "",
        )
        return Session(self, self._unary("CreateAnalysis", req))

    def submit_yaml(
        self,
        config_yaml: str,
        base_dir: Optional[PathLike] = None,
        batch: bool = False,
        out_dir: Optional[PathLike] = None,
        label: Optional[str] = None,
        request_id: Optional[str] = None,
    ) -> "Session":
        """Starts an analysis session from YAML text; relative paths in it
        resolve against ``base_dir`` (default: the current directory)."""
        req = pb.CreateAnalysisRequest(
            config_yaml=config_yaml,
            base_dir=_abs(base_dir) if base_dir is not None else os.getcwd(),
            batch=batch,
            out_dir=_abs(out_dir) if out_dir is not None else "",
            label=label or "",
            request_id=request_id or "",
        )
        return Session(self, self._unary("CreateAnalysis", req))

    def create_experiment(
        self,
        path: Optional[PathLike] = None,
        yaml: Union[str, Mapping[str, Any], None] = None,
        out_dir: Optional[PathLike] = None,
        base_dir: Optional[PathLike] = None,
        label: Optional[str] = None,
        request_id: Optional[str] = None,
    ) -> "Session":
        """Starts a virtual-lab experiment session (the experiment file of
        ``dynmesh lab run``), on the daemon's queue with the analyses.

        Give exactly one of ``path`` (an experiment YAML file on the daemon's
        machine, sent as an absolute path; a relative ``mesh`` or
        ``output_root`` in it resolves against its folder) or ``yaml`` (the
        text, or a dict written as YAML; relative paths resolve against
        ``base_dir``, default: the daemon's first allowed root). ``out_dir``
        is the root of the run folders (default: the file's ``output_root``,
        ``Results/Virtual_lab``). The daemon parses the experiment first: a
        bad one raises ``DynmeshError`` INVALID_ARGUMENT naming the file and
        the key. Returns at once; the run writes
        ``<out_dir>/Experiment_<NNN>_<timestamp>/<exp_name>/`` and
        ``Session.experiment_dir`` is that folder once it has started.
        """
        if (path is None) == (yaml is None):
            raise TypeError("create_experiment: give exactly one of path= or yaml=")
        fields: dict[str, Any] = {
            "out_dir": _abs(out_dir) if out_dir is not None else "",
            "label": label or "",
            "request_id": request_id or "",
        }
        if path is not None:
            fields["experiment_path"] = _abs(path)
        else:
            text = yaml if isinstance(yaml, str) else _yaml.dump(_plain(dict(yaml)))
            fields["experiment_yaml"] = text
            fields["base_dir"] = _abs(base_dir) if base_dir is not None else ""
        req = pb.CreateExperimentRequest(**fields)
        return Session(self, self._unary("CreateExperiment", req))

    def sessions(self) -> list["Session"]:
        """All sessions of the daemon, newest first."""
        resp = self._unary("List", pb.ListSessionsRequest())
        return [Session(self, s) for s in resp.sessions]

    def session(self, id: str) -> "Session":
        """One session; ``DynmeshError`` with ``NOT_FOUND`` if unknown."""
        return Session(self, self._unary("Get", pb.GetSessionRequest(id=id)))


class Session:
    """A session of the daemon. ``state``, ``info()`` and friends reflect the
    last answer of the daemon; ``refresh()`` asks again (``watch()`` and
    ``wait()`` keep it current)."""

    def __init__(self, client: Client, info: pb.Session):
        self._client = client
        self._info = info

    def __repr__(self) -> str:
        return f"Session({self.id!r}, state={self.state!r})"

    @property
    def id(self) -> str:
        return self._info.id

    @property
    def state(self) -> str:
        """'QUEUED', 'RUNNING', 'COMPLETED', 'FAILED', 'CANCELLED' or 'INTERRUPTED'."""
        return state_name(self._info.state)

    @property
    def done(self) -> bool:
        """Whether the session has ended (as of the last answer)."""
        return self.state in FINAL_STATES

    @property
    def error(self) -> str:
        return self._info.error

    @property
    def out_dir(self) -> str:
        """Absolute output root on the daemon's machine (for an experiment
        that has started: its run folder ``Experiment_<NNN>_<timestamp>``)."""
        return self._info.out_dir

    @property
    def kind(self) -> str:
        """``'analysis'`` or ``'experiment'``."""
        name = pb.SessionKind.Name(self._info.kind) if self._info.kind in pb.SessionKind.values() else ""
        return name.removeprefix("SESSION_KIND_").lower() or "unspecified"

    @property
    def experiment_dir(self) -> Optional[Path]:
        """For an experiment session that has started, the folder of its
        results on the daemon's machine (``<run folder>/<exp_name>``; read it
        with ``dynmesh.lab.load_trajectory`` when the daemon shares this
        filesystem, else use ``trajectory()``). None otherwise; call
        ``refresh()`` (or ``wait()``) first."""
        if self.kind != "experiment" or not self._info.scenes:
            return None
        run_dir = Path(self._info.out_dir)
        if not run_dir.name.startswith("Experiment_"):
            return None  # still queued
        return run_dir / self._info.scenes[0].scene

    def trajectory(self, fmt: Optional[str] = None, dest: Optional[PathLike] = None) -> list[dict[str, Any]]:
        """The frames of an experiment session, downloaded through the daemon
        (``fetch_all`` of its frames, side-cars and ``metrics.csv`` into
        ``dest`` or a temporary folder) and read with
        ``dynmesh.lab.load_trajectory(…, fmt)``."""
        from .lab import load_trajectory

        if self.kind != "experiment":
            raise DynmeshError("FAILED_PRECONDITION", f"session {self.id} is not an experiment")
        wanted = re.compile(r"(^|/)(frame_\d+(\.(obj|vtp)|_fields\.npz)|metrics\.csv)$", re.IGNORECASE)

        def load(root: Path) -> list[dict[str, Any]]:
            exp_dirs = set()
            for rel in self.artifacts():
                parts = [p for p in rel.split("/") if p not in ("", ".")]
                if not parts or ".." in parts or rel.startswith("/") or not wanted.search(rel):
                    continue
                target = root.joinpath(*parts)
                _write_atomic(target, self.fetch_bytes(rel))
                exp_dirs.add(target.parent)
            if len(exp_dirs) != 1:
                raise DynmeshError("NOT_FOUND", f"session {self.id}: no frames among its artifacts")
            return load_trajectory(exp_dirs.pop(), fmt)

        if dest is not None:
            return load(Path(dest))
        with tempfile.TemporaryDirectory(prefix="dynmesh-") as tmp:
            return load(Path(tmp))

    def info(self, refresh: bool = False) -> pb.Session:
        """The ``dynmesh.v1.Session`` message."""
        if refresh:
            self.refresh()
        return self._info

    def refresh(self) -> "Session":
        self._info = self._client._unary("Get", pb.GetSessionRequest(id=self.id))
        return self

    def cancel(self) -> "Session":
        """Asks the session to stop after the current frame (it ends as
        CANCELLED). ``DynmeshError`` with ``FAILED_PRECONDITION`` if it has
        already ended."""
        self._info = self._client._unary("Cancel", pb.CancelRequest(id=self.id))
        return self

    # -- events -----------------------------------------------------------

    def watch(self, from_seq: int = 0, timeout: Optional[float] = None) -> Iterator[Event]:
        """The session's events from ``from_seq`` (0: all), replayed and then
        live; the iteration ends after the final state change. ``timeout``
        bounds the whole stream (``DynmeshError`` DEADLINE_EXCEEDED)."""
        req = pb.WatchRequest(id=self.id, from_seq=from_seq)
        for raw in self._client._stream("Watch", req, timeout=timeout):
            ev = from_proto(raw)
            if isinstance(ev, StateEvent):
                name = f"SESSION_STATE_{ev.state}"
                if name in pb.SessionState.keys():
                    self._info.state = pb.SessionState.Value(name)
            yield ev

    def wait(self, timeout: Optional[float] = None, raise_on_failure: bool = True) -> str:
        """Blocks until the session ends and returns its final state
        ('COMPLETED', 'CANCELLED', 'INTERRUPTED' or 'FAILED').

        With ``raise_on_failure`` (the default) a FAILED session raises
        ``SessionFailedError`` carrying the session's error text instead.
        ``TimeoutError`` when ``timeout`` seconds pass first.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        last_seq = 0
        while True:
            self.refresh()
            if self.done:
                break
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                raise TimeoutError(f"session {self.id} still {self.state} after {timeout} s")
            seen = last_seq
            try:
                for ev in self.watch(from_seq=last_seq + 1, timeout=remaining):
                    last_seq = max(last_seq, ev.seq)
                if last_seq == seen:
                    time.sleep(0.2)  # the stream ended without news: poll gently
            except DynmeshError as e:
                if e.code == "DEADLINE_EXCEEDED":
                    raise TimeoutError(
                        f"session {self.id} still {self.state} after {timeout} s"
                    ) from None
                if e.code != "UNAVAILABLE":
                    raise
                time.sleep(0.5)  # the daemon restarts: ask again
        if self.state == "FAILED" and raise_on_failure:
            raise SessionFailedError(self.id, self.error or "(no error text)")
        return self.state

    # -- artifacts --------------------------------------------------------

    def artifacts(self, refresh: bool = True) -> list[str]:
        """Relative paths of the result files written so far."""
        if refresh:
            self.refresh()
        return [a.path for a in self._info.artifacts]

    def artifact_infos(self, refresh: bool = True) -> list[pb.Artifact]:
        """The ``Artifact`` messages (path, size_bytes, scene, kind)."""
        if refresh:
            self.refresh()
        return list(self._info.artifacts)

    def fetch_bytes(self, path: str) -> bytes:
        """The content of one result file (``path`` as in ``artifacts()``)."""
        buf = bytearray()
        total = None
        req = pb.FetchArtifactRequest(id=self.id, path=path)
        for chunk in self._client._stream("FetchArtifact", req):
            if chunk.offset != len(buf):
                raise DynmeshError(
                    "DATA_LOSS", f"{path}: chunk at offset {chunk.offset}, expected {len(buf)}"
                )
            buf.extend(chunk.data)
            total = chunk.total_size
        if total is not None and total != len(buf):
            raise DynmeshError("DATA_LOSS", f"{path}: got {len(buf)} of {total} bytes")
        return bytes(buf)

    def fetch(self, path: str, dest: Optional[PathLike] = None) -> Path:
        """Downloads one result file. ``dest`` is a file path, or an existing
        directory (the file keeps its name), or None (the current directory).
        Returns the written path."""
        data = self.fetch_bytes(path)
        name = posixpath.basename(path)
        target = Path(dest) if dest is not None else Path.cwd() / name
        if target.is_dir():
            target = target / name
        _write_atomic(target, data)
        return target

    def fetch_all(self, out_dir: PathLike) -> list[Path]:
        """Downloads every result file into ``out_dir``, keeping the relative
        layout (``scene1/Basic_Geometry/features_computed.csv``, ...)."""
        root = Path(out_dir)
        written = []
        for rel in self.artifacts():
            parts = [p for p in rel.split("/") if p not in ("", ".")]
            if not parts or ".." in parts or rel.startswith("/"):
                raise DynmeshError("INVALID_ARGUMENT", f"unsafe artifact path {rel!r}")
            target = root.joinpath(*parts)
            _write_atomic(target, self.fetch_bytes(rel))
            written.append(target)
        return written

    def result_table(self, table: str = "Basic_Geometry", scene: Optional[str] = None) -> Any:
        """A result table of the session, from its CSV file (for
        ``Basic_Geometry``: ``<scene>/Basic_Geometry/features_computed.csv``)
        as a pandas DataFrame when pandas is importable, else a list of dicts.

        With ``scene=None`` and one scene, that scene's table; with several
        scenes a dict ``{scene: table}``. ``KeyError`` when there is none.
        """
        found = self._table_files(table)
        if scene is not None:
            if scene not in found:
                raise KeyError(
                    f"session {self.id}: no {table} table for scene {scene!r} "
                    f"(scenes with one: {sorted(found)})"
                )
            return parse_csv(self.fetch_bytes(found[scene]))
        if not found:
            raise KeyError(
                f"session {self.id}: no {table} table among its artifacts "
                f"({len(self._info.artifacts)} files, state {self.state})"
            )
        if len(found) == 1:
            (path,) = found.values()
            return parse_csv(self.fetch_bytes(path))
        return {s: parse_csv(self.fetch_bytes(p)) for s, p in sorted(found.items())}

    def reeb_graphs(self, scene: Optional[str] = None) -> list[Any]:
        """The session's Reeb graphs (``<scene>/Reeb_Graphs/Reeb_T*.json``) in
        frame order, as ``networkx`` graphs when networkx is importable, else
        as the node-link dicts. ``scene`` is needed when the session has
        several scenes."""
        import json

        paths = [a.path for a in self.artifact_infos() if re.search(r"/Reeb_Graphs/Reeb_T\d+\.json$", a.path)]
        scenes = sorted({p.split("/")[-3] for p in paths})
        if scene is None:
            if len(scenes) > 1:
                raise KeyError(f"session {self.id}: graphs of several scenes {scenes}; pass scene=")
        else:
            paths = [p for p in paths if p.split("/")[-3] == scene]
        paths.sort(key=lambda p: int(re.search(r"Reeb_T(\d+)\.json$", p).group(1)))
        docs = [json.loads(self.fetch_bytes(p)) for p in paths]
        try:
            import networkx as nx
        except ImportError:
            return docs
        return [nx.node_link_graph(d, edges="links" if "links" in d else "edges") for d in docs]

    def functional_maps(self, scene: Optional[str] = None) -> list[dict[str, Any]]:
        """The session's functional maps in time order, one dict per pair of
        consecutive frames: ``{'source': 0, 'target': 1, 'C': (k2, k1) float64
        array (FMC_T0000_T0001.npy), 'p2p': int64 array (FMV_T0001_T0000.npy:
        entry j = vertex of the source frame matched to vertex j of the
        target)}``. Needs numpy. ``scene`` is needed when the session has
        several scenes."""
        import io

        import numpy as np

        pat = re.compile(r"/Transform_Matrices/FMC_T(\d+)_T(\d+)\.npy$")
        paths = [a.path for a in self.artifact_infos() if pat.search(a.path)]
        scenes = sorted({p.split("/")[-3] for p in paths})
        if scene is None:
            if len(scenes) > 1:
                raise KeyError(f"session {self.id}: maps of several scenes {scenes}; pass scene=")
        else:
            paths = [p for p in paths if p.split("/")[-3] == scene]
        out = []
        for p in sorted(paths, key=lambda p: int(pat.search(p).group(1))):
            m = pat.search(p)
            s, t = int(m.group(1)), int(m.group(2))
            v_path = p[: m.start()] + f"/Transform_Matrices/FMV_T{t:04d}_T{s:04d}.npy"
            out.append(
                {
                    "source": s,
                    "target": t,
                    "C": np.load(io.BytesIO(self.fetch_bytes(p))),
                    "p2p": np.load(io.BytesIO(self.fetch_bytes(v_path))),
                }
            )
        return out

    def physical_fields(self, frame: int, scene: Optional[str] = None) -> dict[str, Any]:
        """The physical fields of one frame (``Physical_fields/frame_0000.npz``)
        as a dict of numpy arrays (``vertices``, ``faces`` and every field)."""
        import io

        import numpy as np

        name = f"/Physical_fields/frame_{frame:04d}.npz"
        paths = [a.path for a in self.artifact_infos() if a.path.endswith(name)]
        if scene is not None:
            paths = [p for p in paths if p.split("/")[-3] == scene]
        if not paths:
            raise KeyError(f"session {self.id}: no {name.lstrip('/')} (was compute_physic_fields on?)")
        if len(paths) > 1:
            raise KeyError(f"session {self.id}: {name.lstrip('/')} in several scenes; pass scene=")
        with np.load(io.BytesIO(self.fetch_bytes(paths[0]))) as z:
            return {k: z[k] for k in z.files}

    def _table_files(self, table: str) -> dict[str, str]:
        """{scene: artifact path} of the table's CSV."""
        wanted = TABLE_FILES.get(table)
        found: dict[str, str] = {}
        for a in self.artifact_infos():
            parts = a.path.split("/")
            if len(parts) < 2 or not a.path.endswith(".csv") or parts[-2] != table:
                continue
            if wanted is not None and parts[-1] != wanted:
                continue
            scene = a.scene or (parts[-3] if len(parts) >= 3 else "")
            found.setdefault(scene, a.path)
        return found


def _write_atomic(target: Path, data: bytes) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
