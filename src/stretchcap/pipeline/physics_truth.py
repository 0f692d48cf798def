"""The solved sensor's truth against the analysis: ``truth_error`` and ``truth_poisson``.

A campaign of the physical lab (``stretchcap simulate --physics fe``) holds
``truth/physics.json``: each design's finite-element solve. :func:`physics_truth` is the one
place where the analysis reads it, after every number of the analysis is computed, to say
how far each model's capacitance ratio lies from the physical one at the design's largest
strain ε_max (DESIGN.md):

    truth_error.MODEL = (C/C0)_model(ε_max) / (C/C0)_FE(ε_max) − 1

(ratios, so the measured C0's error does not enter), and the measured Hencky ratios at
ε_max beside the solve's section means and free-edge values (``truth_poisson``); the
solve's curves up to ε_max (``truth_curve``: nominal strain, C/C0 and the four ratios) are
what the report's truth figure draws. The solve
is over the gauge strain; the analysis' strain is the nominal x/L0, converted with the
design's ``nominal_per_gauge`` (:math:`(L_g + 2kL_{tr})/L_0`) that physics.json records.

Like with like: the measured ratios are taken against the nominal strain (as the paper
takes them, and as the models use them), the solve's against the gauge strain ε_g it
solved. Both are reported against the nominal strain ε_n: the solve's ν(ε_g) times
ln(1 + ε_g)/ln(1 + ε_n) (:func:`stretchcap.fem.free_edge.against_nominal`), the ratio of
the same stretch to the nominal strain. A camera that measures the solve's stretch then
reads the solve's value (compared with the solve's own, against the gauge strain, it would
read ≈ 3 % high at 150 %: the standard design's gauge strains 4.8 % more than nominal).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap.errors import InputFileError
from stretchcap.fem.free_edge import against_nominal

__all__ = ["PHYSICS_FILE", "physics_truth"]

PHYSICS_FILE = Path("truth") / "physics.json"


def _at(strain: np.ndarray, values: Any, eps: float) -> float:
    return float(np.interp(eps, strain, np.asarray(values, dtype=float)))


def _measured(entry: Mapping[str, Any], direction: str, eps: float) -> float | None:
    fit = ((entry.get("poisson") or {}).get(direction) or {}).get("hencky") or {}
    coefficients = fit.get("coefficients")
    if not coefficients:
        return None
    return float(np.polynomial.polynomial.polyval(eps, coefficients))


def physics_truth(root: str | Path, designs: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Per design of ``truth/physics.json`` that was analysed: ``truth_error`` and
    ``truth_poisson`` ({} when the campaign holds no such file).

    Parameters
    ----------
    root : path-like
        The campaign folder.
    designs : mapping
        Design name → :class:`~stretchcap.pipeline.results.DesignSummary`.
    """
    from stretchcap.pipeline.design import predict_within_domain

    path = Path(root) / PHYSICS_FILE
    if not path.is_file():
        return {}
    solved = _solved_designs(path)
    out: dict[str, dict[str, Any]] = {}
    for name, s in designs.items():
        fe = solved.get(name)
        if fe is None:
            continue
        eps = float(s.max_strain)
        per_gauge = float(fe.get("nominal_per_gauge", 1.0))
        strain = np.asarray(fe["strain"], dtype=float) * per_gauge
        c = np.asarray(fe["capacitance_f"], dtype=float)
        fe_ratio = _at(strain, c, eps) / c[0]
        errors = {}
        for model, params in s.model_params.items():
            c_model = float(predict_within_domain(np.array([eps]), s.c0, params)[0])
            errors[model] = c_model / s.c0 / fe_ratio - 1.0 if np.isfinite(c_model) else None
        scale = float(against_nominal(eps, 1.0 / per_gauge))
        poisson = {
            d: {
                "measured": _measured(s.results, d, eps),
                "fe_mean": scale * _at(strain, fe[f"{d}_mean"], eps),
                "fe_edge": scale * _at(strain, fe[f"{d}_edge"], eps),
            }
            for d in ("nu_w", "nu_t")
        }
        out[name] = {
            "truth_strain": eps,
            "truth_c_over_c0": fe_ratio,
            "truth_error": errors,
            "truth_poisson": poisson,
            "truth_curve": _curve(strain, fe, eps, per_gauge),
        }
    return out


_CURVE = ("nu_w_mean", "nu_w_edge", "nu_t_mean", "nu_t_edge")


def _curve(
    strain: np.ndarray, fe: Mapping[str, Any], eps: float, per_gauge: float
) -> dict[str, list[float]]:
    """The solve's C/C0 and ratios (against the nominal strain, as ``truth_poisson``'s)
    over the nominal ``strain`` up to ``eps`` (the solved points below it, then ``eps``
    itself, interpolated)."""
    grid = np.append(strain[strain < eps], eps)
    c = np.asarray(fe["capacitance_f"], dtype=float)
    out = {"strain": grid.tolist(), "c_over_c0": (np.interp(grid, strain, c) / c[0]).tolist()}
    scale = against_nominal(grid, 1.0 / per_gauge)
    for key in _CURVE:
        out[key] = (scale * np.interp(grid, strain, np.asarray(fe[key], dtype=float))).tolist()
    return out


_ARRAYS = ("strain", "capacitance_f", "nu_w_mean", "nu_t_mean", "nu_w_edge", "nu_t_edge")


def _solved_designs(path: Path) -> dict[str, Any]:
    """``designs`` of a physics truth file, each holding its arrays (a regular file within
    the size limits, read as JSON by :func:`stretchcap.io._json.load_json`)."""
    from stretchcap.io._json import load_json

    doc = load_json(path)
    solved = doc.get("designs") if isinstance(doc, dict) else None
    if not isinstance(solved, dict):
        raise InputFileError(path, "no 'designs' object: not a physics truth file")
    for name, fe in solved.items():
        missing = [
            k for k in _ARRAYS if not isinstance(fe, dict) or not isinstance(fe.get(k), list)
        ]
        if missing:
            raise InputFileError(path, f"design {name!r} has no list {missing[0]!r}")
        per_gauge = fe.get("nominal_per_gauge", 1.0)
        if not (_is_number(per_gauge) and np.isfinite(per_gauge) and per_gauge > 0):
            raise InputFileError(
                path, f"design {name!r}: nominal_per_gauge {per_gauge!r} is not a number > 0"
            )
    return solved


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
