"""A design's prediction against its measurement: ``results.json``'s and the report's part.

A design made by ``stretchcap design`` carries its prediction into the manifest
(:class:`stretchcap.io.manifest.Prediction`); :func:`prediction_check` compares it with what
the design's samples measured (``results.json``: ``designs.NAME.prediction``) and
:func:`prediction_section` shows it in ``report.html`` (predicted against measured C(ε)).
"""

from __future__ import annotations

import base64
import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap._output import number_text
from stretchcap.pipeline.results import MEASURED_FIT, DesignSummary

if TYPE_CHECKING:
    from stretchcap.io.manifest import Prediction

__all__ = ["prediction_check", "prediction_section"]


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


def prediction_section(results: Mapping[str, Any]) -> str:
    """The report's "Prediction against measurement" section: one per design with a prediction.

    For every design whose ``results.json`` entry carries ``prediction`` (a design from
    ``stretchcap design``, :func:`prediction_check`): a figure
    of the predicted C(ε), the same shape with the measured C0, and the samples' mean
    measured C(ε), and a table of C0, gauge factor and C at the largest strain, predicted
    against measured. Empty text when no design has a prediction.
    """
    designs = {n: d["prediction"] for n, d in (results.get("designs") or {}).items()
               if d.get("prediction")}  # fmt: skip
    if not designs:
        return ""  # and no matplotlib: a rerun that copies cached figures does without it
    from matplotlib.figure import Figure

    from stretchcap import report

    parts = [
        "<h2>Prediction against measurement</h2>",
        "<p>Designs that carry a prediction (<code>stretchcap design</code>). The error at the "
        "largest strain is the predicted C/C0 with the measured C0 against the samples' mean "
        "measured C, as the demo checks the models; C0 compares the absolute values.</p>",
    ]
    rows = []
    for name, p in designs.items():
        curve = p.get("curve") or {}
        fig = Figure(figsize=report._PANEL)
        fig.set_layout_engine("constrained")
        ax = fig.subplots()
        x = report._pct(curve.get("strain", []))
        ax.plot(x, curve.get("measured_pf", []), color="k", label="measured (mean of samples)")
        ax.plot(x, curve.get("predicted_pf", []), "--", label="predicted")
        ax.plot(x, curve.get("predicted_with_measured_c0_pf", []), ":",
                label="predicted C/C0 × measured C0")  # fmt: skip
        ax.set(
            xlabel=report._STRAIN_LABEL,
            ylabel=report._C_LABEL,
            title=f"{name}: ratios {p.get('ratios')}",
        )
        ax.legend(fontsize=8)
        data = base64.b64encode(report._png_bytes(fig)).decode("ascii")
        caption = f"Predicted against measured C(ε) of design {name}."
        parts.append(
            f'<figure id="prediction-{report._e(name)}"><img src="data:image/png;base64,{data}" '
            f'alt="{report._e(caption)}"><figcaption>{report._e(caption)}</figcaption></figure>'
        )
        rows.append(
            [(report._e(name), False), (report._e(p.get("ratios", "—")), False),
             (number_text(p.get("c0_pf"), "{:.2f}"), True),
             (number_text(p.get("measured_c0_pf"), "{:.2f}"), True),
             (report._percent(p.get("c0_error")), True),
             (number_text(p.get("gauge_factor"), "{:.3f}"), True),
             (number_text(p.get("measured_gauge_factor"), "{:.3f}"), True),
             (report._strain_pct(p.get("strain")), True),
             (number_text(p.get("c_at_max_pf"), "{:.2f}"), True),
             (number_text(p.get("measured_c_at_max_pf"), "{:.2f}"), True),
             (report._percent(p.get("error")), True)]
        )  # fmt: skip
    header = ["design", "ratios", "C0 predicted [pF]", "C0 measured [pF]", "C0 error",
              "GF predicted", "GF measured", "largest strain", "C predicted [pF]",
              "C measured [pF]", "error (measured C0)"]  # fmt: skip
    parts.insert(2, report._table(header, rows))
    return "\n".join(parts)
