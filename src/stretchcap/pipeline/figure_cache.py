"""The figure cache of an output folder: each figure is drawn again only when what it shows
changed (issue 13). ``figures/.cache.json`` maps a figure's name to :func:`figure_keys`; an
unchanged rerun copies the earlier run's files instead of drawing (and never imports
matplotlib)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from stretchcap import __version__
from stretchcap._hashing import code_sha256
from stretchcap._output import jsonable

__all__ = ["FIGURE_CACHE", "cached_keys", "figure_keys"]

FIGURE_CACHE = ".cache.json"
"""In a figures folder: figure name → the key of the data it was drawn from."""


def figure_keys(
    names: Iterable[str], png_dpi: int, results: Mapping[str, Any], *tables: pd.DataFrame | None
) -> dict[str, str]:
    """SHA-256 per figure name of what the figures are drawn from: the results, the tidy
    tables (values, columns and index), the stretchcap version and the PNG resolution."""
    h = hashlib.sha256(f"{__version__}\0{code_sha256()}\0{png_dpi}\0".encode())
    h.update(json.dumps(jsonable(results), sort_keys=True, default=str).encode())
    for table in tables:
        if table is None:
            h.update(b"\0none")
            continue
        h.update(json.dumps([str(c) for c in table.columns]).encode())
        h.update(pd.util.hash_pandas_object(table, index=True).to_numpy().tobytes())
    common = h.hexdigest()
    return {n: hashlib.sha256(f"{n}\0{common}".encode()).hexdigest() for n in names}


def cached_keys(folder: Path | None) -> dict[str, str]:
    """The figure cache of an earlier figures folder ({} when missing or unreadable)."""
    if folder is None:
        return {}
    try:
        keys = json.loads((folder / FIGURE_CACHE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return keys if isinstance(keys, dict) else {}
