"""Imada force-gauge / test-stand export (CSV with ``KEY = value`` header lines).

Layout: header lines ``KEY = value[,value2]`` (``UNIT = N,mm``, ``DATA COUNT = 38668,``,
``RECORDING RATE = 0.0005,`` the sample interval in s; ``---`` for "no value"), then rows
``force,displacement`` without a column header and without a time column. Time is the row
index times the recording interval, starting at 0 with the first sample.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pandas as pd

from stretchcap.errors import InputFileError
from stretchcap.io._common import Source, decode, numeric_body, read_bytes, si_factor, to_number

__all__ = ["read_imada", "parse_imada"]

_KEY = re.compile(r"^\s*([A-Z0-9][A-Z0-9 ]*?)\s*=\s*(.*)$")


def read_imada(path: Source) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read an Imada force/displacement export.

    Returns
    -------
    data : pandas.DataFrame
        ``time_s`` [s] (row index × recording interval), ``load_n`` [N], ``extension_m`` [m].
    metadata : dict
        ``header`` (each key → list of values, numbers as float, ``---`` as None),
        ``sample_interval_s``, ``units`` (as written), ``file_date`` (as written), ``source``.

    Raises
    ------
    InputFileError
        No header, a missing ``RECORDING RATE``, a unit that does not fit, a non-numeric row,
        or fewer rows than ``DATA COUNT`` says (a truncated file).
    """
    return parse_imada(path)


def parse_imada(source: Source) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Parse an Imada export from a path, open file or text. See :func:`read_imada`."""
    data, name = read_bytes(source)
    text, enc = decode(data, name)
    lines = text.split("\n")
    header: dict[str, list[Any]] = {}
    n = 0
    while n < len(lines) and (m := _KEY.match(lines[n].rstrip("\r"))):
        header[m.group(1)] = [_value(v) for v in m.group(2).split(",")]
        n += 1
    if not header:
        raise InputFileError(name, "no 'KEY = value' header lines (not an Imada export)", 1)
    interval = (header.get("RECORDING RATE") or [None])[0]
    if not isinstance(interval, float) or not interval > 0:
        raise InputFileError(name, "RECORDING RATE (sample interval in s) missing or not > 0")
    units = [u for u in header.get("UNIT", ["N", "mm"]) if u is not None]
    if len(units) < 2:
        raise InputFileError(name, f"UNIT needs force and displacement units, got {units}")
    f_force = si_factor("force", str(units[0]), "force", name)
    f_length = si_factor("length", str(units[1]), "displacement", name)
    offset = len("\n".join(lines[:n]).encode(enc)) + 1
    df = numeric_body(
        data[offset:], name, first_line=n + 1, names=["force", "disp"], encoding=enc, sep=","
    )
    nan = np.flatnonzero(df.isna().any(axis=1).to_numpy())
    if nan.size:
        raise InputFileError(name, "incomplete row (force,displacement)", n + 1 + int(nan[0]))
    count = (header.get("DATA COUNT") or [None])[0]
    if isinstance(count, float) and len(df) < count:
        raise InputFileError(
            name, f"truncated: DATA COUNT = {count:g} but {len(df)} rows", n + len(df)
        )
    out = pd.DataFrame(
        {
            "time_s": np.arange(len(df)) * interval,
            "load_n": df["force"].to_numpy(dtype=float) * f_force,
            "extension_m": df["disp"].to_numpy(dtype=float) * f_length,
        }
    )
    metadata = {
        "source": name,
        "header": header,
        "sample_interval_s": interval,
        "units": units[:2],
        "file_date": (header.get("FILE DATE") or [None])[0],
    }
    return out, metadata


def _value(text: str) -> Any:
    s = text.strip()
    if s in ("", "---"):
        return None
    number = to_number(s)
    return s if number is None else number
