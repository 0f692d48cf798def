"""MTS TestSuite's export of a test run's timed data (``DAQ- … - (Timed).txt``).

TestSuite writes a few ``Key: value`` lines (``File Path:``, ``Test:``, ``Test Run:``,
``Date:``), blank lines, a TAB-separated row of channel names (``Crosshead``, ``Load``,
``Time`` in one published file; ``Ch 1 Displacement``, ``Ch 1 Force``, ``Ch 2 Torque``,
``Aux Input 5``, ``Running Time`` in another; each name with a trailing space), a bare
units row under it (``mm``, ``N`` or ``kN``, ``sec``, ``kN·mm``, ``V``) and the values, in
e-notation where small.

The crosshead's (or the actuator's) displacement counts from the zero the operator set, not
from the test's start: one published run starts at −2.996 mm. So the extension is that
channel's reading less its first one, as ``extension_from_position`` reads a position
(:mod:`stretchcap.io.tensile_layout`); ``check`` prints the layout it was read by.

The layout is the one of the TestSuite exports published with two labs' analysis scripts
(``docs/lab-files.md`` names them); the reader is
:func:`~stretchcap.io.tensile_layout.read_laid_out` with that layout given.
"""

from __future__ import annotations

import io
import os
from typing import Any

import pandas as pd

from stretchcap.errors import InputFileError
from stretchcap.io._common import Source, file_head, name_of, read_bytes, to_number
from stretchcap.io.tensile_layout import ColumnSpec, TensileFormat, read_laid_out
from stretchcap.io.tensile_vocabulary import cells, decoded_head, meaning

__all__ = ["read_mts", "sniff_mts"]

RUN_KEY = "test run:"
"""The line that tells a TestSuite export (``Test Run: <name>``), above its channel names."""


def _channels(text: str) -> tuple[int, list[str]] | None:
    """The 0-based line of a TestSuite export's channel names and the names: the first
    TAB-separated line of two or more cells after a ``Test Run:`` line, with no TAB-separated
    line before it; None for any other text."""
    run = False
    for i, line in enumerate(text.split("\n")):
        if "\t" in line:
            names = cells(line, "\t")
            while names and not names[-1]:
                names.pop()
            return (i, names) if run and len(names) >= 2 else None
        run = run or line.strip().lower().startswith(RUN_KEY)
    return None


def read_mts(
    path: Source, fmt: TensileFormat | None = None, encoding: str | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read an MTS TestSuite timed-data export (module docstring).

    Parameters
    ----------
    path : path-like
    fmt : TensileFormat, optional
        A ``[formats.NAME]`` description; what it sets wins over the layout found.
    encoding : str, optional
        Detected when not given.

    Returns
    -------
    data, metadata
        As :func:`~stretchcap.io.tensile_layout.read_tensile_table`; ``results`` holds the
        ``Key: value`` lines above the channel names (``Test``, ``Test Run``, ``Date``, …).

    Raises
    ------
    InputFileError
        Not a TestSuite export, or a refusal of the layout reader (what to set).
    """
    path, head = _reusable(path)
    text, _ = decoded_head(head, (fmt.encoding if fmt else None) or encoding)
    found = _channels(text)
    if found is None:
        raise InputFileError(
            name_of(path),
            "not an MTS TestSuite export: no TAB-separated row of channel names under a "
            "'Test Run:' line; read it as a tensile-table, or describe it in a "
            "[formats.NAME] table",
        )
    at, names = found
    extension = ColumnSpec()
    if not any(meaning(n) == "extension_m" for n in names):  # the crosshead's channel
        crosshead = next((n for n in names if "crosshead" in n.lower()), None)
        extension = ColumnSpec(crosshead) if crosshead else extension
    layout = {"delimiter": "\t", "header_row": at + 1, "units_row": at + 2, "extension": extension}
    given = fmt or TensileFormat("mts", preset=True, extension_from_position=True)
    data, meta = read_laid_out(path, given.given(**layout), encoding)
    meta["results"] = dict(_key_value(k) for k in meta["results"])
    return data, meta


def _reusable(source: Source) -> tuple[Source, bytes]:
    """``source`` as one that can be read again (an open file's bytes, named as it is) and
    its first bytes (of a path, only its head: :func:`~stretchcap.io._common.file_head`)."""
    if isinstance(source, str | os.PathLike) and name_of(source) == str(source):
        return source, file_head(source)
    data, name = read_bytes(source)
    if not isinstance(source, str | bytes):  # an open file, read once: its bytes from now on
        buffer = io.BytesIO(data)
        buffer.name = name  # for messages, as read_bytes names it
        return buffer, data
    return source, data


def _key_value(line: str) -> tuple[str, Any]:
    """``Test Run: Test Run 5`` → (``Test Run``, ``Test Run 5``); a number as a number."""
    key, sep, value = line.partition(":")
    if not sep or not value.strip():
        return line.strip().rstrip(":"), None
    number = to_number(value.strip())
    return key.strip(), value.strip() if number is None else number


def sniff_mts(head: bytes) -> bool:
    """A TAB-separated row of channel names under a ``Test Run:`` line, one of them a time
    (``Time``, ``Running Time``): what :func:`read_mts` needs to find its layout."""
    if b"\x00" in head:
        return False
    text, _ = decoded_head(head, None)
    found = _channels(text)
    return found is not None and any(meaning(n) == "time_s" for n in found[1])
