"""A design's prediction against its measurement: ``results.json``'s part.

A design made by ``stretchcap design`` carries its prediction into the manifest
(:class:`stretchcap.io.manifest.Prediction`); :func:`prediction_check` compares it with what
the design's samples measured (``results.json``: ``designs.NAME.prediction``). The pipeline
returns that data only; :func:`stretchcap.report.prediction.prediction_section` shows it in
``report.html`` (predicted against measured C(ε)).
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap.pipeline.results import MEASURED_FIT, DesignSummary

if TYPE_CHECKING:
    from stretchcap.io.manifest import Prediction

__all__ = ["prediction_check"]


def _measured_mean(capacitance: pd.DataFrame, strain: np.ndarray) -> np.ndarray:
    """Mean over the samples of the measured active capacitance at ``strain`` [F].

    Each sample's readings are sorted by strain and interpolated; NaN beyond a sample's
    largest strain, and where no sample reaches.
    """
    curves = []
    for _, rows in capacitance.groupby("sample", sort=False):
        rows = rows.sort_values("strain")
        x, c = rows["strain"].to_numpy(), rows["c_active_f"].to_numpy()
        curves.append(np.where(strain <= x[-1], np.interp(strain, x, c), np.nan))
    if not curves:
        return np.full(strain.shape, np.nan)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a strain no sample reaches
        return np.nanmean(np.vstack(curves), axis=0)


def prediction_check(
    prediction: Prediction, summary: DesignSummary, capacitance: pd.DataFrame
) -> dict[str, Any]:
    """Compare what was predicted for a design with what its samples measured.

    The measurement is the mean over the design's samples of their measured active
    capacitance (``capacitance.csv``'s ``c_active_f``, interpolated in strain) at the
    largest strain ε_max that every sample reached (and the prediction covers), and C0 the
    measured fit's; the prediction's C(ε) is
    interpolated there. ``error`` is the demo's comparison (``tests/test_demo.py``): the
    predicted shape C/C0 with the measured C0, against the measurement, so that it tests
    the ratios; ``c0_error`` and ``c_at_max_error`` compare the absolute values, which
    carry in addition what C0 alone gets wrong (Palmer's fringe factor, an upper bound;
    the length set by precycling; the thickness as made).

    Parameters
    ----------
    prediction : Prediction
        The manifest's prediction for the design (SI).
    summary : DesignSummary
        The design's analysis.

    Returns
    -------
    dict
        Field units (pF, fractions): ``strain``, ``c0_pf``, ``gauge_factor``,
        ``c_at_max_pf`` (predicted), ``measured_c0_pf``, ``measured_gauge_factor``,
        ``measured_c_at_max_pf``, ``error``, ``c0_error``, ``c_at_max_error``,
        ``gauge_factor_error``, ``ratios``, ``source``, and ``curve`` (``strain``,
        ``predicted_pf``, ``predicted_with_measured_c0_pf``, ``measured_pf``: the samples'
        mean) on the design's strain grid within both.
    capacitance : pandas.DataFrame
        The design's rows of the campaign's capacitance table (``sample``, ``strain``,
        ``c_active_f``).
    """
    grid = summary.curves[summary.curves["curve"] == MEASURED_FIT]["strain"].to_numpy()
    p_strain, p_cap = np.asarray(prediction.strain), np.asarray(prediction.capacitance)
    reached = capacitance.groupby("sample")["strain"].max().min() if len(capacitance) else 0.0
    strain = float(min(summary.max_strain, reached, p_strain[-1]))  # every sample got there
    measured = _measured_mean(capacitance, grid)
    c_meas = float(_measured_mean(capacitance, np.array([strain]))[0])
    c_pred = float(np.interp(strain, p_strain, p_cap))
    scaled = summary.c0 / prediction.c0  # the prediction's shape with the measured C0
    gf = summary.results["gauge_factor"]
    keep = grid <= p_strain[-1]
    on_grid = np.interp(grid[keep], p_strain, p_cap)
    return {
        "strain": strain,
        "c0_pf": prediction.c0 * 1e12,
        "gauge_factor": prediction.gauge_factor,
        "c_at_max_pf": c_pred * 1e12,
        "measured_c0_pf": summary.c0 * 1e12,
        "measured_gauge_factor": gf,
        "measured_c_at_max_pf": c_meas * 1e12,
        "error": c_pred * scaled / c_meas - 1.0,
        "c0_error": prediction.c0 / summary.c0 - 1.0,
        "c_at_max_error": c_pred / c_meas - 1.0,
        "gauge_factor_error": prediction.gauge_factor / gf - 1.0,
        "ratios": prediction.ratios,
        "source": prediction.source,
        "curve": {
            "strain": grid[keep].tolist(),
            "predicted_pf": (on_grid * 1e12).tolist(),
            "predicted_with_measured_c0_pf": (on_grid * scaled * 1e12).tolist(),
            "measured_pf": (measured[keep] * 1e12).tolist(),
        },
    }
