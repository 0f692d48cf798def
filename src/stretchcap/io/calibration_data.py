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
from dataclasses import dataclass

import numpy as np

from stretchcap._arrays import check_positive
from stretchcap.errors import InputFileError
from stretchcap.io._common import numeric_column, read_csv_table, read_text
from stretchcap.io.model_file import BRANCHES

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
        from stretchcap.io import read_stretchsense

        data, _ = read_stretchsense(path)
        lengths, c = data["length_m"].to_numpy(float), data["capacitance_f"].to_numpy(float)
        groups: np.ndarray | None = data["trial"].to_numpy()
        direction: np.ndarray | None = data["direction"].to_numpy(str)
    else:
        table = read_csv_table(path)
        names = list(table.columns)
        if "capacitance_pf" in names:
            c = numeric_column(table, "capacitance_pf", path) * 1e-12
        elif "capacitance_f" in names:
            c = numeric_column(table, "capacitance_f", path)
        else:
            raise InputFileError(path, f"needs a column capacitance_pf (has {names})", line=1)
        group_col = next((g for g in _GROUP_COLUMNS if g in names), None)
        groups = None if group_col is None else table[group_col].str.strip().to_numpy()
        if groups is not None:
            blank = np.flatnonzero(table[group_col].isna().to_numpy() | (groups == ""))
            if blank.size:
                raise InputFileError(
                    path,
                    f"{group_col} is blank: every reading needs its trial",
                    line=int(blank[0]) + 2,
                )
        direction = None
        if "direction" in names:
            direction = table["direction"].str.strip().str.lower().fillna("").to_numpy(str)
            odd = ~np.isin(direction, (*BRANCHES, ""))
            if odd.any():
                i = int(np.flatnonzero(odd)[0])
                raise InputFileError(
                    path,
                    f"direction {str(direction[i])!r}: expected loading or unloading",
                    line=i + 2,
                )
        if "strain" in names:
            if length0 is not None:
                raise InputFileError(path, "has strain: a rest length applies to length data only")
            eps = numeric_column(table, "strain", path)
            return CalibrationData(eps, c, groups, None, str(path), direction)
        if "length_mm" not in names:
            raise InputFileError(path, f"needs a column strain or length_mm (has {names})", line=1)
        lengths = numeric_column(table, "length_mm", path) * 1e-3
    if np.any(lengths <= 0):
        raise InputFileError(
            path, f"length {float(lengths[lengths <= 0][0]) * 1e3!r} mm: must be > 0"
        )
    l0 = float(lengths.min()) if length0 is None else check_positive(length0, "length0")
    return CalibrationData(lengths / l0 - 1.0, c, groups, l0, str(path), direction, lengths)
