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
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from stretchcap.errors import InputFileError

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
        strain = np.asarray(fe["strain"], dtype=float) * float(fe.get("nominal_per_gauge", 1.0))
        c = np.asarray(fe["capacitance_f"], dtype=float)
        fe_ratio = _at(strain, c, eps) / c[0]
        errors = {}
        for model, params in s.model_params.items():
            c_model = float(predict_within_domain(np.array([eps]), s.c0, params)[0])
            errors[model] = c_model / s.c0 / fe_ratio - 1.0 if np.isfinite(c_model) else None
        poisson = {
            d: {
                "measured": _measured(s.results, d, eps),
                "fe_mean": _at(strain, fe[f"{d}_mean"], eps),
                "fe_edge": _at(strain, fe[f"{d}_edge"], eps),
            }
            for d in ("nu_w", "nu_t")
        }
        out[name] = {
            "truth_strain": eps,
            "truth_c_over_c0": fe_ratio,
            "truth_error": errors,
            "truth_poisson": poisson,
            "truth_curve": _curve(strain, fe, eps),
        }
    return out


_CURVE = ("nu_w_mean", "nu_w_edge", "nu_t_mean", "nu_t_edge")


def _curve(strain: np.ndarray, fe: Mapping[str, Any], eps: float) -> dict[str, list[float]]:
    """The solve's C/C0 and ratios over the nominal ``strain`` up to ``eps`` (the solved
    points below it, then ``eps`` itself, interpolated)."""
    grid = np.append(strain[strain < eps], eps)
    c = np.asarray(fe["capacitance_f"], dtype=float)
    out = {"strain": grid.tolist(), "c_over_c0": (np.interp(grid, strain, c) / c[0]).tolist()}
    for key in _CURVE:
        out[key] = np.interp(grid, strain, np.asarray(fe[key], dtype=float)).tolist()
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
    return solved
