"""One lab file to its cycles: a capacitance–strain CSV, a StretchSense table, a Bluehill log.

- CSV: columns ``strain`` (fraction) and ``capacitance_pf`` (or ``capacitance_f``), and
  optionally ``time_s``; segmented by :func:`~stretchcap.cycles.segment`.
- StretchSense bench table (:func:`stretchcap.io.read_stretchsense`): already split into
  branches, one trial a cycle; strain = L / L_min − 1 with L_min the file's shortest length.
- Bluehill log (:func:`stretchcap.io.read_bluehill`): a mechanical test, the output is
  ``stress_pa`` (else ``load_n``) against ``strain`` (else ``extension_m``); no
  capacitance, so no gauge factor or C0.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from stretchcap.cycles.metrics import CycleReport, analyze_cycles
from stretchcap.cycles.segment import Cycle, from_branches, segment
from stretchcap.errors import InputFileError
from stretchcap.io._common import numeric_column, read_csv_table

__all__ = ["CycleFile", "read_cycle_file"]


@dataclass(frozen=True)
class CycleFile:
    """A file's record and cycles.

    Attributes
    ----------
    layout : str
        ``"readings"``, ``"stretchsense"`` or ``"bluehill"``.
    strain : numpy.ndarray
        [-] (or [m] for a Bluehill log without strain; see ``strain_unit``).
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


def _is_stretchsense(path: str | os.PathLike) -> bool:
    with open(path, "rb") as fh:
        line = fh.readline().decode("utf-8-sig", errors="replace")
    first = line.strip().lower().split(",")
    return len(first) == 5 and [h.strip() for h in first[1:3]] == ["mm", "pf"]


def _stretchsense(path: str | os.PathLike) -> CycleFile:
    from stretchcap.io import read_stretchsense

    data, _ = read_stretchsense(path)
    length = data["length_m"].to_numpy(float)
    cycles = from_branches(data["direction"].to_numpy(), data["trial"].to_numpy())
    return CycleFile(
        "stretchsense",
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
    path: str | os.PathLike,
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


def _bluehill(path: str | os.PathLike) -> CycleFile:
    from stretchcap.io import read_bluehill

    data, _ = read_bluehill(path)
    x_name = "strain" if "strain" in data else "extension_m"
    y_name = "stress_pa" if "stress_pa" in data else "load_n"
    for name in (x_name, y_name):
        if name not in data:
            raise InputFileError(path, f"a Bluehill log without {name}: nothing to cycle")
    time = data["time_s"].to_numpy(float) if "time_s" in data else None
    return _segmented(
        "bluehill",
        data[x_name].to_numpy(float),
        data[y_name].to_numpy(float),
        y_name,
        time,
        path,
        "-" if x_name == "strain" else "m",
    )


def read_cycle_file(path: str | os.PathLike) -> CycleFile:
    """Read one file's record and segment it into cycles (see the module notes).

    Raises
    ------
    InputFileError
        Unreadable file, missing columns.
    StretchcapError
        Strain that turns back inside a branch.
    """
    if _is_stretchsense(path):
        return _stretchsense(path)
    try:
        table = read_csv_table(path)
    except InputFileError:
        return _bluehill(path)
    names = list(table.columns)
    if "strain" not in names or not {"capacitance_pf", "capacitance_f"} & set(names):
        return _bluehill(path)
    strain = numeric_column(table, "strain", path)
    if "capacitance_pf" in names:
        c = numeric_column(table, "capacitance_pf", path) * 1e-12
    else:
        c = numeric_column(table, "capacitance_f", path)
    time = numeric_column(table, "time_s", path) if "time_s" in names else None
    return _segmented("readings", strain, c, "capacitance_f", time, path)
