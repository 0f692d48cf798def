"""Shimadzu Trapezium X raw-data CSV, in its block layout, in English or Japanese.

Trapezium X writes a block of test conditions (``name,value`` lines), then per specimen a
block: a row of channel names (``Time``, ``Force``, ``Stroke``; Japanese ``時間``,
``試験力``, ``変位`` or ``ストローク``), a units row (``sec``, ``N``, ``mm``) and the
values down to a blank line. A Japanese installation writes Shift-JIS: the Japanese channel
names are recognised in it (byte statistics cannot tell Shift-JIS from GBK or cp1250), and
a file whose names are not recognised is refused with the line to set
(``encoding = "shift_jis"`` in a ``[formats.NAME]`` table). The first specimen's block is
read; the metadata's ``blocks`` counts them.
"""

from __future__ import annotations

import warnings
from typing import Any

import pandas as pd

from stretchcap.errors import StretchcapWarning
from stretchcap.io._common import Source
from stretchcap.io.tensile_layout import TensileFormat, find_header, read_laid_out
from stretchcap.io.tensile_vocabulary import VENDOR_MARKS, cells, decoded_head, delimiter

__all__ = ["read_trapezium", "sniff_trapezium"]

TRAPEZIUM_WORDS = VENDOR_MARKS["Trapezium"][1]
"""Channel names of Trapezium's exports (one of them, with a header found, tells it)."""


def read_trapezium(
    path: Source, fmt: TensileFormat | None = None, encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a Trapezium X raw-data CSV (its first specimen block).

    Parameters
    ----------
    path : path-like
    fmt : TensileFormat, optional
        A ``[formats.NAME]`` description; what it sets wins.
    encoding : str, optional
        Detected when not given: UTF-8, else Shift-JIS where its Japanese names read so.

    Returns
    -------
    data, metadata
        As :func:`~stretchcap.io.tensile_layout.read_tensile_table`; ``blocks`` the number
        of specimen blocks in the file (a note when more than one).
    """
    data, meta = read_laid_out(
        path, fmt or TensileFormat("trapezium", preset=True), encoding, one_block=True
    )
    if meta["blocks"] > 1:
        note = (
            f"{meta['source']}: {meta['blocks']} specimen blocks; the first (header line "
            f"{meta['header_line']}) read: export one specimen per file to read another"
        )
        meta["notes"].append(note)
        warnings.warn(note, StretchcapWarning, stacklevel=2)
    return data, meta


def sniff_trapezium(head: bytes) -> bool:
    """A header of Trapezium channel names (:data:`TRAPEZIUM_WORDS`), in UTF-8 or Shift-JIS."""
    if b"\x00" in head:
        return False
    text, _ = decoded_head(head, None)
    lines = text.split("\n")
    sep = delimiter(lines[:60])
    rows = [cells(ln, sep) for ln in lines]
    at = find_header(rows)
    return at is not None and any(w in " ".join(rows[at]).lower() for w in TRAPEZIUM_WORDS)
