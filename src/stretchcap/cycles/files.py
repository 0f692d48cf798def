"""One lab file to its cycles: a capacitance–strain CSV, a bench table, a tensile log.

- CSV: columns ``strain`` (fraction) and ``capacitance_pf`` (or ``capacitance_f``), and
  optionally ``time_s``; segmented by :func:`~stretchcap.cycles.segment`.
- A bench table, a format of kind ``bench`` of :mod:`stretchcap.io.formats` (the StretchSense
  table, :func:`stretchcap.io.read_stretchsense`): already split into branches, one trial a
  cycle; strain = L / L_min − 1 with L_min the file's shortest length.
- A tensile log (:func:`stretchcap.io.read_tensile`: a Bluehill log,
  :func:`stretchcap.io.read_bluehill`, or any registered tensile format): a mechanical test,
  the output is ``stress_pa`` (else ``load_n``) against ``strain`` (else ``extension_m``); no
  capacitance, so no gauge factor or C0.

A bench table is told by its format's sniff; any other file is a CSV when it reads as one
with those columns, else a tensile log.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from stretchcap import paper
from stretchcap.cycles.metrics import CycleReport, analyze_cycles
from stretchcap.cycles.segment import Cycle, from_branches, segment
from stretchcap.errors import InputFileError
from stretchcap.io._common import (
    HeaderError,
    check_times,
    is_overflow,
    numeric_column,
    overflow_note,
    read_csv_table,
)
from stretchcap.io.readings import check_pf_column

__all__ = ["CycleFile", "read_cycle_file"]


@dataclass(frozen=True)
class CycleFile:
    """A file's record and cycles.

    Attributes
    ----------
    layout : str
        ``"readings"``, or the name of the format that read the file (``"stretchsense"``,
        ``"bluehill"``).
    strain : numpy.ndarray
        [-] (or [m] for a tensile log without strain; see ``strain_unit``).
    signal : numpy.ndarray
        Capacitance [F] or, for a mechanical test, stress [Pa] or load [N].
    capacitance : bool
        Whether ``signal`` is a capacitance.
    signal_name : str
        ``capacitance_f``, ``stress_pa`` or ``load_n``.
    time : numpy.ndarray or None
        [s].
    cycles : list of Cycle
    notes : list of str
    source : str
    """

    layout: str
    strain: np.ndarray
    signal: np.ndarray
    capacitance: bool
    signal_name: str
    time: np.ndarray | None
    cycles: list[Cycle]
    notes: list[str] = field(default_factory=list)
    source: str = ""
    strain_unit: str = "-"

    def report(self) -> CycleReport:
        """:func:`~stretchcap.cycles.analyze_cycles` of the file; notes carried over."""
        rep = analyze_cycles(
            self.strain, self.signal, self.cycles, capacitance=self.capacitance, time=self.time
        )
        rep.notes[:0] = self.notes
        return rep


def _bench(path: str | os.PathLike[str]) -> CycleFile:
    from stretchcap.io.formats import read_lab_file

    data, meta = read_lab_file(path, "bench")
    length = data["length_m"].to_numpy(float)
    cycles = from_branches(data["direction"].to_numpy(), data["trial"].to_numpy())
    return CycleFile(
        meta["format"],
        length / length.min() - 1.0,
        data["capacitance_f"].to_numpy(float),
        True,
        "capacitance_f",
        None,
        cycles,
        [f"strain from length, L0 = {length.min() * 1e3:.4g} mm (the shortest in the file)"],
        str(path),
    )


def _segmented(
    layout: str,
    strain: np.ndarray,
    signal: np.ndarray,
    name: str,
    time: np.ndarray | None,
    path: str | os.PathLike[str],
    strain_unit: str = "-",
) -> CycleFile:
    seg = segment(strain)
    return CycleFile(
        layout,
        strain,
        signal,
        name == "capacitance_f",
        name,
        time,
        seg.cycles,
        seg.notes,
        str(path),
        strain_unit,
    )


def _tensile(path: str | os.PathLike[str]) -> CycleFile:
    from stretchcap.io.formats import FORMATS, read_tensile

    data, meta = read_tensile(path)
    x_name = "strain" if "strain" in data else "extension_m"
    y_name = "stress_pa" if "stress_pa" in data else "load_n"
    for name in (x_name, y_name):
        if name not in data:
            label = FORMATS[meta["format"]].label
            raise InputFileError(path, f"{label} without {name}: nothing to cycle")
    time = data["time_s"].to_numpy(float) if "time_s" in data else None
    return _segmented(
        meta["format"],
        data[x_name].to_numpy(float),
        data[y_name].to_numpy(float),
        y_name,
        time,
        path,
        "-" if x_name == "strain" else "m",
    )


def read_cycle_file(path: str | os.PathLike[str]) -> CycleFile:
    """Read one file's record and segment it into cycles (see the module notes).

    Raises
    ------
    InputFileError
        Unreadable file, missing columns.
    StretchcapError
        Strain that turns back inside a branch.
    """
    from stretchcap.io.formats import recognise

    if recognise(path, "bench"):
        return _bench(path)
    try:
        table = read_csv_table(path)
    except HeaderError:
        raise
    except InputFileError:
        return _tensile(path)
    names = list(table.columns)
    if "strain" not in names or not {"capacitance_pf", "capacitance_f"} & set(names):
        return _tensile(path)
    strain = numeric_column(table, "strain", path)
    column = "capacitance_pf" if "capacitance_pf" in names else "capacitance_f"
    raw = numeric_column(table, column, path)
    time = numeric_column(table, "time_s", path) if "time_s" in names else None
    first_line = int(table.attrs["first_data_line"])
    over = is_overflow(raw)  # the meter's overflow, as every reader leaves it out
    if column == "capacitance_pf":  # farads in a pF column: refused as strain, calibrate do
        check_pf_column(np.where(over, np.nan, raw), column, path, first_line)
    if time is not None:  # a time that does not increase, as every reader refuses it
        check_times(time[~over], str(path), first_line, rows=np.flatnonzero(~over))
    notes = []
    if over.any():
        notes.append(overflow_note(path, first_line + np.flatnonzero(over)))
        keep = ~over
        lines_kept = first_line + np.flatnonzero(keep)
        strain, raw = strain[keep], raw[keep]
        time = None if time is None else time[keep]
    else:
        lines_kept = None
    c = raw * 1e-12 if column == "capacitance_pf" else raw
    _check_readings(strain, c, path, first_line, lines_kept)
    out = _segmented("readings", strain, c, "capacitance_f", time, path)
    out.notes[:0] = notes
    return out


def _check_readings(
    strain: np.ndarray,
    c: np.ndarray,
    path: object,
    first_line: int,
    lines: np.ndarray | None = None,
) -> None:
    """Refuse a capacitance that is not > 0 or above
    :data:`stretchcap.paper.MAX_OPTION_CAPACITANCE_PF` (1 mF: garbage beyond the overflow
    code, 1e38), and a strain over :data:`stretchcap.paper.MAX_PLAUSIBLE_STRAIN` (a strain in
    percent), naming the line (``lines``: each reading's, where some were left out): any
    would be cycled into numbers that mean nothing."""

    def line(i: int) -> int:
        return int(first_line + i if lines is None else lines[i])

    most = paper.MAX_OPTION_CAPACITANCE_PF
    bad = np.flatnonzero(~(c > 0) | (c * 1e12 > most))
    if bad.size:
        i = int(bad[0])
        why = "must be > 0" if not c[i] > 0 else f"more than {most:g} pF (1 mF)"
        raise InputFileError(path, f"capacitance {c[i] * 1e12:g} pF: {why}", line(i))
    over = np.flatnonzero(np.abs(strain) > paper.MAX_PLAUSIBLE_STRAIN)
    if over.size:
        raise InputFileError(
            path,
            f"strain {strain[over[0]]:g}: more than {paper.MAX_PLAUSIBLE_STRAIN:g} "
            f"({100 * paper.MAX_PLAUSIBLE_STRAIN:g} %); the strain column is a fraction "
            "(1.5 = 150 %), not percent",
            line(over[0]),
        )
