"""Test data for ``stretchcap fit-material``, by loading mode, from any file it reads.

:func:`read_fit_data` recognises the file by the formats of :mod:`stretchcap.io.formats`:
one of kind ``material`` (Treloar's three-mode table ``Treloar.txt``, an SRMD tensile file,
the plain strain/stress CSV of :func:`~stretchcap.io.readings.read_uniaxial`), else a
tensile log (:func:`~stretchcap.io.read_tensile`: a raw Bluehill log, or any registered
tensile format). A tensile log gives load and extension: the nominal stress is the load over
the specimen's cross-section and the strain the extension over the gauge length, both from
the file's results block (Bluehill's ``Area``, or ``Width`` × ``Thickness``, or a
``Diameter``; ``Length`` or ``Gage Length``) or given.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io._common import is_overflow, overflow_note, si_factor

__all__ = ["read_fit_data", "bluehill_uniaxial"]

_GAUGE_KEYS = ("Gage Length", "Gauge Length", "Gage Length (Extensometer)", "Length")


def _result_length(meta: dict[str, Any], keys: Sequence[str], path: Any) -> float | None:
    """A length of the results block (the first of ``keys`` given) [m], or None."""
    results, units = meta.get("results", {}), meta.get("result_units", {})
    for key in keys:
        value = results.get(key)
        if isinstance(value, float) and value > 0:
            return value * si_factor("length", units.get(key, "mm"), key, path)
    return None


def _cross_section(meta: dict[str, Any], path: Any) -> float | None:
    """The specimen's cross-section from the results block [m²], or None."""
    results, units = meta.get("results", {}), meta.get("result_units", {})
    area = results.get("Area")
    if isinstance(area, float) and area > 0:
        unit = units.get("Area", "mm^2").replace("^2", "").replace("²", "").replace("2", "")
        return area * si_factor("length", unit, "Area", path) ** 2
    width = _result_length(meta, ("Width",), path)
    thickness = _result_length(meta, ("Thickness",), path)
    if width and thickness:
        return width * thickness
    diameter = _result_length(meta, ("Diameter",), path)
    return math.pi * diameter**2 / 4 if diameter else None


def bluehill_uniaxial(
    path: str | os.PathLike, area_mm2: float | None = None, gauge_length_mm: float | None = None
) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Uniaxial strain and nominal stress from a raw Bluehill log's load and extension.

    The loading branch only: the points up to the peak load at which the extension exceeds
    every earlier one (a fit needs a strictly increasing strain). The log is read by format
    (:func:`~stretchcap.io.read_tensile`): a Bluehill log, or a log of another registered
    tensile format (without Bluehill's results block: give the area and the gauge length).

    Parameters
    ----------
    path : path-like
    area_mm2 : float, optional
        Cross-section [mm²]; overrides the file's.
    gauge_length_mm : float, optional
        Gauge length [mm]; overrides the file's.

    Returns
    -------
    data : pandas.DataFrame
        ``strain`` [-], ``stress_pa`` [Pa] (and ``file_stress_pa``, the file's own stress
        column where it has one, at the same points).
    metadata : dict
        The reader's metadata plus ``area_m2``, ``gauge_length_m``, ``source`` (the name of
        the format, ``bluehill``).
    """
    from stretchcap.io.formats import read_tensile

    table, meta = read_tensile(path)
    for what, value in (("--area-mm2", area_mm2), ("--gauge-length-mm", gauge_length_mm)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise StretchcapError(f"{path}: {what} must be > 0 (got {value})")
    area = area_mm2 * 1e-6 if area_mm2 is not None else _cross_section(meta, path)
    gauge = gauge_length_mm * 1e-3 if gauge_length_mm is not None else None
    gauge = gauge or _result_length(meta, _GAUGE_KEYS, path)
    if area is None:
        raise InputFileError(path, "no cross-section (Area, Width × Thickness): give --area-mm2")
    if gauge is None:
        raise InputFileError(path, "no gauge length (Length, Gage Length): give --gauge-length-mm")
    if "load_n" not in table:
        raise InputFileError(path, "no load column", meta.get("header_line"))
    load = table["load_n"].to_numpy()
    ext = table["extension_m"].to_numpy()
    peak = int(np.nanargmax(load)) + 1
    keep = np.flatnonzero(ext[:peak] > np.maximum.accumulate(np.r_[-np.inf, ext[: peak - 1]]))
    data = pd.DataFrame({"strain": ext[keep] / gauge, "stress_pa": load[keep] / area})
    if "stress_pa" in table:
        data["file_stress_pa"] = table["stress_pa"].to_numpy()[keep]
    return data, {**meta, "area_m2": area, "gauge_length_m": gauge, "source": meta["format"]}


def read_fit_data(
    path: str | os.PathLike,
    modes: Sequence[str] = ("uniaxial",),
    *,
    area_mm2: float | None = None,
    gauge_length_mm: float | None = None,
) -> tuple[dict[str, tuple[np.ndarray, ...]], dict[str, Any]]:
    """The data of each loading mode asked for, from Treloar, SRMD, CSV or a tensile log.

    Parameters
    ----------
    path : path-like
    modes : sequence of str
        ``uniaxial``, ``equibiaxial``, ``pure-shear``; every one must be in the file.
    area_mm2, gauge_length_mm : float, optional
        A Bluehill log's cross-section [mm²] and gauge length [mm] where it lacks them.

    Returns
    -------
    data : dict
        Mode → ``(stretch, stress_pa)`` or ``(stretch, stress_pa, lateral_strain)`` (a CSV
        with a lateral strain column), as :func:`stretchcap.materials.fit_modes` takes them.
    metadata : dict
        ``source`` (the name of the format: ``treloar``, ``srmd``, ``csv``, ``bluehill``, ...)
        and the reader's metadata.
    """
    from stretchcap.io.formats import read_lab_file, recognise
    from stretchcap.materials.loading import MODES

    bad = [m for m in modes if m not in MODES]
    if bad or not modes:
        raise StretchcapError(
            f"invalid loading mode {(bad or [''])[0]!r}; valid: {', '.join(MODES)}"
        )
    if recognise(path, "material"):
        table, meta = read_lab_file(path, "material")
        meta = {**meta, "source": meta["format"]}
        given = [
            o
            for o, v in (("--area-mm2", area_mm2), ("--gauge-length-mm", gauge_length_mm))
            if v is not None
        ]
        if given:  # it has stress and strain already: nothing to divide a force by
            raise StretchcapError(
                f"{path}: {given[0]} applies to a force column only (a tensile log); "
                f"this {meta['source']} file has strain and stress"
            )
    else:  # load and extension, over the cross-section and the gauge length
        table, meta = bluehill_uniaxial(path, area_mm2, gauge_length_mm)
    found: dict[str, tuple[np.ndarray, ...]] = {}
    if "mode" in table:  # several loading modes, by stretch (Treloar's table)
        for mode, part in table.groupby("mode", sort=False):
            found[str(mode)] = (part["stretch"].to_numpy(), part["stress_pa"].to_numpy())
    else:
        found["uniaxial"] = (1 + table["strain"].to_numpy(), table["stress_pa"].to_numpy())
        if "lateral_strain" in table:
            found["uniaxial"] += (table["lateral_strain"].to_numpy(),)
    missing = [m for m in modes if m not in found]
    if missing:
        raise InputFileError(
            path,
            f"no {missing[0]} data in this {meta['source']} file (it has: {', '.join(found)})",
        )
    return {m: _checked_fit_data(path, m, found[m]) for m in modes}, meta


def _checked_fit_data(
    path: str | os.PathLike, mode: str, data: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, ...]:
    """One mode's data, the meter's overflow 9.9E37 left out with a note naming the data
    rows; a strain beyond :data:`stretchcap.paper.MAX_FIT_MATERIAL_STRAIN` (percent?) and a
    stress beyond :data:`stretchcap.paper.MAX_PLAUSIBLE_STRESS_MPA` refused; a stress beyond
    :data:`stretchcap.paper.ELASTOMER_MAX_STRESS_MPA` noted (Pa instead of MPa?)."""
    import warnings

    from stretchcap import paper
    from stretchcap.errors import StretchcapWarning

    arrays = tuple(np.asarray(a, dtype=float) for a in data)
    stretch, stress = arrays[0], arrays[1]
    # the meter's 9.9E37 as written, or in SI from a file in kPa or MPa (scaled up)
    over = is_overflow(stretch - 1) | is_overflow(stress, (1.0, 1e3, 1e6))
    if over.any():
        rows = np.flatnonzero(over) + 1
        note = overflow_note(f"{path}: {mode}", rows, "value(s)", "data row")
        warnings.warn(note, StretchcapWarning, stacklevel=3)
        arrays = tuple(a[~over] for a in arrays)
        stretch, stress = arrays[0], arrays[1]
    finite = np.isfinite(stretch)
    strain = float(np.max(np.abs(stretch[finite] - 1), initial=0.0))
    if strain > paper.MAX_FIT_MATERIAL_STRAIN:
        raise InputFileError(
            path,
            f"{mode}: strain up to {strain:.4g}: percent? (a fraction is expected, at most "
            f"{paper.MAX_FIT_MATERIAL_STRAIN:g})",
        )
    if strain > paper.ELASTOMER_NOTE_STRAIN:
        warnings.warn(
            f"{path}: {mode}: strain up to {strain:.4g} ({100 * strain:.4g} %), more than an "
            f"elastomer stretches (above {paper.ELASTOMER_NOTE_STRAIN:g}): is the strain in "
            "percent? (a fraction is expected: 1.5 = 150 %)",
            StretchcapWarning,
            stacklevel=3,
        )
    peak = float(np.max(np.abs(stress[np.isfinite(stress)]), initial=0.0)) / 1e6
    if peak > paper.MAX_PLAUSIBLE_STRESS_MPA:
        raise InputFileError(
            path,
            f"{mode}: stress up to {peak:.4g} MPa: beyond {paper.MAX_PLAUSIBLE_STRESS_MPA:g} MPa, "
            "not a material's (stress in Pa or another unit?)",
        )
    if peak > paper.ELASTOMER_MAX_STRESS_MPA:
        warnings.warn(
            f"{path}: {mode}: stress up to {peak:.4g} MPa, implausible for an elastomer "
            f"(above {paper.ELASTOMER_MAX_STRESS_MPA:g} MPa): stress in Pa instead of MPa?",
            StretchcapWarning,
            stacklevel=3,
        )
    return arrays
