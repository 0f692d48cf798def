"""ZwickRoell testXpert II and testXpert III exports of a test's channels.

testXpert II writes its ASCII export TAB-separated, with a decimal comma in a German
installation: a row of channel names (``Prüfzeit``, ``Standardkraft``, ``Standardweg``;
English ``Test time``, ``Standard force``, ``Standard travel``), a bare units row under it
(``s  N  mm``, no brackets) and the values. testXpert III writes ``;`` and numbers in
e-notation with a decimal comma (``1,234560E+01``), and adds the crosshead's absolute
position (``Traversenposition absolut``, ``Grip to grip separation``), which is not the
extension: it is read as the extension only with ``extension_from_position = true``.

Both are :func:`~stretchcap.io.tensile_layout.read_tensile_table` with the layout given;
a ``[formats.NAME]`` description (``fmt``) overrides it key by key.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

from stretchcap.io._common import Source
from stretchcap.io.tensile_layout import TensileFormat, find_header, read_laid_out
from stretchcap.io.tensile_vocabulary import VENDOR_MARKS, cells, decoded_head

__all__ = ["read_testxpert2", "read_testxpert3", "sniff_testxpert2", "sniff_testxpert3"]

ZWICK_WORDS = (*VENDOR_MARKS["testXpert"][1], "test time")
"""Channel names testXpert writes (any one, with a header found, tells its export): its
marks in the one vocabulary (:data:`~stretchcap.io.tensile_vocabulary.VENDOR_MARKS`) and
``test time``."""


def read_testxpert2(
    path: Source, fmt: TensileFormat | None = None, encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a testXpert II ASCII export (TAB, decimal comma, a bare units row).

    Parameters
    ----------
    path : path-like
    fmt : TensileFormat, optional
        A ``[formats.NAME]`` description; what it sets wins over the layout above.
    encoding : str, optional
        Detected when not given (testXpert II writes the Windows code page).

    Returns
    -------
    data, metadata
        As :func:`~stretchcap.io.tensile_layout.read_tensile_table`.
    """
    return read_laid_out(
        path, (fmt or TensileFormat("testxpert2", preset=True)).given(delimiter="\t"), encoding
    )


def read_testxpert3(
    path: Source, fmt: TensileFormat | None = None, encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a testXpert III export (``;``, e-notation with a decimal comma, a units row);
    the crosshead's absolute position is never the extension unless ``fmt`` says
    ``extension_from_position = true``. See :func:`read_testxpert2`."""
    return read_laid_out(
        path, (fmt or TensileFormat("testxpert3", preset=True)).given(delimiter=";"), encoding
    )


def _sniff(head: bytes, sep: str) -> bool:
    if b"\x00" in head:
        return False
    text, _ = decoded_head(head, None)
    rows = [cells(ln, sep) for ln in text.split("\n")]
    at = find_header(rows)
    return at is not None and any(w in " ".join(rows[at]).lower() for w in ZWICK_WORDS)


def sniff_testxpert2(head: bytes) -> bool:
    """A TAB-separated header of testXpert channel names (:data:`ZWICK_WORDS`)."""
    return _sniff(head, "\t")


def sniff_testxpert3(head: bytes) -> bool:
    """A ``;``-separated header of testXpert channel names (:data:`ZWICK_WORDS`)."""
    return _sniff(head, ";")
