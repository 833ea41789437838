"""Result tables (the CSV files of a session) as pandas DataFrames, or as
lists of dicts when pandas is not installed."""

from __future__ import annotations

import csv
import io
import math
from typing import Any, Union


def _value(s: str) -> Any:
    t = s.strip()
    if t in ("True", "true", "TRUE"):
        return True
    if t in ("False", "false", "FALSE"):
        return False
    if t in ("", "nan", "NaN", "NAN", "NA", "null"):
        return math.nan
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return s


def parse_csv_records(data: bytes) -> list[dict[str, Any]]:
    """Rows of a CSV as dicts; the first column (the label, e.g. ``frame``)
    stays a string, ``True``/``False`` become bools, ``nan`` a float NaN,
    integers ints and other numbers floats."""
    reader = csv.reader(io.StringIO(data.decode("utf-8")))
    rows = list(reader)
    if not rows:
        return []
    header = rows[0]
    out = []
    for rec in rows[1:]:
        if not rec:
            continue
        row: dict[str, Any] = {}
        for i, (name, s) in enumerate(zip(header, rec)):
            row[name] = s if i == 0 else _value(s)
        out.append(row)
    return out


def have_pandas() -> bool:
    try:
        import pandas  # noqa: F401
    except ImportError:
        return False
    return True


def parse_csv(data: bytes) -> Union["pandas.DataFrame", list[dict[str, Any]]]:  # noqa: F821
    """A pandas DataFrame when pandas is importable, else a list of dicts."""
    try:
        import pandas as pd
    except ImportError:
        return parse_csv_records(data)
    # keep_default_na with the label column as text: a frame called "nan"
    # stays a string.
    df = pd.read_csv(io.BytesIO(data))
    if len(df.columns):
        first = df.columns[0]
        df[first] = df[first].astype(str)
    return df
