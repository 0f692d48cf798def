"""Readings for calibration: capacitance against strain (or length), per trial and branch.

:func:`read_calibration_data` reads a CSV (``strain`` or ``length_mm``, ``capacitance_pf``
or ``capacitance_f``, optional ``trial``/``group``/``sample`` and ``direction`` columns) or a
StretchSense bench table into :class:`CalibrationData`, which
:func:`stretchcap.calibration.calibrate` turns into a calibrated model.

A reader reads: the branch labels are the file's (a ``direction`` column, StretchSense's
IN/DE) or none. Finding the branches of a file without labels is the cycles' segmentation,
which the caller asks for (:func:`stretchcap.calibration.branch_labels`).
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

from stretchcap import paper
from stretchcap._arrays import check_positive
from stretchcap.errors import InputFileError, StretchcapWarning
from stretchcap.io._common import numeric_column, read_csv_table, read_text
from stretchcap.io._text import quote
from stretchcap.io.model_file import BRANCHES
from stretchcap.io.readings import (
    NOT_PERCENT,
    check_pf_column,
    check_row_widths,
    check_strain_column,
    overflow_rows,
)

__all__ = ["CalibrationData", "read_calibration_data"]


@dataclass(frozen=True)
class CalibrationData:
    """Readings of capacitance against strain read from a file (SI).

    ``groups`` labels each reading's trial (None when the file has none); ``length0`` is
    the rest length [m] strain was computed from when the file gave lengths, and ``length``
    those lengths [m] (None for strain data); ``direction`` the branch of each reading
    (``"loading"``, ``"unloading"``, ``""`` for neither) as the file labels it, None when
    the file has no labels (:func:`stretchcap.calibration.branch_labels` finds them then).
    """

    strain: np.ndarray
    capacitance: np.ndarray
    groups: np.ndarray | None
    length0: float | None
    source: str
    direction: np.ndarray | None = None
    length: np.ndarray | None = None


_GROUP_COLUMNS = ("trial", "group", "sample")


def read_calibration_data(path: str | os.PathLike, length0: float | None = None) -> CalibrationData:
    """Readings for :func:`calibrate` from a CSV or a StretchSense bench table.

    A CSV has a column ``strain`` (fraction) or ``length_mm``, and ``capacitance_pf`` (or
    ``capacitance_f``); a column ``trial`` (or ``group``, ``sample``) labels the trials for
    the bootstrap. A StretchSense table (:func:`stretchcap.io.read_stretchsense`) gives
    length and capacitance per trial.

    The branches: a StretchSense table says them (IN, DE), a CSV in a column ``direction``
    (``loading``/``unloading``); otherwise ``direction`` is None (the reader segments no
    cycles: :func:`stretchcap.calibration.branch_labels` does, on the readings in file
    order).

    Parameters
    ----------
    path : path
    length0 : float, optional
        Rest length L0 [m] for length data, strain = L/L0 − 1; the smallest length in the
        file when omitted.
    """
    first = read_text(path, "utf-8-sig").split("\n", 1)[0].strip().lower().split(",")
    if len(first) == 5 and [h.strip() for h in first[1:3]] == ["mm", "pf"]:
        lengths, c, groups, direction = _read_stretchsense(path)
    else:
        return _read_csv(path, length0)
    if np.any(lengths <= 0):
        raise InputFileError(
            path, f"length {float(lengths[lengths <= 0][0]) * 1e3!r} mm: must be > 0"
        )
    l0 = float(lengths.min()) if length0 is None else check_positive(length0, "length0")
    return CalibrationData(lengths / l0 - 1.0, c, groups, l0, str(path), direction, lengths)


def _read_stretchsense(path: str | os.PathLike) -> tuple[np.ndarray, ...]:
    """(lengths [m], capacitance [F], trials, directions) of a StretchSense table, checked
    as a CSV's readings are: the meter's overflow left out with a note, a capacitance that
    is not > 0 or above 1 mF refused, each naming its file line."""
    from stretchcap.io import read_stretchsense

    data, _ = read_stretchsense(path)
    # its rows: every file line's loading pass (line 2 on), then its unloading pass
    lines = np.tile(np.arange(len(data) // 2) + 2, 2)
    c_pf = data["capacitance_f"].to_numpy(float) / 1e-12
    keep = ~overflow_rows(path, 0, c_pf, lines=lines)
    _check_positive(path, lines, c_pf, "capacitance", "pF", keep)
    lengths, trials = data["length_m"].to_numpy(float), data["trial"].to_numpy()
    columns = (lengths, c_pf * 1e-12, trials, data["direction"].to_numpy(str))
    return tuple(v[keep] for v in columns)


def _read_csv(path: str | os.PathLike, length0: float | None) -> CalibrationData:
    """:func:`read_calibration_data` of a CSV (its docstring)."""
    table = read_csv_table(path)
    check_row_widths(table, path)
    names = list(table.columns)
    first_line = table.attrs["first_data_line"]
    if "capacitance_pf" in names:
        c_col, unit = "capacitance_pf", "pF"
    elif "capacitance_f" in names:
        c_col, unit = "capacitance_f", "F"
    else:
        raise InputFileError(path, f"needs a column capacitance_pf (has {names})", line=1)
    c = numeric_column(table, c_col, path)
    x_col = "strain" if "strain" in names else "length_mm"
    if x_col not in names:
        raise InputFileError(path, f"needs a column strain or length_mm (has {names})", line=1)
    x = numeric_column(table, x_col, path)
    keep = ~overflow_rows(path, first_line, c)
    if unit == "pF":
        check_pf_column(c[keep], c_col, path, first_line)
    _check_positive(path, np.arange(c.size) + first_line, c, c_col, unit, keep)
    groups = _trial_column(table, path, first_line)
    direction = _direction_column(table, path, first_line)
    if not keep.all():
        x, c = x[keep], c[keep]
        groups = None if groups is None else groups[keep]
        direction = None if direction is None else direction[keep]
    lines = np.flatnonzero(keep) + first_line
    c = c * (1e-12 if unit == "pF" else 1.0)
    if x_col == "strain":
        if length0 is not None:
            raise InputFileError(path, "has strain: a rest length applies to length data only")
        _check_strain(path, x, lines, "strain", NOT_PERCENT)
        return CalibrationData(x, c, groups, None, str(path), direction)
    if np.any(x <= 0):
        i = int(np.flatnonzero(x <= 0)[0])
        raise InputFileError(path, f"length_mm {x[i]:g} mm: must be > 0", line=int(lines[i]))
    lengths = x * 1e-3
    l0 = float(lengths.min()) if length0 is None else check_positive(length0, "length0")
    _check_strain(
        path, lengths / l0 - 1.0, lines, "length_mm (as strain L/L0 − 1)",
        "the lengths or L0 in another unit?",
    )  # fmt: skip
    return CalibrationData(lengths / l0 - 1.0, c, groups, l0, str(path), direction, lengths)


def _trial_column(
    table: pd.DataFrame, path: str | os.PathLike, first_line: int
) -> np.ndarray | None:
    """The trial labels of the column ``trial`` (or ``group``, ``sample``), None without one;
    a blank label is refused with its line, a numbered trial checked."""
    names = list(table.columns)
    group_col = next((g for g in _GROUP_COLUMNS if g in names), None)
    groups = None if group_col is None else table[group_col].str.strip().to_numpy()
    if groups is not None:
        blank = np.flatnonzero(table[group_col].isna().to_numpy() | (groups == ""))
        if blank.size:
            raise InputFileError(
                path,
                f"{group_col} is blank: every reading needs its trial",
                line=int(blank[0]) + first_line,
            )
        if group_col == "trial":
            groups = _trial_labels(path, first_line, groups)
    return groups


def _direction_column(
    table: pd.DataFrame, path: str | os.PathLike, first_line: int
) -> np.ndarray | None:
    """The column ``direction`` (loading, unloading or blank), None without one."""
    names = list(table.columns)
    direction = None
    if "direction" in names:
        direction = table["direction"].str.strip().str.lower().fillna("").to_numpy(str)
        odd = ~np.isin(direction, (*BRANCHES, ""))
        if odd.any():
            i = int(np.flatnonzero(odd)[0])
            raise InputFileError(
                path,
                f"direction {str(direction[i])!r}: expected loading or unloading",
                line=i + first_line,
            )
    return direction


def _check_positive(
    path: str | os.PathLike,
    lines: np.ndarray,
    c: np.ndarray,
    col: str,
    unit: str,
    keep: np.ndarray,
) -> None:
    """Refuse a capacitance that is not > 0, or above
    :data:`stretchcap.paper.MAX_OPTION_CAPACITANCE_PF` (1 mF), naming its line (``lines``:
    each value's file line) and the value as written."""
    bad = keep & ~(c > 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputFileError(
            path, f"{col} {c[i]:g} {unit}: a capacitance must be > 0", line=int(lines[i])
        )
    most = paper.MAX_OPTION_CAPACITANCE_PF * (1.0 if unit == "pF" else 1e-12)
    high = keep & (c > most)
    if high.any():
        i = int(np.flatnonzero(high)[0])
        raise InputFileError(
            path, f"{col} {c[i]:g} {unit}: more than {most:g} {unit} (1 mF)", line=int(lines[i])
        )


def _check_strain(
    path: str | os.PathLike, strain: np.ndarray, lines: np.ndarray, col: str, hint: str
) -> None:
    """Refuse a strain of -1 or less, or beyond :data:`stretchcap.paper.MAX_PLAUSIBLE_STRAIN`
    (:func:`~stretchcap.io.readings.check_strain_column`); note a largest strain above
    :data:`stretchcap.paper.PERCENT_STRAIN_HINT` (percent?)."""
    if not strain.size:
        return
    check_strain_column(path, strain, lines, col, hint)
    top = float(strain.max())
    if top > paper.PERCENT_STRAIN_HINT:
        warnings.warn(
            f"{path}: the largest {col} is {top:g} ({100 * top:g} %): strain is a fraction "
            "(1.5 = 150 %); is the column in percent?",
            StretchcapWarning,
            stacklevel=3,
        )


_TRIAL = re.compile(r"\+?0*(\d{1,9})(\.0*)?")
"""A trial number as a file writes it: a whole number of at most 9 digits (``3``, ``3.0``)."""

_NUMBERISH = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
"""A cell that reads as a number."""

MAX_TRIAL_LABEL = 64
"""Longest trial label (characters) of a ``trial`` column that labels its trials by name."""


def _trial_labels(path: str | os.PathLike, first: int, labels: np.ndarray) -> np.ndarray:
    """The ``trial`` column's labels checked: names (``A``, ``T1``) of at most
    :data:`MAX_TRIAL_LABEL` characters, or, when any label is a number, all of them whole
    numbers of at most 9 digits (``3.0`` read as ``3``; ``2.5`` or ``x`` among numbers is
    refused, naming its line and the value as written). One trial only is noted: the
    bootstrap then has no trials to resample."""
    text = [str(label) for label in labels]
    numbered = any(_NUMBERISH.fullmatch(t) for t in text)
    out = np.empty(len(text), dtype=object)
    for i, label in enumerate(text):
        match = _TRIAL.fullmatch(label) if numbered else None
        if numbered and match is None:
            raise InputFileError(
                path,
                f"trial {quote(label, 40)}: expected a whole number of at most 9 digits, as "
                "the column's other trials (or name every trial: A, B, …)",
                line=i + first,
            )
        if not numbered and len(label) > MAX_TRIAL_LABEL:
            raise InputFileError(
                path,
                f"trial {quote(label, 40)}: a label of {len(label)} characters "
                f"(at most {MAX_TRIAL_LABEL})",
                line=i + first,
            )
        out[i] = match.group(1) if match is not None else label
    distinct = set(out)
    if len(distinct) == 1:
        warnings.warn(
            f"{path}: the trial column holds one trial ({quote(out[0], 40)}): no scatter "
            "between trials, and the bootstrap resamples residuals, not trials",
            StretchcapWarning,
            stacklevel=3,
        )
    return out
