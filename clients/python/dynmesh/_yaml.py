"""A small YAML emitter for configs (dicts, lists and scalars), so the client
needs no YAML library. Strings are double-quoted (JSON escapes are valid YAML),
booleans are ``true``/``false``, None is ``null``, NaN/inf are ``.nan``/``.inf``."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any


def _scalar(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)
    if hasattr(v, "__fspath__"):
        v = str(v.__fspath__())
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    # numpy scalars and the like
    if hasattr(v, "item"):
        return _scalar(v.item())
    raise TypeError(f"cannot write {type(v).__name__} value {v!r} to the YAML config")


def _is_seq(v: Any) -> bool:
    return isinstance(v, Sequence) and not isinstance(v, (str, bytes, bytearray))


def _is_flat(v: Any) -> bool:
    return not isinstance(v, Mapping) and not _is_seq(v)


def _key(k: Any) -> str:
    if not isinstance(k, str):
        k = str(k)
    if k and all(c.isalnum() or c in "_-." for c in k) and not k[0] in "-.":
        return k
    return json.dumps(k, ensure_ascii=False)


def _emit(v: Any, indent: int, out: list[str]) -> None:
    pad = "  " * indent
    if isinstance(v, Mapping):
        for k, item in v.items():
            if isinstance(item, Mapping) and item:
                out.append(f"{pad}{_key(k)}:")
                _emit(item, indent + 1, out)
            elif _is_seq(item) and item and not all(_is_flat(x) for x in item):
                out.append(f"{pad}{_key(k)}:")
                _emit(item, indent + 1, out)
            else:
                out.append(f"{pad}{_key(k)}: {_inline(item)}")
    elif _is_seq(v):
        for item in v:
            if isinstance(item, Mapping) and item:
                sub: list[str] = []
                _emit(item, 0, sub)
                out.append(f"{pad}- {sub[0]}")
                out.extend(f"{pad}  {line}" for line in sub[1:])
            elif _is_seq(item) and item and not all(_is_flat(x) for x in item):
                out.append(f"{pad}-")
                _emit(item, indent + 1, out)
            else:
                out.append(f"{pad}- {_inline(item)}")
    else:
        out.append(pad + _scalar(v))


def _inline(v: Any) -> str:
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_key(k)}: {_inline(x)}" for k, x in v.items()) + "}"
    if _is_seq(v):
        return "[" + ", ".join(_inline(x) for x in v) + "]"
    return _scalar(v)


def dump(doc: Mapping[str, Any]) -> str:
    """The YAML text of a mapping (block style; flat lists inline)."""
    out: list[str] = []
    _emit(doc, 0, out)
    return "\n".join(out) + "\n"
