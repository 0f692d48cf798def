"""Lab files saved as an Excel workbook (``.xlsx``): read as the text table of their first sheet.

A workbook is told by its content (a zip holding ``xl/workbook.xml``), not its name. Its first
sheet is read with python-calamine (pandas' ``engine="calamine"``, the ``xlsx`` extra:
``pip install 'stretchcap[xlsx]'``) and written out as TAB-separated text, one line per row
(a row's empty cells at its end left out, numbers as Python writes them, exactly), which the
readers then parse as any text table: the tensile and LCR readers infer the header, units row
and columns of a sheet as they do of a CSV file (no second parser), and a line number in an
error is the sheet's row. :func:`stretchcap.io._common.read_bytes` and ``file_head`` do the
conversion, so every reader and every sniff sees the sheet's text.

The zip's members may declare at most :data:`stretchcap._files.MAX_UNZIPPED_BYTES` in all
(checked before anything is inflated).
"""

from __future__ import annotations

import hashlib
import io
import math
import zipfile
from datetime import date, datetime, time
from typing import Any, cast

from stretchcap import _files
from stretchcap.errors import InputFileError

__all__ = ["EXTRA_HINT", "is_workbook", "workbook_text"]

EXTRA_HINT = "pip install 'stretchcap[xlsx]'"
"""What to install for a workbook to be read."""

_ZIP_MAGIC = b"PK\x03\x04"


def is_workbook(data: bytes) -> bool:
    """Whether ``data`` is an Excel workbook (a zip holding ``xl/workbook.xml``)."""
    if not data.startswith(_ZIP_MAGIC):
        return False
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            return "xl/workbook.xml" in z.namelist()
    except (zipfile.BadZipFile, ValueError, OSError):
        return False


def workbook_text(data: bytes, name: str) -> bytes:
    """The first sheet of the workbook ``data`` as TAB-separated UTF-8 text.

    Raises
    ------
    InputFileError
        python-calamine is not installed (the line names the ``xlsx`` extra), the zip declares
        more than :data:`~stretchcap._files.MAX_UNZIPPED_BYTES` uncompressed, or the workbook
        cannot be read.
    """
    limit = _files.MAX_UNZIPPED_BYTES
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            declared = sum(i.file_size for i in z.infolist())
    except (zipfile.BadZipFile, ValueError, OSError) as exc:
        raise InputFileError(name, f"not a readable .xlsx workbook ({exc})") from None
    if declared > limit:
        raise InputFileError(
            name, f"an .xlsx workbook that declares {declared} bytes uncompressed (limit {limit})"
        )
    try:
        import python_calamine  # noqa: F401  (pandas' engine; imported to name the extra)
    except ImportError:
        raise InputFileError(
            name, f"an .xlsx workbook: reading it needs the xlsx extra ({EXTRA_HINT})"
        ) from None
    key = hashlib.sha256(data).digest()
    if _LAST and _LAST[0] == key:  # a file is sniffed, then read: converted once
        return cast(bytes, _LAST[1])
    text = _sheet_text(data, name)
    _LAST[:] = [key, text]
    return text


_LAST: list[Any] = []
"""The last workbook converted: its digest and its text."""


def _sheet_text(data: bytes, name: str) -> bytes:
    import pandas as pd

    try:
        sheet = pd.read_excel(
            io.BytesIO(data), engine="calamine", sheet_name=0, header=None, dtype=object
        )
    except Exception as exc:  # calamine's own errors (a broken sheet) have no common base
        raise InputFileError(name, f"not a readable .xlsx workbook ({exc})") from None
    lines = []
    for row in sheet.itertuples(index=False, name=None):
        cells = [_cell(v) for v in row]
        while cells and not cells[-1]:
            cells.pop()
        lines.append("\t".join(cells))
    return ("\n".join(lines) + "\n").encode("utf-8")


def _cell(value: Any) -> str:
    """A cell as text: empty for none, numbers exactly (``repr``), dates in ISO form, text on
    one line without TABs."""
    if type(value) is float:  # the common case first: a log is numbers
        return "" if math.isnan(value) else repr(value)
    if type(value) is int:
        return str(value)
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value).upper()
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, datetime | date | time):
        return value.isoformat()
    if _missing(value):
        return ""
    return " ".join(str(value).replace("\t", " ").splitlines()).strip()


def _missing(value: Any) -> bool:
    """Whether ``value`` is pandas' missing marker (``NaT``, ``NA``)."""
    import pandas as pd

    try:
        return bool(pd.isna(value))
    except (TypeError, ValueError):
        return False
