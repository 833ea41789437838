"""Reading virtual-lab results (``dynmesh lab run`` and experiment sessions
of the daemon) with numpy alone.

An experiment folder ``<root>/Experiment_<NNN>_<timestamp>/<exp_name>/``
holds one file per saved frame and format (``frame_0000.obj``,
``frame_0000.vtp``, ...), a ``frame_XXXX_fields.npz`` side-car with the point
fields of the geometry-only formats, ``metrics.csv`` (one row per saved
frame), ``params.json`` and ``log_output.txt``::

    from dynmesh.lab import load_trajectory, read_metrics
    frames = load_trajectory(exp_dir)            # VTP when there is, else OBJ
    frames[-1]["time"], frames[-1]["vertices"].shape, frames[-1]["fields"]["velocity"].shape
    metrics = read_metrics(exp_dir)              # {"Time": array, "Volume": array, ...}

Readable formats: OBJ (with its ``.npz`` side-car) and VTP (ASCII, or
base64 ``binary`` DataArrays, uncompressed), as the engine writes them. PLY
and STL frames are not read here (``dynmesh`` in Rust reads them:
``dynmesh_trajectory::load_trajectory``).
"""

from __future__ import annotations

import base64
import csv
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]

#: The metrics file of an experiment folder.
METRICS_FILE = "metrics.csv"
#: Side-car key of the STL vertex numbering (not a field).
STL_ORDER_KEY = "__stl_vertex_order__"
#: The order ``load_trajectory`` picks a format in when none is given.
LOAD_PREFERENCE = ("vtp", "obj", "ply", "stl")
READABLE = ("vtp", "obj")

_FRAME_RE = re.compile(r"^frame_(\d+)\.(obj|ply|stl|vtp)$", re.IGNORECASE)


class TrajectoryError(ValueError):
    """A frame, side-car or metrics file that cannot be read; the message
    names the file."""


def _frame_files(exp_dir: Path) -> dict[str, list[tuple[int, Path]]]:
    found: dict[str, list[tuple[int, Path]]] = {}
    try:
        entries = list(os.scandir(exp_dir))
    except OSError as e:
        raise TrajectoryError(f"{exp_dir}: cannot list folder: {e.strerror or e}") from None
    for entry in entries:
        m = _FRAME_RE.match(entry.name)
        if m is None or entry.is_dir():
            continue
        found.setdefault(m.group(2).lower(), []).append((int(m.group(1)), Path(entry.path)))
    for files in found.values():
        files.sort()
    return found


def _resolve_dir(exp_dir: PathLike) -> Path:
    """The experiment folder: ``exp_dir`` itself, or, for a run folder
    (``Experiment_<NNN>_<timestamp>``) holding one experiment, that one."""
    d = Path(exp_dir)
    if not d.is_dir():
        raise TrajectoryError(f"{d}: not a folder")
    if _frame_files(d) or (d / METRICS_FILE).is_file():
        return d
    subs = [s for s in d.iterdir() if s.is_dir() and ((s / METRICS_FILE).is_file() or _frame_files(s))]
    if len(subs) == 1:
        return subs[0]
    return d


# -- OBJ and side-car -------------------------------------------------------


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as e:
        raise TrajectoryError(f"{path}: cannot read file: {e.strerror or e}") from None
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            if len(parts) < 4:
                raise TrajectoryError(f"{path}:{lineno}: a vertex needs three coordinates")
            try:
                verts.append([float(parts[1]), float(parts[2]), float(parts[3])])
            except ValueError:
                raise TrajectoryError(f"{path}:{lineno}: unparsable vertex {line.strip()!r}") from None
        elif parts[0] == "f":
            idx = []
            for tok in parts[1:]:
                try:
                    k = int(tok.split("/", 1)[0])
                except ValueError:
                    raise TrajectoryError(f"{path}:{lineno}: unparsable face index {tok!r}") from None
                k = k - 1 if k > 0 else len(verts) + k
                if not 0 <= k < len(verts):
                    raise TrajectoryError(f"{path}:{lineno}: face index {tok} out of range")
                idx.append(k)
            if len(idx) < 3:
                raise TrajectoryError(f"{path}:{lineno}: a face needs at least 3 vertices")
            # polygons as triangle fans
            faces.extend([idx[0], idx[j], idx[j + 1]] for j in range(1, len(idx) - 1))
    if not verts or not faces:
        raise TrajectoryError(f"{path}: no vertices or no faces")
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def _read_side_car(path: Path, n_vertices: int) -> dict[str, np.ndarray]:
    if not path.is_file():
        return {}
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as e:  # zipfile / format errors
        raise TrajectoryError(f"{path}: not a readable .npz file: {e}") from None
    fields = {}
    for name, a in arrays.items():
        if name == STL_ORDER_KEY:
            continue
        if a.shape[:1] != (n_vertices,) or a.ndim not in (1, 2) or (a.ndim == 2 and a.shape[1] != 3):
            raise TrajectoryError(
                f"{path}: field {name!r}: shape {a.shape} is neither ({n_vertices},) nor ({n_vertices}, 3)"
            )
        fields[name] = a.astype(np.float64, copy=False)
    return fields


# -- VTP ----------------------------------------------------------------------

_VTK_TYPES = {
    "Float64": "f8",
    "Float32": "f4",
    "Int8": "i1",
    "Int16": "i2",
    "Int32": "i4",
    "Int64": "i8",
    "UInt8": "u1",
    "UInt16": "u2",
    "UInt32": "u4",
    "UInt64": "u8",
}


def _decode_binary(raw: bytes, hdtype: np.dtype) -> Optional[bytes]:
    """The data of an inline ``binary`` DataArray: a byte-count header and
    the data, base64-encoded together (as dynmesh writes them) or each on
    its own (as VTK may)."""
    h = hdtype.itemsize
    try:
        data = base64.b64decode(raw, validate=True)
        if len(data) >= h and len(data) == h + int(np.frombuffer(data[:h], dtype=hdtype)[0]):
            return data[h:]
    except ValueError:
        pass
    hchars = 4 * ((h + 2) // 3)
    try:
        head = base64.b64decode(raw[:hchars], validate=True)
        body = base64.b64decode(raw[hchars:], validate=True)
    except ValueError:
        return None
    if len(head) < h:
        return None
    count = int(np.frombuffer(head[:h], dtype=hdtype)[0])
    return body[:count] if len(body) >= count else None


def _vtp_array(path: Path, el: ET.Element, header: str, big: bool) -> np.ndarray:
    name = el.get("Name", "?")
    vtype = el.get("type", "")
    if vtype not in _VTK_TYPES:
        raise TrajectoryError(f"{path}: DataArray {name!r}: unsupported type {vtype!r}")
    dtype = np.dtype(_VTK_TYPES[vtype]).newbyteorder(">" if big else "<")
    fmt = el.get("format", "ascii")
    text = el.text or ""
    if fmt == "ascii":
        try:
            values = np.array(text.split(), dtype=np.float64)
        except ValueError:
            raise TrajectoryError(f"{path}: DataArray {name!r}: unparsable number") from None
        return values.astype(dtype.newbyteorder("="), copy=False) if dtype.kind != "f" else values
    if fmt == "binary":
        hdtype = np.dtype("u8" if header == "UInt64" else "u4").newbyteorder(">" if big else "<")
        raw = "".join(text.split()).encode("ascii")
        body = _decode_binary(raw, hdtype)
        if body is None or len(body) % dtype.itemsize:
            raise TrajectoryError(f"{path}: DataArray {name!r}: invalid base64 data or byte count")
        return np.frombuffer(body, dtype=dtype).astype(dtype.newbyteorder("="))
    raise TrajectoryError(f"{path}: DataArray {name!r}: format {fmt!r} is not supported (ascii or binary)")


def _read_vtp(path: Path) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise TrajectoryError(f"{path}: not a readable VTP file: {e}") from None
    if root.get("compressor"):
        raise TrajectoryError(f"{path}: compressed VTP ({root.get('compressor')}) is not supported")
    header = root.get("header_type", "UInt32")
    big = root.get("byte_order", "LittleEndian") == "BigEndian"
    piece = root.find("./PolyData/Piece")
    if piece is None:
        raise TrajectoryError(f"{path}: no <PolyData><Piece> element")
    pts = piece.find("./Points/DataArray")
    if pts is None:
        raise TrajectoryError(f"{path}: Points: no DataArray")
    vertices = _vtp_array(path, pts, header, big).astype(np.float64)
    if vertices.size % 3:
        raise TrajectoryError(f"{path}: Points: {vertices.size} values is not a multiple of 3")
    vertices = vertices.reshape(-1, 3)
    n = len(vertices)
    polys = {el.get("Name"): el for el in piece.findall("./Polys/DataArray")}
    if "connectivity" not in polys or "offsets" not in polys:
        raise TrajectoryError(f"{path}: Polys: no 'connectivity' and 'offsets' DataArrays")
    conn = _vtp_array(path, polys["connectivity"], header, big).astype(np.int64)
    offs = _vtp_array(path, polys["offsets"], header, big).astype(np.int64)
    starts = np.concatenate([[0], offs[:-1]])
    sizes = offs - starts
    if len(offs) == 0 or np.any(sizes < 3) or offs[-1] != len(conn):
        raise TrajectoryError(f"{path}: Polys: offsets do not match the connectivity")
    if np.all(sizes == 3):
        faces = conn.reshape(-1, 3)
    else:
        tri = []
        for s, k in zip(starts, sizes):
            p = conn[s : s + k]
            tri.extend([p[0], p[j], p[j + 1]] for j in range(1, k - 1))
        faces = np.asarray(tri, dtype=np.int64)
    if faces.size and (faces.min() < 0 or faces.max() >= n):
        raise TrajectoryError(f"{path}: Polys/connectivity: vertex index out of range")
    fields = {}
    for el in piece.findall("./PointData/DataArray"):
        name = el.get("Name", "")
        comps = int(el.get("NumberOfComponents", "1"))
        values = _vtp_array(path, el, header, big).astype(np.float64, copy=False)
        if values.size != n * comps:
            raise TrajectoryError(f"{path}: PointData {name!r}: {values.size} values for {n} points × {comps}")
        if comps == 1:
            fields[name] = values
        elif comps == 3:
            fields[name] = values.reshape(n, 3)
        # other component counts (texture coordinates of another tool) are skipped
    return vertices, faces, fields


# -- public -------------------------------------------------------------------


def read_metrics(exp_dir: PathLike) -> dict[str, np.ndarray]:
    """``metrics.csv`` of an experiment folder (or the file itself) as
    ``{column: float64 array}``, one entry per saved frame, in the file's
    column order (``Time``, ``Step``, ``dt``, ``Area``, ``Volume``, ...).
    ``nan``/``inf`` are read as such, ``True``/``False`` as 1/0.
    ``pandas.DataFrame(read_metrics(d))`` gives a table."""
    p = Path(exp_dir)
    if p.is_dir():
        p = _resolve_dir(p) / METRICS_FILE
    try:
        with open(p, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise TrajectoryError(f"{p}: cannot read file: {e.strerror or e}") from None
    if not rows:
        raise TrajectoryError(f"{p}: empty file (no header)")
    header = rows[0]
    cols: list[list[float]] = [[] for _ in header]
    for lineno, rec in enumerate(rows[1:], start=2):
        if not rec:
            continue
        if len(rec) != len(header):
            raise TrajectoryError(f"{p}:{lineno}: {len(rec)} values, the header has {len(header)} columns")
        for k, s in enumerate(rec):
            t = s.strip()
            if t in ("True", "False"):
                cols[k].append(1.0 if t == "True" else 0.0)
                continue
            try:
                cols[k].append(float(t) if t else float("nan"))
            except ValueError:
                raise TrajectoryError(f"{p}:{lineno}: column {header[k]!r}: unparsable value {s!r}") from None
    return {name: np.asarray(v, dtype=np.float64) for name, v in zip(header, cols)}


def load_trajectory(exp_dir: PathLike, fmt: Optional[str] = None) -> list[dict[str, Any]]:
    """Every frame saved in an experiment folder, in index order, as dicts::

        {"index": 3, "time": 0.03, "vertices": (n, 3) float64, "faces": (m, 3) int64,
         "fields": {"concentration": (n,), "velocity": (n, 3), ...}, "path": Path}

    ``fmt`` is ``"vtp"`` or ``"obj"``; ``None`` takes VTP when the folder has
    it, else OBJ. Fields come from the VTP point data or from the OBJ's
    ``frame_XXXX_fields.npz`` side-car (none without one). ``time`` is row k
    of the ``Time`` column of ``metrics.csv`` for the k-th frame (``None``
    without it). A run folder holding one experiment is accepted too.
    ``TrajectoryError`` (a ``ValueError``) names the file that cannot be read.
    """
    d = _resolve_dir(exp_dir)
    found = _frame_files(d)
    if fmt is None:
        fmt = next((f for f in LOAD_PREFERENCE if f in found), None)
        if fmt is None:
            raise TrajectoryError(f"{d}: no frame_XXXX.vtp, .obj, .ply or .stl file")
    fmt = fmt.lower().lstrip(".")
    if fmt not in READABLE:
        raise TrajectoryError(
            f"{d}: {fmt} frames cannot be read by the Python client (it reads {', '.join(READABLE)})"
        )
    files = found.get(fmt, [])
    if not files:
        others = ", ".join(f for f in LOAD_PREFERENCE if f in found)
        hint = f"; the folder has {others} frames" if others else ""
        raise TrajectoryError(f"{d}: no frame_XXXX.{fmt} file{hint}")
    for (a, pa), (b, pb) in zip(files, files[1:]):
        if a == b:
            raise TrajectoryError(f"{pb}: frame {a} is stored twice (also as {pa})")
    times = None
    if (d / METRICS_FILE).is_file():
        m = read_metrics(d / METRICS_FILE)
        times = m.get("Time", m.get("time"))
    frames = []
    for k, (index, path) in enumerate(files):
        if fmt == "vtp":
            vertices, faces, fields = _read_vtp(path)
        else:
            vertices, faces = _read_obj(path)
            fields = _read_side_car(path.with_name(f"{path.stem}_fields.npz"), len(vertices))
        t = None
        if times is not None and k < len(times) and not np.isnan(times[k]):
            t = float(times[k])
        frames.append(
            {"index": index, "time": t, "vertices": vertices, "faces": faces, "fields": fields, "path": path}
        )
    return frames


__all__ = ["METRICS_FILE", "TrajectoryError", "load_trajectory", "read_metrics"]
