"""The settings a lab can set: the ``[analysis]`` table of ``experiment.toml``.

Every key (its unit, default and meaning) is listed in :data:`ANALYSIS_KEYS`, which
``docs/manifest.md``, ``stretchcap init`` (the commented table it writes) and the checks
below share. The values are plain (strain as a fraction, lengths in mm, as the keys say);
:class:`stretchcap.pipeline.AnalysisSettings` is built from them in the workflow layer, the
command line's options (``analyze --fit-range …``) on top of the manifest's table, on top of
the defaults of :mod:`stretchcap.paper`.

:func:`analysis_value` checks one value (type and range) and returns it normalised
(``fit_range`` as a tuple or ``"auto"``); :func:`read_analysis_table` checks a whole table,
refusing an unknown key with the list of the known ones; :func:`roi_centre` checks the
measuring window's centre for a view (``analyze``, ``measure`` and
:func:`stretchcap.imaging.measure_frames` share it).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from stretchcap import paper
from stretchcap.errors import InputFileError, StretchcapError

__all__ = [
    "Setting",
    "ANALYSIS_KEYS",
    "AUTO",
    "analysis_value",
    "read_analysis_table",
    "roi_centre",
]

AUTO = "auto"
"""The ``fit_range`` value that asks for the automatic fit range."""


@dataclass(frozen=True)
class Setting:
    """One key of ``[analysis]``: its default (None: not set), unit (as written: ``[mm]``,
    ``strain [-]``) and meaning."""

    default: Any
    unit: str
    help: str


ANALYSIS_KEYS: Mapping[str, Setting] = {
    "fit_range": Setting(
        list(paper.FIT_RANGE),
        "strain [-]",
        '[low, high] of the linear fit of C (paper: 0–100 %), or "auto": up to where the '
        "electrode-resistance nonlinearity starts (docs/manifest.md)",
    ),
    "nonlinearity_sigma": Setting(
        paper.NONLINEARITY_SIGMA, "[-]", 'n of fit_range = "auto" (ours)'
    ),
    "constant_nu_strain": Setting(
        paper.CONSTANT_NU_STRAIN, "strain [-]", "strain whose ν the constant-ν models take (paper)"
    ),
    "min_nu_strain": Setting(paper.MIN_NU_STRAIN, "strain [-]", "frames below give no ν (ours)"),
    "grid_step": Setting(paper.GRID_STEP, "strain [-]", "step of the sample means' grid (ours)"),
    "width_roi_mm": Setting(
        paper.WIDTH_ROI * 1e3, "[mm]", "length of the width gauge's measuring window (paper: 40–45)"
    ),
    "width_roi_centre_mm": Setting(
        paper.WIDTH_ROI_CENTRE * 1e3,
        "[mm]",
        "its centre along the sample from the frame's centre, + towards the frame's bottom "
        "(vertical axis) or right (horizontal) (ours)",
    ),
    "thickness_roi_mm": Setting(
        paper.THICKNESS_ROI * 1e3, "[mm]", "length of the tracked region in side views (ours)"
    ),
    "transition_threshold": Setting(
        paper.TRANSITION_THRESHOLD, "[-]", "transition share above which it is corrected (paper)"
    ),
    "transition_factor": Setting(
        paper.TRANSITION_FACTOR, "[-]", "transition strain over gauge strain (paper)"
    ),
    "incompressible_sum": Setting(
        None,
        "[-]",
        "K = ν_w + ν_t of empirical-incompressible; unset: measured, else "
        f"{paper.INCOMPRESSIBLE_SUM:g}",
    ),
    "rest_strain": Setting(paper.REST_STRAIN, "strain [-]", 'readings below are "at rest" (ours)'),
    "bootstrap": Setting(paper.BOOTSTRAP_DRAWS, "draws", "bootstrap resamples of the bands (ours)"),
    "seed": Setting(paper.SEED, "[-]", "seed of the bootstrap (ours)"),
    "rc_correction": Setting(True, "[-]", "series-RC correction of Cp from D or Rp (ours)"),
    "lcr_frequency_hz": Setting(
        paper.LCR_FREQUENCY, "[Hz]", "excitation frequency, for the Rp form of the correction"
    ),
    "cycle": Setting(
        paper.CYCLE_FIT_DEFAULT, "[-]", 'cyclic tests: "settled" or the cycle number (0 = first)'
    ),
}
"""Key → :class:`Setting`, in the order ``docs/manifest.md`` and ``init`` list them."""


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError("expected a number")
    try:
        number = float(value)
    except OverflowError:  # an integer of hundreds of digits
        number = math.inf
    if not math.isfinite(number):
        raise ValueError("must be finite")
    return number


def _integer(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError("expected an integer")
    return int(value)


def _at_least(low: float, strict: bool, convert: Callable[[Any], Any] = _number) -> Callable:
    def check(value: Any) -> Any:
        v = convert(value)
        if v < low or (strict and v == low):
            raise ValueError(f"must be {'>' if strict else '>='} {low:g}")
        return v

    return check


def _fit_range(value: Any) -> tuple[float, float] | str:
    if value == AUTO:
        return AUTO
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ValueError('expected [low, high] (strain, a fraction) or "auto"')
    lo, hi = (_number(v) for v in value)
    if not 0 <= lo < hi:
        raise ValueError("need 0 <= low < high (strain as a fraction: 1.0 = 100 %)")
    if hi > paper.MAX_PLAUSIBLE_STRAIN:
        raise ValueError(
            f"high {hi:g} is beyond the largest plausible strain {paper.MAX_PLAUSIBLE_STRAIN:g} "
            "(a fraction: 1.0 = 100 %; percent?)"
        )
    return (lo, hi)


def _cycle(value: Any) -> int | str:
    if value == "settled":
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError('expected "settled" or a cycle number')
    if value < 0:
        raise ValueError("cycle numbers start at 0")
    return int(value)


def _bootstrap(value: Any) -> int:
    n = _integer(value)
    if not 0 <= n <= paper.MAX_BOOTSTRAP_DRAWS:
        raise ValueError(f"must be between 0 and {paper.MAX_BOOTSTRAP_DRAWS}")
    return n


def _fraction(value: Any) -> float:
    v = _number(value)
    if not 0 < v <= 1:
        raise ValueError("must be in (0, 1]")
    return v


def _flag(value: Any) -> bool:
    if not isinstance(value, bool):
        raise ValueError("expected true or false")
    return value


_POSITIVE = _at_least(0.0, strict=True)
_CHECKS: Mapping[str, Callable[[Any], Any]] = {
    "fit_range": _fit_range,
    "nonlinearity_sigma": _POSITIVE,
    "constant_nu_strain": _POSITIVE,
    "min_nu_strain": _at_least(0.0, strict=False),
    "grid_step": _at_least(paper.MIN_GRID_STEP, strict=False),
    "width_roi_mm": _POSITIVE,
    "width_roi_centre_mm": _number,
    "thickness_roi_mm": _POSITIVE,
    "transition_threshold": _at_least(0.0, strict=False),
    "transition_factor": _fraction,
    "incompressible_sum": _fraction,
    "rest_strain": _POSITIVE,
    "bootstrap": _bootstrap,
    "seed": _at_least(0, strict=False, convert=_integer),
    "rc_correction": _flag,
    "lcr_frequency_hz": _POSITIVE,
    "cycle": _cycle,
}


def analysis_value(key: str, value: Any) -> Any:
    """One setting checked and normalised (``fit_range`` a tuple or ``"auto"``).

    Raises
    ------
    StretchcapError
        An unknown key (the message lists the known ones), or ``key = value: why``.
    """
    if key not in _CHECKS:
        raise StretchcapError(f"unknown setting {key!r} (known: {', '.join(ANALYSIS_KEYS)})")
    if key == "incompressible_sum" and value is None:
        return None
    try:
        return _CHECKS[key](value)
    except ValueError as exc:
        raise StretchcapError(f"{key} = {_shown(value)}: {exc}") from None


def roi_centre(view: str, value: Any) -> float:
    """The measuring window's centre [mm] for a ``"width"`` or ``"thickness"`` view, checked
    as ``width_roi_centre_mm`` (:func:`analysis_value`); a thickness view takes 0 only, its
    tracker following the material.

    Raises
    ------
    StretchcapError
        ``width_roi_centre_mm = value: why``.
    """
    centre = analysis_value("width_roi_centre_mm", value)
    if view != "width" and centre != 0:
        raise StretchcapError(
            f"width_roi_centre_mm = {_shown(value)}: width only (the thickness tracker "
            "follows the material)"
        )
    return float(centre)


def _shown(value: Any) -> str:
    return f'"{value}"' if isinstance(value, str) else repr(value)


def read_analysis_table(
    table: Any, name: str, line_of: Callable[[str], int | None]
) -> dict[str, Any]:
    """The checked values of an ``[analysis]`` table (only the keys it sets).

    Parameters
    ----------
    table : Any
        The table as :mod:`tomllib` read it.
    name : str
        The manifest, for the error.
    line_of : callable
        ``key → line``, for the error.

    Raises
    ------
    InputFileError
        Not a table, an unknown key (with the known ones) or a bad value, naming the file,
        its line and ``analysis.KEY = VALUE``.
    """
    if not isinstance(table, dict):
        raise InputFileError(name, "analysis: expected a table ([analysis])")
    unknown = sorted(set(table) - set(ANALYSIS_KEYS))
    if unknown:
        raise InputFileError(
            name,
            f"unknown key(s) {', '.join('analysis.' + k for k in unknown)} "
            f"(allowed: {', '.join(ANALYSIS_KEYS)})",
            line_of(unknown[0]),
        )
    out = {}
    for key, value in table.items():
        try:
            out[key] = analysis_value(key, value)
        except StretchcapError as exc:
            raise InputFileError(name, f"analysis.{exc}", line_of(key)) from None
    return out
