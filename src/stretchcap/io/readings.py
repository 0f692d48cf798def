"""Readers of small numeric CSVs: capacitance readings and uniaxial tests.

* :func:`read_readings` reads READINGS.csv for ``stretchcap strain --model-file``: a column
  ``capacitance_pf`` (or ``capacitance_f``, or its only column named as
  :data:`PF_COLUMN_NAMES` says, in pF), optionally ``time_s``.
* :func:`read_uniaxial` reads uniaxial test data for ``stretchcap fit-material``: a CSV with
  ``strain`` (engineering, fraction), ``stress_mpa`` (nominal) and optionally
  ``lateral_strain``, or an SRMD tensile file (:func:`stretchcap.io.read_srmd`).

Both read through the one parser of small CSV tables in :mod:`stretchcap.io._common`
(:func:`~stretchcap.io._common.read_csv_table`, :func:`~stretchcap.io._common.numeric_column`),
which names the file, the line and the cell of anything that is not a number. Values
leave in SI (F, Pa).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap.errors import InputFileError, InputReadError, StretchcapWarning
from stretchcap.io._common import (
    OVERFLOW_TOP,
    is_overflow,
    numeric_column,
    open_regular,
    overflow_note,
    read_csv_table,
)
from stretchcap.io._text import quote, read_text
from stretchcap.io.srmd import MPA, read_srmd

__all__ = ["read_readings", "read_uniaxial", "sniff_uniaxial", "PF_COLUMN_NAMES"]


def read_readings(path: str | os.PathLike) -> tuple[np.ndarray | None, np.ndarray]:
    """Capacitance readings from READINGS.csv.

    Parameters
    ----------
    path : path
        A CSV with a column ``capacitance_pf`` [pF] or ``capacitance_f`` [F], or a single
        column besides ``time_s`` named one of :data:`PF_COLUMN_NAMES` (pF; a headerless
        column of numbers too), and optionally ``time_s`` [s]. A row with more fields than
        the header (a decimal comma) and a pF column of farads are refused; a reading of
        the meter's overflow 9.9E37 is left out, with a note naming its line.

    Returns
    -------
    time_s : numpy.ndarray or None
        Time of each reading [s], None when the file has no ``time_s``.
    capacitance : numpy.ndarray
        Capacitance of each reading [F].
    """
    table = read_csv_table(path)
    check_row_widths(table, path)
    names = list(table.columns)
    if "capacitance_pf" in names:
        col, factor = "capacitance_pf", 1e-12
    elif "capacitance_f" in names:
        col, factor = "capacitance_f", 1.0
    else:
        others = [n for n in names if n != "time_s"]
        expected = ", ".join(dict.fromkeys(("capacitance_pf", "capacitance_f", *PF_COLUMN_NAMES)))
        if len(others) != 1:
            raise InputFileError(
                path, f"needs a column capacitance_pf or capacitance_f (has {names})", line=1
            )
        col, factor = others[0], 1e-12
        if table.attrs["first_data_line"] != 1 and col.lower() not in PF_COLUMN_NAMES:
            raise InputFileError(
                path,
                f"column {quote(col)} is not a capacitance column: name it one of "
                f"{expected} (pF, or farads for capacitance_f)",
                line=1,
            )
    first = table.attrs["first_data_line"]
    c = numeric_column(table, col, path)
    time_s = numeric_column(table, "time_s", path) if "time_s" in names else None
    keep = ~overflow_rows(path, first, c, *(() if time_s is None else (time_s,)))
    _refuse_beyond_code(path, first, {col: c, "time_s": time_s})
    if keep.size and not keep.any():
        raise InputFileError(path, f"every reading is the overflow code 9.9E37 ({keep.size} rows)")
    if factor != 1.0:
        check_pf_column(np.where(keep, c, np.nan), col, path, first)
    if not keep.all():
        c, time_s = c[keep], None if time_s is None else time_s[keep]
    return time_s, c * factor


def _refuse_beyond_code(
    path: str | os.PathLike, first: int, columns: dict[str, np.ndarray | None]
) -> None:
    """Refuse a value larger in size than the instruments' codes (:data:`OVERFLOW_TOP`:
    no reading and no code, as the LCR reader masks it), naming its line."""
    for name, values in columns.items():
        if values is None:
            continue
        beyond = np.flatnonzero(np.abs(values) > OVERFLOW_TOP)
        if beyond.size:
            i = int(beyond[0])
            raise InputFileError(
                path,
                f"{name} {float(values[i]):g}: beyond the instruments' 9.9E37 code, no reading",
                line=i + first,
            )


PF_COLUMN_NAMES = ("capacitance_pf", "capacitance", "reading", "readings", "c_pf", "cp_pf")
"""Names (any case) a readings file's one column besides ``time_s`` may have, read as pF
besides ``capacitance_pf`` (a headerless column is pF too); any other name is refused, so
that ``cp_f`` (farads) or an unrelated column is never read as pF."""


def check_row_widths(table: pd.DataFrame, path: str | os.PathLike) -> None:
    """Refuse a table whose rows have more fields than its header (``55,5`` under one column
    name: a decimal comma), which the CSV parser would silently read with its first field
    as the row's label, naming the first such line."""
    import pandas as pd

    if isinstance(table.index, pd.RangeIndex):
        return
    lines = read_text(path, "utf-8-sig").splitlines()
    width = len(table.columns)
    first = table.attrs.get("first_data_line", 2)
    for number, line in enumerate(lines[first - 1 :], start=first):
        fields = line.count(",") + 1
        if line.strip() and fields > width:
            hint = " (a decimal comma? write 55.5, not 55,5)" if width == 1 else ""
            raise InputFileError(
                path, f"{fields} fields, the header has {width}: {quote(line)}{hint}", line=number
            )
    raise InputFileError(path, f"rows with more fields than the header's {width}")


def check_pf_column(values: np.ndarray, col: str, path: str | os.PathLike, first: int) -> None:
    """Refuse a column of pF whose non-zero readings are all below
    :data:`stretchcap.paper.MIN_PLAUSIBLE_CAPACITANCE_PF` in size (farads written in a pF
    column), naming the first line."""
    least = paper.MIN_PLAUSIBLE_CAPACITANCE_PF
    size = np.abs(values)
    read = np.isfinite(size) & (size > 0)  # a zero is a reading of its own (flagged later)
    if read.any() and np.all(size[read] < least):
        i = int(np.flatnonzero(read)[0])
        raise InputFileError(
            path,
            f"column {quote(col)} holds {float(values[i]):g} pF: every reading is below "
            f"{least:g} pF, no sensor's capacitance (farads? name the column capacitance_f)",
            line=i + first,
        )


def sniff_uniaxial(head: bytes) -> bool:
    """Whether a file whose first bytes are ``head`` is a plain uniaxial CSV: its first line
    names the columns ``strain`` and ``stress_mpa`` (any case, quotes and blanks ignored)."""
    first = head.split(b"\n", 1)[0].strip().lower()
    names = [c.strip(b' "') for c in first.split(b",")]
    return b"strain" in names and b"stress_mpa" in names


def read_uniaxial(path: str | os.PathLike) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Uniaxial test data for ``stretchcap fit-material``: an SRMD file or a plain CSV.

    The CSV has columns ``strain`` (engineering, fraction), ``stress_mpa`` (nominal) and
    optionally ``lateral_strain``; blank cells are read as NaN; a row holding an
    instrument's overflow 9.9E37 is left out (with a note naming its line). A strain of -1
    or less or beyond :data:`stretchcap.paper.MAX_FIT_MATERIAL_STRAIN` (percent), a stress beyond
    :data:`stretchcap.paper.MAX_PLAUSIBLE_STRESS_MPA` (Pa), are refused naming the line. An
    SRMD tensile file is detected by its first line.

    Returns
    -------
    data : pandas.DataFrame
        ``strain`` [-], ``stress_pa`` [Pa] and, where given, ``lateral_strain`` [-].
    metadata : dict
        ``source``: "srmd" or "csv" (plus the SRMD metadata).
    """
    try:
        with open_regular(path) as fh:
            srmd = fh.read(9) == b"PARAMETER"
    except OSError as exc:
        raise InputReadError(path, f"cannot read it: {exc.strerror or exc}") from None
    if srmd:
        data, meta = read_srmd(Path(path))
        _check_stress_sign(data, path)
        return data[["strain", "stress_pa"]].copy(), {**meta, "source": "srmd"}
    table = read_csv_table(path)
    wanted = ["strain", "stress_mpa"] + (["lateral_strain"] if "lateral_strain" in table else [])
    for col in wanted[:2]:
        if col not in table.columns:
            raise InputFileError(
                path, f"needs a column {col!r} (has {list(table.columns)})", line=1
            )
    out = {col: numeric_column(table, col, path, blank_is_nan=True) for col in wanted}
    first = table.attrs["first_data_line"]
    keep = ~overflow_rows(path, first, *out.values())
    lines = np.flatnonzero(keep) + first
    if not keep.all():
        out = {col: v[keep] for col, v in out.items()}
    check_strain_column(
        path, out["strain"], lines, "strain", NOT_PERCENT, paper.MAX_FIT_MATERIAL_STRAIN
    )
    _check_stress_size(path, out["stress_mpa"], lines)
    data = pd.DataFrame({"strain": out["strain"], "stress_pa": out["stress_mpa"] * MPA})
    if "lateral_strain" in out:
        data["lateral_strain"] = out["lateral_strain"]
    _check_stress_sign(data, path)
    return data, {"source": "csv"}


def _check_stress_size(path: str | os.PathLike, stress_mpa: np.ndarray, lines: np.ndarray) -> None:
    """Refuse a stress beyond :data:`stretchcap.paper.MAX_PLAUSIBLE_STRESS_MPA` in size (a
    column in Pa or kPa), naming its line."""
    most = paper.MAX_PLAUSIBLE_STRESS_MPA
    high = np.flatnonzero(np.abs(stress_mpa) > most)
    if high.size:
        i = int(high[0])
        raise InputFileError(
            path,
            f"stress_mpa {stress_mpa[i]:g} MPa: more than {most:g} MPa, beyond any stretchable "
            "material (the column in Pa or kPa?)",
            line=int(lines[i]),
        )


def _check_stress_sign(data: pd.DataFrame, path: str | os.PathLike) -> None:
    """Refuse a test whose every nominal stress has the sign opposite to its strain (all
    negative in tension): no material gives it, so a fit to it means nothing (the sign
    convention of the file, or the wrong column)."""
    strain, stress = data["strain"].to_numpy(float), data["stress_pa"].to_numpy(float)
    loaded = np.isfinite(strain) & np.isfinite(stress) & (strain != 0) & (stress != 0)
    if loaded.any() and np.all(np.sign(stress[loaded]) != np.sign(strain[loaded])):
        raise InputFileError(
            path,
            "every stress has the sign opposite to its strain (negative in tension): "
            "stress_mpa is nominal stress, positive in tension",
        )


NOT_PERCENT = "the strain column is a fraction (1.5 = 150 %), not percent"


def overflow_rows(
    path: str | os.PathLike, first: int, *columns: np.ndarray, lines: np.ndarray | None = None
) -> np.ndarray:
    """Which rows hold an instrument's overflow 9.9E37 in any of ``columns``
    (:func:`~stretchcap.io._common.is_overflow`): they are left out, with a note naming
    their lines (as the LCR reader masks them): row i's line is ``first + i``, or
    ``lines[i]`` where given."""
    over = np.zeros(len(columns[0]), dtype=bool)
    for values in columns:
        over |= is_overflow(values)  # NaN (blank): no
    if over.any():
        rows = np.flatnonzero(over) + first if lines is None else np.asarray(lines)[over]
        warnings.warn(overflow_note(path, rows), StretchcapWarning, stacklevel=3)
    return over


def check_strain_column(
    path: str | os.PathLike,
    strain: np.ndarray,
    lines: np.ndarray,
    col: str,
    hint: str,
    most: float = paper.MAX_PLAUSIBLE_STRAIN,
) -> None:
    """Refuse a strain of -1 or less, or beyond ``most`` (a sensor's
    :data:`stretchcap.paper.MAX_PLAUSIBLE_STRAIN` unless given; ``hint`` says the likely
    cause), naming its line (``lines``: each value's file line)."""
    low = np.flatnonzero(strain <= -1)
    if low.size:
        i = int(low[0])
        raise InputFileError(
            path, f"{col} {strain[i]:g}: a strain must be > -1 (a fraction)", line=int(lines[i])
        )
    high = np.flatnonzero(strain > most)
    if high.size:
        i = int(high[0])
        raise InputFileError(
            path,
            f"{col} {strain[i]:g}: more than {most:g} ({100 * most:g} %); {hint}",
            line=int(lines[i]),
        )
